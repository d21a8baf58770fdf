//! `sph-swarm toio …`: talk to toio Core Cubes, or translate their protocol by hand.
//!
//! - `toio scan [--timeout S] [--count N] [--name TEXT] [--json]`: list nearby cubes (needs a
//!   Bluetooth adapter; without one it fails with a message saying so).
//! - `toio encode JSON [-v]`: print the bytes of a command, e.g.
//!   `toio encode '{"type":"motor","left":100,"right":-20}'` → `01 01 01 64 02 02 14`.
//! - `toio decode CHARACTERISTIC HEX… [--compact]`: print a notification (or a written
//!   command) as JSON, e.g. `toio decode id 03 --compact` → `{"type":"position_id_missed"}`.
//!
//! The JSON forms are documented in `crates/sph-toio/README.md`. Needs `sph-toio` with the
//! `json` and `ble` features.

use core::time::Duration;
use std::io::Read as _;

use anyhow::{Context as _, Result, bail};
use clap::{Args, Subcommand};
use sph_toio::ble::{ScanOptions, blocking};
use sph_toio::json;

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
            Ok(())
        }
    }
}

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
