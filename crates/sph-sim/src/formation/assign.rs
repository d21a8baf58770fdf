//! Optimal matching of robots and targets on squared distance, solved by
//! `pathfinding`'s Kuhn–Munkres (Hungarian) algorithm.
//!
//! The solver works on integers: each squared distance is scaled so that the largest of the
//! matrix becomes [`WEIGHT_SCALE`] (2⁴⁰) and rounded, a resolution of 2⁻⁴⁰ ≈ 9.1·10⁻¹³ of the
//! largest squared distance (under 10⁻¹² m² in a 1 m field); matchings whose sums differ by
//! less than `n` such steps may be taken for one another. Sums stay far inside `i64`
//! (`n · 2⁴⁰` for the [`MAX_FORMATION_ROBOTS`](super::MAX_FORMATION_ROBOTS) robots is under 2⁵²).

use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use sph_core::math::Vector;

/// The integer the largest squared distance of a matrix is scaled to (2⁴⁰).
pub const WEIGHT_SCALE: f64 = (1u64 << 40) as f64;

/// The matching of `robots` to `targets` (equal counts) with the least sum of squared
/// distances: `out[i]` is robot `i`'s target.
///
/// Translating or scaling (by a positive factor) one point set leaves the optimal matching
/// unchanged (Σ|a·rᵢ + b − t_σ(i)|² differs from a constant by −2a Σ rᵢ·t_σ(i) only, as
/// Σ|rᵢ − t_σ(i)|² does), so the robots are first mapped onto the targets' centroid and
/// spread: the solver then meets nearly matched sets, which it solves in far fewer augmenting
/// steps than a swarm still across the field (docs/formation.md: about 20× at 1,000 robots).
///
/// # Panics
/// If the counts differ (callers check them).
pub fn assign(robots: &[Vector], targets: &[Vector]) -> Vec<usize> {
    let n = robots.len();
    assert_eq!(n, targets.len(), "one target per robot");
    if n == 0 {
        return Vec::new();
    }
    let centroid = |v: &[Vector]| {
        let (sx, sy) = v.iter().fold((0.0f64, 0.0f64), |a, p| (a.0 + p.x as f64, a.1 + p.y as f64));
        (sx / n as f64, sy / n as f64)
    };
    let spread = |v: &[Vector], c: (f64, f64)| {
        (v.iter().map(|p| (p.x as f64 - c.0).powi(2) + (p.y as f64 - c.1).powi(2)).sum::<f64>() / n as f64)
            .sqrt()
    };
    let (cr, ct) = (centroid(robots), centroid(targets));
    let (sr, st) = (spread(robots, cr), spread(targets, ct));
    let k = if sr > 0.0 && st > 0.0 { st / sr } else { 1.0 };
    let mapped: Vec<(f64, f64)> =
        robots.iter().map(|p| (ct.0 + k * (p.x as f64 - cr.0), ct.1 + k * (p.y as f64 - cr.1))).collect();
    let t: Vec<(f64, f64)> = targets.iter().map(|p| (p.x as f64, p.y as f64)).collect();
    let (_, out) = kuhn_munkres_min(&weights(&mapped, &t));
    out
}

/// The matching of every target to a distinct robot (`targets.len() ≤ robots.len()`) with the
/// least sum of squared distances: `out[j]` is target `j`'s robot. The evaluator's matching
/// (no change of coordinates: with fewer targets than robots the sum depends on which robots
/// are left out).
///
/// # Panics
/// If there are more targets than robots (callers check it).
pub fn match_targets(targets: &[Vector], robots: &[Vector]) -> Vec<usize> {
    assert!(targets.len() <= robots.len(), "at most one target per robot");
    if targets.is_empty() {
        return Vec::new();
    }
    let t: Vec<(f64, f64)> = targets.iter().map(|p| (p.x as f64, p.y as f64)).collect();
    let r: Vec<(f64, f64)> = robots.iter().map(|p| (p.x as f64, p.y as f64)).collect();
    kuhn_munkres_min(&weights(&t, &r)).1
}

/// Rows `a`, columns `b`: squared distances scaled to integers (the module's resolution).
fn weights(a: &[(f64, f64)], b: &[(f64, f64)]) -> Matrix<i64> {
    let d2 = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2);
    let max = a.iter().flat_map(|&p| b.iter().map(move |&q| d2(p, q))).fold(0.0f64, f64::max);
    let scale = if max > 0.0 { WEIGHT_SCALE / max } else { 0.0 };
    Matrix::from_fn(a.len(), b.len(), |(i, j)| (d2(a[i], b[j]) * scale).round() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::rng::SplitMix64;

    fn cost(robots: &[Vector], targets: &[Vector], a: &[usize]) -> f64 {
        robots.iter().zip(a).map(|(r, &j)| (r - targets[j]).norm_squared() as f64).sum()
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

    #[test]
    fn assignment_is_optimal_and_a_permutation() {
        let mut rng = SplitMix64::new(5);
        for trial in 0..20 {
            let n = 2 + trial % 6;
            let robots: Vec<Vector> =
                (0..n).map(|_| Vector::new(rng.uniform(0.0, 0.3), rng.uniform(0.0, 0.9))).collect();
            let targets: Vec<Vector> =
                (0..n).map(|_| Vector::new(rng.uniform(0.5, 0.9), rng.uniform(0.2, 0.7))).collect();
            let a = assign(&robots, &targets);
            let mut seen = a.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..n).collect::<Vec<_>>());
            let best = best_by_brute_force(&robots, &targets);
            assert!(cost(&robots, &targets, &a) <= best * (1.0 + 1e-9) + 1e-12, "trial {trial}");
        }
    }

    #[test]
    fn rectangular_matching_picks_the_nearest_robots() {
        let targets = [Vector::new(0.5, 0.5), Vector::new(0.7, 0.5)];
        let robots =
            [Vector::new(0.0, 0.0), Vector::new(0.71, 0.5), Vector::new(0.49, 0.5), Vector::new(0.9, 0.9)];
        assert_eq!(match_targets(&targets, &robots), vec![2, 1]);
        assert!(match_targets(&[], &robots).is_empty());
    }
}
