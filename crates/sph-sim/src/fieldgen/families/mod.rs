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
//!
//! One file per job: `layout` (the shared layout and the travel frame), `values` (rounding,
//! params values and the small random draws), and one per family: `walls`, `pockets`,
//! `forest`, `maze`, `mixed`.

mod forest;
mod layout;
mod maze;
mod mixed;
mod pockets;
mod values;
mod walls;

use core::str::FromStr;

use sph_core::rng::SplitMix64;

use crate::scenario::Obstacle;

use layout::Layout;
pub use layout::{goal_radius_for, start_size_for};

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
            Family::Walls => walls::walls(rng, &mut d),
            Family::Pockets => pockets::pockets(rng, &mut d),
            Family::Forest => forest::forest(rng, &mut d),
            Family::Maze => maze::maze(rng, &mut d),
            Family::Mixed => mixed::mixed(rng, &mut d),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn family_names_round_trip() {
        for f in Family::ALL {
            assert_eq!(f.name().parse::<FamilySet>(), Ok(FamilySet::One(f)));
        }
        assert_eq!(FamilySet::All.family_of(7), Family::Forest);
    }
}
