//! Where the models hold, checked on every condition at run time, so that no
//! figure is taken for more than it is. Each limit is a number with its
//! bound and its reason; a condition that exceeds one carries it in its
//! [`crate::analysis::Condition::validity`], and every output that shows the
//! condition's figures says so (the printed table, the summary JSON, the
//! recording's headline and guide, the sweep rows).
//!
//! The bounds (ARCHITECTURE.md repeats them):
//!
//! * **Corner contact within half a base pitch** of the path's ends
//!   ([`MAX_OUTSIDE_PITCHES`]). The loaded law takes a slice outside the
//!   path as a rigid tip corner touching the other flank, its gap from the
//!   undeformed profiles and each tooth's compliance at its own load point
//!   (the contacted flank down to its form circle, the corner tooth at its
//!   tip: [`crate::stiffness::span`]; gear-physics.md §9.2). Half a base pitch out the corner has rolled
//!   halfway to where the next tooth's involute takes over; there the
//!   deformed profiles, not the rigid ones, decide where the teeth touch,
//!   and an independent rebuild of `seed-heavy` with the same gap tables
//!   stretched to 0.9–1.0 p_bt differs by 16–19 % in DTE (issue 26).
//! * **Deflection within 5 % of the base pitch** ([`MAX_DTE_PITCHES`]): the
//!   gaps, the compliances and the contact positions are those of the
//!   undeformed pair at the actual pinion angle, a small-displacement model
//!   (linear elasticity of the teeth; Timoshenko & Goodier §1). 5 % of the
//!   seed pair's 9.4 mm base pitch is 0.47 mm, three times the default
//!   run's 163 µm.
//! * **Vibration velocity within 20 % of the base-circle speed**
//!   ([`MAX_VELOCITY_SHARE`]): the mesh is evaluated at the rotation the
//!   solver integrates, but the friction's sliding direction, the mesh
//!   damping and the load sharing assume the teeth roll at about the nominal
//!   speed; a vibration velocity near the rolling speed reverses the sliding
//!   and the meshing order, which the model does not follow.
//! * **Periodic response**: a response that did not settle is recorded from
//!   where the solver stopped waiting; its spectra and per-revolution
//!   indicators assume one period.
//! * **Contact stress within the static strength of the flanks**: the ISO
//!   6336-2 nominal contact stress at most [`STATIC_LIFE_FACTOR`] times the
//!   endurance limit [`crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA`]
//!   (ISO 6336-2's life factor Z_NT for static stress of case-hardened
//!   steels, 1.6: 2400 MPa). Above the endurance limit the flanks pit over
//!   their life (the run warns); above the static strength they yield at the
//!   first contact and the elastic model is formal.

use crate::config::Case;
use crate::dynamics::{Peaks, Response};
use crate::stiffness::loaded::{GapModel, SliceGap};

/// Largest corner contact outside the path, in base pitches.
pub const MAX_OUTSIDE_PITCHES: f64 = 0.5;
/// Largest deflection, in base pitches.
pub const MAX_DTE_PITCHES: f64 = 0.05;
/// Largest vibration velocity, as a share of the base-circle speed `ω r_b1`.
pub const MAX_VELOCITY_SHARE: f64 = 0.2;
/// The life factor Z_NT of case-hardened steels for static stress (ISO 6336-2,
/// life factor for contact stress, ≤ 10⁵ load cycles).
pub const STATIC_LIFE_FACTOR: f64 = 1.6;
/// Recorded samples examined for the corner-contact extent beside the
/// neighbourhood of the largest deflection (evenly spread over the record).
const EXTENT_SAMPLES: usize = 512;

/// One exceeded limit: what, its value and bound (in `unit`), and why the
/// model does not hold beyond it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Limit {
    pub what: &'static str,
    pub value: f64,
    pub bound: f64,
    pub unit: &'static str,
    pub why: &'static str,
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {:.3} {} > {:.3} {} ({})",
            self.what, self.value, self.unit, self.bound, self.unit, self.why
        )
    }
}

