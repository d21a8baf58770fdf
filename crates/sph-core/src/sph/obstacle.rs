//! The obstacle term of the SPH step (eq. 13, with the goal horizon): per robot, or from the
//! points' side for the whole swarm, and the scan arrays of the collision points.

use crate::kernel::{Kernel, fast_exp_neg};
use crate::math::{Real, Vector, clamp_norm, sqrt};

use super::controller::SphController;
use super::options::NeighborSearch;

/// the x86-64 baseline; NEON).
pub(super) const LANES: usize = 4;

/// The most sectors [`super::RouteParams::sectors`] may have.
pub(super) const MAX_SECTORS: usize = 32;

/// Below this many collision points the obstacle term scans them all; above, a grid is used.
pub(super) const POINT_GRID_THRESHOLD: usize = 48;

/// Whether a collision point at squared distance `r2` acts on a robot whose goal horizon
/// reaches `reach` (∞ without a horizon): inside the support, not on the robot, and nearer than
/// the reach.
#[inline(always)]
pub(super) fn point_acts(k: &Kernel, r2: Real, reach: Real) -> bool {
    r2 >= 1e-12 && r2 <= k.cutoff2 && r2 < reach * reach
}

/// The factor c of one collision point's term `c (q_i − c_k)` in eq. 13 at squared distance
/// `r2`, for a point that acts ([`point_acts`]): the kernel, faded over the last δ of the
/// horizon (`inv_delta` = 1/δ, 0 without a horizon), over max(r², r_min²). Branch-free, so
/// loops over it vectorise.
#[inline(always)]
pub(super) fn point_factor(k: &Kernel, r2: Real, rmin2: Real, reach: Real, inv_delta: Real) -> Real {
    let w = k.alpha * fast_exp_neg(-r2 * k.inv_h2);
    let fade = (reach - sqrt(r2)) * inv_delta;
    let w = if inv_delta > 0.0 && fade < 1.0 { w * fade } else { w };
    w / if r2 > rmin2 { r2 } else { rmin2 }
}

impl SphController {
    /// f_obs of eq. 13 at `q`, for a robot at distance `d_goal` from its target, summed in
    /// the order of `s.point_x`/`s.point_y`.
    #[inline(always)]
    pub(super) fn obstacle_force(&self, q: Vector, d_goal: Real) -> Vector {
        let (ox, oy) = (&self.scratch.point_x, &self.scratch.point_y);
        if ox.is_empty() || self.params.k_obs == 0.0 {
            return Vector::zeros();
        }
        let k = self.obstacle_kernel;
        let rmin2 = self.params.r_min_obs * self.params.r_min_obs;
        // Goal horizon: points beyond d_goal + δ are skipped, points in the band are faded.
        let (reach, inv_delta) = match self.params.goal_horizon {
            Some(delta) => (d_goal + delta, 1.0 / delta),
            None => (Real::INFINITY, 0.0),
        };
        let ranges = if self.point_grid_on {
            self.point_grid.candidate_ranges(&q)
        } else {
            [(0, ox.len() as u32), (0, 0), (0, 0)]
        };
        if self.sectors > 0 {
            return self.obstacle_force_sectors(q, ranges, reach, inv_delta, self.sectors);
        }
        let (mut fx, mut fy) = (0.0, 0.0);
        for (lo, hi) in ranges {
            let (lo, hi) = (lo as usize, hi as usize);
            if lo >= hi {
                continue;
            }
            for (&cx, &cy) in ox[lo..hi].iter().zip(&oy[lo..hi]) {
                let (dx, dy) = (q.x - cx, q.y - cy);
                let r2 = dx * dx + dy * dy;
                // Most candidates are outside the support or the horizon: the cheap test first.
                if point_acts(&k, r2, reach) {
                    let c = point_factor(&k, r2, rmin2, reach, inv_delta);
                    fx += dx * c;
                    fy += dy * c;
                }
            }
        }
        self.obstacle_gain(fx, fy)
    }

    /// f_obs from the nearest acting point in each of `sectors` equal sectors round `q`
    /// ([`super::RouteParams::sectors`]); ties keep the earlier point in scan order.
    #[inline(always)]
    fn obstacle_force_sectors(
        &self,
        q: Vector,
        ranges: [(u32, u32); 3],
        reach: Real,
        inv_delta: Real,
        sectors: u32,
    ) -> Vector {
        let (ox, oy) = (&self.scratch.point_x, &self.scratch.point_y);
        let k = self.obstacle_kernel;
        let rmin2 = self.params.r_min_obs * self.params.r_min_obs;
        let n = (sectors as usize).clamp(1, MAX_SECTORS);
        let mut best = [(Real::INFINITY, 0.0, 0.0); MAX_SECTORS];
        let width = 2.0 * core::f32::consts::PI as Real / n as Real;
        for (lo, hi) in ranges {
            let (lo, hi) = (lo as usize, hi as usize);
            for (&cx, &cy) in ox[lo.min(hi)..hi].iter().zip(&oy[lo.min(hi)..hi]) {
                let (dx, dy) = (q.x - cx, q.y - cy);
                let r2 = dx * dx + dy * dy;
                if !point_acts(&k, r2, reach) {
                    continue;
                }
                // Sectors centred on the axes (a wall along an axis is met head on, symmetrically).
                let a = crate::math::atan2(dy, dx) + core::f32::consts::PI as Real + 0.5 * width;
                let sct = ((a / width) as usize) % n;
                if r2 < best[sct].0 {
                    best[sct] = (r2, dx, dy);
                }
            }
        }
        let (mut fx, mut fy) = (0.0, 0.0);
        for &(r2, dx, dy) in &best[..n] {
            if r2.is_finite() {
                let c = point_factor(&k, r2, rmin2, reach, inv_delta);
                fx += dx * c;
                fy += dy * c;
            }
        }
        self.obstacle_gain(fx, fy)
    }

