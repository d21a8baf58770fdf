//! The SPH step spread over the threads of the current rayon pool (feature `parallel`).
//!
//! Every value equals the serial step's to the bit, at any thread count. The per-robot stages
//! (observe, the gathers into slot order, integrate, convert) are independent per robot. The
//! pair passes of `passes.rs` add each pair's terms to both robots, so a robot's sum is: its
//! start value, then the terms of its lower-slot neighbours in slot order, then its own
//! forward sum. Here the slots are cut into chunks of whole cell rows. A slot's forward half
//! shell lies in its own cell row and the next, so a chunk's pairs reach only its own slots and
//! the first row of the next chunk. Each chunk's task first replays the terms the previous
//! chunk's last row sends into it (in slot order, from the start values), then runs its own
//! rows as the serial pass does, leaving out the terms bound for the next chunk. Every sum
//! thus sees the same terms in the same order; the replayed row costs its terms twice (one
//! row in each chunk's rows). The obstacle term (eq. 13) is summed point by point in memory
//! order for each robot in either form. The grid's counting sort stays serial.

use alloc::vec::Vec;

use rayon::prelude::*;

use crate::controller::{Command, Observation, Targets};
use crate::grid::CellGrid;
use crate::isa::{Candidates, Job, Level};
use crate::kernel::{Kernel, fast_exp_neg};
use crate::math::{Real, Vector, sqrt};

use super::controller::{ForceTerms, SphController};
use super::obstacle::{LANES, point_acts, point_factor};
use super::options::NeighborSearch;
use super::passes::compact_row;
use super::scratch::{MASS_OVER_DENSITY, POS_X, POS_Y, STRESS_XX, STRESS_XY, STRESS_YY, Slot, VEL_X, VEL_Y};
use super::step::{RobotDetect, convert_one, engage};

/// Fewest robots for which the step runs in parallel: below, spreading costs more than it
/// saves.
const MIN_ROBOTS: usize = 2048;
/// Fewest slots in a chunk of the pair passes.
const MIN_CHUNK: usize = 512;
/// Chunks per thread of the pool: several, so that uneven rows balance.
const CHUNKS_PER_THREAD: usize = 4;
/// Fewest robots in one task of the per-robot loops.
const ROBOTS_PER_TASK: usize = 4096;

/// The forward pair list of one chunk of whole cell rows (slots `lo..hi`), as the serial
/// step's `pair_start` … `pair_repulsion` for these rows.
#[derive(Debug, Clone, Default)]
pub(in crate::sph) struct PairChunk {
    /// First slot of the chunk.
    lo: usize,
    /// One past the last slot of the chunk.
    hi: usize,
    /// First slot of the chunk's last cell row: only rows from here have neighbours in the
    /// next chunk.
    tail: usize,
    /// The pairs of slot a are `start[a − lo]..start[a − lo + 1]`.
    start: Vec<u32>,
    /// The neighbour slot of each pair (high-water-mark buffer).
    nbr: Vec<u32>,
    /// W of each pair, m⁻² (r², m², until evaluated).
    kernel: Vec<Real>,
    /// W / max(r², r_min²) of each pair, m⁻⁴.
    rep: Vec<Real>,
}

impl PairChunk {
    /// The neighbours, kernels and repulsion factors of slot `a`.
    #[inline(always)]
    fn row(&self, a: usize) -> (&[u32], &[Real], &[Real]) {
        let la = a - self.lo;
        let (b, e) = (self.start[la] as usize, self.start[la + 1] as usize);
        (&self.nbr[b..e], &self.kernel[b..e], &self.rep[b..e])
    }
}

/// `whole` (one entry per slot) cut at the chunks' bounds.
fn split<'a, T>(mut rest: &'a mut [T], chunks: &[PairChunk]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(chunks.len());
    for ch in chunks {
        let (head, tail) = core::mem::take(&mut rest).split_at_mut(ch.hi - ch.lo);
        out.push(head);
        rest = tail;
    }
    out
}

/// What the pair-list build of every chunk reads.
struct BuildCtx<'a> {
    grid: &'a CellGrid,
    px: &'a [Real],
    py: &'a [Real],
    kernel: Kernel,
    rmin2: Real,
}

