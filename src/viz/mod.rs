//! The Rerun recording: the only module that imports `rerun`. It converts the
//! plain results of [`crate::analysis`] and [`crate::analysis::views`] into Rerun
//! archetypes, lays out a blueprint with stored view properties and saves the
//! file atomically. It computes no physics.
//!
//! * [`board`]: the blueprint with view properties (camera, axis ranges,
//!   legends) and sending a recording to a file or a viewer.
//! * [`plot`]: line plots with drawn axes in 2D views (spectra, sweeps).
//! * [`paths`]: every entity path, named once.
//! * [`measured`]: the measured-signal dashboard of `analyze --out`.
//! * `views/*`: one file per view (its blueprint part, its logging and its
//!   paragraph of the guide); `views/mod.rs` puts them into the two layouts.
//!
//! Timeline `time` (simulated seconds) for every run; `point` for sweeps.

pub mod board;
pub mod measured;
pub mod paths;
pub mod plot;
pub(crate) mod views;

use anyhow::{Context, Result};

use crate::analysis::{self, Condition, RunResult};
use crate::config::Case;
use crate::gear::mesh::GearMesh;

pub use board::{NoViewer, Sink, check_sink};
pub use measured::{MeasuredLayout, MeasuredTrace, log_measured, record_measured, send_measured};
pub use views::response::record_response;
pub use views::runup::record_runup;
pub use views::sweep::record_sweep;
pub use views::zoom_window;

/// Named layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// 3D and plane of action large, then stiffness and responses.
    Teach,
    /// Responses and spectra large.
    Diagnose,
    /// Each response full width, conditions and runs overlaid (comparisons).
    Compare,
}

/// How a recording opens: its layout and the view whose tab is selected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Look {
    pub layout: Layout,
    /// A part of the name of a view to open on (its tab selected), case-insensitive.
    pub show: Option<String>,
}

impl Look {
    pub fn new(layout: Layout) -> Self {
        Self { layout, show: None }
    }
}

/// `--show` named no view of the recording (bad input).
#[derive(Debug, thiserror::Error)]
#[error("--show {asked:?}: no view of this recording is named like that; its views: {views}")]
pub struct UnknownView {
    pub asked: String,
    pub views: String,
}

/// Colours of a run's conditions (healthy, faulty), in the order of the
/// runs: A (or the only run) green and red, B blue and orange, then C to F
/// from the Okabe–Ito palette (2008), the healthy one a darker shade of the
/// faulty one's hue.
pub const RUN_COLORS: [[[u8; 3]; 2]; MAX_RUNS] = [
    [[46, 139, 87], [214, 39, 40]],
    [[50, 110, 220], [255, 150, 30]],
    [[120, 60, 100], [204, 121, 167]],
    [[40, 110, 150], [86, 180, 233]],
    [[130, 120, 30], [240, 228, 66]],
    [[0, 90, 70], [0, 158, 115]],
];

/// Most runs a comparison holds.
pub const MAX_RUNS: usize = 6;

/// Entity keys of the runs of a comparison, in order.
pub const RUN_KEYS: [&str; MAX_RUNS] = ["a", "b", "c", "d", "e", "f"];
/// Colour of difference traces.
pub const DIFFERENCE_COLOR: [u8; 3] = [230, 230, 230];

/// One run shown in a recording.
pub struct Run<'a> {
    pub case: &'a Case,
    pub result: &'a RunResult,
    /// Entity key prefix: "" for a single run, "a" / "b" in a comparison.
    pub key: &'static str,
    /// Legend name ("" for a single run: the conditions are named alone).
    pub name: String,
    pub report: crate::report::ConsistencyReport,
}

/// One condition shown in the recording: entity key, legend name, colour.
pub struct Trace<'a> {
    /// "healthy" / "faulty", or "a/healthy" ... in a comparison.
    pub key: String,
    pub name: String,
    pub color: [u8; 3],
    pub cond: &'a Condition,
    /// Index of its run.
    pub run: usize,
}

/// What every view is drawn from.
pub struct Ctx<'a> {
    pub runs: Vec<Run<'a>>,
    pub traces: Vec<Trace<'a>>,
    pub look: Look,
    /// The 3D solids of the first run.
    pub meshes: [&'a GearMesh; 2],
}

