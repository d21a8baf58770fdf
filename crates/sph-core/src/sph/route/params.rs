//! The parameters of routing ([`RouteParams`]), their defaults and their validation.

use crate::error::{CoreError, check};
use crate::math::Real;

/// Extension: route the goal pull round the walls the swarm has found (one goal only).
///
/// **What.** The swarm shares a grid of side `cell` over the goal, the robots and the points:
/// - *blocked*: every cell whose centre lies within `inflate` of a gap point (a point with a
///   witness, [`crate::detector::ClearingParams`]; every point without clearing), or of the
///   segment joining two gap points less than `join` apart;
/// - *visited*: every cell whose centre a robot's body centre has come within half a cell of;
/// - unknown space is free, but a step onto a cell no robot has visited costs `unknown_cost`
///   times more, so the field prefers the ways robots have taken.
///
/// The travel cost from the goal to every cell is found by Dijkstra's method over the
/// 8-connected grid (orthogonal step 5, diagonal 7, no corner cutting), rebuilt when the points
/// or the visited cells changed, at most every `refresh` cycles. A robot whose
/// straight run of cells to the goal crosses a blocked cell is *routed*: its eq. 7 pull aims at
/// the cell `lookahead` steps down the field, with the magnitude eq. 7 gives at its travel
/// cost (in metres; an unvisited cell counts `unknown_cost` times its length). A routed robot
/// whose travel cost exceeds `cohesion_detour` times its straight distance loses its negative
/// pressure (`no_cohesion_when_routed`): a way round a pillar the swarm has taken keeps it, a
/// way out through space no robot has crossed does not. With the field on, f_obs is the
/// nearest point per sector (`sectors`).
///
/// **Why.** The points repel locally, so a swarm that entered a chamber whose exit lies away
/// from the goal rests in it: the goal pull and the points balance, and no local term turns it
/// back. The field says where the way round what the swarm has found begins, and the visits say
/// where robots have already been (a straggler is led back along the way the others left). The swarm's cohesion would pull a robot behind an inferred
/// wall towards the crowd on the other side, into the wall. It uses the points and the robots'
/// own positions, never the obstacles. Measured in `docs/extensions.md` §9.
///
/// Stagnation points (no witness) are left off the grid: they mark where robots hovered.
/// The goal's own cells (within `inflate` of it) are never closed: the goal is where the robots
/// must go, and a field that closed it would route nobody.
///
/// **Per-robot targets** (a formation, `per_robot`): each robot gets a field of its own from its
/// own target, over the same visits and the gap points that have another within `join` (walls,
/// not single contacts), and keeps the sum of eq. 13 and its cohesion (the settling rule
/// already fades the swarm terms near the target).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct RouteParams {
    /// Whether the field is used (`false`: the straight pull, as without routing, so a scenario
    /// file can switch it off). Default true.
    pub enabled: bool,
    /// Grid cell side, m. Default 0.02 (under a robot radius, so a passage a robot fits
    /// through keeps a free cell).
    pub cell: Real,
    /// Radius round a gap point within which cells are blocked, m. Default 0.03 (points up to
    /// 6 cm apart along a wall close it).
    pub inflate: Real,
    /// Two gap points closer than this are joined by a blocked segment, m. Default 0.09 (two
    /// robot diameters: a wall the swarm touched about every robot width is closed; a gap its
    /// crowd filled with points reopens where robots walk through it, `visits_open`).
    pub join: Real,
    /// Free margin of the grid round the goal, the robots and the points, m. Default 0.3.
    pub margin: Real,
    /// Least number of cycles between two rebuilds. Default 5 (0.5 s at Δt = 0.1 s).
    pub refresh: u32,
    /// Cost factor of a step onto a cell no robot has stood on (dimensionless, ≥ 1): the field
    /// prefers the ways robots have taken. Default 4.
    pub unknown_cost: u32,
    /// With the field on, f_obs comes from the nearest acting point in each of this many equal
    /// sectors round the robot (at most 32), instead of the sum of eq. 13 over every point; 0:
    /// the sum. Default 16 (22.5° sectors).
    ///
    /// Why: eq. 13 sums over every point in the wide kernel's support, so a wall repels by how
    /// often it was hit, and the points a crowd leaves round a passage come to outweigh the goal
    /// pull and hold the robots that come later. The nearest point per direction makes the
    /// repulsion follow where the inferred obstacles are, which is all it has to do once the
    /// field, not the accumulation of points, takes the swarm out of pockets.
    pub sectors: u32,
    /// Whether a routed robot gets no negative pressure (no SPH cohesion): the swarm beyond an
    /// inferred wall does not pull it into the wall. Default true.
    pub no_cohesion_when_routed: bool,
    /// A routed robot loses its cohesion only if its travel cost exceeds its straight distance
    /// to the goal by this factor (dimensionless, ≥ 1): a detour round a pillar along the way
    /// the swarm took keeps the swarm together, a way out of a chamber does not. Default 1.2.
    pub cohesion_detour: Real,
    /// Cells down the field the pull aims at. Default 8 (0.16 m at the default cell).
    pub lookahead: u32,
    /// Largest grid, cells; a larger one is not built and the pull stays straight. Default
    /// 4,000,000 (16 MB of grid).
    pub max_cells: u32,
    /// Whether a cell a robot has visited is open whatever the points drawn round it say.
    /// Default true.
    ///
    /// Why: no obstacle can be where a robot's body centre has been, so the points a crowd
    /// leaves in a passage it walked through no longer close it. Visits are taken from the
    /// measured poses ([`crate::controller::Observation::measured_poses`]): a latency
    /// compensator's prediction runs into the wall ahead and would open the wall's cells.
    pub visits_open: bool,
    /// Whether a routed robot whose way to its aim runs over visited cells only loses the part
    /// of f_obs that opposes its pull. Default true.
    ///
    /// Why: the robots have walked that way, so what repels against it is the points round a
    /// passage, not an obstacle in it; a routed robot heading into cells no robot has entered
    /// keeps the whole of f_obs, which guards it where the field may be wrong.
    pub yield_on_known_way: bool,
    /// Whether the pull aims at the farthest of the `lookahead` cells down the field that the
    /// robot's cell sees in a straight run of open cells, rather than at the last of them.
    /// Default true.
    ///
    /// Why: round the end of a wall the last cell lies behind the wall's end, and a pull
    /// towards it drives the robot into the end it is meant to pass.
    pub aim_in_sight: bool,
    /// Whether the field is drawn again without the joins when it shuts a robot in: when no
    /// cell within three of an active robot's body has a way to the goal (the neighbourhood a
    /// robot pressed into the blocked rim already starts from), the points alone are drawn,
    /// each inflated by `inflate`. Default true.
    ///
    /// Why: the generated fields are solvable, so a robot the field shuts in means the joins
    /// have closed a real passage. At a narrow gap (0.08–0.12 m) the points of the robots
    /// pressed at its two edges lie about 0.06 m apart, within `join`, and the robots between
    /// two walls then get the straight pull and press on the wall nearest the goal. Fields whose
    /// inferred walls leave every robot a way out are unchanged to the bit.
    pub reopen_when_enclosed: bool,
    /// With per-robot targets, whether each robot's pull is routed by a field from its own
    /// target (`false`: the straight pull). Default true.
    ///
    /// Why: a robot whose target lies past a row of pillars or round a wall is otherwise pulled
    /// straight into the inferred obstacle, and the settling rule's fade of f_obs lets it press
    /// there. These fields draw only the gap points with another within `join`: a lone point
    /// is often a push among robots in free space, and a field round it keeps the bodies off
    /// its witness, so that clearing never forgets it. The fields cost `n` times one field's
    /// cells; where that exceeds `max_cells`, the pulls stay straight. With per-robot targets f_obs stays the sum of eq. 13 (`sectors` does
    /// not apply) and a routed robot keeps its cohesion (`no_cohesion_when_routed` does not
    /// apply): measured in `docs/formation.md`, "Routing to each robot's target".
    pub per_robot: bool,
}

