//! Mats and mat geometry: Position ID coordinate ranges, mat units ↔ metres, and the heading
//! convention.
//!
//! # Conventions
//! - **Mat units.** Position IDs are *not* millimetres (spec `id.md`). The Unity SDK measures
//!   the 411 coordinate values 45..=455 of the toio COLLECTION mat as 560 mm, so one unit is
//!   0.560 / 411 m ≈ 1.3625 mm ([`METRES_PER_UNIT`]). **Spec gap (docs/toio-notes.md §13.6):** this is
//!   an SDK measurement, not a spec value; pass another scale to [`MatFrame::with_scale`] if
//!   you measure your own mats.
//! - **Axes.** On the mat, +x points right and **+y points down** (towards the reader in the
//!   spec figure `id_position_id_coordinate.png`); angles are 0° along +x and positive
//!   *clockwise* as seen from above, 0..=360. That is a proper right-handed frame (z into the
//!   mat): a heading θ in that frame is the angle from +x towards +y, so with
//!   [`YAxis::Down`] metres and radians keep the mat's orientation and `atan2(dy, dx)` of
//!   mat coordinates is the cube heading. [`YAxis::Up`] flips y (origin at the bottom-left
//!   edge) and negates the heading, for controllers that expect the usual y-up,
//!   counter-clockwise-positive plane.
//! - **Origin.** Metres are measured from the mat's outer edge: coordinate `x_min` is the
//!   centre of the first unit cell, at 0.5 units from the edge, so the mat spans
//!   `0..size_m()` on both axes.
//!
//! # Example
//! ```
//! use sph_toio::mat::{Mat, MatFrame, YAxis};
//!
//! let frame = MatFrame::new(Mat::TOIO_COLLECTION_RING, YAxis::Down);
//! let (x, y) = frame.to_metres(250.0, 250.0);
//! assert!((x - 0.28).abs() < 1e-4 && (y - 0.28).abs() < 1e-4); // the middle of a 560 mm mat
//! let (ux, uy) = frame.to_mat(x, y);
//! assert!((ux - 250.0).abs() < 1e-3 && (uy - 250.0).abs() < 1e-3);
//! // 90° on the mat (pointing down the page) is +π/2 with y down, −π/2 with y up.
//! assert!((frame.heading(90.0) - core::f32::consts::FRAC_PI_2).abs() < 1e-6);
//! ```

use crate::protocol::{PositionId, RotationType, Target};
use core::f32::consts::PI;

/// Metres per mat unit: 0.560 m / 411 units (Unity SDK `Mat.DotPerM`), ≈ 1.3625 mm.
pub const METRES_PER_UNIT: f32 = 0.560 / 411.0;

/// Mat units per metre, ≈ 733.9.
pub const UNITS_PER_METRE: f32 = 411.0 / 0.560;

/// A mat: the inclusive range of Position ID coordinates printed on it, top-left to
/// bottom-right (spec `info_position_id.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Mat {
    /// Smallest X coordinate (left edge).
    pub x_min: u16,
    /// Smallest Y coordinate (top edge).
    pub y_min: u16,
    /// Largest X coordinate (right edge).
    pub x_max: u16,
    /// Largest Y coordinate (bottom edge).
    pub y_max: u16,
}

/// The developer mat's 12 tiles as (x, y, width, height), numbered down the columns (Unity
/// SDK `Simulator/Mat.cs`; the developer mat is not in the spec).
const DEVELOPER_TILES: [(u16, u16, u16, u16); 12] = [
    (34, 35, 305, 215),
    (34, 251, 305, 215),
    (34, 467, 305, 215),
    (34, 683, 305, 215),
    (340, 35, 304, 215),
    (340, 251, 304, 215),
    (340, 467, 304, 215),
    (340, 683, 304, 215),
    (645, 35, 304, 215),
    (645, 251, 304, 215),
    (645, 467, 304, 215),
    (645, 683, 304, 215),
];

