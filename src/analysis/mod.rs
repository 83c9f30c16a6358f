//! The whole job for one case: stiffness, healthy and faulty dynamics,
//! spectra, sidebands and indicators. Plain data out; the visualisation and
//! the CLI consume it.
//!
//! This file is the pipeline (`prepare`, `Prepared::condition`, `run`) and
//! the data it returns; its rooms: `diagnosis.rs` (one signal's spectra,
//! sidebands and indicators), `cache.rs` (the geometry and contact pieces
//! shared between runs), `gaps.rs` (the loaded law's gap model and tables),
//! `summary.rs` (the headline and indicator tables) and `markdown.rs` (the
//! recording's guide).

mod cache;
mod diagnosis;
mod gaps;
pub mod linear;
mod markdown;
mod summary;
pub mod views;

use std::sync::Arc;

pub use cache::{Cache, Contact, Geometry, mesh_resolution, solids};
pub use diagnosis::{
    Diagnosis, diagnose, diagnose_with, na4_across_runs, resample_to_revolutions,
    shaft_frequency_hz, shaft_order,
};
pub use gaps::{
    GEAR_ERROR_TABLE_LIMIT_BYTES, GearErrorStorage, gap_model, gap_tables, gear_error_storage,
    modifications,
};
pub use linear::{Linear, linearise};
pub use markdown::{Markdown, markdown_summary};
pub use summary::{headline_table, indicator_csv, indicator_table, sig4};

use crate::config::Case;
use crate::dynamics::{self, Drivetrain, Peaks, Response, SolverOptions};
use crate::gear::Member;
use crate::gear::fault::FaultMap;
use crate::gear::mass::BodyProps;
use crate::gear::mesh::GearMesh;
use crate::signal::{self, Indicators, Sidebands, Spectrum};
use crate::stiffness::{self, StiffnessReport};
use cache::{contact_key, contact_of, geometry_key, geometry_of};
use diagnosis::analyse;
use gaps::teeth;

/// One condition's acceleration analysed against one shaft: the TSA over
/// that shaft's revolutions (McFadden 1987: only features locked to the
/// averaged shaft survive the average), the sidebands around the mesh
/// harmonics at that shaft's rate, the impulse interval found one impulse a
/// revolution of it, and the indicators of its TSA. A broken gear tooth
/// repeats once per gear revolution: its impulses, its ±f_r,gear sidebands
/// and its TSA feature show against the gear shaft, and are averaged away
/// against the pinion's (issue 24).
#[derive(Debug, Clone, serde::Serialize)]
pub struct ShaftAnalysis {
    pub shaft: Member,
    /// Teeth of the wheel on this shaft (the mesh is order `teeth` of it).
    pub teeth: u32,
    pub rotation_frequency_hz: f64,
    /// Whole revolutions of this shaft analysed.
    pub revolutions: usize,
    pub sidebands: Sidebands,
    pub indicators: Indicators,
    /// Mean interval between the largest impulse of each revolution of this shaft, s.
    pub impulse_spacing_s: Option<f64>,
    /// Residual moments of each revolution of this shaft (the NA4 records).
    #[serde(skip)]
    pub residual_moments: Vec<signal::ResidualMoments>,
    /// NA4 with the running baseline carried across the runs (healthy, then faulty).
    pub na4_trend: Vec<f64>,
    /// NA4* of the last revolution against the healthy run's variance.
    pub na4_star: f64,
}

