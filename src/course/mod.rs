//! A course for the browser (`gearscope publish`): lessons read from a TOML
//! file (the built-in one, `assets/course/course.toml`, or a teacher's own),
//! each a page whose every number is a figure of the program's own run of
//! the lesson's cases, its questions answered from the same figures, and a
//! picture drawn from the run's curves (SVG). No Rerun here: the command
//! (`src/cli/publish.rs`) writes the recordings and copies the web viewer.

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::analysis::RunResult;
use crate::config::Case;

pub mod chart;
pub mod grow;
mod html;
pub mod measured;

pub use chart::{Series, chart_svg, svg_chart};
pub use grow::{Grow, GrowRun};
pub use html::*;
pub use measured::MeasuredLesson;

/// The built-in course.
pub const BUILT_IN: &str = include_str!("../../assets/course/course.toml");

/// A course: a title, an introduction and its lessons, in order.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Course {
    pub title: String,
    pub intro: String,
    #[serde(rename = "lesson")]
    pub lessons: Vec<Lesson>,
}

/// One lesson: its cases (presets or run files; one gives a single-run
/// recording, two to six a comparison), its text and questions with
/// `{figure}` or `{case.figure}` placeholders, the view its recording opens
/// on, and the picture on its page.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lesson {
    pub title: String,
    #[serde(default)]
    pub cases: Vec<String>,
    /// Further cases whose figures (and curves in the picture) the lesson
    /// quotes, computed without a recording (keeps the recording one run).
    #[serde(default)]
    pub also: Vec<String>,
    pub text: String,
    /// A part of the name of the view the recording opens on (`run --show`).
    #[serde(default)]
    pub show: Option<String>,
    /// The recording's layout: `teach`, `diagnose` or `compare`.
    #[serde(default)]
    pub layout: Option<String>,
    #[serde(default)]
    pub chart: Option<Chart>,
    #[serde(default, rename = "question")]
    pub questions: Vec<Question>,
    /// A fault grown over sizes: its figures are `{grow.NAME}`, its picture `chart = "grow"`.
    #[serde(default)]
    pub grow: Option<Grow>,
    /// A measured record analysed as `gearscope analyze` does (the lesson's
    /// recording is its dashboard; `cases` stays empty): its figures are
    /// `{measured.NAME}`.
    #[serde(default)]
    pub measured: Option<MeasuredLesson>,
}

/// The picture on a lesson's page, drawn from the first case's run (and the
/// others', overlaid).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Chart {
    /// Mesh stiffness over one pinion revolution, healthy and faulty, N/µm.
    Stiffness,
    /// Dynamic transmission error over the last two pinion revolutions, µm.
    Dte,
    /// Acceleration spectrum of the faulty condition up to 3.5 f_m, dB.
    Spectrum,
    /// The indicators over their healthy values against the fault's size (`[lesson.grow]`).
    Grow,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Question {
    pub ask: String,
    pub answer: String,
}

#[derive(Debug, thiserror::Error)]
pub enum CourseError {
    #[error("lessons file: {0}")]
    Parse(String),
    #[error(
        "lessons file: lesson {lesson} has {n} cases; allowed 1 to {max} (and up to {max} `also`)"
    )]
    Cases { lesson: usize, n: usize, max: usize },
    #[error("lessons file: the course has no lesson; allowed 1 to 30")]
    Empty,
    #[error(
        "lessons file: lesson {lesson}: `{{{key}}}` names no figure; allowed: {{FIGURE}} of the first case or {{CASE.FIGURE}}, FIGURE one of {known}"
    )]
    UnknownFigure {
        lesson: usize,
        key: String,
        known: String,
    },
    #[error("lessons file: lesson {lesson}: {key} = {value}; allowed: {allowed}")]
    Key {
        lesson: usize,
        key: String,
        value: String,
        allowed: String,
    },
}

impl CourseError {
    /// A lesson's key whose value is outside what is allowed.
    pub fn key(lesson: usize, key: &str, value: impl Into<String>, allowed: &str) -> CourseError {
        CourseError::Key {
            lesson,
            key: key.to_string(),
            value: value.into(),
            allowed: allowed.to_string(),
        }
    }
}

/// Cases a lesson may hold (a comparison holds 2 to 6 runs).
pub const MAX_CASES: usize = 6;

