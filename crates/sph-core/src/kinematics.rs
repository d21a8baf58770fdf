//! The effective-centre differential-drive model (paper eq. 15, after Snape et al. 2010).
//!
//! A differential-drive robot whose body (wheel-axle) centre is `p` and heading `θ` is
//! controlled through its *effective centre* `q = p + d (cos θ, sin θ)`. Any holonomic velocity
//! of `q` is reachable at once:
//!
//! ```text
//! forward:  q̇ = [cos θ  −d sin θ ; sin θ  d cos θ] [v ; ω]
//! inverse:  v = cos θ q̇x + sin θ q̇y,   ω = (−sin θ q̇x + cos θ q̇y) / d      (eq. 15)
//! wheels:   v_R = v + ω L/2,   v_L = v − ω L/2
//! ```
//!
//! Saturation scales both wheels by the same factor, so the direction of `q̇` is kept and only
//! its speed drops.

use crate::error::{CoreError, check};
use crate::math::{Real, Vector, sin_cos};

/// Left and right wheel (tread) speeds, in m/s, positive forwards.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WheelSpeeds {
    /// Left wheel speed, m/s.
    pub left: Real,
    /// Right wheel speed, m/s.
    pub right: Real,
}

/// Geometry and limits of a differential-drive robot, and the conversions of eq. 15.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct DiffDrive {
    /// Offset `d` of the effective centre ahead of the axle centre, m. Typical 0.0105–0.02;
    /// default 0.0125 (the smallest offset for which every direction at 0.2 m/s is feasible
    /// with toio's wheel limit is ≈ 0.0105; see docs/paper-notes.md §4).
    pub offset: Real,
    /// Distance `L` between the two wheels, m. toio Core Cube: 0.0266 (toio SDK
    /// `CubeSimulator.TireWidthM`).
    pub tread: Real,
    /// Largest wheel speed, m/s. toio: 115 speed units × 2.814 mm/s ≈ 0.3236 m/s.
    pub max_wheel_speed: Real,
}

impl Default for DiffDrive {
    fn default() -> Self {
        DiffDrive::TOIO
    }
}

impl DiffDrive {
    /// A toio Core Cube driven at its effective centre 12.5 mm ahead of the axle.
    pub const TOIO: DiffDrive =
        DiffDrive { offset: 0.0125, tread: 0.0266, max_wheel_speed: 115.0 * TOIO_SPEED_PER_UNIT };

    /// Reject non-finite or non-positive geometry.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("drive.offset", self.offset, self.offset > 0.0, "> 0 m")?;
        check("drive.tread", self.tread, self.tread > 0.0, "> 0 m")?;
        check("drive.max_wheel_speed", self.max_wheel_speed, self.max_wheel_speed > 0.0, "> 0 m/s")
    }

    /// The effective centre `q = p + d (cos θ, sin θ)` of a robot at body centre `p`.
    #[inline]
    pub fn effective_centre(&self, body: Vector, heading: Real) -> Vector {
        let (s, c) = sin_cos(heading);
        body + Vector::new(c, s) * self.offset
    }

    /// The body centre `p = q − d (cos θ, sin θ)` of a robot with effective centre `q`.
    #[inline]
    pub fn body_centre(&self, effective: Vector, heading: Real) -> Vector {
        let (s, c) = sin_cos(heading);
        effective - Vector::new(c, s) * self.offset
    }

    /// Eq. 15: the forward speed `v` (m/s) and turn rate `ω` (rad/s) that give the effective
    /// centre the holonomic velocity `q_dot`.
    #[inline]
    pub fn inverse(&self, heading: Real, q_dot: Vector) -> (Real, Real) {
        let (s, c) = sin_cos(heading);
        let v = c * q_dot.x + s * q_dot.y;
        let w = (-s * q_dot.x + c * q_dot.y) / self.offset;
        (v, w)
    }

    /// The velocity of the effective centre for forward speed `v` and turn rate `omega`.
    #[inline]
    pub fn forward(&self, heading: Real, v: Real, omega: Real) -> Vector {
        let (s, c) = sin_cos(heading);
        Vector::new(c * v - self.offset * s * omega, s * v + self.offset * c * omega)
    }

    /// Wheel speeds for forward speed `v` and turn rate `omega` (no saturation).
    #[inline]
    pub fn wheels(&self, v: Real, omega: Real) -> WheelSpeeds {
        let half = 0.5 * omega * self.tread;
        WheelSpeeds { left: v - half, right: v + half }
    }

    /// Forward speed and turn rate from wheel speeds.
    #[inline]
    pub fn unicycle(&self, w: WheelSpeeds) -> (Real, Real) {
        (0.5 * (w.left + w.right), (w.right - w.left) / self.tread)
    }

    /// Scale both wheels by the same factor so neither exceeds `max_wheel_speed`. The ratio
    /// of the two wheels, and so the direction of the effective centre's motion, is kept.
    #[inline]
    pub fn saturate(&self, w: WheelSpeeds) -> WheelSpeeds {
        let m = w.left.abs().max(w.right.abs());
        if m > self.max_wheel_speed {
            let k = self.max_wheel_speed / m;
            WheelSpeeds { left: w.left * k, right: w.right * k }
        } else {
            w
        }
    }

    /// The full conversion: holonomic velocity of the effective centre → saturated wheel
    /// speeds, and the effective-centre velocity those wheels actually produce.
    pub fn command(&self, heading: Real, q_dot: Vector) -> crate::controller::Command {
        let (s, c) = sin_cos(heading);
        self.command_sin_cos(s, c, q_dot)
    }

    /// [`DiffDrive::command`] with the heading given as its sine and cosine (saves the
    /// trigonometry when the caller already has them).
    #[inline(always)]
    pub fn command_sin_cos(&self, s: Real, c: Real, q_dot: Vector) -> crate::controller::Command {
        let v = c * q_dot.x + s * q_dot.y;
        let w = (-s * q_dot.x + c * q_dot.y) / self.offset;
        let wheels = self.saturate(self.wheels(v, w));
        let (v2, w2) = self.unicycle(wheels);
        crate::controller::Command {
            velocity: Vector::new(c * v2 - self.offset * s * w2, s * v2 + self.offset * c * w2),
            requested: q_dot,
            forward: v2,
            angular: w2,
            wheels,
        }
    }

    /// The smallest offset `d` for which every direction at speed `v_max` is reachable within
    /// the wheel limit: `d_min = (L/2) / sqrt((V_w / v_max)² − 1)`. Infinite when
    /// `v_max ≥ V_w`.
    pub fn min_offset_for(&self, v_max: Real) -> Real {
        let r = self.max_wheel_speed / v_max;
        if r <= 1.0 { Real::INFINITY } else { 0.5 * self.tread / crate::math::sqrt(r * r - 1.0) }
    }
}

