//! Every toio decoder on arbitrary bytes: no panic; a notification that decodes within the
//! spec's ranges re-encodes to the same bytes (configuration responses may normalise reserved
//! bytes), and one outside them is flagged and refused by the encoder.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sph_toio::{Characteristic, CubeCommand, Notification};

fuzz_target!(|data: &[u8]| {
    let Some((&which, bytes)) = data.split_first() else { return };
    let all = Characteristic::ALL;
    let ch = all[which as usize % all.len()];
    if let Ok(n) = Notification::decode(ch, bytes) {
        match n.out_of_range() {
            Some(_) => assert!(n.encode().is_err(), "an out-of-range field encoded"),
            None => {
                let once = n.encode().expect("a decoded notification encodes");
                if ch != Characteristic::Configuration {
                    assert_eq!(once.as_slice(), bytes);
                }
            }
        }
    }
    if let Ok(c) = CubeCommand::decode(ch, bytes) {
        let _ = c.encode();
    }
});
