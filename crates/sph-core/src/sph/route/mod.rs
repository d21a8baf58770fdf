//! Extension: routing round the inferred walls ([`RouteParams`]): a distance field from the goal
//! over a coarse grid of what the gap points have revealed, shared by the swarm (one field per
//! robot for per-robot targets).

use alloc::vec::Vec;

use crate::controller::Workspace;
use crate::math::{Real, Vector, sqrt};

mod params;

pub use params::RouteParams;

/// Travel cost of an orthogonal step.
const ORTH: u32 = 5;
/// Travel cost of a diagonal step (≈ 5√2).
const DIAG: u32 = 7;
/// Cost of a cell not reached from the goal.
const UNREACHED: u32 = u32::MAX;

/// Cells round a robot's own within which a way to the goal is looked for when its own cell
/// has none (it is pressed into the blocked rim of a wall): 3 cells, 6 cm at the default cell.
const RIM: i32 = 3;
/// `RouteMap::los`: not yet known, clear, blocked.
const LOS_UNKNOWN: u8 = 0;
const LOS_CLEAR: u8 = 1;
const LOS_BLOCKED: u8 = 2;
/// The 8 neighbour offsets with their costs; the orthogonal ones first.
const STEPS: [(i32, i32, u32); 8] = [
    (1, 0, ORTH),
    (-1, 0, ORTH),
    (0, 1, ORTH),
    (0, -1, ORTH),
    (1, 1, DIAG),
    (1, -1, DIAG),
    (-1, 1, DIAG),
    (-1, -1, DIAG),
];

/// What the field says to one robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Steer {
    /// Unit direction of the pull.
    pub(super) dir: Vector,
    /// Travel cost to the goal along the field, m (an unvisited cell counts `unknown_cost`
    /// times its length).
    pub(super) travel: Real,
    /// Straight distance from the robot to the goal, m.
    pub(super) straight: Real,
    /// Whether every cell after the robot's own up to the aim has been visited
    /// (`yield_on_known_way`).
    pub(super) known: bool,
}

/// The shared distance field of [`RouteParams`].
#[derive(Debug, Clone, Default)]
pub(super) struct RouteMap {
    /// Lower-left corner of cell (0, 0), m.
    origin: Vector,
    /// Cell (0, 0) on the lattice of `cell`-wide cells from the world origin.
    origin_cell: (i32, i32),
    /// Whether a robot's body centre has stood on each cell.
    visited: Vec<bool>,
    /// Whether a visit changed the cost of a cell since the last rebuild.
    dirty: bool,
    /// The grid would be larger than `max_cells`: every pull stays straight.
    disabled: bool,
    /// Cells along x and y.
    nx: usize,
    ny: usize,
    /// Cell side, m.
    cell: Real,
    /// Whether each cell is closed (drawn, and not freed by a visit), row-major.
    blocked: Vec<bool>,
    /// Whether each cell is near a gap point or a join of two, row-major.
    drawn: Vec<bool>,
    /// Travel cost of each cell from the goal (`UNREACHED` if none).
    dist: Vec<u32>,
    /// Whether the straight run from each cell to the goal is clear (`LOS_*`), filled lazily.
    los: Vec<u8>,
    /// The goal's cell.
    goal_cell: (i32, i32),
    /// The goal the field was built for.
    goal: Vector,
    /// The memory revision the field was built for.
    built_rev: Option<u64>,
    /// Cycles since the last rebuild.
    since: u32,
    /// Whether any cell is blocked (otherwise every pull stays straight).
    any_blocked: bool,
    /// Dial's queue.
    buckets: Vec<Vec<u32>>,
    /// Number of rebuilds so far.
    builds: u64,
    /// What the last rebuild drew: the blocking points, m.
    sources: Vec<Vector>,
    /// The drawn sources' cell grid (side `join`), to find the pairs to join.
    joins: crate::grid::CellGrid,
    /// Whether the travel costs of the last rebuild are still to be found (a `lazy` update).
    unsolved: bool,
    /// The steered bodies of the last lazy rebuild, m (the reopening's test).
    watched: Vec<Vector>,
    /// The workspace the field was built for (cells outside it are closed).
    workspace: Option<Workspace>,
    /// The cells whose centres lie in the workspace: `(i_lo, j_lo, i_hi, j_hi)`, inclusive.
    open: (i32, i32, i32, i32),
}

