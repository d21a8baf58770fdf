//! The link rule: the latency compensation and the detector tolerance that `sph-swarm toio
//! run` derives from the link's one-way latency L and jitter J (uniform ±J, in ms: the
//! virtual link's `--latency-ms`/`--jitter-ms`, or a real link's measured values) and the
//! control period Δt (100 ms). This module holds the toio link's timing ([`compensation_ms`],
//! `no_std`, no dependencies) and the derivation and measurement of both halves; the detector
//! tolerance itself is `sph_core::detector::link_tolerance`, which the simulator applies too
//! (`sph_sim::ControllerSpec::for_profile`: at the toio profile's 150 ms compensation it gives
//! ζ 0.4, I_thr 3).
//!
//! ## Compensation
//!
//! The nominal latency of sph-core's `LatencyCompensated` for the SPH controllers, ms:
//!
//! `L_c = 2L + 17 − 0.55 (L − 30) + 0.25 (J − 20)` (= 1.45 L + 0.25 J + 28.5; 77 ms at the
//! Table II link 30 ± 20, as before).
//!
//! The virtual link's command-to-observation delay is about 2L + 17 ms (a Position ID is one
//! latency plus up to one 16.7 ms physics substep old when the bridge reads it, and a command
//! acts one latency plus up to a substep later); in-order delivery makes the newest
//! notification older under jitter (≈ 0.25 J more). The old default 2L + 17 is right at the
//! Table II link but *over*-predicts at longer latencies: the compensator integrates the
//! commanded wheel speeds open loop (no dead zone, quantisation, saturation or blocked
//! wheels), and an over-prediction feeds each command's change back into the velocities the
//! SPH step and the detector read. A few such cycles fire the gap detector, the new points
//! jolt the commands, which fires it again: the swarm fills the field with about a thousand
//! points a trial and never settles. With the gap detector off (I_thr = 1000) the same link
//! and compensation reach the goal (50 ms ± 0, 117 ms: 20/20 in 10.6 s on the Dense pillar),
//! so the motion is stable and the failure is the detector's. Measured optimum (sph-obs, 20
//! trials, seeds 0..19, no jitter, both fields): about 2L + 10 ms at L = 15 and 30 ms, 2L − 5
//! at 50 and 2L − 15 at 80; at 50 ms ± 0 the old 117 ms gave 0/20 and 0/20, 90 ms 20/20 and
//! 18/20. Under-compensation by more than about 30 ms fails as well (the oscillation the
//! compensator exists to remove). The rule is the linear fit of that optimum in L, with the
//! jitter term of the in-order delivery, through 77 ms at 30 ± 20.
//!
//! ## Detector tolerance
//!
//! ζ of eq. 12 for the SPH controllers with the detector (dimensionless, a fraction of
//! V_max), and the threshold I_thr (`sph_core::detector::link_tolerance`, in seconds):
//!
//! `ζ = clamp(0.2 + J/Δt + 0.2 · max(0, L_c − Δt)/Δt, 0.4, 0.8)`, `I_thr = 3`.
//!
//! The gap is normalised by V_max: a robot driving at V_max whose pose is Δa older than the
//! previous cycle's appears Δa/Δt · V_max too slow, so the pose-age jitter alone adds
//! |Δa|/Δt to the gap every cycle (|Δa| ≈ J/2 on average and up to 2J for uniform ±J); the
//! open-loop prediction's error grows with the part of its horizon beyond one period. The
//! slope 1/Δt (rather than the mean's 1/(2Δt)) and the 0.2 per period of horizon are
//! measured: ζ = max(0.4, 0.3 + J/(2Δt)) left 80 ± 40 at 19/20 and 16/20, and 80 ± 20 at
//! 16/20 and 14/20. The floor 0.4 with I_thr 3 is what a compensated link needs even without
//! jitter (50 ms ± 0 with ζ 0.3: 13/20 and 10/20; with 0.4: 20/20 and 18/20) and is the
//! rule's value at the Table II link (`scenarios/real_dense_pillar.toml` has the measurement
//! that found it). The cap keeps a stall detectable
//! (a stalled robot's gap is at most 1); a stall is detected after I_thr/(1 − ζ) cycles: 5
//! at ζ 0.4, 10 at 0.7. Raising I_thr instead (4 with ζ 0.5) did as well on the Dense pillar
//! but lost trials in the Pocket maze at 30 ± 20 (18/20), which needs its detections.
//!
//! A scenario that sets `detector.zeta` or `detector.threshold` in its
//! `[controllers.<name>]` table keeps that value, key by key (the rule fills in only what it
//! leaves out; the built-in fields set neither). `--compensate-ms` overrides L_c, and ζ
//! follows it.
//!
//! ## Measurement
//!
//! `sph-swarm toio run --virtual --scenario real_<field> --controller sph-obs --trials 20
//! --seed 0 --latency-ms L --jitter-ms J` (5 % of notifications lost): successes, mean time
//! to goal of the successes, collision points per trial / of those farther than 5 cm from
//! every obstacle and wall (false detections). Before: L_c = 2L + 17, ζ 0.4, I_thr 3 on every
//! link; after: this rule. The level to keep is the ideal profile's with set B: 30 / 2 and
//! 26 / 5.
//!
//! | link, ms | rule: L_c ms, ζ | Dense pillar before | after | Pocket maze before | after |
//! |---|---|---|---|---|---|
//! | 15 ± 0 | 50.2, 0.40 | 20/20 12.6 s 17/1 | 20/20 11.2 s 15/0 | 20/20 29.0 s 19/4 | 20/20 37.0 s 22/5 |
//! | 15 ± 20 | 55.2, 0.40 | 20/20 18.6 s 23/1 | 20/20 12.9 s 18/0 | 20/20 41.5 s 26/7 | 20/20 24.9 s 17/3 |
//! | 30 ± 0 | 72.0, 0.40 | 20/20 21.5 s 29/2 | 20/20 26.0 s 28/2 | 20/20 34.0 s 22/5 | 20/20 32.2 s 21/5 |
//! | 30 ± 20 | 77.0, 0.40 | 20/20 23.9 s 26/2 | the same | 20/20 34.2 s 21/5 | the same |
//! | 30 ± 30 | 79.5, 0.50 | 19/20 17.3 s 26/2 | 20/20 16.0 s 16/1 | 19/20 25.3 s 22/5 | 18/20 38.9 s 26/6 |
//! | 30 ± 40 | 82.0, 0.60 | 20/20 35.3 s 49/6 | 20/20 10.8 s 12/0 | 17/20 38.2 s 44/12 | 20/20 37.6 s 21/5 |
//! | 50 ± 0 | 101.0, 0.40 | 0/20 1168/281 | 20/20 43.1 s 60/8 | 0/20 1142/358 | 18/20 29.6 s 27/7 |
//! | 50 ± 20 | 106.0, 0.41 | 16/20 39.6 s 79/15 | 19/20 25.0 s 43/4 | 9/20 39.7 s 131/42 | 16/20 37.0 s 40/11 |
//! | 50 ± 30 | 108.5, 0.52 | 13/20 48.6 s 191/42 | 20/20 23.5 s 27/2 | 6/20 41.8 s 226/75 | 19/20 43.2 s 26/6 |
//! | 50 ± 40 | 111.0, 0.62 | 11/20 31.8 s 285/67 | 18/20 17.7 s 24/2 | 8/20 38.7 s 304/100 | 19/20 40.7 s 24/6 |
//! | 80 ± 0 | 144.5, 0.40 | 2/20 28.8 s 707/168 | 19/20 16.0 s 25/1 | 1/20 20.9 s 717/223 | 17/20 37.8 s 28/6 |
//! | 80 ± 20 | 149.5, 0.50 | 11/20 42.6 s 201/46 | 19/20 20.8 s 24/1 | 7/20 25.5 s 250/78 | 18/20 45.3 s 26/5 |
//! | 80 ± 30 | 152.0, 0.60 | 9/20 37.4 s 286/66 | 20/20 12.1 s 10/0 | 4/20 43.6 s 358/110 | 20/20 47.8 s 22/5 |
//! | 80 ± 40 | 154.5, 0.71 | 1/20 42.6 s 693/163 | 20/20 15.8 s 14/0 | 0/20 732/228 | 19/20 51.3 s 24/6 |
//!
//! Held-out seeds 20..39, before → after, Dense pillar / Pocket maze: 50 ± 0 0/20 → 17/20 /
//! 0/20 → 18/20; 50 ± 20 17 → 18 / 13 → 19; 50 ± 30 14 → 19 / 10 → 20; 80 ± 0 5 → 19 / 0 →
//! 18; 80 ± 20 10 → 20 / 5 → 19; 80 ± 40 4 → 20 / 2 → 18 (30 ± 20 unchanged: 20/20, 19/20).
//! Each half alone (seeds 0..19): the rule's ζ with the old L_c gives 19/20 / 14/20 at
//! 50 ± 30 and 19/20 / 18/20 at 80 ± 40, but 15/20 / 14/20 at 80 ± 20; the rule's L_c with
//! ζ 0.4 gives 17/20 / 11/20, 11/20 / 7/20 and 18/20 / 19/20. Without jitter the
//! compensation does it all; with jitter the tolerance does most of it.
//!
//! Results are sensitive to the last millisecond of L_c (a trial is chaotic: 76 instead of
//! 77 ms at 30 ± 20 gives 19/20, 19/20), so a single 20-trial cell moves by a trial or two.
//! Only the virtual link is measured: on real cubes the rule needs the link's measured
//! one-way latency and jitter (`--latency-ms`, `--jitter-ms`).

/// The Table II link's one-way latency, ms (`toio run --latency-ms` default).
pub const DEFAULT_LATENCY_MS: f64 = 30.0;
/// The Table II link's jitter, ms (`toio run --jitter-ms` default).
pub const DEFAULT_JITTER_MS: f64 = 20.0;
/// The compensator's nominal latency L_c, ms, for a link of one-way `latency_ms` ± `jitter_ms`
/// (both ms): `2L + 17 − 0.55 (L − 30) + 0.25 (J − 20)`.
pub fn compensation_ms(latency_ms: f64, jitter_ms: f64) -> f64 {
    2.0 * latency_ms + 17.0 - 0.55 * (latency_ms - DEFAULT_LATENCY_MS)
        + 0.25 * (jitter_ms - DEFAULT_JITTER_MS)
}
