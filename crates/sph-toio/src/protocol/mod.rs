//! The toio Core Cube BLE protocol: UUIDs, typed commands and notifications, and their byte
//! encodings. Pure: no I/O, no allocation, no `std`.
//!
//! Every message is built from the toio Core Cube Communication Specification, BLE protocol
//! v2.4.0 (English pages) and v2.5.0 (Japanese pages) — called "the spec" below, with the page
//! named where a layout or an example comes from. All multi-byte values are little-endian
//! (spec `how_to_communicate.md`).
//!
//! # Directions
//! - A [`CubeCommand`] is what the central *writes* to a characteristic. [`CubeCommand::encode`]
//!   validates every field (the cube silently discards a write with an out-of-range value, so
//!   we refuse it instead) and [`CubeCommand::decode`] reads one back (useful for fakes and
//!   simulators that play the cube's side).
//! - A [`Notification`] is what the cube *notifies* (or returns on a read).
//!   [`Notification::decode`] checks lengths and ranges and never panics;
//!   [`Notification::encode`] produces the bytes a cube would send.
//!
//! # Example
//! ```
//! use sph_toio::protocol::{Characteristic, CubeCommand, MotorControl, Notification};
//!
//! // Spec motor.md: left forward 100, right backward 20.
//! let cmd = CubeCommand::from(MotorControl::new(100, -20)?);
//! assert_eq!(cmd.characteristic(), Characteristic::Motor);
//! assert_eq!(cmd.encode()?.as_slice(), &[0x01, 0x01, 0x01, 0x64, 0x02, 0x02, 0x14]);
//!
//! // Spec id.md: a Position ID notification.
//! let bytes = [0x01, 0xC5, 0x02, 0x7F, 0x01, 0x32, 0x01, 0xBC, 0x02, 0x82, 0x01, 0x32, 0x01];
//! match Notification::decode(Characteristic::Id, &bytes)? {
//!     Notification::Id(sph_toio::protocol::IdInformation::PositionId(p)) => {
//!         assert_eq!((p.center_x, p.center_y, p.center_angle), (709, 383, 306));
//!     }
//!     other => panic!("unexpected {other:?}"),
//! }
//! # Ok::<(), sph_toio::ToioError>(())
//! ```

mod battery;
mod button;
mod config;
mod error;
mod id;
mod light;
mod motor;
mod sensor;
mod sound;
pub(crate) mod wire;

#[cfg(feature = "serde")]
mod serde_repr;

pub use battery::BatteryInformation;
pub use button::{ButtonInformation, ButtonState};
pub use config::{
    ConfigurationCommand, ConfigurationResponse, ConnectionInterval, IdNotificationCondition,
    IdNotificationSettings, MagneticFunction, MagneticSensorSettings, NotificationCondition,
    PostureAngleDetectionSettings, ProtocolVersion, RequestedConnectionInterval, SerializedInformation,
    SerializedInformationSettings, SettingResult, SpeakerMuteMode,
};
pub use error::{DecodeError, EncodeError};
pub use id::{IdInformation, PositionId, StandardId};
pub use light::{LightCommand, LightOn, LightOperation, LightSequence, MAX_LIGHT_OPERATIONS, SmoothBlink};
pub use motor::{
    AdditionSetting, MAX_TARGETS, MIN_TARGET_MAX_SPEED, MotorCommand, MotorControl,
    MotorControlWithAcceleration, MotorControlWithDuration, MotorControlWithMultipleTargets,
    MotorControlWithTarget, MotorNotification, MovementType, Priority, ResponseContent, RotationType,
    RotationalDirection, SpeedChangeType, SpeedInformation, Target, TargetResponse, TravelDirection,
};
pub use sensor::{
    EulerAngles, HighPrecisionEulerAngles, MagneticForce, MagneticSensorInformation, MotionDetection,
    Posture, PostureAngle, PostureAngleFormat, Quaternion, SensorInformation, SensorRequest,
};
pub use sound::{
    MAX_MIDI_OPERATIONS, MIDI_REST, MidiOperation, MidiSequence, SoundCommand, SoundEffect, SoundEffectId,
};

/// The 128-bit UUID of the toio Core Cube primary service (spec
/// `ble_communication_overview.md`). Cubes advertise it.
pub const SERVICE_UUID: u128 = 0x10B2_0100_5B3B_4571_9508_CF3E_FCD7_BBAE;

/// The service UUID in its canonical text form.
pub const SERVICE_UUID_STR: &str = "10B20100-5B3B-4571-9508-CF3EFCD7BBAE";

