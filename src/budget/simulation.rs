//! The estimates of the simulation's stages: the measured rates, and the
//! solids, stiffness, gap tables and conditions of a run, a sweep and the
//! `contact` command, each from the case's keys.

use std::f64::consts::PI;

use super::{Estimate, Part};
use crate::config::{Case, ContactLaw};
use crate::dynamics::{Drivetrain, DynamicModel, SolverKind};
use crate::gear::Member;

// Measured rates (release build, see the module comment of `budget`).
/// One slice at one angle of a stiffness curve (`stiffness_revolution_healthy_and_faulty`: 20 ms for 2 × 3600 × 64).
const S_PER_SLICE_ANGLE: f64 = 45e-9;
/// One slice's compliance tables (`stiffness_model_build`: 24 ms for 64 slices).
const S_PER_SLICE_MODEL: f64 = 0.4e-3;
/// One slice of one row of a gap table (`gap_model_and_table_build`: 46 ms for 4 tables × 3600 × 64).
const S_PER_GAP_ROW_SLICE: f64 = 50e-9;
/// One RK4 step of the torsional model with the loaded law (5.3 M steps/s);
/// the single-dof model is about as fast, the 12-component lateral–torsional–axial model 3× slower.
const S_PER_STEP: f64 = 0.19e-6;
/// One slice in contact of one row, evaluated slice by slice
/// (`loaded_force_1000_evaluations/slice_by_slice`: 1.30 µs an evaluation of
/// two rows of about 150 slices of `seed-errors`).
const S_PER_DIRECT_SLICE: f64 = 4.5e-9;
/// One element of a finite-element body, meshed, factored and solved at the
/// 81 contact positions (`stiffness --preset seed-crack`: 6 bodies of
/// 22.0 k elements in 0.55 s on 2 cores, 1.1 core-seconds; taken as 60 µs).
const S_PER_FE_ELEMENT: f64 = 60e-6;
/// Memory of one element while its body is solved (factor, 81 loads and
/// displacements: about 6 kB measured on the seed gear; taken as 10 kB).
const BYTES_PER_FE_ELEMENT: f64 = 10e3;
/// One vertex of a solid, built and integrated for its mass properties.
const S_PER_VERTEX: f64 = 1.0e-6;
/// One sample through the spectra and indicators of one condition (`sweep_point_figures`
/// and the full analysis: about 6 transforms of the record).
const S_PER_SAMPLE_ANALYSIS: f64 = 0.25e-6;

/// Looking one fault up for one slice at one angle (`FaultMap::break_radius`
/// and `crack` filter every fault for each slice evaluation and gap row):
/// a compare of member and tooth. The benchmark `stiffness_1000_faults`
/// (release, 2 cores): a faulty revolution at 64 slices took 875 ms more
/// with 1000 broken teeth than with one (897 against 21.6 ms median), for
/// 2.3e9 checks as `stiffness_fault_checks` counts them (0.38 ns each) and
/// about 0.7e9 the code makes (1.3 ns each, the ratio of
/// `the_stiffness_estimate_covers_the_fault_count`); taken as 2 ns.
const S_PER_FAULT_CHECK: f64 = 2e-9;

/// RK4 steps one Dormand–Prince step of tolerance `rtol` costs, in
/// right-hand-side evaluations over RK4's 4 per grid step: at `rtol` ≥ 1e-5
/// the adaptive solver takes about the grid's steps at 6 evaluations plus
/// rejected ones (3 taken); below, the steps grow as `rtol^-0.75` (the
/// contact's kinks keep the order well below 5: measured on the seed pair,
/// 1e-5 → 1e-7 gave 6× the evaluations, 1e-7 → 1e-9 more than 13×; the
/// exponent 0.75 gives 32× a decade pair, on the upper side of both).
pub fn solver_factor(solver: SolverKind) -> f64 {
    match solver {
        SolverKind::Rk4 => 1.0,
        SolverKind::DormandPrince { rtol } => 3.0 * (1e-5 / rtol).max(1.0).powf(0.75),
    }
}