/// Radius of the circular cap the paper's robots carry, m: the 45 mm cap the authors fitted to
/// the 32 mm toio cube "to reduce snagging" (paper §IV; docs/paper-notes.md §2.1). The default
/// robot radius of the controllers and the simulator's body size.
pub const TOIO_CAP_RADIUS: Real = 0.0225;

/// Speed of a toio wheel per motor speed unit, m/s (toio SDK `CubeSimulator.VMeterOverU`:
/// 4.3 rpm × π × 0.0125 m / 60 ≈ 2.814 mm/s).
pub const TOIO_SPEED_PER_UNIT: Real = 4.3 * crate::math::PI * 0.0125 / 60.0;

/// The slowest wheel speed a toio Core Cube moves at, m/s: its firmware ignores motor speed
/// values below 8 units (the dead zone), 8 × [`TOIO_SPEED_PER_UNIT`] ≈ 0.0225 m/s.
pub const TOIO_DEAD_ZONE_SPEED: Real = 8.0 * TOIO_SPEED_PER_UNIT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_then_forward_is_identity() {
        let dd = DiffDrive::TOIO;
        for k in 0..64 {
            let th = -3.1 + 0.1 * k as Real;
            let q = Vector::new(0.13 * (k as Real * 0.7).cos(), -0.11 * (k as Real).sin());
            let (v, w) = dd.inverse(th, q);
            let back = dd.forward(th, v, w);
            assert!((back - q).norm() < 1e-6, "θ={th}: {q:?} -> {back:?}");
        }
    }

    #[test]
    fn wheels_then_unicycle_is_identity() {
        let dd = DiffDrive::TOIO;
        let (v, w) = dd.unicycle(dd.wheels(0.1, 2.0));
        assert!((v - 0.1).abs() < 1e-6 && (w - 2.0).abs() < 1e-5);
    }

    #[test]
    fn saturation_keeps_direction_and_respects_limit() {
        let dd = DiffDrive { offset: 0.005, ..DiffDrive::TOIO };
        for k in 0..32 {
            let th = 0.2 * k as Real;
            let q = Vector::new(0.3, -0.25);
            let c = dd.command(th, q);
            assert!(c.wheels.left.abs() <= dd.max_wheel_speed + 1e-6);
            assert!(c.wheels.right.abs() <= dd.max_wheel_speed + 1e-6);
            // Same direction: zero cross product, positive dot product.
            let cross = c.velocity.x * q.y - c.velocity.y * q.x;
            assert!(cross.abs() < 1e-5 * q.norm() * c.velocity.norm().max(1e-6));
            assert!(c.velocity.dot(&q) > 0.0);
            assert!(c.velocity.norm() <= q.norm() + 1e-6);
        }
    }

    #[test]
    fn default_offset_reaches_every_direction_at_paper_speed() {
        let dd = DiffDrive::TOIO;
        let d_min = dd.min_offset_for(0.2);
        assert!(d_min > 0.010 && d_min < 0.011, "{d_min}");
        assert!(dd.offset >= d_min);
        for k in 0..72 {
            let (s, c) = sin_cos(k as Real * 5.0_f32.to_radians());
            let q = Vector::new(c, s) * 0.2;
            let cmd = dd.command(0.3, q);
            assert!((cmd.velocity - q).norm() < 1e-5, "direction {k} saturated");
        }
    }

    #[test]
    fn effective_and_body_centre_round_trip() {
        let dd = DiffDrive::TOIO;
        let p = Vector::new(0.3, 0.4);
        let q = dd.effective_centre(p, 1.2);
        assert!(((q - p).norm() - dd.offset).abs() < 1e-6);
        assert!((dd.body_centre(q, 1.2) - p).norm() < 1e-6);
    }
}
