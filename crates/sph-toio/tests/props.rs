//! Property tests: decoders never panic on any bytes, decode∘encode is the identity on
//! everything that decodes, typed values round-trip, and the unit conversions round-trip and
//! never exceed the configured speed limit.

use proptest::prelude::*;
use sph_toio::Characteristic as Ch;
use sph_toio::mat::{METRES_PER_UNIT, Mat, MatFrame, YAxis};
use sph_toio::protocol::*;
use sph_toio::speed::{self, DeadZonePolicy, METRES_PER_SECOND_PER_UNIT, SpeedConverter};
use sph_toio::{CubeCommand, Notification};

/// Every type byte that means something on some characteristic, so random tails reach the
/// per-message decoders and not only the "unknown type" branch.
const TAGS: &[u8] = &[
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F, 0x17, 0x18, 0x19, 0x1B, 0x1C, 0x1D, 0x1E, 0x30, 0x31,
    0x32, 0x33, 0x34, 0x50, 0x70, 0x80, 0x81, 0x82, 0x83, 0x84, 0x8F, 0x98, 0x99, 0x9B, 0x9C, 0x9D, 0x9E,
    0xB0, 0xB1, 0xB2, 0xB3, 0xB4, 0xE0, 0xF0, 0xFF,
];

fn characteristic() -> impl Strategy<Value = Ch> {
    prop::sample::select(Ch::ALL.to_vec())
}

/// Random payloads: fully random, or a known tag followed by random bytes.
fn payload() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..200),
        (prop::sample::select(TAGS), prop::collection::vec(any::<u8>(), 0..40)).prop_map(|(t, mut v)| {
            v.insert(0, t);
            v
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4096, ..ProptestConfig::default() })]

    /// No decoder panics on any input, on any characteristic, in either direction.
    #[test]
    fn decoders_never_panic(ch in characteristic(), bytes in payload()) {
        let _ = Notification::decode(ch, &bytes);
        let _ = CubeCommand::decode(ch, &bytes);
        let _ = Message::decode(ch, &bytes);
    }

    /// Whatever decodes within the spec's ranges re-encodes, and decoding that gives the same
    /// bytes again; a field outside them is decoded and flagged, and the encoder (which
    /// writes only what the spec allows) refuses it.
    #[test]
    fn decode_encode_is_stable(ch in characteristic(), bytes in payload()) {
        if let Some((n, r)) = Notification::decode(ch, &bytes).ok().and_then(|n| n.out_of_range().map(|r| (n, r))) {
            prop_assert!(n.encode().is_err(), "{r} encoded");
        } else if let Ok(n) = Notification::decode(ch, &bytes) {
            let once = n.encode().expect("a decoded notification encodes");
            let again = Notification::decode(ch, &once).expect("re-decodes");
            prop_assert_eq!(&again.encode().expect("re-encodes"), &once);
            // Notifications have no lenient fields except reserved bytes of configuration
            // responses: elsewhere the bytes come back exactly.
            if ch != Ch::Configuration {
                prop_assert_eq!(once.as_slice(), bytes.as_slice());
            }
        }
        if let Ok(c) = CubeCommand::decode(ch, &bytes) {
            let once = c.encode().expect("a decoded command encodes");
            prop_assert_eq!(CubeCommand::decode(ch, &once).expect("re-decodes"), c);
        }
    }
}

// ---- Typed round trips -----------------------------------------------------------------

fn speed_value() -> impl Strategy<Value = i16> {
    -255i16..=255
}

fn opt_coord() -> impl Strategy<Value = Option<u16>> {
    prop_oneof![Just(None), (0u16..0xFFFF).prop_map(Some)]
}

fn target() -> impl Strategy<Value = Target> {
    (opt_coord(), opt_coord(), 0u16..=0x1FFF, prop::sample::select(RotationType::ALL.to_vec()))
        .prop_map(|(x, y, angle, rotation_type)| Target { x, y, angle, rotation_type })
}

