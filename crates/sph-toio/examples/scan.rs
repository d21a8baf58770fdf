//! Scan for toio Core Cubes and list them.
//!
//! `cargo run -p sph-toio --features ble --example scan [SECONDS]`

use core::time::Duration;
use sph_toio::ble::{ScanOptions, blocking};

fn main() {
    let secs = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let options = ScanOptions { timeout: Duration::from_secs(secs), ..ScanOptions::default() };
    match blocking::scan(&options) {
        Ok(cubes) if cubes.is_empty() => println!("no toio cubes found in {secs} s"),
        Ok(cubes) => {
            for c in cubes {
                let rssi = c.rssi.map_or("?".to_string(), |r| r.to_string());
                println!("{:<24} {:<18} {rssi} dBm", c.name.as_deref().unwrap_or("(no name)"), c.address);
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
