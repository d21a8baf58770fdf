//! The differential-drive motor model of one robot: command latency, quantisation and a
//! first-order motor lag, advanced once per physics substep.
//!
//! Model (per wheel, per substep of length `dt`):
//! 1. A command sent at substep `k` (quantised by [`RobotProfile::quantise_wheel`]) becomes the
//!    wheel's *target* at substep `k + round((latency + j) / dt)`, j uniform in
//!    [0, `latency_jitter`] (0 without jitter), and never before the command sent ahead of it;
//!    with probability `command_loss` it never arrives. Later commands replace earlier ones once
//!    due (toio keeps running the last command it received).
//! 2. The wheel speed follows the target with a first-order lag:
//!    `w ← w + (target − w)(1 − e^(−dt/τ))` (exact for a target held over the substep; `τ = 0`
//!    gives `w = target`), as the toio SDK for Unity's `CubeSimulator` does with `motorTau`.
//! 3. The body's forward speed and turn rate follow from the two wheels:
//!    `v = (w_L + w_R)/2`, `ω = (w_R − w_L)/L` with the profile's tread `L`.

use std::collections::VecDeque;

use sph_core::kinematics::WheelSpeeds;
use sph_core::math::Real;

use sph_core::rng::SplitMix64;

use crate::profile::RobotProfile;

/// Radius of the robots' circular cap, m: sph-core's [`sph_core::kinematics::TOIO_CAP_RADIUS`],
/// the one definition. The world's bodies, the scenario rules and the virtual cubes all use it
/// (also as [`crate::scenario::ROBOT_RADIUS`]).
pub const ROBOT_RADIUS: Real = sph_core::kinematics::TOIO_CAP_RADIUS;

/// The motor state of one robot.
#[derive(Debug, Clone)]
pub struct Motor {
    pending: VecDeque<(u64, WheelSpeeds)>,
    target: WheelSpeeds,
    wheels: WheelSpeeds,
    latency_steps: u64,
    alpha: Real,
    dt: Real,
    /// Draws of the link's jitter and loss (used only when the profile has either).
    link_rng: SplitMix64,
    profile: RobotProfile,
}

impl Motor {
    /// A stopped motor for `profile`, advanced in substeps of `dt` seconds.
    pub fn new(profile: RobotProfile, dt: Real) -> Self {
        Self::with_link_seed(profile, dt, 0)
    }

    /// As [`Motor::new`], with the seed of the link's jitter and loss draws (give each robot
    /// of a trial its own, derived from the trial's seed).
    pub fn with_link_seed(profile: RobotProfile, dt: Real, seed: u64) -> Self {
        let latency_steps = if profile.latency > 0.0 { (profile.latency / dt).round() as u64 } else { 0 };
        let alpha = if profile.motor_tau > 0.0 { 1.0 - (-dt / profile.motor_tau).exp() } else { 1.0 };
        Motor {
            pending: VecDeque::new(),
            target: WheelSpeeds::default(),
            wheels: WheelSpeeds::default(),
            latency_steps,
            alpha,
            dt,
            link_rng: SplitMix64::new(seed),
            profile,
        }
    }

    /// Send a wheel command at substep `now`; it is quantised and takes effect after the
    /// profile's latency.
    pub fn send(&mut self, now: u64, command: WheelSpeeds) {
        let q = WheelSpeeds {
            left: self.profile.quantise_wheel(command.left),
            right: self.profile.quantise_wheel(command.right),
        };
        if self.profile.command_loss > 0.0 && self.link_rng.uniform(0.0, 1.0) < self.profile.command_loss {
            return;
        }
        let mut due = now + self.latency_steps;
        if self.profile.latency_jitter > 0.0 {
            due += (self.link_rng.uniform(0.0, self.profile.latency_jitter) / self.dt).round() as u64;
            // In order: never before the command sent ahead of it.
            if let Some(&(last, _)) = self.pending.back() {
                due = due.max(last);
            }
        }
        self.pending.push_back((due, q));
    }

    /// Advance to substep `now` and return the wheel speeds acting during it, m/s.
    pub fn update(&mut self, now: u64) -> WheelSpeeds {
        while let Some(&(due, cmd)) = self.pending.front() {
            if due > now {
                break;
            }
            self.target = cmd;
            self.pending.pop_front();
        }
        self.wheels.left += (self.target.left - self.wheels.left) * self.alpha;
        self.wheels.right += (self.target.right - self.wheels.right) * self.alpha;
        self.wheels
    }

    /// Forward speed (m/s) and turn rate (rad/s) for wheel speeds `w`.
    pub fn unicycle(&self, w: WheelSpeeds) -> (Real, Real) {
        (0.5 * (w.left + w.right), (w.right - w.left) / self.profile.tread)
    }

