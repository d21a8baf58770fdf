//! The latency compensator: prediction against an independent integration of the in-flight
//! commands, pass-through, state on error, and what the SPH detector sees through it.

use sph_core::latency::{LatencyCompensated, LatencyParams};
use sph_core::latency::{LatencyPredictor, compensate};
use sph_core::prelude::*;

const DT: Real = 0.1;

fn ws(left: Real, right: Real) -> WheelSpeeds {
    WheelSpeeds { left, right }
}

fn cmd(w: WheelSpeeds) -> Command {
    Command { wheels: w, ..Command::default() }
}

/// Reference: integrate the unicycle with explicit Euler at 10 µs from `t0` to `t0 + h` (f64),
/// the wheels' target at time `t` being the last command sent at or before `t − latency`,
/// and the wheels following it with a first-order lag `tau` from the state `w0` at `t0`.
/// `sent[j]` was sent at `j·DT`. Returns the pose and the wheels at the end.
#[allow(clippy::too_many_arguments)]
fn reference(
    sent: &[WheelSpeeds],
    latency: f64,
    tau: f64,
    t0: f64,
    h: f64,
    pose: (f64, f64, f64),
    w0: (f64, f64),
    tread: f64,
) -> ((f64, f64, f64), (f64, f64)) {
    let (mut x, mut y, mut th) = pose;
    let (mut wl, mut wr) = w0;
    let step = 1e-5;
    let steps = (h / step).round() as usize;
    for k in 0..steps {
        let t = t0 + (k as f64 + 0.5) * step;
        let j = ((t - latency) / DT as f64).floor();
        let target = if j < 0.0 {
            (0.0, 0.0)
        } else {
            let c = sent[(j as usize).min(sent.len() - 1)];
            (c.left as f64, c.right as f64)
        };
        if tau > 0.0 {
            let a = 1.0 - (-step / tau).exp();
            wl += (target.0 - wl) * a;
            wr += (target.1 - wr) * a;
        } else {
            (wl, wr) = target;
        }
        let v = 0.5 * (wl + wr);
        let om = (wr - wl) / tread;
        x += v * th.cos() * step;
        y += v * th.sin() * step;
        th += om * step;
    }
    ((x, y, th), (wl, wr))
}

fn wiggly_commands(k: usize) -> Vec<WheelSpeeds> {
    (0..k)
        .map(|j| {
            let s = j as Real;
            ws(0.15 + 0.12 * (0.9 * s).sin(), 0.12 - 0.15 * (1.3 * s).cos())
        })
        .collect()
}

fn check_prediction(latency: Real, tau: Real, tol_pos: f64) {
    let drive = DiffDrive::TOIO;
    let params = LatencyParams { latency, motor_tau: tau, enabled: true, overdrive: false };
    let mut pred = LatencyPredictor::new(params, drive, DT, 1).unwrap();
    let sent = wiggly_commands(12);
    let (l, t) = (latency as f64, tau as f64);
    // The "measured" pose at every step comes from the reference integration of the past.
    let mut pose = (0.3f64, 0.4f64, 0.7f64);
    let mut wheels = (0.0, 0.0);
    let mut moved: f64 = 0.0;
    for (k, c) in sent.iter().enumerate() {
        let t0 = k as f64 * DT as f64;
        let measured = [RobotObservation::new(Vector::new(pose.0 as Real, pose.1 as Real), pose.2 as Real)];
        let p = pred.predict(&measured, None).unwrap()[0];
        // Over [t0, t0 + latency] only the commands sent before t0 act.
        let truth = if k == 0 { pose } else { reference(&sent[..k], l, t, t0, l, pose, wheels, 0.0266).0 };
        let err = ((p.position.x as f64 - truth.0).powi(2) + (p.position.y as f64 - truth.1).powi(2)).sqrt();
        let dth = sph_core::math::wrap_angle((p.heading as f64 - truth.2) as Real).abs();
        moved = moved.max(((truth.0 - pose.0).powi(2) + (truth.1 - pose.1).powi(2)).sqrt());
        assert!(err < tol_pos, "latency {latency}, τ {tau}, step {k}: position error {err} m");
        assert!(dth < 2e-3, "latency {latency}, τ {tau}, step {k}: heading error {dth} rad");
        pred.record(&[cmd(*c)]).unwrap();
        // Advance the "true" robot one period with everything sent so far.
        (pose, wheels) = reference(&sent[..=k], l, t, t0, DT as f64, pose, wheels, 0.0266);
    }
    // The horizon is not trivial: the prediction had to move the pose.
    assert!(moved > 0.1 * l * 0.1, "latency {latency}: truth moved only {moved} m");
}

