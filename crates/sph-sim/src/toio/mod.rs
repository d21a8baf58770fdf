//! Virtual toio Core Cubes (feature `toio`): cubes emulated at the byte level on this
//! crate's physics, so sph-toio's whole real-robot loop (controller → codec →
//! [`CubeLink`] → cube → notifications → controller, `sph_toio::bridge`) runs in tests and CI
//! with no hardware. (Formerly `sph_toio::virtual_cube`, behind sph-toio's `sim` feature.)
//!
//! A [`VirtualField`] owns one [`World`](crate::World) (the scenario's walls and obstacles)
//! shared by N cubes, and a **virtual clock**: time only moves when the field is advanced
//! ([`VirtualField::advance_to`], or the bridge through
//! [`BridgeClock`](sph_toio::bridge::BridgeClock)), never by sleeping, so a run is
//! deterministic for a seed. Each [`VirtualCube`] is a [`CubeLink`]:
//!
//! - **Writes** are decoded with the codec, like the cube's firmware would. Motor control
//!   (`01`) and motor control with duration (`02`, the cube stops by itself when it runs out)
//!   drive the wheels; ID notification settings (`18`) change the notification rate and
//!   condition and are answered with `98 00 00`. Every other valid command (lights, sound,
//!   target and acceleration motor control, …) is accepted and has no effect; bytes that do
//!   not decode are ignored, as a real cube ignores them. Writes with the wrong write mode or to
//!   a characteristic that is not writable fail, as on a BLE link.
//! - **Motion**: speed values become wheel speeds through the firmware's model
//!   ([`sph_toio::speed::wheel_speed`]: dead zone, saturation at 115), then the profile's
//!   first-order motor lag ([`crate::robot::Motor`]) and the world's drive model and contacts.
//! - **Notifications**: Position ID (`01`, 13 bytes) at the configured minimum interval (10 ms
//!   by default, but never more often than the physics substep, 16.7 ms at the default six
//!   substeps) and condition (default `0xFF`: at most every 300 ms while nothing changes),
//!   with Gaussian position noise, then quantised to mat units and whole degrees; "Position ID
//!   missed" (`03`) once when the cube leaves the mat or is lifted; motion detection with the
//!   collision flag (`01 01 01 …` on the sensor characteristic) when the cube hits an obstacle
//!   or wall (if [`VirtualOptions::collision_notifications`]).
//! - **The link**: each notification is lost with probability `loss` and delivered after
//!   `latency ± jitter` (uniform), in order; each write reaches the cube after its own
//!   `latency ± jitter`. [`VirtualField::disconnect`] drops a cube's link (writes fail, the link
//!   yields [`LinkError::Disconnected`] once, pending notifications are lost, the cube goes on
//!   running its last command until that command's duration runs out);
//!   [`VirtualField::reconnect`] restores it with its subscriptions.
//!
//! Frames: the scenario's field frame (metres, +y up, headings counter-clockwise) is the
//! [`MatFrame`]'s metric frame, so the frame must use [`YAxis::Up`] to match sph-core's
//! conventions, and the field must lie on the mat ([`check_field_on_mat`]).
//!
//! The toio profile's 0.15 s command latency (the Unity SDK's lumped notification + command
//! delay) is **not** applied on top of the link model: the delays here are the explicit link
//! latencies plus the bridge's own sampling. Set [`VirtualOptions::motor_latency`] to add an
//! actuation delay.
//!
//! ```
//! use sph_toio::link::CubeLink;
//! use sph_toio::mat::{Mat, MatFrame, YAxis};
//! use sph_toio::protocol::{Characteristic, CubeCommand, MotorControl};
//! use sph_sim::toio::{VirtualField, VirtualOptions};
//! use core::time::Duration;
//!
//! let scenario = sph_sim::Scenario::builtin("real_dense_pillar")?;
//! let frame = MatFrame::new(Mat::DEVELOPER, YAxis::Up);
//! let poses = [(sph_core::math::Vector::new(0.1, 0.3), 0.0)];
//! let (field, mut cubes) = VirtualField::new(&scenario, frame, &poses, &VirtualOptions::ideal(1))?;
//! let cube = &mut cubes[0];
//! futures::executor::block_on(async {
//!     cube.subscribe(Characteristic::Id).await?;
//!     cube.send(&CubeCommand::from(MotorControl { left: 50, right: 50 })).await?;
//!     Ok::<(), sph_toio::ToioError>(())
//! })?;
//! field.advance_to(Duration::from_secs(1));
//! let (p, _) = field.true_pose(0);
//! assert!(p.x > 0.2, "drove forward: {p}");
//! assert!(cube.try_next_notification()?.is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Parts: [`link`] (the link model: latency, jitter, loss, in-order delivery), `cube` (one
//! cube's protocol state and its [`CubeLink`]), `field` (the physics coupling and the
//! virtual clock), `record` (bridge runs as [`TrialRecord`](crate::TrialRecord)s).

