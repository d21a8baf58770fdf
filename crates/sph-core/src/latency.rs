//! Command-latency compensation: drive each robot from the pose it will have when the new
//! command takes effect, not from the stale pose it reported.
//!
//! A toio Core Cube acts on a motor command about 0.15 s after it is sent (toio SDK for
//! Unity `CubeSimulator.delay = 0.15`; the SDK's own `CubeHandle` budgets `lag = 130 ms` for
//! notification plus command latency, docs/toio-notes.md §10), and its wheels then follow the command
//! with a first-order lag (`motorTau = 0.04 s`). At a 0.1 s control cycle the heading used in
//! eq. 15 is then 1.5 cycles old; with a small effective-centre offset `d` the turn rate
//! `ω = v_lat / d` is large and the swarm oscillates (docs/paper-notes.md §4, "the real toio lagged the
//! commanded velocity").
//!
//! [`LatencyCompensated`] wraps any [`Controller`]. It keeps, per robot, the wheel commands it
//! has sent during the last `latency + 2 Δt`, and before each step predicts every robot's pose
//! at the time the new command will act: the measured pose integrated forward over the
//! configured latency with the commands still in flight, through the unicycle model of
//! [`DiffDrive::unicycle`] (optionally through a first-order motor with time constant
//! `motor_tau`). The inner controller is handed the predicted poses and is otherwise unchanged
//! (targets, contacts and the participation mask pass through). Under a motor lag its wheel
//! targets are then overdriven so the lagging wheels' mean speed over the period is the one
//! asked for ([`LatencyParams::overdrive`]); the other fields of its commands stay as they were.
//!
//! Timing model: the step at time `t_k` measures the pose at `t_k` and sends its command at
//! `t_k`; a command sent at `t_j` becomes the wheels' target at `t_j + latency` and stays so
//! until the next command becomes due (what toio and the simulator do).
//!
//! The prediction is open loop: it knows only what was sent, not what the firmware did with
//! it (speed quantisation and dead zone, a wheel blocked by an obstacle). A stalled robot is
//! therefore predicted to advance by the in-flight commands (at most `latency · V` ahead of
//! its measured pose) — but that advance is the same every cycle while the commands stay the
//! same, so the motion of the *predicted* point, which the SPH collision detector reads
//! (eq. 11), is still zero and the stall is still seen. With an honest prediction, the
//! predicted point moves between two steps by exactly the previous cycle's command, so the
//! detector's tracking gap shrinks rather than grows (tests in `tests/latency.rs`).

use alloc::vec::Vec;

use crate::controller::{Command, Controller, Observation, RobotObservation, check_out};
use crate::error::{CoreError, check};
use crate::kinematics::{DiffDrive, WheelSpeeds};
use crate::math::{Real, Vector, exp, sin_cos, wrap_angle};

/// Longest prediction piece under a motor lag, s. Each piece is integrated as an exact arc at
/// the piece's mean wheel speeds (exact mean of the first-order response), so the error is
/// second order in the piece length; 5 ms keeps it below a micrometre at toio speeds.
const MAX_PIECE: Real = 0.005;

/// Largest supported latency, in control periods (bounds the command history).
pub const MAX_LATENCY_PERIODS: Real = 1000.0;