/// The pair list of one chunk as an [`isa::Job`](crate::isa::Job) (the compaction and the
/// kernel loop run on the step's instruction-set level).
struct BuildJob<'a> {
    ctx: &'a BuildCtx<'a>,
    ch: &'a mut PairChunk,
}

impl Job for BuildJob<'_> {
    type Output = ();
    /// As the first half of the serial `pass_density`, for the chunk's rows.
    #[inline(always)]
    fn run<L: Level>(self, level: L) {
        let (ctx, ch) = (self.ctx, self.ch);
        let k = ctx.kernel;
        let rows = ch.hi - ch.lo;
        let mut used = 0usize;
        ch.start.resize(rows + 1, 0);
        for a in ch.lo..ch.hi {
            ch.start[a - ch.lo] = used as u32;
            let ranges = ctx.grid.half_shell_ranges(a as u32);
            let c = Candidates { a: [ctx.px[a], ctx.py[a]], px: ctx.px, py: ctx.py, cutoff2: k.cutoff2 };
            used += compact_row(level, &c, ranges, &mut ch.nbr, &mut ch.kernel, used);
        }
        ch.start[rows] = used as u32;
        let (alpha, c) = (k.alpha, -k.inv_h2);
        if ch.rep.len() < used {
            ch.rep.resize(ch.nbr.len().max(used), 0.0);
        }
        for (w, q) in ch.kernel[..used].iter_mut().zip(&mut ch.rep[..used]) {
            let r2 = *w;
            *w = alpha * fast_exp_neg(r2 * c);
            *q = *w / if r2 > ctx.rmin2 { r2 } else { ctx.rmin2 };
        }
    }
}

/// The velocity-gradient terms of pair (a, j), a below j: `t` with L_a += (m/ρ_j) t and
/// L_j += (m/ρ_a) t (as `pass_stress`).
#[inline(always)]
fn stress_terms(ra: &Slot, rj: &Slot, c_grad: Real, w: Real) -> [Real; 4] {
    let c = c_grad * w;
    let (gx, gy) = (c * (ra[POS_X] - rj[POS_X]), c * (ra[POS_Y] - rj[POS_Y]));
    let (dvx, dvy) = (rj[VEL_X] - ra[VEL_X], rj[VEL_Y] - ra[VEL_Y]);
    [dvx * gx, dvx * gy, dvy * gx, dvy * gy]
}

/// The force terms of pair (a, j), a below j: added to a, subtracted from j (as
/// `pass_force_with`).
#[inline(always)]
fn force_terms<const WEIGHTED: bool>(
    ra: &Slot,
    rj: &Slot,
    w: Real,
    cr: Real,
    m_c_grad: Real,
    half_rho_r: Real,
) -> [Real; 4] {
    let cr = if WEIGHTED {
        let x = (half_rho_r * (ra[MASS_OVER_DENSITY] + rj[MASS_OVER_DENSITY])).min(1.0);
        cr * (x * x)
    } else {
        cr
    };
    let (dx, dy) = (ra[POS_X] - rj[POS_X], ra[POS_Y] - rj[POS_Y]);
    let c = m_c_grad * w;
    let (gx, gy) = (c * dx, c * dy);
    let (txx, txy, tyy) =
        (ra[STRESS_XX] + rj[STRESS_XX], ra[STRESS_XY] + rj[STRESS_XY], ra[STRESS_YY] + rj[STRESS_YY]);
    [txx * gx + txy * gy, txy * gx + tyy * gy, cr * dx, cr * dy]
}

impl SphController {
    /// Whether this step runs in parallel: grid search, enough robots, and more than one
    /// thread in the current rayon pool.
    pub(super) fn parallel_applies(&self) -> bool {
        self.params.search == NeighborSearch::Grid && self.n >= MIN_ROBOTS && rayon::current_num_threads() > 1
    }

