//! Every decode and encode error path: empty, short, long, unknown type, out of range,
//! wrong direction, and values refused at construction/encode; and the numeric fields a
//! notification carries outside the spec's range, decoded as sent and flagged.

use sph_toio::protocol::*;
use sph_toio::{Characteristic as Ch, CubeCommand, Notification};

fn n(ch: Ch, b: &[u8]) -> DecodeError {
    Notification::decode(ch, b).expect_err("must not decode")
}

fn c(ch: Ch, b: &[u8]) -> DecodeError {
    CubeCommand::decode(ch, b).expect_err("must not decode")
}

#[track_caller]
fn short(e: DecodeError, want_expected: usize, want_actual: usize) {
    match e {
        DecodeError::TooShort { expected, actual, .. } => {
            assert_eq!((expected, actual), (want_expected, want_actual), "{e}")
        }
        other => panic!("expected TooShort, got {other:?}"),
    }
}

#[track_caller]
fn long(e: DecodeError, want_expected: usize, want_actual: usize) {
    match e {
        DecodeError::TooLong { expected, actual, .. } => {
            assert_eq!((expected, actual), (want_expected, want_actual), "{e}")
        }
        other => panic!("expected TooLong, got {other:?}"),
    }
}

#[track_caller]
fn range(e: DecodeError, want_field: &str, want_value: i64) {
    match e {
        DecodeError::OutOfRange { field, value, .. } => {
            assert_eq!((field, value), (want_field, want_value), "{e}")
        }
        other => panic!("expected OutOfRange({want_field}), got {other:?}"),
    }
}

/// Decoded as sent, with the field outside the spec's range reported.
#[track_caller]
fn flagged(ch: Ch, b: &[u8], want_field: &str, want_value: i64) {
    let got = Notification::decode(ch, b).unwrap_or_else(|e| panic!("must decode: {e}"));
    let r = got.out_of_range().unwrap_or_else(|| panic!("expected {want_field} flagged in {got:?}"));
    assert_eq!((r.field, r.value), (want_field, want_value), "{r}");
}

#[track_caller]
fn unknown(e: DecodeError, want_ch: Ch, want_tag: u8) {
    assert_eq!(e, DecodeError::UnknownType { characteristic: want_ch, tag: want_tag });
}

#[test]
fn empty_payloads() {
    for ch in Ch::NOTIFYING {
        assert_eq!(n(ch, &[]), DecodeError::Empty { characteristic: ch }, "{ch}");
    }
    for ch in [Ch::Motor, Ch::Light, Ch::Sound, Ch::Sensor, Ch::Configuration] {
        assert_eq!(c(ch, &[]), DecodeError::Empty { characteristic: ch }, "{ch}");
    }
}

#[test]
fn wrong_direction() {
    assert_eq!(n(Ch::Light, &[0x01]), DecodeError::NoNotifications { characteristic: Ch::Light });
    assert_eq!(n(Ch::Sound, &[0x01]), DecodeError::NoNotifications { characteristic: Ch::Sound });
    for ch in [Ch::Id, Ch::Button, Ch::Battery] {
        assert_eq!(c(ch, &[0x01]), DecodeError::NotWritable { characteristic: ch });
    }
    assert_eq!(n(Ch::Light, &[0x01]).to_string(), "light is write-only: it sends no notifications");
}

#[test]
fn unknown_types() {
    unknown(n(Ch::Id, &[0x05]), Ch::Id, 0x05);
    unknown(n(Ch::Motor, &[0x01, 0, 0]), Ch::Motor, 0x01); // a write tag is not a notification
    unknown(c(Ch::Motor, &[0x06]), Ch::Motor, 0x06);
    unknown(c(Ch::Motor, &[0x83, 0, 0]), Ch::Motor, 0x83);
    unknown(n(Ch::Sensor, &[0x04]), Ch::Sensor, 0x04);
    unknown(c(Ch::Sensor, &[0x84]), Ch::Sensor, 0x84);
    unknown(n(Ch::Button, &[0x02, 0x80]), Ch::Button, 0x02);
    unknown(c(Ch::Light, &[0x05]), Ch::Light, 0x05);
    unknown(c(Ch::Sound, &[0x04]), Ch::Sound, 0x04);
    unknown(c(Ch::Configuration, &[0x02, 0x00]), Ch::Configuration, 0x02);
    unknown(n(Ch::Configuration, &[0x9A, 0x00, 0x00]), Ch::Configuration, 0x9A);
    assert_eq!(n(Ch::Sensor, &[0x04]).to_string(), "sensor: unknown message type 0x04");
    // Message: unknown in both directions reports the notification side.
    unknown(Message::decode(Ch::Motor, &[0x42]).unwrap_err(), Ch::Motor, 0x42);
    unknown(Message::decode(Ch::Light, &[0x42]).unwrap_err(), Ch::Light, 0x42);
}

