//! Routing round the inferred walls (`SphParams::route`, docs/extensions.md §9): the distance
//! field over the gap points, its preference for the cells robots have visited, the nearest point
//! per sector, the cohesion a routed robot gives up, and the fields of per-robot targets.

use sph_core::detector::DetectorParams;
use sph_core::prelude::*;
use sph_core::sph::{ForceTerms, RouteParams};

/// The defaults with clearing off, so that points added by hand are gap points the grid draws,
/// and no detection of its own (the robots below are placed, not driven).
fn params(route: Option<RouteParams>) -> SphParams {
    let d = SphParams::default();
    let detector = DetectorParams { clearing: None, threshold: 1.0e9, stagnation: None, ..d.detector };
    SphParams { route, detector, ..d }
}

/// A wall of points at x = `x`, y from `y0` to `y1` every 0.02 m.
fn wall(x: Real, y0: Real, y1: Real) -> Vec<Vector> {
    let n = ((y1 - y0) / 0.02).round() as i32;
    (0..=n).map(|k| Vector::new(x, y0 + k as Real * 0.02)).collect()
}

/// Step the robots (body centres, heading 0) `steps` times towards `targets` with `points`
/// recorded: the force terms of the last step, each robot's routed pull direction, and the
/// commands.
fn step_all(
    params: SphParams,
    robots: &[Vector],
    targets: Targets<'_>,
    points: &[Vector],
    steps: usize,
) -> (Vec<ForceTerms>, Vec<Option<Vector>>, Vec<Command>) {
    let mut c = SphController::new(params, robots.len()).unwrap();
    c.record_force_terms(true);
    for &p in points {
        c.add_collision_point(p).unwrap();
    }
    let obs: Vec<_> = robots.iter().map(|&b| RobotObservation::new(b, 0.0)).collect();
    let mut out = vec![Command::default(); robots.len()];
    for _ in 0..steps {
        c.step(&Observation::new(&obs, targets), &mut out).unwrap();
    }
    let pulls = (0..robots.len()).map(|i| c.route_pull(i)).collect();
    (c.force_terms().expect("force terms are recorded").to_vec(), pulls, out)
}

/// [`step_all`] towards one `goal`: the force terms of the last step.
fn run(
    params: SphParams,
    robots: &[Vector],
    goal: Vector,
    points: &[Vector],
    steps: usize,
) -> Vec<ForceTerms> {
    step_all(params, robots, Targets::Single(goal), points, steps).0
}

/// The direction of eq. 7's position part (the damping of a robot that starts still is zero on
/// the first step).
fn pull(t: &ForceTerms) -> Vector {
    t.position / t.position.norm()
}

#[test]
fn a_wall_across_the_way_turns_the_pull_round_its_end() {
    let (robot, goal) = (Vector::new(0.0, 0.0), Vector::new(0.6, 0.0));
    // A wall from y = −0.4 to 0.1 m: the short way round is over its upper end.
    let pts = wall(0.2, -0.4, 0.1);
    let routed = run(params(Some(RouteParams::default())), &[robot], goal, &pts, 1)[0];
    let straight = run(params(None), &[robot], goal, &pts, 1)[0];
    assert!(pull(&straight).y.abs() < 1e-6, "without routing the pull is straight: {:?}", straight.position);
    let u = pull(&routed);
    assert!(u.y > 0.3, "the pull leans towards the wall's upper end: {u:?}");
    // Its magnitude is eq. 7's at the travel distance, longer than the straight one.
    let k_p = SphParams::default().k_p;
    assert!(routed.position.norm() > k_p * 0.6 * 1.05, "{:?}", routed.position);
}

#[test]
fn points_off_the_way_leave_the_pull_straight_to_the_bit() {
    let (robot, goal) = (Vector::new(0.0, 0.0), Vector::new(0.6, 0.0));
    // A wall beside the straight way: the straight run of cells is clear.
    let pts = wall(0.3, 0.15, 0.4);
    // The sum of eq. 13 in both, so that only the field could differ.
    let routed =
        run(params(Some(RouteParams { sectors: 0, ..RouteParams::default() })), &[robot], goal, &pts, 3)[0];
    let off = run(params(None), &[robot], goal, &pts, 3)[0];
    assert_eq!(routed, off);
}

