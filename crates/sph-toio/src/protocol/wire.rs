//! Little-endian readers and writers shared by the per-characteristic codecs.
//!
//! Decoders check the length with [`exact`] or [`at_least`] before reading fixed offsets, so
//! the accessors below never index out of bounds; they still use `get` so that a mistake
//! turns into a decode error instead of a panic.

use super::{Characteristic, DecodeError, EncodeError, Frame};

/// Check that `bytes` is exactly `len` long.
pub(crate) fn exact(
    characteristic: Characteristic,
    message: &'static str,
    bytes: &[u8],
    len: usize,
) -> Result<(), DecodeError> {
    let actual = bytes.len();
    if actual < len {
        Err(DecodeError::TooShort { characteristic, message, expected: len, actual })
    } else if actual > len {
        Err(DecodeError::TooLong { characteristic, message, expected: len, actual })
    } else {
        Ok(())
    }
}

/// Check that `bytes` is at least `len` long.
pub(crate) fn at_least(
    characteristic: Characteristic,
    message: &'static str,
    bytes: &[u8],
    len: usize,
) -> Result<(), DecodeError> {
    if bytes.len() < len {
        Err(DecodeError::TooShort { characteristic, message, expected: len, actual: bytes.len() })
    } else {
        Ok(())
    }
}

/// Byte 0, or [`DecodeError::Empty`].
pub(crate) fn tag(characteristic: Characteristic, bytes: &[u8]) -> Result<u8, DecodeError> {
    bytes.first().copied().ok_or(DecodeError::Empty { characteristic })
}

/// Byte reader bound to one characteristic, for error reporting.
#[derive(Clone, Copy)]
pub(crate) struct Bytes<'a> {
    pub(crate) ch: Characteristic,
    pub(crate) b: &'a [u8],
}

impl<'a> Bytes<'a> {
    pub(crate) fn new(ch: Characteristic, b: &'a [u8]) -> Self {
        Bytes { ch, b }
    }

    fn short(&self, at: usize) -> DecodeError {
        DecodeError::TooShort {
            characteristic: self.ch,
            message: "message",
            expected: at + 1,
            actual: self.b.len(),
        }
    }

    pub(crate) fn u8(&self, i: usize) -> Result<u8, DecodeError> {
        self.b.get(i).copied().ok_or_else(|| self.short(i))
    }

    pub(crate) fn i8(&self, i: usize) -> Result<i8, DecodeError> {
        self.u8(i).map(|v| v as i8)
    }

    pub(crate) fn u16(&self, i: usize) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes([self.u8(i)?, self.u8(i + 1)?]))
    }

    pub(crate) fn i16(&self, i: usize) -> Result<i16, DecodeError> {
        Ok(i16::from_le_bytes([self.u8(i)?, self.u8(i + 1)?]))
    }

    pub(crate) fn u32(&self, i: usize) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes([self.u8(i)?, self.u8(i + 1)?, self.u8(i + 2)?, self.u8(i + 3)?]))
    }

    pub(crate) fn f32(&self, i: usize) -> Result<f32, DecodeError> {
        self.u32(i).map(f32::from_bits)
    }

    /// A field that must be exactly `value` (a fixed byte in the spec).
    pub(crate) fn fixed(
        &self,
        i: usize,
        field: &'static str,
        value: u8,
        expected: &'static str,
    ) -> Result<(), DecodeError> {
        let v = self.u8(i)?;
        if v == value { Ok(()) } else { Err(self.range(field, v, expected)) }
    }

    /// A 0/1 flag.
    pub(crate) fn flag(&self, i: usize, field: &'static str) -> Result<bool, DecodeError> {
        match self.u8(i)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(self.range(field, v, "0 or 1")),
        }
    }

    pub(crate) fn range(
        &self,
        field: &'static str,
        value: impl Into<i64>,
        expected: &'static str,
    ) -> DecodeError {
        DecodeError::OutOfRange { characteristic: self.ch, field, value: value.into(), expected }
    }
}

/// Frame builder.
pub(crate) struct Out(pub(crate) Frame);

impl Out {
    pub(crate) fn new() -> Self {
        Out(Frame::new())
    }

    pub(crate) fn with(bytes: &[u8]) -> Result<Self, EncodeError> {
        let mut o = Out::new();
        o.bytes(bytes)?;
        Ok(o)
    }

    pub(crate) fn bytes(&mut self, bytes: &[u8]) -> Result<&mut Self, EncodeError> {
        self.0.extend_from_slice(bytes).map_err(|_| EncodeError::Count {
            field: "frame bytes",
            count: self.0.len() + bytes.len(),
            min: 1,
            max: super::MAX_FRAME_LEN,
        })?;
        Ok(self)
    }

    pub(crate) fn u8(&mut self, v: u8) -> Result<&mut Self, EncodeError> {
        self.bytes(&[v])
    }

    pub(crate) fn u16(&mut self, v: u16) -> Result<&mut Self, EncodeError> {
        self.bytes(&v.to_le_bytes())
    }

    pub(crate) fn i16(&mut self, v: i16) -> Result<&mut Self, EncodeError> {
        self.bytes(&v.to_le_bytes())
    }

    pub(crate) fn u32(&mut self, v: u32) -> Result<&mut Self, EncodeError> {
        self.bytes(&v.to_le_bytes())
    }

    pub(crate) fn f32(&mut self, v: f32) -> Result<&mut Self, EncodeError> {
        self.bytes(&v.to_bits().to_le_bytes())
    }

    pub(crate) fn done(self) -> Frame {
        self.0
    }
}

/// Check `lo <= v <= hi` for an encoder.
pub(crate) fn check_range<T: Into<i64> + Copy>(
    field: &'static str,
    v: T,
    lo: i64,
    hi: i64,
    expected: &'static str,
) -> Result<(), EncodeError> {
    let x: i64 = v.into();
    if x < lo || x > hi { Err(EncodeError::range(field, x, expected)) } else { Ok(()) }
}

/// Generate a `#[repr(u8)]`-style enum with `from_u8`/`to_u8`, serde snake_case names, and a
/// doc comment per variant.
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident : $field:literal, $expected:literal $(, default $default:ident)? {
            $( $(#[$vmeta:meta])* $variant:ident = $value:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        #[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
        pub enum $name {
            $( $(#[$vmeta])* $variant ),+
        }

        $(
            impl Default for $name {
                fn default() -> Self {
                    $name::$default
                }
            }
        )?

        impl $name {
            /// Every value, in wire order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The wire byte.
            pub const fn to_u8(self) -> u8 {
                match self { $($name::$variant => $value),+ }
            }

            /// The value for a wire byte, if it is defined.
            pub const fn from_u8(v: u8) -> Option<Self> {
                match v { $($value => Some($name::$variant),)+ _ => None }
            }

            #[allow(dead_code)]
            pub(crate) fn read(b: &$crate::protocol::wire::Bytes<'_>, i: usize) -> Result<Self, $crate::protocol::DecodeError> {
                let v = b.u8(i)?;
                Self::from_u8(v).ok_or_else(|| b.range($field, v, $expected))
            }
        }
    };
}

pub(crate) use wire_enum;