    /// One step after the input checks, over the current pool's threads.
    pub(super) fn step_parallel(&mut self, obs: &Observation<'_>, out: &mut [Command]) {
        self.observe_par(obs);
        let count = self.sort_par(obs);
        self.plan_chunks(count);
        self.build_pairs_par();
        self.density_par(count);
        self.record_detections(obs);
        self.clear_covered(obs);
        self.refresh_points();
        self.refresh_route(obs);
        self.stress_par(count);
        self.force_par(count);
        let point_side = self.point_side();
        if point_side {
            self.obstacle_par(count);
        }
        self.integrate_par(obs, out, point_side);
    }

    /// `observe`, per robot in parallel.
    fn observe_par(&mut self, obs: &Observation<'_>) {
        let p = self.params;
        let offset = p.drive.offset;
        obs.robots
            .par_iter()
            .zip(self.heading_sin_cos.par_iter_mut())
            .zip(self.centres.par_iter_mut())
            .with_min_len(ROBOTS_PER_TASK)
            .for_each(|((r, sc), q)| {
                let (sn, cs) = crate::math::sin_cos(r.heading);
                *sc = (sn, cs);
                *q = r.position + Vector::new(cs, sn) * offset;
            });
        if p.detector.enabled {
            let dist = |d: &mut Real, q: &Vector, g: Vector| *d = sqrt((g - q).norm_squared());
            let (d, q) = (self.goal_distance.par_iter_mut(), self.centres.par_iter());
            match obs.targets {
                Targets::Single(g) => d.zip(q).with_min_len(ROBOTS_PER_TASK).for_each(|(d, q)| dist(d, q, g)),
                Targets::PerRobot(gs) => d
                    .zip(q)
                    .zip(gs.par_iter())
                    .with_min_len(ROBOTS_PER_TASK)
                    .for_each(|((d, q), &g)| dist(d, q, g)),
            }
        }
        let free = self.free_radius(&obs.targets);
        let (centres, d_goal, terms) = (&self.centres, &self.goal_distance, &self.terms);
        self.detector_states
            .par_iter_mut()
            .zip(self.velocity.par_iter_mut())
            .zip(self.observed_velocity.par_iter_mut())
            .zip(self.hits.par_iter_mut())
            .enumerate()
            .with_min_len(ROBOTS_PER_TASK)
            .for_each(|(i, (((state, velocity), observed), hits))| {
                RobotDetect { state, velocity, observed, hits }.update(
                    &p,
                    obs.is_active(i),
                    centres[i],
                    d_goal[i],
                    &terms[i],
                    free,
                )
            });
        if let Some(c) = p.circulation {
            let (centres, terms, hits) = (&self.centres, &self.terms, &self.hits);
            self.circulation.par_iter_mut().enumerate().with_min_len(ROBOTS_PER_TASK).for_each(|(i, st)| {
                engage(&c, st, terms[i].obstacle, obs.targets.get(i) - centres[i], hits[i] != 0);
            });
        }
    }

    /// `sort_into_slots` (grid search): the serial counting sort, then the gathers in
    /// parallel. Returns the active count.
    fn sort_par(&mut self, obs: &Observation<'_>) -> usize {
        self.grid.build(&self.centres, self.kernel.cutoff, |i| obs.is_active(i));
        let s = &mut self.scratch;
        let order = self.grid.order();
        let (q, vel, d_goal) = (&self.centres, &self.velocity, &self.goal_distance);
        let gather = || order.par_iter().with_min_len(ROBOTS_PER_TASK);
        gather().map(|&i| q[i as usize].x).collect_into_vec(&mut s.pos_x);
        gather().map(|&i| q[i as usize].y).collect_into_vec(&mut s.pos_y);
        gather().map(|&i| d_goal[i as usize]).collect_into_vec(&mut s.goal_distance);
        gather()
            .map(|&i| {
                let (q, v) = (q[i as usize], vel[i as usize]);
                let mut r = [0.0; 8];
                (r[POS_X], r[POS_Y], r[VEL_X], r[VEL_Y]) = (q.x, q.y, v.x, v.y);
                r
            })
            .collect_into_vec(&mut s.slots);
        let grid = &self.grid;
        s.slot_of
            .par_iter_mut()
            .enumerate()
            .with_min_len(ROBOTS_PER_TASK)
            .for_each(|(i, x)| *x = grid.slot_of_point(i));
        order.len()
    }