#[test]
fn the_field_prefers_the_way_robots_have_taken() {
    let goal = Vector::new(0.6, 0.0);
    // A wall from y = −0.3 to 0.3 m; robot 0 waits behind it a little above its middle, so the
    // shorter way is round the upper end.
    let pts = wall(0.2, -0.3, 0.3);
    let mut c = SphController::new(params(Some(RouteParams::default())), 2).unwrap();
    c.record_force_terms(true);
    for &q in &pts {
        c.add_collision_point(q).unwrap();
    }
    let mut out = vec![Command::default(); 2];
    let mut step = |c: &mut SphController, robot1: Vector| {
        let robots = [RobotObservation::new(Vector::new(0.0, 0.02), 0.0), RobotObservation::new(robot1, 0.0)];
        c.step(&Observation::new(&robots, Targets::Single(goal)), &mut out).unwrap();
        c.force_terms().expect("force terms are recorded")[0]
    };
    let before = step(&mut c, Vector::new(-0.3, 0.5));
    assert!(pull(&before).y > 0.3, "round the upper end: {:?}", before.position);
    // Robot 1 walks round the lower end to the goal, in 1 cm steps: that way is now known.
    let walk: Vec<_> = (0..=60)
        .map(|k| Vector::new(k as Real * 0.01, -0.35))
        .chain((0..=35).map(|k| Vector::new(0.6, -0.35 + k as Real * 0.01)))
        .collect();
    for &b in &walk {
        step(&mut c, b);
    }
    let mut after = before;
    for _ in 0..=RouteParams::default().refresh {
        after = step(&mut c, Vector::new(0.6, 0.0));
    }
    assert!(pull(&after).y < -0.3, "round the lower end, the way robot 1 took: {:?}", after.position);
    // With unknown cells as cheap as visited ones, the shorter way stays.
    let flat = RouteParams { unknown_cost: 1, ..RouteParams::default() };
    let mut c = SphController::new(params(Some(flat)), 2).unwrap();
    c.record_force_terms(true);
    for &q in &pts {
        c.add_collision_point(q).unwrap();
    }
    for &b in &walk {
        step(&mut c, b);
    }
    assert!(pull(&step(&mut c, Vector::new(0.6, 0.0))).y > 0.3);
}

#[test]
fn many_points_in_one_direction_repel_as_the_nearest_one() {
    let (robot, goal) = (Vector::new(0.0, 0.0), Vector::new(0.6, 0.3));
    let one = [Vector::new(0.1, 0.0)];
    // Twenty points behind the first one, all within its 22.5° sector.
    let many: Vec<_> = (0..20).map(|k| Vector::new(0.1 + k as Real * 0.005, 0.0)).collect();
    let f =
        |pts: &[Vector], route: Option<RouteParams>| run(params(route), &[robot], goal, pts, 1)[0].obstacle;
    let r = Some(RouteParams::default());
    assert!((f(&one, r) - f(&many, r)).norm() < 1e-6, "{:?} against {:?}", f(&one, r), f(&many, r));
    // The sum of eq. 13 grows with the count.
    assert!(f(&many, None).norm() > 5.0 * f(&one, None).norm());
    // With `sectors = 0` the field keeps the sum.
    let sum = Some(RouteParams { sectors: 0, ..RouteParams::default() });
    assert_eq!(f(&many, sum), f(&many, None));
}