impl Mat {
    /// toio COLLECTION play mat, ring side: x 45–455, y 45–455 (560 mm square).
    pub const TOIO_COLLECTION_RING: Mat = Mat::new(45, 45, 455, 455);
    /// toio COLLECTION play mat, coloured-tiles side: x 545–955, y 45–455.
    pub const TOIO_COLLECTION_COLOURED_TILES: Mat = Mat::new(545, 45, 955, 455);
    /// Simple play mat (toio Core Cube single package): x 98–402, y 142–358.
    pub const SIMPLE_PLAY_MAT: Mat = Mat::new(98, 142, 402, 358);
    /// Gesundroid mat (system software v02.0004+): x 1050–1460, y 45–455.
    pub const GESUNDROID: Mat = Mat::new(1050, 45, 1460, 455);
    /// PICOTONS play mat, front: x 59–437, y 2088–2285.
    pub const PICOTONS_PLAY_FRONT: Mat = Mat::new(59, 2088, 437, 2285);
    /// PICOTONS play mat, back: x 59–437, y 2303–2499.
    pub const PICOTONS_PLAY_BACK: Mat = Mat::new(59, 2303, 437, 2499);
    /// PICOTONS control mat: x 764–953, y 2093–2290.
    pub const PICOTONS_CONTROL: Mat = Mat::new(764, 2093, 953, 2290);
    /// PICOTONS autoplay mat: x 554–742, y 2093–2290.
    pub const PICOTONS_AUTOPLAY: Mat = Mat::new(554, 2093, 742, 2290);
    /// The whole "toio play mat for development" (all 12 tiles): about x 34–949, y 35–898
    /// (Unity SDK, not the spec).
    pub const DEVELOPER: Mat = Mat::new(34, 35, 949, 898);

    /// Every named mat with its name (as accepted by [`Mat::named`]).
    pub const NAMED: [(&'static str, Mat); 9] = [
        ("toio_collection_ring", Mat::TOIO_COLLECTION_RING),
        ("toio_collection_coloured_tiles", Mat::TOIO_COLLECTION_COLOURED_TILES),
        ("simple_play_mat", Mat::SIMPLE_PLAY_MAT),
        ("gesundroid", Mat::GESUNDROID),
        ("picotons_play_front", Mat::PICOTONS_PLAY_FRONT),
        ("picotons_play_back", Mat::PICOTONS_PLAY_BACK),
        ("picotons_control", Mat::PICOTONS_CONTROL),
        ("picotons_autoplay", Mat::PICOTONS_AUTOPLAY),
        ("developer", Mat::DEVELOPER),
    ];

    /// A mat from its inclusive coordinate range (no check; see [`Mat::try_new`]).
    pub const fn new(x_min: u16, y_min: u16, x_max: u16, y_max: u16) -> Mat {
        Mat { x_min, y_min, x_max, y_max }
    }

    /// A mat from its inclusive coordinate range, or `None` if a minimum exceeds its maximum.
    pub const fn try_new(x_min: u16, y_min: u16, x_max: u16, y_max: u16) -> Option<Mat> {
        if x_min <= x_max && y_min <= y_max { Some(Mat::new(x_min, y_min, x_max, y_max)) } else { None }
    }

    /// Tile `n` (1..=12) of the developer mat, numbered down the columns (#1–#4 is the left
    /// column, #1 at the top). Tiles meet edge to edge: tile #1 is x 34–339, y 35–250.
    pub const fn developer_tile(n: u8) -> Option<Mat> {
        if n == 0 || n > 12 {
            return None;
        }
        let (x, y, w, h) = DEVELOPER_TILES[(n - 1) as usize];
        Some(Mat::new(x, y, x + w, y + h))
    }

    /// A mat by name: one of [`Mat::NAMED`], or `developer_1` … `developer_12` for a tile.
    /// Case-insensitive; `-` is accepted for `_`.
    pub fn named(name: &str) -> Option<Mat> {
        let eq = |a: &str, b: &str| {
            a.len() == b.len()
                && a.bytes().zip(b.bytes()).all(|(x, y)| {
                    let x = if x == b'-' { b'_' } else { x.to_ascii_lowercase() };
                    x == y
                })
        };
        if let Some((_, m)) = Mat::NAMED.iter().find(|(n, _)| eq(name, n)) {
            return Some(*m);
        }
        let rest = name.get(..10).filter(|p| eq(p, "developer_")).and_then(|_| name.get(10..))?;
        rest.parse::<u8>().ok().and_then(Mat::developer_tile)
    }

    /// The name of a named mat, if this is one.
    pub fn name(&self) -> Option<&'static str> {
        Mat::NAMED.iter().find(|(_, m)| m == self).map(|(n, _)| *n)
    }

