//! Sampling a [`Shape`] into one target per robot: explicit points, a filled polygon on a
//! hexagonal lattice, or points evenly along a polyline.

use sph_core::math::Real;

use crate::scenario::Shape;

/// A sampling error: the key under `formation.shape` and what was expected.
pub type ShapeError = (&'static str, String);

/// Bisection steps of the lattice spacing (the spacing interval shrinks by 2⁴⁰: far below a
/// micrometre for any field).
const SPACING_STEPS: usize = 40;

/// The targets of `shape` for `n` robots, m, in the shape's sample order.
///
/// - `points`: the points as given (exactly `n`).
/// - `polygon`: the hexagonal lattice (rows `s·√3/2` apart, odd rows shifted by `s/2`,
///   anchored at the polygon's vertex mean) with the largest spacing `s` that puts at least `n`
///   lattice points inside the polygon (even–odd rule); of those the `n` farthest from the
///   boundary are kept (ties in lattice order), so a surplus is trimmed from the rim. The
///   spacing is found by bisection between a quarter and twice the spacing of a lattice that
///   covers the area exactly, `√(2A / (√3 n))`.
/// - `outline`: `n` points at equal arc length along the polyline, from its first vertex; an
///   open polyline has both ends as targets (spacing `L/(n − 1)`), a closed one spacing `L/n`.
///
/// # Errors
/// The offending key and what was expected: the wrong number of points, a degenerate
/// polygon or polyline, or a polygon too small or thin for `n` lattice points.
pub fn sample(shape: &Shape, n: usize) -> Result<Vec<[Real; 2]>, ShapeError> {
    match shape {
        Shape::Points { points } => {
            if points.len() != n {
                return Err((
                    "points",
                    format!("expected one target per robot ({n} points), got {}", points.len()),
                ));
            }
            finite(points)?;
            Ok(points.clone())
        }
        Shape::Polygon { points } => {
            if points.len() < 3 {
                return Err(("points", format!("expected at least 3 vertices, got {}", points.len())));
            }
            finite(points)?;
            polygon_lattice(points, n)
        }
        Shape::Outline { points, closed } => {
            let min = if *closed { 3 } else { 2 };
            if points.len() < min {
                return Err((
                    "points",
                    format!(
                        "expected at least {min} vertices for a {} outline, got {}",
                        kind(*closed),
                        points.len()
                    ),
                ));
            }
            finite(points)?;
            outline(points, *closed, n)
        }
    }
}

fn kind(closed: bool) -> &'static str {
    if closed { "closed" } else { "open" }
}

fn finite(points: &[[Real; 2]]) -> Result<(), ShapeError> {
    match points.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
        Some(i) => {
            Err(("points", format!("expected finite points [x, y] in m, got {:?} at index {i}", points[i])))
        }
        None => Ok(()),
    }
}

/// Whether `p` lies inside the polygon `poly` (even–odd rule; either winding).
pub fn inside_polygon(poly: &[[Real; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for k in 0..n {
        let a = [poly[k][0] as f64, poly[k][1] as f64];
        let b = [poly[(k + 1) % n][0] as f64, poly[(k + 1) % n][1] as f64];
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from `p` to the polygon's boundary, m.
fn boundary_distance(poly: &[[Real; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|k| {
            let a = [poly[k][0] as f64, poly[k][1] as f64];
            let b = [poly[(k + 1) % n][0] as f64, poly[(k + 1) % n][1] as f64];
            segment_distance(a, b, p)
        })
        .fold(f64::INFINITY, f64::min)
}

fn segment_distance(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Twice the signed area of the polygon, m² (positive counter-clockwise).
fn area2(poly: &[[Real; 2]]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            a[0] as f64 * b[1] as f64 - b[0] as f64 * a[1] as f64
        })
        .sum()
}

/// The hexagonal lattice points of spacing `s` inside `poly`, anchored at `anchor`, in row
/// order (bottom row first, left to right).
fn lattice(poly: &[[Real; 2]], s: f64, anchor: [f64; 2]) -> Vec<[f64; 2]> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in poly {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d] as f64);
            hi[d] = hi[d].max(p[d] as f64);
        }
    }
    let row = s * 3f64.sqrt() / 2.0;
    let (k0, k1) = (((lo[1] - anchor[1]) / row).floor() as i64, ((hi[1] - anchor[1]) / row).ceil() as i64);
    let mut out = Vec::new();
    for k in k0..=k1 {
        let y = anchor[1] + k as f64 * row;
        let shift = if k.rem_euclid(2) == 1 { 0.5 * s } else { 0.0 };
        let (j0, j1) = (
            ((lo[0] - anchor[0] - shift) / s).floor() as i64,
            ((hi[0] - anchor[0] - shift) / s).ceil() as i64,
        );
        for j in j0..=j1 {
            // Tested as the target will be stored (f32), so a point on an edge cannot round
            // out of the polygon.
            let p = [(anchor[0] + shift + j as f64 * s) as Real as f64, y as Real as f64];
            if inside_polygon(poly, p) {
                out.push(p);
            }
        }
    }
    out
}

