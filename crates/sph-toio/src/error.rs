//! The crate-level error.

#[cfg(feature = "std")]
use alloc::string::String;

use crate::protocol::{DecodeError, EncodeError};
use crate::speed::SpeedError;

/// Everything that can go wrong in sph-toio.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ToioError {
    /// A payload could not be decoded.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// A command could not be encoded (a value out of range).
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// An invalid speed limit.
    #[error(transparent)]
    Speed(#[from] SpeedError),
    /// The link to a cube failed.
    #[cfg(feature = "std")]
    #[error(transparent)]
    Link(#[from] crate::link::LinkError),
    /// No usable Bluetooth adapter (or no BlueZ / system D-Bus to reach one).
    #[cfg(feature = "std")]
    #[error("no Bluetooth adapter available: {reason}")]
    NoAdapter {
        /// What was tried and what failed.
        reason: String,
    },
    /// A Bluetooth operation failed.
    #[cfg(feature = "std")]
    #[error("Bluetooth error: {0}")]
    Bluetooth(String),
    /// Fewer cubes were found than were asked for.
    #[cfg(feature = "std")]
    #[error("found {found} toio cube(s) advertising the toio service, {wanted} wanted")]
    NotEnoughCubes {
        /// How many were found.
        found: usize,
        /// How many were wanted.
        wanted: usize,
    },
    /// A text that names no characteristic.
    #[cfg(feature = "std")]
    #[error(
        "unknown characteristic `{0}`: expected id, motor, light, sound, sensor, button, battery, config, or a toio characteristic UUID (10B201xx-5B3B-4571-9508-CF3EFCD7BBAE)"
    )]
    UnknownCharacteristic(String),
    /// Text that is not hex bytes.
    #[cfg(feature = "std")]
    #[error("invalid hex bytes: {0}")]
    Hex(String),
    /// A JSON command or notification that does not parse.
    #[cfg(feature = "std")]
    #[error("invalid JSON: {0}")]
    Json(String),
}