/// The largest frame any message needs: a multi-target motor command with 29 targets,
/// 8 + 6·29 = 182 bytes. (Light sequences need at most 3 + 6·29 = 177, MIDI 3 + 3·59 = 180.)
pub const MAX_FRAME_LEN: usize = 182;

/// An encoded message: a fixed-capacity byte buffer, no allocation.
pub type Frame = heapless::Vec<u8, MAX_FRAME_LEN>;

/// How a write is sent over GATT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum WriteMode {
    /// Write request: the cube acknowledges at the ATT layer.
    WithResponse,
    /// Write command: no acknowledgement. The only kind the motor characteristic supports.
    WithoutResponse,
}

/// One characteristic of the Core Cube service (spec `ble_communication_overview.md`).
///
/// Every UUID has the form `10B201xx-5B3B-4571-9508-CF3EFCD7BBAE`; there is no `xx = 05`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Characteristic {
    /// `…0101` ID Information (identification sensor): read, notify.
    Id,
    /// `…0102` Motor Control: write without response, read, notify.
    Motor,
    /// `…0103` Light Control (indicator): write.
    Light,
    /// `…0104` Sound Control: write.
    Sound,
    /// `…0106` Sensor Information (motion, magnetic, posture angle): write, read, notify.
    Sensor,
    /// `…0107` Button Information: read, notify.
    Button,
    /// `…0108` Battery Information: read, notify.
    Battery,
    /// `…01FF` Configuration: write, read, notify.
    Configuration,
}

impl Characteristic {
    /// Every characteristic, in UUID order.
    pub const ALL: [Characteristic; 8] = [
        Characteristic::Id,
        Characteristic::Motor,
        Characteristic::Light,
        Characteristic::Sound,
        Characteristic::Sensor,
        Characteristic::Button,
        Characteristic::Battery,
        Characteristic::Configuration,
    ];

    /// The characteristics that notify: ID, motor, sensor, button, battery, configuration.
    pub const NOTIFYING: [Characteristic; 6] = [
        Characteristic::Id,
        Characteristic::Motor,
        Characteristic::Sensor,
        Characteristic::Button,
        Characteristic::Battery,
        Characteristic::Configuration,
    ];

    /// The byte `xx` in `10B201xx-…`.
    pub const fn short_id(self) -> u8 {
        match self {
            Characteristic::Id => 0x01,
            Characteristic::Motor => 0x02,
            Characteristic::Light => 0x03,
            Characteristic::Sound => 0x04,
            Characteristic::Sensor => 0x06,
            Characteristic::Button => 0x07,
            Characteristic::Battery => 0x08,
            Characteristic::Configuration => 0xFF,
        }
    }

    /// The 128-bit UUID.
    pub const fn uuid(self) -> u128 {
        (SERVICE_UUID & !(0xFF << 96)) | ((self.short_id() as u128) << 96)
    }

