//! The loaded mesh law's gap model of a case, the modifications it takes
//! (the gear's tooth errors merged, slice by slice, or left out above a
//! size), and its gap tables, healthy and faulty.

use super::Case;
use crate::stiffness::{self, StiffnessReport};

/// The gap model of a case: gaps up to `model.gap_reach_factor` times the
/// mean static deflection `F̄ / k̄` at the configured torque.
pub fn gap_model<'a>(case: &Case, st: &'a StiffnessReport) -> stiffness::loaded::GapModel<'a> {
    let f = case.operating.pinion_torque_nm.abs() / case.pair.gears[0].base_radius_m;
    let limit = case.model.gap_reach_factor * f / st.healthy.mean();
    stiffness::loaded::GapModel::new(&st.model, modifications(case, st).0, limit)
        .with_coupling(case.model.slice_coupling_length_m)
}

/// [`gap_model`] on corners tabulated before for the same case
/// ([`super::Contact::corners`]): the run's one tabulation.
pub fn gap_model_on<'a>(
    case: &Case,
    st: &'a StiffnessReport,
    corners: std::sync::Arc<stiffness::loaded::Corners>,
) -> stiffness::loaded::GapModel<'a> {
    stiffness::loaded::GapModel::with_corners(&st.model, modifications(case, st).0, corners)
        .with_coupling(case.model.slice_coupling_length_m)
}

/// Largest gap table (both flanks, healthy and faulty) the gear's
/// tooth-to-tooth errors may cost, merged or slice by slice, bytes.
pub const GEAR_ERROR_TABLE_LIMIT_BYTES: f64 = 256e6;

/// How the gap tables hold the gear's tooth-to-tooth errors.
#[derive(Debug, Clone, PartialEq)]
pub enum GearErrorStorage {
    /// In the merged table (none, or a repeat period short enough).
    Merged,
    /// Slice by slice ([`crate::stiffness::slice_rows`]): the rows of the
    /// span the rest of the mesh repeats in, the gear's errors added at each
    /// evaluation over the hunting period of this many pinion revolutions.
    Direct { period_revs: u32 },
    /// Left out of the gaps, with the reason: even the slices of one span
    /// would exceed [`GEAR_ERROR_TABLE_LIMIT_BYTES`].
    LeftOut(String),
}

/// Where the gear's tooth-to-tooth errors go.
///
/// They make the mesh repeat only after `z2 / gcd(z1, z2)` pinion
/// revolutions (with the pinion's, the hunting period): 48 for the seed
/// pair. A merged table of that span (every row its own) would hold several
/// GB; above [`GEAR_ERROR_TABLE_LIMIT_BYTES`] the tables store the slices of
/// the span the rest repeats in instead (a pinion revolution without faults,
/// the faulty wheel's with them) and add the gear's errors at each
/// evaluation. Only where those too exceed the limit (a gear fault with the
/// gear's errors: 48 revolutions of slices) are they left out, with a note
/// (its eccentricity, a transmission error, is kept).
pub fn gear_error_storage(case: &Case, st: &StiffnessReport) -> GearErrorStorage {
    let mods = &case.modifications;
    if !mods.has_tooth_errors(1) {
        return GearErrorStorage::Merged;
    }
    let p = &case.pair;
    let z1 = u64::from(p.gears[0].teeth);
    let periods = mods.repeat_mesh_periods(teeth(case), false);
    // The longest span of the conditions (the faulty wheel's revolutions).
    let span = st
        .faulty
        .as_ref()
        .map_or(1, |c| c.revolutions)
        .max(st.healthy.revolutions)
        .max(1);
    let revs = crate::gear::fault::lcm(periods, z1 * u64::from(span)) / z1;
    let per_pitch = (2.0 * std::f64::consts::PI / z1 as f64 / case.model.angle_step_rad)
        .round()
        .max(1.0);
    let rows = |r: u64| per_pitch * (z1 * r) as f64;
    // A stored interval merges two rows of every slice within reach (136
    // bytes a breakpoint); a direct row holds each slice once (32 bytes).
    let reach = p.contact_ratio_total().ceil() + 2.0;
    let slices = st.model.slices as f64 * reach;
    let tables = if case.faults.is_empty() { 2.0 } else { 4.0 };
    let merged = rows(revs) * 2.0 * slices * 136.0 * tables;
    if merged <= GEAR_ERROR_TABLE_LIMIT_BYTES {
        return GearErrorStorage::Merged;
    }
    let direct = rows(u64::from(span)) * slices * 32.0 * tables;
    let period_revs = u32::try_from(revs).unwrap_or(u32::MAX);
    if direct <= GEAR_ERROR_TABLE_LIMIT_BYTES {
        return GearErrorStorage::Direct { period_revs };
    }
    GearErrorStorage::LeftOut(format!(
        "the gear's tooth-to-tooth errors (pitch, profile) are left out of the gaps: with them the mesh repeats only after {revs} pinion revolutions, and even the slices of {span} revolutions (the faulty wheel's) would take about {:.1} GB (limit {:.0} MB); the pinion's errors and both eccentricities are kept",
        direct / 1e9,
        GEAR_ERROR_TABLE_LIMIT_BYTES / 1e6
    ))
}

/// The modifications the gaps take, and why they differ from the case's:
/// the gear's tooth-to-tooth errors left out where
/// [`gear_error_storage`] says so.
pub fn modifications(
    case: &Case,
    st: &StiffnessReport,
) -> (stiffness::loaded::Modifications, Option<String>) {
    let mut mods = case.modifications.clone();
    match gear_error_storage(case, st) {
        GearErrorStorage::LeftOut(note) => {
            mods.pitch_errors_m[1].clear();
            mods.profile_errors[1].clear();
            (mods, Some(note))
        }
        _ => (mods, None),
    }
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
pub(super) fn gap_tables_of(
    gm: &stiffness::loaded::GapModel,
    case: &Case,
    st: &StiffnessReport,
) -> (
    stiffness::loaded::GapTable,
    Option<stiffness::loaded::GapTable>,
) {
    let dtheta = case.model.angle_step_rad;
    // Whole pinion revolutions covering the errors' repeat (and the faults').
    let z1 = u64::from(case.pair.gears[0].teeth);
    let errors = gm.mods.repeat_mesh_periods(teeth(case), false);
    let revs = |revolutions: u32| {
        let periods = crate::gear::fault::lcm(u64::from(revolutions) * z1, errors);
        u32::try_from(crate::gear::fault::lcm(periods, z1) / z1).unwrap_or(u32::MAX)
    };
    // Slice by slice over the hunting period where a merged table would not fit.
    let direct = matches!(
        gear_error_storage(case, st),
        GearErrorStorage::Direct { .. }
    ) && gm.mods.has_tooth_errors(1);
    let build = |faulty: bool, revolutions: u32| {
        if direct {
            stiffness::loaded::GapTable::build_direct_both(
                gm,
                faulty,
                revolutions,
                revs(revolutions),
                dtheta,
            )
        } else {
            stiffness::loaded::GapTable::build_both(gm, faulty, revs(revolutions), dtheta)
        }
    };
    let healthy = build(false, st.healthy.revolutions);
    let faulty = st.faulty.as_ref().map(|c| build(true, c.revolutions));
    (healthy, faulty)
}

/// The tooth counts `[z1, z2]` of a case.
pub(super) fn teeth(case: &Case) -> [u32; 2] {
    [case.pair.gears[0].teeth, case.pair.gears[1].teeth]
}
