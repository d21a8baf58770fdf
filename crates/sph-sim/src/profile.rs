//! Robot profiles: how commands reach the wheels and how poses reach the controller.
//!
//! Two named profiles:
//! - `ideal`: wheels follow commands instantly, no latency, exact poses.
//! - `toio`: the toio SDK for Unity simulator's model (`CubeSimulator.cs`: first-order motor
//!   with τ = 0.04 s and a 0.15 s command latency), speed commands quantised to whole toio
//!   speed units (2.814 mm/s each) with the v2.1 firmware's dead zone (|units| < 8 → stop)
//!   and its 115-unit limit, and poses quantised to mat units (1.3625 mm, `DotPerM = 411/0.560`)
//!   and whole degrees as the cube reports them (docs/toio-notes.md §10, §3). Optional Gaussian position
//!   noise (`position_noise`, default 0) is added before the quantisation.
//!
//! Latency compensation: a profile also carries what a *deployment* would configure for the
//! robots' command path, `nominal_latency` and `nominal_motor_tau`, and whether to compensate
//! (`compensate`). When `compensate` is on and the nominal latency is positive, every
//! controller of a trial is wrapped in [`sph_core::latency::LatencyCompensated`] configured from those
//! nominal values only (never from `latency` / `motor_tau`, the simulator's truth), so every
//! controller is treated alike. A scenario's `[robots]` table may override `compensate` and
//! `nominal_latency` ([`crate::scenario::Robots`]).
//!
//! Detector tolerance: a compensated trial's SPH detector gets the link rule's ζ and I_thr
//! ([`sph_core::link_rule::link_tolerance`] with the nominal latency as horizon and no jitter)
//! when its spec goes through [`crate::ControllerSpec::for_profile`], as the command line and
//! the Python module do: ζ 0.4, I_thr 3 at the toio profile's 150 ms, the values the Table II
//! link gets on cubes (`docs/extensions.md` has the toio-profile table before and after).
//!
//! Why alike here, when `sph-swarm toio run` leaves rvo and bound uncompensated on its 77 ms
//! virtual link: at the toio profile's 150 ms every controller needs the compensator.
//! Measured (`sph-swarm table --profile toio`, 50 trials, Entry / Dense pillar / Real dense
//! pillar), with against `--no-compensation`: bound 50/50, 50/50, 50/50 against 0/50, 0/50,
//! 0/50; rvo 0/50, 13/50, 11/50 against 0/50 everywhere; the SPH controllers 0/50 everywhere
//! without it.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use sph_core::kinematics::TOIO_SPEED_PER_UNIT;
use sph_core::math::Real;

use crate::error::SimError;

/// Which named profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileName {
    /// No lag, no latency, no quantisation, no noise.
    #[default]
    Ideal,
    /// The toio SDK for Unity simulator's model.
    Toio,
}

impl ProfileName {
    /// Both profiles.
    pub const ALL: [ProfileName; 2] = [ProfileName::Ideal, ProfileName::Toio];

    /// The profile's parameters.
    pub fn profile(self) -> RobotProfile {
        match self {
            ProfileName::Ideal => RobotProfile::IDEAL,
            ProfileName::Toio => RobotProfile::TOIO,
        }
    }

    /// The name as written in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            ProfileName::Ideal => "ideal",
            ProfileName::Toio => "toio",
        }
    }
}

impl fmt::Display for ProfileName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ProfileName {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "ideal" => Ok(ProfileName::Ideal),
            "toio" => Ok(ProfileName::Toio),
            _ => Err(SimError::UnknownProfile(s.to_owned())),
        }
    }
}

