//! One step of the SPH controller: the per-robot stages (observe, sort into slots, record
//! detections, integrate) and the order of all passes.

use crate::controller::{Command, Observation, Targets};
use crate::detector::{self, DetectorCommand, DetectorState};
use crate::isa::Level;
use crate::math::{Real, Vector, clamp_norm, sqrt};

use super::controller::{ForceTerms, PrevTerms, SphController};
use super::options::{Damping, NeighborSearch};
use super::params::CirculationParams;
use super::route::RouteMap;

/// `hits` flag: the tracking-gap detector (eq. 12) fired.
const HIT_COLLISION: u8 = 1;
/// `hits` flag: the stagnation detector fired.
const HIT_STAGNATION: u8 = 2;

/// The neighbour guard's cone (`record_detections`): the half plane ahead of the missing
/// motion (cos 0 = ±90°). A push from beside-and-behind leaves the gap at up to 90° from the
/// pusher; the jam guard's ±60° missed those pushes (docs/extensions.md §6).
const NEIGHBOUR_GUARD_COS: Real = 0.0;

/// [`SphController::step_passes`] as an [`isa::Job`](crate::isa::Job).
pub(super) struct StepJob<'a, 'o> {
    /// The controller to step.
    pub(super) c: &'a mut SphController,
    /// This cycle's observation, validated.
    pub(super) obs: &'a Observation<'o>,
    /// One command per robot, checked.
    pub(super) out: &'a mut [Command],
}

impl crate::isa::Job for StepJob<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Level>(self, level: L) {
        self.c.step_passes(self.obs, self.out, level);
    }
}

/// One robot's detector state and the outputs `observe` writes for it.
pub(super) struct RobotDetect<'a> {
    /// The detector's state.
    pub(super) state: &'a mut DetectorState,
    /// The controller velocity state (zeroed for an inactive robot), m/s.
    pub(super) velocity: &'a mut Vector,
    /// The observed velocity v'_i (eq. 11), m/s.
    pub(super) observed: &'a mut Vector,
    /// The `HIT_*` flags of this step.
    pub(super) hits: &'a mut u8,
}

impl RobotDetect<'_> {
    /// The detector integrals (eq. 11–12) and the stagnation detector for one robot at
    /// effective centre `q`, `d_goal` from its target, whose force terms of the last cycle were
    /// `last`, with the stagnation free radius `free_radius`; an inactive robot is reset.
    #[inline(always)]
    pub(super) fn update(
        self,
        p: &super::params::SphParams,
        active: bool,
        q: Vector,
        d_goal: Real,
        last: &PrevTerms,
        free_radius: Real,
    ) {
        if active {
            let first = self.state.prev_q.is_none();
            let (v, hit) = detector::update(&p.detector, self.state, q, p.period, p.v_max);
            *self.observed = v;
            *self.hits = if hit { HIT_COLLISION } else { 0 };
            if let Some(st) = &p.detector.stagnation
                && p.detector.enabled
                && !first
                && detector::update_stagnation(st, self.state, v, d_goal, free_radius)
                && st.gate(last.obstacle, last.position)
            {
                *self.hits |= HIT_STAGNATION;
            }
        } else {
            *self.state = DetectorState::default();
            *self.velocity = Vector::zeros();
            *self.observed = Vector::zeros();
            *self.hits = 0;
        }
    }
}

impl SphController {
    /// One step after the input checks: the passes in order.
    #[inline(always)]
    fn step_passes<L: Level>(&mut self, obs: &Observation<'_>, out: &mut [Command], level: L) {
        self.observe(obs);
        let count = self.sort_into_slots(obs);
        // The pair passes read the routing field (`no_cohesion_when_routed`) and nothing the
        // detections, the clearing or the field read of theirs.
        self.record_detections(obs);
        self.clear_covered(obs);
        self.refresh_points();
        self.refresh_route(obs);
        self.pair_passes(count, level);
        let point_side = self.point_side();
        if point_side {
            self.obstacle_pass(count);
        }
        self.integrate(obs, out, point_side);
    }
}