    /// The UUID in canonical upper-case text form, as the spec prints it.
    pub const fn uuid_str(self) -> &'static str {
        match self {
            Characteristic::Id => "10B20101-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Motor => "10B20102-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Light => "10B20103-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Sound => "10B20104-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Sensor => "10B20106-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Button => "10B20107-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Battery => "10B20108-5B3B-4571-9508-CF3EFCD7BBAE",
            Characteristic::Configuration => "10B201FF-5B3B-4571-9508-CF3EFCD7BBAE",
        }
    }

    /// The characteristic with this UUID, if it is one of the cube's.
    pub fn from_uuid(uuid: u128) -> Option<Characteristic> {
        Characteristic::ALL.into_iter().find(|c| c.uuid() == uuid)
    }

    /// The short name used on the command line: `id`, `motor`, `light`, `sound`, `sensor`,
    /// `button`, `battery`, `config`.
    pub const fn short_name(self) -> &'static str {
        match self {
            Characteristic::Id => "id",
            Characteristic::Motor => "motor",
            Characteristic::Light => "light",
            Characteristic::Sound => "sound",
            Characteristic::Sensor => "sensor",
            Characteristic::Button => "button",
            Characteristic::Battery => "battery",
            Characteristic::Configuration => "config",
        }
    }

    /// The descriptor text the spec gives (e.g. "Motor Control").
    pub const fn descriptor(self) -> &'static str {
        match self {
            Characteristic::Id => "ID Information",
            Characteristic::Motor => "Motor Control",
            Characteristic::Light => "Light Control",
            Characteristic::Sound => "Sound Control",
            Characteristic::Sensor => "Sensor Information",
            Characteristic::Button => "Button Information",
            Characteristic::Battery => "Battery Information",
            Characteristic::Configuration => "Configuration",
        }
    }

    /// Whether the cube sends notifications on this characteristic.
    pub const fn notifies(self) -> bool {
        !matches!(self, Characteristic::Light | Characteristic::Sound)
    }

    /// How writes to this characteristic are sent, or `None` if it is not writable.
    pub const fn write_mode(self) -> Option<WriteMode> {
        match self {
            Characteristic::Motor => Some(WriteMode::WithoutResponse),
            Characteristic::Light
            | Characteristic::Sound
            | Characteristic::Sensor
            | Characteristic::Configuration => Some(WriteMode::WithResponse),
            Characteristic::Id | Characteristic::Button | Characteristic::Battery => None,
        }
    }

    /// Parse a characteristic from its short name (also `configuration`, `identification`),
    /// its full UUID (any case, dashes optional), or its `xx` byte written as `0xXX`.
    ///
    /// ```
    /// use sph_toio::protocol::Characteristic;
    /// assert_eq!(Characteristic::parse("motor"), Some(Characteristic::Motor));
    /// assert_eq!(
    ///     Characteristic::parse("10b20106-5b3b-4571-9508-cf3efcd7bbae"),
    ///     Some(Characteristic::Sensor)
    /// );
    /// assert_eq!(Characteristic::parse("0x01ff"), None);
    /// assert_eq!(Characteristic::parse("0xff"), Some(Characteristic::Configuration));
    /// ```
    pub fn parse(text: &str) -> Option<Characteristic> {
        let t = text.trim();
        let by_name = Characteristic::ALL.into_iter().find(|c| t.eq_ignore_ascii_case(c.short_name()));
        if by_name.is_some() {
            return by_name;
        }
        if t.eq_ignore_ascii_case("configuration") {
            return Some(Characteristic::Configuration);
        }
        if t.eq_ignore_ascii_case("identification") {
            return Some(Characteristic::Id);
        }
        if let Some(hex) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
            if hex.len() == 2 {
                let b = u8::from_str_radix(hex, 16).ok()?;
                return Characteristic::ALL.into_iter().find(|c| c.short_id() == b);
            }
            return None;
        }
        parse_uuid(t).and_then(Characteristic::from_uuid)
    }
}

impl core::fmt::Display for Characteristic {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.short_name())
    }
}

/// Parse a 128-bit UUID written as 32 hex digits, optionally with the four dashes of the
/// canonical 8-4-4-4-12 form. Any case. `None` for anything else.
pub fn parse_uuid(text: &str) -> Option<u128> {
    let bytes = text.as_bytes();
    let dashed = bytes.len() == 36;
    if dashed {
        for (i, &b) in bytes.iter().enumerate() {
            let should_dash = matches!(i, 8 | 13 | 18 | 23);
            if should_dash != (b == b'-') {
                return None;
            }
        }
    } else if bytes.len() != 32 {
        return None;
    }
    let mut value: u128 = 0;
    for &b in bytes.iter().filter(|&&b| b != b'-') {
        let digit = (b as char).to_digit(16)?;
        value = (value << 4) | digit as u128;
    }
    Some(value)
}

/// Anything the central writes to the cube, grouped by characteristic.
///
/// Build one from any per-characteristic command with `From`/`into()`. (Named `Command`
/// before; renamed so that it no longer collides with the controllers' `sph_core::controller::Command`.)
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(into = "serde_repr::CommandRepr", try_from = "serde_repr::CommandRepr"))]
pub enum CubeCommand {
    /// A write to the motor characteristic (sent without response).
    Motor(MotorCommand),
    /// A write to the light characteristic.
    Light(LightCommand),
    /// A write to the sound characteristic.
    Sound(SoundCommand),
    /// A request written to the sensor characteristic.
    Sensor(SensorRequest),
    /// A write to the configuration characteristic.
    Configuration(ConfigurationCommand),
}

impl CubeCommand {
    /// Stop both motors now: motor control `01 01 01 00 02 01 00`.
    pub const STOP: CubeCommand = CubeCommand::Motor(MotorCommand::Control(MotorControl::STOP));

    /// The characteristic this command is written to.
    pub const fn characteristic(&self) -> Characteristic {
        match self {
            CubeCommand::Motor(_) => Characteristic::Motor,
            CubeCommand::Light(_) => Characteristic::Light,
            CubeCommand::Sound(_) => Characteristic::Sound,
            CubeCommand::Sensor(_) => Characteristic::Sensor,
            CubeCommand::Configuration(_) => Characteristic::Configuration,
        }
    }

