//! Optimal matching of robots and targets on squared distance, solved by `lsap` (a port of
//! scipy's `linear_sum_assignment`: shortest augmenting paths on f64 costs).
//!
//! A square problem is first put in an *affine gauge* (docs/formation.md, "Assignment"): the
//! solver is handed `c_ij − u_i − v_j` instead of the squared distance `c_ij`, where `u` and
//! `v` are the dual potentials of the optimal transport between two Gaussians fitted to the
//! robots and the targets. Subtracting a term per robot and a term per target changes every
//! full matching's sum by the same constant, so the optimal matching is the same one; but the
//! gauged costs are near zero along the optimal matching already, and the solver's augmenting
//! paths stay short (1,000 robots: about 12× faster than on the raw squared distances).

use nalgebra::{Matrix2, Vector2};
use sph_core::math::Vector;

/// Why no matching was made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AssignError {
    /// A position is NaN or infinite, so its distances are undefined.
    #[error("{set}[{index}] is not a finite position")]
    NonFinite {
        /// `robots` or `targets`.
        set: &'static str,
        /// Its index.
        index: usize,
    },
    /// The counts do not allow a matching of the kind asked for.
    #[error("{robots} robots cannot be matched to {targets} targets: {expected}")]
    Counts {
        /// Robots given.
        robots: usize,
        /// Targets given.
        targets: usize,
        /// What the call needs.
        expected: &'static str,
    },
    /// The solver found no matching (it cannot happen for finite costs).
    #[error("the assignment solver found no matching")]
    Solver,
}

/// The largest ratio of the gauge map's two stretches (its eigenvalues). A flatter fit (a
/// shape on one line, robots in one row) is clamped to it, which keeps the gauged costs
/// within f64's resolution of the squared distances; the gauge stays exact, only less tight.
const MAX_STRETCH_RATIO: f64 = 1.0e3;

/// The matching of `robots` to `targets` (equal counts) with the least sum of squared
/// distances: `out[i]` is robot `i`'s target.
///
/// Matchings whose sums differ by less than f64 rounding of the gauged costs (about 10⁻¹³ of
/// the sum) may be taken for one another.
///
/// # Errors
/// [`AssignError::Counts`] when the counts differ; [`AssignError::NonFinite`] for a NaN or
/// infinite position.
///
/// # Example
/// ```
/// use sph_core::math::Vector;
/// use sph_sim::formation::assign::assign;
///
/// let robots = [Vector::new(0.0, 0.0), Vector::new(0.0, 1.0)];
/// let targets = [Vector::new(1.0, 1.0), Vector::new(1.0, 0.0)];
/// assert_eq!(assign(&robots, &targets)?, vec![1, 0]);
/// # Ok::<(), sph_sim::formation::assign::AssignError>(())
/// ```
pub fn assign(robots: &[Vector], targets: &[Vector]) -> Result<Vec<usize>, AssignError> {
    let n = robots.len();
    if n != targets.len() {
        return Err(AssignError::Counts {
            robots: n,
            targets: targets.len(),
            expected: "one target per robot",
        });
    }
    let r = finite(robots, "robots")?;
    let t = finite(targets, "targets")?;
    if n == 0 {
        return Ok(Vec::new());
    }
    let gauge = AffineGauge::fit(&r, &t);
    let mapped: Vec<Vector2<f64>> = r.iter().map(|&p| gauge.map(p)).collect();
    let mut cost = Vec::with_capacity(n * n);
    for p in &mapped {
        cost.extend(t.iter().map(|&q| gauge.reduced(*p, q)));
    }
    solve(n, n, cost)
}