    /// Cut the `count` slots into chunks of whole cell rows, about `count / (4 threads)`
    /// slots each.
    fn plan_chunks(&mut self, count: usize) {
        let g = &self.grid;
        let target = count.div_ceil(rayon::current_num_threads() * CHUNKS_PER_THREAD).max(MIN_CHUNK);
        let chunks = &mut self.scratch.chunks;
        let (mut k, mut y, rows) = (0, 0, g.rows());
        while y < rows {
            let lo = g.row_start(y) as usize;
            let mut y1 = y + 1;
            while y1 < rows && (g.row_start(y1) as usize) - lo < target {
                y1 += 1;
            }
            if k == chunks.len() {
                chunks.push(PairChunk::default());
            }
            let ch = &mut chunks[k];
            (ch.lo, ch.hi, ch.tail) = (lo, g.row_start(y1) as usize, g.row_start(y1 - 1) as usize);
            k += 1;
            y = y1;
        }
        chunks.truncate(k);
    }

    /// The pair lists of every chunk.
    fn build_pairs_par(&mut self) {
        let isa = self.isa;
        let s = &mut self.scratch;
        let ctx = BuildCtx {
            grid: &self.grid,
            px: &s.pos_x,
            py: &s.pos_y,
            kernel: self.kernel,
            rmin2: self.params.r_min_rep * self.params.r_min_rep,
        };
        s.chunks.par_iter_mut().for_each(|ch| isa.run(BuildJob { ctx: &ctx, ch }));
    }

    /// Pass 1's density (eq. 2) and m/ρ, per chunk.
    fn density_par(&mut self, count: usize) {
        let m = self.params.mass;
        let start = m * self.kernel.w0();
        let s = &mut self.scratch;
        s.density.resize(count, 0.0);
        let chunks = &s.chunks;
        let rho = split(&mut s.density[..count], chunks);
        let slots = split(&mut s.slots[..count], chunks);
        rho.into_par_iter().zip(slots).enumerate().for_each(|(c, (rho, slots))| {
            let ch = &chunks[c];
            rho.fill(start);
            if let Some(p) = c.checked_sub(1).map(|b| &chunks[b]) {
                for a in p.tail..p.hi {
                    let (js, ws, _) = p.row(a);
                    for (&j, &w) in js.iter().zip(ws) {
                        if j as usize >= ch.lo {
                            rho[j as usize - ch.lo] += m * w;
                        }
                    }
                }
            }
            for a in ch.lo..ch.hi {
                let (js, ws, _) = ch.row(a);
                let mut acc = 0.0;
                for (&j, &w) in js.iter().zip(ws) {
                    acc += w;
                    if (j as usize) < ch.hi {
                        rho[j as usize - ch.lo] += m * w;
                    }
                }
                rho[a - ch.lo] += m * acc;
            }
            for (r, &rho) in slots.iter_mut().zip(rho.iter()) {
                r[MASS_OVER_DENSITY] = m / rho;
            }
        });
    }

