//! The whole job for one case: stiffness, healthy and faulty dynamics,
//! spectra, sidebands and indicators. Plain data out; the visualisation and
//! the CLI consume it.

use crate::config::Case;
use crate::dynamics::{self, Drivetrain, Peaks, Response, SolverOptions};
use crate::signal::{self, Indicators, Sidebands, Spectrum, Window};
use crate::stiffness::{self, StiffnessReport};

/// One simulated condition (healthy or faulty).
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
}

/// Result of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub stiffness: StiffnessReport,
    pub drivetrain: Drivetrain,
    pub inertia_source: &'static str,
    pub healthy: Condition,
    pub faulty: Option<Condition>,
    pub mesh_frequency_hz: f64,
    pub rotation_frequency_hz: f64,
    /// ISO 6336-2 nominal contact stress at the configured torque, Pa.
    pub contact_stress_pa: f64,
    /// Load and model warnings (torque beyond what the teeth carry, contact loss, ...).
    pub warnings: Vec<String>,
    /// Static loaded tooth contact at the run torque (loaded mesh law only).
    pub loaded: Option<LoadedStatic>,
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

/// The paper's figures for this operating point, if it is one of the three.
pub fn paper_row(case: &Case) -> Option<(f64, f64, f64)> {
    let rpm = case.operating.speed_rpm();
    let tq = case.operating.pinion_torque_nm;
    PAPER_TABLE
        .iter()
        .find(|r| (r.0 - rpm).abs() < 0.5 && (r.1 - tq).abs() < 0.5)
        .map(|r| (r.2, r.3, r.4))
}

/// Diagnostics of one signal: what `run` computes for each condition and what
/// `analyze` computes for a user's own measurement.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Diagnosis {
    pub sample_rate_hz: f64,
    /// Samples per revolution after angular resampling (whole revolutions are analysed).
    pub samples_per_revolution: usize,
    pub revolutions: usize,
    pub mesh_frequency_hz: f64,
    pub rotation_frequency_hz: f64,
    #[serde(skip)]
    pub spectrum: Spectrum,
    #[serde(skip)]
    pub envelope_spectrum: Spectrum,
    #[serde(skip)]
    pub cepstrum: (Vec<f64>, Vec<f64>),
    /// Cepstrum at the rahmonics k / f_r, k = 1..=5: (quefrency s, value).
    pub rahmonics: Vec<(f64, f64)>,
    pub sidebands: Sidebands,
    pub indicators: Indicators,
    /// Residual moments per revolution (the NA4 records).
    pub residual_moments: Vec<signal::ResidualMoments>,
}

/// Resample `x` (rate `fs`) to a whole number of samples per revolution of a
/// shaft turning at `fr` by linear interpolation (angular resampling at constant
/// speed), and cut it to whole revolutions. Returns (signal, new rate, samples per revolution).
pub fn resample_to_revolutions(x: &[f64], fs: f64, fr: f64) -> (Vec<f64>, f64, usize) {
    let spr_f = fs / fr;
    let spr = spr_f.round().max(8.0) as usize;
    let fs2 = spr as f64 * fr;
    let y: Vec<f64> = if (spr_f - spr as f64).abs() < 1e-9 {
        x.to_vec()
    } else {
        let n2 = ((x.len() - 1) as f64 * fs2 / fs).floor() as usize + 1;
        (0..n2)
            .map(|i| {
                let pos = i as f64 * fs / fs2;
                let k = (pos.floor() as usize).min(x.len() - 2);
                let w = pos - k as f64;
                x[k] * (1.0 - w) + x[k + 1] * w
            })
            .collect()
    };
    let revs = y.len() / spr;
    (y[..revs * spr].to_vec(), fs2, spr)
}