/// The robot model's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// Which named profile these values started from.
    pub name: ProfileName,
    /// Wheel separation, m (toio SDK `CubeSimulator.TireWidthM = 0.0266`).
    pub tread: Real,
    /// Physical wheel-speed limit, m/s (115 units × 2.814 mm/s ≈ 0.3236; docs/toio-notes.md §10).
    pub max_wheel_speed: Real,
    /// First-order motor time constant, s (0 = instant). toio SDK `motorTau = 0.04`.
    pub motor_tau: Real,
    /// Delay from sending a command to the wheels acting on it, s. toio SDK `delay = 0.15`.
    pub latency: Real,
    /// Quantise wheel commands to whole toio speed units with the dead zone.
    pub quantise_speed: bool,
    /// Wheel speed per toio speed unit, m/s (`VMeterOverU`, ≈ 2.814 mm/s).
    pub speed_per_unit: Real,
    /// Commands below this many units (in magnitude) stop the wheel (firmware v2.1: 8).
    pub dead_zone_units: i32,
    /// Largest command, units (firmware v2.1: 115).
    pub max_units: i32,
    /// Link jitter, s: each command waits a further delay drawn uniformly from
    /// [0, `latency_jitter`] on top of `latency`, and commands still arrive in the order they
    /// were sent (a BLE link delivers in order). 0 (both named profiles) = a fixed latency.
    #[serde(default)]
    pub latency_jitter: Real,
    /// Probability that a command is lost on the link, in [0, 1): the robot keeps running the
    /// last command it received (as a toio cube does). 0 (both named profiles) = no loss.
    #[serde(default)]
    pub command_loss: Real,
    /// Standard deviation of Gaussian noise on each measured coordinate, m (0 = none).
    pub position_noise: Real,
    /// Quantum of measured positions, m (0 = exact). toio mat unit: 0.560/411 ≈ 1.3625 mm.
    pub position_quantum: Real,
    /// Quantum of measured headings, rad (0 = exact). toio reports whole degrees.
    pub heading_quantum: Real,
    /// Wrap every controller in the latency compensator ([`sph_core::latency::LatencyCompensated`])
    /// when `nominal_latency > 0`. Default true; the command line's `--no-compensation`
    /// turns it off.
    #[serde(default = "default_true")]
    pub compensate: bool,
    /// The command latency the compensator is configured with, s: what a deployment would
    /// set from the robot's documentation or a measurement, not the simulator's `latency`.
    /// toio: 0.15 (toio SDK for Unity `CubeSimulator.delay`; docs/paper-notes.md §4). Ideal: 0.
    #[serde(default)]
    pub nominal_latency: Real,
    /// The motor time constant the compensator predicts with, s. toio: 0.04 (toio SDK
    /// `motorTau`, `CubeHandle.MotorTau`; docs/toio-notes.md §10). Ideal: 0.
    #[serde(default)]
    pub nominal_motor_tau: Real,
    /// Let the compensator overdrive the wheel targets of the controllers that accept it
    /// against the motor lag ([`sph_core::latency::LatencyParams::overdrive`]; `sph-obs` only,
    /// and a no-op without a nominal motor lag). Default true; the command line's
    /// `--no-overdrive` turns it off.
    #[serde(default = "default_true")]
    pub overdrive: bool,
}

fn default_true() -> bool {
    true
}

/// One toio mat unit, m (toio SDK `DotPerM = 411 / 0.560`; docs/toio-notes.md §10): sph-toio's
/// [`sph_toio::mat::METRES_PER_UNIT`], the one definition.
pub const MAT_UNIT: Real = sph_toio::mat::METRES_PER_UNIT;

impl RobotProfile {
    /// No lag, no latency, exact commands and poses.
    pub const IDEAL: RobotProfile = RobotProfile {
        name: ProfileName::Ideal,
        tread: 0.0266,
        max_wheel_speed: 115.0 * TOIO_SPEED_PER_UNIT,
        motor_tau: 0.0,
        latency: 0.0,
        quantise_speed: false,
        speed_per_unit: TOIO_SPEED_PER_UNIT,
        dead_zone_units: 8,
        max_units: 115,
        latency_jitter: 0.0,
        command_loss: 0.0,
        position_noise: 0.0,
        position_quantum: 0.0,
        heading_quantum: 0.0,
        compensate: true,
        nominal_latency: 0.0,
        nominal_motor_tau: 0.0,
        overdrive: true,
    };

    /// The toio SDK for Unity simulator's cube, with toio's command and pose quantisation.
    pub const TOIO: RobotProfile = RobotProfile {
        name: ProfileName::Toio,
        motor_tau: 0.04,
        latency: 0.15,
        quantise_speed: true,
        position_quantum: MAT_UNIT,
        heading_quantum: sph_core::math::PI / 180.0,
        nominal_latency: 0.15,
        nominal_motor_tau: 0.04,
        ..RobotProfile::IDEAL
    };

