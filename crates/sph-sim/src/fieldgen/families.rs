//! The field families and the layout they share: what is drawn, in which range, and why.
//!
//! Every length is in metres and every draw comes from one [`SplitMix64`] stream, so a draw is
//! a pure function of the stream's seed. Values are rounded to 0.1 mm (`q`) before they are
//! used, so the TOML text written from them reads back to exactly the same numbers.
//!
//! ## Layout (every family)
//!
//! | value | range | why |
//! |---|---|---|
//! | `robots.count` | 8–30, uniform | the paper's 8 up to a swarm that crowds a small field |
//! | `goal.radius` | [`goal_radius_for`]: 0.15 m up to 15 robots, then growing (0.215 m at 30) | the paper's 0.15 m, widened so an empty disc holds twice the swarm by the goal-capacity rule |
//! | start area | sized by [`start_size_for`]: 1.25 × the area the start-capacity check needs; across/along aspect 1–2 (1–1.3 on diagonals) | the simulator's random placement must succeed, with room to spare |
//! | direction | east, west, north, south (65 %) or a diagonal corner to corner (35 %) | the start and goal are not always left to right |
//! | start margin | 0.02–0.08 m from the wall(s) behind it | — |
//! | goal margin | 0.02–0.10 m between the goal disc and the wall(s) behind it | the whole disc inside the field |
//! | field width, height | 0.6–1.5 m each, the lower bound raised to fit the start area, ≥ 0.30 m (0.15 m on diagonals) of obstacle room and the goal disc | — |
//!
//! Positions of obstacles are drawn in the *travel frame*: `t` along the line from the start
//! area's centre to the goal point (0 at the start centre) and `w` across it (positive to the
//! left when looking at the goal). The obstacle band is `t` from just past the start area to
//! just before the goal disc (`band` in the params).

use core::str::FromStr;

use rapier2d::math::Vector as GVec;
use sph_core::Real;
use sph_core::rng::SplitMix64;

use crate::scenario::{Obstacle, ROBOT_RADIUS, min_goal_radius};

/// The field families of `sph-swarm fields generate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// 1–3 walls across the whole field, each with one or two gaps (slalom when the gaps
    /// alternate sides).
    Walls,
    /// One or two U-pockets (some of them traps with a narrowed mouth), the mouth facing the
    /// start, oblique or sideways.
    Pockets,
    /// Discs, boxes and convex polygons scattered at one of three densities.
    Forest,
    /// A grid maze over the whole field (corridors at least 0.12 m clear).
    Maze,
    /// Two or three elements of the other families (a wall with a gap, a free-standing
    /// barrier, a pocket, a cluster of forest obstacles) in successive bands along the way.
    Mixed,
}

impl Family {
    /// Every family, in the order `all` cycles through them.
    pub const ALL: [Family; 5] =
        [Family::Walls, Family::Pockets, Family::Forest, Family::Maze, Family::Mixed];

    /// The family's name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Family::Walls => "walls",
            Family::Pockets => "pockets",
            Family::Forest => "forest",
            Family::Maze => "maze",
            Family::Mixed => "mixed",
        }
    }

    /// A constant mixed into the family's random stream, so that the same seed draws unrelated
    /// fields in different families.
    pub(crate) fn salt(self) -> u64 {
        match self {
            Family::Walls => 0x57A1_1500,
            Family::Pockets => 0x90C4_E750,
            Family::Forest => 0xF02E_5750,
            Family::Maze => 0x3A2E_0000,
            Family::Mixed => 0x31_8ED0,
        }
    }

    /// Draw one field of this family (not yet checked).
    pub(crate) fn draw(self, rng: &mut SplitMix64) -> Draft {
        let layout = Layout::draw(rng);
        let mut d =
            Draft { layout, obstacles: Vec::new(), params: toml::Table::new(), summary: String::new() };
        match self {
            Family::Walls => walls(rng, &mut d),
            Family::Pockets => pockets(rng, &mut d),
            Family::Forest => forest(rng, &mut d),
            Family::Maze => maze(rng, &mut d),
            Family::Mixed => mixed(rng, &mut d),
        }
        d.layout.record(&mut d.params);
        d
    }
}

impl core::fmt::Display for Family {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The families to draw: one, or `all` (round-robin).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FamilySet {
    /// Every field from this family.
    One(Family),
    /// Field `i` from `Family::ALL[i % 5]`.
    All,
}

impl FamilySet {
    /// The family of field `i` of a call.
    pub fn family_of(self, i: usize) -> Family {
        match self {
            FamilySet::One(f) => f,
            FamilySet::All => Family::ALL[i % Family::ALL.len()],
        }
    }
}

impl FromStr for FamilySet {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "all" {
            return Ok(FamilySet::All);
        }
        Family::ALL.iter().find(|f| f.name() == s).map(|&f| FamilySet::One(f)).ok_or_else(|| {
            let names: Vec<_> = Family::ALL.iter().map(|f| f.name()).collect();
            format!("unknown field family `{s}`: expected one of {} or all", names.join(", "))
        })
    }
}

/// A field as drawn, before validation and the solvability search.
#[derive(Debug, Clone)]
pub(crate) struct Draft {
    pub layout: Layout,
    pub obstacles: Vec<Obstacle>,
    /// What was drawn (`[generated.params]`).
    pub params: toml::Table,
    /// One line for the description.
    pub summary: String,
}

