//! The ORCA port (`sph_core::orca`) against RVO2 itself: runs recorded from RVO2 2.0.3 in
//! `tests/orca_reference/` (see its README) must be reproduced bit for bit, since the port uses
//! RVO2's f32 operations in RVO2's order and nothing but `+ − × ÷ √` (which IEEE 754 rounds
//! exactly on every platform). Also the timing of the Circle step (ignored).

mod common;

use common::orca::*;
use sph_core::math::{Real, Vector};
use sph_core::orca::{OrcaSimulator, circle_scenario, pref_velocity_towards};
use sph_core::rng::SplitMix64;

// ---------------------------------------------------------------------------------------------
// Agreement with RVO2

/// RVO2's Circle example (250 agents): the whole run matches RVO2 bit for bit and every agent
/// reaches its antipode in RVO2's 3,441 steps.
///
/// Overlaps: while ORCA's premise holds (no agent has needed the linearProgram3 fallback in
/// the last 50 steps), no pair overlaps by more than 1 % of the radius. In the dense crossing
/// phase RVO2 itself lets agents overlap, by up to 61 % of the radius (0.91 m at step 735);
/// since the trajectory is RVO2's bit for bit, those overlaps are RVO2's, and they are only
/// reported here.
#[test]
fn circle_250_matches_rvo2_reaches_antipodes_without_overlap() {
    let reference = load_reference("circle250.txt");
    let p = circle_params();
    let mut sim = OrcaSimulator::new(0.25, p);
    for s in &reference.snapshots[&0] {
        sim.add_agent(vec_of([s[0], s[1]]));
    }
    let goals: Vec<Vector> = (0..sim.agent_count()).map(|i| -sim.position(i)).collect();

    // circle_scenario builds the same set-up (to rounding of the platform's cos/sin).
    let built = circle_scenario(250);
    for (i, goal) in goals.iter().enumerate() {
        let d = (built.position(i) - sim.position(i)).norm();
        assert!(d <= 1e-5 * 200.0, "circle_scenario agent {i} is {d} m off");
        let pv = built.pref_velocity(i);
        assert!((pv - pref_velocity_towards(*goal, sim.position(i))).norm() < 1e-5);
    }
    assert_eq!(built.defaults(), &p);
    assert_eq!(built.time_step(), 0.25);

    let mut points = vec![Vector::zeros(); 250];
    let mut step = 0;
    let mut last_lp3: Option<usize> = None;
    let mut checked_steps = 0;
    let mut worst_overlap: (Real, usize) = (0.0, 0);
    loop {
        set_prefs(&mut sim, &goals, None);
        sim.step();
        step += 1;
        if (0..250).any(|i| sim.lp2_fail_line(i).is_some()) {
            last_lp3 = Some(step);
        }
        for (i, q) in points.iter_mut().enumerate() {
            *q = sim.position(i);
        }
        let overlap = 2.0 * p.radius - min_pair_distance(&points, 2.0 * p.radius);
        if overlap > worst_overlap.0 {
            worst_overlap = (overlap, step);
        }
        if last_lp3.is_none_or(|s| step > s + 50) {
            checked_steps += 1;
            assert!(
                overlap <= 0.01 * p.radius,
                "step {step}: two agents overlap by {overlap} m (radius {})",
                p.radius
            );
        }
        if let Some(snap) = reference.snapshots.get(&(step as i64)) {
            assert_matches(&sim, snap, step as i64);
        }
        let reached = (0..250).all(|i| (sim.position(i) - goals[i]).norm_squared() <= p.radius * p.radius);
        if reached || step >= 2 * reference.steps {
            break;
        }
    }
    assert_eq!(step, reference.steps, "RVO2 needs {} steps", reference.steps);
    assert!(checked_steps > 1500, "only {checked_steps} steps were checked for overlaps");
    assert!((sim.global_time() - 0.25 * step as Real).abs() < 1e-2);
    println!(
        "circle 250: {step} steps; worst overlap (RVO2's own, in the fallback phase) {} m at step {}",
        worst_overlap.0, worst_overlap.1
    );
}

