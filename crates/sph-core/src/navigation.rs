//! Extension (not in the paper): a navigation field over what the collision points reveal.
//!
//! **What.** The shared collision points are rasterised onto a coarse grid: a cell whose centre
//! lies within [`NavigationParams::clearance`] of a point is *marked*, and crossing it costs
//! [`NavigationParams::penalty`] times its length. Unknown space is free (the robots cannot see
//! obstacles; only what they have hit is known). The travel time `T` from the goal over this
//! grid is solved with the fast marching method (the eikonal equation `|∇T| = cost`), so `T` is
//! the length of the cheapest path from a point to the goal round every marked region, and
//! `−∇T` points along it. A robot whose straight segment to the goal crosses a marked cell is
//! pulled along `−∇T` with the magnitude the straight pull would have at distance `T`;
//! every other robot keeps the straight pull of eq. 7.
//!
//! **Why.** Eq. 13 makes each point repel, so a swarm escapes a pocket only once enough points
//! fill its mouth, and the sum over many points cages robots that a wall's hit count, not its
//! extent, surrounds (`docs/extensions.md` §5). A path searched round the revealed points
//! leads out of pockets and chambers without filling them, the textbook remedy for the local
//! minima of potential fields. Marked cells cost a finite amount, so a path always exists, even
//! where false points close a passage.
//!
//! The field is one per swarm (it depends on the shared points and the goal only) and is
//! rebuilt when the points have changed, at most every
//! [`NavigationParams::rebuild_cycles`] cycles.

use alloc::collections::BinaryHeap;
use alloc::vec::Vec;
use core::cmp::Reverse;

use crate::error::{CoreError, check};
use crate::math::{Real, Vector, sqrt};

/// Parameters of the navigation field. See the [module](self) documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct NavigationParams {
    /// Side of a grid cell, m. Default 0.02: under the narrowest passage a robot fits through
    /// (the cap diameter 0.045 plus play) by a factor of four, so a passage keeps free cells.
    pub cell: Real,
    /// Radius round each collision point within which a cell is marked, m. Default 0.015: the
    /// point sits at the effective centre of the robot that stalled, 0.01–0.035 m from the
    /// obstacle's surface, so the marks cover the obstacle side without closing a passage of
    /// two cap diameters.
    pub clearance: Real,
    /// Cost factor of a marked cell (free cells cost 1), dimensionless. Default 50: crossing
    /// a band of marks 0.04 m deep costs as much as a 2 m detour, longer than any detour on a
    /// field of 1.5 m, while the field stays finite everywhere.
    pub penalty: Real,
    /// Free margin round the box of the goal, the robots and the points, m. Default 0.3: room
    /// for paths round the end of a revealed wall.
    pub margin: Real,
    /// The field is rebuilt at most every this many control cycles (when the points changed),
    /// cycles. Default 2 (0.2 s at the paper's period): points arrive in bursts, and the path
    /// changes little within two cycles.
    pub rebuild_cycles: u32,
    /// Upper bound on the grid's cell count; a larger box coarsens the cells to fit. Default
    /// 2^18 (1 MiB of travel times): a 10 m square at 0.02 m.
    pub max_cells: u32,
    /// Only robots that are stuck follow the field, s: a robot follows it once its best
    /// distance to the goal has not fallen by [`NavigationParams::progress`] for this long, and
    /// keeps following it until it is within [`NavigationParams::release`] of the goal.
    /// `None`: every robot follows the field. Default 10 s: longer than a swarm takes to flow
    /// round one obstacle, so only robots left behind (a straggler in a pocket) use the field.
    pub patience: Option<Real>,
    /// The decrease of a robot's best distance to the goal that counts as progress, m. Default
    /// 0.05 (about a cap diameter).
    pub progress: Real,
    /// Factor on the obstacle term (eq. 13) of a robot that follows the field, dimensionless.
    /// Default 1 (eq. 13 unchanged): with less, stragglers held by the summed repulsion of many
    /// points go free, but robots that follow a field whose marks are still sparse run into
    /// the unmarked walls (`docs/extensions.md` §6).
    pub follower_obstacle_gain: Real,
    /// A stuck robot follows the field until it is this close to the goal, m. Default 0.2 (the
    /// stagnation detector's free radius: inside it the robot has arrived).
    pub release: Real,
}

