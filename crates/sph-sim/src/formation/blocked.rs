//! Blocked targets: a target the swarm's own contacts show to be out of reach is moved to the
//! nearest free place (docs/formation.md, "Blocked targets").
//!
//! A shape drawn over an obstacle the robots cannot see has targets no robot can hold. The
//! robot given one presses against the obstacle just short of it, on the places of the
//! targets around it, and the robots given those stand elsewhere. The assignment cannot know
//! which targets those are; the controller's collision points tell it.
//!
//! **The rule.** At every solve of the assignment ([`super::REASSIGN_EVERY`] cycles, 1 s),
//! robot `i` with target `t` counts one *held* solve when all of these hold:
//! - it is farther than the tolerance plus a robot radius from `t` (a target the robot can
//!   hold from where it stands is not blocked) and within [`BLOCK_REACH_M`] of it;
//! - it moved less than [`HELD_MOVE_M`] since the last solve;
//! - a collision point lies within [`CONTACT_REACH_M`] of it, within 60° of the way to `t`;
//! - no other robot's body is in that way (a robot held by a neighbour is not held by the
//!   obstacle).
//!
//! After [`HELD_SOLVES`] held solves in a row with the same target, `t` is *blocked*: it moves
//! to the free place nearest the robot, searched on rings round `t` out to [`SEARCH_RADIUS_M`]:
//! a place some robot's centre has been (known free space: beyond the contact nothing is
//! known), inside the field by a robot radius, at least the shape's spacing (clamped to two to
//! three robot radii) from every other target and from every blocked target's first place, and
//! at least [`CONTACT_REACH_M`] from every collision point. Where no place is free, the target
//! stays and the test runs again at the next solve. A blocked target stays moved for the rest of the run.
//!
//! The evaluator is not told: it keeps judging the shape's own targets by the true geometry.
//! A controller that records no points (`rvo-assign`, `bound`, `sph`) never blocks a target.

use std::collections::HashSet;

use serde::{Deserialize, Serialize};
use sph_core::math::{Real, Vector};

use crate::convert::na_from_array;

use crate::scenario::ROBOT_RADIUS;

/// Farthest a target may lie from the robot held short of it to be taken as blocked, m: 0.09,
/// two robot diameters. A target this close beyond the robot's own contact is inside the
/// obstacle, or just past a wall thinner than a diameter (which the rule cannot tell apart);
/// a target farther on may lie past a wall the robot can go round, and is left to the
/// controller.
pub const BLOCK_REACH_M: Real = 4.0 * ROBOT_RADIUS;

/// A robot that moved less than this over one solve interval (1 s) is held, m: 0.02, a fifth
/// of the goal's usual speed threshold (0.1 m/s) sustained for the whole second.
pub const HELD_MOVE_M: Real = 0.02;

/// Held solves in a row before the target is taken as blocked: 2 (2 s), so that a robot
/// pausing against an obstacle while its neighbours pass does not give its target up.
pub const HELD_SOLVES: u8 = 2;

/// A collision point this close to a robot's body centre is its own contact, m: two robot
/// radii (0.045), the reach of a point recorded at the robot's effective centre or in front
/// of it. The same distance keeps a moved target clear of the recorded contacts.
pub const CONTACT_REACH_M: Real = 2.0 * ROBOT_RADIUS;

/// How far from a blocked target a free place is searched, m: 0.3, a few lattice spacings of
/// any shape the schema accepts; beyond it the target stays (and is tested again).
pub const SEARCH_RADIUS_M: Real = 0.3;

/// Side of the cells of known free space, m: a robot radius (0.0225), fine enough that a
/// visited cell lies within a radius of where a robot's centre has been.
pub const VISIT_CELL_M: Real = ROBOT_RADIUS;

/// One target moved by the rule, as the trial record keeps it
/// ([`FormationRecord::relocated_targets`](super::FormationRecord::relocated_targets)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relocation {
    /// The target's index in the shape's sample order.
    pub target: usize,
    /// Where the shape put it, m.
    pub from: [Real; 2],
    /// Where it went, m.
    pub to: [Real; 2],
    /// The control cycle of the move.
    pub cycle: u64,
}