    /// Whether a Position ID coordinate lies on this mat.
    pub const fn contains(&self, x: u16, y: u16) -> bool {
        x >= self.x_min && x <= self.x_max && y >= self.y_min && y <= self.y_max
    }

    /// Number of coordinate values across (x) and down (y): `max − min + 1`.
    pub const fn size_units(&self) -> (u16, u16) {
        (self.x_max - self.x_min + 1, self.y_max - self.y_min + 1)
    }

    /// Physical size in metres at the default scale (0.560 m for the COLLECTION mat).
    pub fn size_m(&self) -> (f32, f32) {
        let (w, h) = self.size_units();
        (w as f32 * METRES_PER_UNIT, h as f32 * METRES_PER_UNIT)
    }

    /// The centre, in mat units.
    pub fn centre(&self) -> (f32, f32) {
        (0.5 * (self.x_min as f32 + self.x_max as f32), 0.5 * (self.y_min as f32 + self.y_max as f32))
    }
}

/// Which way +y points in the metric frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum YAxis {
    /// As on the mat: +y down the page, headings clockwise-positive (seen from above). The
    /// mat's own orientation; no sign changes.
    #[default]
    Down,
    /// Flipped: +y up the page, headings counter-clockwise-positive.
    Up,
}

/// A pose in metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pose {
    /// x, m.
    pub x: f32,
    /// y, m.
    pub y: f32,
    /// Heading, rad, in `[-π, π)`.
    pub heading: f32,
}

/// The conversion between one mat's coordinates and a metric frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MatFrame {
    /// The mat.
    pub mat: Mat,
    /// Which way +y points.
    pub y_axis: YAxis,
    /// Metres per mat unit (default [`METRES_PER_UNIT`]).
    pub metres_per_unit: f32,
}

/// Wrap radians to `[-π, π)`.
pub fn wrap_pi(a: f32) -> f32 {
    let two_pi = 2.0 * PI;
    let mut w = a - two_pi * libm::floorf((a + PI) / two_pi);
    if w >= PI {
        w -= two_pi;
    }
    if w < -PI {
        w += two_pi;
    }
    w
}

impl MatFrame {
    /// The frame of `mat` at the default scale.
    pub const fn new(mat: Mat, y_axis: YAxis) -> MatFrame {
        MatFrame { mat, y_axis, metres_per_unit: METRES_PER_UNIT }
    }

    /// The same frame at another scale (metres per unit, finite and > 0; other values are
    /// ignored and the scale is kept).
    pub fn with_scale(mut self, metres_per_unit: f32) -> MatFrame {
        if metres_per_unit.is_finite() && metres_per_unit > 0.0 {
            self.metres_per_unit = metres_per_unit;
        }
        self
    }

    /// The extent of the metric frame, m: the mat spans `[0, w] × [0, h]` in it (every
    /// position the mat can report lies inside).
    pub fn extent_m(&self) -> (f32, f32) {
        let (w, h) = self.mat.size_units();
        (w as f32 * self.metres_per_unit, h as f32 * self.metres_per_unit)
    }

