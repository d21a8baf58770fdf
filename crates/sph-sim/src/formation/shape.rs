//! Sampling a [`Shape`] into one target per robot: explicit points, a filled region (a
//! polygon, or text in an 8 × 8 bitmap font) on a hexagonal lattice, or points evenly along a
//! polyline.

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
/// - `text`: the lit pixels of the characters in `font8x8`'s public-domain 8 × 8 font (cells
///   of `height` m, side by side from `origin`) are the region, sampled as a polygon is (the
///   lattice anchored at the mean of the lit pixels' centres).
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
            if 0.5 * area2(points).abs() < 1e-12 {
                return Err(("points", "expected a polygon with non-zero area".to_owned()));
            }
            region_lattice(&Polygon(points), n, "points")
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
        Shape::Text { text, origin, height } => {
            let t = Text::new(text, *origin, *height)?;
            region_lattice(&t, n, "text")
        }
    }
}

/// A filled region the lattice is laid in.
trait Region {
    /// The bounding box, m: (min, max).
    fn bounds(&self) -> ([f64; 2], [f64; 2]);
    /// Whether `p` lies inside.
    fn contains(&self, p: [f64; 2]) -> bool;
    /// Distance from `p` to the region's boundary, m.
    fn depth(&self, p: [f64; 2]) -> f64;
    /// Area, m².
    fn area(&self) -> f64;
    /// The lattice's anchor point, m.
    fn anchor(&self) -> [f64; 2];
}

/// A simple polygon, even–odd rule.
struct Polygon<'a>(&'a [[Real; 2]]);

impl Region for Polygon<'_> {
    fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in self.0 {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d] as f64);
                hi[d] = hi[d].max(p[d] as f64);
            }
        }
        (lo, hi)
    }

    fn contains(&self, p: [f64; 2]) -> bool {
        inside_polygon(self.0, p)
    }

    fn depth(&self, p: [f64; 2]) -> f64 {
        boundary_distance(self.0, p)
    }

    fn area(&self) -> f64 {
        0.5 * area2(self.0).abs()
    }

    /// The vertex mean.
    fn anchor(&self) -> [f64; 2] {
        let m = self.0.len() as f64;
        [
            self.0.iter().map(|p| p[0] as f64).sum::<f64>() / m,
            self.0.iter().map(|p| p[1] as f64).sum::<f64>() / m,
        ]
    }
}

/// Pixels per character cell side in the bitmap font.
const GLYPH: usize = 8;

/// Text as the union of its lit pixels.
struct Text {
    /// Each character's rows, top row first; bit `c` of a row is column `c` from the left.
    glyphs: Vec<[u8; 8]>,
    origin: [f64; 2],
    /// Pixel side, m.
    px: f64,
}

impl Text {
    fn new(text: &str, origin: [Real; 2], height: Real) -> Result<Text, ShapeError> {
        use font8x8::UnicodeFonts as _;
        if !(height.is_finite() && height > 0.0) {
            return Err(("height", format!("expected a cell height > 0 m, got {height}")));
        }
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(("origin", format!("expected a finite point [x, y] in m, got {origin:?}")));
        }
        if text.is_empty() {
            return Err(("text", "expected at least one character".to_owned()));
        }
        let glyphs = text
            .chars()
            .map(|c| {
                font8x8::BASIC_FONTS.get(c).filter(|_| c == ' ' || c.is_ascii_graphic()).ok_or_else(|| {
                    ("text", format!("expected printable ASCII characters (the 8 × 8 font's), got {c:?}"))
                })
            })
            .collect::<Result<Vec<[u8; 8]>, _>>()?;
        let t =
            Text { glyphs, origin: [origin[0] as f64, origin[1] as f64], px: height as f64 / GLYPH as f64 };
        if t.lit_count() == 0 {
            return Err(("text", format!("expected text with at least one visible character, got {text:?}")));
        }
        Ok(t)
    }

    /// Pixel columns and rows of the whole text.
    fn size(&self) -> (i64, i64) {
        ((GLYPH * self.glyphs.len()) as i64, GLYPH as i64)
    }

    /// Whether pixel (column `i` from the left, row `j` from the bottom) is lit; outside the
    /// text, not.
    fn lit(&self, i: i64, j: i64) -> bool {
        let (w, h) = self.size();
        if i < 0 || j < 0 || i >= w || j >= h {
            return false;
        }
        let (g, c) = (i as usize / GLYPH, i as usize % GLYPH);
        self.glyphs[g][GLYPH - 1 - j as usize] >> c & 1 == 1
    }

    fn lit_count(&self) -> usize {
        let (w, h) = self.size();
        (0..w).flat_map(|i| (0..h).map(move |j| (i, j))).filter(|&(i, j)| self.lit(i, j)).count()
    }

    /// The pixel holding `p`.
    fn pixel(&self, p: [f64; 2]) -> (i64, i64) {
        (
            ((p[0] - self.origin[0]) / self.px).floor() as i64,
            ((p[1] - self.origin[1]) / self.px).floor() as i64,
        )
    }
}