#[test]
fn prediction_matches_exact_integration_of_in_flight_commands() {
    // Latency 1.5 periods (toio), a whole number of periods, less than one period.
    for latency in [0.15, 0.2, 0.03] {
        check_prediction(latency, 0.0, 5e-5);
        check_prediction(latency, 0.04, 5e-5);
    }
}

/// Reference mean wheel speeds over `[from, to]` (s) of a wheel started at rest at 0 that
/// follows, with a first-order lag `tau`, the last of `sent` (sent at `j·DT`) sent at or
/// before `t − latency` (explicit Euler at 1 µs, f64).
fn mean_wheels(sent: &[WheelSpeeds], latency: f64, tau: f64, from: f64, to: f64) -> (f64, f64) {
    let step = 1e-6;
    let (mut wl, mut wr, mut sl, mut sr) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..(to / step).round() as usize {
        let t = (k as f64 + 0.5) * step;
        let j = ((t - latency) / DT as f64).floor();
        let (tl, tr) = if j < 0.0 {
            (0.0, 0.0)
        } else {
            let c = sent[(j as usize).min(sent.len() - 1)];
            (c.left as f64, c.right as f64)
        };
        let a = 1.0 - (-step / tau).exp();
        wl += (tl - wl) * a;
        wr += (tr - wr) * a;
        if t >= from {
            sl += wl * step;
            sr += wr * step;
        }
    }
    (sl / (to - from), sr / (to - from))
}

#[test]
fn overdrive_makes_the_mean_wheel_speed_over_the_acting_period_the_command() {
    // toio: latency 0.15 s, τ = 0.04 s. The asked-for wheel speeds stay inside the wheel
    // limit after overdrive (the largest step is 0.12 m/s: 0.12 / (1 − 0.37) < 0.32 − 0.15).
    let (latency, tau) = (0.15, 0.04);
    let asked = [ws(0.1, 0.1), ws(0.15, 0.05), ws(0.05, 0.15), ws(0.12, 0.12), ws(0.0, 0.0), ws(-0.05, 0.05)];
    let run = |overdrive: bool| {
        let params = LatencyParams { latency, motor_tau: tau, enabled: true, overdrive };
        let mut pred = LatencyPredictor::new(params, DiffDrive::TOIO, DT, 1).unwrap();
        let here = [RobotObservation::new(Vector::new(0.3, 0.3), 0.0)];
        let mut sent = Vec::new();
        for w in asked {
            pred.predict(&here, None).unwrap();
            let mut out = [cmd(w)];
            pred.overdrive(&mut out).unwrap();
            pred.record(&out).unwrap();
            sent.push(out[0].wheels);
        }
        sent
    };
    let sent = run(true);
    for (j, w) in asked.iter().enumerate() {
        // Command j acts on [j·Δt + L, (j + 1)·Δt + L).
        let from = j as f64 * DT as f64 + latency as f64;
        let (ml, mr) = mean_wheels(&sent, latency as f64, tau as f64, from, from + DT as f64);
        assert!(
            (ml - w.left as f64).abs() < 1e-4 && (mr - w.right as f64).abs() < 1e-4,
            "command {j}: mean ({ml}, {mr}) for {w:?}"
        );
    }
    // Without it the wheels lag behind: the first command's mean is 37 % short.
    let plain = run(false);
    assert_eq!(plain, asked.to_vec());
    let (ml, _) = mean_wheels(&plain, latency as f64, tau as f64, 0.15, 0.25);
    assert!((ml - 0.1 * (1.0 - 0.367)).abs() < 1e-3, "mean {ml}");
}

