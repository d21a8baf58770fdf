//! The pair passes of the SPH step: density (eq. 2, and the neighbour list), pressure and
//! stress (eq. 4–5), and the forces f_sph and f_rep (eq. 3, 6), fused over cell rows.
//!
//! A slot's forward half shell lies in its own cell row and the next, so each pass of row r
//! needs only rows r and r + 1 of the pass before it. The passes therefore run in *waves*:
//! wave w lists the pairs of row w and sums their densities, then runs the stress pass of row
//! w − 1, then the force pass of row w − 2. The neighbour list of a row lives for three waves,
//! in a ring of three row lists, so the list never holds more than three rows (the whole
//! list would cost about 12 bytes a pair, 120 bytes a robot at 20 neighbours).
//!
//! Every robot's sums see the same terms in the same order as three whole passes over the
//! slots would (its start value, the terms of its lower-slot neighbours in slot order, then
//! its own forward sum), so the result is the same to the bit.
//!
//! The slots are cut into [`Band`]s of whole rows: one for the serial step, several for the
//! parallel one. A band recomputes the rows around its own that its sums depend on (three
//! before, two after: the halo), so bands run independently and still give the same bits.

use alloc::vec::Vec;

use crate::grid::CellGrid;
#[cfg(feature = "parallel")]
use crate::isa::Job;
use crate::isa::{COMPACT_SLACK, Candidates, Level};
use crate::kernel::{Kernel, fast_exp_neg};
use crate::math::{Real, Vector};

use super::controller::SphController;
use super::params::SphParams;
use super::route::Steer;
use super::scratch::{MASS_OVER_DENSITY, POS_X, POS_Y, STRESS_XX, STRESS_XY, STRESS_YY, Slot, VEL_X, VEL_Y};

/// Rows before a band's own that it recomputes: its first row's forces need the stress of
/// the row before, which needs that row's velocity gradient from the row before it, which
/// needs the density of the row before that.
const HALO_BEFORE: usize = 3;
/// Rows after a band's own whose pairs it lists: its last row's forces need the stress of the
/// next row, which needs the density of the row after that (and the positions of one row
/// more, which its pairs reach).
const HALO_AFTER: usize = 2;

impl SphController {
    /// The Tait equation of state (eq. 5) for every slot, `rho` → `out`.
    #[inline(always)]
    pub(super) fn pressures(p: &SphParams, rho: &[Real], out: &mut [Real]) {
        let eos = |pow: Real| {
            let pr = p.stiffness * p.rest_density * (pow - 1.0);
            if p.options.clamp_negative_pressure && pr < 0.0 { 0.0 } else { pr }
        };
        // Two loops, not a branch per robot: the optimiser treats `powf` as pure and would
        // otherwise evaluate it for every robot even with γ = 7.
        if p.gamma == 7.0 {
            for (o, &rho) in out.iter_mut().zip(rho) {
                let ratio = rho / p.rest_density;
                let r2 = ratio * ratio;
                *o = eos(r2 * r2 * r2 * ratio);
            }
        } else {
            for (o, &rho) in out.iter_mut().zip(rho) {
                *o = eos(nalgebra::ComplexField::powf(rho / p.rest_density, p.gamma));
            }
        }
    }
}

/// With `no_cohesion_when_routed` on ([`super::RouteParams`]): whether a robot the field
/// steers with `route` is routed (its straight way to the goal is blocked), so that it gets no
/// negative pressure.
#[inline(always)]
fn no_cohesion(rp: &super::RouteParams, route: Option<Steer>) -> bool {
    route.is_some_and(|st| st.travel > rp.cohesion_detour * st.straight)
}

/// The slots of the pair passes in rows: the grid's cell rows, or one row of every slot (the
/// all-pairs search).
#[derive(Debug, Clone, Copy)]
pub(super) enum Rows<'a> {
    /// The cell rows of the robots' grid.
    Grid(&'a CellGrid),
    /// One row of this many slots, each slot's candidates every later slot.
    All(usize),
}

