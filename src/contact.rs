//! The `contact` command's analysis: static loaded tooth contact over one
//! period (pinion revolution, or the hunting period for a gear fault) for one
//! or several torques, healthy and faulty (gear-physics.md §9.3).

use crate::config::Case;
use crate::stiffness::loaded::{GapModel, StaticAnalysis, static_analysis};
use crate::stiffness::{self, StiffnessReport};

/// Figures of one condition at one load.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LoadFigures {
    pub max_lte_m: f64,
    pub mean_lte_m: f64,
    pub pp_lte_m: f64,
    /// Loaded contact ratio: duration of load-carrying contact of one intact
    /// tooth pair, in angular pitches (ε_γ = ε_α + ε_β with no load).
    pub loaded_contact_ratio: f64,
    pub max_pair_share: f64,
    /// Extended contact reached before the start and after the end of the
    /// window of involute contact (roll along the transverse line of action), m.
    pub extended_before_m: f64,
    pub extended_after_m: f64,
    /// Mean tangent and mean secant mesh stiffness, N/m.
    pub mean_tangent_n_per_m: f64,
    pub mean_secant_n_per_m: f64,
    /// Peak-to-peak unloaded transmission error (from the gaps: modifications, errors), m.
    pub unloaded_te_pp_m: f64,
}

impl LoadFigures {
    fn of(s: &StaticAnalysis) -> LoadFigures {
        let n = s.lte_m.len().max(1) as f64;
        let ute = s.unloaded_te_m.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = ute.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        LoadFigures {
            max_lte_m: s.max_lte(),
            mean_lte_m: s.mean_lte(),
            pp_lte_m: s.pp_lte(),
            loaded_contact_ratio: s.loaded_contact_ratio,
            max_pair_share: s.max_pair_share,
            extended_before_m: s.extended_m[0],
            extended_after_m: s.extended_m[1],
            mean_tangent_n_per_m: s.tangent_n_per_m.iter().sum::<f64>() / n,
            mean_secant_n_per_m: s.secant_n_per_m().iter().sum::<f64>() / n,
            unloaded_te_pp_m: if hi >= lo { hi - lo } else { 0.0 },
        }
    }
}

/// One load.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LoadCase {
    pub torque_nm: f64,
    /// Transverse force along the line of action, `T / r_b1`.
    pub force_n: f64,
    pub healthy: LoadFigures,
    pub faulty: Option<LoadFigures>,
    #[serde(skip)]
    pub curves: [Option<StaticAnalysis>; 2],
}

/// Everything the `contact` command reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ContactReport {
    pub slices: usize,
    pub angle_step_rad: f64,
    /// Gap limit of the tables (the largest torque's reach), m.
    pub gap_limit_m: f64,
    pub loads: Vec<LoadCase>,
    /// Nominal contact ratios for comparison: ε_γ, and the nominal path's
    /// single-pair stiffness reduction F / k.
    pub contact_ratio_total: f64,
}

/// The static analysis for each torque (N·m), healthy and faulty.
pub fn analyse(case: &Case, st: &StiffnessReport, torques_nm: &[f64]) -> ContactReport {
    let rb1 = case.pair.gears[0].base_radius_m;
    let fmax = torques_nm.iter().map(|t| t.abs()).fold(0.0, f64::max) / rb1;
    let limit = case.model.gap_reach_factor * fmax / st.healthy.mean();
    let gm = GapModel::new(&st.model, case.modifications.clone(), limit)
        .with_coupling(case.model.slice_coupling_length_m);
    let dtheta = case.model.angle_step_rad;
    let loads = torques_nm
        .iter()
        .map(|&t| {
            let f = t / rb1;
            let h = static_analysis(&gm, false, st.healthy.revolutions, dtheta, f);
            let fa = st
                .faulty
                .as_ref()
                .map(|c| static_analysis(&gm, true, c.revolutions, dtheta, f));
            LoadCase {
                torque_nm: t,
                force_n: f,
                healthy: LoadFigures::of(&h),
                faulty: fa.as_ref().map(LoadFigures::of),
                curves: [Some(h), fa],
            }
        })
        .collect();
    ContactReport {
        slices: st.model.slices,
        angle_step_rad: dtheta,
        gap_limit_m: gm.gap_limit_m,
        loads,
        contact_ratio_total: case.pair.contact_ratio_total(),
    }
}

/// Compute the stiffness report and the analysis.
pub fn report(case: &Case, torques_nm: &[f64]) -> ContactReport {
    let st = stiffness::report(case);
    analyse(case, &st, torques_nm)
}

/// The report as a markdown table (µm and mm).
pub fn markdown(r: &ContactReport) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "static loaded tooth contact, {} slices, {:.3}° steps, gaps up to {:.1} µm (ε_γ = {:.3} without load)\n\n",
        r.slices,
        r.angle_step_rad.to_degrees(),
        r.gap_limit_m * 1e6,
        r.contact_ratio_total
    );
    s += "| torque (N·m) | condition | LTE max / mean / p-p (µm) | loaded contact ratio | largest pair share | extended contact before SAP / after EAP (mm) | tangent / secant stiffness (N/µm) |\n";
    s += "|---|---|---|---|---|---|---|\n";
    for l in &r.loads {
        for (name, f) in [("healthy", Some(&l.healthy)), ("faulty", l.faulty.as_ref())] {
            let Some(f) = f else { continue };
            let _ = writeln!(
                s,
                "| {:.0} | {name} | {:.2} / {:.2} / {:.2} | {:.3} | {:.3} | {:.3} / {:.3} | {} / {} |",
                l.torque_nm,
                f.max_lte_m * 1e6,
                f.mean_lte_m * 1e6,
                f.pp_lte_m * 1e6,
                f.loaded_contact_ratio,
                f.max_pair_share,
                f.extended_before_m * 1e3,
                f.extended_after_m * 1e3,
                crate::report::sig4(f.mean_tangent_n_per_m * 1e-6),
                crate::report::sig4(f.mean_secant_n_per_m * 1e-6),
            );
        }
    }
    s
}