impl SphController {
    /// Effective centres, observed velocities and detector integrals (eq. 11–12), per robot.
    #[inline(always)]
    pub(super) fn observe(&mut self, obs: &Observation<'_>) {
        let n = self.n;
        let p = self.params;
        // Three loops, so that the trigonometry, the goal distances and the detector's
        // divisions each run back to back (the last two vectorise or pipeline).
        for ((r, sc), q) in obs.robots.iter().zip(&mut self.heading_sin_cos).zip(&mut self.centres) {
            let (sn, cs) = crate::math::sin_cos(r.heading);
            *sc = (sn, cs);
            *q = r.position + Vector::new(cs, sn) * p.drive.offset;
        }
        if p.detector.enabled {
            let dist = |d: &mut Real, q: &Vector, g: Vector| *d = sqrt((g - q).norm_squared());
            match obs.targets {
                Targets::Single(g) => {
                    self.goal_distance.iter_mut().zip(&self.centres).for_each(|(d, q)| dist(d, q, g))
                }
                Targets::PerRobot(gs) => self
                    .goal_distance
                    .iter_mut()
                    .zip(&self.centres)
                    .zip(gs)
                    .for_each(|((d, q), &g)| dist(d, q, g)),
            }
        }
        let free = self.free_radius(&obs.targets);
        for i in 0..n {
            let r = RobotDetect {
                state: &mut self.detector_states[i],
                velocity: &mut self.velocity[i],
                observed: &mut self.observed_velocity[i],
                hits: &mut self.hits[i],
            };
            r.update(&p, obs.is_active(i), self.centres[i], self.goal_distance[i], &self.prev[i], free);
        }
        if let Some(c) = p.circulation {
            for i in 0..n {
                let to_goal = obs.targets.get(i) - self.centres[i];
                engage(&c, &mut self.circulation[i], self.prev[i].obstacle, to_goal, self.hits[i] != 0);
            }
        }
    }

    /// The stagnation detector's free radius for this step's targets
    /// ([`crate::detector::StagnationParams::free_radius_for`]; 0 without the detector).
    #[inline(always)]
    pub(super) fn free_radius(&self, targets: &Targets<'_>) -> Real {
        let p = &self.params;
        p.detector.stagnation.map_or(0.0, |st| {
            st.free_radius_for(self.n, p.mass, p.rest_density, matches!(targets, Targets::Single(_)))
        })
    }

    /// Sort the active robots into cell order and fill the slot arrays; returns their count.
    #[inline(always)]
    pub(super) fn sort_into_slots(&mut self, obs: &Observation<'_>) -> usize {
        let n = self.n;
        let p = self.params;
        if p.search == NeighborSearch::Grid {
            self.grid.build(&self.centres, self.kernel.cutoff, |i| obs.is_active(i));
        } else {
            // One candidate range holding every active robot in index order.
            self.scratch.active.clear();
            self.scratch.active.extend((0..n as u32).filter(|&i| obs.is_active(i as usize)));
        }
        let s = &mut self.scratch;
        let order = if p.search == NeighborSearch::Grid { self.grid.order() } else { &s.active };
        let count = order.len();
        // Gathers into cell order, one array at a time (each loop is a plain indexed copy).
        let q = &self.centres;
        s.pos_x.clear();
        s.pos_x.extend(order.iter().map(|&i| q[i as usize].x));
        s.pos_y.clear();
        s.pos_y.extend(order.iter().map(|&i| q[i as usize].y));
        if count < n {
            // Inactive robots have no slot; with every robot active the loop below writes all.
            s.slot_of.iter_mut().for_each(|x| *x = u32::MAX);
        }
        for (a, &i) in order.iter().enumerate() {
            s.slot_of[i as usize] = a as u32;
        }
        count
    }

