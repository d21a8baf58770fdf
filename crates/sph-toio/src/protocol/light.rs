//! Light control characteristic `10B20103-…` (spec `light.md`): write only.
//!
//! The cube has one light, so "number of lights" and "light ID" are always `1`.

use super::wire::{Bytes, Out, at_least, check_range, exact, tag};
use super::{Characteristic, DecodeError, EncodeError, Frame};

const CH: Characteristic = Characteristic::Light;

/// Most operations in one light sequence.
pub const MAX_LIGHT_OPERATIONS: usize = 29;

/// Turning the light on and off (`0x03`, 7 bytes). Spec example: `03 10 01 01 FF 00 00` =
/// red for 160 ms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LightOn {
    /// Duration in units of 10 ms; `0` = until the next write.
    #[cfg_attr(feature = "serde", serde(default))]
    pub duration: u8,
    /// Red, 0–255.
    pub red: u8,
    /// Green, 0–255.
    pub green: u8,
    /// Blue, 0–255. All three 0 turns the light off.
    pub blue: u8,
}

/// One operation of a light sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LightOperation {
    /// Duration in units of 10 ms, 1..=255.
    pub duration: u8,
    /// Red, 0–255.
    pub red: u8,
    /// Green, 0–255.
    pub green: u8,
    /// Blue, 0–255.
    pub blue: u8,
}

/// Turning the light on and off in sequence (`0x04`, 3 + 6·N bytes, N = 1..=29).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LightSequence {
    /// Number of repetitions; `0` = infinite.
    #[cfg_attr(feature = "serde", serde(default))]
    pub repeat: u8,
    /// 1..=29 operations.
    pub operations: heapless::Vec<LightOperation, MAX_LIGHT_OPERATIONS>,
}

/// Smooth blink (`0x70`, 8 bytes; **v2.5.0 only**, Japanese `light.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct SmoothBlink {
    /// Number of blinks; `0` = unlimited.
    #[cfg_attr(feature = "serde", serde(default))]
    pub count: u8,
    /// Blink period in units of 10 ms, 10..=255 (0x00–0x09 are invalid).
    pub period: u8,
    /// Red, 0–255.
    pub red: u8,
    /// Green, 0–255.
    pub green: u8,
    /// Blue, 0–255.
    pub blue: u8,
}

/// A write to the light characteristic.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum LightCommand {
    /// `0x03` turn the light on (or off, with all colours 0).
    On(LightOn),
    /// `0x04` a sequence of on/off operations.
    Sequence(LightSequence),
    /// `0x01` turn all lights off.
    AllOff,
    /// `0x02 01 01` turn off light ID 1.
    Off,
    /// `0x70` smooth blink (v2.5.0).
    SmoothBlink(SmoothBlink),
}

impl LightCommand {
    /// Encode.
    ///
    /// # Errors
    /// [`EncodeError`] for an empty or too long sequence, an operation duration of 0, or a
    /// smooth-blink period under 10.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        let mut out = Out::new();
        match self {
            LightCommand::On(l) => {
                out.bytes(&[0x03, l.duration, 0x01, 0x01, l.red, l.green, l.blue])?;
            }
            LightCommand::Sequence(s) => {
                let n = s.operations.len();
                if n == 0 {
                    return Err(EncodeError::Count {
                        field: "light operations",
                        count: 0,
                        min: 1,
                        max: MAX_LIGHT_OPERATIONS,
                    });
                }
                out.bytes(&[0x04, s.repeat, n as u8])?;
                for op in &s.operations {
                    check_range("light operation duration", op.duration, 1, 255, "1..=255 (x10 ms)")?;
                    out.bytes(&[op.duration, 0x01, 0x01, op.red, op.green, op.blue])?;
                }
            }
            LightCommand::AllOff => {
                out.u8(0x01)?;
            }
            LightCommand::Off => {
                out.bytes(&[0x02, 0x01, 0x01])?;
            }
            LightCommand::SmoothBlink(b) => {
                check_range("smooth blink period", b.period, 10, 255, "10..=255 (x10 ms)")?;
                out.bytes(&[0x70, b.count, 0x01, 0x01, b.period, b.red, b.green, b.blue])?;
            }
        }
        Ok(out.done())
    }

    /// Decode a light write. Unlike the cube, which ignores operations beyond the declared
    /// count, the length must match the count exactly.
    ///
    /// # Errors
    /// [`DecodeError`] for a bad length, type byte, light count/ID other than 1, or field.
    pub fn decode(bytes: &[u8]) -> Result<LightCommand, DecodeError> {
        let b = Bytes::new(CH, bytes);
        let one = |i: usize, field: &'static str| b.fixed(i, field, 0x01, "1 (the cube has one light)");
        match tag(CH, bytes)? {
            0x03 => {
                exact(CH, "turning the light on and off", bytes, 7)?;
                one(2, "number of lights")?;
                one(3, "light ID")?;
                Ok(LightCommand::On(LightOn {
                    duration: b.u8(1)?,
                    red: b.u8(4)?,
                    green: b.u8(5)?,
                    blue: b.u8(6)?,
                }))
            }
            0x04 => {
                const MSG: &str = "turning the light on and off in sequence";
                at_least(CH, MSG, bytes, 3)?;
                let n = b.u8(2)? as usize;
                if n == 0 || n > MAX_LIGHT_OPERATIONS {
                    return Err(b.range("number of operations", n as u8, "1..=29"));
                }
                exact(CH, MSG, bytes, 3 + 6 * n)?;
                let mut operations = heapless::Vec::new();
                for k in 0..n {
                    let i = 3 + 6 * k;
                    let duration = b.u8(i)?;
                    if duration == 0 {
                        return Err(b.range("light operation duration", 0u8, "1..=255 (x10 ms)"));
                    }
                    one(i + 1, "number of lights")?;
                    one(i + 2, "light ID")?;
                    // n <= capacity, so this cannot fail.
                    let _ = operations.push(LightOperation {
                        duration,
                        red: b.u8(i + 3)?,
                        green: b.u8(i + 4)?,
                        blue: b.u8(i + 5)?,
                    });
                }
                Ok(LightCommand::Sequence(LightSequence { repeat: b.u8(1)?, operations }))
            }
            0x01 => exact(CH, "turn off all lights", bytes, 1).map(|_| LightCommand::AllOff),
            0x02 => {
                exact(CH, "turn off a specific light", bytes, 3)?;
                one(1, "number of lights")?;
                one(2, "light ID")?;
                Ok(LightCommand::Off)
            }
            0x70 => {
                exact(CH, "smooth blink", bytes, 8)?;
                one(2, "number of lights")?;
                one(3, "light ID")?;
                let period = b.u8(4)?;
                if period < 10 {
                    return Err(b.range("smooth blink period", period, "10..=255 (x10 ms)"));
                }
                Ok(LightCommand::SmoothBlink(SmoothBlink {
                    count: b.u8(1)?,
                    period,
                    red: b.u8(5)?,
                    green: b.u8(6)?,
                    blue: b.u8(7)?,
                }))
            }
            t => Err(DecodeError::UnknownType { characteristic: CH, tag: t }),
        }
    }
}