fn motor_command() -> impl Strategy<Value = MotorCommand> {
    let header = (
        any::<u8>(),
        any::<u8>(),
        prop::sample::select(MovementType::ALL.to_vec()),
        10u8..=255,
        prop::sample::select(SpeedChangeType::ALL.to_vec()),
    );
    prop_oneof![
        (speed_value(), speed_value())
            .prop_map(|(left, right)| MotorCommand::Control(MotorControl { left, right })),
        (speed_value(), speed_value(), any::<u8>()).prop_map(|(left, right, duration)| {
            MotorCommand::ControlWithDuration(MotorControlWithDuration { left, right, duration })
        }),
        (header.clone(), target()).prop_map(
            |((control_id, timeout, movement_type, max_speed, speed_change_type), target)| {
                MotorCommand::ControlWithTarget(MotorControlWithTarget {
                    control_id,
                    timeout,
                    movement_type,
                    max_speed,
                    speed_change_type,
                    target,
                })
            }
        ),
        (
            header,
            prop::sample::select(AdditionSetting::ALL.to_vec()),
            prop::collection::vec(target(), 1..=29)
        )
            .prop_map(
                |(
                    (control_id, timeout, movement_type, max_speed, speed_change_type),
                    addition_setting,
                    ts,
                )| {
                    MotorCommand::ControlWithMultipleTargets(MotorControlWithMultipleTargets {
                        control_id,
                        timeout,
                        movement_type,
                        max_speed,
                        speed_change_type,
                        addition_setting,
                        targets: heapless::Vec::from_slice(&ts).unwrap(),
                    })
                }
            ),
        (
            any::<u8>(),
            any::<u8>(),
            any::<u16>(),
            prop::sample::select(RotationalDirection::ALL.to_vec()),
            prop::sample::select(TravelDirection::ALL.to_vec()),
            prop::sample::select(Priority::ALL.to_vec()),
            any::<u8>()
        )
            .prop_map(
                |(
                    translational_speed,
                    acceleration,
                    rotational_velocity,
                    rotational_direction,
                    travel_direction,
                    priority,
                    duration,
                )| {
                    MotorCommand::ControlWithAcceleration(MotorControlWithAcceleration {
                        translational_speed,
                        acceleration,
                        rotational_velocity,
                        rotational_direction,
                        travel_direction,
                        priority,
                        duration,
                    })
                }
            ),
    ]
}

fn light_command() -> impl Strategy<Value = LightCommand> {
    let rgb = (any::<u8>(), any::<u8>(), any::<u8>());
    let op = (1u8..=255, rgb).prop_map(|(duration, (red, green, blue))| LightOperation {
        duration,
        red,
        green,
        blue,
    });
    prop_oneof![
        (any::<u8>(), rgb).prop_map(|(duration, (red, green, blue))| LightCommand::On(LightOn {
            duration,
            red,
            green,
            blue
        })),
        (any::<u8>(), prop::collection::vec(op, 1..=29)).prop_map(|(repeat, ops)| LightCommand::Sequence(
            LightSequence { repeat, operations: heapless::Vec::from_slice(&ops).unwrap() }
        )),
        Just(LightCommand::AllOff),
        Just(LightCommand::Off),
        (any::<u8>(), 10u8..=255, rgb).prop_map(|(count, period, (red, green, blue))| {
            LightCommand::SmoothBlink(SmoothBlink { count, period, red, green, blue })
        }),
    ]
}

fn sound_command() -> impl Strategy<Value = SoundCommand> {
    let op = (1u8..=255, 0u8..=128, any::<u8>()).prop_map(|(duration, note, volume)| MidiOperation {
        duration,
        note,
        volume,
    });
    prop_oneof![
        (prop::sample::select(SoundEffectId::ALL.to_vec()), any::<u8>())
            .prop_map(|(id, volume)| SoundCommand::Effect(SoundEffect { id, volume })),
        (any::<u8>(), prop::collection::vec(op, 1..=59)).prop_map(|(repeat, ops)| SoundCommand::Midi(
            MidiSequence { repeat, operations: heapless::Vec::from_slice(&ops).unwrap() }
        )),
        Just(SoundCommand::Stop),
    ]
}

