//! The SPH step spread over the threads of the current rayon pool (feature `parallel`).
//!
//! Every value equals the serial step's to the bit, at any thread count. The per-robot stages
//! (observe, the gathers into slot order, integrate, convert) are independent per robot. The
//! pair passes run band by band (`passes.rs`), each band recomputing the rows around its own
//! that its sums depend on, so several bands run at once and every sum still sees the same
//! terms in the same order. The obstacle term (eq. 13) is summed point by point in memory
//! order for each robot in either form. The grid's counting sort stays serial.

use alloc::vec::Vec;

use rayon::prelude::*;

use crate::controller::{Command, Observation, Targets};
use crate::math::{Real, Vector, sqrt};

use super::controller::{PrevTerms, SphController};
use super::obstacle::{LANES, point_acts, point_factor};
use super::options::NeighborSearch;
use super::passes::BandJob;
use super::step::{RobotDetect, convert_one, engage};

/// Fewest robots for which the step runs in parallel: below, spreading costs more than it
/// saves.
const MIN_ROBOTS: usize = 2048;
/// Fewest slots in a band of the pair passes: a band recomputes up to five rows around its
/// own, so a band of few rows costs more than it spreads.
const MIN_BAND: usize = 2048;
/// Bands per thread of the pool: two, so that uneven rows balance somewhat while the rows a
/// band recomputes stay a small part of its work.
const BANDS_PER_THREAD: usize = 1;
/// Fewest robots in one task of the per-robot loops.
const ROBOTS_PER_TASK: usize = 4096;