#[test]
fn a_robot_on_a_long_detour_gives_up_its_cohesion() {
    // Robot 0 behind a long wall, robot 1 on the goal side: alone in the kernel, both have
    // negative pressure without routing.
    let goal = Vector::new(0.6, 0.0);
    let robots = [Vector::new(0.0, 0.0), Vector::new(0.35, 0.1)];
    let pts = wall(0.2, -0.5, 0.5);
    let r = RouteParams::default();
    let on = run(params(Some(r)), &robots, goal, &pts, 1);
    let kept = run(params(Some(RouteParams { no_cohesion_when_routed: false, ..r })), &robots, goal, &pts, 1);
    assert!(kept[0].pressure < 0.0, "{}", kept[0].pressure);
    assert_eq!(on[0].pressure, 0.0);
    // Robot 1 sees the goal: its pressure is untouched.
    assert_eq!(on[1].pressure, kept[1].pressure);
}

/// [`step_all`] towards each robot's own target.
fn run_per(
    params: SphParams,
    robots: &[Vector],
    targets: &[Vector],
    points: &[Vector],
    steps: usize,
) -> (Vec<ForceTerms>, Vec<Option<Vector>>, Vec<Command>) {
    step_all(params, robots, Targets::PerRobot(targets), points, steps)
}

#[test]
fn per_robot_targets_ignore_the_field_when_told() {
    let robots = [Vector::new(0.0, 0.0), Vector::new(0.1, 0.05)];
    let targets = [Vector::new(0.6, 0.0), Vector::new(0.6, 0.1)];
    let pts = wall(0.2, -0.4, 0.1);
    let off = RouteParams { per_robot: false, ..RouteParams::default() };
    let (a, pa, oa) = run_per(params(Some(off)), &robots, &targets, &pts, 5);
    let (b, _, ob) = run_per(params(None), &robots, &targets, &pts, 5);
    assert_eq!(a, b);
    assert_eq!(oa, ob);
    assert_eq!(pa, vec![None, None]);
    // A field of n grids larger than `max_cells` in all is not built: the pulls stay straight.
    let small = RouteParams { max_cells: 100, ..RouteParams::default() };
    let (c, pc, oc) = run_per(params(Some(small)), &robots, &targets, &pts, 5);
    assert_eq!((c, oc), (b, ob));
    assert_eq!(pc, vec![None, None]);
}

#[test]
fn each_robot_is_routed_round_the_wall_before_its_own_target() {
    // A wall from y = −0.4 to 0.1 m at x = 0.2. Robot 0's target lies straight behind it;
    // robot 1's target lies above the wall's end, in sight.
    let robots = [Vector::new(0.0, 0.0), Vector::new(0.0, 0.35)];
    let targets = [Vector::new(0.6, -0.1), Vector::new(0.6, 0.35)];
    let pts = wall(0.2, -0.4, 0.1);
    let (on, pulls, _) = run_per(params(Some(RouteParams::default())), &robots, &targets, &pts, 1);
    let (straight, _, _) = run_per(params(None), &robots, &targets, &pts, 1);
    let u = pulls[0].expect("robot 0's way to its target is blocked");
    assert!(u.y > 0.3, "robot 0 is pulled towards the wall's upper end: {u:?}");
    assert!((pull(&on[0]) - u).norm() < 1e-5, "{:?} along {u:?}", on[0].position);
    assert!(
        pull(&straight[0]).y < 0.0,
        "without routing it is pulled into the wall: {:?}",
        straight[0].position
    );
    // Robot 1 sees its own target: no routing, the pull of the paper to the bit.
    assert_eq!(pulls[1], None);
    assert_eq!(on[1].position, straight[1].position);
    // Two robots behind the wall, their targets past its two ends: each follows the field of
    // its own target, one over the upper end and one under the lower.
    let robots = [Vector::new(0.0, 0.0), Vector::new(0.0, -0.3)];
    let targets = [Vector::new(0.6, 0.05), Vector::new(0.6, -0.5)];
    let (_, pulls, _) = run_per(params(Some(RouteParams::default())), &robots, &targets, &pts, 1);
    assert!(pulls[0].is_some_and(|u| u.y > 0.3), "{:?}", pulls[0]);
    assert!(pulls[1].is_some_and(|u| u.y < -0.3), "{:?}", pulls[1]);
}