/// Spectrum, envelope spectrum, cepstrum, mesh sidebands and condition indicators
/// of a signal sampled at `fs` from a gear of `teeth` teeth turning at `fr`.
pub fn diagnose(x: &[f64], fs: f64, fr: f64, teeth: usize, window: Window) -> Diagnosis {
    let (y, fs, spr) = resample_to_revolutions(x, fs, fr);
    let fm = teeth as f64 * fr;
    let spectrum = signal::amplitude_spectrum(&y, fs, window);
    let band = signal::bandpass(&y, fs, fm - 5.5 * fr, fm + 5.5 * fr);
    let envelope_spectrum = signal::amplitude_spectrum(&signal::envelope(&band), fs, window);
    let cepstrum = signal::cepstrum(&y, fs);
    let rahmonics = (1..=5)
        .filter_map(|k| {
            let q = k as f64 / fr;
            let i = (q * fs).round() as usize;
            cepstrum.1.get(i).map(|v| (q, *v))
        })
        .collect();
    Diagnosis {
        sample_rate_hz: fs,
        samples_per_revolution: spr,
        revolutions: y.len() / spr,
        mesh_frequency_hz: fm,
        rotation_frequency_hz: fr,
        sidebands: signal::sidebands(&spectrum, fm, fr, 3, 3),
        indicators: signal::indicators(&y, spr, teeth, 3),
        residual_moments: signal::residual_moments(&y, spr, teeth, 3),
        spectrum,
        envelope_spectrum,
        cepstrum,
        rahmonics,
    }
}

fn analyse(label: &'static str, r: Response, case: &Case) -> Condition {
    let fs = r.sample_rate_hz();
    let fr = case.operating.pinion_speed_rad_s / (2.0 * std::f64::consts::PI);
    let d = diagnose(
        &r.acceleration_m_s2,
        fs,
        fr,
        case.pair.gears[0].teeth as usize,
        Window::Hann,
    );
    let spectrum_dte = signal::amplitude_spectrum(&r.dte_m, fs, Window::Hann);
    let spectrum_bearing = r
        .bearing
        .as_ref()
        .map(|b| signal::amplitude_spectrum(&b.acceleration_m_s2, fs, Window::Hann));
    let impulse_spacing_s = r.impulse_spacing(case.operating.pinion_speed_rad_s);
    Condition {
        label,
        peaks: r.peaks(),
        response: r,
        spectrum_dte,
        spectrum_acc: d.spectrum,
        spectrum_bearing,
        envelope_spectrum: d.envelope_spectrum,
        cepstrum: d.cepstrum,
        sidebands: d.sidebands,
        indicators: d.indicators,
        impulse_spacing_s,
        residual_moments: d.residual_moments,
        na4_trend: Vec::new(),
        na4_star: f64::NAN,
    }
}

/// Fill the running-baseline NA4 trend and NA4* of conditions in run order:
/// the baseline accumulates over every revolution of every condition so far;
/// NA4* is against the first condition (the healthy run).
pub fn na4_across_runs(conds: &mut [&mut Condition]) {
    let mut running = signal::Na4Baseline::default();
    let mut healthy = signal::Na4Baseline::default();
    if let Some(first) = conds.first() {
        for m in &first.residual_moments {
            healthy.push(*m);
        }
    }
    for c in conds.iter_mut() {
        c.na4_trend = c
            .residual_moments
            .iter()
            .map(|m| running.push(*m))
            .collect();
        c.na4_star = c
            .residual_moments
            .last()
            .map_or(f64::NAN, |m| healthy.na4_star(*m));
    }
}

/// Inertias and bearing masses: from the config, else from the solid bodies
/// (the 3D meshes, which the caller passes), else a ring at the pitch radius.
pub fn run(
    case: &Case,
    bodies: Option<[crate::gear::mass::BodyProps; 2]>,
) -> Result<RunResult, dynamics::DynamicsError> {
    run_with_progress(case, bodies, &|_| {})
}

