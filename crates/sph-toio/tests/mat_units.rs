//! Concrete values of the mat geometry and the speed conversion: named mats and their
//! ranges (spec `info_position_id.md`, Unity SDK `Mat.cs`), the scale, the y-axis and heading
//! conventions, the dead zone and saturation.

use core::f32::consts::{FRAC_PI_2, PI};
use sph_toio::mat::{Mat, MatFrame, Pose, UNITS_PER_METRE, YAxis, wrap_pi};
use sph_toio::protocol::{PositionId, RotationType};
use sph_toio::speed::{
    self, DEAD_ZONE, DeadZonePolicy, MAX_EFFECTIVE_SPEED, MAX_WHEEL_SPEED, METRES_PER_SECOND_PER_UNIT,
    SpeedConverter, SpeedError,
};

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn named_mats_have_the_spec_ranges() {
    let m = Mat::TOIO_COLLECTION_RING;
    assert_eq!((m.x_min, m.y_min, m.x_max, m.y_max), (45, 45, 455, 455));
    assert_eq!(Mat::TOIO_COLLECTION_COLOURED_TILES, Mat::new(545, 45, 955, 455));
    assert_eq!(Mat::SIMPLE_PLAY_MAT, Mat::new(98, 142, 402, 358));
    assert_eq!(Mat::GESUNDROID, Mat::new(1050, 45, 1460, 455));
    assert_eq!(Mat::PICOTONS_PLAY_FRONT, Mat::new(59, 2088, 437, 2285));
    assert_eq!(Mat::PICOTONS_PLAY_BACK, Mat::new(59, 2303, 437, 2499));
    assert_eq!(Mat::PICOTONS_CONTROL, Mat::new(764, 2093, 953, 2290));
    assert_eq!(Mat::PICOTONS_AUTOPLAY, Mat::new(554, 2093, 742, 2290));
    for (name, mat) in Mat::NAMED {
        assert_eq!(Mat::named(name), Some(mat));
        assert_eq!(mat.name(), Some(name));
        assert!(mat.x_min <= mat.x_max && mat.y_min <= mat.y_max);
    }
    assert_eq!(Mat::named("Toio-Collection-Ring"), Some(Mat::TOIO_COLLECTION_RING));
    assert_eq!(Mat::named("ring"), None);
    assert_eq!(Mat::try_new(10, 10, 5, 20), None);
}

#[test]
fn developer_mat_tiles() {
    assert_eq!(Mat::developer_tile(1), Some(Mat::new(34, 35, 339, 250)));
    assert_eq!(Mat::developer_tile(4), Some(Mat::new(34, 683, 339, 898)));
    assert_eq!(Mat::developer_tile(5), Some(Mat::new(340, 35, 644, 250)));
    assert_eq!(Mat::developer_tile(12), Some(Mat::new(645, 683, 949, 898)));
    assert_eq!(Mat::developer_tile(0), None);
    assert_eq!(Mat::developer_tile(13), None);
    assert_eq!(Mat::named("developer_7"), Mat::developer_tile(7));
    assert_eq!(Mat::named("developer-12"), Mat::developer_tile(12));
    assert_eq!(Mat::named("developer_13"), None);
    // Tiles meet edge to edge and cover the whole developer mat.
    let d = Mat::DEVELOPER;
    for n in 1..=12u8 {
        let t = Mat::developer_tile(n).unwrap();
        assert!(d.contains(t.x_min, t.y_min) && d.contains(t.x_max, t.y_max), "tile {n}");
        if n % 4 != 0 {
            assert_eq!(Mat::developer_tile(n + 1).unwrap().y_min, t.y_max + 1, "below tile {n}");
        }
    }
}

#[test]
fn scale_is_560_mm_per_collection_mat() {
    let (w, h) = Mat::TOIO_COLLECTION_RING.size_m();
    assert!(close(w, 0.560, 1e-6) && close(h, 0.560, 1e-6));
    assert!(close(UNITS_PER_METRE, 733.93, 0.01));
    assert_eq!(Mat::SIMPLE_PLAY_MAT.size_units(), (305, 217));
    assert_eq!(Mat::TOIO_COLLECTION_RING.centre(), (250.0, 250.0));
}