    /// Check the link model's values: `latency_jitter` finite and ≥ 0 s, `command_loss` in
    /// [0, 1). Returns the offending field's name and what was expected.
    pub fn check_link(&self) -> Result<(), (&'static str, String)> {
        if !(self.latency_jitter.is_finite() && self.latency_jitter >= 0.0) {
            return Err(("latency_jitter", format!("expected a jitter >= 0 s, got {}", self.latency_jitter)));
        }
        if !(self.command_loss.is_finite() && (0.0..1.0).contains(&self.command_loss)) {
            return Err((
                "command_loss",
                format!("expected a probability in [0, 1), got {}", self.command_loss),
            ));
        }
        Ok(())
    }

    /// The compensator settings of a trial in `scenario`: this profile's nominal values with
    /// the scenario's `[robots]` overrides (`compensate`, `nominal_latency`) applied.
    pub fn latency_params(&self, scenario: &crate::Scenario) -> sph_core::latency::LatencyParams {
        let r = &scenario.robots;
        sph_core::latency::LatencyParams {
            latency: r.nominal_latency.unwrap_or(self.nominal_latency),
            motor_tau: self.nominal_motor_tau,
            enabled: r.compensate.unwrap_or(self.compensate),
            overdrive: self.overdrive,
        }
    }

    /// Quantise a wheel-speed command as the toio firmware sees it: whole units, dead zone,
    /// limit. Without quantisation only the physical limit applies.
    pub fn quantise_wheel(&self, v: Real) -> Real {
        if !v.is_finite() {
            return 0.0;
        }
        if self.quantise_speed {
            let u = (v / self.speed_per_unit).round();
            let u = u.clamp(-(self.max_units as Real), self.max_units as Real);
            if u.abs() < self.dead_zone_units as Real { 0.0 } else { u * self.speed_per_unit }
        } else {
            v.clamp(-self.max_wheel_speed, self.max_wheel_speed)
        }
    }

    /// Quantise a measured coordinate.
    pub fn quantise_position(&self, x: Real) -> Real {
        if self.position_quantum > 0.0 {
            (x / self.position_quantum).round() * self.position_quantum
        } else {
            x
        }
    }

    /// Quantise a measured heading (result wrapped to `[-π, π)`).
    pub fn quantise_heading(&self, a: Real) -> Real {
        let q = if self.heading_quantum > 0.0 {
            (a / self.heading_quantum).round() * self.heading_quantum
        } else {
            a
        };
        sph_core::math::wrap_angle(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toio_quantisation_units_dead_zone_and_limit() {
        let p = RobotProfile::TOIO;
        let u = TOIO_SPEED_PER_UNIT;
        assert_eq!(p.quantise_wheel(7.4 * u), 0.0); // rounds to 7 < 8: dead zone
        assert_eq!(p.quantise_wheel(-7.4 * u), 0.0);
        assert!((p.quantise_wheel(8.2 * u) - 8.0 * u).abs() < 1e-7);
        assert!((p.quantise_wheel(71.3 * u) - 71.0 * u).abs() < 1e-6);
        assert!((p.quantise_wheel(1.0) - 115.0 * u).abs() < 1e-6);
        assert!((p.quantise_wheel(-1.0) + 115.0 * u).abs() < 1e-6);
        assert_eq!(p.quantise_wheel(Real::NAN), 0.0);
        let i = RobotProfile::IDEAL;
        assert_eq!(i.quantise_wheel(0.01), 0.01);
        assert!((i.quantise_wheel(1.0) - i.max_wheel_speed).abs() < 1e-7);
    }

    #[test]
    fn pose_quantisation() {
        let p = RobotProfile::TOIO;
        let x = p.quantise_position(0.4501);
        assert!(((x / MAT_UNIT) - (x / MAT_UNIT).round()).abs() < 1e-3);
        assert!((x - 0.4501).abs() <= 0.5 * MAT_UNIT + 1e-7);
        let a = p.quantise_heading(0.3);
        assert!((a.to_degrees() - 17.0).abs() < 1e-3, "{}", a.to_degrees());
        assert_eq!(RobotProfile::IDEAL.quantise_position(0.4501), 0.4501);
        assert_eq!("toio".parse::<ProfileName>().unwrap(), ProfileName::Toio);
        assert!("Toio".parse::<ProfileName>().is_err());
    }
}
