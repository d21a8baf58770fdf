//! The placement's spacing test on a cell grid: whether a candidate start position keeps
//! `min_spacing` from every robot placed so far, without comparing it with all of them.

use sph_core::math::{Real, Vector};

/// The robots placed so far, bucketed in square cells of side `min_spacing` over the start
/// rectangle: a robot closer than the spacing to a candidate is in its cell or one of the
/// eight around it. The test compares the same squared distances with the same bound as the
/// all-pairs test, so it accepts and rejects exactly the same candidates (same placement).
pub(super) struct Occupancy {
    lo: [Real; 2],
    cell: Real,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<Vector>>,
    min2: Real,
}

impl Occupancy {
    /// An empty grid over `lo`–`hi` (m) for robots `min_spacing` (m) apart.
    pub(super) fn new(lo: [Real; 2], hi: [Real; 2], min_spacing: Real) -> Occupancy {
        // At least 1 mm cells, and at most 2²⁰ of them: a tiny spacing on a huge area gets
        // bigger cells (a looser but still exact test: it compares more robots).
        let area = ((hi[0] - lo[0]).max(0.0) as f64) * ((hi[1] - lo[1]).max(0.0) as f64);
        let floor = (area / (1u64 << 20) as f64).sqrt() as Real;
        let cell = min_spacing.max(1e-3).max(floor);
        let nx = (((hi[0] - lo[0]) / cell).max(0.0) as usize) + 1;
        let ny = (((hi[1] - lo[1]) / cell).max(0.0) as usize) + 1;
        Occupancy { lo, cell, nx, ny, cells: vec![Vec::new(); nx * ny], min2: min_spacing * min_spacing }
    }

    fn index(&self, p: Vector) -> (usize, usize) {
        let ix = (((p.x - self.lo[0]) / self.cell).max(0.0) as usize).min(self.nx - 1);
        let iy = (((p.y - self.lo[1]) / self.cell).max(0.0) as usize).min(self.ny - 1);
        (ix, iy)
    }

    /// Whether `p` is at least the spacing from every robot added so far.
    pub(super) fn is_free(&self, p: Vector) -> bool {
        let (ix, iy) = self.index(p);
        // Two cells each way, not one: the cell index of a position within a spacing of a
        // cell edge may round either way.
        for jy in iy.saturating_sub(2)..(iy + 3).min(self.ny) {
            for jx in ix.saturating_sub(2)..(ix + 3).min(self.nx) {
                if !self.cells[jy * self.nx + jx].iter().all(|q| (q - p).norm_squared() >= self.min2) {
                    return false;
                }
            }
        }
        true
    }

    /// Add a placed robot at `p`.
    pub(super) fn add(&mut self, p: Vector) {
        let (ix, iy) = self.index(p);
        self.cells[iy * self.nx + ix].push(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::rng::SplitMix64;

    /// The grid accepts exactly the candidates the all-pairs test accepts.
    #[test]
    fn same_decisions_as_all_pairs() {
        let mut rng = SplitMix64::new(11);
        let (lo, hi, s) = ([0.1, 0.2], [1.3, 0.9], 0.05);
        let mut grid = Occupancy::new(lo, hi, s);
        let mut placed: Vec<Vector> = Vec::new();
        let (mut accepted, mut rejected) = (0, 0);
        for _ in 0..20_000 {
            let p = Vector::new(rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]));
            let all = placed.iter().all(|q| (q - p).norm_squared() >= s * s);
            assert_eq!(grid.is_free(p), all, "{p:?}");
            if all {
                grid.add(p);
                placed.push(p);
                accepted += 1;
            } else {
                rejected += 1;
            }
        }
        assert!(accepted > 100 && rejected > 1000, "{accepted} / {rejected}");
    }
}