/// Slices the stiffness model will use (the automatic convergence doubles up to 1024).
fn slices(case: &Case) -> f64 {
    match case.model.slices {
        Some(n) => n as f64,
        // What the convergence typically settles on (the seed pair: 64).
        None if case.pair.helix_angle_rad == 0.0 => 16.0,
        None => 64.0,
    }
}

/// `64` or `auto (about 64)`.
fn slices_text(case: &Case) -> String {
    match case.model.slices {
        Some(n) => n.to_string(),
        None => format!("auto (about {})", slices(case)),
    }
}

/// The keys that set the number of time steps, with their values.
fn dyn_keys(case: &Case) -> String {
    let d = &case.dynamics;
    format!(
        "dynamics.record_revolutions = {}, dynamics.steps_per_mesh_period = {}",
        d.record_revolutions
            .map_or("auto".to_string(), |r| r.to_string()),
        d.steps_per_mesh_period.map_or_else(
            || {
                let kg_mm2 = |v: Option<f64>| v.map_or("from the solid".to_string(), |v| format!("{}", v * 1e6));
                format!(
                    "auto ({:.0}, from dynamics.pinion_inertia_kg_mm2 = {}, dynamics.gear_inertia_kg_mm2 = {} and the mesh stiffness)",
                    steps_per_mesh(case),
                    kg_mm2(d.pinion_inertia_kg_m2),
                    kg_mm2(d.gear_inertia_kg_m2)
                )
            },
            |n| n.to_string()
        )
    )
}

/// Revolutions of the faulty excitation period (the hunting period for gear faults).
fn revolutions(case: &Case) -> f64 {
    crate::stiffness::hunting_revolutions(
        &case.pair,
        &crate::gear::fault::FaultMap::new(&case.faults),
    ) as f64
}

/// Vertices of both solids (the layout of `gear::mesh::build`).
pub fn solids(case: &Case) -> Estimate {
    let res = crate::analysis::mesh_resolution(case);
    let faults = crate::gear::fault::FaultMap::new(&case.faults);
    // The layout's exact count (the extra flank points and layers of the
    // surface faults with it).
    let vertices: f64 = [Member::Pinion, Member::Gear]
        .map(|m| crate::gear::mesh::vertex_count(&case.pair, m, &faults, res) as f64)
        .iter()
        .sum();
    // Position, normal (f32) and tooth index per vertex, two triangles of
    // three u32 per vertex, and the copies the mass integration makes.
    let bytes = vertices * (28.0 + 24.0) * 2.0;
    Estimate {
        parts: vec![Part {
            what: "3D solids (vertices)",
            count: vertices,
            bytes,
            seconds: vertices * S_PER_VERTEX,
            keys: format!(
                "model.mesh_flank_points = {}, model.mesh_axial_layers = {}, {} + {} teeth",
                res.flank_points,
                res.axial_layers,
                case.pair.gears[0].teeth,
                case.pair.gears[1].teeth
            ),
        }],
    }
}

/// Angles of the stiffness curves (healthy revolution, faulty period) and
/// slice × angle evaluations (with the automatic convergence's).
fn stiffness_evaluations(case: &Case) -> (f64, f64) {
    let n = slices(case);
    let per_rev = 2.0 * PI / case.model.angle_step_rad;
    let revs = revolutions(case);
    let faulty = !case.faults.is_empty();
    let angles = per_rev * (1.0 + if faulty { revs } else { 0.0 });
    // The automatic convergence: curves at 8, 16, … slices at a coarse step.
    let coarse = 2.0 * PI / case.model.angle_step_rad.max(0.2f64.to_radians());
    let convergence = if case.model.slices.is_none() {
        coarse * 2.0 * n * if faulty { revs } else { 1.0 }
    } else {
        0.0
    };
    (angles, angles * n + convergence)
}

