//! With the `parallel` feature the SPH step spreads over the threads of the current rayon
//! pool; every thread count must give the serial step's numbers to the bit: commands, force
//! terms, detections and collision points, on a swarm with collision points, slowed robots
//! (the detector's input) and robots left out.
#![cfg(feature = "parallel")]

use sph_core::prelude::*;
use sph_core::rng::SplitMix64;

/// Everything a step leaves behind, as bits.
#[derive(Debug, PartialEq, Eq)]
struct Record {
    commands: Vec<u32>,
    terms: Vec<u32>,
    points: Vec<u32>,
    detections: u64,
    cleared: u64,
    routed: usize,
}

fn bits(v: &Vector) -> [u32; 2] {
    [v.x.to_bits(), v.y.to_bits()]
}

/// `steps` cycles of `n` robots at about 20 neighbours per kernel support, in a pool of
/// `threads` threads; robots whose index is a multiple of 7 move at half their command (so the
/// detector fires) and every 50th is left out.
fn run(n: usize, steps: usize, threads: usize, params: SphParams) -> Vec<Record> {
    run_to(n, steps, threads, params, false, None)
}

/// [`run`], with `one_goal` every robot heading for one goal beyond the swarm (so the routing
/// field steers round the points) instead of a target of its own, and with `wall` a row of
/// points along y = `wall` m.
fn run_to(
    n: usize,
    steps: usize,
    threads: usize,
    params: SphParams,
    one_goal: bool,
    wall: Option<Real>,
) -> Vec<Record> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
    pool.install(|| {
        let spacing = (sph_core::math::PI * (params.kappa * params.h).powi(2) / 20.0).sqrt();
        let side = (n as f64).sqrt().ceil() as usize;
        let mut rng = SplitMix64::new(5);
        let mut robots: Vec<RobotObservation> = (0..n)
            .map(|i| {
                let p = Vector::new((i % side) as Real, (i / side) as Real) * spacing;
                RobotObservation::new(
                    p + Vector::new(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)),
                    rng.uniform(-3.1, 3.1),
                )
            })
            .collect();
        // Targets of their own: past the wall, if there is one.
        let shift = if wall.is_some() && !one_goal { Vector::new(0.3, -1.2) } else { Vector::new(0.8, -0.3) };
        let targets: Vec<Vector> = robots.iter().map(|r| r.position + shift).collect();
        let active: Vec<bool> = (0..n).map(|i| i % 50 != 3).collect();
        let mut capped = params;
        capped.memory.max_points = Some((n / 10).max(8));
        let mut c = SphController::new(capped, n).expect("valid parameters");
        c.record_force_terms(true);
        for _ in 0..(n / 20).max(60) {
            let r = robots[(rng.next_u64() % n as u64) as usize].position;
            c.add_collision_point(r + Vector::new(0.05, 0.0)).expect("finite");
        }
        if let Some(y) = wall {
            for k in 0..200 {
                c.add_collision_point(Vector::new(-1.0 + 0.02 * k as Real, y)).expect("finite");
            }
        }
        let mut out = vec![Command::default(); n];
        let mut records = Vec::new();
        for _ in 0..steps {
            let goal = Targets::Single(Vector::new(0.5, -3.0));
            let to = if one_goal { goal } else { Targets::PerRobot(&targets) };
            let obs = Observation::new(&robots, to).with_active(&active);
            c.step(&obs, &mut out).expect("finite input");
            for (i, (r, o)) in robots.iter_mut().zip(&out).enumerate() {
                let gain = if i % 7 == 0 { 0.5 } else { 1.0 };
                r.position += o.velocity * (params.period * gain);
                r.heading += o.angular * params.period;
            }
            records.push(Record {
                commands: out
                    .iter()
                    .flat_map(|o| {
                        [bits(&o.velocity), bits(&o.requested), [o.forward.to_bits(), o.angular.to_bits()]]
                    })
                    .flatten()
                    .collect(),
                terms: c
                    .force_terms()
                    .expect("force terms are recorded")
                    .iter()
                    .flat_map(|t| {
                        [[t.density.to_bits(), t.pressure.to_bits()], bits(&t.sph), bits(&t.repulsion)]
                            .into_iter()
                            .chain([bits(&t.position), bits(&t.obstacle), bits(&t.circulation)])
                    })
                    .flatten()
                    .collect(),
                points: c.collision_points().iter().flat_map(bits).collect(),
                detections: c.detections(),
                cleared: c.cleared_points(),
                routed: (0..n).filter(|&i| c.route_pull(i).is_some()).count(),
            });
        }
        records
    })
}