/// A Blocks-like run with RVO2's four square obstacles and 100 agents (RVO2's Blocks set-up;
/// the random perturbation is replaced by a seeded, trig-free one): it matches RVO2 bit for
/// bit, every agent gets within 20 m of its goal, and no agent ever penetrates an obstacle.
#[test]
fn blocks_matches_rvo2_and_never_penetrates_obstacles() {
    let reference = load_reference("blocks.txt");
    let p = blocks_params();
    let mut sim = OrcaSimulator::new(0.25, p);
    let mut goals = Vec::new();
    for i in 0..5 {
        for j in 0..5 {
            let (a, b) = (55.0 + i as Real * 10.0, 55.0 + j as Real * 10.0);
            for (pos, goal) in [
                (Vector::new(a, b), Vector::new(-75.0, -75.0)),
                (Vector::new(-a, b), Vector::new(75.0, -75.0)),
                (Vector::new(a, -b), Vector::new(-75.0, 75.0)),
                (Vector::new(-a, -b), Vector::new(75.0, 75.0)),
            ] {
                sim.add_agent(pos);
                goals.push(goal);
            }
        }
    }
    let obstacles = blocks_obstacles();
    for o in &obstacles {
        sim.add_obstacle(o).expect("valid obstacle");
    }
    sim.process_obstacles();
    assert_eq!(sim.obstacle_vertex_count(), 16);
    assert_matches(&sim, &reference.snapshots[&0], 0);

    // On the initial grid (spacing 10) many neighbours are at exactly equal distances: the
    // lists, including the order of the ties, are RVO2's.
    sim.compute_new_velocities();
    for (i, want) in reference.agent_neighbors.iter().enumerate() {
        let got: Vec<usize> = sim.agent_neighbors(i).map(|(id, _)| id).collect();
        assert_eq!(&got, want, "agent neighbours of agent {i}");
    }

    let mut rng = SplitMix64::new(42);
    let mut step = 0;
    let mut min_clearance = Real::INFINITY;
    loop {
        set_prefs(&mut sim, &goals, Some(&mut rng));
        sim.step();
        step += 1;
        for i in 0..sim.agent_count() {
            let q = sim.position(i);
            for poly in &obstacles {
                assert!(!inside_convex_ccw(q, poly), "step {step}: agent {i} inside an obstacle");
                for k in 0..4 {
                    let d = dist_point_segment(q, poly[k], poly[(k + 1) % 4]);
                    min_clearance = min_clearance.min(d);
                    assert!(
                        d >= p.radius * (1.0 - 1e-4),
                        "step {step}: agent {i} penetrates an obstacle ({d} m from an edge)"
                    );
                }
            }
        }
        if let Some(snap) = reference.snapshots.get(&(step as i64)) {
            assert_matches(&sim, snap, step as i64);
        }
        if (0..sim.agent_count()).all(|i| (sim.position(i) - goals[i]).norm_squared() <= 400.0)
            || step >= 2 * reference.steps
        {
            break;
        }
    }
    assert_eq!(step, reference.steps);
    println!("blocks: {step} steps, smallest distance centre-to-edge {min_clearance} m");
}

/// The polygons of the recorded obstacle runs: a slanted bar, a polygon with a notch (two
/// reflex vertices), a two-vertex segment, a triangle and a rectangle with a collinear vertex.
/// Their edge lines cross each other, so RVO2's BSP tree splits edges.
fn recorded_polygons() -> Vec<Vec<Vector>> {
    let v = Vector::new;
    vec![
        vec![v(-30.0, -5.0), v(30.0, -3.0), v(30.0, 3.0), v(-30.0, 5.0)],
        vec![
            v(-10.0, 20.0),
            v(0.0, 12.0),
            v(10.0, 20.0),
            v(10.0, 30.0),
            v(5.0, 30.0),
            v(5.0, 25.0),
            v(-5.0, 25.0),
            v(-5.0, 30.0),
            v(-10.0, 30.0),
        ],
        vec![v(-20.0, -30.0), v(25.0, -18.0)],
        vec![v(18.0, -40.0), v(40.0, -25.0), v(22.0, -12.0)],
        vec![v(-48.0, 30.0), v(-40.0, 30.0), v(-32.0, 30.0), v(-32.0, 45.0), v(-48.0, 45.0)],
    ]
}

/// The recorded obstacle scenario: the polygons, processed, then 60 random agents crossing to
/// their antipodes and 23 agents starting in contact with every input vertex.
fn recorded_obstacle_scenario() -> (OrcaSimulator, Vec<Vector>) {
    let mut sim = OrcaSimulator::new(0.25, blocks_params());
    let polys = recorded_polygons();
    let first: Vec<usize> = polys.iter().map(|p| sim.add_obstacle(p).expect("valid")).collect();
    assert_eq!(first, [0, 4, 13, 15, 18]);
    sim.process_obstacles();

    let mut rng = SplitMix64::new(7);
    let mut goals = Vec::new();
    for _ in 0..60 {
        let x = rng.next_unit() * 100.0 - 50.0;
        let y = rng.next_unit() * 100.0 - 50.0;
        sim.add_agent(Vector::new(x, y));
        goals.push(Vector::new(-x, -y));
    }
    for (k, corner) in polys.iter().flatten().enumerate() {
        let q = corner + Vector::new(((k % 3) as Real - 1.0) * 0.9, ((k % 5) as Real - 2.0) * 0.6);
        sim.add_agent(q);
        goals.push(-q);
    }
    (sim, goals)
}