#[test]
fn y_down_keeps_the_mat_orientation() {
    let f = MatFrame::new(Mat::TOIO_COLLECTION_RING, YAxis::Down);
    // The top-left coordinate is half a unit in from the mat's corner.
    let (x, y) = f.to_metres(45.0, 45.0);
    assert!(close(x, 0.5 * 0.560 / 411.0, 1e-7) && close(y, x, 1e-7));
    // Moving down the page increases y.
    assert!(f.to_metres(45.0, 455.0).1 > f.to_metres(45.0, 45.0).1);
    assert!(close(f.heading(0.0), 0.0, 1e-6));
    assert!(close(f.heading(90.0), FRAC_PI_2, 1e-6)); // clockwise on the mat = +y
    assert!(close(f.heading(180.0), -PI, 1e-6)); // wrapped to [-π, π)
    assert!(close(f.heading(270.0), -FRAC_PI_2, 1e-6));
    assert!(close(f.heading(360.0), 0.0, 1e-5));
    assert!(close(f.angle_deg(-FRAC_PI_2), 270.0, 1e-3));
    assert_eq!(f.angle_units(FRAC_PI_2), 90);
    assert_eq!(f.angle_units(f32::NAN), 0);
}

#[test]
fn y_up_flips_y_and_headings() {
    let f = MatFrame::new(Mat::TOIO_COLLECTION_RING, YAxis::Up);
    assert!(f.to_metres(45.0, 455.0).1 < f.to_metres(45.0, 45.0).1);
    assert!(close(f.to_metres(45.0, 455.0).1, 0.5 * 0.560 / 411.0, 1e-7));
    assert!(close(f.heading(90.0), -FRAC_PI_2, 1e-6));
    assert!(close(f.angle_deg(FRAC_PI_2), 270.0, 1e-3));
    // A heading computed from positions is the reported heading, in both frames.
    for axis in [YAxis::Down, YAxis::Up] {
        let f = MatFrame::new(Mat::TOIO_COLLECTION_RING, axis);
        let (x0, y0) = f.to_metres(200.0, 200.0);
        let (x1, y1) = f.to_metres(210.0, 210.0); // 45° on the mat (down-right)
        let h = (y1 - y0).atan2(x1 - x0);
        assert!(close(h, f.heading(45.0), 1e-5), "{axis:?}");
    }
}

#[test]
fn pose_and_target() {
    let f = MatFrame::new(Mat::TOIO_COLLECTION_RING, YAxis::Down);
    let p = PositionId {
        center_x: 250,
        center_y: 250,
        center_angle: 90,
        sensor_x: 240,
        sensor_y: 250,
        sensor_angle: 90,
    };
    let Pose { x, y, heading } = f.pose(&p);
    assert!(close(x, 0.28, 1e-4) && close(y, 0.28, 1e-4) && close(heading, FRAC_PI_2, 1e-6));
    assert!(f.sensor_pose(&p).x < x);
    let t = f.target(0.28, 0.28, Some(PI)).unwrap();
    assert_eq!((t.x, t.y, t.angle, t.rotation_type), (Some(250), Some(250), 180, RotationType::Absolute));
    let t = f.target(0.28, 0.28, None).unwrap();
    assert_eq!(t.rotation_type, RotationType::NoAngle);
    assert_eq!(f.target(-1.0, 0.0, None), None); // off the coordinate range
    assert_eq!(f.target(f32::NAN, 0.0, None), None);
    assert_eq!(f.with_scale(-1.0), f); // invalid scales are ignored
    assert!(close(f.with_scale(0.001).to_metres(46.0, 45.0).0, 0.0015, 1e-7));
    // 3π wraps to ±π (which one depends on f32 rounding of π), always inside [-π, π).
    let w = wrap_pi(3.0 * PI);
    assert!(close(w.abs(), PI, 1e-5) && (-PI..PI).contains(&w), "{w}");
    assert!(close(wrap_pi(-2.5 * PI), -0.5 * PI, 1e-5));
}