#[test]
fn per_robot_fields_draw_walls_not_lone_points() {
    // One gap point on the straight way to the target: f_obs handles it and the pull stays
    // straight. Two within `join` (0.09 m) of each other: a wall, and the robot is routed.
    let robots = [Vector::new(0.0, 0.0)];
    let targets = [Vector::new(0.6, 0.0)];
    let (_, lone, _) =
        run_per(params(Some(RouteParams::default())), &robots, &targets, &[Vector::new(0.3, 0.0)], 1);
    assert_eq!(lone, vec![None]);
    let pair = [Vector::new(0.3, 0.0), Vector::new(0.3, 0.06)];
    let (_, walled, _) = run_per(params(Some(RouteParams::default())), &robots, &targets, &pair, 1);
    assert!(walled[0].is_some(), "a wall of two points routes the robot");
    // With one goal the lone point is drawn, as before.
    let one = run(params(Some(RouteParams::default())), &robots, targets[0], &[Vector::new(0.3, 0.0)], 1)[0];
    assert!(pull(&one).y.abs() > 1e-3, "{:?}", one.position);
}

#[test]
fn a_target_against_the_points_keeps_its_own_cells_open() {
    // The target lies 0.01 m in front of a wall of points at x = 0.2 (every cell round it within
    // `inflate` of them), behind a shorter wall at x = 0.1 that blocks the straight way. The
    // field still starts from the target, and the robot is routed over the short wall's end.
    let robots = [Vector::new(0.0, 0.0)];
    let targets = [Vector::new(0.19, -0.1)];
    let mut pts = wall(0.2, -0.4, 0.1);
    pts.extend(wall(0.1, -0.3, 0.02));
    let (_, pulls, _) = run_per(params(Some(RouteParams::default())), &robots, &targets, &pts, 1);
    let u = pulls[0].expect("the robot is routed");
    assert!(u.y > 0.1, "over the short wall's upper end: {u:?}");
}

#[test]
fn a_robot_routed_to_its_own_target_keeps_its_cohesion() {
    // As `a_robot_on_a_long_detour_gives_up_its_cohesion`, with per-robot targets: the
    // formation's robots keep their negative pressure (the settling rule fades it near the target).
    let robots = [Vector::new(0.0, 0.0), Vector::new(0.35, 0.1)];
    let targets = [Vector::new(0.6, 0.0), Vector::new(0.6, 0.1)];
    let pts = wall(0.2, -0.5, 0.5);
    let (on, pulls, _) = run_per(params(Some(RouteParams::default())), &robots, &targets, &pts, 1);
    let (kept, _, _) = run_per(
        params(Some(RouteParams { no_cohesion_when_routed: false, ..RouteParams::default() })),
        &robots,
        &targets,
        &pts,
        1,
    );
    assert!(pulls[0].is_some());
    assert!(on[0].pressure < 0.0, "{}", on[0].pressure);
    assert_eq!(on[0].pressure, kept[0].pressure);
}

#[test]
fn route_parameters_are_validated_by_name() {
    for (r, key) in [
        (RouteParams { cell: 0.0, ..RouteParams::default() }, "route.cell"),
        (RouteParams { inflate: -1.0, ..RouteParams::default() }, "route.inflate"),
        (RouteParams { unknown_cost: 0, ..RouteParams::default() }, "route.unknown_cost"),
        (RouteParams { sectors: 33, ..RouteParams::default() }, "route.sectors"),
        (RouteParams { cohesion_detour: 0.5, ..RouteParams::default() }, "route.cohesion_detour"),
        (RouteParams { lookahead: 0, ..RouteParams::default() }, "route.lookahead"),
    ] {
        let e = SphController::new(SphParams { route: Some(r), ..SphParams::default() }, 1).unwrap_err();
        assert!(e.to_string().contains(key), "{e} should name {key}");
    }
}