#[test]
fn short_and_long_motor() {
    short(c(Ch::Motor, &[0x01, 0x01, 0x01, 0x64, 0x02, 0x02]), 7, 6);
    long(c(Ch::Motor, &[0x01, 0x01, 0x01, 0x64, 0x02, 0x02, 0x14, 0x00]), 7, 8);
    short(c(Ch::Motor, &[0x02, 0x01, 0x01, 0x64, 0x02, 0x02, 0x14]), 8, 7);
    long(c(Ch::Motor, &[0x02, 0x01, 0x01, 0x64, 0x02, 0x02, 0x14, 0x0A, 0x00]), 8, 9);
    short(c(Ch::Motor, &[0x03; 12]), 13, 12);
    long(c(Ch::Motor, &[0x03; 14]), 13, 14);
    short(c(Ch::Motor, &[0x04, 0, 5, 0, 80, 0, 0, 0]), 14, 8); // no target at all
    short(c(Ch::Motor, &[0x04, 0, 5, 0, 80, 0, 0, 0, 1, 0, 1, 0, 0, 0, 9]), 20, 15); // 1.17 targets
    let mut thirty = vec![0x04, 0, 5, 0, 80, 0, 0, 0];
    thirty.extend_from_slice(&[0; 6 * 30]);
    long(c(Ch::Motor, &thirty), 8 + 6 * 29, 8 + 6 * 30);
    short(c(Ch::Motor, &[0x05; 8]), 9, 8);
    long(c(Ch::Motor, &[0x05; 10]), 9, 10);
    short(n(Ch::Motor, &[0x83, 0]), 3, 2);
    long(n(Ch::Motor, &[0x84, 0, 0, 0]), 3, 4);
    short(n(Ch::Motor, &[0xE0, 0]), 3, 2);
    long(n(Ch::Motor, &[0xE0, 0, 0, 0]), 3, 4);
}

#[test]
fn out_of_range_motor() {
    range(c(Ch::Motor, &[0x01, 0x01, 0x03, 0x64, 0x02, 0x02, 0x14]), "motor rotation direction", 3);
    range(c(Ch::Motor, &[0x01, 0x03, 0x01, 0x64, 0x02, 0x02, 0x14]), "ID of motor controlled", 3);
    range(c(Ch::Motor, &[0x01, 0x01, 0x01, 0x64, 0x01, 0x02, 0x14]), "ID of motor controlled", 1); // twice
    let base = [0x03, 0x00, 0x05, 0x00, 0x50, 0x00, 0x00, 0xBC, 0x02, 0x82, 0x01, 0x5A, 0x00];
    let with = |i: usize, v: u8| {
        let mut b = base;
        b[i] = v;
        b
    };
    range(c(Ch::Motor, &with(4, 9)), "maximum motor speed", 9);
    range(c(Ch::Motor, &with(3, 3)), "movement type", 3);
    range(c(Ch::Motor, &with(5, 4)), "motor speed change type", 4);
    range(c(Ch::Motor, &with(12, 0xE0)), "rotation type (top 3 bits of the angle)", 7);
    let multi = [0x04, 0, 5, 0, 80, 0, 0, 2, 1, 0, 1, 0, 0, 0];
    range(c(Ch::Motor, &multi), "write operation addition setting", 2);
    let acc = [0x05, 0x32, 0x05, 0x0F, 0x00, 0x00, 0x00, 0x00, 0x64];
    for (i, field) in
        [(5, "rotational direction"), (6, "direction of cube travel"), (7, "priority designation")]
    {
        let mut b = acc;
        b[i] = 2;
        range(c(Ch::Motor, &b), field, 2);
    }
    range(n(Ch::Motor, &[0x83, 0x00, 0x08]), "response content", 8);
}

