//! The paper's Fig. 6 study: the time of one controller step against the number of robots,
//! at a fixed density.
//!
//! Robots sit on a jittered square lattice of pitch 0.06 m (the SPH rest spacing of
//! docs/paper-notes.md §1.4, ≈ 278 robots/m²; jitter ±7.5 mm keeps centres ≥ 0.045 m apart) with random
//! headings, all heading for a goal 100 m away along the diagonal, so the swarm translates
//! almost in parallel and keeps its density. Between steps robots move exactly as commanded
//! over one period (so the detector sees no tracking error and records no points), and
//! neighbourhoods evolve as in a run.
//! After `warmup` steps each of `repeats` steps is timed alone; the median is reported.
//!
//! [`bench_step_at`] sets the density by the mean number of robots inside the kernel support
//! instead ([`pitch_for_neighbours`]; the criterion benchmark's 20 is the CLI's default); the
//! jitter stays an eighth of the pitch.

use std::time::Instant;

use serde::{Deserialize, Serialize};
use sph_core::controller::{Command, Observation, RobotObservation, Targets};
use sph_core::math::{Real, Vector};
use sph_core::rng::SplitMix64;

use crate::controllers::ControllerFactory;
use crate::error::SimError;

/// One measured point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    /// Controller name.
    pub controller: String,
    /// Number of robots.
    pub robots: usize,
    /// Threads of the rayon pool the step ran in (the SPH step uses them, from 2048 robots;
    /// rvo and bound are single-threaded).
    pub threads: usize,
    /// Mean number of robots inside the kernel support (absent in files written before the
    /// option existed: the rest spacing, about 218).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neighbours: Option<f64>,
    /// Peak resident memory of the run over the resident memory before it, bytes per robot
    /// (Linux `VmHWM` after resetting it; absent where not measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_bytes_per_robot: Option<f64>,
    /// Median time of one step, s.
    pub median_step_s: f64,
    /// Timed steps.
    pub repeats: usize,
}

/// Lattice pitch of the benchmark swarm, m.
pub const PITCH: Real = 0.06;

/// The lattice pitch (m) that puts a mean of `neighbours` robots inside the SPH kernel's
/// support of the default parameters (radius κh = 0.5 m): π(κh)²/pitch² = `neighbours`.
/// 20 is the criterion benchmark's density; [`PITCH`] (the rest spacing) gives about 218.
/// `None` unless `neighbours` is finite and positive.
pub fn pitch_for_neighbours(neighbours: f64) -> Option<Real> {
    if !(neighbours.is_finite() && neighbours > 0.0) {
        return None;
    }
    let p = sph_core::sph::SphParams::default();
    let support = (p.kappa * p.h) as f64;
    Some((std::f64::consts::PI * support * support / neighbours).sqrt() as Real)
}

/// The mean number of robots inside the default kernel support at lattice `pitch` (m): the
/// inverse of [`pitch_for_neighbours`].
pub fn neighbours_at(pitch: Real) -> f64 {
    let p = sph_core::sph::SphParams::default();
    let support = (p.kappa * p.h) as f64;
    std::f64::consts::PI * support * support / (pitch as f64 * pitch as f64)
}

/// The benchmark swarm of `n` robots (body centres and headings).
pub fn swarm(n: usize, seed: u64) -> Vec<RobotObservation> {
    swarm_at(n, seed, PITCH)
}

/// The benchmark swarm of `n` robots on a lattice of `pitch` (m), jittered by ±pitch/8.
pub fn swarm_at(n: usize, seed: u64, pitch: Real) -> Vec<RobotObservation> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut rng = SplitMix64::new(seed);
    // An eighth of the pitch: ±7.5 mm at the rest spacing (exactly, 0.06/8 being the f32 0.0075).
    let jit = pitch / 8.0;
    (0..n)
        .map(|k| {
            let (i, j) = ((k % side) as Real, (k / side) as Real);
            let p = Vector::new(i * pitch + rng.uniform(-jit, jit), j * pitch + rng.uniform(-jit, jit));
            RobotObservation::new(p, rng.uniform(-sph_core::math::PI, sph_core::math::PI))
        })
        .collect()
}

/// Median time of one step of `factory`'s controller for `n` robots.
///
/// # Errors
/// The controller cannot be built or rejects the input.
pub fn bench_step(
    factory: &dyn ControllerFactory,
    n: usize,
    warmup: usize,
    repeats: usize,
) -> Result<f64, SimError> {
    bench_step_at(factory, n, PITCH, warmup, repeats)
}

/// [`bench_step`] on a lattice of `pitch` (m). The SPH step spreads over the current rayon
/// pool (sph-core's `parallel` feature); so does nothing else.
///
/// # Errors
/// The controller cannot be built or rejects the input.
pub fn bench_step_at(
    factory: &dyn ControllerFactory,
    n: usize,
    pitch: Real,
    warmup: usize,
    repeats: usize,
) -> Result<f64, SimError> {
    let mut c = factory.build(n, 1)?;
    let mut robots = swarm_at(n, 7, pitch);
    let side = (n as f64).sqrt().ceil() as Real * pitch;
    let goal = Vector::new(side + 70.0, side + 70.0);
    let mut out = vec![Command::default(); n];
    let dt = c.period();
    let mut times = Vec::with_capacity(repeats);
    for k in 0..warmup + repeats.max(1) {
        let obs = Observation::new(&robots, Targets::Single(goal));
        let t0 = Instant::now();
        c.step(&obs, &mut out)
            .map_err(|source| SimError::Controller { controller: factory.label(), source })?;
        let el = t0.elapsed().as_secs_f64();
        if k >= warmup {
            times.push(el);
        }
        for (r, cmd) in robots.iter_mut().zip(&out) {
            let (s, co) = r.heading.sin_cos();
            r.position += Vector::new(co, s) * cmd.forward * dt;
            r.heading = sph_core::math::wrap_angle(r.heading + cmd.angular * dt);
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pitch_gives_the_neighbour_count_and_refuses_nonsense() {
        let p = pitch_for_neighbours(20.0).unwrap() as f64;
        assert!((std::f64::consts::PI * 0.25 / (p * p) - 20.0).abs() < 1e-3, "{p}");
        assert!((neighbours_at(p as Real) - 20.0).abs() < 1e-3);
        assert!(pitch_for_neighbours(0.0).is_none());
        assert!(pitch_for_neighbours(f64::NAN).is_none());
        assert_eq!(swarm_at(40, 3, PITCH), swarm(40, 3));
    }

    #[test]
    fn swarm_keeps_its_spacing() {
        let s = swarm(50, 3);
        let mut min = Real::INFINITY;
        for i in 0..s.len() {
            for j in i + 1..s.len() {
                min = min.min((s[i].position - s[j].position).norm());
            }
        }
        assert!(min >= 0.045 - 1e-6, "{min}");
        assert!(min < PITCH);
    }
}
