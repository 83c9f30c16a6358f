//! The natural frequency a user can trust (issue 28): the drivetrain
//! linearised about the loaded static equilibrium.
//!
//! The torsional mode `f_n = √(k/m_e) / 2π` (each model's own in
//! [`crate::dynamics::Drivetrain::natural_frequencies_hz`]) at the loaded
//! mean tangent stiffness: the stiffness of the slices in contact at the
//! static deflection δ_s under `|T_p| / r_b1` (the gap table's prefix sums,
//! contact beyond the path included), averaged over the mesh cycle, with its
//! least and largest value over the cycle. The time-varying mesh's primary
//! resonance lies where the mesh frequency meets it, its first superharmonic
//! where twice the mesh frequency does (Kahraman & Singh, JSV 142 (1990)
//! 49–75, §4; Özgüven & Houser, JSV 121 (1988) 383–411). For the seed pair
//! at 500 N·m: 6760 Hz (6440–6975 Hz over the cycle), 21 350 rpm, where
//! `gearscope response` finds the peak at 20 950 rpm (1.9 % lower;
//! `tests/response.rs`); the nominal curve's mean, 6289 Hz, is 5.5 % too
//! low, because it leaves out the contact beyond the path that the load
//! closes. The step is chosen from the stiffest instant instead
//! ([`crate::dynamics`]): 7240 Hz.

use super::{Case, Prepared};

/// The linearised natural frequency of a prepared case, and where its
/// resonances are expected.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Linear {
    /// At the loaded mean tangent stiffness at the static deflection, Hz.
    pub natural_frequency_hz: f64,
    /// Its range over the mesh cycle (the least and largest tangent stiffness), Hz.
    pub natural_frequency_range_hz: [f64; 2],
    /// At the nominal stiffness curve's mean, Hz.
    pub natural_frequency_nominal_mean_hz: f64,
    /// Pinion speed at which the mesh frequency equals it, rpm.
    pub primary_resonance_rpm: f64,
    /// Pinion speed at which twice the mesh frequency equals it, rpm.
    pub superharmonic_rpm: f64,
    /// The static deflection the linearisation is taken at, m.
    pub static_deflection_m: f64,
}

/// The linearisation of `p` (the case `case`) at its configured torque. With
/// the nominal-path law there is no contact beyond the path: the curve's
/// mean and range.
pub fn linearise(p: &Prepared, case: &Case) -> Linear {
    let st = &p.geometry.stiffness;
    let z1 = f64::from(st.model.pair.gears[0].teeth);
    let f_of = |k: f64| {
        p.drivetrain
            .natural_frequencies_hz(k)
            .last()
            .copied()
            .unwrap_or(f64::NAN)
    };
    let force = case.operating.pinion_torque_nm.abs() / case.pair.gears[0].base_radius_m;
    let (k, range, d) = match &p.contact {
        Some(c) => {
            let d = c.healthy.static_deflection(0.0, force);
            let (lo, hi) = c.healthy.tangent_stiffness_range_at(d);
            (c.healthy.mean_stiffness_at(d), [lo, hi], d)
        }
        None => (
            st.healthy.mean(),
            [st.healthy.min(), st.healthy.max()],
            force / st.healthy.mean(),
        ),
    };
    let fnat = f_of(k);
    Linear {
        natural_frequency_hz: fnat,
        natural_frequency_range_hz: [f_of(range[0]), f_of(range[1])],
        natural_frequency_nominal_mean_hz: f_of(st.healthy.mean()),
        primary_resonance_rpm: fnat / z1 * 60.0,
        superharmonic_rpm: fnat / z1 * 30.0,
        static_deflection_m: d,
    }
}
