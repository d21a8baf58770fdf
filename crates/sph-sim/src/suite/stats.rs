//! Small statistics of the suite: the Wilson score interval of a proportion and the median.

/// The standard normal quantile of a two-sided 95 % interval, Φ⁻¹(0.975).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval `(low, high)` of a proportion with `successes` out of `trials`
/// at normal quantile `z` ([`Z_95`] for 95 %).
///
/// With p̂ = s/n: centre (p̂ + z²/2n) / (1 + z²/n), half-width
/// z √(p̂(1 − p̂)/n + z²/4n²) / (1 + z²/n) (Wilson 1927). Unlike the normal ("Wald")
/// interval it stays inside [0, 1] and is not empty at 0/n or n/n: 0/10 gives
/// (0, 0.278). No trials give the uninformative (0, 1). `successes` above `trials` is
/// clamped to `trials`.
pub fn wilson_interval(successes: usize, trials: usize, z: f64) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 1.0);
    }
    let n = trials as f64;
    let p = successes.min(trials) as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At 0/n and n/n the bound equals p̂ exactly in real arithmetic; pin it so rounding
    // cannot put it a hair outside [0, 1] or off p̂.
    let low = if successes == 0 { 0.0 } else { (centre - half).max(0.0) };
    let high = if successes >= trials { 1.0 } else { (centre + half).min(1.0) };
    (low, high)
}

/// The median of `values` (the mean of the middle two for an even count); `None` when empty.
/// NaNs sort last (`total_cmp`).
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) })
}

/// The arithmetic mean of `values`; `None` when empty.
pub fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) {
        assert!((a.0 - b.0).abs() < 5e-5 && (a.1 - b.1).abs() < 5e-5, "{a:?} vs {b:?}");
    }

    #[test]
    fn wilson_matches_published_values() {
        // Newcombe (1998), Stat. Med. 17:857, Table I, method 3 (Wilson, z = 1.96): 81/263,
        // 15/148, 0/20 and 1/29. The others from the closed form (0/10: the upper bound is
        // z²/n / (1 + z²/n)).
        close(wilson_interval(0, 20, 1.96), (0.0, 0.1611));
        close(wilson_interval(0, 10, 1.96), (0.0, 0.2775));
        close(wilson_interval(10, 10, 1.96), (0.7225, 1.0));
        close(wilson_interval(1, 29, 1.96), (0.0061, 0.1718));
        close(wilson_interval(81, 263, 1.96), (0.2553, 0.3662));
        close(wilson_interval(15, 148, 1.96), (0.0624, 0.1605));
        // 45/50 at the exact 95 % quantile: centre 0.8845, half-width 0.0966.
        close(wilson_interval(45, 50, Z_95), (0.7864, 0.9565));
        close(wilson_interval(5, 10, Z_95), (0.2366, 0.7634));
        assert_eq!(wilson_interval(0, 0, Z_95), (0.0, 1.0));
        assert_eq!(wilson_interval(7, 5, Z_95), wilson_interval(5, 5, Z_95));
    }

    #[test]
    fn wilson_contains_the_estimate_and_narrows() {
        for n in 1..60 {
            for s in 0..=n {
                let (lo, hi) = wilson_interval(s, n, Z_95);
                let p = s as f64 / n as f64;
                assert!(0.0 <= lo && lo <= p && p <= hi && hi <= 1.0, "{s}/{n}: {lo} {hi}");
            }
        }
        let w = |s, n| {
            let (lo, hi) = wilson_interval(s, n, Z_95);
            hi - lo
        };
        assert!(w(50, 100) < w(5, 10) && w(500, 1000) < w(50, 100));
    }

    #[test]
    fn median_and_mean() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0]), Some(3.0));
        assert_eq!(median(&[5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(mean(&[]), None);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
    }
}
