//! Fixed-radius neighbour search: a uniform cell grid rebuilt by counting sort each step.
//!
//! Cells are at least as wide as the interaction radius, so every neighbour of a point lies
//! in the 3 × 3 block of cells around it; with row-major cell numbering the three cells of a
//! block row are contiguous in sorted order, so a query scans three contiguous ranges.
//! Points far apart (an outlier kilometres away) cannot blow up memory: the cell count is
//! capped, and the cells grow instead (still correct, only more candidates per query).
//!
//! The cells are stored with an empty column on each side and an empty row after the last,
//! so that a stored point's half shell is three look-ups from its own cell, with no clamping
//! at the borders (the padding holds no point, so the sorted order is that of the plain grid).

use alloc::vec::Vec;

use crate::math::{Real, Vector};

/// A uniform grid over a set of points, sorted by cell.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    cell: Real,
    inv_cell: Real,
    origin: Vector,
    nx: usize,
    ny: usize,
    /// Row stride of the padded cell numbering, `nx + 2` (column −1 and column nx are
    /// padding).
    stride: usize,
    /// `start[c]..start[c + 1]` are the sorted slots of padded cell `c`.
    start: Vec<u32>,
    /// The padded cell of each sorted slot.
    slot_cell: Vec<u32>,
    /// `order[s]` is the original index of the point in sorted slot `s`.
    order: Vec<u32>,
    /// The cell of each original point.
    cell_of: Vec<u32>,
    /// Each point's rank among the earlier points of its cell (counting-sort scratch).
    rank: Vec<u32>,
}

impl CellGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuild over `points` with cells at least `radius` wide. Points for which `include`
    /// is false are left out. Allocates only when the point count or the cell count grows.
    #[inline(always)]
    pub fn build(&mut self, points: &[Vector], radius: Real, include: impl Fn(usize) -> bool) {
        self.order.clear();
        self.cell_of.clear();
        let mut lo = Vector::new(Real::INFINITY, Real::INFINITY);
        let mut hi = Vector::new(Real::NEG_INFINITY, Real::NEG_INFINITY);
        let mut count = 0usize;
        for (i, p) in points.iter().enumerate() {
            if include(i) {
                lo = lo.inf(p);
                hi = hi.sup(p);
                count += 1;
            }
        }
        if count == 0 {
            self.nx = 0;
            self.ny = 0;
            self.stride = 0;
            self.slot_cell.clear();
            self.start.clear();
            self.start.push(0);
            self.cell_of.resize(points.len(), u32::MAX);
            return;
        }
        let ext = hi - lo;
        // Cap the cell count at max(4 n, 64): enlarge cells if the points are spread out.
        let max_cells = (4 * count).max(64) as f64;
        // A margin above the radius so that rounding in the cell computation can never put
        // two points within `radius` of each other two cells apart.
        let mut cell = radius.max(1e-6) * 1.0001;
        let cells_for = |c: Real| ((ext.x / c) as f64 + 1.0) * ((ext.y / c) as f64 + 1.0);
        if cells_for(cell) > max_cells {
            let area = (ext.x as f64 + cell as f64) * (ext.y as f64 + cell as f64);
            cell = cell.max(libm_sqrt(area / max_cells) as Real);
            while cells_for(cell) > max_cells {
                cell *= 1.25;
            }
        }
        self.cell = cell;
        self.inv_cell = 1.0 / cell;
        self.origin = lo;
        self.nx = (ext.x * self.inv_cell) as usize + 1;
        self.ny = (ext.y * self.inv_cell) as usize + 1;
        self.stride = self.nx + 2;
        // Rows 0..ny and one padding row.
        let ncell = self.stride * (self.ny + 1);
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        // Each point's rank among the earlier points of its cell is taken while counting, so
        // the placing loop below reads `start` only (no read-modify-write chain through
        // `fill` for consecutive points of one cell).
        // (The cells in one loop and the counts in another: `extend` from an exact-size
        // iterator writes without a capacity check per point.)
        let mut cell_of = core::mem::take(&mut self.cell_of);
        cell_of.extend(
            points
                .iter()
                .enumerate()
                .map(|(i, p)| if include(i) { self.cell_index(p) as u32 } else { u32::MAX }),
        );
        self.cell_of = cell_of;
        self.rank.clear();
        self.rank.resize(points.len(), 0);
        for (&c, r) in self.cell_of.iter().zip(&mut self.rank) {
            if c != u32::MAX {
                let n = &mut self.start[c as usize + 1];
                *r = *n;
                *n += 1;
            }
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        self.order.resize(count, 0);
        self.slot_cell.resize(count, 0);
        // Stable counting sort: slots of a cell hold points in increasing original index.
        for (i, (&c, &r)) in self.cell_of.iter().zip(&self.rank).enumerate() {
            if c != u32::MAX {
                let s = (self.start[c as usize] + r) as usize;
                self.order[s] = i as u32;
                self.slot_cell[s] = c;
            }
        }
    }

    #[inline(always)]
    fn cell_coords(&self, p: &Vector) -> (usize, usize) {
        // Through i32: the float-to-int conversion is one instruction plus a fix-up (to usize
        // it is a dozen); the cell count is capped far below i32::MAX, and a saturated value is
        // clamped below like any other.
        let cx = ((p.x - self.origin.x) * self.inv_cell) as i32;
        let cy = ((p.y - self.origin.y) * self.inv_cell) as i32;
        let (cx, cy) = (cx.max(0) as usize, cy.max(0) as usize);
        (cx.min(self.nx - 1), cy.min(self.ny - 1))
    }

    /// The padded cell of `p`.
    #[inline(always)]
    fn cell_index(&self, p: &Vector) -> usize {
        let (cx, cy) = self.cell_coords(p);
        cy * self.stride + cx + 1
    }

    /// Original indices of the points, in cell order.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Number of points in the grid (for the tests: the step reads `order().len()`).
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the grid holds no point.
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The (up to three) contiguous ranges of *sorted slots* that may hold neighbours of a
    /// point at `p` within the build radius. Unused ranges are empty.
    #[inline(always)]
    pub fn candidate_ranges(&self, p: &Vector) -> [(u32, u32); 3] {
        let mut out = [(0u32, 0u32); 3];
        if self.nx == 0 {
            return out;
        }
        // Clamp into the grid: a query outside the bounds still sees the edge cells (a point
        // beyond them is farther than one cell from every stored point anyway).
        let fx = (p.x - self.origin.x) * self.inv_cell;
        let fy = (p.y - self.origin.y) * self.inv_cell;
        if !(fx > -1.0 && fy > -1.0 && fx < (self.nx + 1) as Real && fy < (self.ny + 1) as Real) {
            return out;
        }
        let cx = if fx < 0.0 { -1 } else { fx as isize };
        let cy = if fy < 0.0 { -1 } else { fy as isize };
        let x0 = (cx - 1).max(0) as usize;
        let x1 = ((cx + 1).max(0) as usize).min(self.nx - 1);
        if x0 > x1 {
            return out;
        }
        for (k, dy) in (-1isize..=1).enumerate() {
            let y = cy + dy;
            if y < 0 || y >= self.ny as isize {
                continue;
            }
            let row = y as usize * self.stride + 1;
            out[k] = (self.start[row + x0], self.start[row + x1 + 1]);
        }
        out
    }
}

