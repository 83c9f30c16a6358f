//! ISO 6336-1:2019 method B tooth stiffness (§9), for comparison with the
//! potential-energy model.
//!
//! `q' = C1 + C2/z_n1 + C3/z_n2 + C4 x1 + C5 x1/z_n1 + C6 x2 + C7 x2/z_n2 + C8 x1² + C9 x2²`
//! (mm·µm/N), `c'_th = 1/q'`, `c' = c'_th C_M C_R C_B cos β (E/E_st)`,
//! `c_γα = c' (0.75 ε_α + 0.25)` (× 0.9 for ε_α < 1.2), with `z_n = z/(cos² β_b cos β)`,
//! C_M = 0.8 (solid-disc correction), C_R = 1 (solid gears),
//! `C_B = [1 + 0.5 (1.2 − h_fP/m_n)] [1 − 0.02 (20° − α_n)]`, E_st = 206 000 N/mm².
//! Coefficients as in gear-physics.md §5.3 (three independent public ports).

use crate::config::Case;

const C: [f64; 9] = [
    0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182,
];

#[derive(Debug, Clone, serde::Serialize)]
pub struct IsoStiffness {
    /// Theoretical single stiffness, N/(mm·µm).
    pub c_th_single: f64,
    /// Single stiffness c', N/(mm·µm).
    pub c_single: f64,
    /// Mesh stiffness c_γα, N/(mm·µm).
    pub c_gamma_alpha: f64,
    /// c' · b, N/m.
    pub single_n_per_m: f64,
    /// c_γα · b, N/m (mean mesh stiffness per ISO).
    pub mesh_n_per_m: f64,
    /// Whether the regression is used outside `x1 ≥ x2`, `−0.5 ≤ x1 + x2 ≤ 2`.
    pub outside_validity: bool,
}

pub fn iso_6336(case: &Case) -> IsoStiffness {
    let p = &case.pair;
    let beta = p.helix_angle_rad;
    let bb = p.base_helix_angle_rad;
    let zn = |z: u32| z as f64 / (bb.cos().powi(2) * beta.cos());
    let (zn1, zn2) = (zn(p.gears[0].teeth), zn(p.gears[1].teeth));
    let (x1, x2) = (p.gears[0].profile_shift, p.gears[1].profile_shift);
    let q = C[0]
        + C[1] / zn1
        + C[2] / zn2
        + C[3] * x1
        + C[4] * x1 / zn1
        + C[5] * x2
        + C[6] * x2 / zn2
        + C[7] * x1 * x1
        + C[8] * x2 * x2;
    let c_th = 1.0 / q;
    let hfp = p.addendum_coefficient + p.tip_clearance_coefficient;
    let cb = (1.0 + 0.5 * (1.2 - hfp))
        * (1.0 - 0.02 * (20.0 - p.normal_pressure_angle_rad.to_degrees()));
    let e_ratio = case.material.youngs_modulus_pa / 206e9;
    let c1 = c_th * 0.8 * 1.0 * cb * beta.cos() * e_ratio;
    let ea = p.contact_ratio_transverse;
    let mut cga = c1 * (0.75 * ea + 0.25);
    if ea < 1.2 {
        cga *= 0.9;
    }
    let b_mm = p.face_width_m * 1e3;
    IsoStiffness {
        c_th_single: c_th,
        c_single: c1,
        c_gamma_alpha: cga,
        single_n_per_m: c1 * b_mm * 1e6,
        mesh_n_per_m: cga * b_mm * 1e6,
        outside_validity: x1 < x2 || !(-0.5..=2.0).contains(&(x1 + x2)),
    }
}

/// Allowable contact stress used for the load warning: σ_H,lim of case-hardened
/// steel, ISO 6336-5 quality MQ (about 1500 MPa).
pub const CONTACT_STRESS_LIMIT_PA: f64 = 1500e6;

/// ISO 6336-2 nominal contact stress `σ_H0 = Z_H Z_E Z_ε Z_β √(F_t (u+1) / (d1 b u))`
/// with `Z_H = √(2 cos β_b / (cos² α_t tan α_wt))`, `Z_E = √(E / (2π (1 − ν²)))`
/// (both gears of one material), `Z_ε = √((4 − ε_α)(1 − ε_β)/3 + ε_β/ε_α)` for
/// ε_β < 1 (else `√(1/ε_α)`), `Z_β = √(cos β)`, `F_t = T1 / r1`. Pa.
pub fn nominal_contact_stress_pa(case: &Case) -> f64 {
    let p = &case.pair;
    let at = p.transverse_pressure_angle_rad;
    let zh = (2.0 * p.base_helix_angle_rad.cos()
        / (at.cos().powi(2) * p.working_pressure_angle_rad.tan()))
    .sqrt();
    let m = &case.material;
    let ze = (m.youngs_modulus_pa / (2.0 * std::f64::consts::PI * (1.0 - m.poisson_ratio.powi(2))))
        .sqrt();
    let (ea, eb) = (p.contact_ratio_transverse, p.overlap_ratio);
    let zeps = if eb < 1.0 {
        ((4.0 - ea) * (1.0 - eb) / 3.0 + eb / ea).sqrt()
    } else {
        (1.0 / ea).sqrt()
    };
    let zb = p.helix_angle_rad.cos().sqrt();
    let r1 = p.gears[0].pitch_radius_m;
    let ft = case.operating.pinion_torque_nm / r1;
    let u = p.ratio();
    zh * ze * zeps * zb * (ft * (u + 1.0) / (2.0 * r1 * p.face_width_m * u)).sqrt()
}