    /// Mat coordinates (units; fractions allowed) → metres.
    pub fn to_metres(&self, x: f32, y: f32) -> (f32, f32) {
        let s = self.metres_per_unit;
        let mx = (x - self.mat.x_min as f32 + 0.5) * s;
        let my = match self.y_axis {
            YAxis::Down => (y - self.mat.y_min as f32 + 0.5) * s,
            YAxis::Up => (self.mat.y_max as f32 + 0.5 - y) * s,
        };
        (mx, my)
    }

    /// Metres → mat coordinates (units, not rounded).
    pub fn to_mat(&self, x: f32, y: f32) -> (f32, f32) {
        let s = self.metres_per_unit;
        let ux = x / s + self.mat.x_min as f32 - 0.5;
        let uy = match self.y_axis {
            YAxis::Down => y / s + self.mat.y_min as f32 - 0.5,
            YAxis::Up => self.mat.y_max as f32 + 0.5 - y / s,
        };
        (ux, uy)
    }

    /// Metres → the nearest Position ID coordinates, or `None` when not finite or not
    /// representable (below 0 or above 65534, `0xFFFF` being reserved).
    pub fn to_mat_units(&self, x: f32, y: f32) -> Option<(u16, u16)> {
        let (ux, uy) = self.to_mat(x, y);
        let r = |v: f32| {
            let v = libm::roundf(v);
            if v.is_finite() && (0.0..=65534.0).contains(&v) { Some(v as u16) } else { None }
        };
        Some((r(ux)?, r(uy)?))
    }

    /// Mat angle (degrees, clockwise from +x) → heading in this frame (radians, `[-π, π)`).
    pub fn heading(&self, angle_deg: f32) -> f32 {
        let a = angle_deg * (PI / 180.0);
        wrap_pi(match self.y_axis {
            YAxis::Down => a,
            YAxis::Up => -a,
        })
    }

    /// Heading in this frame (radians) → mat angle in degrees, `[0, 360)`.
    pub fn angle_deg(&self, heading: f32) -> f32 {
        let h = match self.y_axis {
            YAxis::Down => heading,
            YAxis::Up => -heading,
        };
        let d = h * (180.0 / PI);
        let w = d - 360.0 * libm::floorf(d / 360.0);
        if w >= 360.0 { w - 360.0 } else { w }
    }

    /// Heading → the nearest whole mat angle, 0..=359 (for target commands). Non-finite
    /// headings give 0.
    pub fn angle_units(&self, heading: f32) -> u16 {
        let d = libm::roundf(self.angle_deg(heading));
        if !d.is_finite() {
            return 0;
        }
        (d as u32 % 360) as u16
    }

    /// The pose of the cube's centre.
    pub fn pose(&self, p: &PositionId) -> Pose {
        let (x, y) = self.to_metres(p.center_x as f32, p.center_y as f32);
        Pose { x, y, heading: self.heading(p.center_angle as f32) }
    }

    /// The pose of the identification sensor.
    pub fn sensor_pose(&self, p: &PositionId) -> Pose {
        let (x, y) = self.to_metres(p.sensor_x as f32, p.sensor_y as f32);
        Pose { x, y, heading: self.heading(p.sensor_angle as f32) }
    }

    /// A motor-control target at a point in metres, with an absolute heading or none (stop
    /// without rotating). `None` if the point is not representable.
    pub fn target(&self, x: f32, y: f32, heading: Option<f32>) -> Option<Target> {
        let (ux, uy) = self.to_mat_units(x, y)?;
        Some(match heading {
            Some(h) => Target {
                x: Some(ux),
                y: Some(uy),
                angle: self.angle_units(h),
                rotation_type: RotationType::Absolute,
            },
            None => Target { x: Some(ux), y: Some(uy), angle: 0, rotation_type: RotationType::NoAngle },
        })
    }
}
