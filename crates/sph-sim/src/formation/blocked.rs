//! Blocked targets: a target the swarm's own contacts show to be out of reach is moved to the
//! nearest free place (docs/formation.md, "Blocked targets").
//!
//! A shape drawn over an obstacle the robots cannot see has targets no robot can hold. The
//! robot given one presses against the obstacle just short of it, on the places of the
//! targets around it, and the robots given those stand elsewhere. The assignment cannot know
//! which targets those are; the controller's collision points tell it.
//!
//! **The rule.** At every solve of the assignment ([`super::REASSIGN_EVERY`] cycles, 1 s),
//! target `t` counts one *held* solve when no robot's centre has been near it (in its cell of
//! known free space or the eight around it: a place a robot stood next to is reachable) and
//! some robot `i`, whichever target it has, is a *witness*:
//! - it is farther than the tolerance plus a robot radius from `t` (a target the robot can
//!   hold from where it stands is not blocked) and within [`BLOCK_REACH_M`] of it;
//! - it moved less than [`HELD_MOVE_M`] since the last solve;
//! - a collision point lies within [`CONTACT_REACH_M`] of it, within 60° of the way to `t`;
//! - no other robot's centre lies within 60° of that way and across it (a robot held by a
//!   neighbour is not held by the obstacle; a neighbour beside it holds nothing).
//!
//! The witness need not be the robot given `t`: that robot is often held farther back,
//! behind the robots pressed against the obstacle in front of `t`.
//!
//! After [`HELD_SOLVES`] held solves in a row, `t` is *blocked*: it moves to the free place
//! nearest the witness, searched on rings round `t` out to [`SEARCH_RADIUS_M`]: a place some
//! robot's centre has been (known free space: beyond the contact nothing is known), inside the
//! field by a robot radius, at least the shape's spacing (clamped to two to three robot radii)
//! from every other target and from every blocked target's first place, and at least
//! [`CONTACT_REACH_M`] from every collision point. Where no place is free, the target stays and
//! the test runs again at the next solve. A blocked target stays moved for the rest of the run.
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
    /// Each target's held solves in a row.
    held: Vec<u8>,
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

    /// Apply the rule at a solve (control cycle `cycle`): robots at `positions` (m), the
    /// shape's `targets` (m, moved in place), collision `points` (m). Returns how many targets
    /// moved.
    pub fn apply(
        &mut self,
        cycle: u64,
        positions: &[Vector],
        targets: &mut [Vector],
        points: &[Vector],
    ) -> usize {
        let n = positions.len();
        if self.last.len() != n || self.held.len() != targets.len() {
            self.last = positions.to_vec();
            self.held = vec![0; targets.len()];
            return 0;
        }
        // The robots held since the last solve, each with the points of its own contacts.
        let c2 = CONTACT_REACH_M * CONTACT_REACH_M;
        let still: Vec<(usize, Vec<Vector>)> = (0..n)
            .filter(|&i| (positions[i] - self.last[i]).norm() < HELD_MOVE_M)
            .filter_map(|i| {
                let own: Vec<Vector> =
                    points.iter().filter(|p| (*p - positions[i]).norm_squared() <= c2).copied().collect();
                (!own.is_empty()).then_some((i, own))
            })
            .collect();
        let mut count = 0;
        for j in 0..targets.len() {
            let t = targets[j];
            let witness = if self.moved.iter().any(|m| m.target == j) || self.known_near(t) {
                None
            } else {
                still.iter().find(|(i, own)| {
                    held_short(positions[*i], t, self.tolerance, own) && !robot_in_the_way(*i, positions, t)
                })
            };
            let Some((i, _)) = witness else {
                self.held[j] = 0;
                continue;
            };
            self.held[j] = self.held[j].saturating_add(1);
            if self.held[j] >= HELD_SOLVES
                && let Some(to) = self.free_place(j, positions[*i], targets, points)
            {
                self.moved.push(Relocation { target: j, from: [t.x, t.y], to: [to.x, to.y], cycle });
                targets[j] = to;
                self.held[j] = 0;
                count += 1;
            }
        }
        self.last.copy_from_slice(positions);
        count
    }

    /// Whether some robot's centre has been in the visit cell of `t` or one of the eight
    /// around it (within about 1.5 cells, 0.034 m): a target next to where a robot stood is
    /// reachable. `true` for a position no cell index holds, which is then never moved.
    fn known_near(&self, t: Vector) -> bool {
        let Some((ci, cj)) = cell(t) else { return true };
        (-1..=1).any(|a| (-1..=1).any(|b| self.visited.contains(&(ci + a, cj + b))))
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
/// centre within 60° of the way (cos 60° = 0.5; a neighbour beside the robot does not hold it
/// back), within a robot diameter of the segment and short of the target by less than a
/// robot radius.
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
        k != i
            && along > 0.5 * q.norm()
            && along < d + ROBOT_RADIUS
            && (q - u * along).norm() < 2.0 * ROBOT_RADIUS
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: Real, y: Real) -> Vector {
        Vector::new(x, y)
    }

    /// Mark every place of a 1 × 1 m field with x ≤ `x_max` (m) as visited.
    fn known_up_to(rule: &mut BlockedRule, x_max: Real) {
        let cols = (x_max / 0.01).floor() as usize;
        let grid: Vec<Vector> = (0..cols)
            .flat_map(|i| (0..100).map(move |k| v(0.005 + 0.01 * i as Real, 0.005 + 0.01 * k as Real)))
            .chain((0..100).map(|k| v(x_max, 0.005 + 0.01 * k as Real)))
            .collect();
        rule.visit(&grid);
    }

    /// The near side of a wall at x = 0.5: every place a robot's centre can reach (x ≤ 0.4775).
    fn near_side_known(rule: &mut BlockedRule) {
        known_up_to(rule, 0.5 - ROBOT_RADIUS);
    }

    /// Two robots; robot 0 is pressed against a wall at x = 0.5 with target 0 0.05 m behind
    /// it, robot 1 stands on target 1.
    fn pressed() -> (Vec<Vector>, Vec<Vector>, Vec<Vector>) {
        let robots = vec![v(0.4775, 0.4), v(0.3, 0.4)];
        let targets = vec![v(0.53, 0.4), v(0.3, 0.4)];
        let points = vec![v(0.49, 0.4)];
        (robots, targets, points)
    }

    /// Moves over `solves` solves of the rule, 10 cycles apart.
    fn run(
        rule: &mut BlockedRule,
        robots: &[Vector],
        targets: &mut [Vector],
        points: &[Vector],
        solves: u64,
    ) -> usize {
        (0..solves).map(|k| rule.apply(10 * k, robots, targets, points)).sum()
    }

    #[test]
    fn a_target_behind_the_robots_own_contact_moves_after_two_held_solves() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        assert_eq!(
            rule.apply(0, &robots, &mut targets, &points),
            0,
            "the first solve only records positions"
        );
        assert_eq!(rule.apply(10, &robots, &mut targets, &points), 0, "one held solve is not enough");
        assert_eq!(rule.apply(20, &robots, &mut targets, &points), 1);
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
        assert_eq!(run(&mut rule, &robots, &mut targets, &points, 4), 0);
        assert_eq!(rule.moved().len(), 1);
    }

    #[test]
    fn no_point_no_move_and_no_far_targets() {
        let (robots, targets, points) = pressed();
        // No collision point: a robot held by its neighbours keeps its target.
        let mut t = targets.clone();
        let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        assert_eq!(run(&mut rule, &robots, &mut t, &[], 5), 0);
        // A target beyond the reach, past a wall the robot may go round.
        let mut t = targets.clone();
        t[0] = v(0.4775 + BLOCK_REACH_M + 0.01, 0.4);
        let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        assert_eq!(run(&mut rule, &robots, &mut t, &points, 5), 0);
        // A point behind the robot, away from its target.
        let mut t = targets.clone();
        let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        assert_eq!(run(&mut rule, &robots, &mut t, &[v(0.46, 0.4)], 5), 0);
    }

    #[test]
    fn a_moving_robot_restarts_the_count() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        rule.apply(0, &robots, &mut targets, &points);
        rule.apply(10, &robots, &mut targets, &points);
        // The robot moves 3 cm between solves: not held.
        let moved = vec![robots[0] + v(0.0, 0.03), robots[1]];
        assert_eq!(rule.apply(20, &moved, &mut targets, &points), 0);
        assert_eq!(rule.apply(30, &moved, &mut targets, &points), 0, "one held solve after the move");
        assert_eq!(rule.apply(40, &moved, &mut targets, &points), 1);
    }

    #[test]
    fn a_robot_held_by_a_neighbour_in_front_keeps_its_target() {
        // Robot 0 at x = 0.4 with a point just in front of it and its target 0.08 m on.
        let targets = vec![v(0.48, 0.4), v(0.2, 0.6)];
        let points = vec![v(0.42, 0.4)];
        let moves = |neighbour: Vector| {
            let robots = vec![v(0.4, 0.4), neighbour];
            let mut t = targets.clone();
            let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
            known_up_to(&mut rule, 0.42);
            run(&mut rule, &robots, &mut t, &points, 5)
        };
        assert_eq!(moves(v(0.445, 0.4)), 0, "the neighbour in front holds it, not an obstacle");
        assert_eq!(moves(v(0.415, 0.4425)), 1, "a neighbour touching it from the side holds nothing back");
        assert_eq!(moves(v(0.2, 0.6)), 1, "with the way clear the same evidence moves the target");
    }

    #[test]
    fn a_settled_neighbours_contact_shows_a_target_whose_own_robot_is_held_far_back() {
        // Robot 0 stands on its own target against the wall at x = 0.5; target 1 lies behind
        // the wall, and robot 1, given it, is held back at x = 0.3 (by the crowd, say).
        let robots = vec![v(0.4775, 0.4), v(0.3, 0.4)];
        let mut targets = vec![v(0.47, 0.4), v(0.53, 0.4)];
        let points = vec![v(0.49, 0.4)];
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        assert_eq!(run(&mut rule, &robots, &mut targets, &points, 3), 1);
        assert_eq!(rule.moved()[0].target, 1, "robot 0's own target, which it holds, stays");
        assert_eq!(targets[0], v(0.47, 0.4));
        assert!(targets[1].x < 0.5, "{:?} lies beyond the wall", targets[1]);
    }

    #[test]
    fn a_target_next_to_where_a_robot_stood_stays() {
        // A target 4 mm in front of the wall at x = 0.5: a robot pressed on the wall 5 cm off
        // it, with its contact towards it, is held short of it as of a target inside the wall.
        let robots = vec![v(0.4775, 0.35)];
        let points = vec![v(0.49, 0.36)];
        let face = v(0.496, 0.4);
        let moves = |known: Real| {
            let mut t = vec![face];
            let mut rule = BlockedRule::new(&t, (1.0, 1.0), ROBOT_RADIUS);
            known_up_to(&mut rule, known);
            run(&mut rule, &robots, &mut t, &points, 5)
        };
        assert_eq!(moves(0.5 - ROBOT_RADIUS), 0, "robots have stood next to it at the wall: reachable");
        assert_eq!(moves(0.44), 1, "with the wall's near side unknown the same evidence moves it");
    }

    #[test]
    fn only_visited_places_are_free() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        assert_eq!(run(&mut rule, &robots, &mut targets, &points, 4), 0, "nothing is known free");
        near_side_known(&mut rule);
        assert_eq!(rule.apply(40, &robots, &mut targets, &points), 1, "the count carried on");
    }

    #[test]
    fn a_change_in_the_robot_count_restarts_the_rule() {
        let (robots, mut targets, points) = pressed();
        let mut rule = BlockedRule::new(&targets, (1.0, 1.0), ROBOT_RADIUS);
        near_side_known(&mut rule);
        rule.apply(0, &robots, &mut targets, &points);
        rule.apply(10, &robots, &mut targets, &points);
        assert_eq!(rule.apply(20, &robots[..1], &mut targets, &points), 0, "positions recorded afresh");
        assert_eq!(rule.apply(30, &robots[..1], &mut targets, &points), 0);
        assert_eq!(rule.apply(40, &robots[..1], &mut targets, &points), 1);
    }

    #[test]
    fn without_a_free_place_the_target_stays() {
        // A field barely larger than the robot: no place a robot radius inside it is free.
        let robots = vec![v(0.03, 0.03)];
        let mut targets = vec![v(0.06, 0.03)];
        let points = vec![v(0.04, 0.03)];
        let mut rule = BlockedRule::new(&targets, (0.07, 0.06), ROBOT_RADIUS);
        rule.visit(&[v(0.01, 0.01), v(0.03, 0.03)]);
        assert_eq!(run(&mut rule, &robots, &mut targets, &points, 4), 0);
        assert_eq!(targets[0], v(0.06, 0.03));
    }
}