/// As [`run`], telling `progress` the name of each stage as it starts.
pub fn run_with_progress(
    case: &Case,
    bodies: Option<[crate::gear::mass::BodyProps; 2]>,
    progress: &dyn Fn(&str),
) -> Result<RunResult, dynamics::DynamicsError> {
    progress("mesh stiffness (slice model)");
    let st = stiffness::report(case);
    let d = &case.dynamics;
    let p = &case.pair;
    let rho = case.material.density_kg_m3;
    let ring = |i: usize| {
        let (ro, ri) = (p.gears[i].pitch_radius_m, p.gears[i].bore_radius_m);
        let m = rho * std::f64::consts::PI * (ro * ro - ri * ri) * p.face_width_m;
        (
            crate::gear::mass::disc_inertia_kg_m2(ro, ri, p.face_width_m, rho),
            m,
        )
    };
    let body = |i: usize| match bodies {
        Some(b) => (b[i].polar_inertia_kg_m2, b[i].mass_kg),
        None => ring(i),
    };
    let given_inertia = [d.pinion_inertia_kg_m2, d.gear_inertia_kg_m2];
    let given_mass = [d.pinion_mass_kg, d.gear_mass_kg];
    let inertia = [0, 1].map(|i| given_inertia[i].unwrap_or(body(i).0));
    let mass = [0, 1].map(|i| given_mass[i].unwrap_or(body(i).1));
    let source = match (given_inertia, bodies) {
        ([Some(_), Some(_)], _) => "config",
        (_, Some(_)) => "3D mesh",
        (_, None) => "ring at the pitch radius",
    };
    let tors = Drivetrain::from_case(case, inertia, mass);
    let opts = SolverOptions {
        steps_per_mesh: case.dynamics.steps_per_mesh_period,
        record_revolutions: case.dynamics.record_revolutions,
        solver: case.dynamics.solver,
        ..Default::default()
    };
    // One gap model serves the dynamic tables and the static analysis.
    let gm = (case.model.contact == crate::config::ContactLaw::Loaded).then(|| {
        progress("gaps and loaded contact");
        gap_model(case, &st)
    });
    let gaps = gm.as_ref().map(|gm| gap_tables_of(gm, case, &st));
    let loaded = gaps.as_ref().zip(gm.as_ref()).map(|((h, _), gm)| {
        let f = case.operating.pinion_torque_nm / case.pair.gears[0].base_radius_m;
        let dtheta = case.model.angle_step_rad;
        LoadedStatic {
            gap_limit_m: h.gap_limit_m,
            healthy: stiffness::loaded::static_analysis(
                gm,
                false,
                st.healthy.revolutions,
                dtheta,
                f,
            ),
            faulty: st
                .faulty
                .as_ref()
                .map(|c| stiffness::loaded::static_analysis(gm, true, c.revolutions, dtheta, f)),
        }
    });
    progress("dynamics, healthy");
    let healthy = match &gaps {
        Some((h, _)) => dynamics::simulate(
            &tors,
            &dynamics::LoadedMesh {
                nominal: &st.healthy,
                gaps: h,
            },
            &opts,
        )?,
        None => dynamics::simulate(&tors, &st.healthy, &opts)?,
    };
    let faulty = match &st.faulty {
        Some(c) => {
            progress("dynamics, faulty");
            Some(match gaps.as_ref().and_then(|g| g.1.as_ref()) {
                Some(f) => dynamics::simulate(
                    &tors,
                    &dynamics::LoadedMesh {
                        nominal: c,
                        gaps: f,
                    },
                    &opts,
                )?,
                None => dynamics::simulate(&tors, c, &opts)?,
            })
        }
        None => None,
    };
    progress("spectra and indicators");
    let fm = case
        .pair
        .mesh_frequency_hz(case.operating.pinion_speed_rad_s);
    let fr = case.operating.pinion_speed_rad_s / (2.0 * std::f64::consts::PI);
    let contact_stress_pa = crate::stiffness::iso::nominal_contact_stress_pa(case);
    let mut warnings = Vec::new();
    if contact_stress_pa > crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA {
        warnings.push(format!(
            "torque {:.0} N·m gives an ISO 6336-2 nominal contact stress of {:.0} MPa, {:.1}× the {:.0} MPa a case-hardened steel carries: the teeth would fail; the linear model's figures are formal only",
            case.operating.pinion_torque_nm,
            contact_stress_pa / 1e6,
            contact_stress_pa / crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA,
            crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA / 1e6
        ));
    }
    let runs = std::iter::once(("healthy", &healthy)).chain(faulty.as_ref().map(|r| ("faulty", r)));
    for (label, r) in runs {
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
                gaps.as_ref().map_or(f64::NAN, |g| g.0.gap_limit_m * 1e6),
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
    let mut healthy = analyse("healthy", healthy, case);
    let mut faulty = faulty.map(|r| analyse("faulty", r, case));
    match faulty.as_mut() {
        Some(f) => na4_across_runs(&mut [&mut healthy, f]),
        None => na4_across_runs(&mut [&mut healthy]),
    }
    Ok(RunResult {
        contact_stress_pa,
        warnings,
        healthy,
        faulty,
        stiffness: st,
        drivetrain: tors,
        inertia_source: source,
        mesh_frequency_hz: fm,
        rotation_frequency_hz: fr,
        loaded,
    })
}

/// The gap model of a case: gaps up to `model.gap_reach_factor` times the
/// mean static deflection `F̄ / k̄` at the configured torque.
pub fn gap_model<'a>(case: &Case, st: &'a StiffnessReport) -> stiffness::loaded::GapModel<'a> {
    let f = case.operating.pinion_torque_nm.abs() / case.pair.gears[0].base_radius_m;
    let limit = case.model.gap_reach_factor * f / st.healthy.mean();
    stiffness::loaded::GapModel::new(&st.model, case.modifications.clone(), limit)
        .with_coupling(case.model.slice_coupling_length_m)
}

