//! The single-dof model: the relative mesh coordinate only, friction-free.

use super::Dofs;
use crate::dynamics::excitation::Excitation;
use crate::dynamics::mesh_law::{MeshLaw, Rhs};

/// The relative coordinate `u = r_b1 x1 − r_b2 x2`: `m_e ü = F̄ − F(u − e)`.
pub(super) struct SingleDof;

impl Dofs<2> for SingleDof {
    #[inline(always)]
    fn rhs_full(&self, law: &MeshLaw, t: f64, y: &[f64; 2], ex: &Excitation) -> Rhs<2> {
        let [e, de, _] = law.ste(t);
        let (d, dd) = (y[0] - e, y[1] - de);
        let m = law.mesh_force(t, y[0] * law.pinion_share, d, dd, ex);
        Rhs {
            dy: [
                y[1],
                (law.mean_force(t) - m.0) * law.inv_i[2] + law.relative_inertial(t),
            ],
            deflection: (d, dd),
            mesh: m,
            // Friction-free (`has_friction`): the law's friction is zero.
            friction_power_w: 0.0,
        }
    }
    fn mesh(&self, law: &MeshLaw, t: f64, y: &[f64; 2]) -> (f64, f64) {
        let [e, de, _] = law.ste(t);
        (y[0] - e, y[1] - de)
    }
    fn mesh_acc(&self, law: &MeshLaw, t: f64, dy: &[f64; 2]) -> f64 {
        dy[1] - law.ste(t)[2]
    }
    fn speeds(&self, law: &MeshLaw, t: f64, _y: &[f64; 2]) -> [f64; 2] {
        law.nominal_speeds(t)
    }
    fn pinion_deviation(&self, law: &MeshLaw, y: &[f64; 2]) -> f64 {
        y[0] * law.pinion_share
    }
    fn has_friction(&self) -> bool {
        false
    }
    fn start(&self, law: &MeshLaw, d0: f64, _f0: f64) -> [f64; 2] {
        [d0 + law.ste(0.0)[0], 0.0]
    }
    fn scale(&self, _law: &MeshLaw, d: f64, wn: f64) -> [f64; 2] {
        [d, d * wn]
    }
}
