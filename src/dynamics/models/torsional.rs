//! The torsional model: pinion and gear rotations (the seed paper's).

use super::Dofs;
use crate::dynamics::excitation::Excitation;
use crate::dynamics::mesh_law::{MeshLaw, Rhs};

/// `[x1, x2, ẋ1, ẋ2]`: the seed paper's model.
pub(super) struct TorsionalDofs;

impl Dofs<4> for TorsionalDofs {
    #[inline(always)]
    fn rhs_full(&self, law: &MeshLaw, t: f64, y: &[f64; 4], ex: &Excitation) -> Rhs<4> {
        let [e, de, _] = law.ste(t);
        let [rb1, rb2] = law.rb;
        let (d, dd) = (rb1 * y[0] - rb2 * y[1] - e, rb1 * y[2] - rb2 * y[3] - de);
        let (f, k, groups) = law.mesh_force(t, self.pinion_deviation(law, y), d, dd, ex);
        let (m1, m2, p) = law.friction(&groups, self.speeds(law, t, y));
        let [a1, a2] = law.inertial(t);
        let (tp, tg) = law.torques(t);
        Rhs {
            dy: [
                y[2],
                y[3],
                (tp - rb1 * f - m1) * law.inv_i[0] + a1,
                (rb2 * f - tg + m2) * law.inv_i[1] + a2,
            ],
            deflection: (d, dd),
            mesh: (f, k, groups),
            friction_power_w: p,
        }
    }
    #[inline(always)]
    fn mesh(&self, law: &MeshLaw, t: f64, y: &[f64; 4]) -> (f64, f64) {
        let [e, de, _] = law.ste(t);
        let [rb1, rb2] = law.rb;
        (rb1 * y[0] - rb2 * y[1] - e, rb1 * y[2] - rb2 * y[3] - de)
    }
    #[inline(always)]
    fn mesh_acc(&self, law: &MeshLaw, t: f64, dy: &[f64; 4]) -> f64 {
        law.rb[0] * dy[2] - law.rb[1] * dy[3] - law.ste(t)[2]
    }
    #[inline(always)]
    fn speeds(&self, law: &MeshLaw, t: f64, y: &[f64; 4]) -> [f64; 2] {
        let w = law.nominal_speeds(t);
        [w[0] + y[2], w[1] + y[3]]
    }
    #[inline(always)]
    fn pinion_deviation(&self, law: &MeshLaw, y: &[f64; 4]) -> f64 {
        (law.rb[0] * y[0] - law.rb[1] * y[1]) * law.pinion_share
    }
    fn start(&self, law: &MeshLaw, d0: f64, _f0: f64) -> [f64; 4] {
        [(d0 + law.ste(0.0)[0]) / law.rb[0], 0.0, 0.0, 0.0]
    }
    fn scale(&self, law: &MeshLaw, d: f64, wn: f64) -> [f64; 4] {
        let [r1, r2] = law.rb;
        [d / r1, d / r2, d * wn / r1, d * wn / r2]
    }
}
