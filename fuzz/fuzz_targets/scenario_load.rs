//! The scenario loader on arbitrary text: a scenario or an error naming the key, never a
//! panic; a scenario that loads has a goal capacity and obstacle shapes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sph_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(s) = Scenario::from_toml_str(text, "fuzz.toml") {
        s.goal_capacity().expect("a valid scenario has a goal capacity");
        s.obstacle_shapes().expect("a valid scenario has shapes");
    }
});
