//! RVO2's three linear programs (`linearProgram1/2/3` of `Agent.cc`).
//!
//! The feasible side of a [`Line`] is its left: a velocity `v` satisfies the line when
//! `det(direction, point − v) ≤ 0`.

use alloc::vec::Vec;

use super::{RVO_EPSILON, abs_sq, cpp_max, cpp_min, det, dot, normalize, scale};
use crate::math::{Real, Vector, sqrt};

/// A directed line: the ORCA half-plane is the left of `direction` through `point`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Line {
    /// A point on the line, m/s.
    pub point: Vector,
    /// Unit direction of the line.
    pub direction: Vector,
}

impl Line {
    /// How far `v` lies on the wrong (right) side of the line: `det(direction, point − v)`,
    /// positive when the constraint is violated (RVO2's own test).
    #[inline]
    pub fn violation(&self, v: Vector) -> Real {
        det(self.direction, self.point - v)
    }
}

/// `linearProgram1`: solve on line `line_no` subject to lines `0..line_no` and the circle of
/// radius `radius`. Writes `result` and returns `true` on success; on failure `result` is left
/// unchanged.
///
/// With `direction_opt`, the extreme point furthest along `opt_velocity` (a unit vector) is
/// taken; otherwise the point closest to `opt_velocity`.
///
/// # Panics
/// If `line_no >= lines.len()`.
pub fn linear_program1(
    lines: &[Line],
    line_no: usize,
    radius: Real,
    opt_velocity: Vector,
    direction_opt: bool,
    result: &mut Vector,
) -> bool {
    let line = lines[line_no];
    let dot_product = dot(line.point, line.direction);
    let discriminant = dot_product * dot_product + radius * radius - abs_sq(line.point);

    if discriminant < 0.0 {
        // The maximum-speed circle fully invalidates line `line_no`.
        return false;
    }

    let sqrt_discriminant = sqrt(discriminant);
    let mut t_left = -dot_product - sqrt_discriminant;
    let mut t_right = -dot_product + sqrt_discriminant;

    for other in &lines[..line_no] {
        let denominator = det(line.direction, other.direction);
        let numerator = det(other.direction, line.point - other.point);

        if denominator.abs() <= RVO_EPSILON {
            // Lines `line_no` and `i` are (almost) parallel.
            if numerator < 0.0 {
                return false;
            }
            continue;
        }

        let t = numerator / denominator;

        if denominator >= 0.0 {
            // Line `i` bounds line `line_no` on the right.
            t_right = cpp_min(t_right, t);
        } else {
            // Line `i` bounds line `line_no` on the left.
            t_left = cpp_max(t_left, t);
        }

        if t_left > t_right {
            return false;
        }
    }

    if direction_opt {
        // Optimise direction.
        if dot(opt_velocity, line.direction) > 0.0 {
            // Take the right extreme.
            *result = line.point + scale(line.direction, t_right);
        } else {
            // Take the left extreme.
            *result = line.point + scale(line.direction, t_left);
        }
    } else {
        // Optimise closest point.
        let t = dot(line.direction, opt_velocity - line.point);

        *result = if t < t_left {
            line.point + scale(line.direction, t_left)
        } else if t > t_right {
            line.point + scale(line.direction, t_right)
        } else {
            line.point + scale(line.direction, t)
        };
    }

    true
}

/// `linearProgram2`: the velocity closest to `opt_velocity` (or, with `direction_opt`,
/// furthest along the unit vector `opt_velocity`) inside the circle of radius `radius` and
/// left of every line, found incrementally in line order.
///
/// Returns `lines.len()` on success, else the index of the line on which the 1-D program was
/// infeasible; `result` then holds the optimum for the lines before it.
pub fn linear_program2(
    lines: &[Line],
    radius: Real,
    opt_velocity: Vector,
    direction_opt: bool,
    result: &mut Vector,
) -> usize {
    *result = if direction_opt {
        // Optimise direction; `opt_velocity` is a unit vector here.
        scale(opt_velocity, radius)
    } else if abs_sq(opt_velocity) > radius * radius {
        // Optimise closest point, outside the circle.
        scale(normalize(opt_velocity), radius)
    } else {
        // Optimise closest point, inside the circle.
        opt_velocity
    };

    for (i, line) in lines.iter().enumerate() {
        if det(line.direction, line.point - *result) > 0.0 {
            // The result does not satisfy constraint `i`: compute a new optimum.
            let temp_result = *result;
            if !linear_program1(lines, i, radius, opt_velocity, direction_opt, result) {
                *result = temp_result;
                return i;
            }
        }
    }

    lines.len()
}

/// `linearProgram3`: when [`linear_program2`] failed at `begin_line`, minimise the largest
/// penetration of the agent lines (`num_obst_lines..`) from `begin_line` on, keeping the
/// obstacle lines (`..num_obst_lines`) hard.
///
/// `begin_line` may be an obstacle line (when the obstacle lines alone are infeasible); as in
/// RVO2, such a line is then handled with the obstacle lines alone as constraints.
///
/// `proj_lines` is scratch space (cleared and refilled; RVO2 allocates it each time).
///
/// # Panics
/// If `num_obst_lines > lines.len()`.
pub fn linear_program3(
    lines: &[Line],
    num_obst_lines: usize,
    begin_line: usize,
    radius: Real,
    result: &mut Vector,
    proj_lines: &mut Vec<Line>,
) {
    let mut distance: Real = 0.0;

    for i in begin_line..lines.len() {
        let li = lines[i];
        if det(li.direction, li.point - *result) > distance {
            // The result does not satisfy the constraint of line `i`.
            proj_lines.clear();
            proj_lines.extend_from_slice(&lines[..num_obst_lines]);

            // The agent lines before `i` (none when `i` is an obstacle line: RVO2's loop
            // `for (j = numObstLines; j < i; ++j)` is then empty).
            for lj in lines.iter().take(i).skip(num_obst_lines) {
                let determinant = det(li.direction, lj.direction);

                let point = if determinant.abs() <= RVO_EPSILON {
                    // Lines `i` and `j` are parallel.
                    if dot(li.direction, lj.direction) > 0.0 {
                        // Same direction.
                        continue;
                    }
                    // Opposite directions.
                    scale(li.point + lj.point, 0.5)
                } else {
                    li.point + scale(li.direction, det(lj.direction, li.point - lj.point) / determinant)
                };

                proj_lines.push(Line { point, direction: normalize(lj.direction - li.direction) });
            }

            let temp_result = *result;
            if linear_program2(proj_lines, radius, Vector::new(-li.direction.y, li.direction.x), true, result)
                < proj_lines.len()
            {
                // In principle impossible: the result is by definition already in the feasible
                // region of this program. A failure is due to floating-point error, and the
                // current result is kept.
                *result = temp_result;
            }

            distance = det(li.direction, li.point - *result);
        }
    }
}