    /// Pass 2 (pressure, velocity gradient, σ/ρ²), per chunk.
    fn stress_par(&mut self, count: usize) {
        let params = self.params;
        let mu = params.viscosity;
        let f = params.options.stress.factor();
        let c_grad = -2.0 * self.kernel.inv_h2;
        let s = &mut self.scratch;
        s.pressure.resize(count, 0.0);
        s.vel_grad.clear();
        s.vel_grad.resize(count, [0.0; 4]);
        let chunks = &s.chunks;
        {
            let (rec, density) = (&s.slots[..count], &s.density[..count]);
            let pr = split(&mut s.pressure[..count], chunks);
            let l = split(&mut s.vel_grad[..count], chunks);
            pr.into_par_iter().zip(l).enumerate().for_each(|(c, (pr, l))| {
                let ch = &chunks[c];
                Self::pressures(&params, &density[ch.lo..ch.hi], pr);
                if let Some(p) = c.checked_sub(1).map(|b| &chunks[b]) {
                    for a in p.tail..p.hi {
                        let (js, ws, _) = p.row(a);
                        let ra = &rec[a];
                        for (&j, &w) in js.iter().zip(ws) {
                            if j as usize >= ch.lo {
                                let t = stress_terms(ra, &rec[j as usize], c_grad, w);
                                let lj = &mut l[j as usize - ch.lo];
                                for k in 0..4 {
                                    lj[k] += ra[MASS_OVER_DENSITY] * t[k];
                                }
                            }
                        }
                    }
                }
                for a in ch.lo..ch.hi {
                    let (js, ws, _) = ch.row(a);
                    let ra = &rec[a];
                    let mut acc = [0.0; 4];
                    for (&j, &w) in js.iter().zip(ws) {
                        let rj = &rec[j as usize];
                        let t = stress_terms(ra, rj, c_grad, w);
                        for k in 0..4 {
                            acc[k] += rj[MASS_OVER_DENSITY] * t[k];
                        }
                        if (j as usize) < ch.hi {
                            let lj = &mut l[j as usize - ch.lo];
                            for k in 0..4 {
                                lj[k] += ra[MASS_OVER_DENSITY] * t[k];
                            }
                        }
                    }
                    for k in 0..4 {
                        l[a - ch.lo][k] += acc[k];
                    }
                }
            });
        }
        Self::clamp_routed_pressure(&params, &self.routes, &s.slot_of, &mut s.pressure);
        let chunks = &s.chunks;
        let (l, pressure, density) = (&s.vel_grad, &s.pressure, &s.density);
        split(&mut s.slots[..count], chunks).into_par_iter().enumerate().for_each(|(c, slots)| {
            let lo = chunks[c].lo;
            for (t, r) in slots.iter_mut().enumerate() {
                let a = lo + t;
                let [lxx, lxy, lyx, lyy] = l[a];
                let div = lxx + lyy;
                let p = pressure[a];
                let sxx = -p + mu * (2.0 * lxx - f * div);
                let syy = -p + mu * (2.0 * lyy - f * div);
                let sxy = mu * (lyx + lxy);
                let inv_r2 = 1.0 / (density[a] * density[a]);
                r[STRESS_XX] = sxx * inv_r2;
                r[STRESS_XY] = sxy * inv_r2;
                r[STRESS_YY] = syy * inv_r2;
            }
        });
    }

    /// Pass 3 (f_sph, f_rep), per chunk.
    fn force_par(&mut self, count: usize) {
        match self.params.repulsion_density {
            None => self.force_par_with::<false>(count, 0.0),
            Some(rho_r) => self.force_par_with::<true>(count, 0.5 * rho_r / self.params.mass),
        }
    }

    /// [`Self::force_par`] with the repulsion crowd-weighted or not (as `pass_force_with`).
    fn force_par_with<const WEIGHTED: bool>(&mut self, count: usize, half_rho_r: Real) {
        let m_c_grad = self.params.mass * (-2.0 * self.kernel.inv_h2);
        let s = &mut self.scratch;
        s.sph_rep_force.clear();
        s.sph_rep_force.resize(count, [0.0; 4]);
        let (chunks, rec) = (&s.chunks, &s.slots[..count]);
        split(&mut s.sph_rep_force[..count], chunks).into_par_iter().enumerate().for_each(|(c, out)| {
            let ch = &chunks[c];
            if let Some(p) = c.checked_sub(1).map(|b| &chunks[b]) {
                for a in p.tail..p.hi {
                    let (js, ws, crs) = p.row(a);
                    for ((&j, &w), &cr) in js.iter().zip(ws).zip(crs) {
                        if j as usize >= ch.lo {
                            let t = force_terms::<WEIGHTED>(
                                &rec[a],
                                &rec[j as usize],
                                w,
                                cr,
                                m_c_grad,
                                half_rho_r,
                            );
                            let oj = &mut out[j as usize - ch.lo];
                            for k in 0..4 {
                                oj[k] -= t[k];
                            }
                        }
                    }
                }
            }
            for a in ch.lo..ch.hi {
                let (js, ws, crs) = ch.row(a);
                let mut acc = [0.0; 4];
                for ((&j, &w), &cr) in js.iter().zip(ws).zip(crs) {
                    let t = force_terms::<WEIGHTED>(&rec[a], &rec[j as usize], w, cr, m_c_grad, half_rho_r);
                    for k in 0..4 {
                        acc[k] += t[k];
                    }
                    if (j as usize) < ch.hi {
                        let oj = &mut out[j as usize - ch.lo];
                        for k in 0..4 {
                            oj[k] -= t[k];
                        }
                    }
                }
                for k in 0..4 {
                    out[a - ch.lo][k] += acc[k];
                }
            }
        });
    }

