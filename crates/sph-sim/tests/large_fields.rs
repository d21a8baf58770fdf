//! The large-swarm fields of `scenarios/large/`: a trial is the same, record and every
//! robot's trajectory, at one and two threads (the simulator's determinism for any thread
//! count, docs/scale.md §5).

use sph_core::registry::{ControllerKind, ControllerParams};
use sph_sim::{
    ControllerFactory, ControllerSpec, RobotProfile, Scenario, TrialOptions, TrialRecord, run_trial,
};

fn trial(s: &Scenario, kind: ControllerKind, threads: usize) -> TrialRecord {
    let spec = ControllerSpec { kind, params: ControllerParams::defaults_for(kind) };
    let opts = TrialOptions { profile: RobotProfile::IDEAL, seed: 9, record_trajectory: true };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
    pool.install(|| {
        let mut c = spec.build(s.robots.count, opts.seed).unwrap_or_else(|e| panic!("{e}"));
        run_trial(s, c.as_mut(), &opts).unwrap_or_else(|e| panic!("{e}"))
    })
}

fn same_at_one_and_two_threads(name: &str, kind: ControllerKind, seconds: f32) {
    let mut s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{e}"));
    s.time_limit = seconds;
    let one = trial(&s, kind, 1);
    assert!(one.valid, "{name}: {:?}", one.invalid_reason);
    assert!(one.mean_path_length_m > 0.01, "{name}: the swarm did not move");
    let two = trial(&s, kind, 2);
    let (a, b) = (one.trajectory.as_ref().unwrap(), two.trajectory.as_ref().unwrap());
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(x == y, "{name} / {kind:?}: positions differ at cycle {k}");
    }
    assert_eq!(one, two, "{name} / {kind:?}: records differ");
}

#[test]
fn dense_pillar_1000_is_the_same_at_one_and_two_threads() {
    same_at_one_and_two_threads("dense_pillar_1000", ControllerKind::SphObs, 3.0);
    same_at_one_and_two_threads("dense_pillar_1000", ControllerKind::Bound, 1.0);
}

#[test]
fn plaza_10000_is_the_same_at_one_and_two_threads() {
    same_at_one_and_two_threads("plaza_10000", ControllerKind::SphObs, 0.5);
}