#[test]
fn id_errors() {
    short(n(Ch::Id, &[0x01; 12]), 13, 12);
    long(n(Ch::Id, &[0x01; 14]), 13, 14);
    short(n(Ch::Id, &[0x02, 0, 0, 0x38, 0, 0x15]), 7, 6);
    long(n(Ch::Id, &[0x02, 0, 0, 0x38, 0, 0x15, 0, 0]), 7, 8);
    long(n(Ch::Id, &[0x03, 0x00]), 1, 2);
    long(n(Ch::Id, &[0x04, 0x00]), 1, 2);
    let mut p = [0x01, 0xC5, 0x02, 0x7F, 0x01, 0x69, 0x01, 0xBC, 0x02, 0x82, 0x01, 0x32, 0x01];
    flagged(Ch::Id, &p, "center angle", 361);
    p[5] = 0x32;
    p[11] = 0xFF;
    flagged(Ch::Id, &p, "sensor angle", 0x01FF);
    flagged(Ch::Id, &[0x02, 0, 0, 0x38, 0, 0x69, 0x01], "cube angle", 361);
}

#[test]
fn sensor_errors() {
    long(c(Ch::Sensor, &[0x81, 0x00]), 1, 2);
    long(c(Ch::Sensor, &[0x82, 0x00]), 1, 2);
    short(c(Ch::Sensor, &[0x83]), 2, 1);
    long(c(Ch::Sensor, &[0x83, 0x01, 0x00]), 2, 3);
    range(c(Ch::Sensor, &[0x83, 0x04]), "type of notification content", 4);
    // Motion: 3, 5 or 6 bytes.
    short(n(Ch::Sensor, &[0x01, 0x01]), 3, 2);
    short(n(Ch::Sensor, &[0x01, 0x01, 0x00, 0x00]), 5, 4);
    long(n(Ch::Sensor, &[0x01, 0x01, 0x00, 0x00, 0x01, 0x00, 0x00]), 6, 7);
    range(n(Ch::Sensor, &[0x01, 0x02, 0x00, 0x00, 0x01, 0x00]), "horizontal detection", 2);
    range(n(Ch::Sensor, &[0x01, 0x01, 0x02, 0x00, 0x01, 0x00]), "collision detection", 2);
    range(n(Ch::Sensor, &[0x01, 0x01, 0x00, 0x02, 0x01, 0x00]), "double-tap detection", 2);
    range(n(Ch::Sensor, &[0x01, 0x01, 0x00, 0x00, 0x07, 0x00]), "posture detection", 7);
    range(n(Ch::Sensor, &[0x01, 0x01, 0x00, 0x00, 0x00, 0x00]), "posture detection", 0);
    flagged(Ch::Sensor, &[0x01, 0x01, 0x00, 0x00, 0x01, 0x0B], "shake detection", 11);
    // Magnetic: 2 or 6 bytes.
    short(n(Ch::Sensor, &[0x02]), 2, 1);
    short(n(Ch::Sensor, &[0x02, 0x00, 0x00]), 6, 3);
    long(n(Ch::Sensor, &[0x02, 0, 0, 0, 0, 0, 0]), 6, 7);
    flagged(Ch::Sensor, &[0x02, 0x07], "magnet state", 7);
    flagged(Ch::Sensor, &[0x02, 0x00, 0x00, 0x0B, 0x00, 0x00], "direction of magnetic force (X axis)", 11);
    flagged(Ch::Sensor, &[0x02, 0x00, 0x00, 0x00, 0xF5, 0x00], "direction of magnetic force (Y axis)", -11);
    flagged(Ch::Sensor, &[0x02, 0x00, 0x00, 0x00, 0x00, 0x80], "direction of magnetic force (Z axis)", -128);
    // Posture angle.
    short(n(Ch::Sensor, &[0x03]), 2, 1);
    range(n(Ch::Sensor, &[0x03, 0x00]), "type of notification content", 0);
    short(n(Ch::Sensor, &[0x03, 0x01, 0, 0, 0, 0, 0]), 8, 7);
    long(n(Ch::Sensor, &[0x03, 0x01, 0, 0, 0, 0, 0, 0, 0]), 8, 9);
    short(n(Ch::Sensor, &[0x03, 0x02, 0, 0, 0, 0, 0, 0, 0, 0]), 18, 10);
    short(n(Ch::Sensor, &[0x03, 0x03, 0, 0, 0, 0, 0, 0]), 14, 8);
    long(n(Ch::Sensor, &[0x03, 0x03, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]), 14, 15);
    flagged(Ch::Sensor, &[0x03, 0x01, 0xB5, 0x00, 0x00, 0x00, 0x00, 0x00], "roll", 181);
    flagged(Ch::Sensor, &[0x03, 0x01, 0x4C, 0xFF, 0x00, 0x00, 0x00, 0x00], "roll", -180);
    flagged(Ch::Sensor, &[0x03, 0x01, 0x00, 0x00, 0x5B, 0x00, 0x00, 0x00], "pitch", 91);
    flagged(Ch::Sensor, &[0x03, 0x01, 0x00, 0x00, 0x00, 0x00, 0x4C, 0xFF], "yaw", -180);
}