/// Faults the stiffness curves look up, an upper count: at every angle each
/// slice meets up to ⌈ε_α⌉ pairs (`MeshModel::for_each_slice`: the pairs
/// whose roll position lies on the path of contact, ε_α base pitches long),
/// and each slice in contact scans the fault list up to 5 times (whether
/// there are spalls, the break radius of both teeth, the spall depth under
/// both where there are spalls) and looks its two tooth tables up (one map
/// lookup each, counted as one fault). Counted against the code's own
/// lookups by `the_stiffness_estimate_covers_the_fault_count`.
pub(crate) fn stiffness_fault_checks(case: &Case) -> f64 {
    let pairs = case.pair.contact_ratio_transverse.ceil().max(1.0);
    let faults = case.faults.len() as f64;
    stiffness_evaluations(case).1 * pairs * (5.0 * faults + 2.0)
}

/// Crack faults, each a slice table per slice (at most one per tooth: the
/// first crack listed on a tooth is the one it has).
fn crack_tables(case: &Case) -> f64 {
    let cracks = case
        .faults
        .iter()
        .filter(|f| matches!(f.kind, crate::gear::FaultKind::Crack(_)))
        .count() as f64;
    let teeth = f64::from(case.pair.gears[0].teeth + case.pair.gears[1].teeth);
    cracks.min(teeth) * slices(case)
}

/// The slice model and the healthy and faulty stiffness curves.
pub fn stiffness(case: &Case) -> Estimate {
    let n = slices(case);
    let revs = revolutions(case);
    let (angles, evaluations) = stiffness_evaluations(case);
    // Per angle: total, length, friction share and arm (5), up to 4 pair columns.
    let bytes = angles * 10.0 * 8.0 + n * 64.0 * 1024.0;
    let fault_checks = stiffness_fault_checks(case);
    let mut parts = vec![];
    if case.model.tooth_compliance == crate::config::ToothCompliance::Fe {
        // Elements of a body: about 2700 + 60 z (the loaded tooth graded
        // finely, the others coarser; element size scales with the module):
        // 3230 for the seed pinion (19), 5570 for its gear (48).
        let elements = |z: u32| 2700.0 + 60.0 * f64::from(z);
        let bodies = crate::stiffness::fe_tables::bodies(&case.faults) as f64;
        let per_body = elements(case.pair.gears[0].teeth).max(elements(case.pair.gears[1].teeth));
        parts.push(Part {
            what: "tooth compliance (FE bodies)",
            count: bodies,
            // Bodies are solved in parallel: at most a thread's worth held at once.
            bytes: per_body
                * BYTES_PER_FE_ELEMENT
                * bodies.min(rayon::current_num_threads() as f64),
            seconds: bodies * per_body * S_PER_FE_ELEMENT,
            keys: format!(
                "model.tooth_compliance = \"fe\", {} crack faults ({} bodies)",
                case.faults
                    .iter()
                    .filter(|f| matches!(f.kind, crate::gear::FaultKind::Crack(_)))
                    .count(),
                bodies
            ),
        });
    }
    parts.push(Part {
        what: "stiffness (slice × angle evaluations)",
        count: evaluations,
        bytes,
        seconds: evaluations * S_PER_SLICE_ANGLE
            + (n + crack_tables(case)) * S_PER_SLICE_MODEL
            + fault_checks * S_PER_FAULT_CHECK,
        keys: format!(
            "model.angle_step_deg = {}, model.slices = {}, {revs} revolutions of faults, {} faults",
            case.model.angle_step_rad.to_degrees(),
            slices_text(case),
            case.faults.len()
        ),
    });
    Estimate { parts }
}

/// Gap tables of a case: drive and back flanks, healthy and faulty.
fn tables(case: &Case) -> f64 {
    if case.faults.is_empty() { 2.0 } else { 4.0 }
}

/// Whether the loaded law evaluates slice by slice (`stiffness::slice_rows`):
/// tooth errors on the gear whose merged table over the hunting period would
/// exceed the limit, and the slices of one span within it (as
/// `analysis::gear_error_storage` decides once the slice count is known).
fn slice_by_slice(case: &Case) -> bool {
    let mods = &case.modifications;
    if case.model.contact != ContactLaw::Loaded || !mods.has_tooth_errors(1) {
        return false;
    }
    let t = [case.pair.gears[0].teeth, case.pair.gears[1].teeth];
    let z1 = f64::from(t[0]);
    let span = revolutions(case);
    let periods = mods.repeat_mesh_periods(t, false);
    let revs = crate::gear::fault::lcm(periods, u64::from(t[0]) * span as u64) as f64 / z1;
    let per_rev = 2.0 * PI / case.model.angle_step_rad;
    let in_reach = slices(case) * (case.pair.contact_ratio_total().ceil() + 2.0);
    let limit = crate::analysis::GEAR_ERROR_TABLE_LIMIT_BYTES;
    per_rev * revs * 2.0 * in_reach * 136.0 * tables(case) > limit
        && per_rev * span * in_reach * 32.0 * tables(case) <= limit
}