    /// How it must be written: without response for the motor, with response otherwise.
    pub const fn write_mode(&self) -> WriteMode {
        match self {
            CubeCommand::Motor(_) => WriteMode::WithoutResponse,
            _ => WriteMode::WithResponse,
        }
    }

    /// Encode into a frame.
    ///
    /// # Errors
    /// [`EncodeError`] when a field is out of the range the spec allows (the cube would
    /// silently drop the write).
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        match self {
            CubeCommand::Motor(c) => c.encode(),
            CubeCommand::Light(c) => c.encode(),
            CubeCommand::Sound(c) => c.encode(),
            CubeCommand::Sensor(c) => c.encode(),
            CubeCommand::Configuration(c) => c.encode(),
        }
    }

    /// Decode bytes written to `characteristic` (the cube's side of a write).
    ///
    /// # Errors
    /// [`DecodeError`] for an empty, short, long or unknown payload, an out-of-range value, or
    /// a characteristic that is not writable.
    pub fn decode(characteristic: Characteristic, bytes: &[u8]) -> Result<CubeCommand, DecodeError> {
        match characteristic {
            Characteristic::Motor => MotorCommand::decode(bytes).map(CubeCommand::Motor),
            Characteristic::Light => LightCommand::decode(bytes).map(CubeCommand::Light),
            Characteristic::Sound => SoundCommand::decode(bytes).map(CubeCommand::Sound),
            Characteristic::Sensor => SensorRequest::decode(bytes).map(CubeCommand::Sensor),
            Characteristic::Configuration => {
                ConfigurationCommand::decode(bytes).map(CubeCommand::Configuration)
            }
            Characteristic::Id | Characteristic::Button | Characteristic::Battery => {
                Err(DecodeError::NotWritable { characteristic })
            }
        }
    }
}

macro_rules! impl_from {
    ($outer:ident :: $variant:ident ( $inner:ty )) => {
        impl From<$inner> for $outer {
            fn from(value: $inner) -> Self {
                $outer::$variant(value)
            }
        }
    };
}

impl_from!(CubeCommand::Motor(MotorCommand));
impl_from!(CubeCommand::Light(LightCommand));
impl_from!(CubeCommand::Sound(SoundCommand));
impl_from!(CubeCommand::Sensor(SensorRequest));
impl_from!(CubeCommand::Configuration(ConfigurationCommand));

macro_rules! impl_from_leaf {
    ($leaf:ty => $mid:ident :: $midv:ident => $outer:ident :: $outv:ident) => {
        impl From<$leaf> for $outer {
            fn from(value: $leaf) -> Self {
                $outer::$outv($mid::$midv(value))
            }
        }
    };
}

impl_from_leaf!(MotorControl => MotorCommand::Control => CubeCommand::Motor);
impl_from_leaf!(MotorControlWithDuration => MotorCommand::ControlWithDuration => CubeCommand::Motor);
impl_from_leaf!(MotorControlWithTarget => MotorCommand::ControlWithTarget => CubeCommand::Motor);
impl_from_leaf!(MotorControlWithMultipleTargets => MotorCommand::ControlWithMultipleTargets => CubeCommand::Motor);
impl_from_leaf!(MotorControlWithAcceleration => MotorCommand::ControlWithAcceleration => CubeCommand::Motor);
impl_from_leaf!(LightOn => LightCommand::On => CubeCommand::Light);
impl_from_leaf!(LightSequence => LightCommand::Sequence => CubeCommand::Light);
impl_from_leaf!(SmoothBlink => LightCommand::SmoothBlink => CubeCommand::Light);
impl_from_leaf!(SoundEffect => SoundCommand::Effect => CubeCommand::Sound);
impl_from_leaf!(MidiSequence => SoundCommand::Midi => CubeCommand::Sound);

/// Anything the cube notifies (or returns on a read), grouped by characteristic.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(into = "serde_repr::NotificationRepr", try_from = "serde_repr::NotificationRepr")
)]
pub enum Notification {
    /// From the ID information characteristic.
    Id(IdInformation),
    /// From the motor characteristic.
    Motor(MotorNotification),
    /// From the sensor characteristic.
    Sensor(SensorInformation),
    /// From the button characteristic.
    Button(ButtonInformation),
    /// From the battery characteristic.
    Battery(BatteryInformation),
    /// From the configuration characteristic.
    Configuration(ConfigurationResponse),
}