use std::time::Duration;

use sph_core::math::Real;
#[cfg(doc)]
use sph_toio::link::{CubeLink, LinkError};
use sph_toio::mat::MatFrame;
#[cfg(doc)]
use sph_toio::mat::YAxis;

use crate::error::SimError;
use crate::profile::RobotProfile;
use crate::scenario::Scenario;

mod cube;
mod field;
pub mod link;
mod plan;
mod record;

pub use cube::{VirtualCube, VirtualStats, VirtualWrite};
pub use field::{GroundTruth, VirtualField};
pub use link::LinkModel;
pub use record::{bridge_config, trial_record};

/// How the virtual cubes behave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualOptions {
    /// The robot model: tread, motor lag (`motor_tau`). Its `latency` is not used (see
    /// [`VirtualOptions::motor_latency`]); speeds come from the firmware model of
    /// [`sph_toio::speed`].
    pub profile: RobotProfile,
    /// Cube → central (notifications).
    pub notifications: LinkModel,
    /// Central → cube (writes).
    pub commands: LinkModel,
    /// Standard deviation of the Gaussian noise on each reported coordinate, m (added before
    /// the quantisation to mat units).
    pub position_noise: Real,
    /// Extra delay between a command reaching the cube and the wheels acting on it.
    pub motor_latency: Duration,
    /// Send motion detection with the collision flag when a cube hits an obstacle or a wall.
    pub collision_notifications: bool,
    /// Seed of every random draw (noise, jitter, loss).
    pub seed: u64,
}

impl VirtualOptions {
    /// Ideal cubes: no delay, no loss, no noise (still quantised to mat units), the toio motor.
    pub fn ideal(seed: u64) -> VirtualOptions {
        VirtualOptions {
            profile: RobotProfile::TOIO,
            notifications: LinkModel::IDEAL,
            commands: LinkModel::IDEAL,
            position_noise: 0.0,
            motor_latency: Duration::ZERO,
            collision_notifications: true,
            seed,
        }
    }

    /// The toio profile over a BLE-like link: 30 ms ± 20 ms each way, 5 % of notifications
    /// lost (the Table II reproduction's setting).
    pub fn toio_ble(seed: u64) -> VirtualOptions {
        let link =
            LinkModel { latency: Duration::from_millis(30), jitter: Duration::from_millis(20), loss: 0.05 };
        VirtualOptions {
            notifications: link,
            commands: LinkModel { loss: 0.0, ..link },
            ..VirtualOptions::ideal(seed)
        }
    }
}

/// Why a virtual field could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VirtualError {
    /// The simulator refused the scenario or placement.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The field does not lie on the mat.
    #[error("the {width} m × {height} m field does not fit on the mat {mat} ({mat_w:.3} m × {mat_h:.3} m)")]
    FieldOffMat {
        /// Field width, m.
        width: Real,
        /// Field height, m.
        height: Real,
        /// The mat's name (or its range).
        mat: String,
        /// The mat's width, m.
        mat_w: f32,
        /// The mat's height, m.
        mat_h: f32,
    },
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
}

/// Check that the whole `scenario` field lies on `frame`'s mat.
///
/// # Errors
/// [`VirtualError::FieldOffMat`].
pub fn check_field_on_mat(scenario: &Scenario, frame: &MatFrame) -> Result<(), VirtualError> {
    let (w, h) = (scenario.field.width, scenario.field.height);
    let on = |x: f32, y: f32| frame.to_mat_units(x, y).is_some_and(|(u, v)| frame.mat.contains(u, v));
    // The corners, half a mat unit inside (the mat's outer edge is half a unit past its last
    // coordinate).
    let e = 0.5 * frame.metres_per_unit;
    if on(e, e) && on(w - e, h - e) && on(e, h - e) && on(w - e, e) {
        return Ok(());
    }
    let (mw, mh) = frame.mat.size_m();
    Err(VirtualError::FieldOffMat {
        width: w,
        height: h,
        mat: frame.mat.name().map_or_else(|| format!("{:?}", frame.mat), String::from),
        mat_w: mw,
        mat_h: mh,
    })
}