#[test]
fn button_and_battery_errors() {
    short(n(Ch::Button, &[0x01]), 2, 1);
    long(n(Ch::Button, &[0x01, 0x80, 0x00]), 2, 3);
    range(n(Ch::Button, &[0x01, 0x81]), "button state", 0x81);
    long(n(Ch::Battery, &[0x50, 0x00]), 1, 2);
    range(n(Ch::Battery, &[101]), "battery level", 101);
}

#[test]
fn light_errors() {
    short(c(Ch::Light, &[0x03, 0x10, 0x01, 0x01, 0xFF, 0x00]), 7, 6);
    long(c(Ch::Light, &[0x03, 0x10, 0x01, 0x01, 0xFF, 0x00, 0x00, 0x00]), 7, 8);
    range(c(Ch::Light, &[0x03, 0x10, 0x02, 0x01, 0xFF, 0x00, 0x00]), "number of lights", 2);
    range(c(Ch::Light, &[0x03, 0x10, 0x01, 0x02, 0xFF, 0x00, 0x00]), "light ID", 2);
    short(c(Ch::Light, &[0x04, 0x00]), 3, 2);
    range(c(Ch::Light, &[0x04, 0x00, 0x00]), "number of operations", 0);
    range(c(Ch::Light, &[0x04, 0x00, 30]), "number of operations", 30);
    short(c(Ch::Light, &[0x04, 0x00, 0x02, 0x1E, 0x01, 0x01, 0x00, 0xFF, 0x00]), 15, 9);
    long(c(Ch::Light, &[0x04, 0x00, 0x01, 0x1E, 0x01, 0x01, 0x00, 0xFF, 0x00, 0x00]), 9, 10);
    range(
        c(Ch::Light, &[0x04, 0x00, 0x01, 0x00, 0x01, 0x01, 0x00, 0xFF, 0x00]),
        "light operation duration",
        0,
    );
    long(c(Ch::Light, &[0x01, 0x00]), 1, 2);
    short(c(Ch::Light, &[0x02, 0x01]), 3, 2);
    range(c(Ch::Light, &[0x02, 0x01, 0x02]), "light ID", 2);
    short(c(Ch::Light, &[0x70, 0, 1, 1, 50, 0, 0]), 8, 7);
    range(c(Ch::Light, &[0x70, 0, 1, 1, 9, 0, 0, 0]), "smooth blink period", 9);
}

#[test]
fn sound_errors() {
    short(c(Ch::Sound, &[0x02, 0x04]), 3, 2);
    long(c(Ch::Sound, &[0x02, 0x04, 0xFF, 0x00]), 3, 4);
    range(c(Ch::Sound, &[0x02, 11, 0xFF]), "sound effect ID", 11);
    short(c(Ch::Sound, &[0x03, 0x00]), 3, 2);
    range(c(Ch::Sound, &[0x03, 0x00, 0x00]), "number of operations", 0);
    range(c(Ch::Sound, &[0x03, 0x00, 60]), "number of operations", 60);
    short(c(Ch::Sound, &[0x03, 0x00, 0x02, 0x1E, 0x3C, 0xFF]), 9, 6);
    long(c(Ch::Sound, &[0x03, 0x00, 0x01, 0x1E, 0x3C, 0xFF, 0x00]), 6, 7);
    range(c(Ch::Sound, &[0x03, 0x00, 0x01, 0x00, 0x3C, 0xFF]), "MIDI operation duration", 0);
    range(c(Ch::Sound, &[0x03, 0x00, 0x01, 0x1E, 129, 0xFF]), "MIDI note number", 129);
    long(c(Ch::Sound, &[0x01, 0x00]), 1, 2);
}