#[test]
fn speed_model() {
    assert!(close(METRES_PER_SECOND_PER_UNIT, 0.002814, 1e-6));
    // Same formula as sph_core::kinematics::TOIO_SPEED_PER_UNIT.
    assert_eq!(METRES_PER_SECOND_PER_UNIT, 4.3 * PI * 0.0125 / 60.0);
    assert_eq!(speed::wheel_speed(7), 0.0); // dead zone
    assert_eq!(speed::wheel_speed(DEAD_ZONE as i16), 8.0 * METRES_PER_SECOND_PER_UNIT);
    assert_eq!(speed::wheel_speed(200), MAX_WHEEL_SPEED); // saturation at 115
    assert_eq!(speed::wheel_speed(-115), -MAX_WHEEL_SPEED);
    assert!(close(MAX_WHEEL_SPEED, 0.3236, 1e-3));
}

#[test]
fn converter_limits_rounds_and_handles_the_dead_zone() {
    assert!(matches!(SpeedConverter::new(-0.1), Err(SpeedError::InvalidLimit(_))));
    assert!(matches!(SpeedConverter::new(f32::NAN), Err(SpeedError::InvalidLimit(_))));
    assert!(SpeedConverter::new(f32::INFINITY).is_err());
    assert_eq!(SpeedConverter::new(10.0).unwrap().max_units(), MAX_EFFECTIVE_SPEED);
    assert_eq!(SpeedConverter::new(0.0).unwrap().max_units(), 0);

    let c = SpeedConverter::new(0.2).unwrap();
    assert_eq!(c.max_units(), 71);
    assert_eq!(c.limit(), 0.2);
    let m = c.motor_control(0.1, -0.05);
    assert_eq!((m.left, m.right), (36, -18));
    // Over the limit: both scaled by the same factor.
    let m = c.motor_control(0.5, 0.25);
    assert_eq!((m.left, m.right), (71, 36));
    // Dead zone: 0.01 m/s ≈ 3.6 units.
    assert_eq!(c.units(0.01, -0.01), (0, 0));
    let lift = c.with_dead_zone(DeadZonePolicy::Lift);
    assert_eq!(lift.units(0.01, -0.01), (8, -8));
    assert_eq!(lift.units(0.0, 0.0), (0, 0));
    // Limit below the dead zone: Lift cannot lift, everything stops.
    let tiny = SpeedConverter::new(0.015).unwrap().with_dead_zone(DeadZonePolicy::Lift);
    assert_eq!(tiny.max_units(), 5);
    assert_eq!(tiny.units(0.01, 1.0), (0, 0));
    // NaN stops that wheel; infinity saturates it and stops the other.
    assert_eq!(c.units(f32::NAN, 0.1), (0, 36));
    assert_eq!(c.units(f32::INFINITY, 0.1), (71, 0));
    assert_eq!(c.units(f32::NEG_INFINITY, f32::INFINITY), (-71, 71));
    let (l, r) = c.wheel_speeds(&c.motor_control(0.1, 0.1));
    assert!(close(l, 0.1, 0.002) && l == r);
}

#[test]
fn duration_is_rounded_up_and_never_unlimited() {
    let c = SpeedConverter::new(0.2).unwrap();
    let d = |ms| c.motor_control_with_duration(0.1, 0.1, core::time::Duration::from_millis(ms)).duration;
    assert_eq!(d(0), 1);
    assert_eq!(d(1), 1);
    assert_eq!(d(10), 1);
    assert_eq!(d(11), 2);
    assert_eq!(d(200), 20);
    assert_eq!(d(2550), 255);
    assert_eq!(d(60_000), 255);
}

#[test]
fn the_metric_extent_holds_every_position_the_mat_reports() {
    for y_axis in [YAxis::Up, YAxis::Down] {
        let f = MatFrame::new(Mat::TOIO_COLLECTION_RING, y_axis);
        let (w, h) = f.extent_m();
        // 411 units a side: the 0.560 m of the mat (each edge unit reaches half a unit beyond its centre).
        assert!(close(w, 411.0 / UNITS_PER_METRE, 1e-5) && close(h, w, 1e-6), "{w} {h}");
        let m = f.mat;
        for (x, y) in [(m.x_min, m.y_min), (m.x_max, m.y_max), (m.x_min, m.y_max), (m.x_max, m.y_min)] {
            let (mx, my) = f.to_metres(x as f32, y as f32);
            assert!(mx > 0.0 && mx < w && my > 0.0 && my < h, "{y_axis:?} corner ({x}, {y}) -> ({mx}, {my})");
        }
    }
}