/// The loaded mesh law's gap tables (drive and back flanks, healthy and faulty).
pub fn gap_tables(case: &Case) -> Estimate {
    if case.model.contact != ContactLaw::Loaded {
        return Estimate::default();
    }
    let n = slices(case);
    let z1 = case.pair.gears[0].teeth as f64;
    let z2 = case.pair.gears[1].teeth as f64;
    let per_rev = 2.0 * PI / case.model.angle_step_rad;
    let per_pitch = per_rev / z1;
    let revs = revolutions(case);
    // Pairs within the gap reach of a row: the pairs in contact and one more on each side.
    let pairs = (case.pair.contact_ratio_total().ceil() + 2.0).min(z1);
    // Rows a fault changes: each pass of a faulty tooth through the reach.
    let passes: f64 = case
        .faults
        .iter()
        .map(|f| match f.on {
            Member::Pinion => revs,
            Member::Gear => revs * z1 / z2,
        })
        .sum();
    let stored = per_pitch * (2.0 + passes * pairs);
    let mut rows = stored.min(per_rev * revs + per_pitch);
    // Tooth-to-tooth errors: every row of the errors' repeat is its own
    // (the gear's only where the analysis keeps them, below its limit).
    let mods = &case.modifications;
    if mods.has_tooth_errors(0) || mods.has_tooth_errors(1) {
        let t = [case.pair.gears[0].teeth, case.pair.gears[1].teeth];
        let error_revs = |m: &crate::stiffness::loaded::Modifications| {
            let periods = m.repeat_mesh_periods(t, false);
            crate::gear::fault::lcm(periods, u64::from(t[0])) as f64 / z1
        };
        let mut r = per_rev * error_revs(mods).max(revs);
        if slice_by_slice(case) {
            // One span of slices, the gear's errors added at each evaluation
            // (32 bytes a slice, counted as breakpoints: the upper side).
            r = per_rev * revs;
        } else if r * 2.0 * n * pairs * 136.0 * tables(case)
            > crate::analysis::GEAR_ERROR_TABLE_LIMIT_BYTES
        {
            let mut pinion_only = mods.clone();
            pinion_only.pitch_errors_m[1].clear();
            pinion_only.profile_errors[1].clear();
            r = per_rev * error_revs(&pinion_only).max(revs);
        }
        rows = rows.max(r);
    }
    // Slices within the reach per row: those in contact (ε_γ pairs), drive
    // and back flanks.
    let in_reach = case.pair.contact_ratio_total().ceil();
    let breakpoints = 2.0 * rows * n * in_reach;
    let computed = 2.0 * (per_rev * revs.min(1.0) + rows) * n * pairs;
    let keys = format!(
        "model.angle_step_deg = {}, model.slices = {}, {} faults",
        case.model.angle_step_rad.to_degrees(),
        slices_text(case),
        case.faults.len()
    );
    let mut parts = vec![Part {
        what: "gap tables (breakpoints)",
        count: breakpoints,
        bytes: breakpoints * 136.0 * 1.5,
        seconds: computed * S_PER_GAP_ROW_SLICE + 0.014 * (per_rev * revs / 3600.0) * n / 64.0,
        keys: keys.clone(),
    }];
    // Every row slice computed looks the fault list up twice (the tooth's
    // profile and its contact), each scan the list's length.
    if !case.faults.is_empty() {
        let checks = computed * 2.0 * case.faults.len() as f64;
        parts.push(Part {
            what: GAP_FAULT_CHECKS,
            count: checks,
            bytes: 0.0,
            seconds: checks * S_PER_FAULT_CHECK,
            keys,
        });
    }
    Estimate { parts }
}