#[test]
fn configuration_errors() {
    short(c(Ch::Configuration, &[0x01]), 2, 1);
    long(c(Ch::Configuration, &[0x01, 0x00, 0x00]), 2, 3);
    range(c(Ch::Configuration, &[0x05, 0x00, 0]), "horizontal detection threshold", 0);
    range(c(Ch::Configuration, &[0x05, 0x00, 46]), "horizontal detection threshold", 46);
    range(c(Ch::Configuration, &[0x06, 0x00, 11]), "collision detection threshold", 11);
    range(c(Ch::Configuration, &[0x17, 0x00, 8]), "double-tap detection time interval", 8);
    short(c(Ch::Configuration, &[0x18, 0x00, 0x01]), 4, 3);
    range(c(Ch::Configuration, &[0x18, 0x00, 0x01, 0x02]), "notification condition", 2);
    long(c(Ch::Configuration, &[0x19, 0x00, 0x0A, 0x00]), 3, 4);
    range(c(Ch::Configuration, &[0x1B, 0x00, 0x03, 0x01, 0x01]), "function setting", 3);
    short(c(Ch::Configuration, &[0x1B, 0x00, 0x01]), 5, 3); // the v2.2.0 form is not accepted
    range(c(Ch::Configuration, &[0x1B, 0x00, 0x01, 0x01, 0x02]), "notification condition", 2);
    range(c(Ch::Configuration, &[0x1C, 0x00, 0x02]), "motor speed information setting value", 2);
    range(c(Ch::Configuration, &[0x1D, 0x00, 0x04, 0x01, 0x01]), "type of notification content", 4);
    short(c(Ch::Configuration, &[0x1E, 0x00, 0x01]), 4, 3);
    range(c(Ch::Configuration, &[0x30, 0x00, 0x05, 0x00, 0x50, 0x00]), "connection interval minimum", 5);
    range(c(Ch::Configuration, &[0x30, 0x00, 0x08, 0x00, 0x81, 0x0C]), "connection interval maximum", 0x0C81);
    range(c(Ch::Configuration, &[0x30, 0x00, 0x50, 0x00, 0x08, 0x00]), "connection interval minimum", 0x50);
    short(c(Ch::Configuration, &[0x30, 0x00, 0x08, 0x00, 0x50]), 6, 5);
    long(c(Ch::Configuration, &[0x31, 0x00, 0x00]), 2, 3);
    long(c(Ch::Configuration, &[0x32, 0x00, 0x00]), 2, 3);
    range(c(Ch::Configuration, &[0x33, 0x00, 0x03]), "mute mode", 3);
    short(c(Ch::Configuration, &[0x34, 0x00]), 3, 2);
    long(c(Ch::Configuration, &[0x0F, 0x00]), 1, 2);
    // Responses.
    short(n(Ch::Configuration, &[0x81, 0x00, b'2', b'.', b'4', b'.']), 7, 6);
    long(n(Ch::Configuration, &[0x81, 0x00, b'2', b'.', b'4', b'.', b'0', b'0']), 7, 8);
    assert_eq!(
        n(Ch::Configuration, &[0x81, 0x00, 0xFF, b'.', b'4', b'.', b'0']),
        DecodeError::InvalidUtf8 { characteristic: Ch::Configuration, field: "BLE protocol version" }
    );
    for code in [0x98, 0x99, 0x9B, 0x9C, 0x9D, 0x9E, 0xB0, 0xB3, 0xB4, 0x8F] {
        short(n(Ch::Configuration, &[code, 0x00]), 3, 2);
        long(n(Ch::Configuration, &[code, 0x00, 0x00, 0x00]), 3, 4);
    }
    short(n(Ch::Configuration, &[0xB1, 0x00, 0x08, 0x00, 0x50]), 6, 5);
    long(n(Ch::Configuration, &[0xB2, 0x00, 0x08, 0x00, 0x00]), 4, 5);
    short(n(Ch::Configuration, &[0xF0; 19]), 20, 19);
    long(n(Ch::Configuration, &[0xF0; 21]), 20, 21);
}

