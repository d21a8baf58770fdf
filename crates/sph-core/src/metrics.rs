//! The trial metrics of the paper's protocol (§V), shared by the simulator (`sph_sim::Trial`,
//! on true body centres) and the toio bridge (`sph_toio::bridge`, on measured positions):
//! the success test ([`GoalTest`]), each robot's path length and the smallest distance
//! between two robots ([`PathMetrics`]).
//!
//! Units: metres, seconds, m/s. Positions are sampled once per control cycle; a robot's
//! speed over a cycle is the distance it moved divided by the period.
//!
//! ```
//! use sph_core::math::Vector;
//! use sph_core::metrics::{GoalTest, PathMetrics};
//!
//! let test = GoalTest { goal: Vector::new(1.0, 0.0), radius: 0.15, speed_threshold: 0.1 };
//! let mut m = PathMetrics::new(2);
//! let (a0, a1) = (Vector::new(0.9, 0.0), Vector::new(0.905, 0.0));
//! let (b0, b1) = (Vector::new(1.0, 0.1), Vector::new(1.0, 0.1));
//! let speed = m.step(0, a0, a1, 0.1).max(m.step(1, b0, b1, 0.1));
//! m.spacing(&[a1, b1]);
//! assert!(test.contains(a1) && test.contains(b1));
//! assert!(test.passes(1, true, speed)); // 0.05 m/s ≤ 0.1 m/s, after the first cycle
//! assert!(!test.passes(0, true, speed)); // never at the start
//! assert!((m.path_lengths()[0] - 0.005).abs() < 1e-6 && m.mean_path_length() < 0.003);
//! assert!((m.min_distance() - 0.1379).abs() < 1e-4); // √(0.095² + 0.1²)
//! ```

use alloc::vec;
use alloc::vec::Vec;

use crate::math::{Real, Vector};

/// The success test: every robot's body centre within `radius` of `goal`, and every robot
/// slower than `speed_threshold` over the last control cycle (paper: 0.15 m, 0.1 m/s), at any
/// cycle but the first measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalTest {
    /// The goal point, m.
    pub goal: Vector,
    /// Success radius around it, m.
    pub radius: Real,
    /// Largest speed of a robot over the last cycle that still counts as arrived, m/s.
    pub speed_threshold: Real,
}

impl GoalTest {
    /// Whether `p` is in the goal disc (its boundary included).
    pub fn contains(&self, p: Vector) -> bool {
        (p - self.goal).norm_squared() <= self.radius * self.radius
    }

    /// Whether the test passes at control cycle `cycle` (0 = the start) when every robot is
    /// in the goal disc (`all_in`) and the fastest moved at `max_speed` m/s over the cycle.
    pub fn passes(&self, cycle: u64, all_in: bool, max_speed: Real) -> bool {
        cycle > 0 && all_in && max_speed <= self.speed_threshold
    }
}

/// Each robot's path length and the smallest distance between two robots, over positions
/// sampled every control cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMetrics {
    path: Vec<f64>,
    min_distance: f64,
}

impl PathMetrics {
    /// No path yet for `n` robots, no distance measured.
    pub fn new(n: usize) -> PathMetrics {
        PathMetrics { path: vec![0.0; n], min_distance: f64::INFINITY }
    }

    /// Robot `robot` moved from `from` to `to` over one control period of `period` s: add the
    /// distance to its path (m) and return its speed, m/s. Panics if `robot` is out of range.
    pub fn step(&mut self, robot: usize, from: Vector, to: Vector, period: Real) -> Real {
        let d = (to - from).norm();
        self.path[robot] += d as f64;
        d / period
    }

    /// Take the distance between every two of `positions` (m) into the smallest distance.
    pub fn spacing(&mut self, positions: &[Vector]) {
        // Squared distances, one square root at the end: sqrt is monotonic and correctly
        // rounded, so the minimum is the same number as the minimum of the distances. A large
        // swarm takes the grid's minimum, the same number (see `min_d2_grid`).
        let d2 = if positions.len() >= GRID_MIN_ROBOTS {
            min_d2_grid(positions).unwrap_or_else(|| min_d2_all_pairs(positions))
        } else {
            min_d2_all_pairs(positions)
        };
        if d2.is_finite() {
            self.min_distance = self.min_distance.min(crate::math::sqrt(d2) as f64);
        }
    }

    /// Each robot's path length, m.
    pub fn path_lengths(&self) -> &[f64] {
        &self.path
    }

    /// Each robot's path length, m, leaving zero robots behind.
    pub fn take_path_lengths(&mut self) -> Vec<f64> {
        core::mem::take(&mut self.path)
    }

    /// The mean path length, m ([`mean`] of [`PathMetrics::path_lengths`]).
    pub fn mean_path_length(&self) -> f64 {
        mean(&self.path)
    }

    /// The smallest distance between two robots so far, m (infinite until two positions
    /// were given to [`PathMetrics::spacing`] together).
    pub fn min_distance(&self) -> f64 {
        self.min_distance
    }
}

