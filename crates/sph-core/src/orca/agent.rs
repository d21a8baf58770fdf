//! `Agent::computeNewVelocity`: the obstacle and agent ORCA lines of one agent, then the linear
//! programs.

use alloc::vec::Vec;

use super::lp::{Line, linear_program2, linear_program3};
use super::obstacle::ObstacleVertex;
use super::simulator::AgentParams;
use super::{RVO_EPSILON, abs, abs_sq, det, div, dot, normalize, scale};
use crate::math::{Real, Vector, sqrt};

/// What [`compute_new_velocity`] needs to know about the agent itself.
pub(crate) struct SelfAgent {
    pub position: Vector,
    pub velocity: Vector,
    pub pref_velocity: Vector,
    pub params: AgentParams,
}

/// Read-only views of every agent's state (old positions and velocities).
pub(crate) struct Agents<'a> {
    pub position: &'a [Vector],
    pub velocity: &'a [Vector],
    pub params: &'a [AgentParams],
}

/// The outcome for one agent.
pub(crate) struct Outcome {
    pub new_velocity: Vector,
    pub num_obst_lines: usize,
    /// The line `linearProgram2` failed on, or the number of lines.
    pub lp2_fail: usize,
}

/// Compute the ORCA lines of one agent into `lines` (appended after `lines.len()`) and solve
/// for its new velocity.
#[allow(clippy::too_many_arguments)]
pub(crate) fn compute_new_velocity(
    me: &SelfAgent,
    obstacle_neighbors: &[(Real, u32)],
    agent_neighbors: &[(Real, u32)],
    vertices: &[ObstacleVertex],
    agents: &Agents<'_>,
    time_step: Real,
    lines: &mut Vec<Line>,
    proj_lines: &mut Vec<Line>,
) -> Outcome {
    let base = lines.len();
    let position = me.position;
    let velocity = me.velocity;
    let radius = me.params.radius;

    let inv_time_horizon_obst = 1.0 / me.params.time_horizon_obst;

    // Create obstacle ORCA lines.
    for &(_, first) in obstacle_neighbors {
        let mut obstacle1 = &vertices[first as usize];
        let mut obstacle2 = &vertices[obstacle1.next as usize];
        // Vertex identity (RVO2 compares pointers).
        let mut id1 = first;
        let mut id2 = obstacle1.next;

        let relative_position1 = obstacle1.point - position;
        let relative_position2 = obstacle2.point - position;

        // Is the velocity obstacle of this edge already taken care of by earlier obstacle
        // lines?
        let already_covered = lines[base..].iter().any(|l| {
            det(scale(relative_position1, inv_time_horizon_obst) - l.point, l.direction)
                - inv_time_horizon_obst * radius
                >= -RVO_EPSILON
                && det(scale(relative_position2, inv_time_horizon_obst) - l.point, l.direction)
                    - inv_time_horizon_obst * radius
                    >= -RVO_EPSILON
        });
        if already_covered {
            continue;
        }

        // Not yet covered. Check for collisions.
        let dist_sq1 = abs_sq(relative_position1);
        let dist_sq2 = abs_sq(relative_position2);

        let radius_sq = radius * radius;

        let obstacle_vector = obstacle2.point - obstacle1.point;
        let s = dot(-relative_position1, obstacle_vector) / abs_sq(obstacle_vector);
        let dist_sq_line = abs_sq(-relative_position1 - scale(obstacle_vector, s));

        if s < 0.0 && dist_sq1 <= radius_sq {
            // Collision with the left vertex. Ignored if non-convex.
            if obstacle1.convex {
                lines.push(Line {
                    point: Vector::zeros(),
                    direction: normalize(Vector::new(-relative_position1.y, relative_position1.x)),
                });
            }
            continue;
        }
        if s > 1.0 && dist_sq2 <= radius_sq {
            // Collision with the right vertex. Ignored if non-convex or if the neighbouring
            // edge will take care of it.
            if obstacle2.convex && det(relative_position2, obstacle2.unit_dir) >= 0.0 {
                lines.push(Line {
                    point: Vector::zeros(),
                    direction: normalize(Vector::new(-relative_position2.y, relative_position2.x)),
                });
            }
            continue;
        }
        if (0.0..=1.0).contains(&s) && dist_sq_line <= radius_sq {
            // Collision with the edge.
            lines.push(Line { point: Vector::zeros(), direction: -obstacle1.unit_dir });
            continue;
        }

        // No collision. Compute the legs. Seen obliquely, both legs can come from one vertex.
        // At a non-convex vertex the leg extends the cut-off line.
        let mut left_leg_direction;
        let mut right_leg_direction;

        if s < 0.0 && dist_sq_line <= radius_sq {
            // Seen obliquely: the left vertex defines the velocity obstacle.
            if !obstacle1.convex {
                // Ignore the obstacle.
                continue;
            }
            obstacle2 = obstacle1;
            id2 = id1;

            let leg1 = sqrt(dist_sq1 - radius_sq);
            left_leg_direction = div(
                Vector::new(
                    relative_position1.x * leg1 - relative_position1.y * radius,
                    relative_position1.x * radius + relative_position1.y * leg1,
                ),
                dist_sq1,
            );
            right_leg_direction = div(
                Vector::new(
                    relative_position1.x * leg1 + relative_position1.y * radius,
                    -relative_position1.x * radius + relative_position1.y * leg1,
                ),
                dist_sq1,
            );
        } else if s > 1.0 && dist_sq_line <= radius_sq {
            // Seen obliquely: the right vertex defines the velocity obstacle.
            if !obstacle2.convex {
                // Ignore the obstacle.
                continue;
            }
            obstacle1 = obstacle2;
            id1 = id2;

            let leg2 = sqrt(dist_sq2 - radius_sq);
            left_leg_direction = div(
                Vector::new(
                    relative_position2.x * leg2 - relative_position2.y * radius,
                    relative_position2.x * radius + relative_position2.y * leg2,
                ),
                dist_sq2,
            );
            right_leg_direction = div(
                Vector::new(
                    relative_position2.x * leg2 + relative_position2.y * radius,
                    -relative_position2.x * radius + relative_position2.y * leg2,
                ),
                dist_sq2,
            );
        } else {
            // The usual situation.
            if obstacle1.convex {
                let leg1 = sqrt(dist_sq1 - radius_sq);
                left_leg_direction = div(
                    Vector::new(
                        relative_position1.x * leg1 - relative_position1.y * radius,
                        relative_position1.x * radius + relative_position1.y * leg1,
                    ),
                    dist_sq1,
                );
            } else {
                // Left vertex non-convex: the left leg extends the cut-off line.
                left_leg_direction = -obstacle1.unit_dir;
            }

            if obstacle2.convex {
                let leg2 = sqrt(dist_sq2 - radius_sq);
                right_leg_direction = div(
                    Vector::new(
                        relative_position2.x * leg2 + relative_position2.y * radius,
                        -relative_position2.x * radius + relative_position2.y * leg2,
                    ),
                    dist_sq2,
                );
            } else {
                // Right vertex non-convex: the right leg extends the cut-off line.
                right_leg_direction = obstacle1.unit_dir;
            }
        }

        // A leg can never point into the neighbouring edge at a convex vertex: take the
        // neighbouring edge's cut-off line instead. If the velocity projects on such a
        // "foreign" leg, no constraint is added.
        let left_neighbor = &vertices[obstacle1.prev as usize];

        let mut is_left_leg_foreign = false;
        let mut is_right_leg_foreign = false;

        if obstacle1.convex && det(left_leg_direction, -left_neighbor.unit_dir) >= 0.0 {
            // The left leg points into the obstacle.
            left_leg_direction = -left_neighbor.unit_dir;
            is_left_leg_foreign = true;
        }

        if obstacle2.convex && det(right_leg_direction, obstacle2.unit_dir) <= 0.0 {
            // The right leg points into the obstacle.
            right_leg_direction = obstacle2.unit_dir;
            is_right_leg_foreign = true;
        }

        // Cut-off centres.
        let left_cutoff = scale(obstacle1.point - position, inv_time_horizon_obst);
        let right_cutoff = scale(obstacle2.point - position, inv_time_horizon_obst);
        let cutoff_vec = right_cutoff - left_cutoff;
        let same_vertex = id1 == id2;

        // Project the current velocity on the velocity obstacle.

        // Is the current velocity projected on the cut-off circles?
        let t = if same_vertex { 0.5 } else { dot(velocity - left_cutoff, cutoff_vec) / abs_sq(cutoff_vec) };
        let t_left = dot(velocity - left_cutoff, left_leg_direction);
        let t_right = dot(velocity - right_cutoff, right_leg_direction);

        if (t < 0.0 && t_left < 0.0) || (same_vertex && t_left < 0.0 && t_right < 0.0) {
            // Project on the left cut-off circle.
            let unit_w = normalize(velocity - left_cutoff);
            lines.push(Line {
                direction: Vector::new(unit_w.y, -unit_w.x),
                point: left_cutoff + scale(unit_w, radius * inv_time_horizon_obst),
            });
            continue;
        }
        if t > 1.0 && t_right < 0.0 {
            // Project on the right cut-off circle.
            let unit_w = normalize(velocity - right_cutoff);
            lines.push(Line {
                direction: Vector::new(unit_w.y, -unit_w.x),
                point: right_cutoff + scale(unit_w, radius * inv_time_horizon_obst),
            });
            continue;
        }

        // Project on the left leg, the right leg or the cut-off line, whichever is closest to
        // the velocity. (As RVO2 writes it: a range `contains` would treat a NaN `t` otherwise.)
        #[allow(clippy::manual_range_contains)]
        let dist_sq_cutoff = if t < 0.0 || t > 1.0 || same_vertex {
            Real::INFINITY
        } else {
            abs_sq(velocity - (left_cutoff + scale(cutoff_vec, t)))
        };
        let dist_sq_left = if t_left < 0.0 {
            Real::INFINITY
        } else {
            abs_sq(velocity - (left_cutoff + scale(left_leg_direction, t_left)))
        };
        let dist_sq_right = if t_right < 0.0 {
            Real::INFINITY
        } else {
            abs_sq(velocity - (right_cutoff + scale(right_leg_direction, t_right)))
        };

        let offset = radius * inv_time_horizon_obst;
        if dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right {
            // Project on the cut-off line.
            let direction = -obstacle1.unit_dir;
            lines.push(Line {
                direction,
                point: left_cutoff + scale(Vector::new(-direction.y, direction.x), offset),
            });
            continue;
        }
        if dist_sq_left <= dist_sq_right {
            // Project on the left leg.
            if is_left_leg_foreign {
                continue;
            }
            let direction = left_leg_direction;
            lines.push(Line {
                direction,
                point: left_cutoff + scale(Vector::new(-direction.y, direction.x), offset),
            });
            continue;
        }
        // Project on the right leg.
        if is_right_leg_foreign {
            continue;
        }
        let direction = -right_leg_direction;
        lines.push(Line {
            direction,
            point: right_cutoff + scale(Vector::new(-direction.y, direction.x), offset),
        });
    }

    let num_obst_lines = lines.len() - base;

    let inv_time_horizon = 1.0 / me.params.time_horizon;

    // Create agent ORCA lines.
    for &(_, other) in agent_neighbors {
        let other = other as usize;
        let relative_position = agents.position[other] - position;
        let relative_velocity = velocity - agents.velocity[other];
        let dist_sq = abs_sq(relative_position);
        let combined_radius = radius + agents.params[other].radius;
        let combined_radius_sq = combined_radius * combined_radius;

        let direction;
        let u;

        if dist_sq > combined_radius_sq {
            // No collision. `w`: vector from the cut-off centre to the relative velocity.
            let w = relative_velocity - scale(relative_position, inv_time_horizon);
            let w_length_sq = abs_sq(w);

            let dot_product1 = dot(w, relative_position);

            if dot_product1 < 0.0 && dot_product1 * dot_product1 > combined_radius_sq * w_length_sq {
                // Project on the cut-off circle.
                let w_length = sqrt(w_length_sq);
                let unit_w = div(w, w_length);

                direction = Vector::new(unit_w.y, -unit_w.x);
                u = scale(unit_w, combined_radius * inv_time_horizon - w_length);
            } else {
                // Project on the legs.
                let leg = sqrt(dist_sq - combined_radius_sq);

                if det(relative_position, w) > 0.0 {
                    // Project on the left leg.
                    direction = div(
                        Vector::new(
                            relative_position.x * leg - relative_position.y * combined_radius,
                            relative_position.x * combined_radius + relative_position.y * leg,
                        ),
                        dist_sq,
                    );
                } else {
                    // Project on the right leg (also when det = 0).
                    direction = div(
                        -Vector::new(
                            relative_position.x * leg + relative_position.y * combined_radius,
                            -relative_position.x * combined_radius + relative_position.y * leg,
                        ),
                        dist_sq,
                    );
                }

                let dot_product2 = dot(relative_velocity, direction);
                u = scale(direction, dot_product2) - relative_velocity;
            }
        } else {
            // Collision: project on the cut-off circle of time `time_step`.
            let inv_time_step = 1.0 / time_step;

            // Vector from the cut-off centre to the relative velocity.
            let w = relative_velocity - scale(relative_position, inv_time_step);

            let w_length = abs(w);
            let unit_w = div(w, w_length);

            direction = Vector::new(unit_w.y, -unit_w.x);
            u = scale(unit_w, combined_radius * inv_time_step - w_length);
        }

        // Reciprocal: each agent takes half of the avoidance.
        lines.push(Line { point: velocity + scale(u, 0.5), direction });
    }

    let agent_lines = &lines[base..];
    let max_speed = me.params.max_speed;
    let mut new_velocity = Vector::zeros();
    let lp2_fail = linear_program2(agent_lines, max_speed, me.pref_velocity, false, &mut new_velocity);

    if lp2_fail < agent_lines.len() {
        linear_program3(agent_lines, num_obst_lines, lp2_fail, max_speed, &mut new_velocity, proj_lines);
    }

    Outcome { new_velocity, num_obst_lines, lp2_fail }
}