impl Rows<'_> {
    /// Number of rows.
    #[inline(always)]
    pub(super) fn count(&self) -> usize {
        match self {
            Rows::Grid(g) => g.rows(),
            Rows::All(_) => 1,
        }
    }

    /// The first slot of row `y`; `start(count())` is the slot count.
    #[inline(always)]
    pub(super) fn start(&self, y: usize) -> usize {
        match self {
            Rows::Grid(g) => g.row_start(y) as usize,
            Rows::All(n) => {
                if y == 0 {
                    0
                } else {
                    *n
                }
            }
        }
    }

    /// The candidate ranges of slot `a`'s forward half shell (slots after `a` only).
    #[inline(always)]
    fn ranges(&self, a: usize) -> [(u32, u32); 2] {
        match self {
            Rows::Grid(g) => g.half_shell_ranges(a as u32),
            Rows::All(n) => [(a as u32 + 1, *n as u32), (0, 0)],
        }
    }
}

/// What every band of a step reads.
pub(super) struct PassInput<'a> {
    /// The rows of the slots.
    pub(super) rows: Rows<'a>,
    /// The robot of each slot.
    pub(super) order: &'a [u32],
    /// Each robot's effective centre, m (robot order).
    pub(super) centres: &'a [Vector],
    /// Each robot's velocity state, m/s (robot order).
    pub(super) velocity: &'a [Vector],
    /// What the routing field says to each robot (robot order; empty without it).
    pub(super) routes: &'a [Option<Steer>],
    /// x of each slot's effective centre, m.
    pub(super) px: &'a [Real],
    /// y of each slot's effective centre, m.
    pub(super) py: &'a [Real],
    /// The parameters.
    pub(super) params: &'a SphParams,
    /// The interaction kernel.
    pub(super) kernel: Kernel,
}

/// The neighbour list of one cell row.
#[derive(Debug, Clone, Default)]
struct RowPairs {
    /// The pairs of the row's k-th slot are `start[k]..start[k + 1]`.
    start: Vec<u32>,
    /// The neighbour of each pair, as an index into the band's arrays (a high-water-mark
    /// buffer: its length is the most any row needed).
    nbr: Vec<u32>,
    /// W of each pair, m⁻² (r², m², until the row's kernel loop evaluates it in place).
    kernel: Vec<Real>,
    /// The repulsion factor W / max(r², r_min²) of each pair (eq. 6), m⁻⁴.
    rep: Vec<Real>,
}

/// One band of whole cell rows and the arrays of its pair passes, indexed from its first
/// halo slot.
#[derive(Debug, Clone, Default)]
pub(super) struct Band {
    /// The band's own rows are `y0..y1`.
    y0: usize,
    /// See `y0`.
    y1: usize,
    /// The band's own slots are `lo..hi`: the results of these are the step's.
    pub(super) lo: usize,
    /// See `lo`.
    pub(super) hi: usize,
    /// The slot of the arrays' index 0 (the first slot of the halo before).
    base: usize,
    /// The neighbour record of each slot (position, velocity, m/ρ, σ/ρ²).
    slots: Vec<Slot>,
    /// Density ρ of each slot (eq. 2), m⁻² (mass unit m).
    density: Vec<Real>,
    /// Pressure p of each slot (eq. 5), m²/s² × m⁻².
    pressure: Vec<Real>,
    /// Per slot: the velocity-gradient accumulators L_xx, L_xy, L_yx, L_yy (s⁻¹) until its
    /// stress is computed, then the force accumulators f_sph (x, y) in m/s² and f_rep (x, y)
    /// before the gain K_rep, m⁻³. A row's stress is computed in the wave after the last
    /// term is added to its gradient and before the first is added to its force.
    acc: Vec<[Real; 4]>,
    /// The neighbour lists of the last three rows (row r in `ring[r % 3]`).
    ring: [RowPairs; 3],
}

impl Band {
    /// The results of own slot `a`: density, pressure, and f_sph (x, y), f_rep (x, y) before
    /// K_rep.
    #[inline(always)]
    pub(super) fn result(&self, a: usize) -> (Real, Real, [Real; 4]) {
        let k = a - self.base;
        (self.density[k], self.pressure[k], self.acc[k])
    }

