//! The choices a run file makes among the models (`model.*`, `dynamics.*`,
//! `modifications.tip_relief_shape` keys), each a domain enum whose spelling
//! in the file comes from its serde derive (read through
//! [`super::Spelling`]). They live with the configuration, the bottom of the
//! import graph; the modules whose physics they choose re-export them at
//! their old paths ([`crate::dynamics`], [`crate::stiffness::loaded`],
//! [`crate::stiffness::pe`], [`crate::fe`]) and own the behaviour.

/// Flank friction coefficient law.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum FrictionModel {
    /// μ = `friction_coefficient` everywhere.
    Constant,
    /// Benedict & Kelley (1961), SI form (gear-physics.md §7).
    BenedictKelley {
        viscosity_cp: f64,
        roughness_factor: f64,
    },
}

/// The friction law as a run file names it (`dynamics.friction_model`:
/// `"constant"`, `"benedict-kelley"`); the parameters of
/// [`FrictionModel::BenedictKelley`] are other keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionName {
    Constant,
    BenedictKelley,
}

/// Degrees of freedom of the dynamic model (`dynamics.model`: `"torsional"`,
/// `"lateral-torsional-axial"`, `"single-dof"`; an error lists them in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "kebab-case"))]
pub enum DynamicModel {
    /// Pinion and gear rotations (the seed paper's model).
    Torsional,
    /// Rotations plus each gear's bearing motion along the line of action and axially.
    LateralTorsionalAxial,
    /// The relative coordinate along the line of action only (no friction).
    SingleDof,
}

impl DynamicModel {
    pub fn name(self) -> &'static str {
        match self {
            DynamicModel::SingleDof => "single-dof",
            DynamicModel::Torsional => "torsional",
            DynamicModel::LateralTorsionalAxial => "lateral-torsional-axial",
        }
    }
}

/// Time integrator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum SolverKind {
    /// Classical fixed-step Runge–Kutta 4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with this relative tolerance.
    DormandPrince { rtol: f64 },
}

/// The time integrator as a run file names it (`dynamics.solver`: `"rk4"`,
/// `"dormand-prince"`); the tolerance of [`SolverKind::DormandPrince`] is
/// another key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverName {
    Rk4,
    DormandPrince,
}

/// Mesh law of the dynamic model (`model.contact`: `"loaded"`, `"nominal-path"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "kebab-case"))]
pub enum ContactLaw {
    /// Slices touch outside the path through their no-load gaps; the mesh is
    /// evaluated at the actual pinion angle (gear-physics.md §9).
    Loaded,
    /// `F = (k(Ω t) δ + c_m δ̇)⁺`: slices carry load only on the nominal path.
    NominalPath,
}

impl ContactLaw {
    pub fn name(self) -> &'static str {
        match self {
            ContactLaw::Loaded => "loaded",
            ContactLaw::NominalPath => "nominal-path",
        }
    }
}

/// Tooth-beam model of the potential-energy method (`model.tooth_beam`:
/// `"real_profile"`, `"involute_from_base_circle"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "snake_case"))]
pub enum ToothBeam {
    /// Cantilever from the root circle along the generated profile.
    RealProfile,
    /// Involute cantilever clamped at the base circle (Yang & Lin 1987; Tian 2004).
    InvoluteFromBaseCircle,
}

/// Where the tooth compliance comes from (`model.tooth_compliance`: `"fe"`,
/// `"pe"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all(deserialize = "lowercase"))]
pub enum ToothCompliance {
    /// The finite-element model of each gear body ([`crate::fe`]): bending,
    /// shear, compression, the fillet and the body, and a crack as a slit.
    Fe,
    /// The potential-energy beam of [`crate::stiffness::pe`] ([`crate::stiffness::pe::ToothModel`]): bending,
    /// shear and compression terms, the Sainsot fillet foundation.
    Pe,
}

/// The constitutive assumption of the 2-D section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Plane {
    /// `σ_zz = 0` (a thin slice; the assumption of the potential-energy beams,
    /// which use E in bending).
    #[default]
    Stress,
    /// `ε_zz = 0` (a wide face).
    Strain,
}

/// Shape of the tip relief.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReliefShape {
    Linear,
    Parabolic,
}