#[test]
fn the_field_is_rebuilt_only_when_the_points_or_the_visits_change() {
    let (robot, goal) = (Vector::new(0.0, 0.0), Vector::new(0.6, 0.0));
    let mut c = SphController::new(params(Some(RouteParams::default())), 1).unwrap();
    c.record_force_terms(true);
    for p in wall(0.2, -0.4, 0.1) {
        c.add_collision_point(p).unwrap();
    }
    let obs = [RobotObservation::new(robot, 0.0)];
    let mut out = [Command::default()];
    let mut step =
        |c: &mut SphController| c.step(&Observation::new(&obs, Targets::Single(goal)), &mut out).unwrap();
    step(&mut c);
    let first = c.route_builds();
    assert!(first >= 1);
    // A robot standing still on a field whose points do not change: no rebuild.
    for _ in 0..50 {
        step(&mut c);
    }
    assert_eq!(c.route_builds(), first);
    // A new point: rebuilt once, no sooner than `refresh` cycles after the last rebuild.
    c.add_collision_point(Vector::new(0.2, 0.3)).unwrap();
    for _ in 0..50 {
        step(&mut c);
    }
    assert_eq!(c.route_builds(), first + 1);
}

/// Step `c` once with `robots` (heading 0) towards `goal`, with an optional workspace and
/// measured poses; robot 0's force terms.
fn step_with(
    c: &mut SphController,
    robots: &[Vector],
    measured: Option<&[Vector]>,
    goal: Vector,
    workspace: Option<Workspace>,
) -> ForceTerms {
    let obs: Vec<_> = robots.iter().map(|&b| RobotObservation::new(b, 0.0)).collect();
    let meas: Option<Vec<_>> = measured.map(|m| m.iter().map(|&b| RobotObservation::new(b, 0.0)).collect());
    let mut o = Observation::new(&obs, Targets::Single(goal));
    if let Some(w) = workspace {
        o = o.with_workspace(w);
    }
    o.measured = meas.as_deref();
    let mut out = vec![Command::default(); robots.len()];
    c.step(&o, &mut out).unwrap();
    c.force_terms().expect("force terms are recorded")[0]
}

fn controller(route: RouteParams, n: usize, points: &[Vector]) -> SphController {
    let mut c = SphController::new(params(Some(route)), n).unwrap();
    c.record_force_terms(true);
    for &q in points {
        c.add_collision_point(q).unwrap();
    }
    c
}

#[test]
fn the_workspace_closes_the_way_round_beyond_its_edge() {
    let (robot, goal) = (Vector::new(0.0, 0.0), Vector::new(0.6, 0.0));
    // A wall from y = −0.1 to 0.5 m: the short way is round its lower end, which the workspace
    // (y ≥ −0.05 m) leaves outside; the way round the upper end is inside.
    let pts = wall(0.2, -0.1, 0.5);
    let ws = Workspace::new(Vector::new(-0.5, -0.05), Vector::new(1.0, 1.0));
    let mut open = controller(RouteParams::default(), 1, &pts);
    let mut closed = controller(RouteParams::default(), 1, &pts);
    let free = step_with(&mut open, &[robot], None, goal, None);
    let inside = step_with(&mut closed, &[robot], None, goal, Some(ws));
    assert!(pull(&free).y < -0.3, "without a workspace, round the nearer lower end: {:?}", free.position);
    assert!(pull(&inside).y > 0.3, "inside the workspace, round the upper end: {:?}", inside.position);
}

#[test]
fn a_bad_workspace_is_an_error_naming_the_corner() {
    let mut c = controller(RouteParams::default(), 1, &[]);
    let obs = [RobotObservation::new(Vector::zeros(), 0.0)];
    let mut out = [Command::default()];
    let ws = Workspace::new(Vector::new(1.0, 0.0), Vector::new(0.5, 1.0));
    let e =
        c.step(&Observation::new(&obs, Targets::Single(Vector::new(0.3, 0.0))).with_workspace(ws), &mut out);
    assert!(e.unwrap_err().to_string().contains("workspace.max.x"));
}

/// A wall of points across the way at x = 0.2 m, from y = −0.6 to 0.6 m; robot 0 at
/// (0.01, 0.01) m (a cell centre), the goal straight ahead.
fn across() -> (Vec<Vector>, Vector, Vector) {
    (wall(0.2, -0.6, 0.6), Vector::new(0.01, 0.01), Vector::new(0.61, 0.01))
}

