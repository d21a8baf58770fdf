//! `sph-swarm toio …`: talk to toio Core Cubes, or translate their protocol by hand.
//!
//! - `toio scan [--timeout S] [--count N] [--name TEXT] [--json]`: list nearby cubes (needs a
//!   Bluetooth adapter; without one it fails with a message saying so).
//! - `toio encode JSON [-v]`: print the bytes of a command, e.g.
//!   `toio encode '{"type":"motor","left":100,"right":-20}'` → `01 01 01 64 02 02 14`.
//! - `toio decode CHARACTERISTIC HEX… [--compact]`: print a notification (or a written
//!   command) as JSON, e.g. `toio decode id 03 --compact` → `{"type":"position_id_missed"}`.
//!
//! - `toio run --scenario NAME|FILE --controller NAME [--virtual] …`: run trials through the
//!   toio bridge, on real cubes over Bluetooth or on byte-level virtual cubes (`--virtual`:
//!   latency, jitter, loss and noise on a virtual clock), writing the same results JSON and
//!   Fig. 4 plot as `sph-swarm run`.
//!
//! The JSON forms are documented in `crates/sph-toio/README.md`. Needs `sph-toio` with the
//! `json`, `ble` and `ctrl-c` features, and `sph-sim` with `toio` (the virtual cubes).
//! `toio run` is [`run`](mod@run) (src/cli/toio/run.rs).

use core::time::Duration;
use std::io::Read as _;

use anyhow::{Context as _, Result, bail};
use clap::{Args, Subcommand};
use sph_toio::ble::{ScanOptions, blocking};
use sph_toio::json;

pub use run::ToioRunArgs;

/// Arguments of `sph-swarm toio`.
#[derive(Debug, Args)]
pub struct ToioArgs {
    #[command(subcommand)]
    cmd: ToioCmd,
}

#[derive(Debug, Subcommand)]
enum ToioCmd {
    /// Scan for toio Core Cubes advertising the toio service (needs a Bluetooth adapter).
    Scan {
        /// How long to scan, in seconds.
        #[arg(long, default_value_t = 5.0)]
        timeout: f64,
        /// Stop as soon as this many cubes are found.
        #[arg(long)]
        count: Option<usize>,
        /// Only cubes whose advertised name contains this text (e.g. `a1B` of `toio-a1B`).
        #[arg(long)]
        name: Option<String>,
        /// Print JSON lines instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print the bytes (hex) of a command given as JSON ("-" reads it from stdin).
    #[command(
        after_help = "Example: sph-swarm toio encode '{\"type\":\"motor\",\"left\":100,\"right\":-20}'\n\
        See crates/sph-toio/README.md for every command type."
    )]
    Encode {
        /// The command, tagged by "type", e.g. '{"type":"motor","left":100,"right":-20}'.
        json: String,
        /// Also print the characteristic and the write mode.
        #[arg(short, long)]
        verbose: bool,
    },
    /// Run trials through the toio bridge: real cubes over Bluetooth, or virtual cubes.
    #[command(after_help = "Example: sph-swarm toio run --scenario real_dense_pillar --controller sph-obs \
        --virtual --trials 5 --json out.json --plot fig4.svg")]
    Run(Box<ToioRunArgs>),
    /// Print a notification (or a written command) as JSON.
    #[command(after_help = "Example: sph-swarm toio decode id 01 C5 02 7F 01 32 01 BC 02 82 01 32 01")]
    Decode {
        /// id, motor, light, sound, sensor, button, battery, config, or a characteristic UUID.
        characteristic: String,
        /// The bytes in hex: "01 c5 02", "01c502", "01:c5:02" or several arguments.
        #[arg(required = true, num_args = 1..)]
        hex: Vec<String>,
        /// One line instead of pretty-printed JSON.
        #[arg(long)]
        compact: bool,
    },
}

