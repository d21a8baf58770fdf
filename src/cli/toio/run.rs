//! `toio run`: trials through the bridge, on real or virtual cubes.

use core::sync::atomic::AtomicBool;
use core::time::Duration;
use std::io::BufRead as _;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context as _, Result, bail};
use clap::Args;
use rayon::prelude::*;
use sph_core::latency::{LatencyParams, compensate};
use sph_core::link_rule;
use sph_core::registry::ControllerKind;
use sph_sim::formation::FormationRun;
use sph_sim::scenario::BUILTIN_NAMES;
use sph_sim::toio::{
    LinkModel, VirtualField, VirtualOptions, bridge_config, check_field_on_mat, trial_record,
};
use sph_sim::{
    BatchResults, ControllerFactory as _, ControllerSpec, DetectorTolerance, RobotProfile, Scenario,
    TableRow, TrialRecord,
};
use sph_toio::bridge::{self, BridgeConfig, BridgeReport};
use sph_toio::mat::{Mat, MatFrame, YAxis};

/// Arguments of `toio run`.
#[derive(Debug, Clone, Args)]
pub struct ToioRunArgs {
    /// A built-in scenario name (e.g. real_dense_pillar, real_pocket_maze) or a `.toml` file.
    #[arg(long)]
    pub scenario: String,
    /// Controller: sph-obs, sph-obs-paper, sph, rvo, bound.
    #[arg(long)]
    pub controller: String,
    /// Number of cubes (default: the scenario's robot count).
    #[arg(long)]
    pub cubes: Option<usize>,
    /// The mat the field lies on (its bottom-left corner at the field's origin, +y up).
    #[arg(long, default_value = "developer")]
    pub mat: String,
    /// Use virtual cubes (sph-sim physics behind the same byte-level link) instead of
    /// real ones.
    #[arg(long = "virtual")]
    pub virtual_cubes: bool,
    /// Trials (real cubes: you are asked to place the cubes before each one).
    #[arg(long, default_value_t = 1)]
    pub trials: usize,
    /// Base seed: trial k uses seed + k (placement, noise, link draws, controller).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Link: mean one-way latency, ms (both directions; default 30). Virtual cubes: the
    /// simulated link. Real cubes: your measured link, if given; it sets the compensation
    /// and the detector tolerance by the link rule (`sph_core::link_rule`).
    #[arg(long)]
    pub latency_ms: Option<f64>,
    /// Link: jitter (uniform ±), ms (default 20). Virtual: simulated; real: measured, sets
    /// the detector tolerance by the link rule.
    #[arg(long)]
    pub jitter_ms: Option<f64>,
    /// Virtual link: fraction of notifications lost.
    #[arg(long, default_value_t = 0.05)]
    pub loss: f32,
    /// Virtual cubes: standard deviation of the position noise, mm.
    #[arg(long, default_value_t = 0.0)]
    pub noise_mm: f32,
    /// Nominal latency for sph-core's latency compensator, ms (0 = off). Default: for
    /// sph-obs, sph-obs-paper and sph, the link rule 1.45 × latency + 0.25 × jitter +
    /// 28.5 ms (77 ms at the defaults; on real cubes without --latency-ms, 150 ms, the toio
    /// SDK's figure); off for rvo and bound (measured: they fail with it).
    #[arg(long)]
    pub compensate_ms: Option<f64>,
    /// Send sph-obs's wheel speeds as they are: no overdrive of the compensator's wheel
    /// targets against the cube's motor lag (docs/extensions.md §10; the baselines never get
    /// it).
    #[arg(long)]
    pub no_overdrive: bool,
    /// Never command more than this wheel speed, m/s (default: 115 units ≈ 0.324 m/s).
    #[arg(long)]
    pub speed_limit: Option<f32>,
    /// Override the scenario's time limit, s.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Write results as JSON here (the `sph-swarm run` format, one row).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw Fig. 4 (the first successful trial, else the first) to this `.svg` or `.png`.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

fn ms(v: f64, what: &str) -> Result<Duration> {
    if !(v.is_finite() && (0.0..=10_000.0).contains(&v)) {
        bail!("--{what} must be between 0 and 10000 ms, got {v}");
    }
    Ok(Duration::from_secs_f64(v / 1000.0))
}

struct Setup {
    label: String,
    scenario: Scenario,
    spec: ControllerSpec,
    frame: MatFrame,
    options: VirtualOptions,
    config: BridgeConfig,
    latency: LatencyParams,
    /// Where the SPH detector's ζ and I_thr came from (`None`: no detector).
    detector: Option<DetectorTolerance>,
}

fn setup(a: &ToioRunArgs) -> Result<Setup> {
    let kind: ControllerKind = a.controller.parse()?;
    let mut scenario = Scenario::load(&a.scenario)?;
    let label =
        if BUILTIN_NAMES.contains(&a.scenario.as_str()) { a.scenario.clone() } else { scenario.name.clone() };
    if let Some(n) = a.cubes {
        if n == 0 {
            bail!("--cubes must be at least 1");
        }
        scenario.robots.count = n;
    }
    if let Some(t) = a.time_limit {
        scenario.time_limit = t as f32;
    }
    scenario.validate("command line")?;
    let mat = Mat::named(&a.mat).with_context(|| {
        let names: Vec<&str> = Mat::NAMED.iter().map(|(n, _)| *n).collect();
        format!("unknown mat `{}` (known: {}, developer_1 … developer_12)", a.mat, names.join(", "))
    })?;
    let frame = MatFrame::new(mat, YAxis::Up);
    check_field_on_mat(&scenario, &frame)?;
    let (latency_ms, jitter_ms) = link_ms(a);
    let notifications = LinkModel::new(ms(latency_ms, "latency-ms")?, ms(jitter_ms, "jitter-ms")?, a.loss)?;
    if !(a.noise_mm.is_finite() && a.noise_mm >= 0.0) {
        bail!("--noise-mm must be >= 0, got {}", a.noise_mm);
    }
    let options = VirtualOptions {
        profile: RobotProfile::TOIO,
        notifications,
        commands: LinkModel { loss: 0.0, ..notifications },
        position_noise: a.noise_mm / 1000.0,
        ..VirtualOptions::ideal(a.seed)
    };
    let mut config = bridge_config(&scenario, frame);
    if let Some(l) = a.speed_limit {
        config.speed_limit = l;
    }
    // The link rule (`sph_core::link_rule`): on virtual cubes, and on real ones whose link
    // latency is given; real cubes without one keep the toio SDK's 150 ms.
    let default_ms = if !compensates_by_default(kind) {
        0.0
    } else if a.virtual_cubes || a.latency_ms.is_some() {
        link_rule::compensation_ms(latency_ms, jitter_ms)
    } else {
        150.0
    };
    let c_ms = a.compensate_ms.unwrap_or(default_ms);
    let latency = if c_ms > 0.0 {
        LatencyParams {
            latency: ms(c_ms, "compensate-ms")?.as_secs_f32(),
            motor_tau: RobotProfile::TOIO.motor_tau,
            enabled: true,
            overdrive: !a.no_overdrive,
        }
    } else {
        LatencyParams::OFF
    };
    let mut spec = ControllerSpec::for_scenario(kind, &scenario, &a.scenario)?;
    let detector = spec.apply_link_rule(&scenario, jitter_ms / 1000.0, c_ms / 1000.0)?;
    Ok(Setup { label, scenario, spec, frame, options, config, latency, detector })
}

/// The link's one-way latency and jitter, ms: the options, or 30 ms ± 20 ms.
fn link_ms(a: &ToioRunArgs) -> (f64, f64) {
    (
        a.latency_ms.unwrap_or(link_rule::DEFAULT_LATENCY_MS),
        a.jitter_ms.unwrap_or(link_rule::DEFAULT_JITTER_MS),
    )
}

/// Whether `toio run` wraps `kind` in the latency compensator unless `--compensate-ms`
/// says otherwise.
///
/// On for the SPH family, off for rvo and bound: measured on virtual cubes at the Table II
/// link, the SPH controllers need the prediction to stop oscillating and firing the gap
/// detector, while rvo and bound only get loose from pillars by the wobble the latency
/// gives them (the table and the reasons: `docs/link-rule.md`, "Which controllers are
/// compensated").
fn compensates_by_default(kind: ControllerKind) -> bool {
    match kind {
        ControllerKind::SphObs | ControllerKind::SphObsPaper | ControllerKind::Sph => true,
        ControllerKind::Rvo | ControllerKind::RvoAssign | ControllerKind::Bound => false,
    }
}

fn controller(s: &Setup, seed: u64) -> Result<Box<dyn sph_core::controller::Controller>> {
    let c = s.spec.build(s.scenario.robots.count, seed)?;
    Ok(compensate(c, s.latency)?)
}

/// The scenario's formation, as the bridge's per-robot targets (`None`: one goal).
fn formation(s: &Setup) -> Result<Option<FormationRun>> {
    Ok(s.scenario.formation.is_some().then(|| FormationRun::new(&s.scenario)).transpose()?)
}

/// One bridge run of `c` on `links`: to the goal, or to the formation's targets.
async fn bridge_run<L: sph_toio::link::CubeLink, K: bridge::BridgeClock>(
    c: &mut dyn sph_core::controller::Controller,
    links: &mut [L],
    clock: &mut K,
    config: &BridgeConfig,
    plan: Option<&mut FormationRun>,
    stop: &AtomicBool,
) -> Result<BridgeReport, bridge::BridgeError> {
    match plan {
        Some(p) => bridge::run_with_targets(c, links, clock, config, p, stop).await,
        None => bridge::run(c, links, clock, config, stop).await,
    }
}

fn virtual_trial(s: &Setup, seed: u64) -> Result<(TrialRecord, BridgeReport)> {
    let options = VirtualOptions { seed, ..s.options };
    let (mut field, mut cubes) = VirtualField::placed(&s.scenario, s.frame, seed, &options)?;
    let mut c = controller(s, seed)?;
    let mut plan = formation(s)?;
    let stop = AtomicBool::new(false);
    let report =
        bridge::block_on(bridge_run(c.as_mut(), &mut cubes, &mut field, &s.config, plan.as_mut(), &stop))??;
    Ok((trial_record(&report, seed, Some(&field.ground_truth()), plan.as_ref()), report))
}

fn real_trials(s: &Setup, a: &ToioRunArgs) -> Result<Vec<(TrialRecord, BridgeReport)>> {
    use sph_toio::ble::{BleCentral, ConnectOptions, ScanOptions};
    let n = s.scenario.robots.count;
    bridge::block_on(async {
        let stop: Arc<AtomicBool> = bridge::watch_ctrl_c()?;
        let central =
            BleCentral::new().await.context("cannot run on real cubes (use --virtual for virtual ones)")?;
        let mut cubes = central
            .connect_nearest(n, &ScanOptions::default(), &ConnectOptions::default())
            .await
            .with_context(|| format!("cannot connect to {n} toio cubes"))?;
        let mut out = Vec::new();
        for k in 0..a.trials {
            let seed = a.seed + k as u64;
            if a.trials > 1 {
                eprintln!(
                    "trial {}/{}: place the {n} cubes in the start area, then press Enter",
                    k + 1,
                    a.trials
                );
                let mut line = String::new();
                std::io::stdin().lock().read_line(&mut line).context("reading stdin")?;
            }
            let mut c = controller(s, seed)?;
            let mut plan = formation(s)?;
            let mut clock = bridge::WallClock::start();
            let report =
                bridge_run(c.as_mut(), &mut cubes, &mut clock, &s.config, plan.as_mut(), &stop).await?;
            let interrupted = report.outcome == bridge::Outcome::Interrupted;
            out.push((trial_record(&report, seed, None, plan.as_ref()), report));
            if interrupted {
                eprintln!("interrupted: every cube was sent a stop");
                break;
            }
        }
        Ok::<_, anyhow::Error>(out)
    })?
}

/// Run `toio run`.
pub fn run(a: &ToioRunArgs) -> Result<()> {
    if a.trials == 0 {
        bail!("--trials must be at least 1");
    }
    let s = setup(a)?;
    let t0 = std::time::Instant::now();
    let trials: Vec<(TrialRecord, BridgeReport)> = if a.virtual_cubes {
        (0..a.trials)
            .into_par_iter()
            .map(|k| virtual_trial(&s, a.seed + k as u64))
            .collect::<Result<Vec<_>>>()?
    } else {
        real_trials(&s, a)?
    };
    let secs = t0.elapsed().as_secs_f64();
    let profile = if a.virtual_cubes { "virtual-toio" } else { "toio" };
    let kind = s.spec.kind;
    let records: Vec<TrialRecord> = trials.iter().map(|(r, _)| r.clone()).collect();
    let plotted = records.iter().find(|r| r.success).or(records.first()).cloned();
    let mut lean: Vec<TrialRecord> = records;
    for r in &mut lean {
        r.trajectory = None;
    }
    let row = TableRow::summarise(&s.label, kind.name(), profile, lean);
    let (latency_ms, jitter_ms) = link_ms(a);
    let compensation =
        if s.latency.enabled { format!("{:.0} ms", s.latency.latency * 1000.0) } else { "off".into() };
    let detector = s.detector.map_or_else(String::new, |d| format!(", {d}"));
    let heading = if a.virtual_cubes {
        format!(
            "{} / {kind} / virtual cubes, {latency_ms} ms ± {jitter_ms} ms, {:.0} % lost, compensation {compensation}{detector}: {} trials (wall time {secs:.1} s)",
            s.label,
            100.0 * a.loss,
            row.trials
        )
    } else {
        format!(
            "{} / {kind} / real cubes, compensation {compensation}{detector}: {} trials",
            s.label, row.trials
        )
    };
    print!(
        "{}",
        super::super::sim::format_table(
            std::slice::from_ref(&row),
            std::slice::from_ref(&s.label),
            &[kind],
            &heading
        )
    );
    print!("{}", super::super::formation::format_formation(std::slice::from_ref(&row)));
    let (motor, stops, lost): (u64, u64, u64) = trials.iter().fold((0, 0, 0), |acc, (_, rep)| {
        rep.cubes.iter().fold(acc, |(m, st, l), c| (m + c.motor_commands, st + c.stops, l + c.write_errors))
    });
    println!(
        "bridge: {motor} motor commands, {stops} stops, {lost} failed writes; every cube stopped at the end: {}",
        trials.iter().all(|(_, r)| r.all_stopped())
    );
    if let Some(p) = &a.json {
        let config = serde_json::json!({
            "command": "toio run",
            "sim_version": sph_sim::VERSION,
            "trials": a.trials,
            "base_seed": a.seed,
            "virtual": a.virtual_cubes,
            "mat": a.mat,
            "link": {
                "latency_ms": latency_ms,
                "jitter_ms": jitter_ms,
                "given": {"latency_ms": a.latency_ms.is_some(), "jitter_ms": a.jitter_ms.is_some()},
                "loss": a.loss,
                "noise_mm": a.noise_mm,
            },
            "latency_compensation": s.latency,
            "detector_tolerance": s.detector.map(|d| d.json()),
            "profile": RobotProfile::TOIO,
            "bridge": {
                "period_s": trials.first().map(|(_, r)| r.period.as_secs_f64()),
                "speed_limit": s.config.speed_limit,
                "command_duration_ms": s.config.command_duration.as_millis() as u64,
            },
            "jobs": [{
                "scenario": s.label,
                "scenario_definition": s.scenario,
                "controller": kind.name(),
                "params": s.spec.params,
            }],
        });
        let doc = BatchResults { version: sph_sim::VERSION.to_owned(), config, rows: vec![row.clone()] };
        let text = serde_json::to_string_pretty(&doc).context("encoding results")?;
        sph_sim::write_atomic(p, text.as_bytes())?;
    }
    if let (Some(path), Some(rec)) = (&a.plot, plotted) {
        let title = format!(
            "{} / {kind} / {profile} / seed {}: {}",
            s.label,
            rec.seed,
            match rec.time_to_goal_s {
                Some(t) if rec.success => format!("goal in {t:.1} s"),
                _ => "no success".to_owned(),
            }
        );
        super::super::plot::write_trajectories(path, &s.scenario, &rec, &title)?;
    }
    Ok(())
}