impl<'a> Ctx<'a> {
    pub fn new(runs: Vec<Run<'a>>, look: Look, meshes: [&'a GearMesh; 2]) -> Self {
        let traces = runs
            .iter()
            .enumerate()
            .flat_map(|(i, run)| {
                std::iter::once(&run.result.healthy)
                    .chain(run.result.faulty.iter())
                    .zip(RUN_COLORS[i.min(MAX_RUNS - 1)])
                    .map(move |(c, color)| Trace {
                        key: if run.key.is_empty() {
                            c.label.to_string()
                        } else {
                            format!("{}/{}", run.key, c.label)
                        },
                        name: if run.name.is_empty() {
                            c.label.to_string()
                        } else {
                            format!("{} {}", run.name, c.label)
                        },
                        color,
                        cond: c,
                        run: i,
                    })
            })
            .collect();
        Self {
            runs,
            traces,
            look,
            meshes,
        }
    }

    /// The first (or only) run: its gears are the 3D ones.
    pub fn main(&self) -> &Run<'a> {
        &self.runs[0]
    }

    /// Whether this is a comparison of two runs.
    pub fn comparing(&self) -> bool {
        self.runs.len() > 1
    }

    /// The traces of run `i`.
    pub fn of_run(&self, i: usize) -> impl Iterator<Item = &Trace<'a>> {
        self.traces.iter().filter(move |t| t.run == i)
    }
}

/// Everything a recording is made of, computed once.
pub struct Prepared {
    pub result: RunResult,
    pub pinion: GearMesh,
    pub gear: GearMesh,
    pub report: crate::report::ConsistencyReport,
}

/// Run the analysis (the one pipeline, keeping the 3D solids it builds).
pub fn prepare(case: &Case, progress: &dyn Fn(&str)) -> Result<Prepared> {
    let opts = analysis::RunOptions {
        cache: None,
        recording: true,
    };
    let mut result = analysis::run(case, &opts, progress)?;
    let [pinion, gear] = result
        .meshes
        .take()
        .context("the analysis kept no solids")?;
    Ok(Prepared {
        result,
        pinion,
        gear,
        report: crate::report::consistency(case),
    })
}

/// The context of a single run.
pub fn single<'a>(case: &'a Case, p: &'a Prepared, look: Look) -> Ctx<'a> {
    Ctx::new(
        vec![Run {
            case,
            result: &p.result,
            key: "",
            name: String::new(),
            report: p.report.clone(),
        }],
        look,
        [&p.pinion, &p.gear],
    )
}

/// Compute everything and send the recording to `sink`.
pub fn record(case: &Case, sink: &Sink, look: &Look, progress: &dyn Fn(&str)) -> Result<RunResult> {
    let p = prepare(case, progress)?;
    progress("recording");
    {
        let ctx = single(case, &p, look.clone());
        let (bp, board) = views::blueprint(&ctx)?;
        board::send(bp, &board, sink, |rec| views::log(rec, &ctx))?;
    }
    Ok(p.result)
}

/// Two to [`MAX_RUNS`] runs in one recording, named `names` in legends: each
/// response of every run overlaid and each on its own range, each run's
/// faulty − healthy, each run − A, spectra of all, A's gears in 3D, every
/// run's notes. Returns the results in the order given.
pub fn record_compare(
    cases: &[&Case],
    names: &[String],
    sink: &Sink,
    look: &Look,
    progress: &dyn Fn(&str),
) -> Result<Vec<RunResult>> {
    anyhow::ensure!(
        (2..=MAX_RUNS).contains(&cases.len()) && names.len() == cases.len(),
        "a comparison holds 2 to {MAX_RUNS} runs (got {})",
        cases.len()
    );
    let prepared = cases
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let letter = RUN_KEYS[i].to_uppercase();
            prepare(c, &|s| progress(&format!("{letter}: {s}")))
        })
        .collect::<Result<Vec<_>>>()?;
    progress("recording");
    {
        let runs = prepared
            .iter()
            .zip(cases)
            .zip(names)
            .enumerate()
            .map(|(i, ((p, case), name))| Run {
                case,
                result: &p.result,
                key: RUN_KEYS[i],
                name: name.to_string(),
                report: p.report.clone(),
            })
            .collect();
        let ctx = Ctx::new(runs, look.clone(), [&prepared[0].pinion, &prepared[0].gear]);
        let (bp, board) = views::blueprint(&ctx)?;
        board::send(bp, &board, sink, |rec| views::log(rec, &ctx))?;
    }
    Ok(prepared.into_iter().map(|p| p.result).collect())
}

/// Log everything of `ctx` into `rec` (also used with the in-memory sink in tests).
pub fn log_all(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    views::log(rec, ctx)
}

/// The blueprint of `ctx` sent on `rec`, with its stored view properties;
/// returns the names of the views (for tests).
pub fn send_blueprint(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<Vec<String>> {
    let (bp, board) = views::blueprint(ctx)?;
    board::send_blueprint(rec, &bp, &board)?;
    Ok(board.names().map(str::to_string).collect())
}