    /// The current wheel speeds, m/s.
    pub fn wheels(&self) -> WheelSpeeds {
        self.wheels
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ws(l: Real, r: Real) -> WheelSpeeds {
        WheelSpeeds { left: l, right: r }
    }

    #[test]
    fn lost_commands_keep_the_last_one_and_jitter_delays_in_order() {
        // Every command lost: the wheels never move.
        let lossy = RobotProfile { command_loss: 0.999_999, ..RobotProfile::IDEAL };
        let mut m = Motor::with_link_seed(lossy, 0.01, 3);
        for k in 0..100 {
            m.send(k, ws(0.1, 0.1));
            assert_eq!(m.update(k).left, 0.0);
        }
        // Half lost: some arrive, and the wheel holds the last one that did.
        let half = RobotProfile { command_loss: 0.5, ..RobotProfile::IDEAL };
        let mut m = Motor::with_link_seed(half, 0.01, 3);
        let (mut arrived, mut last) = (0, 0.0);
        for k in 0..200u64 {
            let v = 0.001 * k as Real;
            m.send(k, ws(v, v));
            let w = m.update(k).left;
            if w == v {
                arrived += 1;
                last = v;
            } else {
                assert_eq!(w, last, "the wheel holds the last command received");
            }
        }
        assert!((60..140).contains(&arrived), "{arrived} of 200 arrived at 50 % loss");
        // Jitter up to 0.1 s on 0.15 s: a command acts 15–25 substeps after it is sent, and the
        // targets never go back to an older command.
        let jittery = RobotProfile { latency: 0.15, latency_jitter: 0.1, ..RobotProfile::IDEAL };
        let mut m = Motor::with_link_seed(jittery, 0.01, 9);
        let mut delays = Vec::new();
        for k in 0..40u64 {
            m.send(k * 10, ws(0.01 * (k + 1) as Real, 0.0));
        }
        let mut seen = 0;
        for now in 0..500u64 {
            m.update(now);
            let t = m.target.left;
            let idx = (t / 0.01).round() as u64;
            if idx > seen {
                delays.push(now - (idx - 1) * 10);
                seen = idx;
            }
            assert!(idx >= seen, "went back to an older command");
        }
        assert!(delays.iter().all(|&d| (15..=35).contains(&d)), "{delays:?}");
        assert!(delays.iter().any(|&d| d > 16), "jitter must delay some commands: {delays:?}");
        // The same seed gives the same draws.
        let mut a = Motor::with_link_seed(half, 0.01, 5);
        let mut b = Motor::with_link_seed(half, 0.01, 5);
        for k in 0..50 {
            a.send(k, ws(0.001 * k as Real, 0.0));
            b.send(k, ws(0.001 * k as Real, 0.0));
            assert_eq!(a.update(k).left, b.update(k).left);
        }
    }

    /// The controllers' default robot radius (their own parameter, in sph-core) is the cap.
    #[test]
    fn the_controllers_assume_the_cap_radius() {
        assert_eq!(sph_core::sph::SphParams::default().robot_radius, ROBOT_RADIUS);
        assert_eq!(sph_core::rvo::RvoParams::default().robot_radius, ROBOT_RADIUS);
    }

    #[test]
    fn ideal_motor_is_instant() {
        let mut m = Motor::new(RobotProfile::IDEAL, 0.01);
        m.send(0, ws(0.1, 0.2));
        assert_eq!(m.update(0), ws(0.1, 0.2));
        let (v, w) = m.unicycle(ws(0.1, 0.2));
        assert!((v - 0.15).abs() < 1e-7 && (w - 0.1 / 0.0266).abs() < 1e-4);
    }

    #[test]
    fn toio_motor_waits_for_the_latency_then_lags() {
        let mut m = Motor::new(RobotProfile::TOIO, 0.01);
        let u = RobotProfile::TOIO.speed_per_unit;
        m.send(0, ws(50.0 * u, 50.0 * u));
        for k in 0..15 {
            assert_eq!(m.update(k).left, 0.0, "moved before the 0.15 s latency at step {k}");
        }
        let first = m.update(15).left;
        let expect = 50.0 * u * (1.0 - (-0.01f32 / 0.04).exp());
        assert!((first - expect).abs() < 1e-6, "{first} vs {expect}");
        // After 5 τ the wheel is within 1 % of the target.
        let mut w = first;
        for k in 16..36 {
            w = m.update(k).left;
        }
        assert!((w - 50.0 * u).abs() < 0.01 * 50.0 * u);
    }

    #[test]
    fn toio_dead_zone_stops_slow_commands() {
        let mut m = Motor::new(RobotProfile::TOIO, 0.01);
        m.send(0, ws(0.015, -0.015)); // ≈ 5.3 units: inside the dead zone
        for k in 0..40 {
            assert_eq!(m.update(k), ws(0.0, 0.0));
        }
    }
}
