//! Codec errors.

use super::Characteristic;

/// Why a payload could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// The payload has no bytes at all.
    #[error("{characteristic}: empty payload")]
    Empty {
        /// Where it was seen.
        characteristic: Characteristic,
    },
    /// The payload is shorter than its message type requires.
    #[error("{characteristic}: {message} needs {expected} bytes, got {actual}")]
    TooShort {
        /// Where it was seen.
        characteristic: Characteristic,
        /// The message, as the spec names it.
        message: &'static str,
        /// The length required (the minimum, for variable-length messages).
        expected: usize,
        /// The length received.
        actual: usize,
    },
    /// The payload is longer than its message type allows.
    #[error("{characteristic}: {message} takes {expected} bytes, got {actual}")]
    TooLong {
        /// Where it was seen.
        characteristic: Characteristic,
        /// The message, as the spec names it.
        message: &'static str,
        /// The length allowed.
        expected: usize,
        /// The length received.
        actual: usize,
    },
    /// The type byte (byte 0) is not a message type known on this characteristic.
    #[error("{characteristic}: unknown message type 0x{tag:02X}")]
    UnknownType {
        /// Where it was seen.
        characteristic: Characteristic,
        /// Byte 0.
        tag: u8,
    },
    /// A field holds a value outside the range the spec defines for it.
    #[error("{characteristic}: {field} = {value} is out of range (expected {expected})")]
    OutOfRange {
        /// Where it was seen.
        characteristic: Characteristic,
        /// The field, as the spec names it.
        field: &'static str,
        /// The value received.
        value: i64,
        /// The valid values, in words.
        expected: &'static str,
    },
    /// A text field is not valid UTF-8.
    #[error("{characteristic}: {field} is not valid UTF-8")]
    InvalidUtf8 {
        /// Where it was seen.
        characteristic: Characteristic,
        /// The field.
        field: &'static str,
    },
    /// Decoding a notification from a characteristic that never notifies.
    #[error("{characteristic} is write-only: it sends no notifications")]
    NoNotifications {
        /// The characteristic.
        characteristic: Characteristic,
    },
    /// Decoding a write to a characteristic that is not writable.
    #[error("{characteristic} is not writable: it receives no commands")]
    NotWritable {
        /// The characteristic.
        characteristic: Characteristic,
    },
}

/// Why a message could not be encoded. The cube silently discards writes with out-of-range
/// values, so they are refused here instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum EncodeError {
    /// A field is outside its valid range.
    #[error("{field} = {value} is out of range (expected {expected})")]
    OutOfRange {
        /// The field, as the spec names it.
        field: &'static str,
        /// The value given.
        value: i64,
        /// The valid values, in words.
        expected: &'static str,
    },
    /// A list has too few or too many entries.
    #[error("{field} has {count} entries (expected {min}..={max})")]
    Count {
        /// The list.
        field: &'static str,
        /// How many were given.
        count: usize,
        /// The fewest allowed.
        min: usize,
        /// The most allowed.
        max: usize,
    },
    /// Fields that are valid one by one but not together.
    #[error("invalid combination: {0}")]
    Combination(&'static str),
}

impl EncodeError {
    pub(crate) fn range(field: &'static str, value: impl Into<i64>, expected: &'static str) -> Self {
        EncodeError::OutOfRange { field, value: value.into(), expected }
    }
}
