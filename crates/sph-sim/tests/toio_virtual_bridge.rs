//! The whole real-robot loop on virtual cubes: controller → codec → link → cube →
//! notifications → controller, on virtual time.

use core::sync::atomic::AtomicBool;
use core::time::Duration;

use sph_core::latency::{LatencyParams, compensate};
use sph_core::link_rule;
use sph_core::registry::{ControllerKind, ControllerParams, build_controller};
use sph_sim::Scenario;
use sph_sim::formation::FormationRun;
use sph_sim::toio::{self, VirtualCube, VirtualField, VirtualOptions};
use sph_toio::bridge::{self, BridgeConfig, BridgeError, EventKind, Outcome};
use sph_toio::failsafe::InactiveReason;
use sph_toio::mat::{Mat, MatFrame, YAxis};
use sph_toio::protocol::{Characteristic, CubeCommand, MotorCommand};

const FRAME: MatFrame = MatFrame::new(Mat::DEVELOPER, YAxis::Up);

/// A registry controller behind sph-core's latency compensator, tuned to the virtual link's
/// 30 ms each way plus a substep of sampling (77 ms), as `sph-swarm toio run` does.
fn controller(kind: ControllerKind, n: usize, seed: u64) -> Box<dyn sph_core::controller::Controller> {
    let c = build_controller(kind, &ControllerParams::defaults_for(kind), n, seed).expect("controller");
    let params = LatencyParams { latency: 0.077, motor_tau: 0.04, enabled: true, overdrive: true };
    compensate(c, params).expect("compensator")
}

fn run_blocking(
    c: &mut dyn sph_core::controller::Controller,
    cubes: &mut [VirtualCube],
    field: &mut VirtualField,
    cfg: &BridgeConfig,
) -> bridge::BridgeReport {
    let stop = AtomicBool::new(false);
    bridge::block_on(bridge::run(c, cubes, field, cfg, &stop)).expect("runtime").expect("bridge")
}

/// `scenario` on virtual cubes over the Table II link (30 ± 20 ms, 5 % lost), seed `seed`,
/// with a compensated `sph-obs` for its robots.
fn ble_run(
    scenario: &Scenario,
    seed: u64,
) -> (VirtualField, Vec<VirtualCube>, Box<dyn sph_core::controller::Controller>) {
    let (field, cubes) =
        VirtualField::placed(scenario, FRAME, seed, &VirtualOptions::toio_ble(seed)).expect("field");
    (field, cubes, controller(ControllerKind::SphObs, scenario.robots.count, seed))
}

/// [`bridge::run_with_targets`] to completion on the current thread.
fn run_with_plan_blocking(
    c: &mut dyn sph_core::controller::Controller,
    cubes: &mut [VirtualCube],
    field: &mut VirtualField,
    cfg: &BridgeConfig,
    plan: &mut FormationRun,
) -> Result<bridge::BridgeReport, BridgeError> {
    let stop = AtomicBool::new(false);
    bridge::block_on(bridge::run_with_targets(c, cubes, field, cfg, plan, &stop)).expect("runtime")
}

/// A real-robot field, sph-obs, 8 virtual cubes with 30 ± 20 ms and 5 % loss: the swarm
/// reaches the goal, every motor write decodes as motor control with duration within the
/// speed limit, and every cube is stopped at the end.
#[test]
fn sph_obs_reaches_the_goal_through_virtual_cubes() {
    let scenario = Scenario::builtin("real_dense_pillar").expect("scenario");
    let seed = 0;
    let (mut field, mut cubes, mut c) = ble_run(&scenario, seed);
    let mut cfg = toio::bridge_config(&scenario, FRAME);
    cfg.speed_limit = 0.2;
    let report = run_blocking(c.as_mut(), &mut cubes, &mut field, &cfg);
    assert_eq!(report.outcome, Outcome::Success, "{:?}", report.time_to_goal);
    let t = report.time_to_goal.expect("time");
    assert!(t > Duration::from_secs(3) && t < Duration::from_secs(100), "{t:?}");
    assert!(report.all_stopped());
    let limit_units = sph_toio::speed::SpeedConverter::new(0.2).expect("limit").max_units() as i16;
    for i in 0..8 {
        let writes = field.writes(i);
        assert!(writes.len() as u64 >= report.cycles, "cube {i}: {} writes", writes.len());
        let mut motors = 0;
        for w in &writes {
            assert_eq!(w.characteristic, Characteristic::Motor);
            match &w.command {
                Some(CubeCommand::Motor(MotorCommand::ControlWithDuration(m))) => {
                    motors += 1;
                    assert!(m.left.abs() <= limit_units && m.right.abs() <= limit_units, "{m:?}");
                    assert_eq!(m.duration, 25, "250 ms failsafe duration");
                }
                Some(c) if *c == CubeCommand::STOP => {}
                other => panic!("cube {i}: unexpected write {other:?}"),
            }
        }
        assert!(motors > 30, "cube {i} got {motors} motor commands");
        // The last write is the final stop, byte for byte.
        assert_eq!(
            writes.last().map(|w| w.bytes.as_slice()),
            Some(&[0x01, 0x01, 0x01, 0, 0x02, 0x01, 0][..])
        );
        let stats = field.stats(i);
        assert!(stats.positions_lost > 0 && stats.positions_lost < stats.positions_sent / 5, "{stats:?}");
        // Measured and true final positions agree within a few mat units plus latency drift.
        let (p, _) = field.true_pose(i);
        let m = report.final_positions[i].expect("seen");
        assert!((p.x - m[0]).hypot(p.y - m[1]) < 0.02, "cube {i}: true {p:?} measured {m:?}");
        // ... and inside the goal disc.
        let g = scenario.goal.point;
        assert!((p.x - g[0]).hypot(p.y - g[1]) < scenario.goal.radius + 0.01);
    }
    let rec = toio::trial_record(&report, seed, Some(&field.ground_truth()), None);
    assert!(rec.success && rec.valid);
    assert_eq!(rec.trajectory.as_ref().map(|t| t.len() as u64), Some(report.cycles + 1));
}