/// One simulated condition (healthy or faulty).
///
/// `sidebands`, `indicators`, `impulse_spacing_s`, `residual_moments`,
/// `na4_trend` and `na4_star` are those of the first shaft of [`Self::shafts`]:
/// the faulty shaft (the first fault's), the pinion without a fault.
#[derive(Debug, Clone)]
pub struct Condition {
    pub label: &'static str,
    pub response: Response,
    pub peaks: Peaks,
    pub spectrum_dte: Spectrum,
    pub spectrum_acc: Spectrum,
    /// Pinion-bearing acceleration spectrum (lateral–torsional–axial model).
    pub spectrum_bearing: Option<Spectrum>,
    pub envelope_spectrum: Spectrum,
    pub cepstrum: (Vec<f64>, Vec<f64>),
    pub sidebands: Sidebands,
    pub indicators: Indicators,
    pub impulse_spacing_s: Option<f64>,
    /// Residual moments of each recorded revolution (the NA4 records).
    pub residual_moments: Vec<signal::ResidualMoments>,
    /// NA4 of each revolution with the running baseline carried across the
    /// runs in order (healthy first, then faulty), as in a run to failure.
    pub na4_trend: Vec<f64>,
    /// NA4* of the last revolution against the healthy run's variance.
    pub na4_star: f64,
    /// The analysis against each shaft, the faulty shaft first.
    pub shafts: Vec<ShaftAnalysis>,
    /// The model limits this condition exceeds ([`crate::validity`]; empty
    /// when every one holds).
    pub validity: Vec<crate::validity::Limit>,
}

impl Condition {
    /// The analysis against `shaft`.
    pub fn shaft(&self, shaft: Member) -> Option<&ShaftAnalysis> {
        self.shafts.iter().find(|s| s.shaft == shaft)
    }
}

/// Result of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The mesh stiffness (shared with a cache).
    pub stiffness: Arc<StiffnessReport>,
    /// Mass properties of the solids of pinion and gear.
    pub bodies: [BodyProps; 2],
    /// The 3D solids, when the run kept them ([`RunOptions::recording`]).
    pub meshes: Option<[GearMesh; 2]>,
    /// The animation frames and short-time spectra (for a recording).
    pub views: Option<RecordingViews>,
    /// Seconds spent in each stage.
    pub stage_seconds: Vec<(&'static str, f64)>,
    pub drivetrain: Drivetrain,
    pub inertia_source: &'static str,
    pub healthy: Condition,
    pub faulty: Option<Condition>,
    pub mesh_frequency_hz: f64,
    /// Pinion rotation frequency, Hz.
    pub rotation_frequency_hz: f64,
    /// The shafts in the order the conditions analyse them (the faulty shaft first).
    pub shafts: [Member; 2],
    /// Rotation frequency of the first of [`Self::shafts`], Hz: the rate the
    /// fault repeats at (one faulty tooth).
    pub fault_rotation_frequency_hz: f64,
    /// ISO 6336-2 nominal contact stress at the configured torque, Pa.
    pub contact_stress_pa: f64,
    /// Load and model warnings (torque beyond what the teeth carry, contact loss, ...).
    pub warnings: Vec<String>,
    /// Static loaded tooth contact at the run torque (loaded mesh law only).
    pub loaded: Option<LoadedStatic>,
    /// The drivetrain linearised about the loaded static equilibrium: the
    /// natural frequency and where the resonances are expected.
    pub linear: Linear,
}

/// The static loaded tooth contact at the run's torque, healthy and faulty:
/// the loaded transmission error and the load of each pair over the pinion angle.
#[derive(Debug, Clone)]
pub struct LoadedStatic {
    pub gap_limit_m: f64,
    pub healthy: stiffness::loaded::StaticAnalysis,
    pub faulty: Option<stiffness::loaded::StaticAnalysis>,
}

/// The paper's result table (max DTE mm, velocity mm/s, acceleration mm/s²) for
/// its three operating points (speed rpm, torque N·m), faulty gears.
pub const PAPER_TABLE: [(f64, f64, f64, f64, f64); 3] = [
    (3785.0, 500.0, 0.010, 1.406, 6716.0),
    (3785.0, 50000.0, 0.015, 2.735, 56500.0),
    (5785.0, 50000.0, 0.012, 0.2604, 5017.0),
];

/// The paper's figures for this operating point, if it is one of the three
/// and the faults are the paper's (broken pinion teeth; a broken gear tooth,
/// a crack or a spall is another experiment).
pub fn paper_row(case: &Case) -> Option<(f64, f64, f64)> {
    // The paper's faulty figures are of a broken pinion tooth: shown beside
    // a run with one, never beside a healthy pair, a crack or a spall.
    let broken_pinion = |f: &crate::gear::FaultSpec| {
        f.on == Member::Pinion && matches!(f.kind, crate::gear::FaultKind::Breakage(_))
    };
    if case.faults.is_empty() || !case.faults.iter().all(broken_pinion) {
        return None;
    }
    let rpm = case.operating.speed_rpm();
    let tq = case.operating.pinion_torque_nm;
    PAPER_TABLE
        .iter()
        .find(|r| (r.0 - rpm).abs() < 0.5 && (r.1 - tq).abs() < 0.5)
        .map(|r| (r.2, r.3, r.4))
}

