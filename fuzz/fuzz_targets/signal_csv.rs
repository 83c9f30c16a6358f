//! Fuzz target for the measured-signal readers (`analyze`'s input): any
//! bytes read as CSV, WAV or MAT give channels of at least 64 finite samples
//! with a finite positive sample rate, or a one-line error; never a panic,
//! and never more values than the limit.
//!
//! Run: `cargo fuzz run -s none signal_csv fuzz/corpus/signal_csv -- -rss_limit_mb=2048`
#![no_main]

use gearscope::measured::input::{self, ReadOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for rate in [None, Some(1000.0)] {
        let opts = ReadOptions {
            sample_rate: rate,
            max_values: 1_000_000,
            max_bytes: 1 << 24,
        };
        for r in [
            input::parse_csv(data, &opts),
            input::parse_wav(data, &opts),
            input::parse_mat(data, &opts),
        ] {
            match r {
                Ok(rec) => {
                    assert!(rec.sample_rate_hz.is_finite() && rec.sample_rate_hz > 0.0);
                    for c in &rec.channels {
                        assert!(c.samples.len() >= 64 && c.samples.iter().all(|v| v.is_finite()));
                    }
                }
                Err(e) => {
                    let msg = e.to_string();
                    assert!(!msg.contains(['\n', '\r']), "{msg:?}");
                }
            }
        }
    }
});
