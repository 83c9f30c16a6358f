//! What the mesh gives the dynamic models: the nominal-path excitation
//! (stiffness and friction groups at a pinion angle) and, for the loaded law,
//! the gap table.

use std::f64::consts::PI;

use crate::stiffness::loaded::GapTable;

/// The excitation at one pinion angle, as [`MeshExcitation::at`] gives it.
pub type Excitation = [f64; 5];

/// What the mesh provides at a pinion angle:
/// `[k (N/m), w_a, X1_a (m), w_r, X1_r (m)]`: the stiffness, then the load
/// fraction and load-weighted mean distance from T1 of the slices before the
/// pitch point (approach) and after it (recess).
pub trait MeshExcitation {
    fn at(&self, theta: f64) -> Excitation;
    /// Mean stiffness (for the damping coefficient and the step choice).
    fn mean_stiffness(&self) -> f64;
    fn max_stiffness(&self) -> f64;
    /// Period of the excitation in pinion angle: a whole number of revolutions.
    fn period_rad(&self) -> f64 {
        2.0 * PI
    }
    /// Pinion angle after which the steady response repeats, the span the
    /// settling check compares with the one before ([`Repeating`] sets it):
    /// one pinion revolution unless told otherwise.
    fn settle_period_rad(&self) -> f64 {
        2.0 * PI
    }
    /// The loaded mesh law's gap table, if the mesh has one: the force is then
    /// the sum over the slices in contact at the actual pinion angle
    /// (gear-physics.md §9.4) instead of `k(Ω t) δ`.
    fn gaps(&self) -> Option<&GapTable> {
        None
    }
}

/// The loaded mesh (gear-physics.md §9.4): the nominal stiffness curve (for
/// the damping coefficient and the step choice) and the gap table the force
/// comes from.
pub struct LoadedMesh<'a> {
    pub nominal: &'a crate::stiffness::StiffnessCurve,
    pub gaps: &'a GapTable,
}

impl MeshExcitation for LoadedMesh<'_> {
    fn at(&self, theta: f64) -> Excitation {
        self.nominal.at(theta)
    }
    fn mean_stiffness(&self) -> f64 {
        self.nominal.mean()
    }
    fn max_stiffness(&self) -> f64 {
        self.nominal.max()
    }
    fn period_rad(&self) -> f64 {
        self.gaps.period_rad
    }
    fn gaps(&self) -> Option<&GapTable> {
        Some(self.gaps)
    }
}

impl MeshExcitation for crate::stiffness::StiffnessCurve {
    fn at(&self, theta: f64) -> Excitation {
        crate::stiffness::StiffnessCurve::at(self, theta)
    }
    fn mean_stiffness(&self) -> f64 {
        self.mean()
    }
    fn max_stiffness(&self) -> f64 {
        self.max()
    }
    fn period_rad(&self) -> f64 {
        2.0 * PI * self.revolutions as f64
    }
}

/// A constant or analytic excitation (tests, what-if studies).
pub struct FnExcitation<F: Fn(f64) -> Excitation> {
    pub f: F,
    pub mean: f64,
    pub max: f64,
}

impl<F: Fn(f64) -> Excitation> MeshExcitation for FnExcitation<F> {
    fn at(&self, theta: f64) -> Excitation {
        (self.f)(theta)
    }
    fn mean_stiffness(&self) -> f64 {
        self.mean
    }
    fn max_stiffness(&self) -> f64 {
        self.max
    }
}

/// A mesh excitation with the span its steady response repeats over: a fault
/// on a gear tooth repeats once per gear revolution, `2π z2 / z1` of pinion
/// angle, features on both wheels after the hunting period `lcm(z1, z2)`
/// mesh periods ([`crate::gear::fault::FaultMap::repeat_mesh_periods`]);
/// comparing pinion revolutions would call such a response "not periodic".
pub struct Repeating<'a, M> {
    pub mesh: &'a M,
    /// [`MeshExcitation::settle_period_rad`].
    pub period_rad: f64,
}

impl<M: MeshExcitation> MeshExcitation for Repeating<'_, M> {
    fn at(&self, theta: f64) -> Excitation {
        self.mesh.at(theta)
    }
    fn mean_stiffness(&self) -> f64 {
        self.mesh.mean_stiffness()
    }
    fn max_stiffness(&self) -> f64 {
        self.mesh.max_stiffness()
    }
    fn period_rad(&self) -> f64 {
        self.mesh.period_rad()
    }
    fn settle_period_rad(&self) -> f64 {
        self.period_rad
    }
    fn gaps(&self) -> Option<&GapTable> {
        self.mesh.gaps()
    }
}
