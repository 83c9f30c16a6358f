//! Helpers shared by the test crates (`mod common;` in each). A crate that
//! uses only some of them would otherwise warn that the rest is dead code.
#![allow(dead_code)]

use gearscope::config::Case;

/// A mesh of constant stiffness `k` (no friction groups).
pub fn constant_mesh(k: f64) -> gearscope::dynamics::FnExcitation<impl Fn(f64) -> [f64; 5]> {
    gearscope::dynamics::FnExcitation {
        f: move |_th: f64| [k, 0.0, 0.0, 0.0, 0.0],
        mean: k,
        max: k,
    }
}

/// The validated case of preset `name`.
pub fn preset(name: &str) -> Case {
    Case::from_preset(name).expect("preset parses")
}

/// Preset `name` with its TOML text changed by `edit` first.
pub fn with(name: &str, edit: impl Fn(&mut String)) -> Case {
    let mut t = gearscope::presets::get(name).expect("preset").to_string();
    edit(&mut t);
    Case::from_toml(&t).expect("edited preset parses")
}

/// The largest |a − b| over the pairs of `a` and `b`.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The committed results of the Python FE (`tests/data/fe_reference.json`,
/// written by `scripts/fe/fe_check.py`).
pub fn fe_reference() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/fe_reference.json"
    ))
    .expect("tests/data/fe_reference.json");
    serde_json::from_str(&text).expect("valid JSON")
}

/// A JSON array of numbers.
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}