impl Course {
    /// Parse and check a lessons file (the placeholders are checked when
    /// the figures are known, [`Page::fill`]).
    pub fn from_toml(text: &str) -> Result<Course, CourseError> {
        let c: Course = toml::from_str(text)
            .map_err(|e| CourseError::Parse(e.to_string().lines().collect::<Vec<_>>().join(" ")))?;
        if c.lessons.is_empty() || c.lessons.len() > 30 {
            return Err(CourseError::Empty);
        }
        for (i, l) in c.lessons.iter().enumerate() {
            let bad = |key: &str, value: &str, allowed: &str| {
                CourseError::key(i + 1, key, value, allowed)
            };
            if let Some(g) = &l.grow {
                g.check(i + 1)?;
            } else if l.chart == Some(Chart::Grow) {
                return Err(bad("chart", "\"grow\"", "a lesson with [lesson.grow]"));
            }
            if let Some(m) = &l.measured {
                m.check(i + 1)?;
                if !l.cases.is_empty() || !l.also.is_empty() || l.grow.is_some() {
                    return Err(bad(
                        "cases",
                        &format!("{:?}", l.cases),
                        "none in a lesson with [lesson.measured] (its recording is the record's dashboard)",
                    ));
                }
                if l.chart.is_some() {
                    return Err(bad(
                        "chart",
                        "given",
                        "none in a lesson with [lesson.measured]",
                    ));
                }
                continue;
            }
            if l.cases.is_empty() || l.cases.len() > MAX_CASES || l.also.len() > MAX_CASES {
                return Err(CourseError::Cases {
                    lesson: i + 1,
                    n: l.cases.len(),
                    max: MAX_CASES,
                });
            }
        }
        Ok(c)
    }
}

/// A figure of a run: its value in the display unit, the unit and what it is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Figure {
    pub value: f64,
    pub unit: &'static str,
    pub words: String,
    /// A figure that is a word (an indicator's name, "not within the
    /// range"): shown instead of the value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
}

impl Figure {
    /// A number in its display unit.
    pub fn number(value: f64, unit: &'static str, words: impl Into<String>) -> Figure {
        Figure {
            value,
            unit,
            words: words.into(),
            text: None,
        }
    }
    /// A word (its value NaN).
    pub fn word(text: impl Into<String>, words: impl Into<String>) -> Figure {
        Figure {
            value: f64::NAN,
            unit: "",
            words: words.into(),
            text: Some(text.into()),
        }
    }
}

/// The figures of one case (or of a lesson's sweep or measured record), by name.
pub type Figures = BTreeMap<String, Figure>;

/// The figures a lesson can quote, of one case and its run (display units:
/// Hz, mm, µm, N/µm, ms, dB; dimensionless ratios bare).
pub fn figures(case: &Case, r: &RunResult) -> Figures {
    let mut f = Figures::new();
    geometry_figures(&mut f, case, r);
    stiffness_figures(&mut f, r);
    response_figures(&mut f, r);
    loaded_figures(&mut f, r);
    f
}

/// The mesh frequency `fm`, the rotation frequency `fr` of `shaft`, the
/// first sidebands and the revolution's period (ms).
fn mesh_lines(f: &mut Figures, fm: f64, fr: f64, shaft: &str) {
    put(f, "mesh_frequency", fm, "Hz", "mesh frequency f_m");
    let words = format!("{shaft} rotation frequency f_r");
    put(f, "rotation_frequency", fr, "Hz", &words);
    put(
        f,
        "lower_sideband",
        fm - fr,
        "Hz",
        "first lower sideband f_m − f_r",
    );
    put(
        f,
        "upper_sideband",
        fm + fr,
        "Hz",
        "first upper sideband f_m + f_r",
    );
    put(
        f,
        "revolution_period",
        1e3 / fr,
        "ms",
        &format!("one {shaft} revolution"),
    );
}

/// One figure into `f`, unless it is not a number.
fn put(f: &mut Figures, k: &str, value: f64, unit: &'static str, words: &str) {
    if value.is_finite() {
        f.insert(k.to_string(), Figure::number(value, unit, words));
    }
}

/// The pair's geometry and the mesh's frequencies.
fn geometry_figures(f: &mut Figures, case: &Case, r: &RunResult) {
    let p = &case.pair;
    let (fm, fr) = (r.mesh_frequency_hz, r.rotation_frequency_hz);
    put(
        f,
        "pinion_teeth",
        f64::from(p.gears[0].teeth),
        "",
        "pinion teeth",
    );
    put(
        f,
        "gear_teeth",
        f64::from(p.gears[1].teeth),
        "",
        "gear teeth",
    );
    mesh_lines(f, fm, fr, "pinion");
    put(
        f,
        "contact_ratio_transverse",
        p.contact_ratio_transverse,
        "",
        "transverse contact ratio ε_α",
    );
    put(f, "overlap_ratio", p.overlap_ratio, "", "overlap ratio ε_β");
    put(
        f,
        "contact_ratio_total",
        p.contact_ratio_total(),
        "",
        "total contact ratio ε_γ",
    );
    put(
        f,
        "base_pitch",
        p.base_pitch_m * 1e3,
        "mm",
        "transverse base pitch",
    );
    put(
        f,
        "path_of_contact",
        p.path_of_contact_m() * 1e3,
        "mm",
        "length of the path of contact",
    );
    put(
        f,
        "helix_angle",
        p.helix_angle_rad.to_degrees(),
        "°",
        "helix angle β",
    );
}

