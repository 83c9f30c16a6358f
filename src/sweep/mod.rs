//! Parameter sweeps: a base run file plus axes, every point run in parallel,
//! one table row per point. Points are numbered in a fixed order (the last axis
//! varies fastest), so `--shard I/N` picks the same points on every machine.
//!
//! ```toml
//! base = "seed"                 # a preset name or a run file (relative to this file)
//! [[axis]]
//! key = "operating.speed_rpm"   # dotted key of the run file; fault[0].… for faults
//! values = [2000.0, 3785.0, 5785.0]
//! [[axis]]
//! keys = ["fault[0].remaining_height_at_start", "fault[0].remaining_height_at_end"]
//! range = { start = 0.0, stop = 1.0, count = 5 }
//! ```

//!
//! This file is the sweep file, its points and running one; `table.rs` is the
//! table of rows they fill.

mod table;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::{Case, ConfigError, RawConfig};

pub use table::{
    OTHER_SHAFT, Row, Table, TableMeta, axis_words, figure_header, figure_words, read_jsonl,
    read_jsonl_lines, read_jsonl_with, write_csv, write_csv_marked, write_jsonl, write_jsonl_with,
};

/// A sweep description.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Preset name or path of the base run file.
    pub base: String,
    #[serde(rename = "axis")]
    pub axes: Vec<AxisSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// One dotted key, or
    pub key: Option<String>,
    /// several keys set to the same value (e.g. both ends of a break line).
    pub keys: Option<Vec<String>>,
    pub values: Option<Vec<f64>>,
    pub range: Option<RangeSpec>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

/// A validated axis.
#[derive(Debug, Clone, Serialize)]
pub struct Axis {
    /// The keys joined by `+` (the column name).
    pub key: String,
    pub keys: Vec<String>,
    pub values: Vec<f64>,
}

/// A validated sweep: the base file as a TOML value and the axes.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub base: toml::Value,
    pub axes: Vec<Axis>,
}

/// One point of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    pub index: usize,
    /// Axis values, in axis order.
    pub values: Vec<f64>,
}

fn bad(key: &str, v: impl std::fmt::Display, allowed: &str) -> ConfigError {
    ConfigError::range(key, v, allowed)
}

impl Sweep {
    /// Parse a sweep file; `dir` resolves a relative base path.
    pub fn from_toml(text: &str, dir: &Path) -> Result<Sweep, ConfigError> {
        let f: SweepFile = toml::from_str(text)
            .map_err(|e| ConfigError::Parse(crate::config::toml_message(&e)))?;
        Sweep::from_file(&f, dir)
    }

    /// Check a parsed sweep description (as [`Sweep::from_toml`]).
    pub fn from_file(f: &SweepFile, dir: &Path) -> Result<Sweep, ConfigError> {
        let base_text = match crate::presets::get(&f.base) {
            Some(t) => t.to_string(),
            None => crate::io::read_text_bounded(
                &dir.join(&f.base),
                crate::io::MAX_TEXT_INPUT_BYTES,
                "the largest run file read",
            )
            .map_err(|e| {
                bad(
                    "base",
                    format!("\"{}\"", f.base),
                    &format!("must be a preset name or a readable run file ({e})"),
                )
            })?,
        };
        let base: toml::Value = toml::from_str(&base_text)
            .map_err(|e| ConfigError::Parse(crate::config::toml_message(&e)))?;
        if f.axes.is_empty() {
            return Err(bad("axis", "none", "give at least one [[axis]]"));
        }
        let mut axes: Vec<Axis> = Vec::new();
        for (i, a) in f.axes.iter().enumerate() {
            let key = format!("axis[{i}]");
            let keys = match (&a.key, &a.keys) {
                (Some(k), None) => vec![k.clone()],
                (None, Some(k)) if !k.is_empty() => k.clone(),
                _ => {
                    return Err(bad(
                        &key,
                        "keys",
                        "give either `key = \"…\"` or a non-empty `keys = [\"…\"]`",
                    ));
                }
            };
            let values = match (&a.values, a.range) {
                (Some(v), None) if !v.is_empty() && v.iter().all(|x| x.is_finite()) => v.clone(),
                (None, Some(r))
                    if r.count >= 1
                        && r.count <= 100_000
                        && r.start.is_finite()
                        && r.stop.is_finite() =>
                {
                    (0..r.count)
                        .map(|k| {
                            if r.count == 1 {
                                r.start
                            } else {
                                r.start + (r.stop - r.start) * k as f64 / (r.count - 1) as f64
                            }
                        })
                        .collect()
                }
                _ => {
                    return Err(bad(
                        &key,
                        keys.join("+"),
                        "give either `values` (a non-empty list of finite numbers) or `range = {start, stop, count}` with 1 ≤ count ≤ 100000",
                    ));
                }
            };
            // A key on two axes (or twice on one): the later value would
            // silently replace the earlier at every point.
            for (n, k) in keys.iter().enumerate() {
                let earlier = axes
                    .iter()
                    .position(|b| b.keys.contains(k))
                    .map(|j| format!("axis[{j}]"))
                    .or_else(|| keys[..n].contains(k).then(|| key.clone()));
                if let Some(other) = earlier {
                    return Err(bad(
                        &format!("{key}.key"),
                        k,
                        &format!("already set by {other}; a key may be on one axis only"),
                    ));
                }
            }
            // The key must exist in the base file (or be a known optional key that
            // deserializes): check by applying the first value.
            let mut probe = base.clone();
            for k in &keys {
                set_key(&mut probe, k, values[0]).map_err(|m| bad(&format!("{key}.key"), k, &m))?;
            }
            axes.push(Axis {
                key: keys.join("+"),
                keys,
                values,
            });
        }
        let s = Sweep { base, axes };
        if s.len() > 1_000_000 {
            // The product in floating point: four axes of 65 536 values are
            // 2⁶⁴ points, which no usize holds (it wrapped to 0 points).
            let points: f64 = s.axes.iter().map(|a| a.values.len() as f64).product();
            return Err(bad(
                "axis",
                format!("{points:.3e} points"),
                "a sweep may have at most 1 000 000 points",
            ));
        }
        Ok(s)
    }