/// The matching of every target to a distinct robot (`targets.len() ≤ robots.len()`) with the
/// least sum of squared distances: `out[j]` is target `j`'s robot. The evaluator's matching,
/// on the raw squared distances: with robots left over, a term per robot would change which
/// robots are left out, so no gauge is applied.
///
/// # Errors
/// [`AssignError::Counts`] when there are more targets than robots;
/// [`AssignError::NonFinite`] for a NaN or infinite position.
pub fn match_targets(targets: &[Vector], robots: &[Vector]) -> Result<Vec<usize>, AssignError> {
    if targets.len() > robots.len() {
        return Err(AssignError::Counts {
            robots: robots.len(),
            targets: targets.len(),
            expected: "at most one target per robot",
        });
    }
    let t = finite(targets, "targets")?;
    let r = finite(robots, "robots")?;
    if t.is_empty() {
        return Ok(Vec::new());
    }
    let mut cost = Vec::with_capacity(t.len() * r.len());
    for p in &t {
        cost.extend(r.iter().map(|q| (p - q).norm_squared()));
    }
    solve(t.len(), r.len(), cost)
}

/// Rows `0..nr` to columns of the row-major `cost` (`nr ≤ nc`): `out[i]` is row `i`'s column.
fn solve(nr: usize, nc: usize, cost: Vec<f64>) -> Result<Vec<usize>, AssignError> {
    let (rows, cols) = lsap::solve(nr, nc, &cost, false).map_err(|_| AssignError::Solver)?;
    let mut out = vec![usize::MAX; nr];
    for (i, j) in rows.into_iter().zip(cols) {
        out[i] = j;
    }
    if out.contains(&usize::MAX) {
        return Err(AssignError::Solver);
    }
    Ok(out)
}

fn finite(v: &[Vector], set: &'static str) -> Result<Vec<Vector2<f64>>, AssignError> {
    v.iter()
        .enumerate()
        .map(|(index, p)| {
            let q = Vector2::new(p.x as f64, p.y as f64);
            if q.x.is_finite() && q.y.is_finite() {
                Ok(q)
            } else {
                Err(AssignError::NonFinite { set, index })
            }
        })
        .collect()
}

/// The optimal transport between two Gaussians, `T(x) = m_t + A (x − m_r)` with `A` symmetric
/// positive definite: `A = Σ_r^{-1/2} (Σ_r^{1/2} Σ_t Σ_r^{1/2})^{1/2} Σ_r^{-1/2}`, the fitted
/// means `m` and covariances `Σ` of robots and targets.
///
/// For any symmetric positive definite `A`, `T` is the gradient of the convex
/// `φ(x) = ½ (x − m_r)ᵀA(x − m_r) + m_t·x`, and
/// `|x − y|² − (|x|² − 2φ(x)) − (|y|² − 2φ*(y)) = (y − T(x))ᵀ A⁻¹ (y − T(x))`: the gauged cost
/// is the squared distance less a robot term and a target term, whatever the fit.
struct AffineGauge {
    m_r: Vector2<f64>,
    m_t: Vector2<f64>,
    a: Matrix2<f64>,
    a_inv: Matrix2<f64>,
}

impl AffineGauge {
    fn fit(r: &[Vector2<f64>], t: &[Vector2<f64>]) -> Self {
        let (m_r, s_r) = moments(r);
        let (m_t, s_t) = moments(t);
        // A floor on both covariances (m²) keeps the square roots defined for robots on one
        // point or a shape on one line: 10⁻⁹ of the larger spread, or 10⁻¹² m² for none.
        let floor = 1.0e-9 * (s_r.trace() + s_t.trace()) + 1.0e-12;
        let s_r = s_r + Matrix2::identity() * floor;
        let s_t = s_t + Matrix2::identity() * floor;
        let h = spd_power(s_r, 0.5);
        let h_inv = spd_power(s_r, -0.5);
        let a = clamp_ratio(h_inv * spd_power(h * s_t * h, 0.5) * h_inv);
        let a_inv = spd_power(a, -1.0);
        AffineGauge { m_r, m_t, a, a_inv }
    }

    fn map(&self, x: Vector2<f64>) -> Vector2<f64> {
        self.m_t + self.a * (x - self.m_r)
    }

