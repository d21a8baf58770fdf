//! The SPH terms of the controller against the equations (paper eq. 1–7): conservation and
//! invariance of the forces, the physics of pressure and viscosity, the passes against a naive
//! f64 evaluation, and the reference magnitudes and densities.

use sph_core::detector::DetectorParams;
use sph_core::prelude::*;
use sph_core::rng::SplitMix64;
use sph_core::sph::ForceTerms;

mod common;

use common::{forces, obs_at, random_swarm, scale};

fn rot(a: Real, v: Vector) -> Vector {
    let (s, c) = a.sin_cos();
    Vector::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

#[test]
fn sph_and_repulsion_forces_sum_to_zero() {
    let mut rng = SplitMix64::new(3);
    for &(n, side) in &[(8, 0.3), (50, 0.8), (200, 2.0)] {
        let (p, h) = random_swarm(&mut rng, n, side);
        let v: Vec<Vector> =
            (0..n).map(|_| Vector::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2))).collect();
        let f = forces(SphParams::default(), &p, &h, &v, Vector::new(0.5, 0.5));
        let sum: Vector = f.iter().map(|t| t.sph + t.repulsion).sum();
        let total: Real = f.iter().map(|t| (t.sph + t.repulsion).norm()).sum();
        assert!(total > 0.0);
        assert!(sum.norm() <= 1e-4 * total, "n={n}: |Σf| = {} against Σ|f| = {total}", sum.norm());
    }
}

#[test]
fn forces_are_translation_and_rotation_invariant() {
    let mut rng = SplitMix64::new(4);
    let n = 30;
    let (p, h) = random_swarm(&mut rng, n, 0.6);
    let v: Vec<Vector> =
        (0..n).map(|_| Vector::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2))).collect();
    let goal = Vector::new(0.7, 0.2);
    let base = forces(SphParams::default(), &p, &h, &v, goal);
    let s = scale(&base);

    let t = Vector::new(0.37, -0.21);
    let pt: Vec<Vector> = p.iter().map(|x| x + t).collect();
    let moved = forces(SphParams::default(), &pt, &h, &v, goal + t);
    for (a, b) in base.iter().zip(&moved) {
        assert!((a.sph - b.sph).norm() <= 2e-4 * s, "translation: {:?} vs {:?}", a.sph, b.sph);
        assert!((a.repulsion - b.repulsion).norm() <= 2e-4 * s);
        assert!((a.position - b.position).norm() <= 1e-4 * a.position.norm().max(1.0));
    }

    let ang = 0.9;
    let pr: Vec<Vector> = p.iter().map(|x| rot(ang, *x)).collect();
    let hr: Vec<Real> = h.iter().map(|x| x + ang).collect();
    let vr: Vec<Vector> = v.iter().map(|x| rot(ang, *x)).collect();
    let turned = forces(SphParams::default(), &pr, &hr, &vr, rot(ang, goal));
    for (a, b) in base.iter().zip(&turned) {
        assert!(
            (rot(ang, a.sph) - b.sph).norm() <= 2e-4 * s,
            "rotation: {:?} vs {:?}",
            rot(ang, a.sph),
            b.sph
        );
        assert!((rot(ang, a.repulsion) - b.repulsion).norm() <= 2e-4 * s);
        assert!((rot(ang, a.position) - b.position).norm() <= 1e-4 * a.position.norm().max(1.0));
    }
}

/// Two robots at rest 8 cm apart, headings 0; only pressure acts.
fn pressure_pair(rest_density: Real) -> ForceTerms {
    let params =
        SphParams { k_rep: 0.0, viscosity: 0.0, k_p: 0.0, k_d: 0.0, rest_density, ..SphParams::default() };
    let p = [Vector::new(0.0, 0.0), Vector::new(0.08, 0.0)];
    forces(params, &p, &[0.0, 0.0], &[Vector::zeros(); 2], Vector::zeros())[0]
}

#[test]
fn pressure_repels_above_rest_density_and_attracts_below() {
    let rho = pressure_pair(288.0).density;
    // Robot 0 is on the left: repulsion pushes it to −x, attraction to +x.
    let over = pressure_pair(rho * 0.5);
    assert!(over.pressure > 0.0);
    assert!(over.sph.x < 0.0 && over.sph.y.abs() < 1e-6 * over.sph.x.abs(), "{:?}", over.sph);
    let under = pressure_pair(rho * 2.0);
    assert!(under.pressure < 0.0);
    assert!(under.sph.x > 0.0, "{:?}", under.sph);
    let rest = pressure_pair(rho);
    assert!(rest.sph.norm() < 1e-3 * under.sph.norm());
}