impl_from!(Notification::Id(IdInformation));
impl_from!(Notification::Motor(MotorNotification));
impl_from!(Notification::Sensor(SensorInformation));
impl_from!(Notification::Button(ButtonInformation));
impl_from!(Notification::Battery(BatteryInformation));
impl_from!(Notification::Configuration(ConfigurationResponse));

/// A decoded field outside the range the spec documents for it, kept as the wire carried it
/// (the official SDKs decode such values too): e.g. a pitch of 120° or a magnetic direction
/// of 12. Reported by the notifications' `out_of_range` methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct OutOfRange {
    /// The spec's name of the field.
    pub field: &'static str,
    /// The value sent.
    pub value: i64,
    /// The documented range.
    pub expected: &'static str,
}

impl core::fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{} = {} is outside the documented range {}", self.field, self.value, self.expected)
    }
}

impl Notification {
    /// The first field outside the spec's documented range, if any (ID and sensor
    /// notifications; the others refuse such values when decoding).
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        match self {
            Notification::Id(i) => i.out_of_range(),
            Notification::Sensor(s) => s.out_of_range(),
            _ => None,
        }
    }

    /// The characteristic this notification comes from.
    pub const fn characteristic(&self) -> Characteristic {
        match self {
            Notification::Id(_) => Characteristic::Id,
            Notification::Motor(_) => Characteristic::Motor,
            Notification::Sensor(_) => Characteristic::Sensor,
            Notification::Button(_) => Characteristic::Button,
            Notification::Battery(_) => Characteristic::Battery,
            Notification::Configuration(_) => Characteristic::Configuration,
        }
    }

    /// Decode a notification (or read value) from `characteristic`. Never panics.
    ///
    /// # Errors
    /// [`DecodeError`] for an empty, short, long or unknown payload, an out-of-range value, or
    /// a characteristic that never notifies (light, sound).
    pub fn decode(characteristic: Characteristic, bytes: &[u8]) -> Result<Notification, DecodeError> {
        match characteristic {
            Characteristic::Id => IdInformation::decode(bytes).map(Notification::Id),
            Characteristic::Motor => MotorNotification::decode(bytes).map(Notification::Motor),
            Characteristic::Sensor => SensorInformation::decode(bytes).map(Notification::Sensor),
            Characteristic::Button => ButtonInformation::decode(bytes).map(Notification::Button),
            Characteristic::Battery => BatteryInformation::decode(bytes).map(Notification::Battery),
            Characteristic::Configuration => {
                ConfigurationResponse::decode(bytes).map(Notification::Configuration)
            }
            Characteristic::Light | Characteristic::Sound => {
                Err(DecodeError::NoNotifications { characteristic })
            }
        }
    }

    /// Encode as the cube would send it (for fakes and simulators).
    ///
    /// # Errors
    /// [`EncodeError`] when a field is outside the range the spec gives for it.
    pub fn encode(&self) -> Result<Frame, EncodeError> {
        match self {
            Notification::Id(n) => n.encode(),
            Notification::Motor(n) => n.encode(),
            Notification::Sensor(n) => n.encode(),
            Notification::Button(n) => n.encode(),
            Notification::Battery(n) => n.encode(),
            Notification::Configuration(n) => n.encode(),
        }
    }
}

/// Either direction of traffic on one characteristic, as told apart by its type byte.
///
/// On every characteristic the type bytes of writes and of notifications are disjoint, so a
/// payload can be decoded without knowing which way it went.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // Commands are stored inline: no allocation.
pub enum Message {
    /// Something the central wrote.
    Command(CubeCommand),
    /// Something the cube notified.
    Notification(Notification),
}

impl Message {
    /// Decode a payload seen on `characteristic`, as a notification when the characteristic
    /// notifies and the type byte is a notification's, else as a command.
    ///
    /// # Errors
    /// [`DecodeError`]: the notification's error when the type byte is a known notification
    /// type (or the characteristic is not writable), else the command's error.
    pub fn decode(characteristic: Characteristic, bytes: &[u8]) -> Result<Message, DecodeError> {
        if !characteristic.notifies() {
            return CubeCommand::decode(characteristic, bytes).map(Message::Command);
        }
        match Notification::decode(characteristic, bytes) {
            Ok(n) => Ok(Message::Notification(n)),
            Err(e @ DecodeError::UnknownType { .. }) if characteristic.write_mode().is_some() => {
                match CubeCommand::decode(characteristic, bytes) {
                    Ok(c) => Ok(Message::Command(c)),
                    Err(DecodeError::UnknownType { .. }) => Err(e),
                    Err(other) => Err(other),
                }
            }
            Err(e) => Err(e),
        }
    }
}