/// Round to 0.1 mm (or 0.1° for angles), so written values read back exactly.
pub(crate) fn q(x: Real) -> Real {
    (x * 1e4).round() / 1e4
}

fn qv(v: GVec) -> [Real; 2] {
    [q(v.x), q(v.y)]
}

/// `f64` of a rounded value, for the params table (so it prints as written).
fn pf(x: Real) -> toml::Value {
    toml::Value::Float((f64::from(x) * 1e4).round() / 1e4)
}

fn pint(x: usize) -> toml::Value {
    toml::Value::Integer(x as i64)
}

fn parr(xs: &[Real]) -> toml::Value {
    toml::Value::Array(xs.iter().map(|&x| pf(x)).collect())
}

fn below(rng: &mut SplitMix64, n: usize) -> usize {
    (rng.next_u64() % n as u64) as usize
}

fn range(rng: &mut SplitMix64, lo: Real, hi: Real) -> Real {
    if hi <= lo { lo } else { rng.uniform(lo, hi) }
}

fn chance(rng: &mut SplitMix64, p: Real) -> bool {
    rng.next_unit() < p
}

fn sign(rng: &mut SplitMix64) -> Real {
    if chance(rng, 0.5) { 1.0 } else { -1.0 }
}

/// Spacing of the start-capacity check (`robots.min_spacing` default), m.
const SPACING: Real = 0.05;
/// Coverage the start-capacity check allows (random sequential placement), see `validate`.
const START_COVERAGE: Real = 0.4;
/// Head-room over the start-capacity check.
const START_HEADROOM: Real = 1.25;

/// Goal radius of a generated field for `count` robots, m: the paper's 0.15 m, or the smallest
/// radius (rounded up to 5 mm) whose empty disc holds `2 × count` robots by the goal-capacity
/// rule ([`crate::scenario::GoalCapacity`]), whichever is larger: 0.15 m up to 15 robots,
/// 0.175 m at 20, 0.215 m at 30. The factor 2 leaves room for obstacles that overlap the disc
/// and for a swarm that keeps the controller's spacing (a hexagonal swarm at the SPH
/// controller's 0.06 m rest spacing fills a disc of 0.17 m radius at 30 robots).
pub fn goal_radius_for(count: usize) -> Real {
    let r = min_goal_radius(2 * count);
    // (less a hair, so that an exact multiple of 5 mm stays itself despite rounding)
    q(((r / 0.005 - 1e-3).ceil() * 0.005).max(0.15))
}

/// Start area for `count` robots, m: `(along, across)` for an across/along `aspect`, with
/// `(along − 2·edge + s)(across − 2·edge + s) = 1.25 · count · (π s²/4) / 0.4`, the area the
/// start-capacity check of `validate` needs (robots at `s` = 0.05 m, 0.0225 m from the edges),
/// with 25 % head-room; rounded up to 5 mm.
pub fn start_size_for(count: usize, aspect: Real) -> (Real, Real) {
    let need =
        START_HEADROOM * count as Real * sph_core::math::PI * 0.25 * SPACING * SPACING / START_COVERAGE;
    let along = (need / aspect).sqrt();
    let across = along * aspect;
    let up = |x: Real| ((x - SPACING + 2.0 * ROBOT_RADIUS) / 0.005).ceil() * 0.005;
    (up(along), up(across))
}

/// Start area, goal and field of one draw.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub count: usize,
    pub width: Real,
    pub height: Real,
    pub start_min: [Real; 2],
    pub start_max: [Real; 2],
    pub goal: [Real; 2],
    pub goal_radius: Real,
    pub direction: &'static str,
}

impl Layout {
    fn draw(rng: &mut SplitMix64) -> Layout {
        let count = 8 + below(rng, 23);
        let goal_radius = goal_radius_for(count);
        let diagonal = chance(rng, 0.35);
        let aspect = if diagonal { range(rng, 1.0, 1.3) } else { range(rng, 1.0, 2.0) };
        let (along, across) = start_size_for(count, aspect);
        let m_s = range(rng, 0.02, 0.08);
        let m_g = range(rng, 0.02, 0.10);
        let room = if diagonal { 0.15 } else { 0.30 };
        let l_min = m_s + along + room + 2.0 * goal_radius + m_g;
        let size = |rng: &mut SplitMix64, lo: Real| q(range(rng, lo.clamp(0.6, 1.5), 1.5));
        // Canonical frame: travel along +x in an `l × b` field; mapped to the direction below.
        let (l, b) = if diagonal {
            let lo = l_min.max(m_s + across + room + 2.0 * goal_radius + m_g);
            (size(rng, lo), size(rng, lo))
        } else {
            (size(rng, l_min), size(rng, (across + 0.04).max(2.0 * goal_radius + 0.04)))
        };
        let (smin, smax, goal) = if diagonal {
            let m_s2 = range(rng, 0.02, 0.08);
            let m_g2 = range(rng, 0.02, 0.10);
            ([m_s, m_s2], [m_s + along, m_s2 + across], [l - m_g - goal_radius, b - m_g2 - goal_radius])
        } else {
            let c = range(rng, 0.02 + 0.5 * across, b - 0.02 - 0.5 * across);
            let gy = range(rng, goal_radius + 0.02, b - goal_radius - 0.02);
            ([m_s, c - 0.5 * across], [m_s + along, c + 0.5 * across], [l - m_g - goal_radius, gy])
        };
        let k = below(rng, 4);
        let (direction, w, h): (&'static str, Real, Real) = match (diagonal, k) {
            (false, 0) => ("east", l, b),
            (false, 1) => ("west", l, b),
            (false, 2) => ("north", b, l),
            (false, _) => ("south", b, l),
            (true, 0) => ("north-east", l, b),
            (true, 1) => ("north-west", l, b),
            (true, 2) => ("south-east", l, b),
            (true, _) => ("south-west", l, b),
        };
        let map = |p: [Real; 2]| -> [Real; 2] {
            match direction {
                "west" | "north-west" => [l - p[0], p[1]],
                "north" => [p[1], p[0]],
                "south" => [p[1], l - p[0]],
                "south-east" => [p[0], b - p[1]],
                "south-west" => [l - p[0], b - p[1]],
                _ => p,
            }
        };
        let (a, c) = (map(smin), map(smax));
        Layout {
            count,
            width: w,
            height: h,
            start_min: [q(a[0].min(c[0])), q(a[1].min(c[1]))],
            start_max: [q(a[0].max(c[0])), q(a[1].max(c[1]))],
            goal: [q(map(goal)[0]), q(map(goal)[1])],
            goal_radius,
            direction,
        }
    }