    /// `obstacle_pass` per chunk: each chunk applies every point, in the points' order, to
    /// its own slots of the ranges the serial pass visits (stretched to whole vector lanes
    /// there, so that even the signs of zero sums agree).
    fn obstacle_par(&mut self, count: usize) {
        let s = &mut self.scratch;
        for v in [&mut s.obstacle_x, &mut s.obstacle_y] {
            v.clear();
            v.resize(count, 0.0);
        }
        if s.point_x.is_empty() || self.params.k_obs == 0.0 {
            return;
        }
        let k = self.obstacle_kernel;
        let rmin2 = self.params.r_min_obs * self.params.r_min_obs;
        let (delta, inv_delta) = self.params.goal_horizon.map_or((Real::INFINITY, 0.0), |d| (d, 1.0 / d));
        let grid = &self.grid;
        s.point_x
            .par_iter()
            .zip(s.point_y.par_iter())
            .with_min_len(ROBOTS_PER_TASK)
            .map(|(&cx, &cy)| grid.candidate_ranges(&Vector::new(cx, cy)))
            .collect_into_vec(&mut s.point_ranges);
        let (chunks, ranges_of) = (&s.chunks, &s.point_ranges);
        let (px, py, xs, ys, dg) = (&s.point_x, &s.point_y, &s.pos_x, &s.pos_y, &s.goal_distance);
        let fy = split(&mut s.obstacle_y[..count], chunks);
        split(&mut s.obstacle_x[..count], chunks).into_par_iter().zip(fy).enumerate().for_each(
            |(c, (fx, fy))| {
                let ch = &chunks[c];
                for ((&cx, &cy), ranges) in px.iter().zip(py).zip(ranges_of) {
                    for (r, &(lo, hi)) in ranges.iter().enumerate() {
                        let (lo, hi) = (lo as usize, hi as usize);
                        if lo >= hi || lo >= ch.hi {
                            continue;
                        }
                        let limit =
                            ranges[r + 1..].iter().find(|&&(a, b)| a < b).map_or(count, |&(a, _)| a as usize);
                        let hi = (lo + (hi - lo).next_multiple_of(LANES)).min(limit).max(hi);
                        for t in lo.max(ch.lo)..hi.min(ch.hi) {
                            let (dx, dy) = (xs[t] - cx, ys[t] - cy);
                            let (r2, reach) = (dx * dx + dy * dy, dg[t] + delta);
                            let f = point_factor(&k, r2, rmin2, reach, inv_delta);
                            let f = if point_acts(&k, r2, reach) { f } else { 0.0 };
                            fx[t - ch.lo] += dx * f;
                            fy[t - ch.lo] += dy * f;
                        }
                    }
                }
            },
        );
    }

    /// `integrate` and the conversion, per robot in parallel.
    fn integrate_par(&mut self, obs: &Observation<'_>, out: &mut [Command], point_side: bool) {
        let mut velocity = core::mem::take(&mut self.velocity);
        let mut terms = core::mem::take(&mut self.terms);
        {
            let this = &*self;
            velocity
                .par_iter_mut()
                .zip(terms.par_iter_mut())
                .enumerate()
                .with_min_len(ROBOTS_PER_TASK)
                .for_each(|(i, (v, t))| match this.robot_update(obs, i, *v, point_side) {
                    Some((nv, nt)) => (*v, *t) = (nv, nt),
                    None => *t = ForceTerms::default(),
                });
        }
        (self.velocity, self.terms) = (velocity, terms);
        let p = self.params;
        out.par_iter_mut()
            .zip(self.heading_sin_cos.par_iter())
            .zip(self.velocity.par_iter())
            .zip(self.detector_states.par_iter_mut())
            .with_min_len(ROBOTS_PER_TASK)
            .for_each(|(((o, &(sn, cs)), &v), det)| *o = convert_one(&p, sn, cs, v, det));
    }
}