fn same_bits_at_every_thread_count(n: usize, steps: usize) {
    same_bits_with(n, steps, SphParams::default());
}

fn same_bits_with(n: usize, steps: usize, params: SphParams) {
    let one = run(n, steps, 1, params);
    assert!(one.last().is_some_and(|r| !r.points.is_empty()), "the swarm must hold collision points");
    for threads in [2, 3] {
        let many = run(n, steps, threads, params);
        for (k, (a, b)) in one.iter().zip(&many).enumerate() {
            assert!(a == b, "N = {n}, {threads} threads: step {k} differs from one thread");
        }
    }
}

#[test]
fn hundred_robots_same_bits_at_one_two_and_three_threads() {
    same_bits_at_every_thread_count(100, 8);
}

#[test]
fn ten_thousand_robots_same_bits_at_one_two_and_three_threads() {
    same_bits_at_every_thread_count(10_000, 4);
}

#[test]
fn hundred_thousand_robots_same_bits_at_one_two_and_three_threads() {
    same_bits_at_every_thread_count(100_000, 2);
}

#[test]
fn clearing_same_bits_at_one_two_and_three_threads() {
    // Free-space clearing runs between the detections and the obstacle pass; the slowed robots'
    // gap points have witnesses ahead of them, which they then cover.
    let one = run(2_000, 24, 1, SphParams::default());
    assert!(one.last().is_some_and(|r| r.cleared > 0), "some point must have been cleared");
    same_bits_with(2_000, 24, SphParams::default());
}

#[test]
fn circulation_same_bits_at_one_two_and_three_threads() {
    // The circulation state is updated per robot in the parallel observe as in the serial one.
    let params =
        SphParams { circulation: Some(sph_core::sph::CirculationParams::default()), ..SphParams::default() };
    let one = run(10_000, 4, 1, params);
    assert!(
        one.last().is_some_and(|r| r.terms.chunks(12).any(|t| t[10] != 0 || t[11] != 0)),
        "some robot must be circulating"
    );
    same_bits_with(10_000, 4, params);
}

#[test]
fn routed_swarm_same_bits_at_one_two_and_three_threads() {
    // One goal: the routing field steers robots round the points, and the routed ones lose
    // their cohesion (a pressure clamp inside the pair passes).
    // Without clearing, so that the field draws the hand-placed points (which have no witness).
    let d = SphParams::default();
    let params =
        SphParams { detector: sph_core::detector::DetectorParams { clearing: None, ..d.detector }, ..d };
    let (n, steps) = (10_000, 4);
    // A wall between the swarm's first rows and the goal.
    let one = run_to(n, steps, 1, params, true, Some(-1.0));
    assert!(one.last().is_some_and(|r| r.routed > 0), "some robot must be routed");
    for threads in [2, 3] {
        let many = run_to(n, steps, threads, params, true, Some(-1.0));
        for (k, (a, b)) in one.iter().zip(&many).enumerate() {
            assert!(a == b, "N = {n}, {threads} threads: step {k} differs from one thread");
        }
    }
}

#[test]
fn per_robot_routes_same_bits_at_one_two_and_three_threads() {
    // Per-robot targets past a wall across the swarm's first row: each robot has a field of its
    // own. A coarse grid keeps the n fields under `max_cells`, so that enough robots for the
    // parallel step are routed.
    let d = SphParams::default();
    let route = sph_core::sph::RouteParams { cell: 0.3, inflate: 0.2, ..Default::default() };
    let params = SphParams {
        detector: sph_core::detector::DetectorParams { clearing: None, ..d.detector },
        route: Some(route),
        ..d
    };
    let (n, steps) = (2_100, 3);
    let one = run_to(n, steps, 1, params, false, Some(-0.6));
    assert!(one.last().is_some_and(|r| r.routed > 0), "some robot must be routed");
    for threads in [2, 3] {
        let many = run_to(n, steps, threads, params, false, Some(-0.6));
        for (k, (a, b)) in one.iter().zip(&many).enumerate() {
            assert!(a == b, "N = {n}, {threads} threads: step {k} differs from one thread");
        }
    }
}