#[test]
fn messages_name_the_problem() {
    assert_eq!(c(Ch::Motor, &[0x01, 0x01, 0x01]).to_string(), "motor: motor control needs 7 bytes, got 3");
    assert_eq!(
        n(Ch::Battery, &[0x50, 0x00]).to_string(),
        "battery: battery information takes 1 bytes, got 2"
    );
    let flagged = Notification::decode(Ch::Id, &[0x02, 0, 0, 0x38, 0, 0x69, 0x01]).unwrap().out_of_range();
    assert_eq!(
        flagged.map(|r| r.to_string()).as_deref(),
        Some("cube angle = 361 is outside the documented range 0..=360 degrees")
    );
}

// ---- Refused at construction / encode ---------------------------------------------------

fn enc(cmd: impl Into<CubeCommand>) -> EncodeError {
    cmd.into().encode().expect_err("must be refused")
}

#[track_caller]
fn erange(e: EncodeError, want_field: &str, want_value: i64) {
    match e {
        EncodeError::OutOfRange { field, value, .. } => {
            assert_eq!((field, value), (want_field, want_value), "{e}")
        }
        other => panic!("expected OutOfRange({want_field}), got {other:?}"),
    }
}

fn target_cmd(max_speed: u8, target: Target) -> MotorControlWithTarget {
    MotorControlWithTarget {
        control_id: 0,
        timeout: 0,
        movement_type: MovementType::MoveWhileRotating,
        max_speed,
        speed_change_type: SpeedChangeType::Constant,
        target,
    }
}

#[test]
fn motor_refusals() {
    erange(MotorControl::new(256, 0).unwrap_err(), "left", 256);
    erange(MotorControl::new(0, -256).unwrap_err(), "right", -256);
    erange(MotorControl { left: i16::MIN, right: 0 }.to_bytes().unwrap_err(), "left", i16::MIN as i64);
    erange(MotorControlWithDuration::new(0, 300, 10).unwrap_err(), "right", 300);
    assert!(MotorControl::new(255, -255).is_ok());
    erange(enc(target_cmd(9, Target::at(1, 1, 0))), "maximum motor speed", 9);
    erange(enc(target_cmd(10, Target::at(1, 1, 8192))), "target angle", 8192);
    let t = Target { x: Some(0xFFFF), y: Some(1), angle: 0, rotation_type: RotationType::Absolute };
    erange(enc(target_cmd(10, t)), "target x", 0xFFFF);
    let t = Target { x: None, y: Some(0xFFFF), angle: 0, rotation_type: RotationType::Absolute };
    erange(enc(target_cmd(10, t)), "target y", 0xFFFF);
    let empty = MotorControlWithMultipleTargets {
        control_id: 0,
        timeout: 0,
        movement_type: MovementType::MoveWhileRotating,
        max_speed: 50,
        speed_change_type: SpeedChangeType::Constant,
        addition_setting: AdditionSetting::Overwrite,
        targets: heapless::Vec::new(),
    };
    assert_eq!(enc(empty.clone()), EncodeError::Count { field: "targets", count: 0, min: 1, max: 29 });
    let mut bad = empty;
    bad.targets.push(Target::at(1, 1, 0)).unwrap();
    bad.max_speed = 5;
    erange(enc(bad), "maximum motor speed", 5);
}

