//! # sph-toio
//!
//! The bridge between sph-swarm and Sony toio Core Cubes: the BLE protocol, mat geometry and
//! units, a failsafe tracker, and a small link abstraction with a btleplug implementation.
//!
//! ## Layers
//! - [`protocol`] (no I/O, no allocation, `no_std`): every characteristic of the Core Cube
//!   service as typed [`CubeCommand`]s and [`Notification`]s, encoded into fixed-size [`Frame`]s
//!   and decoded from `&[u8]` with a typed [`DecodeError`]. Byte-exact against the spec's
//!   own examples.
//! - [`mat`] and [`speed`] (`no_std`): named mats, mat units ↔ metres and headings, motor
//!   speed units ↔ m/s, and the clamped wheel-speed → motor-command conversion.
//! - [`failsafe`] (`no_std`): which cubes may be driven, and when to stop one.
//! - [`link`] (feature `std`): the [`link::CubeLink`] trait, write pacing and
//!   [`link::stop_all`]; [`fake`] is an in-memory cube for tests.
//! - `ble` (feature `ble`): btleplug 0.13 (BlueZ over D-Bus on Linux) behind
//!   [`link::CubeLink`]; no btleplug type appears in this crate's API.
//! - `json` (feature `json`): the JSON forms used by `sph-swarm toio encode|decode`.
//! - `bridge` (feature `bridge`): the real-robot loop, any sph-core controller driving N
//!   [`link::CubeLink`]s every 100 ms with the failsafe tracker and clamped speeds. Its
//!   metrics and success test are sph-core's (`sph_core::metrics`), its link timing rule
//!   `sph_core::link_rule`.
//!
//! Virtual cubes (byte-level cubes on the Rapier physics, with latency, jitter, loss and
//! noise on a virtual clock) are sph-sim's `toio` module (`sph_sim::toio`, feature `toio`):
//! this crate never depends on the simulator.
//!
//! ## Features
//! - `std` (default): the link layer and the fake cube (tokio `sync` + `time`).
//! - `serde`: `Serialize`/`Deserialize` for commands, notifications, mats (without std too,
//!   but with `alloc`: serde buffers the internally tagged JSON forms).
//! - `json`: `std` + `serde` + serde_json helpers for the CLI.
//! - `ble`: the Bluetooth link. On Linux it compiles libdbus from source (no system package).
//! - `vendored-dbus`: the same as `ble` (kept so that older build commands still work).
//! - `bridge`: `std` + sph-core + tokio's runtime: the control loop.
//! - `ctrl-c`: `bridge` + tokio's signal handling: `bridge::watch_ctrl_c`.
//!
//! Without default features the crate is `#![no_std]` and allocation-free.
//!
//! ## Example
//! ```
//! use sph_toio::prelude::*;
//!
//! let conv = SpeedConverter::new(0.2)?;
//! let cmd: CubeCommand = conv.motor_control(0.1, 0.1).into();
//! assert_eq!(cmd.encode()?.as_slice(), &[0x01, 0x01, 0x01, 36, 0x02, 0x01, 36]);
//! # Ok::<(), ToioError>(())
//! ```
#![no_std]
#![warn(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "std")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod error;
pub mod failsafe;
pub mod mat;
pub mod protocol;
pub mod speed;

#[cfg(feature = "ble")]
pub mod ble;
#[cfg(feature = "bridge")]
pub mod bridge;
#[cfg(feature = "std")]
pub mod fake;
#[cfg(feature = "json")]
pub mod json;
#[cfg(feature = "std")]
pub mod link;

pub use error::ToioError;
/// The exact `heapless` this crate uses (for building multi-target, light and MIDI sequences).
pub use heapless;
pub use protocol::{Characteristic, CubeCommand, DecodeError, EncodeError, Frame, Notification, WriteMode};

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The types a bridge needs, in one import.
pub mod prelude {
    pub use crate::ToioError;
    pub use crate::failsafe::{CubeStatus, CubeTracker, InactiveReason, Transition};
    #[cfg(feature = "std")]
    pub use crate::link::{CubeLink, LinkError, Paced, stop_all};
    pub use crate::mat::{Mat, MatFrame, Pose, YAxis};
    pub use crate::protocol::{
        Characteristic, ConfigurationCommand, CubeCommand, IdInformation, MotorCommand, MotorControl,
        MotorControlWithDuration, Notification, PositionId, SensorInformation, WriteMode,
    };
    pub use crate::speed::{DeadZonePolicy, SpeedConverter};
}