impl RouteMap {
    /// Forget the field.
    pub(super) fn clear(&mut self) {
        *self = RouteMap { buckets: core::mem::take(&mut self.buckets), ..RouteMap::default() };
    }

    /// Whether any cell is blocked (otherwise no robot is routed).
    pub(super) fn any_blocked(&self) -> bool {
        self.any_blocked
    }

    /// Number of rebuilds so far.
    pub(super) fn builds(&self) -> u64 {
        self.builds
    }

    /// Cells of the grid (0 before the first update).
    pub(super) fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Mark the cells under the robots' bodies as visited, and rebuild the field if the points
    /// changed or a visit changed a cell's cost (at most every `refresh` cycles), the goal or
    /// the workspace moved, or the grid had to grow. `points` with `blocking(k)` true are drawn;
    /// `bodies` are the body centres of the active robots; `steered` those of the robots the
    /// field steers (whom it must not shut in, `reopen_when_enclosed`); the field never leaves
    /// `workspace`. A `lazy` field leaves its travel costs to [`RouteMap::steer_lazy`].
    #[allow(clippy::too_many_arguments)]
    pub(super) fn update(
        &mut self,
        p: &RouteParams,
        goal: Vector,
        workspace: Option<Workspace>,
        rev: u64,
        points: &[Vector],
        blocking: impl Fn(usize) -> bool,
        bodies: impl Iterator<Item = Vector> + Clone,
        steered: impl Iterator<Item = Vector>,
        lazy: bool,
    ) {
        if self.disabled {
            return;
        }
        self.since = self.since.saturating_add(1);
        let grew = self.cover(p, core::iter::once(goal).chain(bodies.clone()));
        // A cell is visited once a body centre has come within half a cell of its centre.
        let r2 = 0.25 * self.cell * self.cell;
        for b in bodies.clone() {
            let (bi, bj) = self.index_of(b);
            for j in bj - 1..=bj + 1 {
                for i in bi - 1..=bi + 1 {
                    if let Some(idx) = self.flat(i, j)
                        && !self.visited[idx]
                        && (self.centre(i, j) - b).norm_squared() < r2
                    {
                        self.visited[idx] = true;
                        self.dirty |= p.unknown_cost > 1 || p.visits_open;
                    }
                }
            }
        }
        let stale = (self.built_rev != Some(rev) || self.dirty) && self.since >= p.refresh;
        let moved = self.built_rev.is_some() && (goal != self.goal || workspace != self.workspace);
        if !(stale || moved || grew) || self.disabled {
            return;
        }
        // A rebuild for visits alone keeps the blocked cells and the straight-run tests; the
        // points, or a grown grid (which clears the cells), redraw them.
        let mut sources = core::mem::take(&mut self.sources);
        if self.built_rev != Some(rev) {
            sources.clear();
            sources.extend(points.iter().enumerate().filter(|&(k, _)| blocking(k)).map(|(_, &c)| c));
            self.cover(p, sources.iter().copied());
        }
        if self.disabled {
            self.sources = sources;
            return;
        }
        let redraw = self.built_rev != Some(rev);
        self.since = 0;
        self.dirty = false;
        self.built_rev = Some(rev);
        self.goal = goal;
        self.builds += 1;
        if redraw {
            self.draw(p, &sources);
        }
        let changed = self.close(p, goal);
        self.sources = sources;
        if changed || moved || self.los.len() != self.nx * self.ny {
            self.forget_sight();
        }
        self.workspace = workspace;
        self.open = match workspace {
            // A cell is open when its centre lies in the workspace.
            Some(w) => {
                let lo = |a: Real, o: Real| -floor(0.5 - (a - o) / self.cell) as i32;
                let hi = |b: Real, o: Real| floor((b - o) / self.cell - 0.5) as i32;
                (
                    lo(w.min.x, self.origin.x),
                    lo(w.min.y, self.origin.y),
                    hi(w.max.x, self.origin.x),
                    hi(w.max.y, self.origin.y),
                )
            }
            None => (i32::MIN, i32::MIN, i32::MAX, i32::MAX),
        };
        self.goal_cell = self.index_of(goal);
        if lazy {
            // The reopening's test is the one at this rebuild, whenever the costs are found.
            self.unsolved = true;
            self.watched.clear();
            self.watched.extend(steered);
        } else {
            self.solve_field(p, steered);
        }
    }

