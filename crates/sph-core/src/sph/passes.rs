//! The pair passes of the SPH step over the neighbour list, in slot order: density
//! (eq. 2, and the pair list), pressure and stress (eq. 4–5), and the forces f_sph and f_rep
//! (eq. 3, 6).

use alloc::vec::Vec;

use crate::isa::{COMPACT_SLACK, Candidates, Level};
use crate::kernel::fast_exp_neg;
use crate::math::{Real, Vector};

use super::controller::SphController;
use super::options::NeighborSearch;
use super::params::SphParams;
use super::scratch::{MASS_OVER_DENSITY, POS_X, POS_Y, STRESS_XX, STRESS_XY, STRESS_YY, VEL_X, VEL_Y};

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

    /// With routing and `no_cohesion_when_routed` ([`super::RouteParams`]): a robot the field
    /// routes (its straight way to the goal is blocked) gets no negative pressure.
    #[inline(always)]
    pub(super) fn clamp_routed_pressure(
        p: &SphParams,
        routes: &[Option<super::route::Steer>],
        slot_of: &[u32],
        pressure: &mut [Real],
    ) {
        let Some(rp) = p.route.filter(|r| r.no_cohesion_when_routed) else { return };
        for (i, r) in routes.iter().enumerate() {
            if r.is_some_and(|st| st.travel > rp.cohesion_detour * st.straight)
                && let Some(pr) = slot_of.get(i).and_then(|&a| pressure.get_mut(a as usize))
            {
                *pr = pr.max(0.0);
            }
        }
    }

    /// Pass 1: the pair list and the density, in slot order. Each unordered pair of
    /// neighbours is found once (a forward half shell of cells), filtered on the squared
    /// distance, and its kernel evaluated once in one contiguous (vectorising) loop.
    #[inline(always)]
    pub(super) fn pass_density<L: Level>(&mut self, count: usize, level: L) {
        let s = &mut self.scratch;
        let k = self.kernel;
        let m = self.params.mass;
        let mut used = 0usize;
        // Every entry is written below: resizing (not clearing) sets no memory in steady state.
        s.pair_start.resize(count + 1, 0);
        for a in 0..count {
            s.pair_start[a] = used as u32;
            let pa = Vector::new(s.pos_x[a], s.pos_y[a]);
            let ranges = match self.params.search {
                NeighborSearch::Grid => self.grid.half_shell_ranges(a as u32),
                NeighborSearch::AllPairs => [(a as u32 + 1, count as u32), (0, 0)],
            };
            let c = Candidates { a: [pa.x, pa.y], px: &s.pos_x, py: &s.pos_y, cutoff2: k.cutoff2 };
            used += compact_row(level, &c, ranges, &mut s.pair_neighbour, &mut s.pair_kernel, used);
        }
        s.pair_start[count] = used as u32;
        // W from r², in place, and the repulsion factor W/max(r², r_min²), once per pair
        // (vectorises).
        let (alpha, c) = (k.alpha, -k.inv_h2);
        let rmin2 = self.params.r_min_rep * self.params.r_min_rep;
        if s.pair_repulsion.len() < used {
            s.pair_repulsion.resize(s.pair_neighbour.len().max(used), 0.0);
        }
        for (w, q) in s.pair_kernel[..used].iter_mut().zip(&mut s.pair_repulsion[..used]) {
            let r2 = *w;
            *w = alpha * fast_exp_neg(r2 * c);
            *q = *w / if r2 > rmin2 { r2 } else { rmin2 };
        }
        s.density.clear();
        s.density.resize(count, m * k.w0());
        let rho = &mut s.density[..count];
        for a in 0..count {
            let (b, e) = (s.pair_start[a] as usize, s.pair_start[a + 1] as usize);
            let mut acc = 0.0;
            for (&j, &w) in s.pair_neighbour[b..e].iter().zip(&s.pair_kernel[b..e]) {
                acc += w;
                rho[j as usize] += m * w;
            }
            rho[a] += m * acc;
        }
        for (r, &rho) in s.slots[..count].iter_mut().zip(rho.iter()) {
            r[MASS_OVER_DENSITY] = m / rho;
        }
    }

    /// Pass 2: pressure, velocity gradient and σ/ρ², in slot order.
    #[inline(always)]
    pub(super) fn pass_stress(&mut self, count: usize) {
        let mu = self.params.viscosity;
        let f = self.params.options.stress.factor();
        let c_grad = -2.0 * self.kernel.inv_h2;
        let s = &mut self.scratch;
        // Every entry is written below: resizing (not clearing) sets no memory in steady state.
        s.pressure.resize(count, 0.0);
        Self::pressures(&self.params, &s.density[..count], &mut s.pressure[..count]);
        Self::clamp_routed_pressure(&self.params, &self.routes, &s.slot_of, &mut s.pressure);
        s.vel_grad.clear();
        s.vel_grad.resize(count, [0.0; 4]);
        let l = &mut s.vel_grad[..count];
        let rec = &s.slots[..count];
        for a in 0..count {
            let (b, e) = (s.pair_start[a] as usize, s.pair_start[a + 1] as usize);
            let ra = &rec[a];
            let (xa, ya, vxa, vya, cj) = (ra[POS_X], ra[POS_Y], ra[VEL_X], ra[VEL_Y], ra[MASS_OVER_DENSITY]);
            let mut acc = [0.0; 4];
            for (&j, &w) in s.pair_neighbour[b..e].iter().zip(&s.pair_kernel[b..e]) {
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
        for a in 0..count {
            let [lxx, lxy, lyx, lyy] = s.vel_grad[a];
            let div = lxx + lyy;
            let p = s.pressure[a];
            let sxx = -p + mu * (2.0 * lxx - f * div);
            let syy = -p + mu * (2.0 * lyy - f * div);
            let sxy = mu * (lyx + lxy);
            let inv_r2 = 1.0 / (s.density[a] * s.density[a]);
            let r = &mut s.slots[a];
            r[STRESS_XX] = sxx * inv_r2;
            r[STRESS_XY] = sxy * inv_r2;
            r[STRESS_YY] = syy * inv_r2;
        }
    }

    /// Pass 3: f_sph and f_rep, in slot order; each pair's terms are applied to both robots
    /// with opposite signs.
    #[inline(always)]
    pub(super) fn pass_force(&mut self, count: usize) {
        match self.params.repulsion_density {
            None => self.pass_force_with::<false>(count, 0.0),
            Some(rho_r) => self.pass_force_with::<true>(count, 0.5 * rho_r / self.params.mass),
        }
    }

    /// [`Self::pass_force`] with the repulsion crowd-weighted (`WEIGHTED`: by
    /// `min(1, half_rho_r (m/ρ_a + m/ρ_j))²`, `half_rho_r` = ρ_r/(2m)) or not; two monomorphs
    /// so that the paper's form runs the same instructions as before the option existed.
    #[inline(always)]
    fn pass_force_with<const WEIGHTED: bool>(&mut self, count: usize, half_rho_r: Real) {
        let m = self.params.mass;
        let c_grad = -2.0 * self.kernel.inv_h2;
        let s = &mut self.scratch;
        s.sph_rep_force.clear();
        s.sph_rep_force.resize(count, [0.0; 4]);
        let out = &mut s.sph_rep_force[..count];
        let rec = &s.slots[..count];
        for a in 0..count {
            let (b, e) = (s.pair_start[a] as usize, s.pair_start[a + 1] as usize);
            let ra = &rec[a];
            let (xa, ya, axx, axy, ayy) = (ra[POS_X], ra[POS_Y], ra[STRESS_XX], ra[STRESS_XY], ra[STRESS_YY]);
            let mra = ra[MASS_OVER_DENSITY];
            let mut acc = [0.0; 4];
            for ((&j, &w), &cr) in
                s.pair_neighbour[b..e].iter().zip(&s.pair_kernel[b..e]).zip(&s.pair_repulsion[b..e])
            {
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

/// Append the neighbours within the cut-off of one slot's candidate `ranges` to `nbr` and
/// `kernel` (r² for now) at `used`; returns how many were kept. Both buffers grow by doubling
/// to hold the candidates plus the [`COMPACT_SLACK`] a vector compaction writes beyond what it
/// keeps. Shared by the serial pass and the parallel step's chunks, so both keep the same
/// neighbours in the same order.
#[inline(always)]
pub(super) fn compact_row<L: Level>(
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
        let want = (used + room).max(2 * nbr.len());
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
