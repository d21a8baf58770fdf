//! Sensor information characteristic `10B20106-…`: motion detection (spec `sensor.md`),
//! magnetic sensor (`magnetic_sensor.md`) and posture angle (`high_precision_tilt_sensor.md`).

use super::wire::{Bytes, Out, check_range, exact, tag, wire_enum};
use super::{Characteristic, DecodeError, EncodeError, Frame, OutOfRange};

const CH: Characteristic = Characteristic::Sensor;

wire_enum! {
    /// Type of posture angle notification content (request `0x83`, config `0x1D`).
    pub enum PostureAngleFormat: "type of notification content", "1 (Euler), 2 (quaternion) or 3 (high-precision Euler)" {
        /// `0x01`: Euler angles, Int16 degrees.
        Euler = 1,
        /// `0x02`: quaternion, Float32 (v2.4.0+).
        Quaternion = 2,
        /// `0x03`: high-precision Euler angles, Float32 degrees (v2.4.0+).
        HighPrecisionEuler = 3,
    }
}

/// A request written to the sensor characteristic; the cube answers with one notification.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SensorRequest {
    /// `0x81`: request motion detection information (v2.2.0+).
    Motion,
    /// `0x82`: request magnetic sensor information (v2.2.0+).
    Magnetic,
    /// `0x83 fmt`: request posture angle detection in the given format (v2.3.0+).
    PostureAngle(PostureAngleFormat),
}

impl SensorRequest {
    /// Encode.
    ///
    /// # Errors
    /// Never in practice; the signature matches the other encoders.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        match self {
            SensorRequest::Motion => Out::with(&[0x81]),
            SensorRequest::Magnetic => Out::with(&[0x82]),
            SensorRequest::PostureAngle(f) => Out::with(&[0x83, f.to_u8()]),
        }
        .map(Out::done)
    }

    /// Decode a sensor write.
    ///
    /// # Errors
    /// [`DecodeError`] for a bad length, type byte or format.
    pub fn decode(bytes: &[u8]) -> Result<SensorRequest, DecodeError> {
        let b = Bytes::new(CH, bytes);
        match tag(CH, bytes)? {
            0x81 => {
                exact(CH, "request for motion detection information", bytes, 1).map(|_| SensorRequest::Motion)
            }
            0x82 => exact(CH, "request for magnetic sensor information", bytes, 1)
                .map(|_| SensorRequest::Magnetic),
            0x83 => {
                exact(CH, "request for posture angle detection", bytes, 2)?;
                Ok(SensorRequest::PostureAngle(PostureAngleFormat::read(&b, 1)?))
            }
            t => Err(DecodeError::UnknownType { characteristic: CH, tag: t }),
        }
    }
}

wire_enum! {
    /// Posture detection: which face of the cube points up.
    pub enum Posture: "posture detection", "1..=6" {
        /// `1`: top faces upward (normal).
        TopUp = 1,
        /// `2`: bottom faces upward.
        BottomUp = 2,
        /// `3`: rear side faces upward.
        RearSideUp = 3,
        /// `4`: front side faces upward.
        FrontSideUp = 4,
        /// `5`: right side faces upward.
        RightSideUp = 5,
        /// `6`: left side faces upward.
        LeftSideUp = 6,
    }
}

/// Motion detection information (`0x01`). Sent whenever any field changes.
///
/// The message grew with the protocol: 3 bytes in v2.0.0 (horizontal, collision), 5 in
/// v2.1.0 (+ double-tap, posture), 6 from v2.2.0 (+ shake). Fields that an older cube does not
/// send are `None`; [`SensorInformation::encode`] requires a consistent combination.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MotionDetection {
    /// Horizontal detection: `true` = horizontal, `false` = tilted beyond the threshold
    /// (config `0x05`).
    pub horizontal: bool,
    /// Collision detection: `true` = a collision over the threshold (config `0x06`).
    pub collision: bool,
    /// Double-tap detection (v2.1.0+).
    pub double_tap: Option<bool>,
    /// Posture detection (v2.1.0+).
    pub posture: Option<Posture>,
    /// Shake detection: 0 = none, 1..=10 = shake level (v2.2.0+).
    pub shake: Option<u8>,
}