    /// Record this step's detections in robot order (deterministic), after the optional jam
    /// guard and, with per-robot targets, the neighbour guard.
    ///
    /// **Neighbour guard** (per-robot targets and a jam guard only; docs/extensions.md §6): a
    /// detection is dropped while another robot's effective centre lies within the jam guard's
    /// reach and within ±90° of the motion the robot is missing — the gap `v_cmd − v'` for a
    /// gap detection, the direction to its own target for a stagnation detection. A robot
    /// blocked or pushed by a neighbour misses motion towards that neighbour (a push from
    /// behind leaves `v' − v_cmd` pointing away from the pusher); a robot at a wall misses
    /// motion into the wall, where no robot is. With one goal for the whole swarm this guard
    /// is off, so navigation keeps its numbers. With free-space clearing on, gap detections
    /// skip it: clearing forgets the gap points a jostled crowd records once a body covers
    /// their witness, while the guard would blind the front row of a crowd pressed against a
    /// wall, whose robots all have a neighbour beside them (docs/formation.md, "Results").
    #[inline(always)]
    pub(super) fn record_detections(&mut self, obs: &Observation<'_>) {
        let targets = &obs.targets;
        let p = self.params;
        for i in 0..self.n {
            if self.hits[i] == 0 {
                continue;
            }
            let slot = self.scratch.slot_of[i] as usize;
            let guard = match (targets, p.detector.jam_guard) {
                (Targets::PerRobot(_), Some(g)) => Some(g),
                _ => None,
            };
            if self.hits[i] & HIT_COLLISION == 0 {
                // Stagnation only: a virtual point where the robot hovers (no jam guard: the
                // robot is still, it pushes against nothing).
                if let Some(g) = guard
                    && self.neighbour_towards(slot, targets.get(i) - self.centres[i], g, NEIGHBOUR_GUARD_COS)
                {
                    continue;
                }
                self.detections += 1;
                self.memory.insert(self.centres[i]);
                continue;
            }
            let cmd = self.detector_states[i].prev_cmd;
            if let Some(g) = p.detector.jam_guard
                && self.jammed(slot, cmd, g)
            {
                continue;
            }
            // The neighbour guard on gap detections only without clearing, which forgets a
            // jostled crowd's gap points after the fact.
            if let Some(g) = guard
                && p.detector.clearing.is_none()
                && self.neighbour_towards(slot, cmd - self.observed_velocity[i], g, NEIGHBOUR_GUARD_COS)
            {
                continue;
            }
            self.detections += 1;
            let at = detector::place(&p.detector, self.centres[i], cmd);
            let witness = p.detector.clearing.and_then(|c| {
                c.witness(obs.robots[i].position, p.robot_radius, cmd, self.observed_velocity[i])
            });
            self.memory.insert_witnessed(at, witness);
        }
    }

    /// Free-space clearing ([`crate::detector::ClearingParams`]): forget every gap point whose
    /// witness lies inside an active robot's body (body centre closer than the cap radius).
    /// The robots are visited in index order and the memory keeps the order of the rest, so the
    /// result does not depend on the thread count.
    #[inline(always)]
    pub(super) fn clear_covered(&mut self, obs: &Observation<'_>) {
        if self.params.detector.clearing.is_none() || self.memory.witnessed() == 0 {
            return;
        }
        let r = self.params.robot_radius;
        if self.witness_rev != Some(self.memory.revision()) {
            self.witness_pos.clear();
            self.witness_pos.extend(self.memory.witnesses().iter().map(|w| w.unwrap_or_else(Vector::zeros)));
            let ws = self.memory.witnesses();
            self.witness_grid.build(&self.witness_pos, r, |k| ws[k].is_some());
            self.witness_rev = Some(self.memory.revision());
        }
        self.forget.clear();
        self.forget.resize(self.witness_pos.len(), false);
        let mut any = false;
        let order = self.witness_grid.order();
        for (i, robot) in obs.robots.iter().enumerate() {
            if !obs.is_active(i) {
                continue;
            }
            let b = robot.position;
            for (lo, hi) in self.witness_grid.candidate_ranges(&b) {
                for &k in &order[lo as usize..hi as usize] {
                    let k = k as usize;
                    if (self.witness_pos[k] - b).norm_squared() < r * r {
                        self.forget[k] = true;
                        any = true;
                    }
                }
            }
        }
        if any {
            self.cleared += self.memory.forget(&self.forget) as u64;
        }
    }

    /// Sum the terms, integrate (eq. 9, 14) and convert (eq. 15), in the caller's robot order.
    #[inline(always)]
    pub(super) fn integrate(&mut self, obs: &Observation<'_>, out: &mut [Command], point_side: bool) {
        for i in 0..self.n {
            // Inactive (`None`): `observe` zeroed its velocity, so it is commanded to stand still.
            let (v, terms) = self.robot_update(obs, i, self.velocity[i], point_side).unzip();
            self.velocity[i] = v.unwrap_or(self.velocity[i]);
            let terms = terms.unwrap_or_default();
            self.prev[i] = PrevTerms::from(&terms);
            if let Some(t) = self.terms.get_mut(i) {
                *t = terms;
            }
        }
        self.convert(out);
    }