impl Default for NavigationParams {
    fn default() -> Self {
        NavigationParams {
            cell: 0.02,
            clearance: 0.015,
            penalty: 50.0,
            margin: 0.3,
            rebuild_cycles: 2,
            max_cells: 1 << 18,
            patience: Some(10.0),
            progress: 0.05,
            release: 0.2,
            follower_obstacle_gain: 1.0,
        }
    }
}

impl NavigationParams {
    /// Reject non-finite or out-of-range values; the error names the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("navigation.cell", self.cell, self.cell > 0.0, "> 0 m")?;
        check("navigation.clearance", self.clearance, self.clearance >= 0.0, ">= 0 m")?;
        check("navigation.penalty", self.penalty, self.penalty >= 1.0, ">= 1")?;
        check("navigation.margin", self.margin, self.margin >= 0.0, ">= 0 m")?;
        check("navigation.rebuild_cycles", self.rebuild_cycles, self.rebuild_cycles >= 1, ">= 1 cycle")?;
        check("navigation.max_cells", self.max_cells, self.max_cells >= 16, ">= 16 cells")?;
        if let Some(t) = self.patience {
            check("navigation.patience", t, t >= 0.0, ">= 0 s")?;
        }
        check("navigation.progress", self.progress, self.progress > 0.0, "> 0 m")?;
        check("navigation.release", self.release, self.release >= 0.0, ">= 0 m")?;
        let g = self.follower_obstacle_gain;
        check("navigation.follower_obstacle_gain", g, g >= 0.0, ">= 0")
    }
}

/// The travel-time field `T` of the [module](self) documentation, over a grid that covers the
/// goal, the robots and the points.
#[derive(Debug, Clone, Default)]
pub struct NavigationField {
    /// Lower-left corner of the grid, m.
    origin: Vector,
    /// Cell side, m.
    cell: Real,
    /// Cells along x and y.
    nx: usize,
    ny: usize,
    /// Marked cells (1) and free cells (0), row-major (x fastest).
    marked: Vec<u8>,
    /// Travel time to the goal, m (path length with the marked cells' cost).
    time: Vec<Real>,
    /// Whether any cell is marked: without marks the field is not needed.
    any_marked: bool,
    /// Frozen flags of the fast marching method.
    frozen: Vec<u8>,
    /// The narrow band, keyed by (time bits, cell index): positive floats order as their bits.
    heap: BinaryHeap<Reverse<u64>>,
}

impl NavigationField {
    /// An empty field (no marks: every robot keeps the straight pull).
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether the last build marked any cell.
    pub fn is_active(&self) -> bool {
        self.any_marked
    }

    /// Cells along x and y of the last build.
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Forget every mark.
    pub fn clear(&mut self) {
        self.any_marked = false;
        self.nx = 0;
        self.ny = 0;
    }

    /// Rebuild for `goal`, the points and the box of `extent` (any positions to cover, such as
    /// the robots').
    pub fn build(&mut self, p: &NavigationParams, goal: Vector, points: &[Vector], extent: &[Vector]) {
        if points.is_empty() {
            self.clear();
            return;
        }
        let (mut lo, mut hi) = (goal, goal);
        for v in points.iter().chain(extent) {
            lo = Vector::new(lo.x.min(v.x), lo.y.min(v.y));
            hi = Vector::new(hi.x.max(v.x), hi.y.max(v.y));
        }
        let m = Vector::new(p.margin, p.margin);
        let (lo, hi) = (lo - m, hi + m);
        let size = hi - lo;
        // Coarsen the cell until the box fits the cell budget.
        let mut cell = p.cell;
        let cells = |c: Real| ((size.x / c) as usize + 1, (size.y / c) as usize + 1);
        while {
            let (a, b) = cells(cell);
            a.saturating_mul(b) > p.max_cells as usize
        } {
            cell *= 1.5;
        }
        let (nx, ny) = cells(cell);
        self.origin = lo;
        self.cell = cell;
        self.nx = nx;
        self.ny = ny;
        let n = nx * ny;
        self.marked.clear();
        self.marked.resize(n, 0);
        self.any_marked = false;
        // Mark every cell whose centre lies within the clearance of a point (at least the
        // point's own cell).
        let reach = (p.clearance / cell) as isize + 1;
        let r2 = p.clearance * p.clearance;
        for c in points {
            let Some((ci, cj)) = self.cell_of(*c) else { continue };
            self.marked[cj * nx + ci] = 1;
            for dj in -reach..=reach {
                for di in -reach..=reach {
                    let (i, j) = (ci as isize + di, cj as isize + dj);
                    if i < 0 || j < 0 || i >= nx as isize || j >= ny as isize {
                        continue;
                    }
                    let (i, j) = (i as usize, j as usize);
                    if (self.centre(i, j) - c).norm_squared() <= r2 {
                        self.marked[j * nx + i] = 1;
                    }
                }
            }
        }
        self.any_marked = true;
        self.march(p.penalty, goal);
    }