/// What the compensator is told about the robots' command path.
///
/// These are *nominal* values, what a deployment would configure from the robot's data sheet
/// or a measurement, not the simulator's internals.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct LatencyParams {
    /// Delay from sending a command to the wheels acting on it, s (≥ 0). toio: 0.15 (toio
    /// SDK for Unity `CubeSimulator.delay`; docs/paper-notes.md §4, docs/toio-notes.md §10).
    pub latency: Real,
    /// Time constant of the wheels' first-order response to a new target, s (≥ 0, 0 = the
    /// wheels jump to the target). toio: 0.04 (toio SDK `CubeSimulator.motorTau`,
    /// `CubeHandle.MotorTau`).
    pub motor_tau: Real,
    /// Whether to predict at all; `false` hands the measured poses through unchanged.
    pub enabled: bool,
    /// Overdrive the wheel targets against the motor lag (default true; no effect when
    /// `motor_tau` is 0 or the compensator is inactive). Eq. 15 asks for wheel speeds that
    /// hold over the coming period, but a first-order motor only approaches a new target, so
    /// the robot turns and accelerates later than commanded and its heading loop rings. With
    /// this on, the target sent for each wheel is chosen so that the wheel's *mean* speed over
    /// the period in which the command acts equals the controller's, from the wheel speed
    /// predicted for the moment it starts to act: `target = (w_cmd − k w_0) / (1 − k)`,
    /// `k = (τ/Δt)(1 − e^(−Δt/τ))` (0.37 for toio at 10 Hz), then scaled into the wheel limit
    /// as eq. 15's commands are. Only a controller whose [`Controller::accepts_overdrive`] is
    /// true is overdriven (`sph-obs`); the others are sent their wheels as they are. Measured
    /// in `docs/extensions.md` §10.
    pub overdrive: bool,
}

impl Default for LatencyParams {
    fn default() -> Self {
        LatencyParams::TOIO
    }
}

impl LatencyParams {
    /// The toio Core Cube as the toio SDK for Unity models it: 0.15 s latency, τ = 0.04 s.
    pub const TOIO: LatencyParams =
        LatencyParams { latency: 0.15, motor_tau: 0.04, enabled: true, overdrive: true };

    /// No compensation.
    pub const OFF: LatencyParams =
        LatencyParams { latency: 0.0, motor_tau: 0.0, enabled: false, overdrive: false };

    /// Reject non-finite or negative values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("latency", self.latency, self.latency >= 0.0, ">= 0 s")?;
        check("motor_tau", self.motor_tau, self.motor_tau >= 0.0, ">= 0 s")
    }

    /// Whether these parameters change anything: enabled and with a positive latency (a
    /// motor lag alone does not move the time at which a command acts).
    pub fn is_active(&self) -> bool {
        self.enabled && self.latency > 0.0
    }
}

/// Per-robot prediction of the pose at the time a new command takes effect, from the
/// commands still in flight.
///
/// Used by [`LatencyCompensated`]; usable on its own by a deployment that does not go through
/// the [`Controller`] trait. Call [`predict`](Self::predict) with the measured poses, then
/// [`record`](Self::record) with the commands actually sent.
#[derive(Debug, Clone)]
pub struct LatencyPredictor {
    params: LatencyParams,
    drive: DiffDrive,
    period: Real,
    n: usize,
    /// Commands kept per robot: `floor(latency / period) + 2`.
    depth: usize,
    /// `history[m * n + i]`: robot `i`'s command sent `m + 1` periods before the next step
    /// (ring over `m`, newest at `head`).
    history: Vec<WheelSpeeds>,
    head: usize,
    /// Commands recorded so far (saturates at `depth`); older entries count as zero.
    filled: usize,
    /// Estimated wheel speeds at the time of the last `record` (motor lag only).
    wheels: Vec<WheelSpeeds>,
    /// Wheel estimates advanced to the time of the current `predict`, before `record`.
    wheels_now: Vec<WheelSpeeds>,
    /// Wheel estimates at the time the coming command starts to act (`latency` after the
    /// current `predict`); `None` for a robot that was not predicted.
    wheels_at_act: Vec<Option<WheelSpeeds>>,
    predicted: Vec<RobotObservation>,
}