impl CellGrid {
    /// The "forward half shell" of sorted slot `slot`: two contiguous ranges of slots holding
    /// every stored point that may lie within the build radius of the point in `slot` and
    /// comes *after* `slot` in the half-shell order. Over all slots, every unordered pair of
    /// neighbours is seen exactly once, so pair terms can be computed once and applied to
    /// both points (Newton's third law).
    ///
    /// The cells visited relative to the point's own cell (cx, cy) are: its own cell after
    /// `slot`, (cx + 1, cy), and (cx − 1 ..= cx + 1, cy + 1).
    ///
    /// # Panics
    /// If `slot` is not a slot of the grid (`slot >= len()`).
    #[inline(always)]
    pub fn half_shell_ranges(&self, slot: u32) -> [(u32, u32); 2] {
        let c = self.slot_cell[slot as usize] as usize;
        // The padding column and row make every neighbour cell index valid.
        let below = c + self.stride;
        [(slot + 1, self.start[c + 2]), (self.start[below - 1], self.start[below + 2])]
    }
}

impl CellGrid {
    /// Number of cell rows (0 for an empty grid).
    pub(crate) fn rows(&self) -> usize {
        self.ny
    }

    /// The first sorted slot of cell row `y`; `row_start(rows())` is the point count. A
    /// slot's forward half shell ([`CellGrid::half_shell_ranges`]) lies in its own row and
    /// the next.
    pub(crate) fn row_start(&self, y: usize) -> u32 {
        self.start[y * self.stride]
    }

    /// The sorted slot of original point `i` (`u32::MAX` if it was left out): the inverse of
    /// [`CellGrid::order`], one point at a time.
    #[cfg(feature = "parallel")]
    pub(crate) fn slot_of_point(&self, i: usize) -> u32 {
        match self.cell_of[i] {
            u32::MAX => u32::MAX,
            c => self.start[c as usize] + self.rank[i],
        }
    }
}