#[test]
fn overdrive_keeps_the_wheel_limit_and_leaves_unpredicted_robots_alone() {
    let params = LatencyParams { latency: 0.15, motor_tau: 0.04, enabled: true, overdrive: true };
    let mut pred = LatencyPredictor::new(params, DiffDrive::TOIO, DT, 2).unwrap();
    let here = [
        RobotObservation::new(Vector::new(0.1, 0.1), 0.0),
        RobotObservation::new(Vector::new(0.3, 0.1), 0.0),
    ];
    pred.predict(&here, Some(&[true, false])).unwrap();
    let full = ws(0.3, 0.2);
    let mut out = [cmd(full), cmd(full)];
    pred.overdrive(&mut out).unwrap();
    let limit = DiffDrive::TOIO.max_wheel_speed;
    let w = out[0].wheels;
    assert!((w.left - limit).abs() < 1e-6 && w.right < w.left && w.right > full.right, "{w:?}");
    // From rest the targets are 1/(1 − k) of the command, scaled into the limit with their
    // ratio kept, as eq. 15's saturation keeps it.
    assert!((w.right / w.left - 2.0 / 3.0).abs() < 1e-5, "{w:?}");
    assert_eq!(out[1].wheels, full, "a robot the prediction skipped is sent what it asked for");
    assert!(pred.overdrive(&mut [cmd(full)]).is_err(), "length mismatch");
}

#[test]
fn prediction_moves_the_pose_by_the_in_flight_commands() {
    // Straight at 0.2 m/s for two cycles, latency 0.15 s: the robot will be 3 cm further on.
    let params = LatencyParams { latency: 0.15, motor_tau: 0.0, enabled: true, overdrive: false };
    let mut pred = LatencyPredictor::new(params, DiffDrive::TOIO, DT, 1).unwrap();
    let here = [RobotObservation::new(Vector::new(0.1, 0.2), 0.0)];
    assert_eq!(pred.predict(&here, None).unwrap()[0], here[0], "nothing sent yet");
    pred.record(&[cmd(ws(0.2, 0.2))]).unwrap();
    pred.predict(&here, None).unwrap();
    pred.record(&[cmd(ws(0.2, 0.2))]).unwrap();
    let p = pred.predict(&here, None).unwrap()[0];
    assert!((p.position - Vector::new(0.13, 0.2)).norm() < 1e-6, "{p:?}");
    // A pure turn: heading advances by ω · latency.
    let mut pred = LatencyPredictor::new(params, DiffDrive::TOIO, DT, 1).unwrap();
    for _ in 0..3 {
        pred.predict(&here, None).unwrap();
        pred.record(&[cmd(ws(-0.0266, 0.0266))]).unwrap(); // ω = 2 rad/s
    }
    let p = pred.predict(&here, None).unwrap()[0];
    assert!((p.heading - 0.3).abs() < 1e-5 && (p.position - here[0].position).norm() < 1e-7, "{p:?}");
}

/// Commands a fixed velocity for the effective centre and records what it was shown.
struct Fixed {
    drive: DiffDrive,
    v: Vector,
    seen: Vec<RobotObservation>,
}

impl Controller for Fixed {
    fn name(&self) -> &'static str {
        "fixed"
    }
    fn robot_count(&self) -> usize {
        1
    }
    fn period(&self) -> Real {
        DT
    }
    fn drive(&self) -> &DiffDrive {
        &self.drive
    }
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        obs.validate(1)?;
        self.seen.push(obs.robots[0]);
        out[0] = self.drive.command(obs.robots[0].heading, self.v);
        Ok(())
    }
    fn reset(&mut self) {
        self.seen.clear();
    }
}