    /// The fast marching method from the goal.
    fn march(&mut self, penalty: Real, goal: Vector) {
        let (nx, ny, cell) = (self.nx, self.ny, self.cell);
        let n = nx * ny;
        self.time.clear();
        self.time.resize(n, Real::INFINITY);
        self.frozen.clear();
        self.frozen.resize(n, 0);
        self.heap.clear();
        let cost = |m: u8| if m != 0 { penalty } else { 1.0 };
        // Seed the goal's cell and its eight neighbours with their exact distances.
        if let Some((gi, gj)) = self.cell_of(goal) {
            for dj in -1..=1isize {
                for di in -1..=1isize {
                    let (i, j) = (gi as isize + di, gj as isize + dj);
                    if i < 0 || j < 0 || i >= nx as isize || j >= ny as isize {
                        continue;
                    }
                    let k = j as usize * nx + i as usize;
                    let t = sqrt((self.centre(i as usize, j as usize) - goal).norm_squared())
                        * cost(self.marked[k]);
                    self.time[k] = t;
                    self.heap.push(Reverse(key(t, k)));
                }
            }
        }
        while let Some(Reverse(kk)) = self.heap.pop() {
            let k = (kk & 0xffff_ffff) as usize;
            if self.frozen[k] != 0 {
                continue;
            }
            self.frozen[k] = 1;
            let (i, j) = (k % nx, k / nx);
            let neighbours = [
                (i > 0).then(|| k - 1),
                (i + 1 < nx).then(|| k + 1),
                (j > 0).then(|| k - nx),
                (j + 1 < ny).then(|| k + nx),
            ];
            for nb in neighbours.into_iter().flatten() {
                if self.frozen[nb] != 0 {
                    continue;
                }
                let t = self.update(nb, cost(self.marked[nb]) * cell);
                if t < self.time[nb] {
                    self.time[nb] = t;
                    self.heap.push(Reverse(key(t, nb)));
                }
            }
        }
    }

    /// The first-order upwind update of cell `k` with local cost `f` (m per cell).
    fn update(&self, k: usize, f: Real) -> Real {
        let (nx, ny) = (self.nx, self.ny);
        let (i, j) = (k % nx, k / nx);
        let known = |m: usize| if self.frozen[m] != 0 { self.time[m] } else { Real::INFINITY };
        let a = match (i > 0, i + 1 < nx) {
            (true, true) => known(k - 1).min(known(k + 1)),
            (true, false) => known(k - 1),
            (false, true) => known(k + 1),
            (false, false) => Real::INFINITY,
        };
        let b = match (j > 0, j + 1 < ny) {
            (true, true) => known(k - nx).min(known(k + nx)),
            (true, false) => known(k - nx),
            (false, true) => known(k + nx),
            (false, false) => Real::INFINITY,
        };
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        if hi.is_finite() && hi - lo < f {
            let d = hi - lo;
            0.5 * (lo + hi + sqrt(2.0 * f * f - d * d))
        } else {
            lo + f
        }
    }

    /// Whether the segment from `a` to `b` crosses no marked cell (true without marks).
    pub fn segment_clear(&self, a: Vector, b: Vector) -> bool {
        if !self.any_marked {
            return true;
        }
        let d = b - a;
        let len = sqrt(d.norm_squared());
        // Samples every half cell: a marked cell cannot be stepped over.
        let steps = (2.0 * len / self.cell) as usize + 1;
        (0..=steps).all(|s| {
            let x = a + d * (s as Real / steps as Real);
            self.cell_of(x).is_none_or(|(i, j)| self.marked[j * self.nx + i] == 0)
        })
    }