    /// Run the three passes over the band's rows. Forces are summed for rows `y0 − 1 .. y1`
    /// (row y0's include the terms of row y0 − 1's pairs), so stresses are needed for rows
    /// `y0 − 1 ..= y1`, velocity gradients from the pairs of rows `y0 − 2 ..= y1`, and
    /// densities from those of rows `y0 − 3 ..= y1 + 1` (all within the field's rows).
    #[inline(always)]
    fn run<L: Level>(&mut self, inp: &PassInput<'_>, level: L) {
        let p = inp.params;
        let rows = inp.rows.count();
        let (y0, y1) = (self.y0, self.y1);
        let first_density = y0.saturating_sub(HALO_BEFORE);
        let (end_density, end_stress) = ((y1 + HALO_AFTER).min(rows), (y1 + 1).min(rows));
        let (first_gradient, first_force) = (y0.saturating_sub(2), y0.saturating_sub(1));
        self.base = inp.rows.start(first_density);
        let end = inp.rows.start((y1 + HALO_AFTER + 1).min(rows));
        let (q, vel) = (inp.centres, inp.velocity);
        let len = end - self.base;
        reserve_for(&mut self.slots, len);
        reserve_for(&mut self.density, len);
        reserve_for(&mut self.pressure, len);
        reserve_for(&mut self.acc, len);
        self.slots.clear();
        self.slots.extend(inp.order[self.base..end].iter().map(|&i| {
            let (q, v) = (q[i as usize], vel[i as usize]);
            let mut r = [0.0; 8];
            (r[POS_X], r[POS_Y], r[VEL_X], r[VEL_Y]) = (q.x, q.y, v.x, v.y);
            r
        }));
        self.density.clear();
        self.density.resize(len, p.mass * inp.kernel.w0());
        // Every entry the step reads is written by the stress pass of its row.
        self.pressure.resize(len, 0.0);
        self.acc.clear();
        self.acc.resize(len, [0.0; 4]);
        let half_rho_r = p.repulsion_density.map(|rho_r| 0.5 * rho_r / p.mass);
        for w in first_density..y1 + 2 {
            if w < end_density {
                self.list_row(inp, w, level);
                self.density_row(inp, w);
            }
            if let Some(r) = w.checked_sub(1).filter(|&r| r >= first_gradient && r < end_stress) {
                self.gradient_row(inp, r);
                if r >= first_force {
                    self.stress_row(inp, r);
                }
            }
            if let Some(r) = w.checked_sub(2).filter(|&r| r >= first_force && r < y1) {
                match half_rho_r {
                    None => self.force_row::<false>(inp, r, 0.0),
                    Some(h) => self.force_row::<true>(inp, r, h),
                }
            }
        }
    }

    /// The slots of row `r` as band indices.
    #[inline(always)]
    fn local(&self, inp: &PassInput<'_>, r: usize) -> (usize, usize) {
        (inp.rows.start(r) - self.base, inp.rows.start(r + 1) - self.base)
    }

    /// The neighbour list of row `r`: each unordered pair of neighbours is found once (the
    /// forward half shell), filtered on the squared distance, and its kernel and repulsion
    /// factor evaluated in one contiguous (vectorising) loop.
    #[inline(always)]
    fn list_row<L: Level>(&mut self, inp: &PassInput<'_>, r: usize, level: L) {
        let k = inp.kernel;
        let (lo, hi) = (inp.rows.start(r), inp.rows.start(r + 1));
        let rp = &mut self.ring[r % 3];
        // Every entry is written below: resizing (not clearing) sets no memory in steady state.
        rp.start.resize(hi - lo + 1, 0);
        let mut used = 0usize;
        for a in lo..hi {
            rp.start[a - lo] = used as u32;
            let c = Candidates { a: [inp.px[a], inp.py[a]], px: inp.px, py: inp.py, cutoff2: k.cutoff2 };
            used += compact_row(level, &c, inp.rows.ranges(a), &mut rp.nbr, &mut rp.kernel, used);
        }
        rp.start[hi - lo] = used as u32;
        let (alpha, c) = (k.alpha, -k.inv_h2);
        let rmin2 = inp.params.r_min_rep * inp.params.r_min_rep;
        if rp.rep.len() < used {
            rp.rep.resize(rp.nbr.len().max(used), 0.0);
        }
        for (w, q) in rp.kernel[..used].iter_mut().zip(&mut rp.rep[..used]) {
            let r2 = *w;
            *w = alpha * fast_exp_neg(r2 * c);
            *q = *w / if r2 > rmin2 { r2 } else { rmin2 };
        }
        let base = self.base as u32;
        rp.nbr[..used].iter_mut().for_each(|j| *j -= base);
    }