fn config_command() -> impl Strategy<Value = ConfigurationCommand> {
    use ConfigurationCommand as C;
    let cond = prop::sample::select(NotificationCondition::ALL.to_vec());
    let interval = prop_oneof![Just(None), (6u16..=0x0C80).prop_map(Some)];
    prop_oneof![
        Just(C::ProtocolVersionRequest),
        (1u8..=45).prop_map(|threshold| C::HorizontalDetectionThreshold { threshold }),
        (1u8..=10).prop_map(|threshold| C::CollisionDetectionThreshold { threshold }),
        (0u8..=7).prop_map(|interval| C::DoubleTapInterval { interval }),
        (any::<u8>(), prop::sample::select(IdNotificationCondition::ALL.to_vec())).prop_map(
            |(minimum_interval, condition)| C::IdNotificationSettings(IdNotificationSettings {
                minimum_interval,
                condition
            })
        ),
        any::<u8>().prop_map(|sensitivity| C::IdMissedNotificationSettings { sensitivity }),
        (prop::sample::select(MagneticFunction::ALL.to_vec()), any::<u8>(), cond.clone()).prop_map(
            |(function, interval, condition)| C::MagneticSensorSettings(MagneticSensorSettings {
                function,
                interval,
                condition
            })
        ),
        any::<bool>().prop_map(|enabled| C::MotorSpeedInformationSettings { enabled }),
        (prop::sample::select(PostureAngleFormat::ALL.to_vec()), any::<u8>(), cond.clone()).prop_map(
            |(format, interval, condition)| C::PostureAngleDetectionSettings(PostureAngleDetectionSettings {
                format,
                interval,
                condition
            })
        ),
        (any::<u8>(), cond).prop_map(|(interval, condition)| C::SerializedInformationSettings(
            SerializedInformationSettings { interval, condition }
        )),
        (interval.clone(), interval).prop_filter_map("min <= max", |(a, b)| match (a, b) {
            (Some(x), Some(y)) if x > y => None,
            _ => Some(C::ConnectionIntervalChange(ConnectionInterval { minimum: a, maximum: b })),
        }),
        Just(C::RequestedConnectionIntervalRequest),
        Just(C::CurrentConnectionIntervalRequest),
        prop::sample::select(SpeakerMuteMode::ALL.to_vec()).prop_map(|mode| C::SpeakerMute { mode }),
        any::<u8>().prop_map(|seconds| C::RemotePowerOff { seconds }),
        Just(C::ResetSavedSettings),
    ]
}

fn command() -> impl Strategy<Value = CubeCommand> {
    prop_oneof![
        motor_command().prop_map(CubeCommand::Motor),
        light_command().prop_map(CubeCommand::Light),
        sound_command().prop_map(CubeCommand::Sound),
        prop_oneof![
            Just(SensorRequest::Motion),
            Just(SensorRequest::Magnetic),
            prop::sample::select(PostureAngleFormat::ALL.to_vec()).prop_map(SensorRequest::PostureAngle),
        ]
        .prop_map(CubeCommand::Sensor),
        config_command().prop_map(CubeCommand::Configuration),
    ]
}

fn angle() -> impl Strategy<Value = u16> {
    0u16..=360
}