/// Robot 1 walks along y = 0.01 m from x = 0.01 to 0.61 m, through the wall of points, with
/// `measured` poses that stop `before` the wall (or none: the poses are the measured ones);
/// then robot 0's routed pull after a rebuild.
fn walk_through(route: RouteParams, before: Option<Real>) -> Option<Vector> {
    let (pts, robot, goal) = across();
    let mut c = controller(route, 2, &pts);
    for k in 0..=(30 + route.refresh) {
        let b = Vector::new(0.01 + 0.02 * k.min(30) as Real, 0.01);
        let meas = before.map(|x| [robot, Vector::new(b.x.min(x), b.y)]);
        step_with(&mut c, &[robot, b], meas.as_ref().map(|m| &m[..]), goal, None);
    }
    c.route_pull(0)
}

#[test]
fn a_walked_way_is_open_whatever_the_points_say() {
    let open = walk_through(RouteParams::default(), None);
    assert!(open.is_none_or(|u| u.y.abs() < 1e-6), "the walked row is open, the pull straight: {open:?}");
    let closed = walk_through(RouteParams { visits_open: false, ..RouteParams::default() }, None);
    assert!(closed.is_some_and(|u| u.y.abs() > 0.3), "without `visits_open` the wall holds: {closed:?}");
}

#[test]
fn visits_come_from_the_measured_poses_not_the_prediction() {
    // The measured robot stops 0.05 m before the wall of points while the poses the controller
    // steers by (a prediction) walk through it: the wall holds.
    let stopped = walk_through(RouteParams::default(), Some(0.15));
    assert!(stopped.is_some_and(|u| u.y.abs() > 0.3), "only the measured poses visit: {stopped:?}");
    // Measured poses that walk through it open it.
    let through = walk_through(RouteParams::default(), Some(1.0));
    assert!(through.is_none_or(|u| u.y.abs() < 1e-6), "{through:?}");
}

#[test]
fn a_routed_robot_on_a_walked_way_gets_no_repulsion_against_its_pull() {
    // The wall of the first test, and robot 1 walks round its upper end: up x = 0.03 m to
    // y = 0.21 m, then along y = 0.21 m to x = 0.61 m. Robot 0 stays at (0.01, 0.01) m (its
    // effective centre in the cell of x = 0.03 m) with a point on the walked way above it.
    let goal = Vector::new(0.61, 0.01);
    let robot = Vector::new(0.01, 0.01);
    let mut pts = wall(0.2, -0.4, 0.1);
    pts.push(Vector::new(0.025, 0.06));
    let walk: Vec<_> = (0..=10)
        .map(|k| Vector::new(0.03, 0.01 + 0.02 * k as Real))
        .chain((1..=29).map(|k| Vector::new(0.03 + 0.02 * k as Real, 0.21)))
        .collect();
    let terms = |route: RouteParams| {
        let mut c = controller(route, 2, &pts);
        let mut t = ForceTerms::default();
        for &b in walk.iter().chain(core::iter::repeat_n(walk.last().unwrap(), 6)) {
            t = step_with(&mut c, &[robot, b], None, goal, None);
        }
        (t, c.route_pull(0).expect("routed"))
    };
    let (yielded, uy) = terms(RouteParams::default());
    let (kept, uk) = terms(RouteParams { yield_on_known_way: false, ..RouteParams::default() });
    assert!(uy.y > 0.5 && uk.y > 0.5, "routed up the walked column: {uy:?} {uk:?}");
    assert!(kept.obstacle.dot(&uk) < -1e-3, "the point above repels against the pull: {:?}", kept.obstacle);
    assert!(
        yielded.obstacle.dot(&uy) > -1e-6,
        "on a walked way nothing repels against it: {:?}",
        yielded.obstacle
    );
    // The part across the pull is kept.
    let across = |t: &ForceTerms, u: Vector| t.obstacle - u * t.obstacle.dot(&u);
    assert!((across(&yielded, uy) - across(&kept, uk)).norm() < 1e-3 * kept.obstacle.norm().max(1.0));
}