/// A formation through the bridge: `formation_toio_8` on 8 virtual cubes, with the scenario's
/// [`FormationRun`] as the bridge's per-robot targets. Each cube is sent to its own target
/// (the assignment is the simulator's, solved on the first measured positions), the run ends
/// when the evaluator sees the ring complete, and every cube's true body centre then stands
/// within the tolerance (plus the 1 mm of a mat unit) of its target.
#[test]
fn a_formation_is_formed_through_virtual_cubes() {
    let scenario = Scenario::builtin("formation_toio_8").expect("scenario");
    let seed = 0;
    let (mut field, mut cubes, mut c) = ble_run(&scenario, seed);
    let cfg = toio::bridge_config(&scenario, FRAME);
    let mut plan = FormationRun::new(&scenario).expect("formation");
    let report = run_with_plan_blocking(c.as_mut(), &mut cubes, &mut field, &cfg, &mut plan).expect("bridge");
    assert_eq!(report.outcome, Outcome::Success);
    assert!(report.all_stopped());
    let mut assigned = plan.assignment().to_vec();
    assigned.sort_unstable();
    assert_eq!(assigned, (0..8).collect::<Vec<_>>(), "one target per cube");
    let tolerance = scenario.formation.as_ref().expect("formation").tolerance;
    for (i, t) in plan.assigned().iter().enumerate() {
        let (p, _) = field.true_pose(i);
        assert!((p - t).norm() < tolerance + 0.0015, "cube {i} at {p:?}, target {t:?}");
    }
    let rec = toio::trial_record(&report, seed, Some(&field.ground_truth()), Some(&plan));
    let f = rec.formation.expect("formation metrics");
    assert!(rec.success && f.occupancy >= 0.95, "{f:?}");

    // A plan for another number of robots is refused before anything moves.
    let ring = Scenario::builtin("formation_ring_pillar").expect("scenario");
    let mut other = FormationRun::new(&ring).expect("formation");
    let (mut field, mut cubes, mut c) = ble_run(&scenario, seed);
    let err = run_with_plan_blocking(c.as_mut(), &mut cubes, &mut field, &cfg, &mut other).unwrap_err();
    assert_eq!(err, BridgeError::TargetCount { targets: 20, links: 8 });
    assert!(field.writes(0).is_empty());
}

/// Same seed, same everything: virtual time makes runs reproducible.
#[test]
fn runs_are_deterministic_for_a_seed() {
    let mut scenario = Scenario::builtin("real_pocket_maze").expect("scenario");
    scenario.time_limit = 5.0;
    let go = || {
        let (mut field, mut cubes) =
            VirtualField::placed(&scenario, FRAME, 4, &VirtualOptions::toio_ble(4)).expect("field");
        let mut c = controller(ControllerKind::SphObs, 8, 4);
        let cfg = toio::bridge_config(&scenario, FRAME);
        let r = run_blocking(c.as_mut(), &mut cubes, &mut field, &cfg);
        (r.final_positions, r.path_length, field.writes(3).len(), field.ground_truth().positions)
    };
    let a = go();
    assert_eq!(a, go());
    assert_eq!(a.2, 51, "50 cycles of commands plus the final stop");
}