    /// Number of points (`usize::MAX` where the product overflows).
    pub fn len(&self) -> usize {
        self.axes
            .iter()
            .try_fold(1usize, |p, a| p.checked_mul(a.values.len()))
            .unwrap_or(usize::MAX)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `index` (last axis fastest).
    pub fn point(&self, index: usize) -> Point {
        let mut rest = index;
        let mut values = vec![0.0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            values[i] = a.values[rest % a.values.len()];
            rest /= a.values.len();
        }
        Point { index, values }
    }

    /// Distinct geometries and distinct (geometry, torque) pairs among
    /// `points`: an axis on the speed or the dynamics changes neither, one on
    /// the torque changes the second only (what `analysis::Cache` can share).
    pub fn distinct(&self, points: &[Point]) -> (usize, usize) {
        let geometric = |k: &str| !(k.starts_with("operating.") || k.starts_with("dynamics."));
        let torque = |k: &str| k.starts_with("operating.torque");
        let count = |keep: &dyn Fn(&Axis) -> bool| {
            let mut seen: Vec<Vec<u64>> = points
                .iter()
                .map(|p| {
                    self.axes
                        .iter()
                        .zip(&p.values)
                        .filter(|(a, _)| keep(a))
                        .map(|(_, v)| v.to_bits())
                        .collect()
                })
                .collect();
            seen.sort();
            seen.dedup();
            seen.len()
        };
        let g = count(&|a: &Axis| a.keys.iter().any(|k| geometric(k)));
        let c = count(&|a: &Axis| a.keys.iter().any(|k| geometric(k) || torque(k)));
        (g, c)
    }

    /// Points of shard `i` of `n` (1-based `i`): every n-th point, deterministic.
    pub fn shard(&self, i: usize, n: usize) -> Vec<Point> {
        (0..self.len())
            .filter(|k| k % n == i - 1)
            .map(|k| self.point(k))
            .collect()
    }

    /// The validated case of a point.
    pub fn case(&self, p: &Point) -> Result<Case, ConfigError> {
        let mut v = self.base.clone();
        for (a, x) in self.axes.iter().zip(&p.values) {
            for k in &a.keys {
                set_key(&mut v, k, *x).map_err(|m| bad(k, x, &m))?;
            }
        }
        let raw: RawConfig = v
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse(crate::config::toml_message(&e)))?;
        Case::from_raw(raw)
    }
}