#[test]
fn disabled_or_zero_latency_is_a_pass_through() {
    for params in
        [LatencyParams::OFF, LatencyParams { latency: 0.0, motor_tau: 0.04, enabled: true, overdrive: true }]
    {
        let inner = Fixed { drive: DiffDrive::TOIO, v: Vector::new(0.1, 0.0), seen: vec![] };
        let mut c = LatencyCompensated::new(inner, params).unwrap();
        let r = [RobotObservation::new(Vector::new(0.2, 0.3), 1.0)];
        let mut out = [Command::default()];
        for _ in 0..3 {
            c.step(&Observation::new(&r, Targets::Single(Vector::zeros())), &mut out).unwrap();
        }
        assert!(c.inner().seen.iter().all(|s| *s == r[0]));
    }
}

#[test]
fn invalid_parameters_name_the_field() {
    let inner = || Fixed { drive: DiffDrive::TOIO, v: Vector::zeros(), seen: vec![] };
    let e = LatencyCompensated::new(inner(), LatencyParams { latency: -0.1, ..LatencyParams::TOIO });
    assert!(matches!(e, Err(CoreError::InvalidParameter { field: "latency", .. })));
    let e = LatencyCompensated::new(inner(), LatencyParams { motor_tau: Real::NAN, ..LatencyParams::TOIO });
    assert!(matches!(e, Err(CoreError::InvalidParameter { field: "motor_tau", .. })));
    let e = LatencyCompensated::new(inner(), LatencyParams { latency: 1e9, ..LatencyParams::TOIO });
    assert!(matches!(e, Err(CoreError::InvalidParameter { field: "latency", .. })));
}

#[test]
fn errors_leave_the_history_unchanged_and_reset_clears_it() {
    let inner = Fixed { drive: DiffDrive::TOIO, v: Vector::new(0.2, 0.0), seen: vec![] };
    let mut c =
        LatencyCompensated::new(inner, LatencyParams { motor_tau: 0.0, ..LatencyParams::TOIO }).unwrap();
    let r = [RobotObservation::new(Vector::new(0.2, 0.3), 0.0)];
    let obs = || Observation::new(&r, Targets::Single(Vector::zeros()));
    let mut out = [Command::default()];
    c.step(&obs(), &mut out).unwrap();
    let bad = [RobotObservation::new(Vector::new(Real::NAN, 0.3), 0.0)];
    assert!(c.step(&Observation::new(&bad, Targets::Single(Vector::zeros())), &mut out).is_err());
    assert!(c.step(&obs(), &mut [Command::default(); 2]).is_err());
    c.step(&obs(), &mut out).unwrap();
    // One command in flight, acting over the last 0.1 s of the 0.15 s horizon: 2 cm ahead
    // (an erroneous step would have put a second command in flight, 3 cm).
    let seen = c.inner().seen.last().copied().unwrap();
    assert!((seen.position.x - 0.22).abs() < 1e-5, "{seen:?}");
    c.reset();
    c.step(&obs(), &mut out).unwrap();
    assert_eq!(c.predicted_poses()[0], r[0]);
}

#[test]
fn boxed_form_wraps_registry_controllers() {
    let inner: Box<dyn Controller> = Box::new(SphController::new(SphParams::default(), 2).unwrap());
    let mut c = compensate(inner, LatencyParams::TOIO).unwrap();
    assert_eq!(c.name(), "sph-obs");
    assert_eq!(c.robot_count(), 2);
    let r = [
        RobotObservation::new(Vector::new(0.1, 0.4), 0.0),
        RobotObservation::new(Vector::new(0.1, 0.5), 0.0),
    ];
    let mut out = [Command::default(); 2];
    c.step(&Observation::new(&r, Targets::Single(Vector::new(0.7, 0.45))), &mut out).unwrap();
    let off: Box<dyn Controller> = Box::new(SphController::new(SphParams::default(), 2).unwrap());
    assert!(compensate(off, LatencyParams { latency: -1.0, ..LatencyParams::TOIO }).is_err());
}