    /// Robot `i`'s force terms and new velocity state (eq. 9, 14) from its state `v_old`;
    /// `None` for an inactive robot.
    #[inline(always)]
    pub(super) fn robot_update(
        &self,
        obs: &Observation<'_>,
        i: usize,
        v_old: Vector,
        point_side: bool,
    ) -> Option<(Vector, ForceTerms)> {
        let p = self.params;
        let dt = p.period;
        let slot = self.scratch.slot_of[i];
        if slot == u32::MAX {
            return None;
        }
        let a = slot as usize;
        let q = self.centres[i];
        let damped = match p.options.damping {
            Damping::State => v_old,
            Damping::Observed => self.observed_velocity[i],
            Damping::PaperLiteral => -v_old,
        };
        let target = obs.targets.get(i);
        // Per-robot targets with `settle`: the reference point and its distance to the target.
        let settling = match (p.settle, &obs.targets) {
            (Some(s), Targets::PerRobot(_)) => {
                let b = if s.body_reference { obs.robots[i].position } else { q };
                Some((s, b, sqrt((target - b).norm_squared())))
            }
            _ => None,
        };
        // The weights of the swarm terms and of the obstacle term (f_obs fades sooner:
        // `SettleParams::obstacle_weight`).
        let (reference, swarm, obsw) = match settling {
            Some((s, b, d)) => {
                let w = s.weight(d);
                (b, w, s.obstacle_weight(d))
            }
            None => (q, 1.0, 1.0),
        };
        let (density, pressure, f) = self.scratch.bands.result(a);
        let terms = ForceTerms {
            density,
            pressure,
            sph: Vector::new(f[0], f[1]) * swarm,
            repulsion: Vector::new(f[2], f[3]) * (p.k_rep * swarm),
            position: self.pull(i, target, reference) * p.k_p - damped * p.k_d,
            obstacle: if point_side {
                self.obstacle_gain(self.scratch.obstacle_x[a], self.scratch.obstacle_y[a])
            } else if p.detector.enabled {
                self.obstacle_force(q, self.goal_distance[i])
            } else {
                Vector::zeros()
            } * obsw,
            circulation: Vector::zeros(),
        };
        let terms = match (&p.route, self.routes.get(i).copied().flatten()) {
            // A routed robot on a walked way: no f_obs against its pull (`yield_on_known_way`).
            (Some(rp), Some(st)) if rp.yield_on_known_way && st.known => {
                let c = terms.obstacle.dot(&st.dir);
                if c < 0.0 { ForceTerms { obstacle: terms.obstacle - st.dir * c, ..terms } } else { terms }
            }
            _ => terms,
        };
        let terms = match p.circulation {
            Some(c) => ForceTerms {
                circulation: circulation(&c, self.circulation[i].0, terms.obstacle, target - q),
                ..terms
            },
            None => terms,
        };
        let mut v = v_old + terms.total() * dt;
        if p.options.saturate {
            v = clamp_norm(v, p.v_max);
        }
        // Settling: the slowest approach, so the last centimetres are not lost in the drive's
        // dead zone (a velocity state of zero has no direction and stays zero).
        if let Some((st, _, d)) = settling
            && st.min_speed > 0.0
            && d > st.stop_radius
        {
            let sp = sqrt(v.norm_squared());
            if sp > 1e-9 && sp < st.min_speed {
                v *= st.min_speed / sp;
            }
        }
        if !crate::math::is_finite(&v) {
            // Only reachable with overflowing input (|q| ~ 1e38): stop rather than emit NaN.
            v = Vector::zeros();
        }
        Some((v, terms))
    }

    /// The displacement eq. 7 pulls robot `i` along: `target − reference`, or with routing
    /// ([`super::RouteParams`]) the field's direction at the travel distance where the
    /// straight way is blocked.
    #[inline(always)]
    fn pull(&self, i: usize, target: Vector, reference: Vector) -> Vector {
        match self.routes.get(i).copied().flatten() {
            Some(st) => st.dir * st.travel,
            None => target - reference,
        }
    }

    /// Rebuild the routing field ([`super::RouteParams`]) when it is due, and steer every
    /// active robot by it (one goal) or by its own target's field (per-robot targets).
    #[inline(always)]
    pub(super) fn refresh_route(&mut self, obs: &Observation<'_>) {
        let Some(rp) = self.update_route(obs) else { return };
        for i in 0..self.n {
            let st = if !obs.is_active(i) {
                None
            } else if self.routed_per_robot {
                self.route_per[i].steer_lazy(&rp, self.centres[i])
            } else {
                self.route.steer(&rp, self.centres[i])
            };
            self.routes.push(st);
        }
    }