/// Set a dotted key (`a.b`, `fault[0].c`) of a TOML table to a number. Integer
/// fields (teeth, tooth index, counts) get the rounded value.
fn set_key(v: &mut toml::Value, key: &str, x: f64) -> Result<(), String> {
    let mut cur = v;
    let parts: Vec<&str> = key.split('.').collect();
    for (n, part) in parts.iter().enumerate() {
        let (name, index) = match part.find('[') {
            Some(b) if part.ends_with(']') => {
                let i: usize = part[b + 1..part.len() - 1]
                    .parse()
                    .map_err(|_| format!("bad index in `{part}`"))?;
                (&part[..b], Some(i))
            }
            _ => (*part, None),
        };
        let table = cur
            .as_table_mut()
            .ok_or_else(|| format!("`{part}` is not inside a table"))?;
        let last = n == parts.len() - 1;
        if last && index.is_none() {
            let is_int = match table.get(name) {
                Some(toml::Value::Integer(_)) => true,
                Some(toml::Value::Float(_)) => false,
                Some(other) => {
                    return Err(format!(
                        "`{name}` is {} in the base run file; an axis sets numbers only",
                        match other {
                            toml::Value::String(_) => "a string",
                            toml::Value::Boolean(_) => "a boolean",
                            toml::Value::Datetime(_) => "a date",
                            toml::Value::Array(_) => "a list",
                            _ => "a table",
                        }
                    ));
                }
                None if is_optional_float(name) => false,
                None => return Err(format!("no key `{name}` in the base run file")),
            };
            table.insert(
                name.to_string(),
                if is_int {
                    toml::Value::Integer(x.round() as i64)
                } else {
                    toml::Value::Float(x)
                },
            );
            return Ok(());
        }
        let next = table
            .get_mut(name)
            .ok_or_else(|| format!("no key `{name}` in the base run file"))?;
        cur = match index {
            Some(i) => next
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .ok_or_else(|| format!("`{name}[{i}]` does not exist in the base run file"))?,
            None => next,
        };
    }
    Err("empty key".into())
}

/// Optional float keys a sweep may set even when the base file leaves them out.
fn is_optional_float(name: &str) -> bool {
    matches!(
        name,
        "centre_distance_mm"
            | "cutter_tip_radius_coefficient"
            | "pinion_inertia_kg_mm2"
            | "gear_inertia_kg_mm2"
            | "remaining_height_at_start"
            | "remaining_height_at_end"
            | "break_start_axial"
            | "break_end_axial"
            | "crack_depth_mm"
            | "crack_angle_deg"
            | "crack_width_fraction"
    )
}

/// Run one point: the faulty condition if the case has faults, else the
/// healthy one, through the same pipeline as `run` ([`crate::analysis::prepare`]),
/// with the geometry and contact pieces shared through `cache`.
pub fn run_point(s: &Sweep, p: &Point, cache: &crate::analysis::Cache) -> Row {
    run_point_timed(s, p, cache).0
}