impl LatencyPredictor {
    /// A predictor for `n` robots with drive model `drive` (its tread is used) stepped every
    /// `period` seconds.
    ///
    /// # Errors
    /// Invalid `params` or `period`, or a latency above [`MAX_LATENCY_PERIODS`] periods.
    pub fn new(params: LatencyParams, drive: DiffDrive, period: Real, n: usize) -> Result<Self, CoreError> {
        params.validate()?;
        drive.validate()?;
        check("period", period, period > 0.0, "> 0 s")?;
        check(
            "latency",
            params.latency,
            params.latency <= MAX_LATENCY_PERIODS * period,
            "<= 1000 control periods",
        )?;
        let depth = (params.latency / period) as usize + 2;
        Ok(LatencyPredictor {
            params,
            drive,
            period,
            n,
            depth,
            history: alloc::vec![WheelSpeeds::default(); depth * n],
            head: 0,
            filled: 0,
            wheels: alloc::vec![WheelSpeeds::default(); n],
            wheels_now: alloc::vec![WheelSpeeds::default(); n],
            wheels_at_act: alloc::vec![None; n],
            predicted: alloc::vec![RobotObservation::default(); n],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &LatencyParams {
        &self.params
    }

    /// The predicted poses of the last [`predict`](Self::predict).
    pub fn predicted(&self) -> &[RobotObservation] {
        &self.predicted
    }

    /// Robot `i`'s command sent `m + 1` periods before the coming step (zero before the first).
    fn sent(&self, m: usize, i: usize) -> WheelSpeeds {
        if m >= self.filled {
            return WheelSpeeds::default();
        }
        let slot = (self.head + self.depth - m) % self.depth;
        self.history[slot * self.n + i]
    }

    /// The intervals, relative to the coming step's time, over which each in-flight command
    /// is the wheels' target, clipped to `[from, to]`: calls `f(m, u0, u1)` in time order.
    fn for_each_segment(&self, from: Real, to: Real, mut f: impl FnMut(usize, Real, Real)) {
        let (l, dt) = (self.params.latency, self.period);
        // Command m (sent (m + 1)·Δt ago) is the target on [L − (m+1)Δt, L − mΔt); the newest
        // (m = 0) stays the target until the next command is due at u = L.
        for m in (0..self.depth).rev() {
            let start = if m + 1 == self.depth { Real::NEG_INFINITY } else { l - (m as Real + 1.0) * dt };
            let end = if m == 0 { Real::INFINITY } else { l - m as Real * dt };
            let (u0, u1) = (start.max(from), end.min(to));
            if u1 > u0 {
                f(m, u0, u1);
            }
        }
    }

    /// Predict every robot's pose `latency` seconds after `robots` was measured (now), from the
    /// commands recorded so far. Inactive robots (per `active`) keep their measured pose.
    ///
    /// # Errors
    /// A length mismatch.
    pub fn predict(
        &mut self,
        robots: &[RobotObservation],
        active: Option<&[bool]>,
    ) -> Result<&[RobotObservation], CoreError> {
        let n = self.n;
        if robots.len() != n {
            return Err(CoreError::LengthMismatch { what: "robots", got: robots.len(), expected: n });
        }
        if let Some(a) = active
            && a.len() != n
        {
            return Err(CoreError::LengthMismatch { what: "active", got: a.len(), expected: n });
        }
        let tau = self.params.motor_tau;
        for i in 0..n {
            // Advance the wheel estimate over the last period, [−Δt, 0].
            let mut w = self.wheels[i];
            if tau > 0.0 && self.filled > 0 {
                self.for_each_segment(-self.period, 0.0, |m, u0, u1| {
                    w = lag(w, self.sent(m, i), u1 - u0, tau);
                });
            }
            self.wheels_now[i] = w;
            let r = robots[i];
            if !self.params.is_active() || !active.is_none_or(|a| a[i]) {
                self.predicted[i] = r;
                self.wheels_at_act[i] = None;
                continue;
            }
            let (mut p, mut th) = (r.position, r.heading);
            self.for_each_segment(0.0, self.params.latency, |m, u0, u1| {
                let target = self.sent(m, i);
                if tau > 0.0 {
                    let pieces = ((u1 - u0) / MAX_PIECE) as usize + 1;
                    let h = (u1 - u0) / pieces as Real;
                    for _ in 0..pieces {
                        let mean = lag_mean(w, target, h, tau);
                        let (v, om) = self.drive.unicycle(mean);
                        arc(&mut p, &mut th, v, om, h);
                        w = lag(w, target, h, tau);
                    }
                } else {
                    let (v, om) = self.drive.unicycle(target);
                    arc(&mut p, &mut th, v, om, u1 - u0);
                }
            });
            self.predicted[i] = RobotObservation::new(p, wrap_angle(th));
            self.wheels_at_act[i] = Some(w);
        }
        Ok(&self.predicted)
    }

    /// Overdrive the wheel targets of `out` against the motor lag, as
    /// [`LatencyParams::overdrive`] describes, for every robot the last
    /// [`predict`](Self::predict) predicted. Does nothing when `overdrive` is off, the motor
    /// has no lag or the compensator is inactive. Call it between `predict` and
    /// [`record`](Self::record), so the prediction integrates the targets actually sent.
    ///
    /// # Errors
    /// A length mismatch.
    pub fn overdrive(&self, out: &mut [Command]) -> Result<(), CoreError> {
        check_out(out, self.n)?;
        let tau = self.params.motor_tau;
        if !(self.params.overdrive && self.params.is_active() && tau > 0.0) {
            return Ok(());
        }
        // The mean of the first-order response over one period: w̄ = T + (w_0 − T) k.
        let x = self.period / tau;
        let k = (1.0 - exp(-x)) / x;
        for (c, w0) in out.iter_mut().zip(&self.wheels_at_act) {
            if let Some(w0) = w0 {
                let t = WheelSpeeds {
                    left: (c.wheels.left - k * w0.left) / (1.0 - k),
                    right: (c.wheels.right - k * w0.right) / (1.0 - k),
                };
                c.wheels = self.drive.saturate(t);
            }
        }
        Ok(())
    }

    /// Record the commands sent at the time of the last [`predict`](Self::predict) (one per
    /// robot) and commit the motor estimate to that time.
    ///
    /// # Errors
    /// A length mismatch.
    pub fn record(&mut self, sent: &[Command]) -> Result<(), CoreError> {
        check_out(sent, self.n)?;
        self.wheels.copy_from_slice(&self.wheels_now);
        self.head = (self.head + 1) % self.depth;
        let base = self.head * self.n;
        for (h, c) in self.history[base..base + self.n].iter_mut().zip(sent) {
            *h = c.wheels;
        }
        self.filled = (self.filled + 1).min(self.depth);
        Ok(())
    }

    /// Forget every recorded command (robots at rest).
    pub fn reset(&mut self) {
        self.history.iter_mut().for_each(|w| *w = WheelSpeeds::default());
        self.wheels.iter_mut().for_each(|w| *w = WheelSpeeds::default());
        self.wheels_now.iter_mut().for_each(|w| *w = WheelSpeeds::default());
        self.head = 0;
        self.filled = 0;
    }
}

/// First-order response: wheel speeds `h` seconds after `w`, with `target` held.
#[inline]
fn lag(w: WheelSpeeds, target: WheelSpeeds, h: Real, tau: Real) -> WheelSpeeds {
    let e = exp(-h / tau);
    WheelSpeeds {
        left: target.left + (w.left - target.left) * e,
        right: target.right + (w.right - target.right) * e,
    }
}

/// Mean wheel speeds over `h` seconds of the first-order response from `w` towards `target`.
#[inline]
fn lag_mean(w: WheelSpeeds, target: WheelSpeeds, h: Real, tau: Real) -> WheelSpeeds {
    let x = h / tau;
    // (1 − e^(−x)) / x, with its series near 0.
    let k = if x < 1e-3 { 1.0 - 0.5 * x } else { (1.0 - exp(-x)) / x };
    WheelSpeeds {
        left: target.left + (w.left - target.left) * k,
        right: target.right + (w.right - target.right) * k,
    }
}

/// Exact unicycle motion over `h` seconds at forward speed `v` and turn rate `omega`: the
/// chord `v h sinc(ω h / 2)` along the mid-arc heading.
#[inline]
pub fn arc(p: &mut Vector, heading: &mut Real, v: Real, omega: Real, h: Real) {
    let half = 0.5 * omega * h;
    let (s_half, _) = sin_cos(half);
    let sinc = if half.abs() < 1e-4 { 1.0 - half * half / 6.0 } else { s_half / half };
    let (s, c) = sin_cos(*heading + half);
    *p += Vector::new(c, s) * (v * h * sinc);
    *heading += omega * h;
}

/// Any controller, driven from the poses its robots will have when its commands take effect.
///
/// See the [module docs](self). With [`LatencyParams::is_active`] false it is a transparent
/// pass-through.
pub struct LatencyCompensated<C> {
    inner: C,
    predictor: LatencyPredictor,
}

/// The compensator over a boxed controller, as the registry builds them.
pub type BoxedCompensated = LatencyCompensated<alloc::boxed::Box<dyn Controller>>;

impl<C: Controller> LatencyCompensated<C> {
    /// Wrap `inner` (its period, drive model and robot count configure the prediction).
    ///
    /// # Errors
    /// Invalid `params` (the error names the field), or the inner controller's period or
    /// drive model not usable for prediction.
    pub fn new(inner: C, params: LatencyParams) -> Result<Self, CoreError> {
        let predictor = LatencyPredictor::new(params, *inner.drive(), inner.period(), inner.robot_count())?;
        Ok(LatencyCompensated { inner, predictor })
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped controller, mutably (changing its period or robot count is not supported).
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// Unwrap.
    pub fn into_inner(self) -> C {
        self.inner
    }

    /// The parameters.
    pub fn params(&self) -> &LatencyParams {
        self.predictor.params()
    }

    /// The poses handed to the inner controller in the last step.
    pub fn predicted_poses(&self) -> &[RobotObservation] {
        self.predictor.predicted()
    }
}

/// Wrap a boxed controller when `params` is active; return it unchanged otherwise.
///
/// # Errors
/// As [`LatencyCompensated::new`].
pub fn compensate(
    inner: alloc::boxed::Box<dyn Controller>,
    params: LatencyParams,
) -> Result<alloc::boxed::Box<dyn Controller>, CoreError> {
    params.validate()?;
    if params.is_active() {
        Ok(alloc::boxed::Box::new(LatencyCompensated::new(inner, params)?))
    } else {
        Ok(inner)
    }
}

impl<C: Controller> Controller for LatencyCompensated<C> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn robot_count(&self) -> usize {
        self.inner.robot_count()
    }
    fn period(&self) -> Real {
        self.inner.period()
    }
    fn drive(&self) -> &DiffDrive {
        self.inner.drive()
    }
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        if !self.predictor.params().is_active() {
            return self.inner.step(obs, out);
        }
        let n = self.inner.robot_count();
        obs.validate(n)?;
        check_out(out, n)?;
        let predicted = self.predictor.predict(obs.robots, obs.active)?;
        let o = Observation { robots: predicted, measured: Some(obs.measured_poses()), ..*obs };
        self.inner.step(&o, out)?;
        if self.inner.accepts_overdrive() {
            self.predictor.overdrive(out)?;
        }
        self.predictor.record(out)
    }
    fn collision_points(&self) -> &[Vector] {
        self.inner.collision_points()
    }
    fn uses_contacts(&self) -> bool {
        self.inner.uses_contacts()
    }
    fn accepts_overdrive(&self) -> bool {
        self.inner.accepts_overdrive()
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.predictor.reset();
    }
}