/// How much of a condition's analysis to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Everything the views and reports show.
    Full,
    /// The figures of a sweep row only: peaks, the acceleration spectrum,
    /// sidebands and indicators (no DTE, bearing or envelope spectrum, no
    /// cepstrum: they are left empty).
    Figures,
}

/// Options of a run beside its case.
#[derive(Default, Clone, Copy)]
pub struct RunOptions<'a> {
    /// Pieces that depend on the geometry only, shared with other runs (the
    /// points of a sweep); `None` computes everything afresh.
    pub cache: Option<&'a Cache>,
    /// A recording will show the result: keep the 3D solids and compute the
    /// animation frames and short-time spectra ([`RunResult::views`]).
    pub recording: bool,
}

/// Everything a run's conditions are simulated from: the one place where
/// solids, stiffness, gaps and the drivetrain are put together, for every
/// command (`run`, `compare`, `sweep`, recordings).
pub struct Prepared {
    pub geometry: Arc<Geometry>,
    /// The loaded mesh law's pieces (`None` with `model.contact = "nominal-path"`).
    pub contact: Option<Arc<Contact>>,
    /// The solids, when asked for ([`RunOptions::recording`]).
    pub meshes: Option<[GearMesh; 2]>,
    pub drivetrain: Drivetrain,
    pub inertia_source: &'static str,
    pub solver: SolverOptions,
    /// Mesh periods after which the faulty response repeats
    /// ([`FaultMap::repeat_mesh_periods`]): the faulty run's settling span.
    pub repeat_mesh_periods: u64,
    /// Mesh periods after which the healthy mesh repeats: one pinion
    /// revolution, or longer with manufacturing errors on the gear
    /// ([`crate::stiffness::loaded::Modifications::repeat_mesh_periods`]).
    pub healthy_repeat_mesh_periods: u64,
    /// Seconds spent in each stage so far.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

/// Time `f` as stage `name`, telling `progress` first.
fn stage<T>(
    times: &mut Vec<(&'static str, f64)>,
    progress: &dyn Fn(&str),
    name: &'static str,
    f: impl FnOnce() -> T,
) -> T {
    progress(name);
    let t0 = std::time::Instant::now();
    let v = f();
    times.push((name, t0.elapsed().as_secs_f64()));
    v
}

/// Build the solids, the stiffness, the gaps and the drivetrain of a case.
/// Inertias and bearing masses: from the config, else from the solids.
pub fn prepare(case: &Case, opts: &RunOptions, progress: &dyn Fn(&str)) -> Prepared {
    let mut times = Vec::new();
    let (geometry, meshes) = match (opts.cache, opts.recording) {
        (Some(c), false) => {
            let g = stage(&mut times, progress, "3D meshes and mesh stiffness", || {
                c.geometry
                    .get(geometry_key(case), || geometry_of(case, &solids(case)))
            });
            (g, None)
        }
        _ => {
            let m = stage(&mut times, progress, "3D meshes", || solids(case));
            let g = stage(&mut times, progress, "mesh stiffness (slice model)", || {
                Arc::new(geometry_of(case, &m))
            });
            (g, opts.recording.then_some(m))
        }
    };
    let contact = (case.model.contact == crate::config::ContactLaw::Loaded).then(|| {
        stage(&mut times, progress, "gaps and loaded contact", || {
            let f = || contact_of(case, &geometry.stiffness);
            match opts.cache {
                Some(c) => c.contact.get(contact_key(case), f),
                None => Arc::new(f()),
            }
        })
    });
    let d = &case.dynamics;
    let b = &geometry.bodies;
    let given_inertia = [d.pinion_inertia_kg_m2, d.gear_inertia_kg_m2];
    let given_mass = [d.pinion_mass_kg, d.gear_mass_kg];
    let inertia = [0, 1].map(|i| given_inertia[i].unwrap_or(b[i].polar_inertia_kg_m2));
    let mass = [0, 1].map(|i| given_mass[i].unwrap_or(b[i].mass_kg));
    let inertia_source = match given_inertia {
        [Some(_), Some(_)] => "config",
        _ => "3D mesh",
    };
    let mods = modifications(case, &geometry.stiffness).0;
    Prepared {
        drivetrain: Drivetrain::from_case(case, inertia, mass),
        solver: SolverOptions {
            steps_per_mesh: d.steps_per_mesh_period,
            record_revolutions: d.record_revolutions,
            solver: d.solver,
            ..Default::default()
        },
        geometry,
        contact,
        meshes,
        inertia_source,
        repeat_mesh_periods: crate::gear::fault::lcm(
            FaultMap::new(&case.faults).repeat_mesh_periods(teeth(case)),
            mods.repeat_mesh_periods(teeth(case), true),
        ),
        healthy_repeat_mesh_periods: mods.repeat_mesh_periods(teeth(case), true),
        stage_seconds: times,
    }
}

impl Prepared {
    /// Simulate the healthy or (when the case has one) the faulty condition.
    pub fn simulate(&self, faulty: bool) -> Result<Response, dynamics::DynamicsError> {
        self.simulate_with(&self.drivetrain, &self.solver, faulty)
    }

    /// [`Prepared::simulate`] with another drivetrain (a speed of a
    /// frequency response) and solver options (its start state).
    pub fn simulate_with(
        &self,
        drivetrain: &Drivetrain,
        solver: &SolverOptions,
        faulty: bool,
    ) -> Result<Response, dynamics::DynamicsError> {
        self.simulate_profile(drivetrain, solver, faulty, None)
    }

    /// [`Prepared::simulate_with`] under a speed that follows `profile`
    /// ([`dynamics::simulate_profile`]: a run-up, a coast-down).
    pub fn simulate_profile(
        &self,
        drivetrain: &Drivetrain,
        solver: &SolverOptions,
        faulty: bool,
        profile: Option<&dynamics::SpeedProfile>,
    ) -> Result<Response, dynamics::DynamicsError> {
        let st = &self.geometry.stiffness;
        let curve = match (&st.faulty, faulty) {
            (Some(c), true) => c,
            _ => &st.healthy,
        };
        let table = self.contact.as_deref().map(|c| match (&c.faulty, faulty) {
            (Some(t), true) => t,
            _ => &c.healthy,
        });
        // The faulty response repeats once per revolution of the faulty
        // wheel (the hunting period with faults on both); the healthy one
        // once per pinion revolution.
        let periods = match faulty && st.faulty.is_some() {
            true => self.repeat_mesh_periods,
            false => self.healthy_repeat_mesh_periods,
        };
        let z1 = st.model.pair.gears[0].teeth;
        let period_rad = periods as f64 * 2.0 * std::f64::consts::PI / f64::from(z1);
        match table {
            Some(gaps) => dynamics::simulate_profile(
                drivetrain,
                &dynamics::Repeating {
                    mesh: &dynamics::LoadedMesh {
                        nominal: curve,
                        gaps,
                    },
                    period_rad,
                },
                solver,
                profile,
            ),
            None => dynamics::simulate_profile(
                drivetrain,
                &dynamics::Repeating {
                    mesh: curve,
                    period_rad,
                },
                solver,
                profile,
            ),
        }
    }

    /// Simulate and analyse one condition, timed as a stage.
    pub fn condition(
        &mut self,
        case: &Case,
        faulty: bool,
        detail: Detail,
        progress: &dyn Fn(&str),
    ) -> Result<Condition, dynamics::DynamicsError> {
        let mut times = std::mem::take(&mut self.stage_seconds);
        let geometry = self.geometry.clone();
        let gaps = self.gap_model(case, &geometry);
        let out = self.condition_timed(case, faulty, detail, gaps.as_ref(), progress, &mut times);
        self.stage_seconds = times;
        out
    }

    /// The gap model of the loaded mesh law (`None` with the nominal-path
    /// law), on `geometry` (this run's, [`Prepared::geometry`]): built once
    /// for a run, read by the validity check of each condition and by the
    /// animation frames.
    fn gap_model<'g>(
        &self,
        case: &Case,
        geometry: &'g Geometry,
    ) -> Option<stiffness::loaded::GapModel<'g>> {
        self.contact
            .as_ref()
            .map(|c| gaps::gap_model_on(case, &geometry.stiffness, c.corners.clone()))
    }