impl Default for RouteParams {
    fn default() -> Self {
        RouteParams {
            enabled: true,
            sectors: 16,
            cell: 0.02,
            inflate: 0.03,
            join: 0.09,
            unknown_cost: 4,
            no_cohesion_when_routed: true,
            cohesion_detour: 1.2,
            margin: 0.3,
            refresh: 5,
            lookahead: 8,
            max_cells: 4_000_000,
            visits_open: true,
            yield_on_known_way: true,
            aim_in_sight: true,
            reopen_when_enclosed: true,
            per_robot: true,
        }
    }
}

impl RouteParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check(
            "route.sectors",
            self.sectors as Real,
            self.sectors <= super::super::obstacle::MAX_SECTORS as u32,
            "0 to 32",
        )?;
        check("route.cell", self.cell, self.cell > 0.0, "> 0 m")?;
        check("route.inflate", self.inflate, self.inflate >= 0.0, ">= 0 m")?;
        check("route.join", self.join, self.join >= 0.0, ">= 0 m")?;
        check("route.margin", self.margin, self.margin >= 0.0, ">= 0 m")?;
        check("route.lookahead", self.lookahead as Real, self.lookahead >= 1, ">= 1 cell")?;
        check("route.unknown_cost", self.unknown_cost as Real, self.unknown_cost >= 1, ">= 1")?;
        check("route.cohesion_detour", self.cohesion_detour, self.cohesion_detour >= 1.0, ">= 1")?;
        check("route.max_cells", self.max_cells as Real, self.max_cells >= 1, ">= 1 cell")
    }
}