/// Run `sph-swarm toio …`.
///
/// # Errors
/// A message naming what was wrong: bad JSON or hex, an unknown characteristic, a value out
/// of range, or no Bluetooth adapter for `scan`.
pub fn run(args: ToioArgs) -> Result<()> {
    match args.cmd {
        ToioCmd::Scan { timeout, count, name, json } => scan(timeout, count, name, json),
        ToioCmd::Encode { json, verbose } => {
            let text = if json == "-" {
                let mut s = String::new();
                std::io::stdin().read_to_string(&mut s).context("reading the command from stdin")?;
                s
            } else {
                json
            };
            println!("{}", encode_output(&text, verbose)?);
            Ok(())
        }
        ToioCmd::Decode { characteristic, hex, compact } => {
            println!("{}", decode_output(&characteristic, &hex.join(" "), compact)?);
            // Decoded as sent (the official SDKs do too), but said: the value is off the spec.
            if let Some(r) = out_of_range(&characteristic, &hex.join(" ")) {
                eprintln!("warning: {r}");
            }
            Ok(())
        }
        ToioCmd::Run(a) => run::run(&a),
    }
}

mod run;

fn scan(timeout: f64, count: Option<usize>, name: Option<String>, as_json: bool) -> Result<()> {
    if !(timeout.is_finite() && timeout > 0.0 && timeout <= 3600.0) {
        bail!("--timeout must be between 0 and 3600 seconds, got {timeout}");
    }
    let options =
        ScanOptions { timeout: Duration::from_secs_f64(timeout), max_cubes: count, name_contains: name };
    let cubes = blocking::scan(&options).context("cannot scan for toio cubes")?;
    if as_json {
        for c in &cubes {
            println!("{}", serde_json::json!({ "name": c.name, "address": c.address, "rssi": c.rssi }));
        }
    } else if cubes.is_empty() {
        eprintln!("no toio cubes found within {timeout} s (is the cube on, and not connected elsewhere?)");
    } else {
        println!("{:<26} {:<18} {:>5}", "NAME", "ADDRESS", "RSSI");
        for c in &cubes {
            let rssi = c.rssi.map_or_else(|| "?".to_string(), |r| r.to_string());
            println!("{:<26} {:<18} {:>5}", c.name.as_deref().unwrap_or("(no name)"), c.address, rssi);
        }
    }
    Ok(())
}

fn encode_output(text: &str, verbose: bool) -> Result<String> {
    let enc = json::encode_command(text.trim())?;
    let hex = json::to_hex(&enc.bytes);
    if !verbose {
        return Ok(hex);
    }
    let mode = match enc.write_mode {
        sph_toio::WriteMode::WithResponse => "with response",
        sph_toio::WriteMode::WithoutResponse => "without response",
    };
    Ok(format!(
        "characteristic: {} ({})\nwrite:          {mode}\nbytes:          {hex}",
        enc.characteristic,
        enc.characteristic.uuid_str()
    ))
}

/// The first decoded field outside the spec's documented range, if the input decodes as a
/// notification.
fn out_of_range(characteristic: &str, hex: &str) -> Option<sph_toio::protocol::OutOfRange> {
    let ch = json::parse_characteristic(characteristic).ok()?;
    let bytes = json::parse_hex(hex).ok()?;
    sph_toio::Notification::decode(ch, &bytes).ok()?.out_of_range()
}