    /// The travel costs from the goal, and the reopening of `reopen_when_enclosed` if the
    /// field shuts one of `steered` in.
    fn solve_field(&mut self, p: &RouteParams, steered: impl Iterator<Item = Vector>) {
        self.unsolved = false;
        self.solve(p.unknown_cost);
        if p.reopen_when_enclosed && p.join > 0.0 && self.encloses(steered) {
            let sources = core::mem::take(&mut self.sources);
            self.draw(&RouteParams { join: 0.0, ..*p }, &sources);
            self.sources = sources;
            self.close(p, self.goal);
            self.forget_sight();
            self.solve(p.unknown_cost);
        }
    }

    /// [`RouteMap::steer`] for a field updated `lazy`: the travel costs are found only once a
    /// robot's straight way is blocked, with the reopening's test on the bodies of the last
    /// rebuild. The same answer as an eager field: the reopening only frees cells, so a way
    /// that is clear before it stays clear.
    pub(super) fn steer_lazy(&mut self, p: &RouteParams, q: Vector) -> Option<Steer> {
        if !self.any_blocked {
            return None;
        }
        if let Some(at) = self.unknown_sight(q) {
            self.learn_sight(at);
        }
        let (i, j) = self.cell_of(q)?;
        let at = self.flat(i, j)?;
        if self.los[at] == LOS_CLEAR {
            return None;
        }
        if self.unsolved {
            let watched = core::mem::take(&mut self.watched);
            self.solve_field(p, watched.iter().copied());
            self.watched = watched;
        }
        self.steer(p, q)
    }

    /// Forget every cell's straight-run test (the blocked cells or the grid changed).
    fn forget_sight(&mut self) {
        self.los.clear();
        self.los.resize(self.nx * self.ny, LOS_UNKNOWN);
    }

    /// Whether the field shuts some robot in: no cell within [`RIM`] cells of its body's has
    /// a way to the goal.
    fn encloses(&self, mut bodies: impl Iterator<Item = Vector>) -> bool {
        bodies.any(|b| {
            let (i, j) = self.index_of(b);
            let reached =
                |di: i32, dj: i32| self.flat(i + di, j + dj).is_some_and(|n| self.dist[n] != UNREACHED);
            !(-RIM..=RIM).any(|dj| (-RIM..=RIM).any(|di| reached(di, dj)))
        })
    }

    /// Block the cells of `sources` (the blocking points), joined pairwise within `join`.
    fn draw(&mut self, p: &RouteParams, sources: &[Vector]) {
        self.drawn.clear();
        self.drawn.resize(self.nx * self.ny, false);
        let mut joins = core::mem::take(&mut self.joins);
        if p.join > 0.0 {
            joins.build(sources, p.join, |_| true);
        }
        let order = joins.order();
        for (k, &c) in sources.iter().enumerate() {
            self.draw_segment(p.inflate, c, c);
            if p.join <= 0.0 {
                continue;
            }
            // Each pair once: join k to the later sources within reach.
            for (lo, hi) in joins.candidate_ranges(&c) {
                for &m in &order[lo as usize..hi as usize] {
                    let m = m as usize;
                    if m > k && (sources[m] - c).norm_squared() < p.join * p.join {
                        self.draw_segment(p.inflate, c, sources[m]);
                    }
                }
            }
        }
        self.joins = joins;
    }

    /// Close the drawn cells (but the visited ones, with `visits_open`, and those whose centres
    /// lie within `inflate` of the goal); returns whether any cell changed.
    fn close(&mut self, p: &RouteParams, goal: Vector) -> bool {
        let mut changed = self.blocked.len() != self.drawn.len();
        self.blocked.resize(self.drawn.len(), false);
        let mut any = false;
        let (origin, cell, nx, r2) = (self.origin, self.cell, self.nx.max(1), p.inflate * p.inflate);
        let at_goal = |idx: usize| {
            let c =
                origin + Vector::new(((idx % nx) as Real + 0.5) * cell, ((idx / nx) as Real + 0.5) * cell);
            (c - goal).norm_squared() <= r2
        };
        for (idx, ((b, &d), &v)) in self.blocked.iter_mut().zip(&self.drawn).zip(&self.visited).enumerate() {
            let c = d && !(p.visits_open && v) && !at_goal(idx);
            changed |= *b != c;
            *b = c;
            any |= c;
        }
        self.any_blocked = any;
        changed
    }

