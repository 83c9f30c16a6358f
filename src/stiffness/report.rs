//! The stiffness of a case: the slice count chosen by convergence, the
//! curves healthy and faulty, the spur levels and the ISO 6336 values beside
//! them ([`StiffnessReport`], what the `stiffness` command prints).

use super::{MeshModel, StiffnessCurve, fe_tables, fe_tables_for, iso, pe};
use crate::config::{Material, ModelOptions};
use crate::gear::GearPair;
use crate::gear::fault::FaultMap;

/// Slice-count convergence.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SliceConvergence {
    pub slices: usize,
    /// Largest change of the curve from N/2 to N slices, over the mean stiffness.
    pub max_change: f64,
    /// Change of the mean stiffness from N/2 to N.
    pub mean_change: f64,
    /// (slices, mean stiffness) of every step tried.
    pub history: Vec<(usize, f64, f64)>,
}

/// Relative tolerance of the slice-convergence criterion (max change / mean).
pub const SLICE_TOL: f64 = 0.01;

/// Choose the slice count: double from 8 until the faulty (or healthy) curve
/// changes by less than [`SLICE_TOL`] of its mean from N/2 to N.
pub fn converge_slices(
    pair: &GearPair,
    mat: &Material,
    opts: &ModelOptions,
    faults: &FaultMap,
    fe: Option<&fe_tables::Shared>,
) -> SliceConvergence {
    let rev = 1;
    let mut coarse = opts.to_owned();
    coarse.angle_step_rad = opts.angle_step_rad.max(0.2f64.to_radians());
    let curve = |n: usize| {
        MeshModel::with_tables(pair, mat, &coarse, faults, n, fe.cloned())
            .curve(!faults.is_empty(), rev)
    };
    let mut n = 8;
    let mut prev = curve(n);
    let mut history = vec![(n, prev.mean(), f64::NAN)];
    loop {
        let next = curve(2 * n);
        let mean = next.mean();
        let max_change = prev
            .total_n_per_m
            .iter()
            .zip(&next.total_n_per_m)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / mean;
        let mean_change = (prev.mean() - mean).abs() / mean;
        n *= 2;
        history.push((n, mean, max_change));
        if max_change < SLICE_TOL || n >= 1024 || pair.helix_angle_rad == 0.0 {
            return SliceConvergence {
                slices: n,
                max_change,
                mean_change,
                history,
            };
        }
        prev = next;
    }
}

/// Everything the `stiffness` command reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StiffnessReport {
    /// The converged slice model the curves come from (reused by the dynamics and visuals).
    #[serde(skip)]
    pub model: MeshModel,
    pub slices: SliceConvergence,
    pub quad_panels: usize,
    pub healthy: StiffnessCurve,
    pub faulty: Option<StiffnessCurve>,
    pub iso: iso::IsoStiffness,
    /// Mesh-cycle zero: the pinion angle at which pinion tooth 0 enters mesh.
    pub zero_note: String,
    pub warnings: Vec<String>,
    /// Single- and double-contact levels of the spur pair at full face width
    /// (min and max of the healthy spur curve), N/m.
    pub spur_single_level_n_per_m: f64,
    pub spur_double_level_n_per_m: f64,
    /// How the tooth compliance was computed, in words (the method, and for
    /// the finite elements the bodies, elements and time).
    pub tooth_compliance: String,
}

/// `model`'s tooth-compliance method in words.
pub fn compliance_text(model: &MeshModel, opts: &ModelOptions) -> String {
    match &model.fe {
        Some(fe) => {
            let el: usize = fe.stats.iter().map(|s| s.elements).sum();
            let dof: usize = fe.stats.iter().map(|s| s.dofs).sum();
            format!(
                "finite elements (P2 plane {}, {} bodies, {:.1}k elements, {:.0}k DOF, {} positions each, {:.2} s)",
                match opts.fe_plane {
                    crate::fe::Plane::Stress => "stress",
                    crate::fe::Plane::Strain => "strain",
                },
                fe.stats.len(),
                el as f64 / 1e3,
                dof as f64 / 1e3,
                fe.span.points,
                fe.seconds
            )
        }
        None => format!(
            "potential-energy beam ({}{})",
            match opts.tooth_beam {
                pe::ToothBeam::RealProfile => "real profile",
                pe::ToothBeam::InvoluteFromBaseCircle => "involute from the base circle",
            },
            if opts.fillet_foundation {
                ", Sainsot fillet foundation"
            } else {
                ""
            }
        ),
    }
}