    /// The part of [`Self::refresh_route`] before the robots are steered: the parameters if
    /// they are to be (some field has a drawn cell), with `routes` cleared.
    pub(super) fn update_route(&mut self, obs: &Observation<'_>) -> Option<super::RouteParams> {
        self.sectors = 0;
        self.routes.clear();
        self.routed_per_robot = false;
        let rp = match &self.params.route {
            Some(rp) if rp.enabled => *rp,
            _ => return None,
        };
        match &obs.targets {
            Targets::Single(goal) => {
                self.sectors = rp.sectors;
                // Visits are where robots have been: the measured poses, not a prediction that
                // runs into the wall ahead.
                let measured = obs.measured_poses();
                let robots = (0..self.n).filter(|&i| obs.is_active(i)).map(|i| measured[i].position);
                let blocking = drawn_points(self.params.detector.clearing.is_some(), self.memory.witnesses());
                let (pts, rev) = (self.memory.points(), self.memory.revision());
                self.route.update(
                    &rp,
                    *goal,
                    obs.workspace,
                    rev,
                    pts,
                    blocking,
                    robots.clone(),
                    robots,
                    false,
                );
                self.route.any_blocked().then_some(rp)
            }
            Targets::PerRobot(targets) => self.update_route_per(obs, rp, targets),
        }
    }

    /// [`Self::update_route`] for per-robot targets ([`super::RouteParams::per_robot`]): one field
    /// per active robot from its own target, over the walls among the gap points.
    fn update_route_per(
        &mut self,
        obs: &Observation<'_>,
        rp: super::RouteParams,
        targets: &[Vector],
    ) -> Option<super::RouteParams> {
        if !rp.per_robot {
            self.route_per.clear();
            return None;
        }
        let measured = obs.measured_poses();
        let active = |i: &usize| obs.is_active(*i);
        // n fields of one grid's size: past `max_cells` in all, the pulls stay straight.
        // The grid is judged before any is built, from what it must cover.
        let mut count = 0usize;
        let (mut lo, mut hi) = (Vector::repeat(Real::MAX), Vector::repeat(Real::MIN));
        for i in (0..self.n).filter(active) {
            count += 1;
            for q in [measured[i].position, targets[i]] {
                lo = lo.inf(&q);
                hi = hi.sup(&q);
            }
        }
        let span = |a: Real, b: Real| ((b - a + 2.0 * rp.margin) / rp.cell) as usize + 2;
        let cells = if count == 0 { 0 } else { span(lo.x, hi.x).saturating_mul(span(lo.y, hi.y)) };
        if cells.saturating_mul(count) > rp.max_cells as usize {
            self.route_per.clear();
            return None;
        }
        self.route_per.resize_with(self.n, RouteMap::default);
        let rev = self.memory.revision();
        if self.route_walls.0 != Some(rev) {
            let blocking = drawn_points(self.params.detector.clearing.is_some(), self.memory.witnesses());
            let pts = self.memory.points();
            super::route::walls(pts, blocking, rp.join, &mut self.route_walls_grid, &mut self.route_walls.1);
            self.route_walls.0 = Some(rev);
        }
        let walls = &self.route_walls.1;
        let robots = (0..self.n).filter(active).map(|i| measured[i].position);
        let mut any = false;
        for i in (0..self.n).filter(active) {
            let own = core::iter::once(measured[i].position);
            let map = &mut self.route_per[i];
            map.update(&rp, targets[i], obs.workspace, rev, walls, |_| true, robots.clone(), own, true);
            // The points may widen a grid past the estimate: checked again as built.
            if map.cells().saturating_mul(count) > rp.max_cells as usize {
                self.route_per.clear();
                return None;
            }
            any |= map.any_blocked();
        }
        self.routed_per_robot = any;
        any.then_some(rp)
    }