/// The fault run: cube 2 disconnects at 3 s and comes back at 6 s. It is held out and stopped;
/// the others keep receiving motor commands the whole time; the trial still completes.
#[test]
fn a_cube_that_drops_out_is_stopped_and_the_rest_carry_on() {
    let scenario = Scenario::builtin("real_dense_pillar").expect("scenario");
    let seed = 2;
    let (field, mut cubes) =
        VirtualField::placed(&scenario, FRAME, seed, &VirtualOptions::toio_ble(seed)).expect("field");
    let mut c = controller(ControllerKind::SphObs, 8, seed);
    let cfg = toio::bridge_config(&scenario, FRAME);
    let stop = AtomicBool::new(false);

    struct FaultClock {
        field: VirtualField,
        drop_at: Duration,
        back_at: Duration,
        /// Cube 2's wheel speeds 500 ms after the drop (its last command lasts 250 ms, and the
        /// motor lag τ = 40 ms).
        probe: Option<sph_core::kinematics::WheelSpeeds>,
    }
    impl bridge::BridgeClock for FaultClock {
        fn now(&self) -> Duration {
            self.field.now()
        }
        async fn wait_until(&mut self, t: Duration) {
            let probe_at = self.drop_at + Duration::from_millis(500);
            for (at, what) in [(self.drop_at, 0), (probe_at, 1), (self.back_at, 2)] {
                if self.field.now() < at && t >= at {
                    self.field.advance_to(at);
                    match what {
                        0 => self.field.disconnect(2),
                        1 => self.probe = self.field.wheel_speeds(2),
                        _ => self.field.reconnect(2),
                    }
                }
            }
            self.field.advance_to(t);
        }
    }
    let drop_t = Duration::from_secs(3);
    let back_t = Duration::from_secs(6);
    let mut clock = FaultClock { field: field.clone(), drop_at: drop_t, back_at: back_t, probe: None };
    let r = bridge::block_on(bridge::run(c.as_mut(), &mut cubes, &mut clock, &cfg, &stop))
        .expect("runtime")
        .expect("bridge");
    assert!(r.outcome == Outcome::Success || r.outcome == Outcome::TimeLimit, "{:?}", r.outcome);
    assert!(r.all_stopped(), "{:?}", r.cubes);
    // The motor-with-duration failsafe: the cube stopped by itself with the link down.
    let w = clock.probe.expect("probed");
    assert!(w.left.abs() < 2e-3 && w.right.abs() < 2e-3, "still driving with the link down: {w:?}");

    // Cube 2 went down, was deactivated for the link, came back, was stopped, reactivated.
    let ev: Vec<EventKind> = r.events.iter().filter(|e| e.cube == 2).map(|e| e.kind).collect();
    let pos = |k: EventKind| ev.iter().position(|&e| e == k);
    let down = pos(EventKind::LinkDown).expect("link down");
    assert_eq!(ev.get(down + 1), Some(&EventKind::Deactivated(InactiveReason::LinkDown)), "{ev:?}");
    let up = pos(EventKind::LinkUp).expect("link up");
    assert!(up > down);
    assert_eq!(ev.get(up + 1), Some(&EventKind::StopSent), "the stop goes first after the reconnect: {ev:?}");
    assert!(ev[up..].contains(&EventKind::Activated), "{ev:?}");
    let down_ms = r.events.iter().find(|e| e.cube == 2 && e.kind == EventKind::LinkDown).map(|e| e.t_ms);
    assert_eq!(down_ms, Some(3000), "noticed in the cycle of the drop");

    // The bytes cube 2 received: nothing while down, then the stop, byte for byte.
    let w2 = field.writes(2);
    assert!(w2.iter().all(|w| w.at <= drop_t || w.at >= back_t), "no write got through while down");
    let first_back = w2.iter().find(|w| w.at >= back_t).expect("a write after the reconnect");
    assert_eq!(first_back.bytes, vec![0x01, 0x01, 0x01, 0x00, 0x02, 0x01, 0x00]);

    // Every other cube received a motor command every cycle while cube 2 was down.
    for i in (0..8).filter(|&i| i != 2) {
        let during = field
            .writes(i)
            .into_iter()
            .filter(|w| w.at > drop_t && w.at < back_t)
            .filter(|w| matches!(w.command, Some(CubeCommand::Motor(MotorCommand::ControlWithDuration(_)))))
            .count();
        assert!(during >= 29, "cube {i} got {during} motor commands in the 3 s cube 2 was down");
    }
}