    fn record(&self, params: &mut toml::Table) {
        params.insert("direction".into(), toml::Value::String(self.direction.into()));
        let d = self.g() - self.s();
        params.insert("direction_deg".into(), pf(q(d.y.atan2(d.x).to_degrees())));
        params.insert("straight_m".into(), pf(q(d.length())));
        let (t0, t1) = self.band();
        params.insert("band".into(), parr(&[q(t0), q(t1)]));
    }

    /// The start area's centre.
    pub fn s(&self) -> GVec {
        GVec::new(
            0.5 * (self.start_min[0] + self.start_max[0]),
            0.5 * (self.start_min[1] + self.start_max[1]),
        )
    }

    pub fn g(&self) -> GVec {
        GVec::new(self.goal[0], self.goal[1])
    }

    /// Unit vector from the start centre to the goal.
    fn u(&self) -> GVec {
        (self.g() - self.s()).normalize_or_zero()
    }

    /// Unit vector across (to the left of) the travel direction.
    fn v(&self) -> GVec {
        self.u().perp()
    }

    /// The point at `t` along and `w` across the travel line.
    fn at(&self, t: Real, w: Real) -> GVec {
        self.s() + self.u() * t + self.v() * w
    }

    /// How far the start area reaches along the travel direction from its centre.
    fn start_extent(&self) -> Real {
        let u = self.u();
        0.5 * (self.start_max[0] - self.start_min[0]) * u.x.abs()
            + 0.5 * (self.start_max[1] - self.start_min[1]) * u.y.abs()
    }

    /// The obstacle band `[t0, t1]` along the travel line: 0.04 m past the start area to
    /// 0.03 m before the goal disc.
    fn band(&self) -> (Real, Real) {
        let dist = (self.g() - self.s()).length();
        (self.start_extent() + 0.04, dist - self.goal_radius - 0.03)
    }