fn notification() -> impl Strategy<Value = Notification> {
    let position = (any::<u16>(), any::<u16>(), angle(), any::<u16>(), any::<u16>(), angle()).prop_map(
        |(center_x, center_y, center_angle, sensor_x, sensor_y, sensor_angle)| PositionId {
            center_x,
            center_y,
            center_angle,
            sensor_x,
            sensor_y,
            sensor_angle,
        },
    );
    let id = prop_oneof![
        position.prop_map(IdInformation::PositionId),
        (any::<u32>(), angle())
            .prop_map(|(value, angle)| IdInformation::StandardId(StandardId { value, angle })),
        Just(IdInformation::PositionIdMissed),
        Just(IdInformation::StandardIdMissed),
    ];
    let response = (any::<u8>(), prop::sample::select(ResponseContent::ALL.to_vec()))
        .prop_map(|(control_id, response)| TargetResponse { control_id, response });
    let motor = prop_oneof![
        response.clone().prop_map(MotorNotification::TargetResponse),
        response.prop_map(MotorNotification::MultipleTargetsResponse),
        (any::<u8>(), any::<u8>())
            .prop_map(|(left, right)| MotorNotification::SpeedInformation(SpeedInformation { left, right })),
    ];
    let posture = prop::option::of(prop::sample::select(Posture::ALL.to_vec()));
    let motion = (any::<bool>(), any::<bool>(), any::<bool>(), posture, prop::option::of(0u8..=10)).prop_map(
        |(h, c, d, p, s)| {
            // Keep the version combinations consistent: v2.0 (none), v2.1 (d, p), v2.2 (d, p, s).
            match p {
                None => MotionDetection {
                    horizontal: h,
                    collision: c,
                    double_tap: None,
                    posture: None,
                    shake: None,
                },
                Some(p) => MotionDetection {
                    horizontal: h,
                    collision: c,
                    double_tap: Some(d),
                    posture: Some(p),
                    shake: s,
                },
            }
        },
    );
    let dir = -10i8..=10;
    let force = prop::option::of((any::<u8>(), dir.clone(), dir.clone(), dir).prop_map(
        |(strength, direction_x, direction_y, direction_z)| MagneticForce {
            strength,
            direction_x,
            direction_y,
            direction_z,
        },
    ));
    let finite = -1.0e6f32..1.0e6;
    let sensor = prop_oneof![
        motion.prop_map(SensorInformation::Motion),
        (0u8..=6, force).prop_map(|(magnet_state, force)| SensorInformation::Magnetic(
            MagneticSensorInformation { magnet_state, force }
        )),
        (-179i16..=180, -90i16..=90, -179i16..=180).prop_map(|(roll, pitch, yaw)| {
            SensorInformation::PostureAngle(PostureAngle::Euler(EulerAngles { roll, pitch, yaw }))
        }),
        (finite.clone(), finite.clone(), finite.clone(), finite.clone()).prop_map(|(w, x, y, z)| {
            SensorInformation::PostureAngle(PostureAngle::Quaternion(Quaternion { w, x, y, z }))
        }),
        (finite.clone(), finite.clone(), finite).prop_map(|(roll, pitch, yaw)| {
            SensorInformation::PostureAngle(PostureAngle::HighPrecisionEuler(HighPrecisionEulerAngles {
                roll,
                pitch,
                yaw,
            }))
        }),
    ];
    let res = any::<u8>().prop_map(|result| SettingResult { result });
    let opt16 = prop_oneof![Just(None), (0u16..0xFFFF).prop_map(Some)];
    use ConfigurationResponse as R;
    let config = prop_oneof![
        "[0-9]\\.[0-9]\\.[0-9]"
            .prop_map(|s| R::ProtocolVersion(ProtocolVersion { version: s.as_str().try_into().unwrap() })),
        res.clone().prop_map(R::IdNotificationSettings),
        res.clone().prop_map(R::IdMissedNotificationSettings),
        res.clone().prop_map(R::MagneticSensorSettings),
        res.clone().prop_map(R::MotorSpeedInformationSettings),
        res.clone().prop_map(R::PostureAngleDetectionSettings),
        res.clone().prop_map(R::SerializedInformationSettings),
        res.clone().prop_map(R::ConnectionIntervalChange),
        (opt16.clone(), opt16).prop_map(|(minimum, maximum)| R::RequestedConnectionInterval(
            RequestedConnectionInterval { minimum, maximum }
        )),
        any::<u16>().prop_map(|interval| R::CurrentConnectionInterval { interval }),
        res.clone().prop_map(R::SpeakerMute),
        res.clone().prop_map(R::RemotePowerOff),
        res.prop_map(R::ResetSavedSettings),
        any::<[u8; 19]>().prop_map(|data| R::SerializedInformation(SerializedInformation { data })),
    ];
    prop_oneof![
        id.prop_map(Notification::Id),
        motor.prop_map(Notification::Motor),
        sensor.prop_map(Notification::Sensor),
        prop::sample::select(ButtonState::ALL.to_vec())
            .prop_map(|state| Notification::Button(ButtonInformation { state })),
        (0u8..=100).prop_map(|level| Notification::Battery(BatteryInformation { level })),
        config.prop_map(Notification::Configuration),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2048, ..ProptestConfig::default() })]

    /// Every valid command encodes, and decodes back to itself.
    #[test]
    fn commands_round_trip(cmd in command()) {
        let bytes = cmd.encode().expect("valid commands encode");
        prop_assert!(!bytes.is_empty() && bytes.len() <= MAX_FRAME_LEN);
        prop_assert_eq!(CubeCommand::decode(cmd.characteristic(), &bytes).expect("decodes"), cmd);
    }

    /// Every valid notification encodes, and decodes back to itself.
    #[test]
    fn notifications_round_trip(n in notification()) {
        let bytes = n.encode().expect("valid notifications encode");
        prop_assert_eq!(Notification::decode(n.characteristic(), &bytes).expect("decodes"), n);
    }

    /// The JSON form round-trips too.
    #[cfg(feature = "serde")]
    #[test]
    fn json_round_trips(cmd in command(), n in notification()) {
        let text = serde_json::to_string(&cmd).unwrap();
        prop_assert_eq!(serde_json::from_str::<CubeCommand>(&text).unwrap(), cmd);
        let text = serde_json::to_string(&n).unwrap();
        prop_assert_eq!(serde_json::from_str::<Notification>(&text).unwrap(), n);
    }
}