impl MotionDetection {
    fn encode(&self) -> Result<Frame, EncodeError> {
        let mut out = Out::new();
        out.u8(0x01)?.u8(self.horizontal as u8)?.u8(self.collision as u8)?;
        match (self.double_tap, self.posture, self.shake) {
            (None, None, None) => {}
            (Some(d), Some(p), s) => {
                out.u8(d as u8)?.u8(p.to_u8())?;
                if let Some(s) = s {
                    check_range("shake detection", s, 0, 10, "0..=10")?;
                    out.u8(s)?;
                }
            }
            _ => {
                return Err(EncodeError::Combination(
                    "motion detection: double_tap and posture come together (v2.1.0), and shake (v2.2.0) needs both",
                ));
            }
        }
        Ok(out.done())
    }
}

/// Magnetic force detection: strength and direction (v2.3.0+).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MagneticForce {
    /// Magnetic force strength, 0–255 (larger = stronger).
    pub strength: u8,
    /// Direction of magnetic force, X axis, −10..=10.
    pub direction_x: i8,
    /// Direction of magnetic force, Y axis, −10..=10.
    pub direction_y: i8,
    /// Direction of magnetic force, Z axis, −10..=10. (The vector's length is about 10
    /// whenever a force is detected.)
    pub direction_z: i8,
}

/// Magnetic sensor information (`0x02`; v2.2.0+, off by default, enable with config `0x1B`).
///
/// v2.2.0 sent only the magnet state (2 bytes); v2.3.0 added the force (6 bytes), which is
/// `None` for the short form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MagneticSensorInformation {
    /// Magnet state: 0 = no magnet (or function off), 1..=6 = layout patterns
    /// (spec `hardware_magnet.md`).
    pub magnet_state: u8,
    /// Magnetic force (v2.3.0+).
    pub force: Option<MagneticForce>,
}

/// Posture angle as Euler angles, Int16 degrees (format `0x01`). Rotation order Z-Y-X; yaw
/// drifts (0 = heading at power-on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct EulerAngles {
    /// Roll (X axis), −179..=180 degrees.
    pub roll: i16,
    /// Pitch (Y axis), −90..=90 degrees.
    pub pitch: i16,
    /// Yaw (Z axis), −179..=180 degrees.
    pub yaw: i16,
}

/// Posture angle as a quaternion (format `0x02`, v2.4.0+), each component in −1.0..=1.0.
///
/// **Spec inconsistency (docs/toio-notes.md §4, §13.1):** the English page gives offsets 2, 4, 6, 8 for
/// four Float32 values, which cannot be; the Japanese page and the Unity SDK use 2, 6, 10, 14
/// (18 bytes), and toio.js / toio.py decode Int16 ÷ 10000 instead. We follow the Japanese
/// spec and the Unity SDK: four little-endian Float32 at offsets 2, 6, 10, 14.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Quaternion {
    /// w.
    pub w: f32,
    /// x.
    pub x: f32,
    /// y.
    pub y: f32,
    /// z.
    pub z: f32,
}

/// Posture angle as high-precision Euler angles, Float32 degrees (format `0x03`, v2.4.0+).
///
/// Offsets 2, 6, 10 (14 bytes); the English page's 2, 4, 6 is the same erratum as for the
/// quaternion.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct HighPrecisionEulerAngles {
    /// Roll (X axis), (−180, 180] degrees.
    pub roll: f32,
    /// Pitch (Y axis), (−90, 90] degrees.
    pub pitch: f32,
    /// Yaw (Z axis), (−180, 180] degrees.
    pub yaw: f32,
}

/// Posture angle information (`0x03`; v2.3.0+, off by default, enable with config `0x1D`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PostureAngle {
    /// Format `0x01`.
    Euler(EulerAngles),
    /// Format `0x02`.
    Quaternion(Quaternion),
    /// Format `0x03`.
    HighPrecisionEuler(HighPrecisionEulerAngles),
}

/// A notification from the sensor characteristic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorInformation {
    /// `0x01` motion detection.
    Motion(MotionDetection),
    /// `0x02` magnetic sensor.
    Magnetic(MagneticSensorInformation),
    /// `0x03` posture angle.
    PostureAngle(PostureAngle),
}