/// The rule's state over a run.
#[derive(Debug, Clone)]
pub struct BlockedRule {
    /// Field size, m.
    field: (Real, Real),
    /// How far a moved target keeps from the others, m: the smallest distance between two of
    /// the shape's targets, within [2, 3] robot radii (a sparse shape's targets need not be
    /// kept that far apart, and the search would then find no place).
    spacing: Real,
    /// Occupied within this distance, m.
    tolerance: Real,
    /// Each robot's position at the last solve, m.
    last: Vec<Vector>,
    /// Each robot's held solves in a row, and the target they were counted for.
    held: Vec<(u8, usize)>,
    /// The targets moved so far, in order.
    moved: Vec<Relocation>,
    /// Cells ([`VISIT_CELL_M`]) some robot's centre has been in.
    visited: HashSet<(i32, i32)>,
}

impl BlockedRule {
    /// The rule for a shape with `targets` (m) on a `field` (width, height, m), occupied within
    /// `tolerance` (m).
    pub fn new(targets: &[Vector], field: (Real, Real), tolerance: Real) -> Self {
        let mut spacing = Real::INFINITY;
        for (i, a) in targets.iter().enumerate() {
            for b in &targets[i + 1..] {
                spacing = spacing.min((a - b).norm());
            }
        }
        BlockedRule {
            field,
            spacing: if spacing.is_finite() {
                spacing.clamp(2.0 * ROBOT_RADIUS, 3.0 * ROBOT_RADIUS)
            } else {
                2.0 * ROBOT_RADIUS
            },
            tolerance,
            last: Vec::new(),
            held: Vec::new(),
            moved: Vec::new(),
            visited: HashSet::new(),
        }
    }

    /// Mark the cells of the robots' centres `positions` (m) as known free space; called every
    /// control cycle.
    pub fn visit(&mut self, positions: &[Vector]) {
        self.visited.extend(positions.iter().filter_map(|p| cell(*p)));
    }

    /// The targets moved so far.
    pub fn moved(&self) -> &[Relocation] {
        &self.moved
    }

    /// Apply the rule at a solve (control cycle `cycle`): robots at `positions` (m), robot `i`
    /// with target `assignment[i]` of `targets` (m, moved in place), collision `points` (m).
    /// Returns how many targets moved; 0, with nothing changed, for an `assignment` that is
    /// not one target index per robot.
    pub fn apply(
        &mut self,
        cycle: u64,
        positions: &[Vector],
        assignment: &[usize],
        targets: &mut [Vector],
        points: &[Vector],
    ) -> usize {
        let n = positions.len();
        if assignment.len() != n || assignment.iter().any(|&j| j >= targets.len()) {
            return 0;
        }
        if self.last.len() != n {
            self.last = positions.to_vec();
            self.held = vec![(0, usize::MAX); n];
            return 0;
        }
        let mut count = 0;
        for i in 0..n {
            let j = assignment[i];
            let (x, t) = (positions[i], targets[j]);
            let moved = (x - self.last[i]).norm();
            let blocked_now = !self.moved.iter().any(|m| m.target == j)
                && moved < HELD_MOVE_M
                && held_short(x, t, self.tolerance, points)
                && !robot_in_the_way(i, positions, t);
            self.held[i] = match (blocked_now, self.held[i]) {
                (false, _) => (0, j),
                (true, (k, prev)) if prev == j => (k.saturating_add(1), j),
                (true, _) => (1, j),
            };
            if self.held[i].0 >= HELD_SOLVES
                && let Some(to) = self.free_place(j, x, targets, points)
            {
                self.moved.push(Relocation { target: j, from: [t.x, t.y], to: [to.x, to.y], cycle });
                targets[j] = to;
                self.held[i] = (0, j);
                count += 1;
            }
        }
        self.last.copy_from_slice(positions);
        count
    }

    /// The free place nearest `robot` for target `j` (module docs), or `None`.
    fn free_place(&self, j: usize, robot: Vector, targets: &[Vector], points: &[Vector]) -> Option<Vector> {
        let origin = targets[j];
        let step = 0.5 * self.spacing;
        let rings = (SEARCH_RADIUS_M / step).floor() as usize;
        let (w, h) = self.field;
        let s2 = self.spacing * self.spacing * (1.0 - 1e-4);
        let c2 = CONTACT_REACH_M * CONTACT_REACH_M;
        let mut best: Option<(Real, Vector)> = None;
        for k in 1..=rings {
            let radius = k as Real * step;
            let count = 6 * k;
            for a in 0..count {
                let angle = core::f32::consts::TAU as Real * a as Real / count as Real;
                let c = origin + Vector::new(radius * angle.cos(), radius * angle.sin());
                let inside = c.x >= ROBOT_RADIUS
                    && c.y >= ROBOT_RADIUS
                    && c.x <= w - ROBOT_RADIUS
                    && c.y <= h - ROBOT_RADIUS;
                let free = inside
                    && cell(c).is_some_and(|k| self.visited.contains(&k))
                    && targets.iter().enumerate().all(|(m, t)| m == j || (c - t).norm_squared() >= s2)
                    && self.moved.iter().all(|m| (c - na_from_array(m.from)).norm_squared() >= s2)
                    && (c - origin).norm_squared() >= s2
                    && points.iter().all(|p| (c - p).norm_squared() >= c2);
                if free {
                    let d = (c - robot).norm_squared();
                    if best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, c));
                    }
                }
            }
        }
        best.map(|(_, c)| c)
    }
}