/// One Table II trial of sph-obs with the scenario's own controller parameters and the
/// detector tolerance of the link rule (`sph_core::link_rule`, as `sph-swarm toio run` builds
/// them) on the Table II link (30 ms ± 20 ms, 5 % lost), compensated at the rule's 77 ms;
/// `set_b` keeps set B's detector (threshold 2.0, ζ 0.3) instead.
fn table_ii_trial(field_name: &str, seed: u64, set_b: bool, time_limit: Option<f32>) -> bridge::BridgeReport {
    use sph_sim::ControllerFactory as _;
    let mut scenario = Scenario::builtin(field_name).expect("scenario");
    if let Some(t) = time_limit {
        scenario.time_limit = t;
    }
    let mut spec =
        sph_sim::ControllerSpec::for_scenario(ControllerKind::SphObs, &scenario, field_name).expect("spec");
    let compensation_ms = link_rule::compensation_ms(30.0, 20.0);
    if !set_b {
        spec.apply_link_rule(&scenario, 0.020, compensation_ms / 1000.0).expect("link rule");
    }
    let c = spec.build(scenario.robots.count, seed).expect("controller");
    let params = LatencyParams {
        latency: (compensation_ms / 1000.0) as f32,
        motor_tau: 0.04,
        enabled: true,
        overdrive: true,
    };
    let mut c = compensate(c, params).expect("compensator");
    let (mut field, mut cubes) =
        VirtualField::placed(&scenario, FRAME, seed, &VirtualOptions::toio_ble(seed)).expect("field");
    let cfg = toio::bridge_config(&scenario, FRAME);
    run_blocking(c.as_mut(), &mut cubes, &mut field, &cfg)
}

/// Issue #5 (Table II through virtual cubes): with the link rule's detector tolerance at the
/// Table II link (ζ = 0.4, I_thr = 3, also what the simulator's toio profile gets) sph-obs
/// reaches the goal on the Dense pillar on seeds 0–5 with far fewer false detections than set
/// B's detector (ζ = 0.3, I_thr = 2) under the link's latency and jitter. Before routing
/// (docs/extensions.md §9) set B failed on seed 0; now both succeed, and set B records more
/// than twice the points (measured 154 against 68 over the six seeds).
#[test]
fn table_ii_dense_pillar_needs_the_link_rule_detector() {
    let scenario = Scenario::builtin("real_dense_pillar").expect("scenario");
    let spec = |set_b: bool| {
        let mut s =
            sph_sim::ControllerSpec::for_scenario(ControllerKind::SphObs, &scenario, "real_dense_pillar")
                .expect("spec");
        if !set_b {
            s.apply_link_rule(&scenario, 0.020, 0.077).expect("link rule");
        }
        let ControllerParams::Sph(p) = s.params else { panic!("not an SPH controller") };
        (p.detector.zeta, p.detector.threshold)
    };
    // The field ships set B; the rule gives ζ 0.4, I_thr 3 at this link.
    assert_eq!(spec(true), (0.3, 2.0), "set B");
    assert_eq!(link_rule::compensation_ms(30.0, 20.0), 77.0);
    assert_eq!(spec(false), (0.4, 3.0), "the link rule");

    let (mut tuned_points, mut set_b_points) = (0, 0);
    for seed in 0..6 {
        let tuned = table_ii_trial("real_dense_pillar", seed, false, None);
        assert_eq!(tuned.outcome, Outcome::Success, "seed {seed}: {} points", tuned.collision_points.len());
        let t = tuned.time_to_goal.expect("time");
        assert!(t < Duration::from_secs(60), "seed {seed}: {t:?}");
        tuned_points += tuned.collision_points.len();
        set_b_points += table_ii_trial("real_dense_pillar", seed, true, None).collision_points.len();
    }
    assert!(set_b_points > 2 * tuned_points, "set B {set_b_points} points, tuned {tuned_points}");
}

/// Issue #5: the Pocket maze through virtual cubes with the link rule's detector tolerance,
/// over the 20 seeds of `sph-swarm toio run --virtual --trials 20`. Measured 19/20 with the
/// project's defaults (seed 0 times out since the jam guard reaches body contact,
/// docs/extensions.md §4; 20/20 before); the paper's Table II has 5/5. Every run ends with every
/// cube stopped, success or not.
#[test]
fn table_ii_pocket_maze_reaches_the_goal() {
    let mut reached = Vec::new();
    for seed in 0..20 {
        let r = table_ii_trial("real_pocket_maze", seed, false, None);
        assert!(r.all_stopped(), "seed {seed}");
        if r.outcome == Outcome::Success {
            reached.push(seed);
        }
    }
    assert!(reached.len() >= 18, "reached on seeds {reached:?}");
}