    /// Pass 1 for row `r`: the density terms of its pairs, then m/ρ of its slots (every
    /// term of theirs is in: the row before and this one are done).
    #[inline(always)]
    fn density_row(&mut self, inp: &PassInput<'_>, r: usize) {
        let m = inp.params.mass;
        let (lo, hi) = self.local(inp, r);
        let (rp, rho) = (&self.ring[r % 3], &mut self.density[..]);
        for a in lo..hi {
            let (b, e) = (rp.start[a - lo] as usize, rp.start[a - lo + 1] as usize);
            let mut acc = 0.0;
            for (&j, &w) in rp.nbr[b..e].iter().zip(&rp.kernel[b..e]) {
                acc += w;
                rho[j as usize] += m * w;
            }
            rho[a] += m * acc;
        }
        for (s, &rho) in self.slots[lo..hi].iter_mut().zip(&self.density[lo..hi]) {
            s[MASS_OVER_DENSITY] = m / rho;
        }
    }

    /// Pass 2 for row `r`: the velocity-gradient terms of its pairs.
    #[inline(always)]
    fn gradient_row(&mut self, inp: &PassInput<'_>, r: usize) {
        let c_grad = -2.0 * inp.kernel.inv_h2;
        let (lo, hi) = self.local(inp, r);
        let rp = &self.ring[r % 3];
        let (rec, l) = (&self.slots[..], &mut self.acc[..]);
        for a in lo..hi {
            let (b, e) = (rp.start[a - lo] as usize, rp.start[a - lo + 1] as usize);
            let ra = &rec[a];
            let (xa, ya, vxa, vya, cj) = (ra[POS_X], ra[POS_Y], ra[VEL_X], ra[VEL_Y], ra[MASS_OVER_DENSITY]);
            let mut acc = [0.0; 4];
            for (&j, &w) in rp.nbr[b..e].iter().zip(&rp.kernel[b..e]) {
                let j = j as usize;
                let rj = &rec[j];
                // ∇_a W_aj = c_grad w (q_a − q_j);  ∇_j W_ja = −∇_a W_aj.
                let c = c_grad * w;
                let (gx, gy) = (c * (xa - rj[POS_X]), c * (ya - rj[POS_Y]));
                let (dvx, dvy) = (rj[VEL_X] - vxa, rj[VEL_Y] - vya);
                // L_a += (m/ρ_j) (v_j − v_a) ⊗ ∇_a W;  L_j += (m/ρ_a) (v_a − v_j) ⊗ ∇_j W
                //                                           = (m/ρ_a) (v_j − v_a) ⊗ ∇_a W.
                let ca = rj[MASS_OVER_DENSITY];
                let t = [dvx * gx, dvx * gy, dvy * gx, dvy * gy];
                let lj = &mut l[j];
                for k in 0..4 {
                    acc[k] += ca * t[k];
                    lj[k] += cj * t[k];
                }
            }
            for k in 0..4 {
                l[a][k] += acc[k];
            }
        }
    }

    /// Row `r`'s pressures and σ/ρ² (its gradients are complete), then its accumulators
    /// cleared for the forces.
    #[inline(always)]
    fn stress_row(&mut self, inp: &PassInput<'_>, r: usize) {
        let p = inp.params;
        let (mu, f) = (p.viscosity, p.options.stress.factor());
        let (lo, hi) = self.local(inp, r);
        SphController::pressures(p, &self.density[lo..hi], &mut self.pressure[lo..hi]);
        // The rule's parameters once a row, and the per-slot test only where robots are routed.
        if let Some(rp) = p.route.filter(|r| r.no_cohesion_when_routed && !inp.routes.is_empty()) {
            for a in lo..hi {
                let i = inp.order[self.base + a] as usize;
                if no_cohesion(&rp, inp.routes.get(i).copied().flatten()) {
                    self.pressure[a] = self.pressure[a].max(0.0);
                }
            }
        }
        for a in lo..hi {
            let [lxx, lxy, lyx, lyy] = self.acc[a];
            let div = lxx + lyy;
            let pr = self.pressure[a];
            let sxx = -pr + mu * (2.0 * lxx - f * div);
            let syy = -pr + mu * (2.0 * lyy - f * div);
            let sxy = mu * (lyx + lxy);
            let inv_r2 = 1.0 / (self.density[a] * self.density[a]);
            let s = &mut self.slots[a];
            s[STRESS_XX] = sxx * inv_r2;
            s[STRESS_XY] = sxy * inv_r2;
            s[STRESS_YY] = syy * inv_r2;
            self.acc[a] = [0.0; 4];
        }
    }