/// As [`run_point`], with the seconds the point spent in each stage.
pub fn run_point_timed(
    s: &Sweep,
    p: &Point,
    cache: &crate::analysis::Cache,
) -> (Row, Vec<(&'static str, f64)>) {
    match s.case(p) {
        Ok(case) => run_case_timed(p, &case, cache),
        Err(e) => (Row::failed(p, e.to_string()), Vec::new()),
    }
}

/// As [`run_point_timed`], for the point's case already built ([`Sweep::case`]).
pub fn run_case_timed(
    p: &Point,
    case: &crate::config::Case,
    cache: &crate::analysis::Cache,
) -> (Row, Vec<(&'static str, f64)>) {
    let opts = crate::analysis::RunOptions {
        cache: Some(cache),
        recording: false,
    };
    let mut prep = crate::analysis::prepare(case, &opts, &|_| {});
    let st = prep.geometry.stiffness.clone();
    let faulty = st.faulty.is_some();
    let c = match prep.condition(case, faulty, crate::analysis::Detail::Figures, &|_| {}) {
        Ok(c) => c,
        Err(e) => return (Row::failed(p, e.to_string()), prep.stage_seconds),
    };
    let k = st.faulty.as_ref().unwrap_or(&st.healthy).mean();
    let lte = prep.contact.as_ref().map(|c| {
        let l = &c.loaded;
        l.faulty.as_ref().unwrap_or(&l.healthy)
    });
    let row = Row {
        index: p.index,
        values: p.values.clone(),
        error: String::new(),
        mean_stiffness_n_per_m: k,
        max_dte_m: c.peaks.max_dte_m,
        max_velocity_m_s: c.peaks.max_velocity_m_s,
        max_acceleration_m_s2: c.peaks.max_acceleration_m_s2,
        indicators: c.indicators,
        sideband_spacing_hz: c.sidebands.measured_spacing_hz,
        settle_change: c.response.settle_change,
        separated_fraction: c.response.separated_fraction(),
        max_static_lte_m: lte.map_or(f64::NAN, |s| s.max_lte()),
        extended_contact_m: lte.map_or(f64::NAN, |s| s.extended_m[0].max(s.extended_m[1])),
        limits_exceeded: c.validity.len() as f64,
        shaft: c.shafts.first().map_or("", |a| a.shaft.name()).to_string(),
        other_shaft: c
            .shafts
            .get(1)
            .map_or_else(crate::signal::Indicators::nan, |a| a.indicators),
    };
    (row, prep.stage_seconds)
}

/// Seconds by stage summed over points, in the order the stages first ran.
#[derive(Debug, Default, Clone)]
pub struct StageTimes(pub Vec<(&'static str, f64)>);

impl StageTimes {
    pub fn add(&mut self, times: &[(&'static str, f64)]) {
        for &(name, t) in times {
            match self.0.iter_mut().find(|(n, _)| *n == name) {
                Some(e) => e.1 += t,
                None => self.0.push((name, t)),
            }
        }
    }

    /// `stage 12.3 s (45 %), …` over the total.
    pub fn summary(&self) -> String {
        let total: f64 = self.0.iter().map(|e| e.1).sum::<f64>().max(1e-300);
        self.0
            .iter()
            .map(|(n, t)| format!("{n} {t:.1} s ({:.0} %)", 100.0 * t / total))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl Sweep {
    /// The sweep's identity: FNV-1a (64 bit) of its base run file and its
    /// axes (keys and values), in hex. Shards of one sweep share it; two
    /// sweeps that share an axis but differ anywhere else do not.
    pub fn identity(&self) -> String {
        let text = format!(
            "{}\n{}",
            toml::to_string(&self.base).unwrap_or_default(),
            serde_json::to_string(&self.axes).unwrap_or_default()
        );
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four axes of 65 536 values are 2⁶⁴ points: refused in one line
    /// (the product wrapped to 0 points, and the sweep exited 0 having run none).
    #[test]
    fn a_sweep_of_two_to_the_64_points_is_refused() {
        let mut text = String::from("base = \"seed\"\n");
        for key in [
            "operating.speed_rpm",
            "operating.torque_nm",
            "dynamics.mesh_damping_ratio",
            "material.youngs_modulus_gpa",
        ] {
            text += &format!(
                "[[axis]]\nkey = \"{key}\"\nrange = {{ start = 1.0, stop = 2.0, count = 65536 }}\n"
            );
        }
        let e = Sweep::from_toml(&text, Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1.845e19 points") && e.contains("at most 1 000 000"),
            "{e}"
        );
    }

    #[test]
    fn csv_headers_are_words_with_the_units_of_their_values() {
        assert_eq!(figure_header("max_dte_m"), "max DTE [m]");
        assert_eq!(figure_header("max_velocity_m_s"), "max velocity [m/s]");
        assert_eq!(
            figure_header("mean_stiffness_n_per_m"),
            "mean mesh stiffness [N/m]"
        );
        assert_eq!(
            figure_header("max_acceleration_m_s2"),
            "max acceleration [m/s²]"
        );
        assert_eq!(figure_header("extended_contact_m"), "extended contact [m]");
        assert_eq!(figure_header("fm4"), "FM4");
        assert_eq!(figure_words("max_dte_m"), ("max DTE [µm]".to_string(), 1e6));
        assert_eq!(figure_words("fm4").0, "FM4");
        assert_eq!(axis_words("operating.speed_rpm"), "pinion speed [rpm]");
        assert_eq!(
            axis_words("fault[0].remaining_height_at_start+fault[0].remaining_height_at_end"),
            "remaining height at the break (fraction of the tooth, 0 = broken at the root)"
        );
        assert_eq!(axis_words("model.slice_count"), "slice count");
        assert_eq!(axis_words("dynamics.backlash_um"), "backlash [µm]");
        let mut out = Vec::new();
        write_csv(&mut out, &["operating.speed_rpm".to_string()], &[]).unwrap();
        let head = String::from_utf8(out).unwrap();
        assert!(
            head.starts_with("point,pinion speed [rpm],mean mesh stiffness [N/m],max DTE [m],"),
            "{head}"
        );
    }

    #[test]
    fn tables_written_before_the_settling_columns_still_merge() {
        let mut row = Row::failed(
            &Point {
                index: 3,
                values: vec![0.5],
            },
            String::new(),
        );
        row.settle_change = 1e-9;
        let mut buf = Vec::new();
        write_jsonl(&mut buf, &["axis".to_string()], &[row]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let (_, now) = read_jsonl(&text).unwrap();
        assert_eq!(now[0].settle_change, 1e-9);
        // The same table without the two new columns, as an older shard has it.
        let old: String = text
            .lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                if let Some(o) = v.as_object_mut() {
                    o.remove("settle_change");
                    o.remove("separated_fraction");
                }
                format!("{v}\n")
            })
            .collect();
        let (_, rows) = read_jsonl(&old).unwrap();
        assert_eq!(rows[0].index, 3);
        assert!(rows[0].settle_change.is_nan() && rows[0].separated_fraction.is_nan());
    }
}