/// The mesh stiffness, healthy and faulty (N/µm).
fn stiffness_figures(f: &mut Figures, r: &RunResult) {
    let stats = |k: &[f64]| {
        let n = k.len().max(1) as f64;
        (
            k.iter().sum::<f64>() / n * 1e-6,
            k.iter().copied().fold(f64::INFINITY, f64::min) * 1e-6,
            k.iter().copied().fold(f64::NEG_INFINITY, f64::max) * 1e-6,
        )
    };
    let (mean, lo, hi) = stats(&r.stiffness.healthy.total_n_per_m);
    put(
        f,
        "mean_stiffness",
        mean,
        "N/µm",
        "mean mesh stiffness, healthy",
    );
    put(
        f,
        "min_stiffness",
        lo,
        "N/µm",
        "lowest mesh stiffness, healthy",
    );
    put(
        f,
        "max_stiffness",
        hi,
        "N/µm",
        "highest mesh stiffness, healthy",
    );
    if let Some(c) = &r.stiffness.faulty {
        let (_, lo, _) = stats(&c.total_n_per_m);
        put(
            f,
            "faulty_min_stiffness",
            lo,
            "N/µm",
            "lowest mesh stiffness, faulty",
        );
        put(
            f,
            "stiffness_loss",
            100.0 * (1.0 - lo / mean),
            "%",
            "the faulty lowest stiffness below the healthy mean",
        );
    }
}

/// The dynamic response's peaks and indicators.
fn response_figures(f: &mut Figures, r: &RunResult) {
    let h = &r.healthy;
    put(
        f,
        "max_dte_healthy",
        h.peaks.max_dte_m * 1e6,
        "µm",
        "max dynamic transmission error, healthy",
    );
    put(
        f,
        "kurtosis_healthy",
        h.indicators.kurtosis,
        "",
        "kurtosis of the acceleration, healthy",
    );
    if let Some(c) = &r.faulty {
        put(
            f,
            "max_dte_faulty",
            c.peaks.max_dte_m * 1e6,
            "µm",
            "max dynamic transmission error, faulty",
        );
        put(
            f,
            "kurtosis_faulty",
            c.indicators.kurtosis,
            "",
            "kurtosis of the acceleration, faulty",
        );
        put(f, "na4_faulty", c.indicators.na4, "", "NA4, faulty");
        put(f, "fm4_faulty", c.indicators.fm4, "", "FM4, faulty");
        if let Some(s) = c.impulse_spacing_s {
            put(
                f,
                "impulse_interval",
                s * 1e3,
                "ms",
                "time between impulses",
            );
        }
    }
}

/// The static loaded contact.
fn loaded_figures(f: &mut Figures, r: &RunResult) {
    if let Some(l) = &r.loaded {
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        put(
            f,
            "static_lte_healthy",
            max(&l.healthy.lte_m) * 1e6,
            "µm",
            "max static loaded transmission error, healthy",
        );
        put(
            f,
            "extended_contact",
            (l.healthy.extended_m[0] + l.healthy.extended_m[1]) * 1e3,
            "mm",
            "contact beyond SAP and EAP under load, healthy",
        );
        put(
            f,
            "loaded_contact_ratio",
            l.healthy.loaded_contact_ratio,
            "",
            "loaded contact ratio, healthy",
        );
        if let Some(fl) = &l.faulty {
            put(
                f,
                "static_lte_faulty",
                max(&fl.lte_m) * 1e6,
                "µm",
                "max static loaded transmission error, faulty",
            );
        }
    }
}

