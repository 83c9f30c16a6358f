//! The recording's guide as markdown (the case, what each view shows, the
//! headline figures, stiffness, solver) and its indicator notes: one helper
//! per section of the text.

use std::fmt::Write;

use super::{Condition, RunResult, headline_table, indicator_table, sig4};
use crate::config::Case;
use crate::{dynamics, signal};

/// Markdown texts for the recording and the terminal.
pub struct Markdown {
    pub guide: String,
    pub indicators: String,
}

/// The guide and the indicator notes of a run (the recording's notes).
pub fn markdown_summary(case: &Case, r: &RunResult) -> Markdown {
    let mut g = String::new();
    intro(&mut g, case, r);
    look_at_mesh(&mut g, case, r);
    look_at_signals(&mut g, case, r);
    figures(&mut g, case, r);
    solver(&mut g, r);
    Markdown {
        guide: g,
        indicators: indicator_notes(r),
    }
}

/// The title, the pair and its operating point, the faults, the accuracy
/// draw and every condition outside the model's validity.
fn intro(g: &mut String, case: &Case, r: &RunResult) {
    let p = &case.pair;
    let _ = writeln!(g, "# {}\n", case.title);
    let _ = writeln!(
        g,
        "z {}/{}, m_n {:.3} mm, α_n {:.1}°, β {:.2}°, b {:.1} mm, a {:.4} mm; ε_α {:.3}, ε_β {:.3}. {:.0} rpm, {:.0} N·m. Mesh frequency **{:.1} Hz**, pinion rotation **{:.2} Hz**.\n",
        p.gears[0].teeth,
        p.gears[1].teeth,
        p.normal_module_m * 1e3,
        p.normal_pressure_angle_rad.to_degrees(),
        p.helix_angle_rad.to_degrees(),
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
        // A fault on every tooth (a worn wheel) names the wheel, not a tooth.
        let place = if f.kind.all_teeth() {
            format!("the {}", f.on.name())
        } else {
            format!("{} tooth {}", f.on.name(), f.tooth)
        };
        let _ = writeln!(g, "Fault **{}**: {} on {place}.\n", f.name, f.kind);
    }
    if let Some(a) = &case.modifications.accuracy {
        let _ = writeln!(g, "{}\n", a.describe());
    }
    for c in std::iter::once(&r.healthy).chain(r.faulty.iter()) {
        if !c.validity.is_empty() {
            let list: Vec<String> = c.validity.iter().map(|l| l.to_string()).collect();
            let _ = writeln!(
                g,
                "**Outside the model's validity ({}): {}.** Its figures are formal, not results.\n",
                c.label,
                list.join("; ")
            );
        }
    }
}

/// "What to look at", items 1-3: the gears, the plane of action and the
/// stiffness (with the static loaded transmission error).
fn look_at_mesh(g: &mut String, case: &Case, r: &RunResult) {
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
        "3. **Stiffness**: once per {} revolution the faulty curve (red) drops below the single-contact level while the healthy one (green) keeps its mesh-periodic shape (loaded law: the tangent stiffness of the slices in contact at the actual deflection). The load-share tab shows each tooth pair's share of the load (static, at the run torque).",
        r.shafts[0].name()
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
}

/// "What to look at", items 4-5: the responses and the spectra.
fn look_at_signals(g: &mut String, case: &Case, r: &RunResult) {
    let (shaft, fr_fault) = (r.shafts[0].name(), r.fault_rotation_frequency_hz);
    let _ = writeln!(
        g,
        "4. **Responses**: an impulse every {shaft} revolution ({:.4} s).",
        1.0 / fr_fault
    );
    let _ = writeln!(
        g,
        "5. **Spectra**: the mesh harmonics k·f_m (f_m = {:.1} Hz) with sidebands spaced at the {shaft} rate f_r = {:.2} Hz: in the order spectrum ({shaft} orders) order {z} ± 1 … {k} and their multiples, the first-order lines at {:.1} and {:.1} Hz; the envelope spectrum shows f_r and its harmonics.\n",
        r.mesh_frequency_hz,
        fr_fault,
        r.mesh_frequency_hz - fr_fault,
        r.mesh_frequency_hz + fr_fault,
        z = case.pair.gears[r.shafts[0].index()].teeth,
        k = signal::MESH_BAND_ORDERS,
    );
}