fn libm_sqrt(x: f64) -> f64 {
    nalgebra::ComplexField::sqrt(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn brute(points: &[Vector], q: &Vector, r: Real) -> Vec<u32> {
        let mut v: Vec<u32> =
            (0..points.len() as u32).filter(|&j| (points[j as usize] - q).norm_squared() <= r * r).collect();
        v.sort();
        v
    }

    fn via_grid(g: &CellGrid, points: &[Vector], q: &Vector, r: Real) -> Vec<u32> {
        let mut v = Vec::new();
        for (a, b) in g.candidate_ranges(q) {
            for s in a..b {
                let j = g.order()[s as usize];
                if (points[j as usize] - q).norm_squared() <= r * r {
                    v.push(j);
                }
            }
        }
        v.sort();
        v
    }

    #[test]
    fn grid_queries_match_brute_force() {
        let mut rng = SplitMix64::new(1);
        let mut g = CellGrid::new();
        for trial in 0..20 {
            let n = 1 + trial * 37;
            let r = 0.1;
            let pts: Vec<Vector> =
                (0..n).map(|_| Vector::new(rng.uniform(-1.0, 1.0), rng.uniform(0.0, 0.5))).collect();
            g.build(&pts, r, |_| true);
            assert_eq!(g.len(), n);
            for q in &pts {
                assert_eq!(via_grid(&g, &pts, q, r), brute(&pts, q, r));
            }
            // Queries outside the cloud.
            for q in [Vector::new(-1.05, 0.2), Vector::new(5.0, 5.0), Vector::new(1.09, 0.55)] {
                assert_eq!(via_grid(&g, &pts, &q, r), brute(&pts, &q, r));
            }
        }
    }

    #[test]
    fn half_shells_see_every_pair_exactly_once() {
        let mut rng = SplitMix64::new(2);
        let r = 0.1;
        let mut pts: Vec<Vector> =
            (0..300).map(|_| Vector::new(rng.uniform(0.0, 1.0), rng.uniform(0.0, 0.7))).collect();
        // Some on exact cell borders too.
        pts.extend((0..30).map(|i| Vector::new((i % 6) as Real * 0.10001, (i / 6) as Real * 0.10001)));
        let mut g = CellGrid::new();
        g.build(&pts, r, |_| true);
        let mut seen = alloc::collections::BTreeSet::new();
        for slot in 0..g.len() as u32 {
            let i = g.order()[slot as usize];
            for (lo, hi) in g.half_shell_ranges(slot) {
                for s2 in lo..hi {
                    let j = g.order()[s2 as usize];
                    if (pts[i as usize] - pts[j as usize]).norm_squared() <= r * r {
                        assert!(seen.insert((i.min(j), i.max(j))), "pair {i},{j} twice");
                    }
                }
            }
        }
        let mut want = alloc::collections::BTreeSet::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                if (pts[i] - pts[j]).norm_squared() <= r * r {
                    want.insert((i as u32, j as u32));
                }
            }
        }
        assert_eq!(seen, want);
    }

    #[test]
    fn points_exactly_on_cell_borders() {
        // A lattice with spacing equal to the cell width puts every point on a border.
        let r = 0.125;
        let pts: Vec<Vector> =
            (0..100).map(|i| Vector::new((i % 10) as Real * r, (i / 10) as Real * r)).collect();
        let mut g = CellGrid::new();
        g.build(&pts, r, |_| true);
        for q in &pts {
            assert_eq!(via_grid(&g, &pts, q, r), brute(&pts, q, r));
        }
    }

    #[test]
    fn outliers_do_not_explode_the_cell_count() {
        let mut pts: Vec<Vector> = (0..50).map(|i| Vector::new(i as Real * 0.01, 0.0)).collect();
        pts.push(Vector::new(1.0e6, -1.0e6));
        let mut g = CellGrid::new();
        g.build(&pts, 0.05, |_| true);
        assert!(g.start.len() <= 4 * pts.len() + 65 + 3 * g.stride, "{} cells", g.start.len());
        for q in &pts {
            assert_eq!(via_grid(&g, &pts, q, 0.05), brute(&pts, q, 0.05));
        }
    }

    #[test]
    fn excluded_points_are_left_out() {
        let pts: Vec<Vector> = (0..10).map(|i| Vector::new(i as Real * 0.01, 0.0)).collect();
        let mut g = CellGrid::new();
        g.build(&pts, 0.05, |i| i % 2 == 0);
        assert_eq!(g.len(), 5);
        assert!(g.order().iter().all(|&j| j % 2 == 0));
        g.build(&pts, 0.05, |_| false);
        assert!(g.is_empty());
        assert_eq!(g.candidate_ranges(&pts[0]), [(0, 0); 3]);
    }
}