/// The part of [`gap_tables`] that counts the fault lookups.
pub const GAP_FAULT_CHECKS: &str = "gap tables (fault checks)";

/// Steps per mesh period the solver will take (the automatic choice from the
/// highest natural frequency at an upper stiffness, 2.5× the ISO mesh
/// stiffness; inertias from the config or a disc at the pitch radius).
pub fn steps_per_mesh(case: &Case) -> f64 {
    if let Some(n) = case.dynamics.steps_per_mesh_period {
        return n as f64;
    }
    let p = &case.pair;
    let rho = case.material.density_kg_m3;
    let disc = |i: usize| {
        let (ro, ri) = (p.gears[i].pitch_radius_m, p.gears[i].bore_radius_m);
        (
            crate::gear::mass::disc_inertia_kg_m2(ro, ri, p.face_width_m, rho),
            rho * PI * (ro * ro - ri * ri) * p.face_width_m,
        )
    };
    let d = &case.dynamics;
    let inertia = [
        d.pinion_inertia_kg_m2.unwrap_or(disc(0).0),
        d.gear_inertia_kg_m2.unwrap_or(disc(1).0),
    ];
    let mass = [
        d.pinion_mass_kg.unwrap_or(disc(0).1),
        d.gear_mass_kg.unwrap_or(disc(1).1),
    ];
    let t = Drivetrain::from_case(case, inertia, mass);
    let k = 2.5 * crate::stiffness::iso::iso_6336(case).mesh_n_per_m;
    // The solver's own rule, in floating point (the dynamics refuses an
    // absurd inertia with its own reason).
    crate::dynamics::auto_steps_f64(&t, k)
}

/// Recorded revolutions (the default: one second of signal, at least one revolution).
fn recorded_revolutions(case: &Case) -> f64 {
    case.dynamics
        .record_revolutions
        .map_or(
            (case.operating.pinion_speed_rad_s / (2.0 * PI)).ceil(),
            |r| r as f64,
        )
        .max(1.0)
}

/// One condition's dynamics and analysis (run twice by `run`: healthy and faulty).
pub fn condition(case: &Case) -> Estimate {
    let z1 = case.pair.gears[0].teeth as f64;
    let steps_per_rev = steps_per_mesh(case) * z1;
    let samples = steps_per_rev * recorded_revolutions(case);
    // Settling runs at most the solver's cap of pinion revolutions (a run
    // that does not repeat spends all of them): the estimate's upper side.
    // With a repeat period longer than a revolution (a gear fault, errors on
    // both wheels), at least `MIN_SETTLE_PERIODS` of them.
    let t = [case.pair.gears[0].teeth, case.pair.gears[1].teeth];
    let period_revs = crate::gear::fault::lcm(
        crate::gear::fault::FaultMap::new(&case.faults).repeat_mesh_periods(t),
        case.modifications.repeat_mesh_periods(t, true),
    ) as f64
        / z1;
    let settle = steps_per_rev
        * f64::from(crate::dynamics::SolverOptions::default().max_settle_revolutions)
            .max(f64::from(crate::dynamics::MIN_SETTLE_PERIODS) * period_revs);
    let revs = revolutions(case);
    let (components, mut step_cost) = match case.dynamics.model {
        DynamicModel::LateralTorsionalAxial => (14.0, 3.0 * S_PER_STEP),
        _ => (10.0, S_PER_STEP),
    };
    if slice_by_slice(case) {
        // Four evaluations a step, two rows of the slices in contact each.
        let in_contact = slices(case) * case.pair.contact_ratio_total();
        step_cost += 4.0 * 2.0 * in_contact * S_PER_DIRECT_SLICE;
    }
    let solver = solver_factor(case.dynamics.solver);
    // The excitation table (3 stages × 5 values per step of one period) and
    // the response; the analysis' transforms hold a few complex copies.
    let table = steps_per_rev * revs * 3.0 * 5.0 * 8.0;
    Estimate {
        parts: vec![
            Part {
                what: "dynamics (time steps)",
                // In RK4 steps: an adaptive solver's evaluations / 4.
                count: (samples + settle) * solver,
                bytes: table + samples * components * 8.0 + 2.0 * steps_per_rev * 8.0,
                seconds: (samples + settle) * step_cost * solver,
                keys: match case.dynamics.solver {
                    SolverKind::Rk4 => dyn_keys(case),
                    SolverKind::DormandPrince { rtol } => {
                        format!("dynamics.solver_tolerance = {rtol:e}, {}", dyn_keys(case))
                    }
                },
            },
            Part {
                what: "spectra and indicators (samples)",
                count: samples,
                bytes: samples * 16.0 * 6.0,
                seconds: samples * S_PER_SAMPLE_ANALYSIS,
                keys: dyn_keys(case),
            },
        ],
    }
}