/// The first of `checks` (field, value, lowest, highest, expected) outside its range.
fn first_outside(checks: &[(&'static str, i64, i64, i64, &'static str)]) -> Option<OutOfRange> {
    checks.iter().find(|c| !(c.2..=c.3).contains(&c.1)).map(|&(field, value, _, _, expected)| OutOfRange {
        field,
        value,
        expected,
    })
}

impl MotionDetection {
    /// The first field outside the spec's documented range (shake level above 10), which
    /// [`SensorInformation::decode`] keeps as sent.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        first_outside(&[("shake detection", self.shake.unwrap_or(0).into(), 0, 10, "0..=10")])
    }
}

impl MagneticSensorInformation {
    /// The first field outside the spec's documented range (magnet state above 6, a force
    /// direction beyond ±10), which [`SensorInformation::decode`] keeps as sent.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        let f = self.force.unwrap_or(MagneticForce {
            strength: 0,
            direction_x: 0,
            direction_y: 0,
            direction_z: 0,
        });
        first_outside(&[
            ("magnet state", self.magnet_state.into(), 0, 6, "0..=6"),
            ("direction of magnetic force (X axis)", f.direction_x.into(), -10, 10, "-10..=10"),
            ("direction of magnetic force (Y axis)", f.direction_y.into(), -10, 10, "-10..=10"),
            ("direction of magnetic force (Z axis)", f.direction_z.into(), -10, 10, "-10..=10"),
        ])
    }
}

impl EulerAngles {
    /// The first angle outside the spec's documented range (roll or yaw outside −179..=180,
    /// pitch beyond ±90 degrees), which [`SensorInformation::decode`] keeps as sent.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        first_outside(&[
            ("roll", self.roll.into(), -179, 180, "-179..=180 degrees"),
            ("pitch", self.pitch.into(), -90, 90, "-90..=90 degrees"),
            ("yaw", self.yaw.into(), -179, 180, "-179..=180 degrees"),
        ])
    }
}