    /// K_obs and the optional cap applied to a summed eq. 13.
    #[inline(always)]
    pub(super) fn obstacle_gain(&self, fx: Real, fy: Real) -> Vector {
        let f = Vector::new(fx, fy) * self.params.k_obs;
        match self.params.max_obs_accel {
            Some(cap) => clamp_norm(f, cap),
            None => f,
        }
    }

    /// Whether [`SphController::obstacle_pass`] can stand in for per-robot
    /// [`SphController::obstacle_force`] queries: the robots' grid must be fine enough for the
    /// obstacle support (κ h_obs ≤ κ h).
    #[inline(always)]
    pub(super) fn point_side(&self) -> bool {
        self.params.detector.enabled
            && self.sectors == 0
            && self.params.search == NeighborSearch::Grid
            && self.obstacle_kernel.cutoff <= self.kernel.cutoff
    }

    /// The sums of eq. 13 for every robot, taken from the points' side: each collision point
    /// queries the robots' cell grid once, instead of every robot querying the points'. A
    /// point is applied to its robots in the order of `s.point_x`/`s.point_y`, the order in which
    /// [`SphController::obstacle_force`] sums them, so both give the same numbers.
    #[inline(always)]
    pub(super) fn obstacle_pass(&mut self, count: usize) {
        let s = &mut self.scratch;
        for v in [&mut s.obstacle_x, &mut s.obstacle_y] {
            v.clear();
            v.resize(count, 0.0);
        }
        if s.point_x.is_empty() || self.params.k_obs == 0.0 {
            return;
        }
        // The goal distances in slot order, gathered only for this pass (grid search only).
        let d_goal = &self.goal_distance;
        s.goal_distance.clear();
        s.goal_distance.extend(self.grid.order().iter().map(|&i| d_goal[i as usize]));
        let k = self.obstacle_kernel;
        let rmin2 = self.params.r_min_obs * self.params.r_min_obs;
        // Without a horizon every robot's reach is infinite and nothing fades (δ⁻¹ = 0).
        let (delta, inv_delta) = self.params.goal_horizon.map_or((Real::INFINITY, 0.0), |d| (d, 1.0 / d));
        for (&cx, &cy) in s.point_x.iter().zip(&s.point_y) {
            let ranges = self.grid.candidate_ranges(&Vector::new(cx, cy));
            for (r, &(lo, hi)) in ranges.iter().enumerate() {
                let (lo, hi) = (lo as usize, hi as usize);
                if lo >= hi {
                    continue;
                }
                // Branch-free over the range (it vectorises): a candidate outside the support
                // or the horizon adds an exact zero, so the sums equal `obstacle_force`'s.
                // Hence the range may also be stretched to a whole number of vector lanes, up
                // to the next range (so that no robot is visited twice) or the last slot.
                let limit = ranges[r + 1..].iter().find(|&&(a, b)| a < b).map_or(count, |&(a, _)| a as usize);
                let hi = (lo + (hi - lo).next_multiple_of(LANES)).min(limit).max(hi);
                let (xs, ys, dg) = (&s.pos_x[lo..hi], &s.pos_y[lo..hi], &s.goal_distance[lo..hi]);
                let (fx, fy) = (&mut s.obstacle_x[lo..hi], &mut s.obstacle_y[lo..hi]);
                for t in 0..xs.len() {
                    let (dx, dy) = (xs[t] - cx, ys[t] - cy);
                    let (r2, reach) = (dx * dx + dy * dy, dg[t] + delta);
                    let c = point_factor(&k, r2, rmin2, reach, inv_delta);
                    let c = if point_acts(&k, r2, reach) { c } else { 0.0 };
                    fx[t] += dx * c;
                    fy[t] += dy * c;
                }
            }
        }
    }

    /// Rebuild the obstacle term's scan arrays (and point grid) when the memory changed.
    #[inline(always)]
    pub(super) fn refresh_points(&mut self) {
        if self.points_rev != Some(self.memory.revision()) {
            let pts = self.memory.points();
            let s = &mut self.scratch;
            s.point_x.clear();
            s.point_y.clear();
            self.point_grid_on = pts.len() > POINT_GRID_THRESHOLD;
            if self.point_grid_on {
                self.point_grid.build(pts, self.obstacle_kernel.cutoff, |_| true);
                for &k in self.point_grid.order() {
                    s.point_x.push(pts[k as usize].x);
                    s.point_y.push(pts[k as usize].y);
                }
            } else {
                s.point_x.extend(pts.iter().map(|p| p.x));
                s.point_y.extend(pts.iter().map(|p| p.y));
            }
            self.points_rev = Some(self.memory.revision());
        }
    }
}