    /// Pass 3 for row `r`: the f_sph and f_rep terms of its pairs, added to the lower slot
    /// and subtracted from the higher, the repulsion crowd-weighted (`WEIGHTED`, by
    /// `min(1, half_rho_r (m/ρ_a + m/ρ_j))²`, `half_rho_r` = ρ_r/(2m)) or not; two monomorphs
    /// so that the paper's form runs no weighting instructions.
    #[inline(always)]
    fn force_row<const WEIGHTED: bool>(&mut self, inp: &PassInput<'_>, r: usize, half_rho_r: Real) {
        let (lo, hi) = self.local(inp, r);
        let m = inp.params.mass;
        let c_grad = -2.0 * inp.kernel.inv_h2;
        let (rp, rec, out) = (&self.ring[r % 3], &self.slots[..], &mut self.acc[..]);
        for a in lo..hi {
            let (b, e) = (rp.start[a - lo] as usize, rp.start[a - lo + 1] as usize);
            let ra = &rec[a];
            let (xa, ya, axx, axy, ayy) = (ra[POS_X], ra[POS_Y], ra[STRESS_XX], ra[STRESS_XY], ra[STRESS_YY]);
            let mra = ra[MASS_OVER_DENSITY];
            let mut acc = [0.0; 4];
            for ((&j, &w), &cr) in rp.nbr[b..e].iter().zip(&rp.kernel[b..e]).zip(&rp.rep[b..e]) {
                let j = j as usize;
                let rj = &rec[j];
                let cr = if WEIGHTED {
                    let x = (half_rho_r * (mra + rj[MASS_OVER_DENSITY])).min(1.0);
                    cr * (x * x)
                } else {
                    cr
                };
                let (dx, dy) = (xa - rj[POS_X], ya - rj[POS_Y]);
                let c = m * c_grad * w;
                let (gx, gy) = (c * dx, c * dy);
                let (txx, txy, tyy) = (axx + rj[STRESS_XX], axy + rj[STRESS_XY], ayy + rj[STRESS_YY]);
                let t = [txx * gx + txy * gy, txy * gx + tyy * gy, cr * dx, cr * dy];
                let oj = &mut out[j];
                for k in 0..4 {
                    acc[k] += t[k];
                    oj[k] -= t[k];
                }
            }
            for k in 0..4 {
                out[a][k] += acc[k];
            }
        }
    }
}

/// The bands of a step and where each slot's results are.
#[derive(Debug, Clone, Default)]
pub(super) struct Bands {
    /// The bands in slot order (only the first `used` are this step's).
    bands: Vec<Band>,
    /// Number of bands this step.
    used: usize,
}

impl Bands {
    /// Cut the rows of `rows` into bands of about `target` slots of whole rows (none without rows).
    pub(super) fn plan(&mut self, rows: Rows<'_>, target: usize) {
        let n = rows.count();
        let mut k = 0;
        if n == 0 {
            self.used = 0;
            return;
        }
        let mut y = 0;
        loop {
            let lo = rows.start(y);
            let mut y1 = (y + 1).min(n);
            while y1 < n && rows.start(y1) - lo < target {
                y1 += 1;
            }
            if k == self.bands.len() {
                self.bands.push(Band::default());
            }
            let b = &mut self.bands[k];
            (b.y0, b.y1, b.lo, b.hi) = (y, y1, lo, rows.start(y1));
            k += 1;
            y = y1;
            if y >= n {
                break;
            }
        }
        self.used = k;
    }

    /// This step's bands.
    pub(super) fn bands_mut(&mut self) -> &mut [Band] {
        &mut self.bands[..self.used]
    }

