//! The dynamic models, one file each: a model is its [`Dofs`] equations over
//! its state. Adding one: its file here, its [`DynamicModel`] variant in
//! `config/choices.rs` (the spelling a run file uses) and its arms in
//! [`simulate`] and [`natural_frequencies_hz`].

use std::f64::consts::PI;

use super::drive::drive;
use super::excitation::Excitation;
use super::mesh_law::{MeshLaw, Rhs};
use super::{
    Drivetrain, DynamicModel, DynamicsError, MeshExcitation, Response, SolverOptions, SpeedProfile,
};

mod lateral_torsional_axial;
mod single_dof;
mod torsional;

use lateral_torsional_axial::LtaDofs;
use single_dof::SingleDof;
use torsional::TorsionalDofs;

/// A model's equations over an `N`-component state.
pub(crate) trait Dofs<const N: usize> {
    #[inline(always)]
    fn rhs(&self, law: &MeshLaw, t: f64, y: &[f64; N], ex: &Excitation) -> [f64; N] {
        self.rhs_full(law, t, y, ex).dy
    }
    /// The state derivative, the deflection, the mesh force, stiffness and
    /// friction groups it used, and the friction power.
    fn rhs_full(&self, law: &MeshLaw, t: f64, y: &[f64; N], ex: &Excitation) -> Rhs<N>;
    /// Deflection δ (net of the STE) and its rate.
    fn mesh(&self, law: &MeshLaw, t: f64, y: &[f64; N]) -> (f64, f64);
    /// δ̈ from the state derivative `dy`.
    fn mesh_acc(&self, law: &MeshLaw, t: f64, dy: &[f64; N]) -> f64;
    /// Absolute speeds of pinion and gear at time `t` (nominal when the
    /// model has no rotations).
    fn speeds(&self, law: &MeshLaw, t: f64, y: &[f64; N]) -> [f64; 2];
    /// Pinion angle deviation from the nominal `Ω t` that sets the mesh
    /// phase: the pinion's share `m_e r_b1 / I_p` of the relative rotation
    /// `u = r_b1 x1 − r_b2 x2` (its motion about the pair's centre of mass).
    /// The rigid-body rotation is left out: the speed-balanced load torque
    /// holds it at the nominal speed (a speed-controlled drive), and a slow
    /// drift of the free rigid-body mode, an artefact of the constant-torque
    /// idealisation, must not shift the mesh phase.
    fn pinion_deviation(&self, law: &MeshLaw, y: &[f64; N]) -> f64;
    /// Pinion bearing `[y, ẏ, ÿ, z̈]`, if the model has bearings.
    fn bearing(&self, _y: &[f64; N], _dy: &[f64; N]) -> Option<[f64; 4]> {
        None
    }
    /// Whether the model carries the flank friction moments (the mesh law
    /// switches friction off for a model without them).
    fn has_friction(&self) -> bool {
        true
    }
    /// The static state under the mean force `f0` with mesh deflection `d0`.
    fn start(&self, law: &MeshLaw, d0: f64, f0: f64) -> [f64; N];
    /// Typical size of each component for a deflection scale `d` and angular
    /// frequency `wn` (absolute tolerances of the adaptive solver).
    fn scale(&self, law: &MeshLaw, d: f64, wn: f64) -> [f64; N];
}

/// Integrate `model` with its model's equations.
pub(super) fn simulate(
    model: &Drivetrain,
    mesh: &impl MeshExcitation,
    opts: &SolverOptions,
    profile: Option<&SpeedProfile>,
) -> Result<Response, DynamicsError> {
    match model.model {
        DynamicModel::SingleDof => drive(&SingleDof, model, mesh, opts, profile),
        DynamicModel::Torsional => drive(&TorsionalDofs, model, mesh, opts, profile),
        DynamicModel::LateralTorsionalAxial => {
            drive(&LtaDofs::new(model), model, mesh, opts, profile)
        }
    }
}

/// Undamped natural frequencies (Hz, ascending, rigid-body mode left out)
/// of `model` linearised at mesh stiffness `k`.
pub(super) fn natural_frequencies_hz(model: &Drivetrain, k: f64) -> Vec<f64> {
    match model.model {
        // One vibrating coordinate: √(k/m_e).
        DynamicModel::SingleDof | DynamicModel::Torsional => {
            vec![(k / model.equivalent_mass_kg()).sqrt() / (2.0 * PI)]
        }
        DynamicModel::LateralTorsionalAxial => {
            lateral_torsional_axial::natural_frequencies_hz(model, k)
        }
    }
}
