//! Generated fields: families of random scenarios, each checked solvable.
pub mod search;

pub use search::{Path, SearchOptions, find_path, needs_retreat, shortest_path};