/// Four significant digits without trailing zeros (1.5, not 1.500).
pub fn digits(v: f64) -> String {
    let t = crate::report::sig4(v);
    if t.contains('.') && !t.contains(['e', 'E']) {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// A figure as a person reads it: four significant digits and its unit.
pub fn show(f: &Figure) -> String {
    if let Some(t) = &f.text {
        return t.clone();
    }
    let v = digits(f.value);
    match f.unit {
        "" => v,
        "°" | "%" => format!("{v}{}", f.unit),
        u => format!("{v} {u}"),
    }
}

/// The figures of a lesson's cases, by case name.
pub type CaseFigures = Vec<(String, Figures)>;

/// Replace every `{figure}` (the first case's) and `{case.figure}` in
/// `text` by the figure with its unit; an unknown name is an error naming
/// it and the known figures.
pub fn fill(text: &str, lesson: usize, figs: &CaseFigures) -> Result<String, CourseError> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find('{') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let Some(j) = after.find('}') else {
            out.push_str(&rest[i..]);
            return Ok(out);
        };
        let key = &after[..j];
        let (case, name) = match key.rsplit_once('.') {
            Some((c, n)) => (figs.iter().find(|(k, _)| k == c), n),
            None => (figs.first(), key),
        };
        match case.and_then(|(_, m)| m.get(name)) {
            Some(f) => out.push_str(&show(f)),
            None => {
                let known = figs
                    .first()
                    .map(|(_, m)| m.keys().map(String::as_str).collect::<Vec<_>>().join(", "))
                    .unwrap_or_default();
                return Err(CourseError::UnknownFigure {
                    lesson,
                    key: key.to_string(),
                    known,
                });
            }
        }
        rest = &after[j + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_course_parses_with_six_lessons_or_fewer_each_with_questions() {
        let c = Course::from_toml(BUILT_IN).unwrap();
        assert!(c.lessons.len() >= 4);
        assert!(c.lessons.iter().all(|l| !l.questions.is_empty()));
    }

    #[test]
    fn placeholders_take_the_named_cases_figure_and_unknown_ones_are_refused() {
        let mut a = BTreeMap::new();
        a.insert(
            "mesh_frequency".to_string(),
            Figure::number(1198.583, "Hz", ""),
        );
        let mut b = BTreeMap::new();
        b.insert(
            "mesh_frequency".to_string(),
            Figure::number(2000.0, "Hz", ""),
        );
        let figs: CaseFigures = vec![("seed".into(), a), ("other".into(), b)];
        assert_eq!(
            fill(
                "f_m = {mesh_frequency}, B: {other.mesh_frequency}.",
                1,
                &figs
            )
            .unwrap(),
            "f_m = 1199 Hz, B: 2000 Hz."
        );
        let e = fill("{mesh_freq}", 3, &figs).unwrap_err().to_string();
        assert!(e.contains("lesson 3") && e.contains("mesh_freq") && e.contains("mesh_frequency"));
        assert!(fill("{nobody.mesh_frequency}", 1, &figs).is_err());
    }

    #[test]
    fn a_bad_lessons_file_names_what_is_wrong() {
        let e = Course::from_toml("title = \"x\"\nintro = \"y\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lesson"), "{e}");
        let seven = (0..7).map(|_| "\"seed\"").collect::<Vec<_>>().join(",");
        let text = format!(
            "title = \"x\"\nintro = \"y\"\n[[lesson]]\ntitle = \"a\"\ncases = [{seven}]\ntext = \"t\"\n"
        );
        let e = Course::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("7 cases") && e.contains("1 to 6"), "{e}");
        let lesson = |body: &str| {
            Course::from_toml(&format!(
                "title = \"x\"\nintro = \"y\"\n[[lesson]]\ntitle = \"a\"\ntext = \"t\"\n{body}"
            ))
            .map(|_| ())
            .map_err(|e| e.to_string())
        };
        let measured = "[lesson.measured]\nfile = \"synthetic\"\nrpm = 3785.0\nteeth = 19\n";
        assert_eq!(lesson(measured), Ok(()));
        let e = lesson(&format!("cases = [\"seed\"]\n{measured}")).unwrap_err();
        assert!(
            e.contains("lesson 1") && e.contains("cases") && e.contains("none"),
            "{e}"
        );
        let e = lesson(&measured.replace("3785.0", "-1.0")).unwrap_err();
        assert!(
            e.contains("measured.rpm = -1") && e.contains("(0, 1e6]"),
            "{e}"
        );
        let e = lesson("cases = [\"seed\"]\nchart = \"grow\"\n").unwrap_err();
        assert!(e.contains("chart") && e.contains("[lesson.grow]"), "{e}");
    }

    /// The built-in course holds the six lessons the course promises: a
    /// growing fault (lesson 5) and a measured record (lesson 6) among them.
    #[test]
    fn the_built_in_course_grows_a_crack_and_diagnoses_a_measured_record() {
        let c = Course::from_toml(BUILT_IN).unwrap();
        assert_eq!(c.lessons.len(), 6);
        let g = c.lessons[4].grow.as_ref().unwrap();
        assert!(g.keys[0].contains("crack_depth_mm") && g.values.len() >= 5);
        assert_eq!(c.lessons[4].chart, Some(Chart::Grow));
        let m = c.lessons[5].measured.as_ref().unwrap();
        assert_eq!(MeasuredLesson::synthetic(&m.file), Some(false));
        assert_eq!(
            m.baseline.as_deref().and_then(MeasuredLesson::synthetic),
            Some(true)
        );
        assert!(c.lessons[5].cases.is_empty());
    }
}