#[test]
fn viscosity_drives_neighbour_velocities_together() {
    let params = SphParams {
        k_rep: 0.0,
        stiffness: 0.0,
        k_p: 0.0,
        k_d: 0.0,
        detector: DetectorParams { enabled: false, ..DetectorParams::default() },
        ..SphParams::default()
    };
    let p = [Vector::new(0.0, 0.0), Vector::new(0.0, 0.1)];
    let robots = obs_at(&p, &[0.0, 0.0]);
    let mut c = SphController::new(params, 2).unwrap();
    c.record_force_terms(true);
    c.set_velocities(&[Vector::new(0.1, 0.0), Vector::new(-0.1, 0.0)]).unwrap();
    let mut out = [Command::default(); 2];
    let mut gap = 0.2;
    for k in 0..20 {
        c.step(&Observation::new(&robots, Targets::Single(Vector::zeros())), &mut out).unwrap();
        let f = c.force_terms().expect("force terms are recorded");
        let dv = c.velocities()[0] - c.velocities()[1];
        if k == 0 {
            assert!(f[0].sph.x < 0.0 && f[1].sph.x > 0.0, "{:?} {:?}", f[0].sph, f[1].sph);
        }
        assert!(dv.norm() < gap, "cycle {k}: {} !< {gap}", dv.norm());
        gap = dv.norm();
    }
    assert!(gap < 0.1);
}

/// Straight from the equations, in f64, every pair: the reference for the passes.
fn naive_reference(params: &SphParams, q: &[Vector], v: &[Vector]) -> Vec<(f64, [f64; 2], [f64; 2])> {
    let h = params.h as f64;
    let m = params.mass as f64;
    let cut = params.kappa as f64 * h;
    let w = |r: f64| if r <= cut { (-(r * r) / (h * h)).exp() / (std::f64::consts::PI * h * h) } else { 0.0 };
    let n = q.len();
    let d = |i: usize, j: usize| [(q[i].x - q[j].x) as f64, (q[i].y - q[j].y) as f64];
    let grad = |i: usize, j: usize| {
        let dd = d(i, j);
        let r = (dd[0] * dd[0] + dd[1] * dd[1]).sqrt();
        let c = -2.0 / (h * h) * w(r);
        [c * dd[0], c * dd[1]]
    };
    let rho: Vec<f64> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let dd = d(i, j);
                    m * w((dd[0] * dd[0] + dd[1] * dd[1]).sqrt())
                })
                .sum()
        })
        .collect();
    let rho0 = params.rest_density as f64;
    let k = params.stiffness as f64;
    let mu = params.viscosity as f64;
    let sigma: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let p = k * rho0 * ((rho[i] / rho0).powi(7) - 1.0);
            let mut l = [[0.0f64; 2]; 2];
            for j in 0..n {
                if j == i {
                    continue;
                }
                let g = grad(i, j);
                let dv = [(v[j].x - v[i].x) as f64, (v[j].y - v[i].y) as f64];
                for a in 0..2 {
                    for b in 0..2 {
                        l[a][b] += m / rho[j] * dv[a] * g[b];
                    }
                }
            }
            let div = l[0][0] + l[1][1];
            [
                -p + mu * (2.0 * l[0][0] - 2.0 / 3.0 * div),
                mu * (l[1][0] + l[0][1]),
                -p + mu * (2.0 * l[1][1] - 2.0 / 3.0 * div),
            ]
        })
        .collect();
    (0..n)
        .map(|i| {
            let mut f = [0.0; 2];
            let mut r = [0.0; 2];
            for j in 0..n {
                if j == i {
                    continue;
                }
                let g = grad(i, j);
                let t: Vec<f64> = (0..3)
                    .map(|c| sigma[i][c] / (rho[i] * rho[i]) + sigma[j][c] / (rho[j] * rho[j]))
                    .collect();
                f[0] += m * (t[0] * g[0] + t[1] * g[1]);
                f[1] += m * (t[1] * g[0] + t[2] * g[1]);
                let dd = d(i, j);
                let dist = (dd[0] * dd[0] + dd[1] * dd[1]).sqrt().max(params.r_min_rep as f64);
                // The crowd weight min(1, ρ_r ½(m/ρ_i + m/ρ_j))² of the extension, 1 without it.
                let vol = params
                    .repulsion_density
                    .map_or(1.0, |rr| (rr as f64 * 0.5 * (m / rho[i] + m / rho[j])).min(1.0).powi(2));
                let c = params.k_rep as f64 * vol * w((dd[0] * dd[0] + dd[1] * dd[1]).sqrt()) / (dist * dist);
                r[0] += c * dd[0];
                r[1] += c * dd[1];
            }
            (rho[i], f, r)
        })
        .collect()
}