/// Fewest robots for which [`PathMetrics::spacing`] searches a cell grid instead of all
/// pairs: 64, where the grid's sort costs less than the N²/2 pairs it saves.
const GRID_MIN_ROBOTS: usize = 64;

/// The smallest squared distance (m²) between two of `p`, over all pairs.
fn min_d2_all_pairs(p: &[Vector]) -> Real {
    let mut d2 = Real::INFINITY;
    for (i, a) in p.iter().enumerate() {
        for b in &p[i + 1..] {
            d2 = d2.min((a - b).norm_squared());
        }
    }
    d2
}

/// The smallest squared distance (m²) between two of `p`, over the pairs in the same or
/// neighbouring cells of a grid of side `c` (about four positions a cell). `None` unless
/// that minimum is at most (c/2)²: a pair closer than c/2 is never more than one cell apart
/// (the half leaves room for the rounding of the cell index), so the minimum is then the
/// all-pairs one, the same number (each pair's squared distance is computed alike).
fn min_d2_grid(p: &[Vector]) -> Option<Real> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for q in p {
        for k in 0..2 {
            let v = q[k] as f64;
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let c = 2.0 * crate::math::sqrt((w * h / p.len() as f64) as Real) as f64;
    if !(c.is_finite() && c > 0.0) {
        return None;
    }
    let nx = (w / c) as usize + 1;
    let ny = (h / c) as usize + 1;
    let cell = |q: &Vector| {
        let ix = (((q.x as f64 - lo[0]) / c) as usize).min(nx - 1);
        let iy = (((q.y as f64 - lo[1]) / c) as usize).min(ny - 1);
        iy * nx + ix
    };
    // Counting sort of the positions by cell.
    let mut start = vec![0usize; nx * ny + 1];
    for q in p {
        start[cell(q) + 1] += 1;
    }
    for k in 0..nx * ny {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut sorted = vec![Vector::zeros(); p.len()];
    for q in p {
        let k = cell(q);
        sorted[fill[k]] = *q;
        fill[k] += 1;
    }
    let mut d2 = Real::INFINITY;
    for iy in 0..ny {
        for ix in 0..nx {
            let own = &sorted[start[iy * nx + ix]..start[iy * nx + ix + 1]];
            for (i, a) in own.iter().enumerate() {
                for b in &own[i + 1..] {
                    d2 = d2.min((a - b).norm_squared());
                }
            }
            // The forward half of the neighbours: right, and the three cells of the next row.
            let mut other = |jx: usize, jy: usize| {
                let cell = &sorted[start[jy * nx + jx]..start[jy * nx + jx + 1]];
                for a in own {
                    for b in cell {
                        d2 = d2.min((a - b).norm_squared());
                    }
                }
            };
            if ix + 1 < nx {
                other(ix + 1, iy);
            }
            if iy + 1 < ny {
                if ix > 0 {
                    other(ix - 1, iy + 1);
                }
                other(ix, iy + 1);
                if ix + 1 < nx {
                    other(ix + 1, iy + 1);
                }
            }
        }
    }
    (d2 as f64 <= 0.25 * c * c).then_some(d2)
}

/// The mean of `values` (0 when there are none).
///
/// ```
/// assert_eq!(sph_core::metrics::mean(&[1.0, 2.0]), 1.5);
/// assert_eq!(sph_core::metrics::mean(&[]), 0.0);
/// ```
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() { 0.0 } else { values.iter().sum::<f64>() / values.len() as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// The grid's smallest distance is the all-pairs one, to the bit, on spread, clustered
    /// and degenerate swarms (and falls back where it cannot prove it).
    #[test]
    fn grid_spacing_is_the_all_pairs_spacing() {
        let mut rng = SplitMix64::new(5);
        let mut on_grid = 0;
        for case in 0..24 {
            let n = 64 + 23 * case;
            let spread: Real = if case % 3 == 0 { 0.01 } else { 1.0 + case as Real };
            let mut p: Vec<Vector> = (0..n)
                .map(|_| Vector::new(rng.uniform(0.0, spread), rng.uniform(0.0, 0.3 * spread)))
                .collect();
            if case % 4 == 1 {
                // A straggler far away: a sparse grid with a dense cluster.
                p[0] = Vector::new(100.0, -50.0);
            }
            if case == 7 {
                p.iter_mut().for_each(|q| q.y = 0.5); // all on one line: no area
            }
            let all = min_d2_all_pairs(&p);
            let mut m = PathMetrics::new(n);
            m.spacing(&p);
            assert_eq!(m.min_distance(), crate::math::sqrt(all) as f64, "case {case}");
            if let Some(g) = min_d2_grid(&p) {
                assert_eq!(g.to_bits(), all.to_bits(), "case {case}");
                on_grid += 1;
            }
        }
        assert!(on_grid >= 16, "the grid answered only {on_grid} of 24 cases");
    }
}