/// Gap tables of the loaded mesh law, drive and back flanks, healthy (over
/// one revolution) and faulty (over the fault's repeat period), at the
/// stiffness curve's angle step.
pub fn gap_tables(
    case: &Case,
    st: &StiffnessReport,
) -> (
    stiffness::loaded::GapTable,
    Option<stiffness::loaded::GapTable>,
) {
    gap_tables_of(&gap_model(case, st), case, st)
}

/// As [`gap_tables`], from a gap model already built.
fn gap_tables_of(
    gm: &stiffness::loaded::GapModel,
    case: &Case,
    st: &StiffnessReport,
) -> (
    stiffness::loaded::GapTable,
    Option<stiffness::loaded::GapTable>,
) {
    let dtheta = case.model.angle_step_rad;
    let healthy =
        stiffness::loaded::GapTable::build_both(gm, false, st.healthy.revolutions, dtheta);
    let faulty = st
        .faulty
        .as_ref()
        .map(|c| stiffness::loaded::GapTable::build_both(gm, true, c.revolutions, dtheta));
    (healthy, faulty)
}

/// Markdown texts for the recording and the terminal.
pub struct Markdown {
    pub guide: String,
    pub indicators: String,
}

/// The headline table (healthy, faulty, paper) as markdown rows; with the
/// pinion-bearing columns when the model has bearings.
pub fn headline_table(case: &Case, r: &RunResult) -> String {
    use std::fmt::Write;
    let bearing = r.healthy.peaks.max_bearing_velocity_m_s.is_some();
    let mut s = String::from("| | max DTE (mm) | max velocity (mm/s) | max acceleration (mm/s²) |");
    if bearing {
        s += " bearing velocity (mm/s) | bearing acceleration (mm/s²) |\n|---|---|---|---|---|---|\n";
    } else {
        s += "\n|---|---|---|---|\n";
    }
    for c in std::iter::once(&r.healthy).chain(r.faulty.iter()) {
        let p = c.peaks;
        let _ = write!(
            s,
            "| {} (model) | {:.4} | {:.1} | {:.4e} |",
            c.label,
            p.max_dte_m * 1e3,
            p.max_velocity_m_s * 1e3,
            p.max_acceleration_m_s2 * 1e3
        );
        if let (Some(v), Some(a)) = (p.max_bearing_velocity_m_s, p.max_bearing_acceleration_m_s2) {
            let _ = write!(s, " {:.2} | {:.4e} |", v * 1e3, a * 1e3);
        }
        s.push('\n');
    }
    let pad = if bearing { " | |" } else { "" };
    if let Some((d, v, a)) = paper_row(case) {
        let _ = writeln!(s, "| faulty (paper) | {d} | {v} | {a} |{pad}");
        if let Some(f) = &r.faulty {
            let p = f.peaks;
            let _ = writeln!(
                s,
                "| model / paper | {:.2} | {:.3e} | {:.3e} |{pad}",
                p.max_dte_m * 1e3 / d,
                p.max_velocity_m_s * 1e3 / v,
                p.max_acceleration_m_s2 * 1e3 / a
            );
        }
    }
    s
}

