//! Battery information characteristic `10B20108-…` (spec `battery.md`): read and notify
//! (about every 5 s).

use super::wire::{Out, check_range, exact};
use super::{Characteristic, DecodeError, EncodeError, Frame};

const CH: Characteristic = Characteristic::Battery;

/// Battery information: one byte, no type tag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct BatteryInformation {
    /// Remaining battery level, percent, 0..=100 in steps of 10.
    pub level: u8,
}

impl BatteryInformation {
    /// Decode.
    ///
    /// # Errors
    /// [`DecodeError`] for a length other than 1 or a level over 100.
    pub fn decode(bytes: &[u8]) -> Result<BatteryInformation, DecodeError> {
        if bytes.is_empty() {
            return Err(DecodeError::Empty { characteristic: CH });
        }
        exact(CH, "battery information", bytes, 1)?;
        let level = bytes[0];
        if level > 100 {
            return Err(DecodeError::OutOfRange {
                characteristic: CH,
                field: "battery level",
                value: level.into(),
                expected: "0..=100 percent",
            });
        }
        Ok(BatteryInformation { level })
    }

    /// Encode as the cube sends it.
    ///
    /// # Errors
    /// [`EncodeError::OutOfRange`] for a level over 100.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        check_range("battery level", self.level, 0, 100, "0..=100 percent")?;
        Out::with(&[self.level]).map(Out::done)
    }
}