/// `whole` cut at `bounds` (consecutive slot ranges from 0).
fn split<'a, T>(mut rest: &'a mut [T], bounds: &[(usize, usize)]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(bounds.len());
    for &(lo, hi) in bounds {
        let (head, tail) = core::mem::take(&mut rest).split_at_mut(hi - lo);
        out.push(head);
        rest = tail;
    }
    out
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
        self.record_detections(obs);
        self.clear_covered(obs);
        self.refresh_points();
        self.refresh_route_par(obs);
        self.pair_passes_par(count);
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
        let (centres, d_goal, prev) = (&self.centres, &self.goal_distance, &self.prev);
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
                    &prev[i],
                    free,
                )
            });
        if let Some(c) = p.circulation {
            let (centres, prev, hits) = (&self.centres, &self.prev, &self.hits);
            self.circulation.par_iter_mut().enumerate().with_min_len(ROBOTS_PER_TASK).for_each(|(i, st)| {
                engage(&c, st, prev[i].obstacle, obs.targets.get(i) - centres[i], hits[i] != 0);
            });
        }
    }

    /// `sort_into_slots` (grid search): the serial counting sort, then the gathers in
    /// parallel. Returns the active count.
    fn sort_par(&mut self, obs: &Observation<'_>) -> usize {
        self.grid.build(&self.centres, self.kernel.cutoff, |i| obs.is_active(i));
        let s = &mut self.scratch;
        let order = self.grid.order();
        let q = &self.centres;
        let gather = || order.par_iter().with_min_len(ROBOTS_PER_TASK);
        gather().map(|&i| q[i as usize].x).collect_into_vec(&mut s.pos_x);
        gather().map(|&i| q[i as usize].y).collect_into_vec(&mut s.pos_y);
        let grid = &self.grid;
        s.slot_of
            .par_iter_mut()
            .enumerate()
            .with_min_len(ROBOTS_PER_TASK)
            .for_each(|(i, x)| *x = grid.slot_of_point(i));
        order.len()
    }

    /// `refresh_route` with the robots steered in parallel: first the straight-way sight of
    /// every robot's cell not yet known (each cell once, in parallel), then each robot's
    /// steering, which only reads the field.
    fn refresh_route_par(&mut self, obs: &Observation<'_>) {
        if matches!(obs.targets, crate::controller::Targets::PerRobot(_)) {
            // Each robot has a field of its own: steered in robot order, as in the serial step.
            self.refresh_route(obs);
            return;
        }
        let Some(rp) = self.update_route(obs) else { return };
        let (route, centres) = (&self.route, &self.centres);
        let mut unknown: Vec<usize> = (0..self.n)
            .filter(|&i| obs.is_active(i))
            .filter_map(|i| route.unknown_sight(centres[i]))
            .collect();
        unknown.sort_unstable();
        unknown.dedup();
        let sights: Vec<bool> = unknown.par_iter().with_min_len(64).map(|&at| route.sight_of(at)).collect();
        for (&at, &c) in unknown.iter().zip(&sights) {
            self.route.set_sight(at, c);
        }
        let route = &self.route;
        (0..self.n)
            .into_par_iter()
            .with_min_len(ROBOTS_PER_TASK / 4)
            .map(|i| if obs.is_active(i) { route.steer_seen(&rp, centres[i]) } else { None })
            .collect_into_vec(&mut self.routes);
    }

    /// The pair passes in bands of whole cell rows, about `count / (threads × BANDS_PER_THREAD)`
    /// slots each, several at once.
    fn pair_passes_par(&mut self, count: usize) {
        let isa = self.isa;
        let mut bands = core::mem::take(&mut self.scratch.bands);
        let inp = self.pass_input(count);
        let target = count.div_ceil(rayon::current_num_threads() * BANDS_PER_THREAD).max(MIN_BAND);
        bands.plan(inp.rows, target);
        bands.bands_mut().par_iter_mut().for_each(|band| isa.run(BandJob { inp: &inp, band }));
        self.scratch.bands = bands;
    }

    /// `obstacle_pass` per band: each band applies every point, in the points' order, to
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
        let d_goal = &self.goal_distance;
        grid.order()
            .par_iter()
            .with_min_len(ROBOTS_PER_TASK)
            .map(|&i| d_goal[i as usize])
            .collect_into_vec(&mut s.goal_distance);
        s.point_x
            .par_iter()
            .zip(s.point_y.par_iter())
            .with_min_len(ROBOTS_PER_TASK)
            .map(|(&cx, &cy)| grid.candidate_ranges(&Vector::new(cx, cy)))
            .collect_into_vec(&mut s.point_ranges);
        let bounds: Vec<(usize, usize)> = s.bands.bounds().collect();
        let ranges_of = &s.point_ranges;
        let (px, py, xs, ys, dg) = (&s.point_x, &s.point_y, &s.pos_x, &s.pos_y, &s.goal_distance);
        let fy = split(&mut s.obstacle_y[..count], &bounds);
        split(&mut s.obstacle_x[..count], &bounds).into_par_iter().zip(fy).enumerate().for_each(
            |(c, (fx, fy))| {
                let (ch_lo, ch_hi) = bounds[c];
                for ((&cx, &cy), ranges) in px.iter().zip(py).zip(ranges_of) {
                    for (r, &(lo, hi)) in ranges.iter().enumerate() {
                        let (lo, hi) = (lo as usize, hi as usize);
                        if lo >= hi || lo >= ch_hi {
                            continue;
                        }
                        let limit =
                            ranges[r + 1..].iter().find(|&&(a, b)| a < b).map_or(count, |&(a, _)| a as usize);
                        let hi = (lo + (hi - lo).next_multiple_of(LANES)).min(limit).max(hi);
                        for t in lo.max(ch_lo)..hi.min(ch_hi) {
                            let (dx, dy) = (xs[t] - cx, ys[t] - cy);
                            let (r2, reach) = (dx * dx + dy * dy, dg[t] + delta);
                            let f = point_factor(&k, r2, rmin2, reach, inv_delta);
                            let f = if point_acts(&k, r2, reach) { f } else { 0.0 };
                            fx[t - ch_lo] += dx * f;
                            fy[t - ch_lo] += dy * f;
                        }
                    }
                }
            },
        );
    }

    /// `integrate` and the conversion, per robot in parallel.
    fn integrate_par(&mut self, obs: &Observation<'_>, out: &mut [Command], point_side: bool) {
        let mut velocity = core::mem::take(&mut self.velocity);
        let mut prev = core::mem::take(&mut self.prev);
        let mut terms = core::mem::take(&mut self.terms);
        {
            let this = &*self;
            // Inactive (`None`): `observe` zeroed its velocity, so it is commanded to stand still.
            let update = |i: usize, v: &mut Vector, pv: &mut PrevTerms| {
                let (nv, t) = this.robot_update(obs, i, *v, point_side).unzip();
                *v = nv.unwrap_or(*v);
                let t = t.unwrap_or_default();
                *pv = PrevTerms::from(&t);
                t
            };
            let robots = velocity.par_iter_mut().zip(prev.par_iter_mut());
            if terms.is_empty() {
                robots.enumerate().with_min_len(ROBOTS_PER_TASK).for_each(|(i, (v, pv))| {
                    update(i, v, pv);
                });
            } else {
                robots
                    .zip(terms.par_iter_mut())
                    .enumerate()
                    .with_min_len(ROBOTS_PER_TASK)
                    .for_each(|(i, ((v, pv), t))| *t = update(i, v, pv));
            }
        }
        (self.velocity, self.prev, self.terms) = (velocity, prev, terms);
        let p = self.params;
        out.par_iter_mut()
            .zip(self.heading_sin_cos.par_iter())
            .zip(self.velocity.par_iter())
            .zip(self.detector_states.par_iter_mut())
            .with_min_len(ROBOTS_PER_TASK)
            .for_each(|(((o, &(sn, cs)), &v), det)| *o = convert_one(&p, sn, cs, v, det));
    }
}