fn polygon_lattice(poly: &[[Real; 2]], n: usize) -> Result<Vec<[Real; 2]>, ShapeError> {
    let area = 0.5 * area2(poly).abs();
    if area < 1e-12 {
        return Err(("points", "expected a polygon with non-zero area".to_owned()));
    }
    let m = poly.len() as f64;
    let anchor = [
        poly.iter().map(|p| p[0] as f64).sum::<f64>() / m,
        poly.iter().map(|p| p[1] as f64).sum::<f64>() / m,
    ];
    let s0 = (2.0 * area / (3f64.sqrt() * n as f64)).sqrt();
    let (mut lo, mut hi) = (0.25 * s0, 2.0 * s0);
    if lattice(poly, lo, anchor).len() < n {
        return Err((
            "points",
            format!(
                "expected a polygon that holds {n} lattice points; even at spacing {lo:.4} m it holds {} (too thin or too small)",
                lattice(poly, lo, anchor).len()
            ),
        ));
    }
    for _ in 0..SPACING_STEPS {
        let mid = 0.5 * (lo + hi);
        if lattice(poly, mid, anchor).len() >= n {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let pts = lattice(poly, lo, anchor);
    let mut order: Vec<(f64, usize)> =
        pts.iter().enumerate().map(|(i, p)| (boundary_distance(poly, *p), i)).collect();
    // Deepest first; equal depths keep lattice order.
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut keep: Vec<usize> = order.into_iter().take(n).map(|(_, i)| i).collect();
    keep.sort_unstable();
    Ok(keep.into_iter().map(|i| [pts[i][0] as Real, pts[i][1] as Real]).collect())
}

fn outline(points: &[[Real; 2]], closed: bool, n: usize) -> Result<Vec<[Real; 2]>, ShapeError> {
    let m = points.len();
    let segs = if closed { m } else { m - 1 };
    let seg = |k: usize| {
        let (a, b) = (points[k], points[(k + 1) % m]);
        ([a[0] as f64, a[1] as f64], [b[0] as f64, b[1] as f64])
    };
    let lens: Vec<f64> = (0..segs)
        .map(|k| {
            let (a, b) = seg(k);
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .collect();
    let total: f64 = lens.iter().sum();
    if total <= 0.0 {
        return Err(("points", "expected a polyline of non-zero length".to_owned()));
    }
    let step = if closed || n < 2 { total / n as f64 } else { total / (n - 1) as f64 };
    let mut out = Vec::with_capacity(n);
    let (mut k, mut start) = (0usize, 0.0f64);
    for i in 0..n {
        let target = (i as f64 * step).min(total);
        while k + 1 < segs && start + lens[k] < target {
            start += lens[k];
            k += 1;
        }
        let (a, b) = seg(k);
        let t = if lens[k] > 0.0 { ((target - start) / lens[k]).clamp(0.0, 1.0) } else { 0.0 };
        out.push([(a[0] + t * (b[0] - a[0])) as Real, (a[1] + t * (b[1] - a[1])) as Real]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_spacing(p: &[[Real; 2]]) -> f64 {
        let mut m = f64::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                m = m.min(((p[i][0] - p[j][0]) as f64).hypot((p[i][1] - p[j][1]) as f64));
            }
        }
        m
    }

    #[test]
    fn polygon_gives_n_lattice_points_inside_at_the_covering_spacing() {
        let square = vec![[0.0, 0.0], [0.3, 0.0], [0.3, 0.3], [0.0, 0.3]];
        for n in [1, 7, 20, 49, 100] {
            let t = sample(&Shape::Polygon { points: square.clone() }, n).unwrap();
            assert_eq!(t.len(), n);
            assert!(t.iter().all(|p| inside_polygon(&square, [p[0] as f64, p[1] as f64])));
            if n >= 20 {
                // Spread over the square: the spacing is near that of a lattice covering it.
                let s0 = (2.0 * 0.09 / (3f64.sqrt() * n as f64)).sqrt();
                let s = min_spacing(&t);
                assert!(s > 0.7 * s0 && s < 1.3 * s0, "n {n}: spacing {s} against {s0}");
            }
        }
        // A non-convex L: no target in the notch.
        let l = vec![[0.0, 0.0], [0.3, 0.0], [0.3, 0.1], [0.1, 0.1], [0.1, 0.3], [0.0, 0.3]];
        let t = sample(&Shape::Polygon { points: l }, 30).unwrap();
        assert!(t.iter().all(|p| !(p[0] > 0.1 && p[1] > 0.1)));
        // Too thin for the robots: an error naming the key.
        let sliver = vec![[0.0, 0.0], [1e-7, 0.0], [0.0, 1e-7]];
        assert_eq!(sample(&Shape::Polygon { points: sliver }, 50).unwrap_err().0, "points");
    }

    #[test]
    fn outline_spaces_points_evenly() {
        let sq = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let t = sample(&Shape::Outline { points: sq.clone(), closed: true }, 8).unwrap();
        let expect =
            [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 0.5], [1.0, 1.0], [0.5, 1.0], [0.0, 1.0], [0.0, 0.5]];
        for (a, b) in t.iter().zip(expect) {
            assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6, "{a:?} {b:?}");
        }
        let line =
            sample(&Shape::Outline { points: vec![[0.0, 0.0], [0.9, 0.0]], closed: false }, 10).unwrap();
        assert!((line[9][0] - 0.9).abs() < 1e-6 && (line[1][0] - 0.1).abs() < 1e-6);
        assert!(sample(&Shape::Outline { points: vec![[0.0, 0.0]], closed: false }, 3).is_err());
        assert!(sample(&Shape::Outline { points: vec![[0.0, 0.0], [0.0, 0.0]], closed: false }, 3).is_err());
    }

    #[test]
    fn points_need_one_per_robot() {
        let p = Shape::Points { points: vec![[0.1, 0.1], [0.2, 0.2]] };
        assert_eq!(sample(&p, 2).unwrap().len(), 2);
        assert!(sample(&p, 3).unwrap_err().1.contains("3 points"));
    }
}
