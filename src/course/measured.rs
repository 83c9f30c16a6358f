//! A lesson on a measured signal (`[lesson.measured]`): a record (the
//! built-in synthetic one of [`crate::measured::synthetic`], or a teacher's
//! file), its healthy baseline, analysed as `gearscope analyze` does; the
//! figures a page can quote as `{measured.NAME}`.

use serde::Deserialize;

use super::{CourseError, Figure, Figures, put};
use crate::measured::Measured;

/// The built-in records' names.
pub const SYNTHETIC: &str = "synthetic";
pub const SYNTHETIC_HEALTHY: &str = "synthetic-healthy";

/// `[lesson.measured]`: the record and `analyze`'s options for it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredLesson {
    /// `synthetic` (faulty), `synthetic-healthy`, or a file (a path from the working folder, as `cases`).
    pub file: String,
    /// The healthy baseline, the same kinds.
    #[serde(default)]
    pub baseline: Option<String>,
    /// Nominal speed of the shaft of `teeth` (rpm), as `analyze --rpm`.
    pub rpm: f64,
    /// Teeth of the gear of interest, as `analyze --teeth`.
    pub teeth: u32,
    /// The channel, as `analyze --column`.
    #[serde(default)]
    pub column: Option<String>,
    /// A preset or run file simulated beside the record, as `analyze --simulate`.
    #[serde(default)]
    pub simulate: Option<String>,
    /// Length of the built-in synthetic records (s; default 2).
    #[serde(default)]
    pub seconds: Option<f64>,
}

impl MeasuredLesson {
    /// Check the description (before any work).
    pub fn check(&self, lesson: usize) -> Result<(), CourseError> {
        let bad = |key: &str, value: String, allowed: &str| {
            CourseError::key(lesson, &format!("measured.{key}"), value, allowed)
        };
        if !(self.rpm.is_finite() && self.rpm > 0.0 && self.rpm <= 1e6) {
            return Err(bad("rpm", format!("{}", self.rpm), "(0, 1e6] rpm"));
        }
        if !(1..=1000).contains(&self.teeth) {
            return Err(bad("teeth", format!("{}", self.teeth), "1 to 1000"));
        }
        if let Some(s) = self.seconds {
            let max = crate::measured::synthetic::MAX_SECONDS;
            if !(s.is_finite() && (0.1..=max).contains(&s)) {
                return Err(bad("seconds", format!("{s}"), &format!("[0.1, {max}] s")));
            }
        }
        Ok(())
    }

    /// The built-in record a name stands for (`Some(healthy)`), or `None` for a file.
    pub fn synthetic(name: &str) -> Option<bool> {
        match name {
            SYNTHETIC => Some(false),
            SYNTHETIC_HEALTHY => Some(true),
            _ => None,
        }
    }
}

/// The figures of a measured record's analysis (and its baseline's, as
/// `baseline_…`): the speed used, the train's lines, the indicators.
pub fn figures(m: &Measured, base: Option<&Measured>, na4_star: Option<f64>) -> Figures {
    let mut f = Figures::new();
    let d = &m.diagnosis;
    let (fm, fr) = (d.mesh_frequency_hz, d.rotation_frequency_hz);
    put(
        &mut f,
        "nominal_rpm",
        m.speed.nominal_rpm,
        "rpm",
        "the nominal speed given",
    );
    put(
        &mut f,
        "speed_rpm",
        m.speed.rpm,
        "rpm",
        "the speed the analysis used",
    );
    put(
        &mut f,
        "speed_offset",
        100.0 * (m.speed.rpm / m.speed.nominal_rpm - 1.0),
        "%",
        "the speed used against the nominal one",
    );
    super::mesh_lines(&mut f, fm, fr, "shaft");
    put(
        &mut f,
        "sideband_spacing",
        d.sidebands.measured_spacing_hz,
        "Hz",
        "spacing of the lines that stand out around the mesh harmonics",
    );
    put(
        &mut f,
        "revolutions",
        d.revolutions as f64,
        "",
        "whole revolutions analysed",
    );
    put(
        &mut f,
        "sample_rate",
        d.sample_rate_hz,
        "Hz",
        "sample rate after resampling",
    );
    put(
        &mut f,
        "na4_star",
        na4_star.unwrap_or(f64::NAN),
        "",
        "NA4* against the baseline's variance",
    );
    for (prefix, mm) in [("", Some(m)), ("baseline_", base)] {
        let Some(mm) = mm else { continue };
        let i = &mm.diagnosis.indicators;
        for d in &crate::signal::INDICATORS {
            let words = format!(
                "{}{}",
                if prefix.is_empty() { "" } else { "baseline " },
                d.label
            );
            put(&mut f, &format!("{prefix}{}", d.id), (d.get)(i), "", &words);
        }
    }
    f.insert(
        "speed_source".into(),
        Figure::word(m.speed.source, "where the speed came from"),
    );
    f
}
