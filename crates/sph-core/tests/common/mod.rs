//! Helpers shared by the closed-loop tests.

use sph_core::prelude::*;

/// Integrate differential-drive robots exactly from their wheel speeds (no physics), in ten
/// substeps of the control period `dt` (s).
pub fn integrate(robots: &mut [RobotObservation], out: &[Command], dd: &DiffDrive, dt: Real) {
    let sub = 10;
    let h = dt / sub as Real;
    for (r, c) in robots.iter_mut().zip(out) {
        let (v, w) = dd.unicycle(c.wheels);
        for _ in 0..sub {
            let (s, co) = r.heading.sin_cos();
            r.position += Vector::new(co, s) * (v * h);
            r.heading += w * h;
        }
    }
}
