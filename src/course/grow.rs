//! A lesson's growing fault (`[lesson.grow]`): one faulty case run at a
//! series of sizes (a one-axis sweep of [`crate::sweep`]), each condition
//! indicator of the faulty pair over its healthy value at every size, and
//! which indicator sees the fault first.
//!
//! "Sees" is the lesson's rule, stated on its page: an indicator sees the
//! fault at the smallest size where its faulty value is at least `rise`
//! times its healthy one (default 1.2, a 20 % rise). Relative rules of this
//! kind are how indicators are compared on one record (Decker, "Crack
//! detection of aerospace quality gears", NASA TM-2002-211492, compares the
//! indicators' growth over the healthy run as the crack grows); a plant sets
//! its own alarm levels from a fleet's statistics.

use std::path::Path;

use rayon::prelude::*;
use serde::Deserialize;

use super::{CourseError, Figure, Figures, Series, svg_chart};
use crate::signal::{INDICATORS, IndicatorDef, Indicators};
use crate::sweep::{AxisSpec, Sweep, SweepFile};

/// Sizes a lesson's growth may run.
pub const MAX_SIZES: usize = 12;

/// The indicators a lesson compares unless it names its own: the classic
/// statistical ones and those of the TSA (Samuel & Pines, JSV 282 (2005)
/// review them as the standard set).
pub const DEFAULT_INDICATORS: [&str; 6] = [
    "rms",
    "crest_factor",
    "kurtosis",
    "fm4",
    "na4",
    "energy_ratio",
];

fn default_indicators() -> Vec<String> {
    DEFAULT_INDICATORS.iter().map(|s| s.to_string()).collect()
}

fn default_rise() -> f64 {
    1.2
}

/// `[lesson.grow]`: the case, the keys that size its fault and the sizes.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grow {
    /// A preset name or a run file with the fault (a path from the working folder, as `cases`).
    pub base: String,
    /// Dotted keys set to each size, as in a sweep file (`fault[0].crack_depth_mm`).
    pub keys: Vec<String>,
    /// The sizes, in the keys' unit, increasing.
    pub values: Vec<f64>,
    /// What the sizes are, in words (`crack depth`).
    pub label: String,
    /// Indicator ids (`signal::INDICATORS`), 1 to 6.
    #[serde(default = "default_indicators")]
    pub indicators: Vec<String>,
    /// The rise over the healthy value at which an indicator sees the fault.
    #[serde(default = "default_rise")]
    pub rise: f64,
}

impl Grow {
    /// Check the description (before any work); `lesson` numbers the message.
    pub fn check(&self, lesson: usize) -> Result<(), CourseError> {
        let bad =
            |key: &str, value: String, allowed: &str| CourseError::key(lesson, key, value, allowed);
        if self.values.len() < 2
            || self.values.len() > MAX_SIZES
            || self.values.iter().any(|v| !v.is_finite())
            || self.values.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(bad(
                "values",
                format!("{:?}", self.values),
                &format!("2 to {MAX_SIZES} finite sizes, increasing"),
            ));
        }
        if self.keys.is_empty() {
            return Err(bad("keys", "[]".into(), "one or more dotted keys"));
        }
        if self.indicators.is_empty() || self.indicators.len() > 6 {
            return Err(bad(
                "indicators",
                format!("{} names", self.indicators.len()),
                "1 to 6 indicator ids",
            ));
        }
        for id in &self.indicators {
            if !INDICATORS.iter().any(|d| d.id == id) {
                let known: Vec<&str> = INDICATORS.iter().map(|d| d.id).collect();
                return Err(bad("indicators", format!("\"{id}\""), &known.join(", ")));
            }
        }
        if !(self.rise > 1.0 && self.rise <= 100.0) {
            return Err(bad("rise", format!("{}", self.rise), "(1, 100]"));
        }
        Ok(())
    }

    /// The sweep this growth is: one axis over the keys.
    pub fn sweep(&self, dir: &Path) -> Result<Sweep, CourseError> {
        let f = SweepFile {
            base: self.base.clone(),
            axes: vec![AxisSpec {
                key: None,
                keys: Some(self.keys.clone()),
                values: Some(self.values.clone()),
                range: None,
            }],
        };
        Sweep::from_file(&f, dir).map_err(|e| CourseError::Parse(format!("grow: {e}")))
    }

    /// The same sweep as a sweep file a student can run (`gearscope sweep FILE`).
    pub fn sweep_toml(&self) -> String {
        let q = |s: &str| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""));
        let keys: Vec<String> = self.keys.iter().map(|k| q(k)).collect();
        let values: Vec<String> = self.values.iter().map(|v| format!("{v:?}")).collect();
        format!(
            "# The sizes of the lesson's growing fault: `gearscope sweep THIS_FILE --out-dir results/`\nbase = {}\n\n[[axis]]\nkeys = [{}]\nvalues = [{}]\n",
            q(&self.base),
            keys.join(", "),
            values.join(", ")
        )
    }
}