    /// The conversion (eq. 15) of every robot's velocity state, in a loop of its own: it
    /// depends on nothing of `integrate` but the velocities, so its divisions pipeline across
    /// robots.
    #[inline(always)]
    fn convert(&mut self, out: &mut [Command]) {
        let p = self.params;
        for (((out_i, &(sn, cs)), &v), det) in
            out.iter_mut().zip(&self.heading_sin_cos).zip(&self.velocity).zip(&mut self.detector_states)
        {
            *out_i = convert_one(&p, sn, cs, v, det);
        }
    }
}

/// Update one robot's circulation state `(handedness, cycles since opposed)` from the f_obs
/// of the last cycle ([`super::CirculationParams`]).
#[inline(always)]
pub(super) fn engage(c: &CirculationParams, state: &mut (i8, u32), f: Vector, to_goal: Vector, hit: bool) {
    if f.dot(&to_goal) < 0.0 {
        if state.0 == 0 {
            if c.on_detection && !hit {
                return;
            }
            // Clockwise tangent (f.y, −f.x): keep it if it leans towards the target.
            let cw_leans = f.y * to_goal.x - f.x * to_goal.y >= 0.0;
            state.0 = if !c.choose_side || cw_leans { 1 } else { -1 };
        }
        state.1 = 0;
    } else if state.0 != 0 {
        state.1 += 1;
        if state.1 >= c.release {
            *state = (0, 0);
        }
    }
}

/// The circulation term of a robot of handedness `s` with obstacle term `f`:
/// `β · max(0, −f̂·ĝ) · R_s(f)`.
#[inline(always)]
pub(super) fn circulation(c: &CirculationParams, s: i8, f: Vector, to_goal: Vector) -> Vector {
    let (nf, ng) = (sqrt(f.norm_squared()), sqrt(to_goal.norm_squared()));
    if s == 0 || nf < 1e-9 || ng < 1e-9 {
        return Vector::zeros();
    }
    let opposing = -f.dot(&to_goal) / (nf * ng);
    if opposing <= 0.0 {
        return Vector::zeros();
    }
    Vector::new(f.y, -f.x) * (c.gain * opposing * Real::from(s))
}

/// One robot's command from its velocity state `v` and heading (sin θ, cos θ), and the
/// command the detector compares the next motion with.
#[inline(always)]
pub(super) fn convert_one(
    p: &super::params::SphParams,
    sn: Real,
    cs: Real,
    v: Vector,
    det: &mut DetectorState,
) -> Command {
    let cmd = p.drive.command_sin_cos(sn, cs, v);
    det.prev_cmd = match p.detector.command {
        DetectorCommand::Saturated => v,
        DetectorCommand::Achieved => cmd.velocity,
    };
    cmd
}

impl SphController {
    /// Whether another robot blocks robot in slot `a` in its commanded direction: an
    /// effective centre within `dist` and within ±60° of `cmd`.
    #[inline(always)]
    pub(super) fn jammed(&self, a: usize, cmd: Vector, dist: Real) -> bool {
        self.neighbour_towards(a, cmd, dist, 0.5)
    }

    /// Whether another robot's effective centre lies within `dist` of slot `a`'s and at an
    /// angle to `dir` whose cosine exceeds `cos_min`.
    #[inline(always)]
    pub(super) fn neighbour_towards(&self, a: usize, cmd: Vector, dist: Real, cos_min: Real) -> bool {
        let n = sqrt(cmd.norm_squared());
        if n < 1e-6 {
            return false;
        }
        let u = cmd / n;
        let s = &self.scratch;
        let pa = Vector::new(s.pos_x[a], s.pos_y[a]);
        let count = s.pos_x.len() as u32;
        let ranges = match self.params.search {
            NeighborSearch::Grid if dist <= self.kernel.cutoff => self.grid.candidate_ranges(&pa),
            _ => [(0, count), (0, 0), (0, 0)],
        };
        ranges.iter().any(|&(lo, hi)| {
            (lo..hi).any(|b| {
                // The neighbour lies along d = q_b − q_a.
                let d = Vector::new(s.pos_x[b as usize], s.pos_y[b as usize]) - pa;
                let r = sqrt(d.norm_squared());
                b as usize != a && r < dist && d.dot(&u) > cos_min * r
            })
        })
    }
}

/// Which memory points the routing fields draw: the gap points (those with a witness) with
/// free-space clearing on, every point without it.
fn drawn_points(clearing: bool, witnesses: &[Option<Vector>]) -> impl Fn(usize) -> bool + Copy + '_ {
    move |k| !clearing || witnesses[k].is_some()
}
