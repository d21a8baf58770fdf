//! ID information characteristic `10B20101-…` (spec `id.md`): read and notify only.

use super::wire::{Bytes, Out, check_range, exact, tag};
use super::{Characteristic, DecodeError, EncodeError, Frame, OutOfRange};

const CH: Characteristic = Characteristic::Id;

/// Position ID (`0x01`, 13 bytes): where the cube is on a mat, in mat units (not millimetres;
/// see [`crate::mat`]) and degrees (0 along +x, clockwise positive, 0..=360).
///
/// **Spec erratum:** the English table labels offsets 5 and 11 "Y coordinate"; they are the
/// angles (Japanese `id.md`, and the example values 306°).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PositionId {
    /// X coordinate value of the center of the cube.
    pub center_x: u16,
    /// Y coordinate value of the center of the cube.
    pub center_y: u16,
    /// Angle of the center of the cube, degrees 0..=360.
    pub center_angle: u16,
    /// X coordinate value of the identification sensor.
    pub sensor_x: u16,
    /// Y coordinate value of the identification sensor.
    pub sensor_y: u16,
    /// Angle of the identification sensor, degrees 0..=360.
    pub sensor_angle: u16,
}

/// Standard ID (`0x02`, 7 bytes): a card or sticker, identified by value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct StandardId {
    /// Standard ID value (spec `info_standard_id.md`; e.g. 3670016 = "Typhoon").
    pub value: u32,
    /// Cube angle, degrees 0..=360.
    pub angle: u16,
}

/// A notification from the ID information characteristic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum IdInformation {
    /// `0x01` Position ID.
    PositionId(PositionId),
    /// `0x02` Standard ID.
    StandardId(StandardId),
    /// `0x03` Position ID missed: the cube left the mat (e.g. was lifted).
    PositionIdMissed,
    /// `0x04` Standard ID missed.
    StandardIdMissed,
}

fn angle_outside(field: &'static str, a: u16) -> Option<OutOfRange> {
    (a > 360).then_some(OutOfRange { field, value: a.into(), expected: "0..=360 degrees" })
}

impl PositionId {
    /// The first angle above 360 degrees (the spec's range), centre first. The coordinates
    /// are read as sent; a caller needing the heading checks `center angle` here.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        angle_outside("center angle", self.center_angle).or(angle_outside("sensor angle", self.sensor_angle))
    }
}

impl IdInformation {
    /// The first field outside the spec's documented range (an angle above 360 degrees):
    /// [`decode`](Self::decode) keeps it as sent rather than drop the pose with it.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        match self {
            IdInformation::PositionId(p) => p.out_of_range(),
            IdInformation::StandardId(s) => angle_outside("cube angle", s.angle),
            _ => None,
        }
    }

    /// Decode. An angle above 360 degrees is kept as sent and reported by
    /// [`out_of_range`](Self::out_of_range).
    ///
    /// # Errors
    /// [`DecodeError`] for a bad length or type byte.
    pub fn decode(bytes: &[u8]) -> Result<IdInformation, DecodeError> {
        let b = Bytes::new(CH, bytes);
        match tag(CH, bytes)? {
            0x01 => {
                exact(CH, "Position ID", bytes, 13)?;
                Ok(IdInformation::PositionId(PositionId {
                    center_x: b.u16(1)?,
                    center_y: b.u16(3)?,
                    center_angle: b.u16(5)?,
                    sensor_x: b.u16(7)?,
                    sensor_y: b.u16(9)?,
                    sensor_angle: b.u16(11)?,
                }))
            }
            0x02 => {
                exact(CH, "Standard ID", bytes, 7)?;
                Ok(IdInformation::StandardId(StandardId { value: b.u32(1)?, angle: b.u16(5)? }))
            }
            0x03 => {
                exact(CH, "Position ID missed", bytes, 1)?;
                Ok(IdInformation::PositionIdMissed)
            }
            0x04 => {
                exact(CH, "Standard ID missed", bytes, 1)?;
                Ok(IdInformation::StandardIdMissed)
            }
            t => Err(DecodeError::UnknownType { characteristic: CH, tag: t }),
        }
    }

    /// Encode as the cube sends it.
    ///
    /// # Errors
    /// [`EncodeError::OutOfRange`] for an angle over 360.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        let mut out = Out::new();
        match self {
            IdInformation::PositionId(p) => {
                check_range("center angle", p.center_angle, 0, 360, "0..=360 degrees")?;
                check_range("sensor angle", p.sensor_angle, 0, 360, "0..=360 degrees")?;
                out.u8(0x01)?.u16(p.center_x)?.u16(p.center_y)?.u16(p.center_angle)?;
                out.u16(p.sensor_x)?.u16(p.sensor_y)?.u16(p.sensor_angle)?;
            }
            IdInformation::StandardId(s) => {
                check_range("cube angle", s.angle, 0, 360, "0..=360 degrees")?;
                out.u8(0x02)?.u32(s.value)?.u16(s.angle)?;
            }
            IdInformation::PositionIdMissed => {
                out.u8(0x03)?;
            }
            IdInformation::StandardIdMissed => {
                out.u8(0x04)?;
            }
        }
        Ok(out.done())
    }
}
