//! Button information characteristic `10B20107-…` (spec `button.md`): read and notify only.

use super::wire::{Bytes, Out, exact, tag, wire_enum};
use super::{Characteristic, DecodeError, EncodeError, Frame};

const CH: Characteristic = Characteristic::Button;

wire_enum! {
    /// Button state.
    pub enum ButtonState: "button state", "0x00 (released) or 0x80 (pressed)" {
        /// `0x00`: released.
        Released = 0x00,
        /// `0x80`: pressed.
        Pressed = 0x80,
    }
}

/// Button information (`01 state`, 2 bytes). Byte 0 is the button ID, always `0x01`
/// (the function button). Notified on change.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ButtonInformation {
    /// Button state of the function button (button ID 1).
    pub state: ButtonState,
}

impl ButtonInformation {
    /// Decode.
    ///
    /// # Errors
    /// [`DecodeError`] for a length other than 2, a button ID other than 1, or an undefined
    /// state.
    pub fn decode(bytes: &[u8]) -> Result<ButtonInformation, DecodeError> {
        let b = Bytes::new(CH, bytes);
        match tag(CH, bytes)? {
            0x01 => {
                exact(CH, "button information", bytes, 2)?;
                Ok(ButtonInformation { state: ButtonState::read(&b, 1)? })
            }
            t => Err(DecodeError::UnknownType { characteristic: CH, tag: t }),
        }
    }

    /// Encode as the cube sends it.
    ///
    /// # Errors
    /// Never in practice; the signature matches the other encoders.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        Out::with(&[0x01, self.state.to_u8()]).map(Out::done)
    }
}