    /// The travel time from `q` and the unit direction to go: towards the unmarked cell
    /// within [`LOOKAHEAD_CELLS`] cells of `q` that minimises `T(c) + ‖c − q‖`. `None` outside
    /// the grid, or where no such cell has a finite time.
    ///
    /// Why a look-ahead and not `−∇T` at `q`: a robot held at a wall records points at its own
    /// position, and inside their marks the gradient points out of the nearest edge of the
    /// mark, not along the path.
    pub fn descent(&self, q: Vector) -> Option<(Real, Vector)> {
        if !self.any_marked {
            return None;
        }
        let (ci, cj) = self.cell_of(q)?;
        let r = LOOKAHEAD_CELLS as isize;
        let mut best: Option<(Real, Vector)> = None;
        for dj in -r..=r {
            for di in -r..=r {
                let (i, j) = (ci as isize + di, cj as isize + dj);
                if i < 0
                    || j < 0
                    || i >= self.nx as isize
                    || j >= self.ny as isize
                    || di * di + dj * dj > r * r
                {
                    continue;
                }
                let k = j as usize * self.nx + i as usize;
                if self.marked[k] != 0 || !self.time[k].is_finite() {
                    continue;
                }
                let d = self.centre(i as usize, j as usize) - q;
                let v = self.time[k] + sqrt(d.norm_squared());
                if best.is_none_or(|(b, _)| v < b) {
                    best = Some((v, d));
                }
            }
        }
        let (value, d) = best?;
        let n = sqrt(d.norm_squared());
        (n > 1e-9).then(|| (value, d / n))
    }

    /// The cell holding `x`, if inside the grid.
    fn cell_of(&self, x: Vector) -> Option<(usize, usize)> {
        let u = (x - self.origin) / self.cell;
        if !(u.x >= 0.0 && u.y >= 0.0) {
            return None;
        }
        let (i, j) = (u.x as usize, u.y as usize);
        (i < self.nx && j < self.ny).then_some((i, j))
    }

    /// The centre of cell (i, j), m.
    fn centre(&self, i: usize, j: usize) -> Vector {
        self.origin + Vector::new((i as Real + 0.5) * self.cell, (j as Real + 0.5) * self.cell)
    }
}

/// Radius of the look-ahead of [`NavigationField::descent`], cells (0.06 m at the default cell):
/// beyond the marks a robot at a wall records at its own position.
pub const LOOKAHEAD_CELLS: usize = 3;

/// Heap key of a travel time (non-negative, so its bits order as the value) and a cell index.
fn key(t: Real, k: usize) -> u64 {
    ((t.to_bits() as u64) << 32) | k as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_field_is_euclidean_and_points_at_goal() {
        let p = NavigationParams::default();
        let mut f = NavigationField::new();
        let goal = Vector::new(1.0, 0.5);
        // One far point only activates the field.
        f.build(&p, goal, &[Vector::new(0.0, 1.2)], &[Vector::new(0.0, 0.0)]);
        let (t, d) = f.descent(Vector::new(0.4, 0.5)).expect("inside");
        assert!((t - 0.6).abs() < 0.03, "T = {t}");
        // The look-ahead picks a cell centre within 3 cells: the direction is within ~10°.
        assert!(d.x > 0.98, "direction {d:?}");
    }

    #[test]
    fn wall_of_points_is_routed_round() {
        let p = NavigationParams::default();
        let mut f = NavigationField::new();
        let goal = Vector::new(1.0, 0.5);
        // A wall x = 0.6 from y = 0.2 to 0.9, closer to the goal's row at its lower end.
        let wall: Vec<Vector> = (0..36).map(|k| Vector::new(0.6, 0.2 + 0.02 * k as Real)).collect();
        f.build(&p, goal, &wall, &[Vector::new(0.2, 0.5)]);
        let q = Vector::new(0.5, 0.5);
        assert!(!f.segment_clear(q, goal));
        let (t, d) = f.descent(q).expect("inside");
        // Round the lower end (0.6, 0.2): about 0.32 + 0.5 m, and the descent turns downwards.
        assert!(t > 0.75 && t < 0.95, "T = {t}");
        assert!(d.y < -0.5, "direction {d:?}");
        assert!(f.segment_clear(Vector::new(0.8, 0.5), goal));
    }
}