impl Region for Text {
    fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let (w, h) = self.size();
        (self.origin, [self.origin[0] + w as f64 * self.px, self.origin[1] + h as f64 * self.px])
    }

    fn contains(&self, p: [f64; 2]) -> bool {
        let (i, j) = self.pixel(p);
        self.lit(i, j)
    }

    /// The distance to the nearest unlit pixel (the ring round the text counts as unlit).
    fn depth(&self, p: [f64; 2]) -> f64 {
        let (w, h) = self.size();
        let mut best = f64::INFINITY;
        for i in -1..=w {
            for j in -1..=h {
                if self.lit(i, j) {
                    continue;
                }
                let x0 = self.origin[0] + i as f64 * self.px;
                let y0 = self.origin[1] + j as f64 * self.px;
                let dx = (x0 - p[0]).max(p[0] - (x0 + self.px)).max(0.0);
                let dy = (y0 - p[1]).max(p[1] - (y0 + self.px)).max(0.0);
                best = best.min(dx.hypot(dy));
            }
        }
        best
    }

    fn area(&self) -> f64 {
        self.lit_count() as f64 * self.px * self.px
    }

    /// The mean of the lit pixels' centres.
    fn anchor(&self) -> [f64; 2] {
        let (w, h) = self.size();
        let (mut sx, mut sy, mut k) = (0.0, 0.0, 0.0);
        for i in 0..w {
            for j in 0..h {
                if self.lit(i, j) {
                    sx += i as f64 + 0.5;
                    sy += j as f64 + 0.5;
                    k += 1.0;
                }
            }
        }
        [self.origin[0] + sx / k * self.px, self.origin[1] + sy / k * self.px]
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

/// The hexagonal lattice points of spacing `s` inside `region`, anchored at `anchor`, in row
/// order (bottom row first, left to right).
fn lattice(region: &dyn Region, s: f64, anchor: [f64; 2]) -> Vec<[f64; 2]> {
    let (lo, hi) = region.bounds();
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
            // out of the region.
            let p = [(anchor[0] + shift + j as f64 * s) as Real as f64, y as Real as f64];
            if region.contains(p) {
                out.push(p);
            }
        }
    }
    out
}

/// `n` targets on the hexagonal lattice in `region` (the rule of [`sample`]); errors name
/// `key`.
fn region_lattice(region: &dyn Region, n: usize, key: &'static str) -> Result<Vec<[Real; 2]>, ShapeError> {
    let area = region.area();
    let anchor = region.anchor();
    let s0 = (2.0 * area / (3f64.sqrt() * n as f64)).sqrt();
    let (mut lo, mut hi) = (0.25 * s0, 2.0 * s0);
    if lattice(region, lo, anchor).len() < n {
        return Err((
            key,
            format!(
                "expected a region that holds {n} lattice points; even at spacing {lo:.4} m it holds {} (too thin or too small)",
                lattice(region, lo, anchor).len()
            ),
        ));
    }
    for _ in 0..SPACING_STEPS {
        let mid = 0.5 * (lo + hi);
        if lattice(region, mid, anchor).len() >= n {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let pts = lattice(region, lo, anchor);
    let mut order: Vec<(f64, usize)> = pts.iter().enumerate().map(|(i, p)| (region.depth(*p), i)).collect();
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

    /// "HI" at 0.4 m: every target on a lit pixel of its letter, none in the gap between the
    /// H's legs or beside the I's stem, both letters used, spacing near the covering one.
    #[test]
    fn text_targets_lie_on_the_lit_pixels() {
        let shape = Shape::Text { text: "HI".into(), origin: [0.1, 0.2], height: 0.4 };
        let t = sample(&shape, 30).unwrap();
        assert_eq!(t.len(), 30);
        let px = 0.05;
        // 'H' is 0x33 on six rows and 0x3F on its bar (columns 0, 1, 4, 5; all six): no target
        // in the gap (columns 2–3) off the bar's row (the fourth from the top, pixel row 4
        // from the bottom).
        for p in &t {
            let (i, j) = (((p[0] - 0.1) / px).floor() as i64, ((p[1] - 0.2) / px).floor() as i64);
            if i < 8 {
                assert!(matches!(i, 0 | 1 | 4 | 5) || j == 4, "in the H's gap: {p:?} (pixel {i}, {j})");
            }
            assert!(j >= 1, "on the empty bottom row: {p:?}");
        }
        let h = t.iter().filter(|p| p[0] < 0.5).count();
        assert!(h > 10 && h < 25, "{h} targets on the H, {} on the I", 30 - h);
        let s0 = (2.0 * (48.0 * (px * px) as f64) / (3f64.sqrt() * 30.0)).sqrt();
        let s = min_spacing(&t);
        assert!(s > 0.6 * s0 && s < 1.3 * s0, "spacing {s} against {s0}");
    }

    #[test]
    fn text_errors_name_the_key() {
        let text = |t: &str, h: Real| Shape::Text { text: t.into(), origin: [0.0, 0.0], height: h };
        assert_eq!(sample(&text("A", 0.0), 5).unwrap_err().0, "height");
        let e = sample(&text("Aé", 0.3), 5).unwrap_err();
        assert_eq!(e.0, "text");
        assert!(e.1.contains("printable ASCII") && e.1.contains("'é'"), "{}", e.1);
        assert!(sample(&text("  ", 0.3), 5).unwrap_err().1.contains("visible"));
        assert!(sample(&text("", 0.3), 5).unwrap_err().1.contains("at least one character"));
        let o = Shape::Text { text: "A".into(), origin: [Real::NAN, 0.0], height: 0.3 };
        assert_eq!(sample(&o, 5).unwrap_err().0, "origin");
    }

    #[test]
    fn points_need_one_per_robot() {
        let p = Shape::Points { points: vec![[0.1, 0.1], [0.2, 0.2]] };
        assert_eq!(sample(&p, 2).unwrap().len(), 2);
        assert!(sample(&p, 3).unwrap_err().1.contains("3 points"));
    }
}