    /// The own slot ranges `lo..hi` of this step's bands, in slot order.
    #[cfg(feature = "parallel")]
    pub(super) fn bounds(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.bands[..self.used].iter().map(|b| (b.lo, b.hi))
    }

    /// The results of slot `a` ([`Band::result`]).
    #[inline(always)]
    pub(super) fn result(&self, a: usize) -> (Real, Real, [Real; 4]) {
        // The bands cut the slots into consecutive ranges: the first that ends after `a`.
        let bands = &self.bands[..self.used];
        bands[bands.partition_point(|b| b.hi <= a)].result(a)
    }
}

/// One band's passes as an [`isa::Job`](crate::isa::Job) (the compaction and the kernel loop
/// run on the step's instruction-set level).
#[cfg(feature = "parallel")]
pub(super) struct BandJob<'a, 'i> {
    /// What every band reads.
    pub(super) inp: &'a PassInput<'i>,
    /// The band.
    pub(super) band: &'a mut Band,
}

#[cfg(feature = "parallel")]
impl Job for BandJob<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Level>(self, level: L) {
        self.band.run(self.inp, level);
    }
}

impl SphController {
    /// What every band of this step reads, for `count` sorted slots.
    pub(super) fn pass_input(&self, count: usize) -> PassInput<'_> {
        let (rows, order) = match self.params.search {
            super::options::NeighborSearch::Grid => (Rows::Grid(&self.grid), self.grid.order()),
            super::options::NeighborSearch::AllPairs => (Rows::All(count), &self.scratch.active[..]),
        };
        PassInput {
            rows,
            order,
            centres: &self.centres,
            velocity: &self.velocity,
            // Per-robot fields leave every robot its cohesion (`RouteParams::per_robot`).
            routes: if self.routed_per_robot { &[] } else { &self.routes },
            px: &self.scratch.pos_x,
            py: &self.scratch.pos_y,
            params: &self.params,
            kernel: self.kernel,
        }
    }

    /// The three pair passes over the `count` sorted slots in one band (the serial step).
    #[inline(always)]
    pub(super) fn pair_passes<L: Level>(&mut self, count: usize, level: L) {
        // Taken out for the step (no allocation), so that the bands' input can borrow the rest.
        let mut bands = core::mem::take(&mut self.scratch.bands);
        let inp = self.pass_input(count);
        bands.plan(inp.rows, usize::MAX);
        for band in bands.bands_mut() {
            band.run(&inp, level);
        }
        self.scratch.bands = bands;
    }
}

/// Make room for `len` entries in `v` with a sixteenth to spare: a band's rows change a little
/// from step to step, and `Vec`'s own growth would double the array.
fn reserve_for<T>(v: &mut Vec<T>, len: usize) {
    if v.capacity() < len {
        v.clear();
        v.reserve_exact(len + len / 16);
    }
}

/// Append the neighbours within the cut-off of one slot's candidate `ranges` to `nbr` and
/// `kernel` (r² for now) at `used`; returns how many were kept. Both buffers grow to hold the
/// candidates plus the [`COMPACT_SLACK`] a vector compaction writes beyond what it keeps, by
/// at least an eighth (so a list that grows row by row is copied a bounded number of times).
#[inline(always)]
fn compact_row<L: Level>(
    level: L,
    c: &Candidates<'_>,
    ranges: [(u32, u32); 2],
    nbr: &mut Vec<u32>,
    kernel: &mut Vec<Real>,
    used: usize,
) -> usize {
    let total: usize = ranges.iter().map(|&(lo, hi)| hi.saturating_sub(lo) as usize).sum();
    let room = total + COMPACT_SLACK;
    if nbr.len() < used + room {
        let want = (used + room).max(nbr.len() + nbr.len() / 8);
        nbr.resize(want, 0);
        kernel.resize(want, 0.0);
    }
    // Local slices of exactly that: no reloads, one bounds check.
    let (oj, ow) = (&mut nbr[used..used + room], &mut kernel[used..used + room]);
    let mut kept = 0usize;
    for (lo, hi) in ranges {
        let (lo, hi) = (lo as usize, hi as usize);
        if lo >= hi {
            continue;
        }
        kept += level.compact(c, lo, hi, &mut oj[kept..], &mut ow[kept..]);
    }
    kept
}
