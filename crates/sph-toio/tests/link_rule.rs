//! The link rule gives the values its documentation (`sph_toio::link_rule`) states.

use sph_toio::link_rule::{self, THRESHOLD, ZETA_RANGE, compensation_ms, zeta};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// L_c = 2L + 17 − 0.55 (L − 30) + 0.25 (J − 20): the table's column, and the old 77 ms at
/// the Table II link.
#[test]
fn compensation_is_the_documented_fit() {
    let (l, j) = (link_rule::DEFAULT_LATENCY_MS, link_rule::DEFAULT_JITTER_MS);
    assert_eq!((l, j), (30.0, 20.0));
    assert!(close(compensation_ms(l, j), 77.0), "{}", compensation_ms(l, j));
    for (l, j, c) in [
        (15.0, 0.0, 50.25),
        (30.0, 0.0, 72.0),
        (50.0, 0.0, 101.0),
        (50.0, 30.0, 108.5),
        (80.0, 0.0, 144.5),
        (80.0, 40.0, 154.5),
    ] {
        assert!(close(compensation_ms(l, j), c), "{l} ± {j}: {} (expected {c})", compensation_ms(l, j));
        assert!(close(compensation_ms(l, j), 1.45 * l + 0.25 * j + 28.5));
    }
    // Shorter than the old 2L + 17 at long latencies, where that over-predicted.
    assert!(compensation_ms(50.0, 0.0) < 2.0 * 50.0 + 17.0 - 15.0);
    assert!(compensation_ms(80.0, 40.0) < 2.0 * 80.0 + 17.0 - 20.0);
}

/// ζ = clamp(0.2 + J/Δt + 0.2 · max(0, L_c − Δt)/Δt, 0.4, 0.8), I_thr = 3.
#[test]
fn zeta_is_the_documented_rule() {
    let at = |l: f64, j: f64| zeta(j, compensation_ms(l, j), 100.0);
    assert_eq!(THRESHOLD, 3.0);
    assert_eq!(ZETA_RANGE, (0.4, 0.8));
    // The Table II link: the value the real fields used to set by hand.
    assert_eq!(at(30.0, 20.0), 0.4);
    // Without jitter the floor holds at every latency measured.
    for l in [15.0, 30.0, 50.0, 80.0] {
        assert_eq!(at(l, 0.0), 0.4, "{l} ± 0");
    }
    for (l, j, z) in
        [(30.0, 30.0, 0.5), (30.0, 40.0, 0.6), (50.0, 30.0, 0.517), (80.0, 20.0, 0.499), (80.0, 40.0, 0.709)]
    {
        assert!((at(l, j) - z).abs() < 1e-6, "{l} ± {j}: ζ {} (expected {z})", at(l, j));
    }
    // Monotone in jitter and in the compensation horizon; capped.
    assert!(zeta(30.0, 100.0, 100.0) > zeta(20.0, 100.0, 100.0));
    assert!(zeta(30.0, 150.0, 100.0) > zeta(30.0, 100.0, 100.0));
    assert_eq!(zeta(100.0, 300.0, 100.0), 0.8);
    // In units of the period: the same link at a 50 ms period needs a larger tolerance.
    assert!((zeta(30.0, 0.0, 50.0) - 0.8).abs() < 1e-6);
}