#[test]
fn light_and_sound_refusals() {
    let seq = LightSequence { repeat: 0, operations: heapless::Vec::new() };
    assert!(matches!(enc(seq), EncodeError::Count { field: "light operations", count: 0, .. }));
    let ops = [LightOperation { duration: 0, red: 1, green: 2, blue: 3 }];
    erange(
        enc(LightSequence { repeat: 0, operations: heapless::Vec::from_slice(&ops).unwrap() }),
        "light operation duration",
        0,
    );
    erange(enc(SmoothBlink { count: 0, period: 9, red: 0, green: 0, blue: 0 }), "smooth blink period", 9);
    let midi = MidiSequence { repeat: 1, operations: heapless::Vec::new() };
    assert!(matches!(enc(midi), EncodeError::Count { field: "MIDI operations", .. }));
    let ops = [MidiOperation { duration: 1, note: 129, volume: 1 }];
    erange(
        enc(MidiSequence { repeat: 0, operations: heapless::Vec::from_slice(&ops).unwrap() }),
        "MIDI note number",
        129,
    );
    let ops = [MidiOperation { duration: 0, note: 60, volume: 1 }];
    erange(
        enc(MidiSequence { repeat: 0, operations: heapless::Vec::from_slice(&ops).unwrap() }),
        "MIDI operation duration",
        0,
    );
}

#[test]
fn configuration_refusals() {
    use ConfigurationCommand as C;
    erange(enc(C::HorizontalDetectionThreshold { threshold: 0 }), "horizontal detection threshold", 0);
    erange(enc(C::HorizontalDetectionThreshold { threshold: 46 }), "horizontal detection threshold", 46);
    erange(enc(C::CollisionDetectionThreshold { threshold: 0 }), "collision detection threshold", 0);
    erange(enc(C::CollisionDetectionThreshold { threshold: 11 }), "collision detection threshold", 11);
    erange(enc(C::DoubleTapInterval { interval: 8 }), "double-tap detection time interval", 8);
    let ci = |a, b| C::ConnectionIntervalChange(ConnectionInterval { minimum: a, maximum: b });
    erange(enc(ci(Some(5), Some(80))), "connection interval minimum", 5);
    erange(enc(ci(Some(8), Some(0x0C81))), "connection interval maximum", 0x0C81);
    erange(enc(ci(Some(0xFFFF), None)), "connection interval minimum", 0xFFFF);
    assert!(matches!(enc(ci(Some(80), Some(8))), EncodeError::Combination(_)));
    assert!(ci(None, None).encode().is_ok());
}

#[test]
fn notification_refusals() {
    let motion = MotionDetection {
        horizontal: true,
        collision: false,
        double_tap: Some(true),
        posture: None,
        shake: None,
    };
    assert!(matches!(
        Notification::from(SensorInformation::Motion(motion)).encode(),
        Err(EncodeError::Combination(_))
    ));
    let motion = MotionDetection {
        horizontal: true,
        collision: false,
        double_tap: None,
        posture: None,
        shake: Some(1),
    };
    assert!(matches!(
        Notification::from(SensorInformation::Motion(motion)).encode(),
        Err(EncodeError::Combination(_))
    ));
    let motion = MotionDetection {
        horizontal: true,
        collision: false,
        double_tap: Some(false),
        posture: Some(Posture::TopUp),
        shake: Some(11),
    };
    erange(
        Notification::from(SensorInformation::Motion(motion)).encode().unwrap_err(),
        "shake detection",
        11,
    );
    let euler = EulerAngles { roll: 0, pitch: 91, yaw: 0 };
    erange(
        Notification::from(SensorInformation::PostureAngle(PostureAngle::Euler(euler))).encode().unwrap_err(),
        "pitch",
        91,
    );
    let mag = MagneticSensorInformation { magnet_state: 7, force: None };
    erange(Notification::from(SensorInformation::Magnetic(mag)).encode().unwrap_err(), "magnet state", 7);
    erange(Notification::from(BatteryInformation { level: 101 }).encode().unwrap_err(), "battery level", 101);
    let p =
        PositionId { center_x: 0, center_y: 0, center_angle: 361, sensor_x: 0, sensor_y: 0, sensor_angle: 0 };
    erange(Notification::from(IdInformation::PositionId(p)).encode().unwrap_err(), "center angle", 361);
    let v = ProtocolVersion { version: "2.4".try_into().unwrap() };
    assert!(matches!(
        Notification::from(ConfigurationResponse::ProtocolVersion(v)).encode(),
        Err(EncodeError::Count { .. })
    ));
}

#[test]
fn encode_messages_name_the_field() {
    assert_eq!(
        MotorControl::new(300, 0).unwrap_err().to_string(),
        "left = 300 is out of range (expected -255..=255 (sign = direction))"
    );
}