/// The largest roll distance outside the path (m) of any slice in contact
/// over the record `r` (a condition's response): at each examined sample, the slices of the gap
/// model whose gap is below the deflection. Examined: every sample within
/// two mesh periods of the largest deflection (where the contact reaches
/// farthest), and [`EXTENT_SAMPLES`] spread over the record.
pub fn corner_contact_extent_m(gaps: &GapModel, r: &Response, faulty: bool) -> f64 {
    let n = r.dte_m.len().min(r.pinion_angle_rad.len());
    if n == 0 {
        return 0.0;
    }
    let peak = (0..n)
        .max_by(|&a, &b| r.dte_m[a].total_cmp(&r.dte_m[b]))
        .unwrap_or(0);
    let near = 2 * r.steps_per_mesh as usize;
    let stride = n.div_ceil(EXTENT_SAMPLES).max(1);
    let examined = (peak.saturating_sub(near)..(peak + near).min(n)).chain((0..n).step_by(stride));
    let mut out: Vec<SliceGap> = Vec::new();
    let mut extent = 0.0f64;
    for i in examined {
        let d = r.dte_m[i];
        gaps.slices(r.pinion_angle_rad[i], faulty, &mut out);
        for s in &out {
            if s.gap_m < d {
                extent = extent.max(s.outside_m.abs());
            }
        }
    }
    extent
}

/// The limits a condition exceeds (empty when every limit holds), from its
/// response `r` and its peaks (the analysed [`crate::analysis::Condition`]'s
/// `response` and `peaks`: this module reads no `analysis` type, so the
/// pipeline can call it without an import circle). `gaps` is the loaded
/// law's gap model (`None` for the nominal-path law, which has no corner
/// contact).
pub fn check(
    case: &Case,
    r: &Response,
    peaks: &Peaks,
    gaps: Option<&GapModel>,
    faulty: bool,
) -> Vec<Limit> {
    let pbt = case.pair.base_pitch_m;
    let mut v = Vec::new();
    if let Some(g) = gaps {
        let e = corner_contact_extent_m(g, r, faulty) / pbt;
        if e > MAX_OUTSIDE_PITCHES {
            v.push(Limit {
                what: "corner contact outside the path",
                value: e,
                bound: MAX_OUTSIDE_PITCHES,
                unit: "base pitches",
                why: "rigid-corner gaps and end-of-path stiffness stop describing where deformed teeth touch",
            });
        }
    }
    let d = peaks.max_dte_m / pbt;
    if d > MAX_DTE_PITCHES {
        v.push(Limit {
            what: "max DTE",
            value: d,
            bound: MAX_DTE_PITCHES,
            unit: "base pitches",
            why: "a small-displacement model: gaps and compliances of the undeformed pair",
        });
    }
    let base_speed = case.operating.pinion_speed_rad_s.abs() * case.pair.gears[0].base_radius_m;
    if base_speed > 0.0 {
        let s = peaks.max_velocity_m_s / base_speed;
        if s > MAX_VELOCITY_SHARE {
            v.push(Limit {
                what: "max vibration velocity",
                value: s,
                bound: MAX_VELOCITY_SHARE,
                unit: "of the base-circle speed",
                why: "sliding, damping and load sharing assume the teeth roll at about the nominal speed",
            });
        }
    }
    if !r.settled {
        v.push(Limit {
            what: "revolution-to-revolution DTE change",
            value: r.settle_change,
            bound: crate::dynamics::SETTLE_TOLERANCE,
            unit: "",
            why: "not periodic: spectra and per-revolution indicators assume one period",
        });
    }
    let stress = crate::stiffness::iso::nominal_contact_stress_pa(case);
    let limit = STATIC_LIFE_FACTOR * crate::stiffness::iso::CONTACT_STRESS_LIMIT_PA;
    if stress > limit {
        v.push(Limit {
            what: "ISO 6336-2 nominal contact stress",
            value: stress / 1e6,
            bound: limit / 1e6,
            unit: "MPa",
            why: "beyond the flanks' static strength they yield: the elastic model is formal",
        });
    }
    v
}

/// One line for a table: "valid" or the exceeded limits, shortest form.
pub fn summary(limits: &[Limit]) -> String {
    if limits.is_empty() {
        return "valid".into();
    }
    let parts: Vec<String> = limits
        .iter()
        .map(|l| format!("{} {:.3} > {} {}", l.what, l.value, l.bound, l.unit))
        .collect();
    format!("OUTSIDE THE MODEL: {}", parts.join("; "))
}