    /// [`Prepared::condition`] with the run's gap model
    /// ([`Prepared::gap_model`]) and its stage times pushed onto `times` (so
    /// that two conditions can run at once on a shared `&self`).
    fn condition_timed(
        &self,
        case: &Case,
        faulty: bool,
        detail: Detail,
        gaps: Option<&stiffness::loaded::GapModel>,
        progress: &dyn Fn(&str),
        times: &mut Vec<(&'static str, f64)>,
    ) -> Result<Condition, dynamics::DynamicsError> {
        let (label, sim, spec) = if faulty {
            (
                "faulty",
                "dynamics, faulty",
                "spectra and indicators, faulty",
            )
        } else {
            (
                "healthy",
                "dynamics, healthy",
                "spectra and indicators, healthy",
            )
        };
        let r = stage(times, progress, sim, || self.simulate(faulty));
        r.map(|r| {
            stage(times, progress, spec, || {
                let mut c = analyse(label, r, case, detail);
                c.validity = crate::validity::check(case, &c.response, &c.peaks, gaps, faulty);
                c
            })
        })
    }
}

/// The whole job for one case: solids, stiffness, gaps, both conditions,
/// spectra, indicators and warnings. Every command calls this (a sweep point
/// calls [`prepare`] and [`Prepared::condition`] for the one condition its
/// row reports).
pub fn run(
    case: &Case,
    opts: &RunOptions,
    progress: &dyn Fn(&str),
) -> Result<RunResult, dynamics::DynamicsError> {
    // The finite-element picture of a recording depends on the case alone:
    // its bodies are built beside the whole analysis.
    let mut teeth = None;
    let result = rayon::in_place_scope(|s| {
        if opts.recording {
            s.spawn(|_| teeth = crate::analysis::views::teeth(case));
        }
        let p = prepare(case, opts, progress);
        // The run's one gap model: both conditions' validity and the frames.
        let geometry = p.geometry.clone();
        let gaps = p.gap_model(case, &geometry);
        let mut result = run_conditions(case, p, gaps.as_ref(), progress)?;
        if opts.recording {
            progress("animation frames");
            let cond = result.faulty.as_ref().unwrap_or(&result.healthy);
            let (spectrogram, frames) = rayon::join(
                || crate::analysis::views::spectrogram(cond, 3.5 * result.mesh_frequency_hz),
                || crate::analysis::views::frames(case, &result, gaps.as_ref()),
            );
            result.views = Some(RecordingViews {
                spectrogram,
                frames,
                teeth: None,
            });
        }
        Ok::<_, dynamics::DynamicsError>(result)
    });
    let mut result = result?;
    if let Some(v) = result.views.as_mut() {
        v.teeth = teeth;
    }
    Ok(result)
}

/// [`run`] up to the recording's views: both conditions of `p`, with the
/// run's gap model `gaps` ([`Prepared::gap_model`]), warnings, NA4.
fn run_conditions(
    case: &Case,
    mut p: Prepared,
    gaps: Option<&stiffness::loaded::GapModel>,
    progress: &dyn Fn(&str),
) -> Result<RunResult, dynamics::DynamicsError> {
    // The two conditions at once (each simulation runs on one core).
    progress("dynamics, spectra and indicators");
    let quiet = |_: &str| {};
    let has_faulty = p.geometry.stiffness.faulty.is_some();
    let timed = |faulty: bool| {
        let mut times = Vec::new();
        let c = p.condition_timed(case, faulty, Detail::Full, gaps, &quiet, &mut times);
        (c, times)
    };
    let ((healthy, th), faulty) = rayon::join(|| timed(false), || has_faulty.then(|| timed(true)));
    p.stage_seconds.extend(th);
    let healthy = healthy?;
    let faulty = match faulty {
        Some((c, tf)) => {
            p.stage_seconds.extend(tf);
            Some(c?)
        }
        None => None,
    };
    let fm = case
        .pair
        .mesh_frequency_hz(case.operating.pinion_speed_rad_s);
    let fr = case.operating.pinion_speed_rad_s / (2.0 * std::f64::consts::PI);
    let contact_stress_pa = crate::stiffness::iso::nominal_contact_stress_pa(case);
    let mut warnings = Vec::new();
    if let Some(note) = modifications(case, &p.geometry.stiffness).1 {
        warnings.push(note);
    }
    if contact_stress_pa > crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA {
        warnings.push(format!(
            "torque {:.0} N·m gives an ISO 6336-2 nominal contact stress of {:.0} MPa, {:.1}× the {:.0} MPa a case-hardened steel carries: the teeth would fail; the linear model's figures are formal only",
            case.operating.pinion_torque_nm,
            contact_stress_pa / 1e6,
            contact_stress_pa / crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA,
            crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA / 1e6
        ));
    }
    let gap_limit = p.contact.as_ref().map(|c| c.healthy.gap_limit_m);
    let runs = std::iter::once(&healthy).chain(faulty.as_ref());
    for c in runs {
        let (label, r) = (c.label, &c.response);
        if !r.settled {
            warnings.push(format!(
                "{label}: the response did not settle in {:.0} revolutions (revolution-to-revolution DTE change {:.1e}, tolerance {:.0e}): it is not periodic at this load (contact loss, sliding reversal); recorded from there on",
                r.settle_time_s * fr,
                r.settle_change,
                dynamics::SETTLE_TOLERANCE
            ));
        }
        if r.beyond_gap_table_samples > 0 {
            warnings.push(format!(
                "{label}: the deflection exceeded the gap table's reach ({:.1} µm, model.gap_reach_factor static deflections) in {} recorded samples: slices beyond it were left out, so the force there is too low; raise model.gap_reach_factor",
                gap_limit.map_or(f64::NAN, |g| g * 1e6),
                r.beyond_gap_table_samples
            ));
        }
        if r.separated_samples + r.back_contact_samples > 0 {
            warnings.push(format!(
                "{label}: the teeth separate in {:.2} % of the recorded samples ({} in back-flank contact)",
                100.0 * r.separated_fraction(),
                r.back_contact_samples
            ));
        }
    }
    let mut healthy = healthy;
    let mut faulty = faulty;
    match faulty.as_mut() {
        Some(f) => na4_across_runs(&mut [&mut healthy, f]),
        None => na4_across_runs(&mut [&mut healthy]),
    }
    Ok(RunResult {
        views: None,
        linear: linearise(&p, case),
        contact_stress_pa,
        warnings,
        healthy,
        faulty,
        loaded: p.contact.as_ref().map(|c| c.loaded.clone()),
        stiffness: p.geometry.stiffness.clone(),
        bodies: p.geometry.bodies,
        drivetrain: p.drivetrain,
        inertia_source: p.inertia_source,
        meshes: p.meshes,
        stage_seconds: p.stage_seconds,
        mesh_frequency_hz: fm,
        rotation_frequency_hz: fr,
        shafts: shaft_order(case),
        fault_rotation_frequency_hz: shaft_frequency_hz(case, shaft_order(case)[0]),
    })
}

/// What a recording's animated and short-time views show ([`crate::analysis::views`]).
#[derive(Debug, Clone)]
pub struct RecordingViews {
    pub frames: crate::analysis::views::Frames,
    /// Spectrogram of the faulty acceleration (the healthy one without a
    /// fault) up to 3.5 mesh harmonics.
    pub spectrogram: crate::analysis::views::Spectrogram,
    /// The finite-element picture of the loaded tooth, healthy and with its
    /// crack or break ([`crate::analysis::views::teeth`]); `None` if it failed.
    pub teeth: Option<crate::fe::picture::TeethPicture>,
}