fn decode_output(characteristic: &str, hex: &str, compact: bool) -> Result<String> {
    let ch = json::parse_characteristic(characteristic)?;
    let bytes = json::parse_hex(hex)?;
    Ok(json::decode_to_json(ch, &bytes, !compact)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        toio: ToioArgs,
    }

    #[test]
    fn cli_definition_is_valid() {
        use clap::CommandFactory as _;
        Cli::command().debug_assert();
        let cli = Cli::try_parse_from(["toio", "decode", "motor", "e0", "32", "00"]).unwrap();
        assert!(matches!(cli.toio.cmd, ToioCmd::Decode { ref hex, .. } if hex.len() == 3));
        assert!(Cli::try_parse_from(["toio", "decode", "motor"]).is_err());
    }

    #[test]
    fn run_parses_its_options() {
        let cli = Cli::try_parse_from([
            "toio",
            "run",
            "--scenario",
            "real_dense_pillar",
            "--controller",
            "sph-obs",
            "--virtual",
            "--trials",
            "5",
            "--latency-ms",
            "30",
            "--jitter-ms",
            "20",
            "--loss",
            "0.05",
        ])
        .unwrap();
        let ToioCmd::Run(a) = cli.toio.cmd else { panic!("not run") };
        assert!(a.virtual_cubes && a.trials == 5 && a.loss == 0.05 && a.mat == "developer");
        assert!(Cli::try_parse_from(["toio", "run", "--controller", "sph-obs"]).is_err());
    }

    fn run_args(extra: &[&str]) -> ToioRunArgs {
        let mut argv = vec!["toio", "run", "--scenario", "real_dense_pillar", "--controller", "sph-obs"];
        argv.extend_from_slice(extra);
        match Cli::try_parse_from(argv).unwrap().toio.cmd {
            ToioCmd::Run(a) => *a,
            _ => unreachable!(),
        }
    }

    #[test]
    fn a_virtual_run_writes_the_simulator_results_and_plot() {
        let dir = std::env::temp_dir().join(format!("sph-toio-run-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (json, svg) = (dir.join("r.json"), dir.join("p.svg"));
        let a = run_args(&[
            "--virtual",
            "--trials",
            "2",
            "--cubes",
            "3",
            "--time-limit",
            "3",
            "--json",
            json.to_str().unwrap(),
            "--plot",
            svg.to_str().unwrap(),
        ]);
        run::run(&a).unwrap();
        let doc: sph_sim::BatchResults =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let row = &doc.rows[0];
        assert_eq!(
            (row.scenario.as_str(), row.controller.as_str(), row.profile.as_str()),
            ("real_dense_pillar", "sph-obs", "virtual-toio")
        );
        assert_eq!((row.trials, row.valid_trials, row.successes), (2, 2, 0));
        assert_eq!(row.records[0].final_positions.len(), 3);
        assert_eq!(row.records[1].seed, 1);
        assert!((row.records[0].sim_time_s - 3.0).abs() < 1e-9);
        assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// The compensation default per controller (`compensates_by_default`): on for sph-obs,
    /// off for bound, and `--compensate-ms` overrides it; the results file says which.
    #[test]
    fn compensation_defaults_per_controller() {
        let compensation = |controller: &str, extra: &[&str]| {
            let short = [&["--cubes", "2", "--time-limit", "0.5"], extra].concat();
            let (config, _) = run_config("real_dense_pillar", controller, &short);
            let c = &config["latency_compensation"];
            (c["enabled"].as_bool().unwrap(), c["latency"].as_f64().unwrap())
        };
        let (on, l) = compensation("sph-obs", &[]);
        assert!(on && (l - 0.077).abs() < 1e-6, "{on} {l}");
        assert!(!compensation("bound", &[]).0);
        assert!(!compensation("rvo", &[]).0);
        assert!(compensation("bound", &["--compensate-ms", "77"]).0);
        assert!(!compensation("sph-obs", &["--compensate-ms", "0"]).0);
    }

    /// A short virtual run of `controller`: the results JSON's `config` and its row, with
    /// `extra` options.
    fn run_config(
        scenario: &str,
        controller: &str,
        extra: &[&str],
    ) -> (serde_json::Value, sph_sim::TableRow) {
        static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let k = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("sph-toio-rule-{}-{k}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let json = dir.join("r.json");
        let mut argv = vec!["toio", "run", "--scenario", scenario, "--controller", controller, "--virtual"];
        argv.extend_from_slice(extra);
        argv.extend_from_slice(&["--json", json.to_str().unwrap()]);
        let ToioCmd::Run(a) = Cli::try_parse_from(argv).unwrap().toio.cmd else { unreachable!() };
        run::run(&a).unwrap();
        let doc: sph_sim::BatchResults =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        (doc.config, doc.rows.into_iter().next().unwrap())
    }

    /// The shipped real Dense pillar with `table` (TOML) appended, written as `dir/name`.
    fn pillar_with(dir: &std::path::Path, name: &str, table: &str) -> std::path::PathBuf {
        let shipped = include_str!("../../scenarios/real_dense_pillar.toml");
        assert!(
            !shipped.lines().any(|l| l.starts_with("[controllers.")),
            "the real fields ship no detector values"
        );
        std::fs::create_dir_all(dir).unwrap();
        let file = dir.join(name);
        std::fs::write(&file, format!("{shipped}\n{table}")).unwrap();
        file
    }

    fn detector_of(config: &serde_json::Value) -> (f64, f64) {
        let p = &config["jobs"][0]["params"]["sph"]["detector"];
        (p["zeta"].as_f64().unwrap(), p["threshold"].as_f64().unwrap())
    }

    /// `toio run` sets the compensation and the detector from the link (the link rule) and
    /// records where they came from; a scenario's own `detector.zeta` wins over the rule
    /// while the rule still fills in the threshold.
    #[test]
    fn the_link_rule_sets_compensation_and_detector_unless_the_scenario_does() {
        let short = ["--cubes", "2", "--time-limit", "0.3"];
        let (c, _) = run_config("real_dense_pillar", "sph-obs", &short);
        assert!((c["latency_compensation"]["latency"].as_f64().unwrap() - 0.077).abs() < 1e-6);
        assert_eq!(c["detector_tolerance"]["zeta_from"], "link rule");
        let (z, t) = detector_of(&c);
        assert!((z - 0.4).abs() < 1e-6 && t == 3.0, "{z} {t}");

        let worse = [&short[..], &["--latency-ms", "80", "--jitter-ms", "40"]].concat();
        let (c, _) = run_config("real_dense_pillar", "sph-obs", &worse);
        assert!((c["latency_compensation"]["latency"].as_f64().unwrap() - 0.1545).abs() < 1e-6);
        let (z, t) = detector_of(&c);
        assert!((z - 0.709).abs() < 1e-3 && t == 3.0, "{z} {t}");
        // --compensate-ms overrides L_c, and ζ follows it.
        let fixed = [&worse[..], &["--compensate-ms", "100"]].concat();
        let (c, _) = run_config("real_dense_pillar", "sph-obs", &fixed);
        assert!((detector_of(&c).0 - 0.6).abs() < 1e-6);

        // A value of the user's own wins, key by key.
        let dir = std::env::temp_dir().join(format!("sph-toio-rule-scn-{}", std::process::id()));
        let file =
            pillar_with(&dir, "pillar_zeta.toml", "[controllers.sph-obs]\ndetector = { zeta = 0.35 }\n");
        let (c, _) = run_config(file.to_str().unwrap(), "sph-obs", &worse);
        let (z, t) = detector_of(&c);
        assert!((z - 0.35).abs() < 1e-6 && t == 3.0, "{z} {t}");
        assert_eq!(c["detector_tolerance"]["zeta_from"], "scenario");
        assert_eq!(c["detector_tolerance"]["threshold_from"], "link rule");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Worse links than Table II's: 80 ms ± 40 ms (the tolerance's case) and 50 ms ± 0 (the
    /// compensation's: ζ stays at 0.4 there). With the link rule sph-obs reaches the goal on the
    /// Dense pillar in at least three of four trials, and sooner on average than with the
    /// settings before the rule (L_c = 2L + 17, 177 and 117 ms, ζ 0.4 fixed by the scenario,
    /// here a copy of the field that sets it), whose over-compensation records false
    /// detections (20 trials, with routing, docs/extensions.md §9: 20/20 in 15.8 s and 19/20 in
    /// 15.3 s against 20/20 in 23.1 s and 18/20 in 20.7 s).
    #[test]
    fn worse_links_succeed_with_the_link_rule() {
        let dir = std::env::temp_dir().join(format!("sph-toio-rule-old-{}", std::process::id()));
        // The shipped field with the fixed ζ 0.4, I_thr 3 of before the rule, as its own values.
        let fixed = "[controllers.sph-obs]\ndetector = { zeta = 0.4, threshold = 3.0 }\n";
        let file = pillar_with(&dir, "pillar_old.toml", fixed);
        // Mean time to the goal, a failure counted at the field's 100 s limit.
        let mean_time = |row: &sph_sim::TableRow| {
            row.records.iter().map(|r| r.time_to_goal_s.unwrap_or(100.0)).sum::<f64>()
                / row.records.len() as f64
        };
        for (latency, jitter, old_ms) in [("80", "40", "177"), ("50", "0", "117")] {
            let link = ["--trials", "4", "--latency-ms", latency, "--jitter-ms", jitter];
            let (_, row) = run_config("real_dense_pillar", "sph-obs", &link);
            assert!(row.successes >= 3, "{latency} ± {jitter}: {} of 4", row.successes);
            let old = [&link[..], &["--compensate-ms", old_ms]].concat();
            let (_, before) = run_config(file.to_str().unwrap(), "sph-obs", &old);
            let (t, t_old) = (mean_time(&row), mean_time(&before));
            assert!(t < t_old, "{latency} ± {jitter}: {t} s with the rule, {t_old} s before it");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    /// `toio run` on a formation scenario sends each virtual cube to its own target and writes
    /// the formation metrics into the row: `formation_toio_8`, 20 trials, at least 18 rings
    /// formed (20 measured), every row with its occupancy.
    #[test]
    fn a_formation_scenario_runs_through_the_bridge() {
        let (c, row) = run_config("formation_toio_8", "sph-obs", &["--trials", "20"]);
        assert!(c["jobs"][0]["scenario_definition"]["formation"].is_object());
        let f = row.formation.as_ref().expect("formation columns");
        assert!(row.successes >= 18, "{} of 20", row.successes);
        assert!(f.mean_occupancy >= 0.9, "{f:?}");
        assert!(row.records.iter().all(|r| r.formation.is_some()));
    }

    #[test]
    fn run_refuses_bad_options() {
        let e = run::run(&run_args(&["--virtual", "--mat", "toio_collection_ring"])).unwrap_err();
        assert!(format!("{e:#}").contains("does not fit on the mat toio_collection_ring"), "{e:#}");
        let e = run::run(&run_args(&["--virtual", "--loss", "2"])).unwrap_err();
        assert!(format!("{e:#}").contains("loss 2 is not in 0..=1"), "{e:#}");
        let e = run::run(&run_args(&["--virtual", "--mat", "carpet"])).unwrap_err();
        assert!(format!("{e:#}").contains("unknown mat `carpet`"), "{e:#}");
    }

    #[test]
    fn encode_prints_hex() {
        let out = encode_output(r#"{"type":"motor","left":100,"right":-20}"#, false).unwrap();
        assert_eq!(out, "01 01 01 64 02 02 14");
        let out =
            encode_output(r#"{"type":"light","duration":16,"red":255,"green":0,"blue":0}"#, true).unwrap();
        assert!(
            out.contains("light (10B20103-5B3B-4571-9508-CF3EFCD7BBAE)") && out.contains("with response"),
            "{out}"
        );
    }

    #[test]
    fn encode_errors_name_the_problem() {
        let e = encode_output(r#"{"type":"motor","left":300,"right":0}"#, false).unwrap_err().to_string();
        assert!(e.contains("left = 300 is out of range"), "{e}");
        let e =
            encode_output(r#"{"type":"motor","left":1,"right":0,"speed":3}"#, false).unwrap_err().to_string();
        assert!(e.contains("unknown field `speed`"), "{e}");
        let e = encode_output(r#"{"type":"warp","factor":9}"#, false).unwrap_err().to_string();
        assert!(e.contains("unknown variant `warp`"), "{e}");
    }

    #[test]
    fn decode_prints_json() {
        let out = decode_output("id", "01 C5 02 7F 01 32 01 BC 02 82 01 32 01", true).unwrap();
        assert_eq!(
            out,
            r#"{"type":"position_id","center_x":709,"center_y":383,"center_angle":306,"sensor_x":700,"sensor_y":386,"sensor_angle":306}"#
        );
        let out =
            decode_output("10B20102-5B3B-4571-9508-CF3EFCD7BBAE", "01 01 01 64 02 02 14", true).unwrap();
        assert_eq!(out, r#"{"type":"motor","left":100,"right":-20}"#);
    }

    #[test]
    fn decode_errors_name_the_problem() {
        let e = decode_output("wheel", "01", true).unwrap_err().to_string();
        assert!(e.contains("unknown characteristic `wheel`"), "{e}");
        let e = decode_output("id", "01 zz", true).unwrap_err().to_string();
        assert!(e.contains("`z` at position 3 is not a hex digit"), "{e}");
        let e = decode_output("id", "01 C5", true).unwrap_err().to_string();
        assert!(e.contains("Position ID needs 13 bytes, got 2"), "{e}");
    }
}
