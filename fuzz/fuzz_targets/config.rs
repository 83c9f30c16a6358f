//! Fuzz target for the run-file parser and validator: any bytes must give a
//! `Case` or a one-line `ConfigError`, never a panic, and an accepted case
//! must have finite derived geometry.
//!
//! Run (stable toolchain, no sanitizer): `cargo fuzz run -s none config fuzz/corpus/config`
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match gearscope::config::Case::from_toml(text) {
        Ok(case) => {
            let p = &case.pair;
            assert!(p.centre_distance_m.is_finite() && p.centre_distance_m > 0.0);
            assert!(p.contact_ratio_transverse.is_finite() && p.contact_ratio_transverse >= 1.0);
        }
        // One line, whatever the input.
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains(['\n', '\r']), "{msg:?}");
        }
    }
});
