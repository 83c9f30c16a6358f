//! The lateral–torsional–axial model: the rotations plus each gear's bearing
//! motion along the line of action and axially (Kahraman 1993; module docs of
//! [`crate::dynamics`] for the equations).

use std::f64::consts::PI;

use super::Dofs;
use crate::dynamics::Drivetrain;
use crate::dynamics::excitation::Excitation;
use crate::dynamics::mesh_law::{MeshLaw, Rhs};

/// `[x1, x2, y1, y2, z1, z2]` and their rates.
pub(super) struct LtaDofs {
    tb: f64,
    /// `1 / m` of pinion and gear (a multiplication on the solver's critical path).
    inv_mass: [f64; 2],
    k: [f64; 2],
    /// `[c_y1, c_y2, c_z1, c_z2]`.
    c: [f64; 4],
}

impl LtaDofs {
    /// The bearings of `model` (damping `c = 2 ζ_b √(k m)`).
    pub(super) fn new(model: &Drivetrain) -> LtaDofs {
        let b = &model.bearings;
        let c = b.damping_n_s_per_m();
        LtaDofs {
            tb: model.base_helix_angle_rad.tan(),
            inv_mass: b.masses_kg.map(|m| 1.0 / m),
            k: [b.radial_n_per_m, b.axial_n_per_m],
            c,
        }
    }

    #[inline(always)]
    fn deflection(&self, law: &MeshLaw, t: f64, y: &[f64; 12]) -> (f64, f64) {
        let [e, de, _] = law.ste(t);
        let [rb1, rb2] = law.rb;
        (
            rb1 * y[0] - rb2 * y[1] + y[2] - y[3] + self.tb * (y[4] - y[5]) - e,
            rb1 * y[6] - rb2 * y[7] + y[8] - y[9] + self.tb * (y[10] - y[11]) - de,
        )
    }
}

impl Dofs<12> for LtaDofs {
    #[inline(always)]
    fn rhs_full(&self, law: &MeshLaw, t: f64, y: &[f64; 12], ex: &Excitation) -> Rhs<12> {
        let [rb1, rb2] = law.rb;
        let (d, dd) = self.deflection(law, t, y);
        let (f, k, groups) = law.mesh_force(t, self.pinion_deviation(law, y), d, dd, ex);
        let fa = f * self.tb;
        let (m1, m2, p) = law.friction(&groups, self.speeds(law, t, y));
        let [a1, a2] = law.inertial(t);
        let (tp, tg) = law.torques(t);
        let [ma, mb] = self.inv_mass;
        let [ky, kz] = self.k;
        let c = &self.c;
        Rhs {
            dy: [
                y[6],
                y[7],
                y[8],
                y[9],
                y[10],
                y[11],
                (tp - rb1 * f - m1) * law.inv_i[0] + a1,
                (rb2 * f - tg + m2) * law.inv_i[1] + a2,
                (-f - ky * y[2] - c[0] * y[8]) * ma,
                (f - ky * y[3] - c[1] * y[9]) * mb,
                (-fa - kz * y[4] - c[2] * y[10]) * ma,
                (fa - kz * y[5] - c[3] * y[11]) * mb,
            ],
            deflection: (d, dd),
            mesh: (f, k, groups),
            friction_power_w: p,
        }
    }
    fn mesh(&self, law: &MeshLaw, t: f64, y: &[f64; 12]) -> (f64, f64) {
        self.deflection(law, t, y)
    }
    fn mesh_acc(&self, law: &MeshLaw, t: f64, dy: &[f64; 12]) -> f64 {
        law.rb[0] * dy[6] - law.rb[1] * dy[7] + dy[8] - dy[9] + self.tb * (dy[10] - dy[11])
            - law.ste(t)[2]
    }
    #[inline(always)]
    fn speeds(&self, law: &MeshLaw, t: f64, y: &[f64; 12]) -> [f64; 2] {
        let w = law.nominal_speeds(t);
        [w[0] + y[6], w[1] + y[7]]
    }
    fn pinion_deviation(&self, law: &MeshLaw, y: &[f64; 12]) -> f64 {
        (law.rb[0] * y[0] - law.rb[1] * y[1]) * law.pinion_share
    }
    fn bearing(&self, y: &[f64; 12], dy: &[f64; 12]) -> Option<[f64; 4]> {
        Some([y[2], y[8], dy[8], dy[10]])
    }
    fn start(&self, law: &MeshLaw, d0: f64, f0: f64) -> [f64; 12] {
        let [ky, kz] = self.k;
        let (y1, y2) = (-f0 / ky, f0 / ky);
        let (z1, z2) = (-f0 * self.tb / kz, f0 * self.tb / kz);
        let x1 = (d0 + law.ste(0.0)[0] - (y1 - y2) - self.tb * (z1 - z2)) / law.rb[0];
        [x1, 0.0, y1, y2, z1, z2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    }
    fn scale(&self, law: &MeshLaw, d: f64, wn: f64) -> [f64; 12] {
        let [r1, r2] = law.rb;
        let p = [d / r1, d / r2, d, d, d, d];
        std::array::from_fn(|i| if i < 6 { p[i] } else { p[i - 6] * wn })
    }
}

/// Undamped natural frequencies (Hz, ascending, rigid-body mode left out) of
/// the model linearised at mesh stiffness `k`: the eigenvalues of
/// `M^{-1/2} K M^{-1/2}` with `K = k g gᵀ + diag(bearings)` and `g` the
/// gradient of δ in the coordinates `[x1, x2, y1, y2, z1, z2]`.
pub(super) fn natural_frequencies_hz(model: &Drivetrain, k: f64) -> Vec<f64> {
    let [r1, r2] = model.base_radius_m;
    let tb = model.base_helix_angle_rad.tan();
    let g = [r1, -r2, 1.0, -1.0, tb, -tb];
    let b = &model.bearings;
    let [m1, m2] = b.masses_kg;
    let mass = [
        model.pinion_inertia_kg_m2,
        model.gear_inertia_kg_m2,
        m1,
        m2,
        m1,
        m2,
    ];
    let ground = [
        0.0,
        0.0,
        b.radial_n_per_m,
        b.radial_n_per_m,
        b.axial_n_per_m,
        b.axial_n_per_m,
    ];
    let a = nalgebra::DMatrix::from_fn(6, 6, |i, j| {
        let kij = k * g[i] * g[j] + if i == j { ground[i] } else { 0.0 };
        kij / (mass[i] * mass[j]).sqrt()
    });
    let eig = nalgebra::SymmetricEigen::new(a).eigenvalues;
    let top = eig.iter().copied().fold(0.0, f64::max);
    // The rigid-body rotation is a zero eigenvalue up to rounding.
    let mut f: Vec<f64> = eig
        .iter()
        .filter(|&&l| l > 1e-12 * top)
        .map(|&l| l.sqrt() / (2.0 * PI))
        .collect();
    f.sort_by(f64::total_cmp);
    f
}