#[test]
fn passes_match_the_equations_computed_naively_in_f64() {
    // The default (crowd-weighted repulsion) and the paper's reading (eq. 6 as written).
    passes_match_naive(SphParams::default());
    passes_match_naive(SphParams::paper());
}

fn passes_match_naive(params: SphParams) {
    let mut rng = SplitMix64::new(11);
    let n = 40;
    let (p, h) = random_swarm(&mut rng, n, 0.7);
    let v: Vec<Vector> =
        (0..n).map(|_| Vector::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2))).collect();
    let f = forces(params, &p, &h, &v, Vector::zeros());
    let q: Vec<Vector> = p.iter().zip(&h).map(|(p, h)| params.drive.effective_centre(*p, *h)).collect();
    let want = naive_reference(&params, &q, &v);
    let s = want.iter().map(|(_, f, _)| (f[0] * f[0] + f[1] * f[1]).sqrt()).fold(0.0, f64::max);
    let sr = want.iter().map(|(_, _, r)| (r[0] * r[0] + r[1] * r[1]).sqrt()).fold(0.0, f64::max);
    for (i, (got, (rho, fs, fr))) in f.iter().zip(&want).enumerate() {
        assert!(((got.density as f64) - rho).abs() <= 1e-5 * rho, "robot {i}: ρ {} vs {rho}", got.density);
        assert!(
            ((got.sph.x as f64 - fs[0]).powi(2) + (got.sph.y as f64 - fs[1]).powi(2)).sqrt() <= 1e-4 * s,
            "robot {i} f_sph"
        );
        assert!(
            ((got.repulsion.x as f64 - fr[0]).powi(2) + (got.repulsion.y as f64 - fr[1]).powi(2)).sqrt()
                <= 1e-4 * sr,
            "robot {i} f_rep"
        );
    }
}

#[test]
fn reference_accelerations_match_hand_computation() {
    let p = SphParams { h: 0.06, k_rep: 1.3e-3, k_obs: 1e-3, ..SphParams::default() };
    let r = p.reference_accelerations();
    // docs/paper-notes.md §1.4: ≈ 1.5 m/s² at 45 mm, 0.7 at 60 mm; f_obs ≈ 2.3 at 30 mm, 0.5 at 60 mm.
    assert!((r.repulsion_at_contact - 1.46).abs() < 0.05, "{r:?}");
    assert!((r.repulsion_at_60mm - 0.70).abs() < 0.03, "{r:?}");
    assert!((r.obstacle_at_30mm - 2.3).abs() < 0.1, "{r:?}");
    assert!((r.obstacle_at_60mm - 0.54).abs() < 0.05, "{r:?}");
    // Set B by hand: K_rep α e^{−(0.045/0.25)²} / 0.045 with α = 1/(π 0.25²).
    let b = SphParams::default().reference_accelerations();
    let alpha = 1.0 / (std::f32::consts::PI * 0.0625);
    let want = 6.77e-3 * alpha * (-(0.045f32 / 0.25).powi(2)).exp() / 0.045;
    assert!((b.repulsion_at_contact - want).abs() < 1e-3 * want, "{b:?} vs {want}");
    assert!((b.max_negative_pressure - 0.03 * 288.0).abs() < 1e-4);
}

#[test]
fn rest_density_of_hex_lattice() {
    let rho = sph_core::sph::rest_density_hex(0.06, 2.0, 0.06, 1.0);
    assert!((rho - 320.0).abs() < 10.0, "{rho}");
}