    /// The interval of `w` for which `at(t, w)` is inside the field.
    fn across_field(&self, t: Real) -> (Real, Real) {
        let p = self.at(t, 0.0);
        let v = self.v();
        let mut lo = Real::NEG_INFINITY;
        let mut hi = Real::INFINITY;
        for (pc, vc, max) in [(p.x, v.x, self.width), (p.y, v.y, self.height)] {
            if vc.abs() < 1e-6 {
                continue;
            }
            let (a, b) = ((0.0 - pc) / vc, (max - pc) / vc);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
        (lo, hi)
    }

    /// Whether every vertex of a chain or polygon (the centre of a disc or box) lies in the
    /// field.
    fn contains(&self, o: &Obstacle) -> bool {
        let inside = |p: &[Real; 2]| p[0] >= 0.0 && p[1] >= 0.0 && p[0] <= self.width && p[1] <= self.height;
        match o {
            Obstacle::Chain { points, .. } | Obstacle::Polygon { points } => points.iter().all(inside),
            Obstacle::Circle { centre, .. } | Obstacle::Box { centre, .. } => inside(centre),
        }
    }

    /// Whether a disc at `c` of radius `rho` keeps `gap` from the start area and leaves the goal
    /// point `goal_gap` clear.
    fn clear_of_start_and_goal(&self, c: GVec, rho: Real, gap: Real, goal_gap: Real) -> bool {
        let dx = (self.start_min[0] - c.x).max(c.x - self.start_max[0]).max(0.0);
        let dy = (self.start_min[1] - c.y).max(c.y - self.start_max[1]).max(0.0);
        (dx * dx + dy * dy).sqrt() > rho + gap && (c - self.g()).length() > rho + goal_gap
    }
}

/// A straight wall from `a` to `b`, `th` thick, as a box.
fn wall(a: GVec, b: GVec, th: Real) -> Obstacle {
    let d = b - a;
    Obstacle::Box {
        centre: qv((a + b) * 0.5),
        size: [q(d.length()), q(th)],
        angle_deg: q(d.y.atan2(d.x).to_degrees()),
    }
}

/// Wall pieces across the field at `t`, leaving `gaps` (`(offset, width)` in `w`) open; each
/// piece reaches 0.03 m past the field's edge so oblique walls close against it.
fn wall_with_gaps(d: &Layout, t: Real, th: Real, gaps: &[(Real, Real)]) -> Vec<Obstacle> {
    let (lo, hi) = d.across_field(t);
    let mut cuts: Vec<(Real, Real)> = gaps.iter().map(|&(o, g)| (o - 0.5 * g, o + 0.5 * g)).collect();
    cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    let mut from = lo - 0.03;
    for (a, b) in cuts {
        if a - from > 0.005 {
            out.push(wall(d.at(t, from), d.at(t, a), th));
        }
        from = from.max(b);
    }
    if hi + 0.03 - from > 0.005 {
        out.push(wall(d.at(t, from), d.at(t, hi + 0.03), th));
    }
    out
}

/// Family `walls`: 1–3 walls across the field, perpendicular to the travel line.
///
/// | param | range | why |
/// |---|---|---|
/// | `walls` | 1–3 | one barricade up to a slalom |
/// | `thickness` | 0.015–0.03 m | thin enough to leave room, thick enough not to tunnel |
/// | `gap_width` | 0.08–0.25 m per gap | from under two cap diameters (a tight squeeze) to a wide door |
/// | `gaps` | 1 per wall, 2 with probability 0.25 (not in a slalom) | — |
/// | `slalom` | with 2–3 walls, probability 0.5: gaps alternate sides, 35–85 % of the way out | the swarm has to turn at each wall |
/// | `gap_offset` | anywhere across the field (slalom: as above) | gaps on and off the straight line |
/// | `wall_t` | evenly spread over the obstacle band, ±15 % of the spacing | — |
fn walls(rng: &mut SplitMix64, d: &mut Draft) {
    let (t0, t1) = d.layout.band();
    let mut k = 1 + below(rng, 3);
    while k > 1 && (t1 - t0) / (k as Real + 1.0) < 0.09 {
        k -= 1;
    }
    let th = q(range(rng, 0.015, 0.03));
    let slalom = k >= 2 && chance(rng, 0.5);
    let first = sign(rng);
    let spacing = (t1 - t0) / (k as Real + 1.0);
    let (mut ts, mut widths, mut offsets) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..k {
        let t = t0 + spacing * (i as Real + 1.0) + range(rng, -0.15, 0.15) * spacing;
        let t = q(t.clamp(t0 + 0.5 * th, (t1 - 0.5 * th).max(t0 + 0.5 * th)));
        let (lo, hi) = d.layout.across_field(t);
        let n_gaps = if !slalom && chance(rng, 0.25) { 2 } else { 1 };
        let mut gaps = Vec::new();
        for _ in 0..n_gaps {
            let g = q(range(rng, 0.08, 0.25));
            let o = if slalom {
                let side = if i % 2 == 0 { first } else { -first };
                let reach = if side > 0.0 { hi } else { -lo };
                side * range(rng, 0.35, 0.85) * (reach - 0.5 * g).max(0.0)
            } else {
                range(rng, lo + 0.5 * g, hi - 0.5 * g)
            };
            gaps.push((q(o), g));
            widths.push(g);
            offsets.push(q(o));
        }
        d.obstacles.extend(wall_with_gaps(&d.layout, t, th, &gaps));
        ts.push(t);
    }
    let p = &mut d.params;
    p.insert("walls".into(), pint(k));
    p.insert("thickness".into(), pf(th));
    p.insert("slalom".into(), toml::Value::Boolean(slalom));
    p.insert("wall_t".into(), parr(&ts));
    p.insert("gap_width".into(), parr(&widths));
    p.insert("gap_offset".into(), parr(&offsets));
    d.summary = format!(
        "{k} wall{} with gaps{}",
        if k > 1 { "s" } else { "" },
        if slalom { " (slalom)" } else { "" }
    );
}

/// How a pocket's mouth is turned, relative to facing the start.
fn mouth(rng: &mut SplitMix64) -> (&'static str, Real) {
    let x = rng.next_unit();
    if x < 0.5 {
        ("facing", range(rng, -10.0, 10.0))
    } else if x < 0.8 {
        ("oblique", sign(rng) * range(rng, 30.0, 60.0))
    } else {
        ("sideways", sign(rng) * range(rng, 80.0, 100.0))
    }
}

/// A U-pocket (chain) with interior `width` × `depth`, its mouth towards `dir`, centred at
/// `c`; `lip` > 0 narrows the mouth from both sides (a trap).
fn pocket(c: GVec, dir: GVec, width: Real, depth: Real, th: Real, lip: Real) -> Obstacle {
    let a = dir.normalize_or_zero();
    let b = a.perp();
    let (hw, hd) = (0.5 * width + 0.5 * th, 0.5 * depth);
    let mut pts = Vec::new();
    if lip > 0.0 {
        pts.push(c + a * hd + b * (hw - lip));
    }
    pts.push(c + a * hd + b * hw);
    pts.push(c - a * (hd + 0.5 * th) + b * hw);
    pts.push(c - a * (hd + 0.5 * th) - b * hw);
    pts.push(c + a * hd - b * hw);
    if lip > 0.0 {
        pts.push(c + a * hd - b * (hw - lip));
    }
    Obstacle::Chain { points: pts.into_iter().map(qv).collect(), thickness: q(th), closed: false }
}

/// Where a pocket goes across the travel line.
#[derive(Clone, Copy)]
enum Across {
    /// At this `w`.
    At(Real),
    /// Within ±0.3 × its half width of the line, so the line runs into its interior.
    OnLine,
}

/// Draw one pocket at `t` along the travel frame; its params go into a table.
fn draw_pocket(
    rng: &mut SplitMix64,
    d: &Layout,
    t: Real,
    across: Across,
    scale: Real,
) -> (Obstacle, toml::Table) {
    let (kind, angle) = mouth(rng);
    let width = q(range(rng, 0.15, 0.45) * scale);
    let depth = q(range(rng, 0.10, 0.30) * scale);
    let th = q(range(rng, 0.015, 0.03));
    let trap = width > 0.2 && chance(rng, 0.3);
    let lip = if trap { q(range(rng, 0.03, 0.5 * (width - 0.12))) } else { 0.0 };
    let w = q(match across {
        Across::At(w) => w,
        Across::OnLine => range(rng, -0.3, 0.3) * 0.5 * width,
    });
    // Facing the start: the mouth points back along −u; rotated by `angle`.
    let (s, c) = angle.to_radians().sin_cos();
    let back = -d.u();
    let dir = GVec::new(back.x * c - back.y * s, back.x * s + back.y * c);
    let ob = pocket(d.at(t, w), dir, width, depth, th, lip);
    let mut p = toml::Table::new();
    p.insert("mouth".into(), toml::Value::String(kind.into()));
    p.insert("mouth_angle_deg".into(), pf(q(angle)));
    p.insert("width".into(), pf(width));
    p.insert("depth".into(), pf(depth));
    p.insert("thickness".into(), pf(th));
    p.insert("trap".into(), toml::Value::Boolean(trap));
    p.insert("lip".into(), pf(lip));
    p.insert("at".into(), parr(&[q(t), w]));
    (ob, p)
}

/// Family `pockets`: one U-pocket on the travel line, sometimes a second one beside it.
///
/// | param | range | why |
/// |---|---|---|
/// | `mouth` | `facing` (50 %, ±10°), `oblique` (30 %, ±30–60°), `sideways` (20 %, ±80–100°) | the paper's pocket faces the start; turned mouths trap less, or only part of the swarm |
/// | `width` | 0.15–0.45 m (interior; × 0.7 for the second) | from a narrow slot to wider than the paper's 0.42 m |
/// | `depth` | 0.10–0.30 m (× 0.7 for the second) | around the paper's 0.22 m |
/// | `trap`, `lip` | wider than 0.2 m: probability 0.3, lips of 0.03 m up to narrowing the mouth to 0.12 m | a bottle: easy in, hard out |
/// | `at` | `(t, w)`: mid-band ± 20 %, `w` within ±0.3 × half the width; the second (probability 0.35) 0.15–0.35 m beside the first, wholly inside the field (5 tries, else none) | the line runs into the first pocket's interior |
/// | `thickness` | 0.015–0.03 m | — |
fn pockets(rng: &mut SplitMix64, d: &mut Draft) {
    let (t0, t1) = d.layout.band();
    let n = if chance(rng, 0.35) { 2 } else { 1 };
    let mut tables = Vec::new();
    let t = 0.5 * (t0 + t1) + range(rng, -0.2, 0.2) * (t1 - t0);
    let (ob, p) = draw_pocket(rng, &d.layout, t, Across::OnLine, 1.0);
    let half = p.get("width").and_then(toml::Value::as_float).unwrap_or(0.3) as Real * 0.5;
    d.obstacles.push(ob);
    tables.push(toml::Value::Table(p));
    if n == 2 {
        // A smaller one beside the first, 0.15–0.35 m past its side, on either side; up to 5
        // tries to find a place with the whole pocket inside the field, else none.
        for _ in 0..5 {
            let t2 = range(rng, t0, t1);
            let w2 = sign(rng) * (half + range(rng, 0.15, 0.35));
            let (ob, p) = draw_pocket(rng, &d.layout, t2, Across::At(w2), 0.7);
            if d.layout.contains(&ob) {
                d.obstacles.push(ob);
                tables.push(toml::Value::Table(p));
                break;
            }
        }
    }
    let n = tables.len();
    d.params.insert("pockets".into(), toml::Value::Array(tables));
    d.summary = format!("{n} U-pocket{}", if n > 1 { "s" } else { "" });
}

/// One forest obstacle (disc, box or convex polygon) of typical radius `rho` at `c`; returns it
/// and its bounding radius.
fn tree(rng: &mut SplitMix64, kind: usize, c: GVec, rho: Real) -> (Obstacle, Real) {
    match kind {
        0 => (Obstacle::Circle { centre: qv(c), radius: q(rho) }, q(rho)),
        1 => {
            let a = range(rng, 0.5, 2.0).sqrt();
            let (w, h) = (q(2.0 * rho * a), q(2.0 * rho / a));
            let ob = Obstacle::Box { centre: qv(c), size: [w, h], angle_deg: q(range(rng, 0.0, 180.0)) };
            (ob, 0.5 * (w * w + h * h).sqrt())
        }
        _ => {
            let n = 3 + below(rng, 5);
            let (ax, ay) = (rho * range(rng, 0.7, 1.3), rho * range(rng, 0.7, 1.3));
            let rot = range(rng, 0.0, core::f32::consts::TAU);
            let step = core::f32::consts::TAU / n as Real;
            let pts = (0..n)
                .map(|k| {
                    // Points of an ellipse in angular order: always a convex polygon.
                    let th = k as Real * step + range(rng, -0.35, 0.35) * step;
                    let (x, y) = (ax * th.cos(), ay * th.sin());
                    let (s, co) = rot.sin_cos();
                    qv(c + GVec::new(x * co - y * s, x * s + y * co))
                })
                .collect();
            (Obstacle::Polygon { points: pts }, ax.max(ay) + 0.001)
        }
    }
}

/// Scatter forest obstacles over `area` (a predicate on centres, inside the field) until
/// `coverage` of `area_m2` is covered or 600 tries; returns the counts per kind.
fn scatter(
    rng: &mut SplitMix64,
    d: &mut Draft,
    coverage: Real,
    area_m2: Real,
    scale: Real,
    weights: [Real; 3],
    sample: &dyn Fn(&mut SplitMix64) -> GVec,
) -> ([usize; 3], Real) {
    let mut covered = 0.0;
    let mut counts = [0usize; 3];
    let total: Real = weights.iter().sum();
    for _ in 0..600 {
        if covered >= coverage * area_m2 {
            break;
        }
        let x = rng.next_unit() * total;
        let kind = if x < weights[0] {
            0
        } else if x < weights[0] + weights[1] {
            1
        } else {
            2
        };
        let rho = scale * range(rng, 0.5, 1.5);
        let c = sample(rng);
        let (ob, bound) = tree(rng, kind, c, rho);
        let goal_gap = (0.5 * d.layout.goal_radius).max(ROBOT_RADIUS + 0.02);
        if !d.layout.clear_of_start_and_goal(c, bound, 0.03, goal_gap) {
            continue;
        }
        covered += area_of(&ob);
        counts[kind] += 1;
        d.obstacles.push(ob);
    }
    (counts, covered / area_m2.max(1e-9))
}

fn area_of(o: &Obstacle) -> Real {
    match o {
        Obstacle::Circle { radius, .. } => sph_core::math::PI * radius * radius,
        Obstacle::Box { size, .. } => size[0] * size[1],
        Obstacle::Polygon { points } => {
            let n = points.len();
            0.5 * (0..n)
                .map(|k| {
                    let (a, b) = (points[k], points[(k + 1) % n]);
                    a[0] * b[1] - a[1] * b[0]
                })
                .sum::<Real>()
                .abs()
        }
        Obstacle::Chain { .. } => 0.0,
    }
}

/// Family `forest`: discs, boxes and convex polygons scattered over the field.
///
/// | param | range | why |
/// |---|---|---|
/// | `density` | `sparse` 0.06, `medium` 0.12, `dense` 0.20 of the field's area covered (target) | from a few pillars to a thicket that blocks most straight lines |
/// | `scale` | 0.02–0.07 m typical radius; each obstacle 0.5–1.5 × it | the paper's 0.02 m pillars up to boulders |
/// | `weights` | disc/box/polygon mix, each 0–1 | some forests all pillars, some all boxes |
/// | counts | `discs`, `boxes`, `polygons`, and the `coverage` reached | — |
///
/// Obstacles keep 0.03 m from the start area and leave the goal point clear by half the goal
/// radius (they may overlap the rest of the goal disc).
fn forest(rng: &mut SplitMix64, d: &mut Draft) {
    let levels = [("sparse", 0.06), ("medium", 0.12), ("dense", 0.20)];
    let (name, coverage) = levels[below(rng, 3)];
    let scale = q(range(rng, 0.02, 0.07));
    let weights = [q(range(rng, 0.0, 1.0)), q(range(rng, 0.0, 1.0)), q(range(rng, 0.0, 1.0))];
    let weights = if weights.iter().sum::<Real>() < 0.1 { [1.0, 1.0, 1.0] } else { weights };
    let (w, h) = (d.layout.width, d.layout.height);
    let (counts, reached) = scatter(rng, d, coverage, w * h, scale, weights, &|r| {
        GVec::new(r.uniform(0.0, w), r.uniform(0.0, h))
    });
    let p = &mut d.params;
    p.insert("density".into(), toml::Value::String(name.into()));
    p.insert("coverage_target".into(), pf(coverage));
    p.insert("coverage".into(), pf(q(reached)));
    p.insert("scale".into(), pf(scale));
    p.insert("weights".into(), parr(&weights));
    p.insert("discs".into(), pint(counts[0]));
    p.insert("boxes".into(), pint(counts[1]));
    p.insert("polygons".into(), pint(counts[2]));
    d.summary = format!("{name} forest of {} obstacles", counts.iter().sum::<usize>());
}

/// Family `maze`: a grid maze over the whole field.
///
/// | param | range | why |
/// |---|---|---|
/// | `thickness` | 0.015–0.025 m | — |
/// | `cell` | drawn 0.12 m + thickness … 0.26 m, then stretched so whole cells fill the field (`cell_size` = [x, y]) | corridors at least 0.12 m clear (2.7 cap diameters) |
/// | `cols`, `rows` | what fits (at least 2 × 2) | — |
/// | `braid` | 0–0.3: that fraction of the walls left by the spanning tree is removed again | 0 is a perfect maze (one way), more makes loops |
/// | `cleared` | walls removed because they touch the start area (grown by 0.03 m) or come within half the goal radius of the goal point | the start area must be free; the goal reachable |
///
/// The maze is a spanning tree of the cell grid drawn by a randomised depth-first search, so
/// every cell is reachable; removing walls only adds ways.
fn maze(rng: &mut SplitMix64, d: &mut Draft) {
    let th = q(range(rng, 0.015, 0.025));
    let c = range(rng, 0.12 + th, 0.26);
    let (w, h) = (d.layout.width, d.layout.height);
    let cols = ((w / c).floor() as usize).max(2);
    let rows = ((h / c).floor() as usize).max(2);
    let (cw, ch) = (w / cols as Real, h / rows as Real);
    // Walls: vertical v[j][i] between cells (i-1, j) and (i, j) for i in 1..cols; horizontal
    // hz[j][i] between (i, j-1) and (i, j) for j in 1..rows.
    let mut vert = vec![vec![true; cols + 1]; rows];
    let mut horz = vec![vec![true; cols]; rows + 1];
    let mut seen = vec![false; cols * rows];
    let start = below(rng, cols * rows);
    let mut stack = vec![start];
    seen[start] = true;
    while let Some(&cell) = stack.last() {
        let (i, j) = (cell % cols, cell / cols);
        let mut next = Vec::with_capacity(4);
        if i > 0 && !seen[cell - 1] {
            next.push((cell - 1, 0));
        }
        if i + 1 < cols && !seen[cell + 1] {
            next.push((cell + 1, 1));
        }
        if j > 0 && !seen[cell - cols] {
            next.push((cell - cols, 2));
        }
        if j + 1 < rows && !seen[cell + cols] {
            next.push((cell + cols, 3));
        }
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (n, side) = next[below(rng, next.len())];
        match side {
            0 => vert[j][i] = false,
            1 => vert[j][i + 1] = false,
            2 => horz[j][i] = false,
            _ => horz[j + 1][i] = false,
        }
        seen[n] = true;
        stack.push(n);
    }
    let braid = q(range(rng, 0.0, 0.3));
    for row in vert.iter_mut() {
        for x in row.iter_mut().take(cols).skip(1) {
            if *x && chance(rng, braid) {
                *x = false;
            }
        }
    }
    for row in horz.iter_mut().take(rows).skip(1) {
        for x in row.iter_mut() {
            if *x && chance(rng, braid) {
                *x = false;
            }
        }
    }
    // Clear the start area and the goal point; a segment is tested by points along it.
    let lay = d.layout.clone();
    let goal_gap = 0.5 * lay.goal_radius;
    let keep = |a: GVec, b: GVec| -> bool {
        (0..=20).all(|k| {
            let p = a + (b - a) * (k as Real / 20.0);
            lay.clear_of_start_and_goal(p, 0.5 * th, 0.03, goal_gap)
        })
    };
    let mut cleared = 0usize;
    for (j, row) in vert.iter_mut().enumerate() {
        for (i, x) in row.iter_mut().enumerate().take(cols).skip(1) {
            let xx = i as Real * cw;
            if *x && !keep(GVec::new(xx, j as Real * ch), GVec::new(xx, (j + 1) as Real * ch)) {
                *x = false;
                cleared += 1;
            }
        }
    }
    for (j, row) in horz.iter_mut().enumerate().take(rows).skip(1) {
        for (i, x) in row.iter_mut().enumerate() {
            let yy = j as Real * ch;
            if *x && !keep(GVec::new(i as Real * cw, yy), GVec::new((i + 1) as Real * cw, yy)) {
                *x = false;
                cleared += 1;
            }
        }
    }
    // Merge runs of walls on one grid line into one box each, reaching th/2 past both ends.
    let mut boxes = 0usize;
    for i in 1..cols {
        let xx = i as Real * cw;
        for (j0, j1) in runs(vert.iter().map(|row| row[i])) {
            let (a, b) = (j0 as Real * ch - 0.5 * th, j1 as Real * ch + 0.5 * th);
            d.obstacles.push(wall(GVec::new(xx, a), GVec::new(xx, b), th));
            boxes += 1;
        }
    }
    for (j, row) in horz.iter().enumerate().take(rows).skip(1) {
        let yy = j as Real * ch;
        for (i0, i1) in runs(row.iter().copied()) {
            let (a, b) = (i0 as Real * cw - 0.5 * th, i1 as Real * cw + 0.5 * th);
            d.obstacles.push(wall(GVec::new(a, yy), GVec::new(b, yy), th));
            boxes += 1;
        }
    }
    let p = &mut d.params;
    p.insert("thickness".into(), pf(th));
    p.insert("cell_size".into(), parr(&[q(cw), q(ch)]));
    p.insert("cols".into(), pint(cols));
    p.insert("rows".into(), pint(rows));
    p.insert("braid".into(), pf(braid));
    p.insert("cleared".into(), pint(cleared));
    p.insert("wall_boxes".into(), pint(boxes));
    d.summary = format!("{cols} × {rows} grid maze");
}

/// The runs of `true` in `flags`, as half-open index ranges `(start, end)`.
fn runs(flags: impl Iterator<Item = bool>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut from = None;
    let mut n = 0;
    for (k, f) in flags.enumerate() {
        match (f, from) {
            (true, None) => from = Some(k),
            (false, Some(a)) => {
                out.push((a, k));
                from = None;
            }
            _ => {}
        }
        n = k + 1;
    }
    if let Some(a) = from {
        out.push((a, n));
    }
    out
}

/// Family `mixed`: 2–3 elements in successive bands along the travel line.
///
/// | element | what | ranges |
/// |---|---|---|
/// | `wall` | a wall across the field with one gap | as `walls` |
/// | `barrier` | a free-standing wall across the line, not reaching the field's edges | length 0.2–0.6 m, centre ±0.1 m off the line, tilted ±30° |
/// | `pocket` | a U-pocket | as `pockets` (scale 0.8) |
/// | `cluster` | forest obstacles around the line in the band | 4–10 tries, scale 0.02–0.05 m, coverage target 0.15 of the band |
///
/// The params list the elements in order (`elements`) with each one's table.
fn mixed(rng: &mut SplitMix64, d: &mut Draft) {
    let (t0, t1) = d.layout.band();
    let k = if chance(rng, 0.5) { 2 } else { 3 };
    let kinds = ["wall", "barrier", "pocket", "cluster"];
    let mut names = Vec::new();
    let mut tables = Vec::new();
    let span = (t1 - t0) / k as Real;
    for e in 0..k {
        let kind = kinds[below(rng, kinds.len())];
        let (a, b) = (t0 + e as Real * span, t0 + (e + 1) as Real * span);
        let t = q(0.5 * (a + b));
        let mut p = toml::Table::new();
        p.insert("kind".into(), toml::Value::String(kind.into()));
        match kind {
            "wall" => {
                let th = q(range(rng, 0.015, 0.03));
                let (lo, hi) = d.layout.across_field(t);
                let g = q(range(rng, 0.08, 0.25));
                let o = q(range(rng, lo + 0.5 * g, hi - 0.5 * g));
                d.obstacles.extend(wall_with_gaps(&d.layout, t, th, &[(o, g)]));
                p.insert("t".into(), pf(t));
                p.insert("thickness".into(), pf(th));
                p.insert("gap_width".into(), pf(g));
                p.insert("gap_offset".into(), pf(o));
            }
            "barrier" => {
                let len = q(range(rng, 0.2, 0.6));
                let off = q(range(rng, -0.1, 0.1));
                let tilt = q(range(rng, -30.0, 30.0));
                let th = q(range(rng, 0.015, 0.03));
                let c = d.layout.at(t, off);
                let (s, co) = tilt.to_radians().sin_cos();
                let v = d.layout.v();
                let dir = GVec::new(v.x * co - v.y * s, v.x * s + v.y * co);
                d.obstacles.push(wall(c - dir * (0.5 * len), c + dir * (0.5 * len), th));
                p.insert("t".into(), pf(t));
                p.insert("length".into(), pf(len));
                p.insert("offset".into(), pf(off));
                p.insert("tilt_deg".into(), pf(tilt));
                p.insert("thickness".into(), pf(th));
            }
            "pocket" => {
                let (ob, pt) = draw_pocket(rng, &d.layout, t, Across::OnLine, 0.8);
                d.obstacles.push(ob);
                p.extend(pt);
            }
            _ => {
                let scale = q(range(rng, 0.02, 0.05));
                let half_w = 0.3;
                let lay = d.layout.clone();
                let (counts, reached) =
                    scatter(rng, d, 0.15, (b - a) * 2.0 * half_w, scale, [1.0, 1.0, 1.0], &|r| {
                        lay.at(r.uniform(a, b), r.uniform(-half_w, half_w))
                    });
                p.insert("t".into(), parr(&[q(a), q(b)]));
                p.insert("scale".into(), pf(scale));
                p.insert("obstacles".into(), pint(counts.iter().sum()));
                p.insert("coverage".into(), pf(q(reached)));
            }
        }
        names.push(toml::Value::String(kind.into()));
        tables.push(toml::Value::Table(p));
    }
    d.params.insert("elements".into(), toml::Value::Array(names.clone()));
    d.params.insert("element".into(), toml::Value::Array(tables));
    let list: Vec<_> = names.iter().filter_map(|n| n.as_str()).collect();
    d.summary = format!("mixed: {}", list.join(", "));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_of_walls() {
        let r = |v: &[bool]| runs(v.iter().copied());
        assert_eq!(r(&[true, true, false, true]), vec![(0, 2), (3, 4)]);
        assert_eq!(r(&[false, false]), vec![]);
        assert_eq!(r(&[true]), vec![(0, 1)]);
    }

    #[test]
    fn goal_radius_and_start_size_rules() {
        assert_eq!(goal_radius_for(8), 0.15);
        assert_eq!(goal_radius_for(15), 0.15);
        assert_eq!(goal_radius_for(20), 0.175);
        assert_eq!(goal_radius_for(30), 0.215);
        // The start area holds the count by validate's rule, with the head-room.
        for count in [8, 19, 30] {
            for aspect in [1.0, 1.5, 2.0] {
                let (along, across) = start_size_for(count, aspect);
                let (uw, uh) = (along - 2.0 * ROBOT_RADIUS, across - 2.0 * ROBOT_RADIUS);
                let rsa = START_COVERAGE * (uw + SPACING) * (uh + SPACING)
                    / (sph_core::math::PI * 0.25 * SPACING * SPACING);
                assert!(rsa >= 1.2 * count as Real, "{count} {aspect}: {rsa}");
            }
        }
    }

    #[test]
    fn family_names_round_trip() {
        for f in Family::ALL {
            assert_eq!(f.name().parse::<FamilySet>(), Ok(FamilySet::One(f)));
        }
        assert_eq!(FamilySet::All.family_of(7), Family::Forest);
        assert_eq!(q(0.123_456), 0.1235);
    }
}