    fn reduced(&self, mapped: Vector2<f64>, y: Vector2<f64>) -> f64 {
        let w = y - mapped;
        w.dot(&(self.a_inv * w))
    }
}

/// Mean and covariance (population) of a non-empty point set.
fn moments(v: &[Vector2<f64>]) -> (Vector2<f64>, Matrix2<f64>) {
    let n = v.len() as f64;
    let m = v.iter().sum::<Vector2<f64>>() / n;
    let s = v.iter().map(|p| (p - m) * (p - m).transpose()).sum::<Matrix2<f64>>() / n;
    (m, s)
}

/// `M^p` of a symmetric positive definite 2×2 matrix (eigenvalues floored at the smallest
/// positive normal f64, so a rounding-level negative one cannot make it undefined).
fn spd_power(m: Matrix2<f64>, p: f64) -> Matrix2<f64> {
    let e = (0.5 * (m + m.transpose())).symmetric_eigen();
    let d = Matrix2::from_diagonal(&e.eigenvalues.map(|l| l.max(f64::MIN_POSITIVE).powf(p)));
    e.eigenvectors * d * e.eigenvectors.transpose()
}

/// The same eigenvectors, with the smaller eigenvalue raised to at least the larger over
/// [`MAX_STRETCH_RATIO`].
fn clamp_ratio(m: Matrix2<f64>) -> Matrix2<f64> {
    let e = (0.5 * (m + m.transpose())).symmetric_eigen();
    let top = e.eigenvalues.max().max(f64::MIN_POSITIVE);
    let d = Matrix2::from_diagonal(&e.eigenvalues.map(|l| l.max(top / MAX_STRETCH_RATIO)));
    e.eigenvectors * d * e.eigenvectors.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::rng::SplitMix64;

    /// The squared distance in f64 (as the solver sees it; f32 rounding would hide the
    /// differences the tests look for).
    fn d2(p: &Vector, q: &Vector) -> f64 {
        (p.x as f64 - q.x as f64).powi(2) + (p.y as f64 - q.y as f64).powi(2)
    }

    fn cost(robots: &[Vector], targets: &[Vector], a: &[usize]) -> f64 {
        robots.iter().zip(a).map(|(r, &j)| d2(r, &targets[j])).sum()
    }

    /// Every permutation of a small set, by Heap's algorithm.
    fn best_by_brute_force(robots: &[Vector], targets: &[Vector]) -> f64 {
        let n = robots.len();
        let mut p: Vec<usize> = (0..n).collect();
        let mut best = cost(robots, targets, &p);
        let mut c = vec![0usize; n];
        let mut i = 0;
        while i < n {
            if c[i] < i {
                if i % 2 == 0 {
                    p.swap(0, i)
                } else {
                    p.swap(c[i], i)
                }
                best = best.min(cost(robots, targets, &p));
                c[i] += 1;
                i = 0;
            } else {
                c[i] = 0;
                i += 1;
            }
        }
        best
    }

    fn is_permutation(a: &[usize]) -> bool {
        let mut seen = a.to_vec();
        seen.sort_unstable();
        seen == (0..a.len()).collect::<Vec<_>>()
    }

    /// The optimum on the raw squared distances, by the same solver with no gauge.
    fn ungauged(robots: &[Vector], targets: &[Vector]) -> f64 {
        let n = robots.len();
        let cost: Vec<f64> = robots.iter().flat_map(|r| targets.iter().map(move |t| d2(r, t))).collect();
        let (rows, cols) = lsap::solve(n, n, &cost, false).unwrap();
        rows.iter().zip(&cols).map(|(&i, &j)| cost[i * n + j]).sum()
    }

    #[test]
    fn assignment_is_optimal_and_a_permutation() {
        let mut rng = SplitMix64::new(5);
        for trial in 0..20 {
            let n = 2 + trial % 6;
            let robots: Vec<Vector> =
                (0..n).map(|_| Vector::new(rng.uniform(0.0, 0.3), rng.uniform(0.0, 0.9))).collect();
            let targets: Vec<Vector> =
                (0..n).map(|_| Vector::new(rng.uniform(0.5, 0.9), rng.uniform(0.2, 0.7))).collect();
            let a = assign(&robots, &targets).unwrap();
            assert!(is_permutation(&a));
            let best = best_by_brute_force(&robots, &targets);
            assert!(cost(&robots, &targets, &a) <= best * (1.0 + 1e-9) + 1e-12, "trial {trial}");
        }
    }

    /// The gauge changes the solver's path, never its optimum: on swarms of 40–200 robots
    /// matched to grids, rings, one line and one point-like cluster, the gauged matching costs
    /// what the ungauged solver's does.
    #[test]
    fn the_gauge_keeps_the_optimum() {
        let mut rng = SplitMix64::new(11);
        for trial in 0..12 {
            let n = 40 + 16 * trial;
            let robots: Vec<Vector> = (0..n)
                .map(|i| match trial % 4 {
                    // All robots within 1 µm of one point.
                    3 => Vector::new(0.3 + rng.uniform(0.0, 1e-6), 0.3 + rng.uniform(0.0, 1e-6)),
                    // Robots in one row.
                    2 => Vector::new(0.01 * i as f32, 0.2),
                    _ => Vector::new(rng.uniform(0.0, 1.0), rng.uniform(0.0, 3.0)),
                })
                .collect();
            let targets: Vec<Vector> = (0..n)
                .map(|i| {
                    let u = i as f32 / n as f32;
                    match trial % 3 {
                        0 => Vector::new(2.0 + (i % 10) as f32 * 0.05, 0.5 + (i / 10) as f32 * 0.05),
                        1 => {
                            let a = core::f32::consts::TAU * u;
                            Vector::new(1.5 + 0.4 * a.cos(), 1.0 + 0.4 * a.sin())
                        }
                        // One line of targets.
                        _ => Vector::new(1.2, 0.1 + 2.0 * u),
                    }
                })
                .collect();
            let a = assign(&robots, &targets).unwrap();
            assert!(is_permutation(&a), "trial {trial}");
            let (got, want) = (cost(&robots, &targets, &a), ungauged(&robots, &targets));
            assert!((got - want).abs() <= 1e-9 * want.max(1e-9), "trial {trial}: {got} vs {want}");
        }
    }

    #[test]
    fn bad_input_is_an_error_naming_the_point() {
        let ok = [Vector::new(0.0, 0.0), Vector::new(1.0, 0.0)];
        let bad = [Vector::new(0.0, 0.0), Vector::new(f32::NAN, 0.0)];
        assert_eq!(assign(&bad, &ok), Err(AssignError::NonFinite { set: "robots", index: 1 }));
        assert_eq!(assign(&ok, &bad), Err(AssignError::NonFinite { set: "targets", index: 1 }));
        assert!(matches!(assign(&ok, &ok[..1]), Err(AssignError::Counts { robots: 2, targets: 1, .. })));
        assert!(matches!(match_targets(&ok, &ok[..1]), Err(AssignError::Counts { .. })));
        assert_eq!(
            AssignError::NonFinite { set: "robots", index: 1 }.to_string(),
            "robots[1] is not a finite position"
        );
        assert_eq!(assign(&[], &[]), Ok(Vec::new()));
    }

    #[test]
    fn rectangular_matching_picks_the_nearest_robots() {
        let targets = [Vector::new(0.5, 0.5), Vector::new(0.7, 0.5)];
        let robots =
            [Vector::new(0.0, 0.0), Vector::new(0.71, 0.5), Vector::new(0.49, 0.5), Vector::new(0.9, 0.9)];
        assert_eq!(match_targets(&targets, &robots).unwrap(), vec![2, 1]);
        assert!(match_targets(&[], &robots).unwrap().is_empty());
    }
}