type IndicatorRow = (&'static str, fn(&Indicators) -> f64);

/// The indicators in table order, with their display names.
fn indicator_rows() -> Vec<IndicatorRow> {
    vec![
        ("RMS (m/s²)", |i| i.rms),
        ("peak (m/s²)", |i| i.peak),
        ("crest factor", |i| i.crest_factor),
        ("kurtosis", |i| i.kurtosis),
        ("FM0", |i| i.fm0),
        ("FM4", |i| i.fm4),
        ("M6A", |i| i.m6a),
        ("M8A", |i| i.m8a),
        ("NA4", |i| i.na4),
        ("NB4", |i| i.nb4),
        ("energy ratio", |i| i.energy_ratio),
        ("sideband level factor", |i| i.sideband_level_factor),
        ("sideband index (m/s²)", |i| i.sideband_index),
    ]
}

/// The indicators as CSV: `indicator,healthy,faulty`.
pub fn indicator_csv(r: &RunResult) -> String {
    let mut s = String::from("indicator,healthy,faulty\n");
    for (name, f) in indicator_rows() {
        let faulty = r.faulty.as_ref().map_or(f64::NAN, |c| f(&c.indicators));
        s += &format!("\"{name}\",{:e},{:e}\n", f(&r.healthy.indicators), faulty);
    }
    for (name, a, b) in na4_rows(r) {
        s += &format!("\"{name}\",{a:e},{b:e}\n");
    }
    s
}

/// Indicator table (healthy vs faulty) as markdown.
pub fn indicator_table(r: &RunResult) -> String {
    use std::fmt::Write;
    let h = &r.healthy.indicators;
    let rows = indicator_rows();
    let mut s = String::from(
        "| indicator (acceleration, TSA over pinion revolutions) | healthy | faulty | faulty/healthy |\n|---|---|---|---|\n",
    );
    for (name, f) in rows {
        match &r.faulty {
            Some(c) => {
                let (a, b) = (f(h), f(&c.indicators));
                let _ = writeln!(s, "| {name} | {a:.4} | {b:.4} | {:.2} |", b / a);
            }
            None => {
                let _ = writeln!(s, "| {name} | {:.4} | – | – |", f(h));
            }
        }
    }
    for (name, a, b) in na4_rows(r) {
        let _ = writeln!(s, "| {name} | {a:.4} | {b:.4} | {:.2} |", b / a);
    }
    s
}

/// NA4 with the running baseline carried from the healthy run into the
/// faulty one, and NA4* against the healthy baseline: (name, healthy, faulty).
fn na4_rows(r: &RunResult) -> Vec<(&'static str, f64, f64)> {
    let Some(f) = &r.faulty else {
        return Vec::new();
    };
    let last = |c: &Condition| c.na4_trend.last().copied().unwrap_or(f64::NAN);
    vec![
        (
            "NA4, running baseline healthy → faulty",
            last(&r.healthy),
            last(f),
        ),
        ("NA4* (healthy baseline)", r.healthy.na4_star, f.na4_star),
    ]
}

pub fn markdown_summary(case: &Case, r: &RunResult) -> Markdown {
    use std::fmt::Write;
    let p = &case.pair;
    let mut g = String::new();
    let _ = writeln!(g, "# {}\n", case.title);
    let _ = writeln!(
        g,
        "z {}/{}, m_n {:.3} mm, α_n {:.1}°, β {:.4} rad, b {:.1} mm, a {:.4} mm; ε_α {:.3}, ε_β {:.3}. {:.0} rpm, {:.0} N·m. Mesh frequency **{:.1} Hz**, pinion rotation **{:.2} Hz**.\n",
        p.gears[0].teeth,
        p.gears[1].teeth,
        p.normal_module_m * 1e3,
        p.normal_pressure_angle_rad.to_degrees(),
        p.helix_angle_rad,
        p.face_width_m * 1e3,
        p.centre_distance_m * 1e3,
        p.contact_ratio_transverse,
        p.overlap_ratio,
        case.operating.speed_rpm(),
        case.operating.pinion_torque_nm,
        r.mesh_frequency_hz,
        r.rotation_frequency_hz
    );
    for f in &case.faults {
        let _ = writeln!(
            g,
            "Fault **{}**: {:?} on {} tooth {}.\n",
            f.name,
            f.kind,
            f.on.name(),
            f.tooth
        );
    }
    let _ = writeln!(g, "## What to look at\n");
    let _ = writeln!(
        g,
        "1. **Gears**: the broken tooth is red. Scrub the time line: the contact lines (yellow → orange with load) sweep diagonally across the flanks; on the broken tooth they turn red (no load)."
    );
    let _ = match &r.loaded {
        Some(l) => writeln!(
            g,
            "2. **Plane of action**: the lines move from the start (left) to the end of active profile (right), coloured by the static load each slice carries at {:.0} N·m; cyan lines lie outside the grey active zone: extended contact, the next pair touching before SAP and the last one after EAP under load (up to {:.2} mm before and {:.2} mm after, faulty). Where the broken tooth should carry, its neighbours carry in corner contact.",
            case.operating.pinion_torque_nm,
            l.faulty.as_ref().unwrap_or(&l.healthy).extended_m[0] * 1e3,
            l.faulty.as_ref().unwrap_or(&l.healthy).extended_m[1] * 1e3,
        ),
        None => writeln!(
            g,
            "2. **Plane of action**: the lines move from the start (left) to the end of active profile (right); where the broken tooth should carry, its lines are red and the other pair carries everything (nominal-path law: no contact outside the path)."
        ),
    };
    let _ = writeln!(
        g,
        "3. **Stiffness**: once per pinion revolution the faulty curve (red) drops below the single-contact level while the healthy one (green) keeps its mesh-periodic shape (loaded law: the tangent stiffness of the slices in contact at the actual deflection). The load-share tab shows each tooth pair's share of the load (static, at the run torque)."
    );
    if let Some(l) = &r.loaded {
        let f = l.faulty.as_ref();
        let _ = writeln!(
            g,
            "   Static loaded transmission error at {:.0} N·m: healthy max {:.1} µm, faulty max {:.1} µm (the pale lines under the DTE curves); loaded contact ratio {:.3} (ε_γ = {:.3} without load).",
            case.operating.pinion_torque_nm,
            l.healthy.max_lte() * 1e6,
            f.map_or(f64::NAN, |f| f.max_lte() * 1e6),
            l.healthy.loaded_contact_ratio,
            case.pair.contact_ratio_total()
        );
    }
    let _ = writeln!(
        g,
        "4. **Responses**: an impulse every pinion revolution ({:.4} s).",
        1.0 / r.rotation_frequency_hz
    );
    let _ = writeln!(
        g,
        "5. **Spectra**: the mesh harmonics k·f_m with sidebands spaced f_r = {:.2} Hz (order spectrum: order 19 ± 1, 2, …); the envelope spectrum shows f_r and its harmonics.\n",
        r.rotation_frequency_hz
    );
    let _ = writeln!(g, "## Headline figures\n\n{}", headline_table(case, r));
    let _ = writeln!(
        g,
        "The model's DTE is the transverse deflection along the line of action (static part F/k ≈ {:.1} µm); the paper's table is not self-consistent (see the consistency tab) and is not used to tune anything.\n",
        r.healthy.response.static_dte_m * 1e6
    );
    let st = &r.stiffness;
    let _ = writeln!(
        g,
        "## Stiffness\n\nnominal path (slices loaded only on the path of contact): healthy min/mean/max {:.3e} / {:.3e} / {:.3e} N/m; {} slices; ISO 6336 c_γα·b = {:.3e} N/m. With the loaded law the stiffness view shows the tangent stiffness of the slices in contact at the actual deflection, which includes the extended contact and so lies above the nominal minimum.\n",
        st.healthy.min(),
        st.healthy.mean(),
        st.healthy.max(),
        st.slices.slices,
        st.iso.mesh_n_per_m
    );
    for w in st.warnings.iter().chain(&r.warnings) {
        let _ = writeln!(g, "> warning: {w}\n");
    }
    let tr = &r.drivetrain;
    let _ = writeln!(
        g,
        "## Solver\n\n{} model, {} mesh law, {} solver, {} steps per mesh period (dt = {:.3e} s), highest natural frequency {:.0} Hz, m_e = {:.4} kg (inertias from the {}), c_m = {:.1} N·s/m, {} after {:.4} s (revolution-to-revolution DTE change {:.1e}, tolerance {:.0e}).",
        r.healthy.response.model,
        r.healthy.response.contact,
        r.healthy.response.solver,
        r.healthy.response.steps_per_mesh,
        r.healthy.response.dt_s,
        r.healthy.response.natural_frequency_hz,
        tr.equivalent_mass_kg(),
        r.inertia_source,
        r.healthy.response.mesh_damping_n_s_per_m,
        if r.healthy.response.settled {
            "settled"
        } else {
            "not settled"
        },
        r.healthy.response.settle_time_s,
        r.healthy.response.settle_change,
        dynamics::SETTLE_TOLERANCE
    );
    let mut ind = String::from("# Condition indicators\n\n");
    ind += &indicator_table(r);
    if let Some(f) = &r.faulty {
        let _ = writeln!(
            ind,
            "\nMeasured sideband spacing: **{:.2} Hz** (pinion rotation {:.2} Hz). Sideband/carrier ratio around the first three mesh harmonics: healthy {:?}, faulty {:?}.",
            f.sidebands.measured_spacing_hz,
            r.rotation_frequency_hz,
            r.healthy
                .sidebands
                .sideband_ratio
                .iter()
                .map(|v| (v * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>(),
            f.sidebands
                .sideband_ratio
                .iter()
                .map(|v| (v * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        );
    }
    Markdown {
        guide: g,
        indicators: ind,
    }
}