/// Compute the report for a case.
pub fn report(case: &crate::config::Case) -> StiffnessReport {
    let faults = FaultMap::new(&case.faults);
    let mut warnings = Vec::new();
    let fe = fe_tables_for(&case.pair, &case.material, &case.model, &faults).unwrap_or_else(|e| {
        warnings.push(format!(
            "tooth compliance: the finite-element model failed ({e}); the potential-energy beam is used"
        ));
        None
    });
    let conv = match case.model.slices {
        Some(n) => SliceConvergence {
            slices: n,
            max_change: f64::NAN,
            mean_change: f64::NAN,
            history: vec![],
        },
        None => converge_slices(
            &case.pair,
            &case.material,
            &case.model,
            &faults,
            fe.as_ref(),
        ),
    };
    let model = MeshModel::with_tables(
        &case.pair,
        &case.material,
        &case.model,
        &faults,
        conv.slices,
        fe,
    );
    let revs = hunting_revolutions(&case.pair, &faults);
    let healthy = model.curve(false, 1);
    let faulty = (!faults.is_empty()).then(|| model.curve(true, revs));
    if case.model.fillet_foundation && model.fe.is_none() {
        for (name, g) in [
            ("pinion", &case.pair.gears[0]),
            ("gear", &case.pair.gears[1]),
        ] {
            if let Some(w) = pe::sainsot_extrapolated(g) {
                warnings.push(format!(
                    "fillet foundation (Sainsot et al. 2004) extrapolated for the {name}: {w}"
                ));
            }
        }
    }
    // Spur levels at full width: single pair at the pitch point region, double pair.
    let path = case.pair.path_of_contact_m();
    let pbt = case.pair.base_pitch_m;
    let b = case.pair.face_width_m;
    let n = 400;
    let (mut single, mut double) = (f64::INFINITY, 0.0f64);
    for i in 0..n {
        let s = path * i as f64 / n as f64;
        let mut k = model.pair_stiffness_per_width(s) * b;
        let mut pairs = 1;
        for o in [-pbt, pbt] {
            if (0.0..path).contains(&(s + o)) {
                k += model.pair_stiffness_per_width(s + o) * b;
                pairs += 1;
            }
        }
        if pairs == 1 {
            single = single.min(k);
        } else {
            double = double.max(k);
        }
    }
    StiffnessReport {
        slices: conv,
        quad_panels: model.quad_panels,
        healthy,
        faulty,
        iso: iso::iso_6336(case),
        zero_note: format!(
            "θ = 0: pinion tooth 0 enters mesh at its lead face (contact at the start of active profile, roll {:.3} mm from T1)",
            case.pair.roll_start_m * 1e3
        ),
        warnings,
        spur_single_level_n_per_m: single,
        spur_double_level_n_per_m: double,
        tooth_compliance: compliance_text(&model, &case.model),
        model,
    }
}

/// Pinion revolutions after which the fault pattern repeats: 1 for pinion
/// faults, `z2 / gcd(z1, z2)` (the hunting period) when a gear tooth is faulty.
pub fn hunting_revolutions(pair: &GearPair, faults: &FaultMap) -> u32 {
    if !faults.has_gear_faults() {
        return 1;
    }
    let (a, b) = (pair.gears[0].teeth, pair.gears[1].teeth);
    b / (crate::gear::fault::gcd(u64::from(a), u64::from(b)) as u32).max(1)
}