// ---- Mat and units ----------------------------------------------------------------------

fn mat() -> impl Strategy<Value = Mat> {
    prop_oneof![
        prop::sample::select(Mat::NAMED.iter().map(|(_, m)| *m).collect::<Vec<_>>()),
        (1u8..=12).prop_map(|n| Mat::developer_tile(n).unwrap()),
        (0u16..30000, 0u16..30000, 1u16..5000, 1u16..5000).prop_map(|(x, y, w, h)| Mat::new(
            x,
            y,
            x + w,
            y + h
        )),
    ]
}

fn y_axis() -> impl Strategy<Value = YAxis> {
    prop_oneof![Just(YAxis::Down), Just(YAxis::Up)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2048, ..ProptestConfig::default() })]

    /// Mat units → metres → mat units, and whole units come back exactly.
    #[test]
    fn mat_units_round_trip(mat in mat(), axis in y_axis(), fx in 0.0f32..=1.0, fy in 0.0f32..=1.0) {
        let frame = MatFrame::new(mat, axis);
        let ux = mat.x_min as f32 + fx * (mat.x_max - mat.x_min) as f32;
        let uy = mat.y_min as f32 + fy * (mat.y_max - mat.y_min) as f32;
        let (mx, my) = frame.to_metres(ux, uy);
        let (size_x, size_y) = mat.size_m();
        prop_assert!(mx > 0.0 && mx < size_x + 1e-3 && my > 0.0 && my < size_y + 1e-3, "({mx}, {my}) outside the mat");
        let (bx, by) = frame.to_mat(mx, my);
        let tol = 1e-3 * (1.0 + ux.abs().max(uy.abs()) / 1000.0);
        prop_assert!((bx - ux).abs() < tol && (by - uy).abs() < tol, "({ux}, {uy}) -> ({bx}, {by})");
        let (rx, ry) = (ux.round() as u16, uy.round() as u16);
        let (mx, my) = frame.to_metres(rx as f32, ry as f32);
        prop_assert_eq!(frame.to_mat_units(mx, my), Some((rx, ry)));
    }

    /// Metres → mat units → metres, to within half a unit.
    #[test]
    fn metres_round_trip(axis in y_axis(), x in 0.0f32..0.56, y in 0.0f32..0.56) {
        let frame = MatFrame::new(Mat::TOIO_COLLECTION_RING, axis);
        let (ux, uy) = frame.to_mat_units(x, y).unwrap();
        let (bx, by) = frame.to_metres(ux as f32, uy as f32);
        prop_assert!((bx - x).abs() <= 0.5 * METRES_PER_UNIT + 1e-6 && (by - y).abs() <= 0.5 * METRES_PER_UNIT + 1e-6);
    }

    /// Mat angle → heading → mat angle; headings stay in [-π, π).
    #[test]
    fn headings_round_trip(axis in y_axis(), deg in 0u16..=360) {
        let frame = MatFrame::new(Mat::SIMPLE_PLAY_MAT, axis);
        let h = frame.heading(deg as f32);
        prop_assert!((-core::f32::consts::PI..core::f32::consts::PI).contains(&h));
        prop_assert_eq!(frame.angle_units(h), deg % 360);
        let back = frame.angle_deg(h);
        let diff = (back - (deg % 360) as f32).abs();
        prop_assert!(diff < 1e-3 || (360.0 - diff) < 1e-3, "{deg} -> {h} -> {back}");
    }

    /// Speed values round-trip through m/s inside the effective range.
    #[test]
    fn speed_units_round_trip(u in -115i16..=115) {
        let conv = SpeedConverter::new(1.0).unwrap();
        let v = speed::wheel_speed(u);
        let (l, r) = conv.units(v, -v);
        if u.unsigned_abs() >= 8 {
            prop_assert_eq!((l, r), (u, -u));
        } else {
            prop_assert_eq!((l, r), (0, 0));
        }
    }

    /// No wheel speed, however wild (NaN, ±∞, huge), gives a command beyond the limit.
    #[test]
    fn speed_never_exceeds_the_limit(
        limit in prop_oneof![0.0f32..0.4, Just(0.0f32), Just(0.0225f32), 0.3f32..100.0],
        left in prop::num::f32::ANY,
        right in prop::num::f32::ANY,
        lift in any::<bool>(),
        ms in 0u64..10_000,
    ) {
        let policy = if lift { DeadZonePolicy::Lift } else { DeadZonePolicy::Stop };
        let conv = SpeedConverter::new(limit).unwrap().with_dead_zone(policy);
        let max = conv.max_units() as i16;
        prop_assert!(max <= 115);
        prop_assert!(max as f32 * METRES_PER_SECOND_PER_UNIT <= limit);
        let c = conv.motor_control(left, right);
        prop_assert!(c.left.abs() <= max && c.right.abs() <= max, "{c:?} over {max}");
        prop_assert!(speed::wheel_speed(c.left).abs() <= limit && speed::wheel_speed(c.right).abs() <= limit);
        prop_assert!(c.to_bytes().is_ok());
        let d = conv.motor_control_with_duration(left, right, core::time::Duration::from_millis(ms));
        prop_assert!(d.left.abs() <= max && d.right.abs() <= max);
        prop_assert!(d.duration >= 1);
        // Finite requests keep their signs (or become 0).
        if left.is_finite() && right.is_finite() {
            prop_assert!(c.left == 0 || (c.left > 0) == (left > 0.0));
            prop_assert!(c.right == 0 || (c.right > 0) == (right > 0.0));
        }
    }

    /// Scaling keeps the ratio of the two wheels (the turning radius) when both are large.
    #[test]
    fn saturation_keeps_the_wheel_ratio(l in 0.5f32..5.0, k in 0.5f32..=1.0) {
        let conv = SpeedConverter::new(0.3).unwrap();
        let c = conv.motor_control(l, l * k);
        prop_assert_eq!(c.left, conv.max_units() as i16);
        let want = k * c.left as f32;
        prop_assert!((c.right as f32 - want).abs() <= 0.5 + 1e-3, "{c:?} for ratio {k}");
    }
}