/// A one-robot plant with latency: commands act `lat_cycles` cycles after they are sent
/// (whole cycles, no motor lag), the robot moves by its wheels, and optionally stops at a
/// wall `x ≤ wall`.
struct Plant {
    drive: DiffDrive,
    pending: Vec<WheelSpeeds>,
    pose: (Vector, Real),
    wall: Option<Real>,
}

impl Plant {
    fn advance(&mut self, sent: WheelSpeeds, lat_cycles: usize) {
        self.pending.push(sent);
        let w = if self.pending.len() > lat_cycles {
            self.pending[self.pending.len() - 1 - lat_cycles]
        } else {
            WheelSpeeds::default()
        };
        let (v, om) = self.drive.unicycle(w);
        let (mut p, mut th) = self.pose;
        sph_core::latency::arc(&mut p, &mut th, v, om, DT);
        if let Some(x) = self.wall {
            p.x = p.x.min(x);
        }
        self.pose = (p, th);
    }
}

/// Run the SPH controller with its detector on one robot through the plant; returns the
/// collision points and the largest x reached. The robot starts facing away from the goal
/// (heading 2.5 rad), so it must turn hard first: ω = v_lat / d.
fn run_sph(compensated: bool, wall: Option<Real>, cycles: usize) -> (Vec<Vector>, Real) {
    let params = SphParams::default();
    let drive = params.drive;
    let inner = SphController::new(params, 1).unwrap();
    let lat = LatencyParams { latency: 0.2, motor_tau: 0.0, enabled: compensated, overdrive: true };
    let mut c = LatencyCompensated::new(inner, lat).unwrap();
    let mut plant = Plant { drive, pending: vec![], pose: (Vector::new(0.1, 0.45), 2.5), wall };
    let goal = Vector::new(0.8, 0.45);
    let mut out = [Command::default()];
    let mut xmax: Real = 0.0;
    for _ in 0..cycles {
        let r = [RobotObservation::new(plant.pose.0, plant.pose.1)];
        c.step(&Observation::new(&r, Targets::Single(goal)), &mut out).unwrap();
        plant.advance(out[0].wheels, 2);
        xmax = xmax.max(plant.pose.0.x);
    }
    (c.collision_points().to_vec(), xmax)
}

#[test]
fn compensation_creates_no_false_detections_in_free_space() {
    // Free run to the goal through a plant with 0.2 s latency.
    let (points, xmax) = run_sph(true, None, 100);
    assert!(points.is_empty(), "false detections with compensation: {points:?}");
    assert!(xmax > 0.6, "did not get going: {xmax}");
}

#[test]
fn without_compensation_the_same_run_misbehaves() {
    // The counterpart of the test above: the plant's latency matters to the detector.
    // Measured: 36 spurious points and the robot still near its start after 10 s.
    let (points, xmax) = run_sph(false, None, 100);
    assert!(!points.is_empty(), "latency had no effect: xmax {xmax}");
}

#[test]
fn compensation_does_not_hide_a_real_stall() {
    // A wall at x = 0.3 on the way: the robot stops there; the detector must still fire.
    let (points, xmax) = run_sph(true, Some(0.3), 60);
    assert!(xmax <= 0.3 + 1e-6);
    assert!(!points.is_empty(), "stall hidden by the prediction");
    // Each point is the predicted effective centre: at most the in-flight commands (0.2 s at
    // ≤ 0.2 m/s) past the robot's true effective centre (wall + d).
    let d = SphParams::default().drive.offset;
    for p in &points {
        assert!(p.x > 0.3 - 0.02 && p.x < 0.3 + d + 0.04 + 1e-4, "point far from the wall: {p:?}");
    }
}