/// The headline figures, the DTE note, the stiffness and the warnings.
fn figures(g: &mut String, case: &Case, r: &RunResult) {
    let _ = writeln!(g, "## Headline figures\n\n{}", headline_table(case, r));
    let _ = writeln!(
        g,
        "The model's DTE is the transverse deflection along the line of action (static part F/k ≈ {:.1} µm); the paper's table is not self-consistent (see the consistency tab) and is not used to tune anything.\n",
        r.healthy.response.static_dte_m * 1e6
    );
    let st = &r.stiffness;
    let _ = writeln!(
        g,
        "## Stiffness\n\nnominal path (slices loaded only on the path of contact): healthy min/mean/max {} / {} / {} N/µm; {} slices; ISO 6336 c_γα·b = {} N/µm. With the loaded law the stiffness view shows the tangent stiffness of the slices in contact at the actual deflection, which includes the extended contact and so lies above the nominal minimum.\n",
        sig4(st.healthy.min() * 1e-6),
        sig4(st.healthy.mean() * 1e-6),
        sig4(st.healthy.max() * 1e-6),
        st.slices.slices,
        sig4(st.iso.mesh_n_per_m * 1e-6)
    );
    for w in st.warnings.iter().chain(&r.warnings) {
        let _ = writeln!(g, "> warning: {w}\n");
    }
}

/// The solver section: model, law, steps, natural frequency, settling.
fn solver(g: &mut String, r: &RunResult) {
    let tr = &r.drivetrain;
    let l = &r.linear;
    let (f_mean, rpm) = (l.natural_frequency_hz, l.primary_resonance_rpm);
    let _ = writeln!(
        g,
        "## Solver\n\n{} model, {} mesh law, {} solver, {} steps per mesh period (dt = {:.3e} s, chosen from the highest natural frequency at the stiffest instant, {:.0} Hz; linearised at the loaded mean mesh stiffness it is {f_mean:.0} Hz ({:.0}–{:.0} Hz over the mesh cycle; {:.0} Hz at the nominal curve's mean), the primary mesh resonance expected near {rpm:.0} rpm and its superharmonic near {:.0} rpm), m_e = {:.4} kg (inertias from the {}), c_m = {:.1} N·s/m, {} after {:.4} s (revolution-to-revolution DTE change {:.1e}, tolerance {:.0e}).",
        r.healthy.response.model,
        r.healthy.response.contact,
        r.healthy.response.solver,
        r.healthy.response.steps_per_mesh,
        r.healthy.response.dt_s,
        r.healthy.response.natural_frequency_hz,
        l.natural_frequency_range_hz[0],
        l.natural_frequency_range_hz[1],
        l.natural_frequency_nominal_mean_hz,
        l.superharmonic_rpm,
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
}

/// The indicator notes: the tables per shaft and, with a fault, the NA4
/// note and the sidebands.
fn indicator_notes(r: &RunResult) -> String {
    let mut ind = String::from("# Condition indicators\n\n");
    ind += &indicator_table(r);
    if let Some(f) = &r.faulty {
        let ratios = |c: &Condition| {
            c.sidebands
                .sideband_ratio
                .iter()
                .map(|v| sig4(*v))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            ind,
            "\n*NA4, baseline carried*: NA4 with the running baseline carried from the healthy run into the faulty one; *NA4\\**: against the healthy baseline.\n\nMeasured sideband spacing: **{:.2} Hz** ({} rotation {:.2} Hz). Sideband/carrier ratio around the first three mesh harmonics: healthy {}; faulty {}.",
            f.sidebands.measured_spacing_hz,
            r.shafts[0].name(),
            r.fault_rotation_frequency_hz,
            ratios(&r.healthy),
            ratios(f),
        );
    }
    ind
}