/// The growth run: the healthy pair's indicators and the faulty pair's at every size.
#[derive(Debug, Clone)]
pub struct GrowRun {
    pub label: String,
    /// The unit of the sizes, from the first key's name (`_mm` → mm).
    pub unit: &'static str,
    pub values: Vec<f64>,
    pub healthy: Indicators,
    /// The faulty pair's indicators at each size (NaN where the point failed).
    pub faulty: Vec<Indicators>,
    /// Why a size failed ("" where it ran).
    pub errors: Vec<String>,
    pub indicators: Vec<&'static IndicatorDef>,
    pub rise: f64,
}

/// The display unit a dotted key names by its suffix (the config's rule:
/// the unit is in the field name).
pub fn unit_of_key(key: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 8] = [
        ("_mm", "mm"),
        ("_um", "µm"),
        ("_deg", "°"),
        ("_rpm", "rpm"),
        ("_nm", "N·m"),
        ("_hz", "Hz"),
        ("_percent", "%"),
        ("_s", "s"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map_or("", |(_, u)| u)
}

/// Run the growth: every size's faulty condition (in parallel, sharing the
/// geometry cache) and the healthy condition once (it does not depend on
/// the fault's size).
pub fn run(
    g: &Grow,
    dir: &Path,
    cache: &crate::analysis::Cache,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<GrowRun, CourseError> {
    let sweep = g.sweep(dir)?;
    let points: Vec<_> = (0..sweep.len()).map(|i| sweep.point(i)).collect();
    let first = sweep
        .case(&points[0])
        .map_err(|e| CourseError::Parse(format!("grow: {e}")))?;
    progress("the healthy pair");
    let opts = crate::analysis::RunOptions {
        cache: Some(cache),
        recording: false,
    };
    let mut prep = crate::analysis::prepare(&first, &opts, &|_| {});
    let healthy = prep
        .condition(&first, false, crate::analysis::Detail::Figures, &|_| {})
        .map_err(|e| CourseError::Parse(format!("grow: the healthy pair: {e}")))?
        .indicators;
    progress(&format!("{} sizes of the fault", points.len()));
    let rows: Vec<crate::sweep::Row> = points
        .par_iter()
        .map(|p| crate::sweep::run_point(&sweep, p, cache))
        .collect();
    let indicators = g
        .indicators
        .iter()
        .filter_map(|id| INDICATORS.iter().find(|d| d.id == id))
        .collect();
    Ok(GrowRun {
        label: g.label.clone(),
        unit: g.keys.first().map_or("", |k| unit_of_key(k)),
        values: g.values.clone(),
        healthy,
        faulty: rows.iter().map(|r| r.indicators).collect(),
        errors: rows.iter().map(|r| r.error.clone()).collect(),
        indicators,
        rise: g.rise,
    })
}

impl GrowRun {
    /// Indicator `d` of the faulty pair over its healthy value, at each size.
    pub fn ratios(&self, d: &IndicatorDef) -> Vec<f64> {
        let h = (d.get)(&self.healthy);
        self.faulty.iter().map(|f| (d.get)(f) / h).collect()
    }

    /// The smallest size at which `d` reaches the rise, if any.
    pub fn sees_at(&self, d: &IndicatorDef) -> Option<f64> {
        self.values
            .iter()
            .zip(self.ratios(d))
            .find(|(_, r)| *r >= self.rise)
            .map(|(v, _)| *v)
    }

    /// The indicator that sees the fault first (at the smallest size; of
    /// those that see it there, the one risen most), and the size.
    pub fn first(&self) -> Option<(&'static IndicatorDef, f64)> {
        let i = self
            .values
            .iter()
            .position(|v| self.indicators.iter().any(|d| self.sees_at(d) == Some(*v)))?;
        let best = self
            .indicators
            .iter()
            .filter(|d| self.sees_at(d) == Some(self.values[i]))
            .max_by(|a, b| self.ratios(a)[i].total_cmp(&self.ratios(b)[i]))?;
        Some((best, self.values[i]))
    }

    /// The figures a lesson can quote as `{grow.NAME}`: `verdict` (a
    /// sentence: which sees it first and where, or that none does), `first_indicator`,
    /// `first_size`, `smallest_size`, `largest_size`, `rise` (%), and per
    /// indicator ID `sees_ID` (the size, or "not within the sizes"),
    /// `ratio_ID` (faulty over healthy at the largest size), `healthy_ID`
    /// and `faulty_ID` (at the largest size).
    pub fn figures(&self) -> Figures {
        let mut f = Figures::new();
        let u = self.unit;
        let short = super::digits;
        let range = format!(
            "not within {}–{} {u}",
            short(self.values[0]),
            short(self.values[self.values.len() - 1])
        );
        let mut put = |k: String, fig: Figure| {
            f.insert(k, fig);
        };
        let verdict = match self.first() {
            Some((d, v)) => format!(
                "{} sees it first, at {}",
                d.label,
                super::show(&Figure::number(v, u, ""))
            ),
            None => format!(
                "none of them rises {} within {}–{} {u}",
                super::show(&Figure::number(100.0 * (self.rise - 1.0), "%", "")),
                short(self.values[0]),
                short(self.values[self.values.len() - 1])
            ),
        };
        put(
            "verdict".into(),
            Figure::word(verdict, "which indicator sees the fault first, and where"),
        );
        match self.first() {
            Some((d, v)) => {
                put(
                    "first_indicator".into(),
                    Figure::word(d.label, "the indicator that sees the fault first"),
                );
                put(
                    "first_size".into(),
                    Figure::number(v, u, format!("the {} at which it does", self.label)),
                );
            }
            None => {
                put(
                    "first_indicator".into(),
                    Figure::word("none of them", "the indicator that sees the fault first"),
                );
                put(
                    "first_size".into(),
                    Figure::word(
                        range.clone(),
                        format!("the {} at which it does", self.label),
                    ),
                );
            }
        }
        let last = self.values.len() - 1;
        put(
            "smallest_size".into(),
            Figure::number(self.values[0], u, format!("smallest {}", self.label)),
        );
        put(
            "largest_size".into(),
            Figure::number(self.values[last], u, format!("largest {}", self.label)),
        );
        put(
            "rise".into(),
            Figure::number(
                100.0 * (self.rise - 1.0),
                "%",
                "the rise over the healthy value that counts as seeing the fault",
            ),
        );
        for d in &self.indicators {
            let seen = match self.sees_at(d) {
                Some(v) => {
                    Figure::number(v, u, format!("{} at which {} sees it", self.label, d.label))
                }
                None => Figure::word(
                    range.clone(),
                    format!("{} at which {} sees it", self.label, d.label),
                ),
            };
            put(format!("sees_{}", d.id), seen);
            let r = self.ratios(d)[last];
            if r.is_finite() {
                put(
                    format!("ratio_{}", d.id),
                    Figure::number(
                        r,
                        "",
                        format!("{} faulty over healthy at the largest size", d.label),
                    ),
                );
            }
            for (k, v) in [
                ("healthy", (d.get)(&self.healthy)),
                ("faulty", (d.get)(&self.faulty[last])),
            ] {
                if v.is_finite() {
                    put(
                        format!("{k}_{}", d.id),
                        Figure::number(v, d.unit, format!("{} {k}", d.label)),
                    );
                }
            }
        }
        f
    }

    /// The picture: each indicator over its healthy value against the size,
    /// with the rise that counts as seeing the fault.
    pub fn chart_svg(&self) -> String {
        const COLOURS: [&str; 6] = [
            "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#17becf",
        ];
        let mut series: Vec<Series> = self
            .indicators
            .iter()
            .zip(COLOURS)
            .map(|(d, c)| (d.label.to_string(), c, self.values.clone(), self.ratios(d)))
            .collect();
        let ends = vec![self.values[0], self.values[self.values.len() - 1]];
        series.push((
            format!("×{}", super::digits(self.rise)),
            "#888888",
            ends,
            vec![self.rise; 2],
        ));
        let x_title = if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} [{}]", self.label, self.unit)
        };
        svg_chart("Rise over healthy", &x_title, "faulty / healthy", &series)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_of(ratios: &[&[f64]]) -> GrowRun {
        let ids = ["kurtosis", "fm4"];
        let mut healthy = Indicators::default();
        let defs: Vec<&'static IndicatorDef> = ids
            .iter()
            .map(|id| INDICATORS.iter().find(|d| d.id == *id).unwrap())
            .collect();
        for d in &defs {
            (d.set)(&mut healthy, 2.0);
        }
        let faulty = (0..ratios[0].len())
            .map(|k| {
                let mut f = Indicators::default();
                for (d, r) in defs.iter().zip(ratios) {
                    (d.set)(&mut f, 2.0 * r[k]);
                }
                f
            })
            .collect();
        GrowRun {
            label: "crack depth".into(),
            unit: "mm",
            values: vec![0.5, 1.0, 1.5],
            healthy,
            faulty,
            errors: vec![String::new(); 3],
            indicators: defs,
            rise: 1.2,
        }
    }

    /// The first indicator is the one that reaches the rise at the smallest
    /// size; at a tie, the one risen most; none when none does.
    #[test]
    fn the_first_indicator_is_the_earliest_to_reach_the_rise() {
        let r = run_of(&[&[1.0, 1.1, 1.5], &[1.05, 1.25, 1.3]]);
        let (d, v) = r.first().unwrap();
        assert_eq!((d.id, v), ("fm4", 1.0));
        let tie = run_of(&[&[1.0, 1.4, 1.5], &[1.0, 1.25, 1.3]]);
        assert_eq!(tie.first().unwrap().0.id, "kurtosis");
        let none = run_of(&[&[1.0, 1.1, 1.15], &[1.0, 1.0, 1.0]]);
        assert!(none.first().is_none());
        let f = none.figures();
        assert_eq!(super::super::show(&f["first_indicator"]), "none of them");
        assert_eq!(
            super::super::show(&f["verdict"]),
            "none of them rises 20% within 0.5–1.5 mm"
        );
        assert_eq!(
            super::super::show(&r.figures()["verdict"]),
            "FM4 sees it first, at 1 mm"
        );
        assert_eq!(super::super::show(&f["sees_fm4"]), "not within 0.5–1.5 mm");
        assert_eq!(
            super::super::show(&f["first_size"]),
            "not within 0.5–1.5 mm"
        );
        assert_eq!(super::super::show(&r.figures()["sees_kurtosis"]), "1.5 mm");
    }

    #[test]
    fn units_come_from_the_key_and_bad_growths_are_named() {
        assert_eq!(unit_of_key("fault[0].crack_depth_mm"), "mm");
        assert_eq!(unit_of_key("operating.speed_rpm"), "rpm");
        assert_eq!(unit_of_key("fault[0].remaining_height_at_start"), "");
        let g = |values: Vec<f64>, ind: &[&str], rise: f64| Grow {
            base: "seed-crack".into(),
            keys: vec!["fault[0].crack_depth_mm".into()],
            values,
            label: "crack depth".into(),
            indicators: ind.iter().map(|s| s.to_string()).collect(),
            rise,
        };
        assert!(g(vec![0.5, 1.0], &["na4"], 1.2).check(5).is_ok());
        let e = g(vec![1.0, 0.5], &["na4"], 1.2)
            .check(5)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lesson 5") && e.contains("values") && e.contains("increasing"),
            "{e}"
        );
        let e = g(vec![0.5, 1.0], &["nope"], 1.2)
            .check(5)
            .unwrap_err()
            .to_string();
        assert!(e.contains("\"nope\"") && e.contains("kurtosis"), "{e}");
        let e = g(vec![0.5, 1.0], &["na4"], 1.0)
            .check(5)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rise") && e.contains("(1, 100]"), "{e}");
    }

    /// The sweep file a student gets runs the same sizes.
    #[test]
    fn the_sweep_file_holds_the_same_sizes() {
        let g = Grow {
            base: "seed-crack".into(),
            keys: vec!["fault[0].crack_depth_mm".into()],
            values: vec![0.5, 1.25],
            label: "crack depth".into(),
            indicators: default_indicators(),
            rise: 1.2,
        };
        let s = Sweep::from_toml(&g.sweep_toml(), Path::new(".")).unwrap();
        assert_eq!(s.axes[0].values, vec![0.5, 1.25]);
        assert_eq!(s.axes[0].keys, vec!["fault[0].crack_depth_mm".to_string()]);
    }
}