/// The recorded obstacle scenario: the processed vertices (including the ones split off by
/// the BSP tree), their convexity, links and unit directions, every agent's obstacle
/// neighbour list, and the trajectories over 600 steps all match RVO2 exactly.
#[test]
fn obstacle_processing_and_neighbours_match_rvo2() {
    let reference = load_reference("obstacles.txt");
    let (mut sim, goals) = recorded_obstacle_scenario();

    assert_eq!(sim.obstacle_vertex_count(), reference.vertices.len());
    assert!(sim.obstacle_vertex_count() > 23, "the tree split no edge");
    for (k, (point, next, prev, convex, dir)) in reference.vertices.iter().enumerate() {
        assert_eq!(
            [sim.obstacle_vertex(k).x.to_bits(), sim.obstacle_vertex(k).y.to_bits()],
            *point,
            "vertex {k}"
        );
        assert_eq!(sim.next_obstacle_vertex(k), *next, "next of {k}");
        assert_eq!(sim.prev_obstacle_vertex(k), *prev, "prev of {k}");
        assert_eq!(sim.is_obstacle_vertex_convex(k), *convex, "convexity of {k}");
        let u = sim.obstacle_unit_dir(k);
        assert_eq!([u.x.to_bits(), u.y.to_bits()], *dir, "unit dir of {k}");
    }
    // The notch of the second polygon is its only reflex part; a collinear vertex is convex.
    assert!(!sim.is_obstacle_vertex_convex(9) && !sim.is_obstacle_vertex_convex(10));
    assert!(sim.is_obstacle_vertex_convex(19));
    assert_matches(&sim, &reference.snapshots[&0], 0);

    // Obstacle neighbours before the first step.
    sim.compute_new_velocities();
    for i in 0..sim.agent_count() {
        let got: Vec<usize> = sim.obstacle_neighbors(i).map(|(id, _)| id).collect();
        assert_eq!(got, reference.obstacle_neighbors[i], "obstacle neighbours of agent {i}");
        let d: Vec<Real> = sim.obstacle_neighbors(i).map(|(_, d)| d).collect();
        assert!(d.windows(2).all(|w| w[0] <= w[1]), "not sorted: {d:?}");
    }
    assert!(reference.obstacle_neighbors.iter().any(|n| n.len() >= 3));

    let mut rng = SplitMix64::new(42);
    for step in 1..=reference.steps {
        set_prefs(&mut sim, &goals, Some(&mut rng));
        sim.step();
        if let Some(snap) = reference.snapshots.get(&(step as i64)) {
            assert_matches(&sim, snap, step as i64);
        }
    }
}

/// One velocity computation for 1,000 agents scattered within 3 m of every vertex of the
/// recorded polygons, with random velocities and preferred velocities (in contact, oblique,
/// at reflex and collinear vertices, on foreign legs ...): every new velocity, line count and
/// obstacle neighbour count is RVO2's, bit for bit.
#[test]
fn obstacle_lines_near_vertices_match_rvo2() {
    let path = format!("{}/tests/orca_reference/obstacle_lines.txt", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let expected: Vec<(usize, [u32; 2], usize, usize)> = text
        .lines()
        .filter(|l| l.starts_with("nv "))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let n = |k: usize| f[k].parse::<usize>().expect("count");
            (n(1), [hex(f[2]), hex(f[3])], n(4), n(5))
        })
        .collect();
    assert_eq!(expected.len(), 1000);

    let (mut sim, _) = recorded_obstacle_scenario();
    let corners: Vec<Vector> = recorded_polygons().into_iter().flatten().collect();
    let mut rng = SplitMix64::new(11);
    for k in 0..1000 {
        let c = corners[k % corners.len()];
        let q = c + Vector::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let v = Vector::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
        let i = sim.add_agent_with_velocity(q, v);
        sim.set_pref_velocity(i, Vector::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)));
    }
    sim.compute_new_velocities();
    let mut obstacle_lines = 0;
    for (i, bits, lines, obstacle_neighbors) in expected {
        let v = sim.new_velocity(i);
        assert_eq!([v.x.to_bits(), v.y.to_bits()], bits, "agent {i}: {v:?}");
        assert_eq!(sim.orca_lines(i).len(), lines, "agent {i}");
        assert_eq!(sim.obstacle_neighbors(i).len(), obstacle_neighbors, "agent {i}");
        obstacle_lines += sim.obstacle_line_count(i);
    }
    assert!(obstacle_lines > 1000, "{obstacle_lines}");
}

// ---------------------------------------------------------------------------------------------
// Timing (not a test: `cargo test --release -p sph-core --test orca_matches_rvo2 -- --ignored --nocapture`)

/// Median `step()` time over steps 1–100 of `circle_scenario(n)`, with the preferred
/// velocities set (untimed) before each step, as in the RVO2 figures of docs/orca-notes.md §3.
#[test]
#[ignore]
fn timing_circle_step() {
    for n in [100, 1_000, 10_000, 100_000] {
        let mut medians = Vec::new();
        for _run in 0..5 {
            let mut sim = circle_scenario(n);
            let goals: Vec<Vector> = (0..n).map(|i| -sim.position(i)).collect();
            let mut t = Vec::with_capacity(100);
            for _ in 0..100 {
                set_prefs(&mut sim, &goals, None);
                let t0 = std::time::Instant::now();
                sim.step();
                t.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            t.sort_by(f64::total_cmp);
            medians.push(t[50]);
        }
        medians.sort_by(f64::total_cmp);
        println!("orca step, N = {n:>6}: median {:.4} ms/step (runs: {medians:.4?})", medians[2]);
    }
}