    /// Grow the grid (keeping its cells and visits) until every point of `pts` lies at least
    /// half the margin inside it; returns whether it grew. Past `max_cells` the field is
    /// switched off for good.
    fn cover(&mut self, p: &RouteParams, pts: impl Iterator<Item = Vector>) -> bool {
        let cell = p.cell;
        let (mut lo, mut hi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        let half = p.margin * 0.5;
        let mut outside = false;
        for q in pts {
            let inside = self.nx > 0
                && q.x - half >= self.origin.x
                && q.y - half >= self.origin.y
                && q.x + half < self.origin.x + self.nx as Real * cell
                && q.y + half < self.origin.y + self.ny as Real * cell;
            outside |= !inside;
            let (i0, j0) = (floor((q.x - p.margin) / cell) as i32, floor((q.y - p.margin) / cell) as i32);
            let (i1, j1) = (floor((q.x + p.margin) / cell) as i32, floor((q.y + p.margin) / cell) as i32);
            lo = (lo.0.min(i0), lo.1.min(j0));
            hi = (hi.0.max(i1), hi.1.max(j1));
        }
        if !outside {
            return false;
        }
        self.cell = cell;
        if self.nx > 0 {
            let (oi, oj) = self.origin_cell;
            lo = (lo.0.min(oi), lo.1.min(oj));
            hi = (hi.0.max(oi + self.nx as i32 - 1), hi.1.max(oj + self.ny as i32 - 1));
        }
        let (nx, ny) = ((hi.0 - lo.0 + 1) as usize, (hi.1 - lo.1 + 1) as usize);
        if nx.saturating_mul(ny) > p.max_cells as usize {
            self.disabled = true;
            self.any_blocked = false;
            return false;
        }
        let mut visited = alloc::vec![false; nx * ny];
        let (oi, oj) = self.origin_cell;
        for j in 0..self.ny {
            for i in 0..self.nx {
                if self.visited[j * self.nx + i] {
                    let (gi, gj) = ((oi + i as i32 - lo.0) as usize, (oj + j as i32 - lo.1) as usize);
                    visited[gj * nx + gi] = true;
                }
            }
        }
        self.visited = visited;
        (self.origin_cell, self.nx, self.ny) = (lo, nx, ny);
        self.origin = Vector::new(lo.0 as Real * cell, lo.1 as Real * cell);
        self.blocked.clear();
        self.blocked.resize(nx * ny, false);
        self.drawn.clear();
        self.drawn.resize(nx * ny, false);
        self.dist.clear();
        self.dist.resize(nx * ny, UNREACHED);
        self.any_blocked = false;
        self.built_rev = None;
        true
    }

    /// Block every cell whose centre lies within `inflate` of the segment `a`–`b`.
    fn draw_segment(&mut self, inflate: Real, a: Vector, b: Vector) {
        let reach = (inflate / self.cell) as i32 + 1;
        let (ia, ja) = self.index_of(a);
        let (ib, jb) = self.index_of(b);
        let ab = b - a;
        let len2 = ab.norm_squared();
        for j in ja.min(jb) - reach..=ja.max(jb) + reach {
            for i in ia.min(ib) - reach..=ia.max(ib) + reach {
                let Some(idx) = self.flat(i, j) else { continue };
                let c = self.centre(i, j);
                let t = if len2 > 0.0 { ((c - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
                if (c - (a + ab * t)).norm_squared() <= inflate * inflate {
                    self.drawn[idx] = true;
                }
            }
        }
    }

    /// Dijkstra's method from the goal cell with Dial's bucket queue (integer costs ≤ 7).
    fn solve(&mut self, unknown: u32) {
        let buckets = (DIAG * unknown) as usize + 1;
        self.dist.clear();
        self.dist.resize(self.nx * self.ny, UNREACHED);
        self.buckets.resize(buckets, Vec::new());
        self.buckets.iter_mut().for_each(Vec::clear);
        let Some(g) = self.flat(self.goal_cell.0, self.goal_cell.1) else { return };
        self.dist[g] = 0;
        self.buckets[0].push(g as u32);
        let mut pending = 1usize;
        let mut cur: u32 = 0;
        while pending > 0 {
            let b = cur as usize % buckets;
            while let Some(c) = self.buckets[b].pop() {
                pending -= 1;
                let c = c as usize;
                if self.dist[c] != cur {
                    continue;
                }
                let (i, j) = ((c % self.nx) as i32, (c / self.nx) as i32);
                for &(di, dj, cost) in &STEPS {
                    let Some(n) = self.passable(i, j, di, dj) else { continue };
                    let nd = cur + if self.visited[n] { cost } else { cost * unknown };
                    if nd < self.dist[n] {
                        self.dist[n] = nd;
                        self.buckets[nd as usize % buckets].push(n as u32);
                        pending += 1;
                    }
                }
            }
            cur += 1;
        }
    }

    /// The flat index of the neighbour `(i + di, j + dj)` if it is free and, for a diagonal
    /// step, both cells it cuts past are free.
    fn passable(&self, i: i32, j: i32, di: i32, dj: i32) -> Option<usize> {
        let n = self.flat(i + di, j + dj)?;
        let (il, jl, ih, jh) = self.open;
        if self.blocked[n] || !(il..=ih).contains(&(i + di)) || !(jl..=jh).contains(&(j + dj)) {
            return None;
        }
        if di != 0 && dj != 0 {
            let a = self.flat(i + di, j)?;
            let b = self.flat(i, j + dj)?;
            if self.blocked[a] || self.blocked[b] {
                return None;
            }
        }
        Some(n)
    }

    /// The unit direction robot at `q` should be pulled in and its travel distance to the goal,
    /// m; `None` where the straight pull is as short (or the field says nothing).
    pub(super) fn steer(&mut self, p: &RouteParams, q: Vector) -> Option<Steer> {
        if let Some(at) = self.unknown_sight(q) {
            self.learn_sight(at);
        }
        self.steer_seen(p, q)
    }

    /// The cell of `q` if whether its straight way to the goal is clear is not known yet.
    pub(super) fn unknown_sight(&self, q: Vector) -> Option<usize> {
        if !self.any_blocked {
            return None;
        }
        let (i, j) = self.cell_of(q)?;
        self.flat(i, j).filter(|&at| self.los[at] == LOS_UNKNOWN)
    }

    /// Whether the straight way from cell `at` to the goal is clear (the long run of cells
    /// that `steer` tests once per cell and build).
    pub(super) fn sight_of(&self, at: usize) -> bool {
        let (i, j) = ((at % self.nx) as i32, (at / self.nx) as i32);
        self.clear_line(i, j, self.goal_cell.0, self.goal_cell.1)
    }

    /// Record [`RouteMap::sight_of`] for cell `at`.
    pub(super) fn learn_sight(&mut self, at: usize) {
        let c = self.sight_of(at);
        self.set_sight(at, c);
    }

    /// Record that the straight way from cell `at` is `clear` or not.
    pub(super) fn set_sight(&mut self, at: usize, clear: bool) {
        self.los[at] = if clear { LOS_CLEAR } else { LOS_BLOCKED };
    }

    /// [`RouteMap::steer`] once the robot's cell's sight is known (an unknown one is tested here
    /// and not recorded): reads the field only, so robots may be steered in parallel.
    pub(super) fn steer_seen(&self, p: &RouteParams, q: Vector) -> Option<Steer> {
        if !self.any_blocked {
            return None;
        }
        let (i, j) = self.cell_of(q)?;
        let mut at = self.flat(i, j)?;
        let clear = match self.los[at] {
            LOS_CLEAR => true,
            LOS_BLOCKED => false,
            _ => self.sight_of(at),
        };
        if clear {
            return None;
        }
        if self.dist[at] == UNREACHED {
            // Inside a blocked rim (pressed against a wall): start from the best cell nearby.
            let mut best = None;
            for dj in -RIM..=RIM {
                for di in -RIM..=RIM {
                    if let Some(n) = self.flat(i + di, j + dj)
                        && self.dist[n] != UNREACHED
                        && best.is_none_or(|b: usize| self.dist[n] < self.dist[b])
                    {
                        best = Some(n);
                    }
                }
            }
            at = best?;
        }
        let d = self.dist[at];
        // `known`: every cell walked so far beyond the robot's own was visited; `seen`: the
        // farthest cell in sight, and whether the way to it was known.
        let mut known = true;
        let mut seen: Option<(usize, bool)> = None;
        for _ in 0..p.lookahead {
            let (ci, cj) = ((at % self.nx) as i32, (at / self.nx) as i32);
            let mut next = at;
            for &(di, dj, _) in &STEPS {
                if let Some(n) = self.passable(ci, cj, di, dj)
                    && self.dist[n] < self.dist[next]
                {
                    next = n;
                }
            }
            if next == at {
                break;
            }
            at = next;
            known &= self.visited[at];
            if p.aim_in_sight {
                let (ni, nj) = ((at % self.nx) as i32, (at / self.nx) as i32);
                if self.clear_line(i, j, ni, nj) {
                    seen = Some((at, known));
                } else if seen.is_some() {
                    break;
                }
            }
        }
        if let Some((s, k)) = seen {
            (at, known) = (s, k);
        }
        let aim = self.centre((at % self.nx) as i32, (at / self.nx) as i32) - q;
        let len = sqrt(aim.norm_squared());
        if len < 1e-6 {
            return None;
        }
        let straight = sqrt((self.goal - q).norm_squared());
        Some(Steer { dir: aim / len, travel: d as Real / ORTH as Real * self.cell, straight, known })
    }

    /// Whether the straight run of cells from `(i0, j0)` to `(i1, j1)` crosses no blocked
    /// cell (cells off the grid count as free).
    fn clear_line(&self, i0: i32, j0: i32, i1: i32, j1: i32) -> bool {
        let (dx, dy) = ((i1 - i0).abs(), (j1 - j0).abs());
        let (sx, sy) = ((i1 - i0).signum(), (j1 - j0).signum());
        let (mut i, mut j, mut err) = (i0, j0, dx - dy);
        loop {
            if self.flat(i, j).is_some_and(|n| self.blocked[n]) {
                return false;
            }
            if i == i1 && j == j1 {
                return true;
            }
            // A step that moves both ways also checks the two cells it passes between.
            let e2 = 2 * err;
            let (step_x, step_y) = (e2 > -dy, e2 < dx);
            if step_x && step_y {
                let side = |a: i32, b: i32| self.flat(a, b).is_some_and(|n| self.blocked[n]);
                if side(i + sx, j) || side(i, j + sy) {
                    return false;
                }
            }
            if step_x {
                err -= dy;
                i += sx;
            }
            if step_y {
                err += dx;
                j += sy;
            }
        }
    }

    /// The cell of `q`, if it lies on the grid.
    fn cell_of(&self, q: Vector) -> Option<(i32, i32)> {
        let (i, j) = self.index_of(q);
        self.flat(i, j).map(|_| (i, j))
    }

    /// The (unbounded) cell indices of `q`.
    fn index_of(&self, q: Vector) -> (i32, i32) {
        if self.cell <= 0.0 {
            return (-1, -1);
        }
        (floor((q.x - self.origin.x) / self.cell) as i32, floor((q.y - self.origin.y) / self.cell) as i32)
    }

    /// The flat index of cell `(i, j)`, if it lies on the grid.
    fn flat(&self, i: i32, j: i32) -> Option<usize> {
        (i >= 0 && j >= 0 && (i as usize) < self.nx && (j as usize) < self.ny)
            .then(|| j as usize * self.nx + i as usize)
    }

    /// The centre of cell `(i, j)`, m.
    fn centre(&self, i: i32, j: i32) -> Vector {
        self.origin + Vector::new((i as Real + 0.5) * self.cell, (j as Real + 0.5) * self.cell)
    }
}

/// ⌊x⌋ (nalgebra's, which uses libm without std).
fn floor(x: Real) -> Real {
    nalgebra::ComplexField::floor(x)
}

/// The gap points (`blocking(k)`) with another gap point closer than `join`, into `out`: what
/// the per-robot fields draw ([`RouteParams::per_robot`]). `grid` is scratch.
pub(super) fn walls(
    points: &[Vector],
    blocking: impl Fn(usize) -> bool + Copy,
    join: Real,
    grid: &mut crate::grid::CellGrid,
    out: &mut Vec<Vector>,
) {
    out.clear();
    if join <= 0.0 {
        return;
    }
    grid.build(points, join, blocking);
    let order = grid.order();
    for (k, c) in points.iter().enumerate().filter(|&(k, _)| blocking(k)) {
        let near = grid.candidate_ranges(c).into_iter().any(|(lo, hi)| {
            order[lo as usize..hi as usize].iter().any(|&m| {
                let m = m as usize;
                m != k && (points[m] - c).norm_squared() < join * join
            })
        });
        if near {
            out.push(*c);
        }
    }
}