#[test]
fn the_pull_aims_at_a_cell_in_sight_not_through_the_wall_end() {
    // Just below and left of the upper end of a wall, the way runs up and over the end.
    let (robot, goal) = (Vector::new(0.15, 0.05), Vector::new(0.61, 0.01));
    let pts = wall(0.2, -0.4, 0.1);
    let dir = |route: RouteParams| {
        let mut c = controller(route, 1, &pts);
        step_with(&mut c, &[robot], None, goal, None);
        c.route_pull(0).expect("routed")
    };
    let sight = dir(RouteParams::default());
    let blind = dir(RouteParams { aim_in_sight: false, ..RouteParams::default() });
    // The ray along the pull keeps clear of the wall's points (0.03 m inflation) for 0.08 m
    // in sight; the last cell of the lookahead lies behind the wall's end.
    let clearance = |u: Vector| {
        (1..=8)
            .map(|k| robot + u * (0.01 * k as Real))
            .map(|q| pts.iter().map(|p| (q - p).norm()).fold(Real::INFINITY, Real::min))
            .fold(Real::INFINITY, Real::min)
    };
    assert!(clearance(sight) >= 0.03, "in sight: {sight:?}, clearance {}", clearance(sight));
    assert!(clearance(blind) < 0.03, "the last cell cuts the end: {blind:?}, clearance {}", clearance(blind));
}

/// A closed box of points round the origin, x and y in [−0.2, 0.2] m every 0.02 m, but for a
/// narrow gap in its top side: the top's points stop at x = ±0.044 m (0.088 m apart, within
/// the join, while each alone leaves the cells at the gap's middle free).
fn box_with_a_narrow_gap() -> Vec<Vector> {
    let mut pts = Vec::new();
    for k in 0..=20 {
        let t = -0.2 + 0.02 * k as Real;
        pts.push(Vector::new(-0.2, t));
        pts.push(Vector::new(0.2, t));
        pts.push(Vector::new(t, -0.2));
    }
    for k in 0..=7 {
        let x = 0.044 + 0.022 * k as Real;
        pts.push(Vector::new(x, 0.2));
        pts.push(Vector::new(-x, 0.2));
    }
    pts
}

#[test]
fn a_gap_the_joins_close_reopens_when_the_field_shuts_the_robots_in() {
    let (robot, goal) = (Vector::new(0.01, 0.01), Vector::new(0.6, 0.01));
    let pts = box_with_a_narrow_gap();
    let mut reopened = controller(RouteParams::default(), 1, &pts);
    let mut shut = controller(RouteParams { reopen_when_enclosed: false, ..RouteParams::default() }, 1, &pts);
    let out = step_with(&mut reopened, &[robot], None, goal, None);
    let stuck = step_with(&mut shut, &[robot], None, goal, None);
    // Shut in, the robot gets the straight pull, which presses it on the box's right side.
    assert!(pull(&stuck).y.abs() < 1e-6, "shut in: the straight pull, {:?}", stuck.position);
    assert_eq!(shut.route_pull(0), None);
    // Reopened, the field leads it up to the gap in the top.
    assert!(pull(&out).y > 0.5, "the pull leans to the gap above: {:?}", out.position);
    // With the gap as wide as the join, nothing is shut in and both fields agree to the bit.
    let wide: Vec<Vector> = pts
        .iter()
        .map(|&q| if q.y == 0.2 && q.x.abs() < 0.19 { Vector::new(q.x * 1.1, q.y) } else { q })
        .collect();
    let a = step_with(&mut controller(RouteParams::default(), 1, &wide), &[robot], None, goal, None);
    let b = step_with(
        &mut controller(RouteParams { reopen_when_enclosed: false, ..RouteParams::default() }, 1, &wide),
        &[robot],
        None,
        goal,
        None,
    );
    assert_eq!(a, b);
    assert!(pull(&a).y > 0.5, "the wide gap is open to both: {:?}", a.position);
}