/// `gearscope run` (and a recording): solids, stiffness, gaps, both conditions.
pub fn run(case: &Case) -> Estimate {
    let conditions = if case.faults.is_empty() { 1.0 } else { 2.0 };
    let rec = condition(case);
    let samples = rec.parts[1].count;
    let recording = Estimate {
        parts: vec![Part {
            what: "recording (samples logged)",
            count: samples * conditions,
            bytes: samples * conditions * 64.0,
            seconds: 0.0,
            keys: dyn_keys(case),
        }],
    };
    solids(case)
        .and(stiffness(case))
        .and(gap_tables(case))
        .and(rec.times(conditions, true))
        .and(recording)
}

/// One part's estimate of a case.
type EstimateOf = fn(&Case) -> Estimate;

/// A part summed over probes: what, keys, seconds, count, largest bytes.
type Sums = (&'static str, String, f64, f64, f64);

/// A sweep (or one shard) of `points` points, estimated from `probes` (the
/// cases of every point, or of a spread of them: taken one at a time, never
/// held together): the geometry (solids, stiffness) is built once per
/// distinct geometry and the gap tables once per distinct geometry and
/// torque (`analysis::Cache`), the condition once per point; `threads` work
/// at once, and the cache holds `cache_entries` of each. Time is the mean
/// over the probes times the runs; memory the largest of any probe times
/// what is held at once (a bound however the sizes vary along the axes).
pub fn sweep(
    probes: impl IntoIterator<Item = Case>,
    points: usize,
    geometries: usize,
    contacts: usize,
    threads: usize,
    cache_entries: usize,
) -> Estimate {
    let threads = threads.max(1) as f64;
    let parts: [(EstimateOf, usize, bool); 4] = [
        (solids, geometries, false),
        (stiffness, geometries, false),
        (gap_tables, contacts, false),
        (condition, points, true),
    ];
    // Per part of every estimate: (what, keys, sum of seconds, sum of counts, largest bytes).
    let mut acc: Vec<Vec<Sums>> = vec![Vec::new(); parts.len()];
    let mut n = 0usize;
    for case in probes {
        n += 1;
        for (k, (f, _, _)) in parts.iter().enumerate() {
            let e = f(&case);
            if acc[k].is_empty() {
                acc[k] = e
                    .parts
                    .iter()
                    .map(|p| (p.what, p.keys.clone(), 0.0, 0.0, 0.0))
                    .collect();
            }
            for (a, p) in acc[k].iter_mut().zip(&e.parts) {
                a.2 += p.seconds;
                a.3 += p.count;
                a.4 = f64::max(a.4, p.bytes);
            }
        }
    }
    let mut out = Estimate::default();
    if n == 0 {
        return out;
    }
    for (k, (_, runs, per_point)) in parts.iter().enumerate() {
        let held = if *per_point {
            threads
        } else {
            (*runs).min(cache_entries) as f64
        };
        for (what, keys, s, c, b) in acc[k].drain(..) {
            out.parts.push(Part {
                what,
                count: c / n as f64 * *runs as f64,
                bytes: b * held,
                seconds: s / n as f64 * *runs as f64 / threads,
                keys,
            });
        }
    }
    out
}

/// `gearscope contact` at `torques` loads: stiffness, gap tables per load.
pub fn contact(case: &Case, torques: usize) -> Estimate {
    stiffness(case).and(gap_tables(case).times(torques.max(1) as f64, false))
}