impl SensorInformation {
    /// The first field outside the spec's documented range, if any: [`decode`](Self::decode)
    /// keeps such fields as sent (as the official SDKs do) rather than refuse the whole
    /// notification, and reports them here.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        match self {
            SensorInformation::Motion(m) => m.out_of_range(),
            SensorInformation::Magnetic(m) => m.out_of_range(),
            SensorInformation::PostureAngle(PostureAngle::Euler(e)) => e.out_of_range(),
            SensorInformation::PostureAngle(_) => None,
        }
    }

    /// Decode. Numeric fields outside the spec's documented ranges (shake level, magnet
    /// state, force direction, Euler angles) are kept as sent and reported by
    /// [`out_of_range`](Self::out_of_range).
    ///
    /// # Errors
    /// [`DecodeError`] for a bad length, type byte, format, flag or posture.
    pub fn decode(bytes: &[u8]) -> Result<SensorInformation, DecodeError> {
        let b = Bytes::new(CH, bytes);
        match tag(CH, bytes)? {
            0x01 => {
                const MSG: &str = "motion detection information";
                let len = bytes.len();
                if len < 3 {
                    return Err(DecodeError::TooShort {
                        characteristic: CH,
                        message: MSG,
                        expected: 3,
                        actual: len,
                    });
                }
                if len == 4 {
                    return Err(DecodeError::TooShort {
                        characteristic: CH,
                        message: MSG,
                        expected: 5,
                        actual: len,
                    });
                }
                if len > 6 {
                    return Err(DecodeError::TooLong {
                        characteristic: CH,
                        message: MSG,
                        expected: 6,
                        actual: len,
                    });
                }
                let (double_tap, posture) = if len >= 5 {
                    (Some(b.flag(3, "double-tap detection")?), Some(Posture::read(&b, 4)?))
                } else {
                    (None, None)
                };
                // Kept as sent even above 10 (the official SDKs decode it): see `out_of_range`.
                let shake = if len == 6 { Some(b.u8(5)?) } else { None };
                Ok(SensorInformation::Motion(MotionDetection {
                    horizontal: b.flag(1, "horizontal detection")?,
                    collision: b.flag(2, "collision detection")?,
                    double_tap,
                    posture,
                    shake,
                }))
            }
            0x02 => {
                const MSG: &str = "magnetic sensor information";
                let len = bytes.len();
                if len != 2 && len != 6 {
                    return Err(if len < 6 {
                        DecodeError::TooShort {
                            characteristic: CH,
                            message: MSG,
                            expected: if len < 2 { 2 } else { 6 },
                            actual: len,
                        }
                    } else {
                        DecodeError::TooLong { characteristic: CH, message: MSG, expected: 6, actual: len }
                    });
                }
                // Fields outside the documented ranges are kept as sent: see `out_of_range`.
                let state = b.u8(1)?;
                let force = if len == 6 {
                    Some(MagneticForce {
                        strength: b.u8(2)?,
                        direction_x: b.i8(3)?,
                        direction_y: b.i8(4)?,
                        direction_z: b.i8(5)?,
                    })
                } else {
                    None
                };
                Ok(SensorInformation::Magnetic(MagneticSensorInformation { magnet_state: state, force }))
            }
            0x03 => {
                if bytes.len() < 2 {
                    return Err(DecodeError::TooShort {
                        characteristic: CH,
                        message: "posture angle detection",
                        expected: 2,
                        actual: bytes.len(),
                    });
                }
                let angle = match PostureAngleFormat::read(&b, 1)? {
                    PostureAngleFormat::Euler => {
                        exact(CH, "posture angle (Euler angles)", bytes, 8)?;
                        // Angles outside the documented ranges are kept as sent: `out_of_range`.
                        PostureAngle::Euler(EulerAngles { roll: b.i16(2)?, pitch: b.i16(4)?, yaw: b.i16(6)? })
                    }
                    PostureAngleFormat::Quaternion => {
                        exact(CH, "posture angle (quaternion)", bytes, 18)?;
                        PostureAngle::Quaternion(Quaternion {
                            w: b.f32(2)?,
                            x: b.f32(6)?,
                            y: b.f32(10)?,
                            z: b.f32(14)?,
                        })
                    }
                    PostureAngleFormat::HighPrecisionEuler => {
                        exact(CH, "posture angle (high-precision Euler angles)", bytes, 14)?;
                        PostureAngle::HighPrecisionEuler(HighPrecisionEulerAngles {
                            roll: b.f32(2)?,
                            pitch: b.f32(6)?,
                            yaw: b.f32(10)?,
                        })
                    }
                };
                Ok(SensorInformation::PostureAngle(angle))
            }
            t => Err(DecodeError::UnknownType { characteristic: CH, tag: t }),
        }
    }

    /// Encode as the cube sends it.
    ///
    /// # Errors
    /// [`EncodeError`] for a field outside the spec's range or an inconsistent motion message.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        match self {
            SensorInformation::Motion(m) => m.encode(),
            SensorInformation::Magnetic(m) => {
                check_range("magnet state", m.magnet_state, 0, 6, "0..=6")?;
                let mut out = Out::new();
                out.u8(0x02)?.u8(m.magnet_state)?;
                if let Some(f) = m.force {
                    for (field, v) in [
                        ("direction of magnetic force (X axis)", f.direction_x),
                        ("direction of magnetic force (Y axis)", f.direction_y),
                        ("direction of magnetic force (Z axis)", f.direction_z),
                    ] {
                        check_range(field, v, -10, 10, "-10..=10")?;
                    }
                    out.u8(f.strength)?.bytes(&[
                        f.direction_x as u8,
                        f.direction_y as u8,
                        f.direction_z as u8,
                    ])?;
                }
                Ok(out.done())
            }
            SensorInformation::PostureAngle(p) => {
                let mut out = Out::new();
                match p {
                    PostureAngle::Euler(e) => {
                        check_range("roll", e.roll, -179, 180, "-179..=180 degrees")?;
                        check_range("pitch", e.pitch, -90, 90, "-90..=90 degrees")?;
                        check_range("yaw", e.yaw, -179, 180, "-179..=180 degrees")?;
                        out.bytes(&[0x03, 0x01])?.i16(e.roll)?.i16(e.pitch)?.i16(e.yaw)?;
                    }
                    PostureAngle::Quaternion(q) => {
                        out.bytes(&[0x03, 0x02])?.f32(q.w)?.f32(q.x)?.f32(q.y)?.f32(q.z)?;
                    }
                    PostureAngle::HighPrecisionEuler(e) => {
                        out.bytes(&[0x03, 0x03])?.f32(e.roll)?.f32(e.pitch)?.f32(e.yaw)?;
                    }
                }
                Ok(out.done())
            }
        }
    }
}
