//! The error type of sph-sim.

use std::path::PathBuf;

/// Everything that can go wrong in sph-sim.
///
/// Errors about a scenario file always name the file, the offending key (a dotted path such
/// as `obstacles[2].radius`) and what was expected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scenario (or results) file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A scenario file is not valid: syntax, an unknown or mistyped key, or a value that
    /// breaks a geometric rule (negative radius, obstacle over the start area, …).
    #[error("{file}: key `{key}`: {message}")]
    Scenario {
        /// The file (or built-in name) the scenario came from.
        file: String,
        /// Dotted path of the offending key (`<root>` for the whole file).
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A scenario name that is neither a built-in nor an existing `.toml` file.
    #[error("unknown scenario `{0}`: expected a built-in name ({names}) or a path to a .toml file", names = crate::scenario::BUILTIN_NAMES.join(", "))]
    UnknownScenario(String),
    /// The robot–target matching of a formation could not be made.
    #[error("formation matching: {0}")]
    Assignment(#[from] crate::formation::assign::AssignError),
    /// A robot profile name that is not known.
    #[error("unknown robot profile `{0}`: expected `ideal` or `toio`")]
    UnknownProfile(String),
    /// The controller rejected its parameters or its input.
    #[error("controller `{controller}`: {source}")]
    Controller {
        /// The controller's name.
        controller: String,
        /// The controller's error.
        #[source]
        source: sph_core::error::CoreError,
    },
    /// The random placement could not fit the robots into the start area.
    #[error("could not place {count} robots without overlap in the start area (seed {seed})")]
    Placement {
        /// Robots requested.
        count: usize,
        /// The trial seed.
        seed: u64,
    },
    /// A checkpoint or results file is malformed or belongs to a different run.
    #[error("{}: {message}", path.display())]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A suite's directory of field files is unusable: unreadable, without `.toml` files, or
    /// with files that fail validation (all of them listed).
    #[error("fields directory {}: {message}", dir.display())]
    Fields {
        /// The directory.
        dir: PathBuf,
        /// What is wrong (every bad file, one a line).
        message: String,
    },
    /// A suite's results do not fit its plan (a row for an unlisted field or controller), or
    /// a resume that would mix results of different field files.
    #[error("suite: {0}")]
    Suite(String),
    /// Encoding or decoding JSON failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// Rendering a plot failed.
    #[error("plot: {0}")]
    Plot(String),
    /// The field generator was given bad input (an unknown family, a count of 0, a seed out of
    /// range, an output path that is not a directory) or found no valid field.
    #[error("fields: {0}")]
    FieldGen(String),
    /// A size above one of the limits of [`crate::limits`] (robots, obstacles, trials, time
    /// limit, seed range): refused before anything is allocated.
    #[error("limit: {0}")]
    Limit(String),
}

impl SimError {
    /// Shorthand for [`SimError::Scenario`].
    pub fn scenario(file: &str, key: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::Scenario { file: file.to_owned(), key: key.into(), message: message.into() }
    }

    /// Shorthand for [`SimError::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SimError::Io { path: path.into(), source }
    }
}