/// Whether a robot at `x` is held short of its target `t`: off it by more than `tolerance`
/// plus a robot radius, within [`BLOCK_REACH_M`] of it, with a collision point within [`CONTACT_REACH_M`] and
/// within 60° of the way to `t` (cos 60° = 0.5).
fn held_short(x: Vector, t: Vector, tolerance: Real, points: &[Vector]) -> bool {
    let to = t - x;
    let d = to.norm();
    if d <= tolerance + ROBOT_RADIUS || d > BLOCK_REACH_M {
        return false;
    }
    let c2 = CONTACT_REACH_M * CONTACT_REACH_M;
    points.iter().any(|p| {
        let q = p - x;
        let n2 = q.norm_squared();
        n2 <= c2 && q.dot(&to) > 0.5 * n2.sqrt() * d
    })
}

/// The visit cell of `p` (m), `None` for a position no cell index holds.
fn cell(p: Vector) -> Option<(i32, i32)> {
    let (x, y) = ((p.x / VISIT_CELL_M).floor(), (p.y / VISIT_CELL_M).floor());
    let fits = |v: Real| v.is_finite() && v.abs() < i32::MAX as Real / 2.0;
    (fits(x) && fits(y)).then_some((x as i32, y as i32))
}

/// Whether another robot's body lies across the way from robot `i` to its target `t`: its
/// centre within a robot diameter of the segment, past robot `i` and short of the target by
/// less than a robot radius.
fn robot_in_the_way(i: usize, positions: &[Vector], t: Vector) -> bool {
    let x = positions[i];
    let to = t - x;
    let d = to.norm();
    if d <= 0.0 {
        return false;
    }
    let u = to / d;
    positions.iter().enumerate().any(|(k, p)| {
        let q = p - x;
        let along = q.dot(&u);
        k != i && along > 0.0 && along < d + ROBOT_RADIUS && (q - u * along).norm() < 2.0 * ROBOT_RADIUS
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: Real, y: Real) -> Vector {
        Vector::new(x, y)
    }

    /// Mark everything left of x = 0.5 m of a 1 × 1 m field as visited (the wall's near side).
    fn near_side_known(rule: &mut BlockedRule) {
        let grid: Vec<Vector> = (0..50)
            .flat_map(|i| (0..100).map(move |k| v(0.005 + 0.01 * i as Real, 0.005 + 0.01 * k as Real)))
            .collect();
        rule.visit(&grid);
    }

    /// Two robots; robot 0 is pressed against a wall at x = 0.5 with its target 0.05 m behind
    /// it, robot 1 stands on its own target.
    fn pressed() -> (Vec<Vector>, Vec<Vector>, Vec<Vector>) {
        let robots = vec![v(0.4775, 0.4), v(0.3, 0.4)];
        let targets = vec![v(0.53, 0.4), v(0.3, 0.4)];
        let points = vec![v(0.49, 0.4)];
        (robots, targets, points)
    }

    #[test]
    fn a_target_behind_the_robots_own_contact_moves_after_two_held_solves() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        let a = [0, 1];
        assert_eq!(
            rule.apply(0, &robots, &a, &mut targets, &points),
            0,
            "the first solve only records positions"
        );
        assert_eq!(rule.apply(10, &robots, &a, &mut targets, &points), 0, "one held solve is not enough");
        assert_eq!(rule.apply(20, &robots, &a, &mut targets, &points), 1);
        let m = rule.moved()[0];
        assert_eq!((m.target, m.from, m.cycle), (0, [0.53, 0.4], 20));
        assert_eq!(targets[0], na_from_array(m.to));
        let (to, from) = (na_from_array(m.to), na_from_array(m.from));
        // The new place is known free space (this side of the wall) and free: off the other
        // target, the first place and the point.
        assert!(to.x < 0.5, "{to:?} lies beyond the wall, where no robot has been");
        assert!((to - targets[1]).norm() >= rule.spacing * 0.999);
        assert!((to - from).norm() >= rule.spacing * 0.999);
        assert!((to - points[0]).norm() >= CONTACT_REACH_M);
        // It is tested no more.
        assert_eq!(rule.apply(30, &robots, &a, &mut targets, &points), 0);
        assert_eq!(rule.apply(40, &robots, &a, &mut targets, &points), 0);
        assert_eq!(rule.moved().len(), 1);
    }

    #[test]
    fn no_point_no_move_and_no_far_targets() {
        let (robots, targets, points) = pressed();
        let a = [0, 1];
        // No collision point: a robot held by its neighbours keeps its target.
        let mut t = targets.clone();
        let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        for k in 0..5 {
            assert_eq!(rule.apply(10 * k, &robots, &a, &mut t, &[]), 0);
        }
        // A target beyond the reach, past a wall the robot may go round.
        let mut t = targets.clone();
        t[0] = v(0.4775 + BLOCK_REACH_M + 0.01, 0.4);
        let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        for k in 0..5 {
            assert_eq!(rule.apply(10 * k, &robots, &a, &mut t, &points), 0);
        }
        // A point behind the robot, away from its target.
        let mut t = targets.clone();
        let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        for k in 0..5 {
            assert_eq!(rule.apply(10 * k, &robots, &a, &mut t, &[v(0.46, 0.4)]), 0);
        }
    }

    #[test]
    fn a_moving_robot_or_a_new_target_restarts_the_count() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        rule.apply(0, &robots, &[0, 1], &mut targets, &points);
        rule.apply(10, &robots, &[0, 1], &mut targets, &points);
        // The robot moves 3 cm between solves: not held.
        let moved = vec![robots[0] + v(0.0, 0.03), robots[1]];
        assert_eq!(rule.apply(20, &moved, &[0, 1], &mut targets, &points), 0);
        assert_eq!(
            rule.apply(30, &moved, &[0, 1], &mut targets, &points),
            0,
            "one held solve after the move"
        );
        assert_eq!(rule.apply(40, &moved, &[0, 1], &mut targets, &points), 1);
    }

    #[test]
    fn a_robot_held_by_a_neighbour_keeps_its_target() {
        let targets = vec![v(0.47, 0.4), v(0.2, 0.6)];
        let points = vec![v(0.41, 0.4)];
        let run = |neighbour: Vector| {
            let robots = vec![v(0.4, 0.4), neighbour];
            let mut t = targets.clone();
            let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
            near_side_known(&mut rule);
            (0..5).map(|k| rule.apply(10 * k, &robots, &[0, 1], &mut t, &points)).sum::<usize>()
        };
        assert_eq!(run(v(0.445, 0.4)), 0, "the neighbour in the way holds it, not an obstacle");
        assert_eq!(run(v(0.2, 0.6)), 1, "with the way clear the same evidence moves the target");
    }

    #[test]
    fn only_visited_places_are_free() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        for k in 0..4 {
            assert_eq!(
                rule.apply(10 * k, &robots, &[0, 1], &mut targets, &points),
                0,
                "nothing is known free"
            );
        }
        near_side_known(&mut rule);
        assert_eq!(rule.apply(40, &robots, &[0, 1], &mut targets, &points), 1, "the count carried on");
    }

    #[test]
    fn a_mismatched_assignment_changes_nothing() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        for k in 0..4 {
            assert_eq!(rule.apply(10 * k, &robots, &[0], &mut targets, &points), 0);
            assert_eq!(rule.apply(10 * k, &robots, &[0, 7], &mut targets, &points), 0);
        }
        assert_eq!(targets, pressed().1);
    }

    #[test]
    fn without_a_free_place_the_target_stays() {
        // A field barely larger than the robot: no place a robot radius inside it is free.
        let robots = vec![v(0.03, 0.03)];
        let mut targets = vec![v(0.06, 0.03)];
        let points = vec![v(0.04, 0.03)];
        let mut rule = BlockedRule::new(&targets, (0.07, 0.06), ROBOT_RADIUS);
        rule.visit(&[v(0.01, 0.01), v(0.03, 0.03), v(0.05, 0.05)]);
        for k in 0..4 {
            assert_eq!(rule.apply(10 * k, &robots, &[0], &mut targets, &points), 0);
        }
        assert_eq!(targets[0], v(0.06, 0.03));
    }
}
