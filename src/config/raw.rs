//! The run file as written: TOML in engineering units, parsed strictly
//! (`deny_unknown_fields`). Every choice is its domain enum, read through
//! [`Spelling`] so that an unknown spelling is reported by `config` with its
//! key. See `assets/presets/seed.toml` for a commented example.

use serde::{Deserialize, Serialize};

use super::fault::RawFault;
use super::{
    ContactLaw, DynamicModel, FrictionName, Plane, ReliefShape, SolverName, Spelling, ToothBeam,
    ToothCompliance,
};
use crate::gear::Hand;

/// Top level of a run file. See `assets/presets/seed.toml` for a commented example.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// Free text shown in reports.
    pub title: Option<String>,
    pub pair: RawPair,
    pub material: RawMaterial,
    pub operating: RawOperating,
    #[serde(default)]
    pub dynamics: RawDynamics,
    #[serde(default)]
    pub model: RawModel,
    /// Faults, each a `[[fault]]` table.
    #[serde(default, rename = "fault")]
    pub faults: Vec<Spelling<RawFault>>,
    /// Tip relief and lead crowning (they add to the no-load gaps).
    #[serde(default)]
    pub modifications: RawModifications,
    /// Tooth position errors (they add to the no-load gaps).
    #[serde(default)]
    pub errors: RawErrors,
    /// Values a source document states. They are compared with the derived
    /// geometry by `gearscope check` and never used in the computation.
    #[serde(default)]
    pub stated: RawStated,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPair {
    pub pinion_teeth: i64,
    pub gear_teeth: i64,
    pub normal_module_mm: f64,
    pub normal_pressure_angle_deg: f64,
    /// Give exactly one of `helix_angle_rad` and `helix_angle_deg`.
    pub helix_angle_rad: Option<f64>,
    pub helix_angle_deg: Option<f64>,
    /// Hand of the pinion helix: "right" or "left" (the gear has the other hand).
    #[serde(default = "default_hand")]
    pub pinion_hand: Spelling<Hand>,
    pub face_width_mm: f64,
    #[serde(default)]
    pub pinion_profile_shift: f64,
    #[serde(default)]
    pub gear_profile_shift: f64,
    #[serde(default = "default_addendum")]
    pub addendum_coefficient: f64,
    #[serde(default = "default_clearance")]
    pub tip_clearance_coefficient: f64,
    /// Tip radius of the generating rack over the normal module; default: the
    /// largest that fits, `c*/(1 − sin αn)`, capped at 0.38.
    pub cutter_tip_radius_coefficient: Option<f64>,
    /// Operating centre distance; default: the zero-backlash value of the shifts.
    pub centre_distance_mm: Option<f64>,
    pub pinion_bore_radius_mm: f64,
    pub gear_bore_radius_mm: f64,
}

// serde's `default = "…"` functions, one line each.
defaults! {
    default_hand: Spelling<Hand> = Spelling::Known(Hand::Right);
    default_addendum: f64 = 1.0;
    default_clearance: f64 = 0.25;
    default_density: f64 = 7850.0;
    default_mesh_damping: f64 = 0.10;
    default_bearing_damping: f64 = 0.05;
    default_friction: f64 = 0.05;
    default_model: Spelling<DynamicModel> = Spelling::Known(DynamicModel::Torsional);
    default_solver: Spelling<SolverName> = Spelling::Known(SolverName::Rk4);
    default_tolerance: f64 = 1e-9;
    default_friction_model: Spelling<FrictionName> = Spelling::Known(FrictionName::Constant);
    default_viscosity: f64 = 30.0;
    default_roughness: f64 = 0.5;
    default_bearing_stiffness: f64 = 6.56e8;
    default_contact: Spelling<ContactLaw> = Spelling::Known(ContactLaw::Loaded);
    default_gap_reach: f64 = 5.0;
    default_beam: Spelling<ToothBeam> = Spelling::Known(ToothBeam::RealProfile);
    default_compliance: Spelling<ToothCompliance> = Spelling::Known(ToothCompliance::Fe);
    default_plane: Spelling<Plane> = Spelling::Known(Plane::Stress);
    default_angle_step: f64 = 0.1;
    default_flank_points: u32 = 16;
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub youngs_modulus_gpa: f64,
    pub poisson_ratio: f64,
    #[serde(default = "default_density")]
    pub density_kg_m3: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOperating {
    /// Pinion speed.
    pub speed_rpm: f64,
    /// Input torque on the pinion.
    pub torque_nm: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDynamics {
    /// Pinion polar moment of inertia; default: from the 3D mesh and density.
    pub pinion_inertia_kg_mm2: Option<f64>,
    pub gear_inertia_kg_mm2: Option<f64>,
    #[serde(default = "default_mesh_damping")]
    pub mesh_damping_ratio: f64,
    #[serde(default = "default_bearing_damping")]
    pub bearing_damping_ratio: f64,
    /// Coulomb friction coefficient of the flanks (0 switches friction off).
    #[serde(default = "default_friction")]
    pub friction_coefficient: f64,
    /// Mean of the static transmission error (a constant offset of the deflection).
    #[serde(default)]
    pub ste_mean_um: f64,
    /// Amplitudes of the mesh harmonics 1, 2, ... (at most 4) of the static
    /// transmission error, `e(t) = e_0 + Σ e_h sin(2π h f_m t)`; default none.
    #[serde(default)]
    pub ste_harmonics_um: Vec<f64>,
    /// `torsional` (the paper's two rotations), `lateral-torsional-axial` (plus
    /// each gear's bearing motion along the line of action and axially), or
    /// `single-dof` (the relative mesh coordinate only, friction-free).
    #[serde(default = "default_model")]
    pub model: Spelling<DynamicModel>,
    /// `rk4` (fixed step, the default) or `dormand-prince` (adaptive 5(4), a cross-check).
    #[serde(default = "default_solver")]
    pub solver: Spelling<SolverName>,
    /// Relative tolerance of the adaptive solver.
    #[serde(default = "default_tolerance")]
    pub solver_tolerance: f64,
    /// `constant` (μ = friction_coefficient) or `benedict-kelley` (μ from load,
    /// sliding and entraining speeds, oil viscosity and roughness).
    #[serde(default = "default_friction_model")]
    pub friction_model: Spelling<FrictionName>,
    /// Dynamic viscosity of the oil at inlet temperature (Benedict–Kelley).
    #[serde(default = "default_viscosity")]
    pub oil_viscosity_cp: f64,
    /// Average surface roughness S_avg of the flanks (Benedict–Kelley).
    #[serde(default = "default_roughness")]
    pub surface_roughness_um: f64,
    /// Radial bearing stiffness along the line of action, each gear
    /// (lateral-torsional-axial model); default 6.56e8 N/m after Chen & Shao (2011).
    #[serde(default = "default_bearing_stiffness")]
    pub bearing_stiffness_n_per_m: f64,
    /// Axial bearing stiffness, each gear; default as the radial one.
    #[serde(default = "default_bearing_stiffness")]
    pub bearing_axial_stiffness_n_per_m: f64,
    /// Masses carried by the bearings; default: from the 3D mesh and density.
    pub pinion_mass_kg: Option<f64>,
    pub gear_mass_kg: Option<f64>,
    /// Backlash along the transverse line of action; default: the AGMA
    /// minimum normal backlash `(2/3)(0.06 + 0.0005 a + 0.03 m_n)` mm over
    /// cos β_b, plus what the centre distance gives.
    pub backlash_um: Option<f64>,
    /// RK4 steps per mesh period; 0 = choose from the highest natural frequency.
    #[serde(default)]
    pub steps_per_mesh_period: u32,
    /// Pinion revolutions recorded after the transient; 0 = enough for 1 Hz resolution.
    #[serde(default)]
    pub record_revolutions: u32,
}

impl Default for RawDynamics {
    fn default() -> Self {
        RawDynamics {
            pinion_inertia_kg_mm2: None,
            gear_inertia_kg_mm2: None,
            mesh_damping_ratio: default_mesh_damping(),
            bearing_damping_ratio: default_bearing_damping(),
            friction_coefficient: default_friction(),
            ste_mean_um: 0.0,
            ste_harmonics_um: Vec::new(),
            model: default_model(),
            solver: default_solver(),
            solver_tolerance: default_tolerance(),
            friction_model: default_friction_model(),
            oil_viscosity_cp: default_viscosity(),
            surface_roughness_um: default_roughness(),
            bearing_stiffness_n_per_m: default_bearing_stiffness(),
            bearing_axial_stiffness_n_per_m: default_bearing_stiffness(),
            pinion_mass_kg: None,
            gear_mass_kg: None,
            backlash_um: None,
            steps_per_mesh_period: 0,
            record_revolutions: 0,
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    /// Include the fillet-foundation (gear body) compliance of Sainsot et al. (2004).
    #[serde(default = "yes")]
    pub fillet_foundation: bool,
    /// "real_profile": the tooth is a cantilever from the root circle along the
    /// generated profile (trochoidal fillet + involute). "involute_from_base_circle":
    /// the classic cantilever of Yang & Lin / Tian, clamped at the base circle.
    #[serde(default = "default_beam")]
    pub tooth_beam: Spelling<ToothBeam>,
    /// "fe": the tooth compliance of a 2-D finite-element model of each gear
    /// body (cracks as slits, a broken tooth as removed material). "pe": the
    /// potential-energy beam (`tooth_beam`, `fillet_foundation`).
    #[serde(default = "default_compliance")]
    pub tooth_compliance: Spelling<ToothCompliance>,
    /// The finite elements' section: "stress" (σ_zz = 0, a thin slice, what
    /// the beam assumes) or "strain" (ε_zz = 0, a wide face: 5–8 % stiffer
    /// on the seed pinion).
    #[serde(default = "default_plane")]
    pub fe_plane: Spelling<Plane>,
    /// Slices along the face width; 0 = chosen by the convergence criterion.
    #[serde(default)]
    pub slices: u32,
    /// Mesh-angle resolution of the stiffness curve.
    #[serde(default = "default_angle_step")]
    pub angle_step_deg: f64,
    /// Axial layers of the 3D mesh (0 = automatic from the helix).
    #[serde(default)]
    pub mesh_axial_layers: u32,
    /// Points per flank of the 3D mesh.
    #[serde(default = "default_flank_points")]
    pub mesh_flank_points: u32,
    /// Mesh law: "loaded" (contact outside the path through the no-load gaps,
    /// at the actual pinion angle; gear-physics.md §9) or "nominal-path" (the
    /// earlier `k(Ω t) δ`, slices loaded only on the nominal path).
    #[serde(default = "default_contact")]
    pub contact: Spelling<ContactLaw>,
    /// Gaps beyond this many times the mean static deflection are left out
    /// of the loaded law's table (they cannot close).
    #[serde(default = "default_gap_reach")]
    pub gap_reach_factor: f64,
    /// Static loaded contact only: couple the slices of a tooth along the
    /// face width over this length (a Pasternak shear layer, after Ajmi &
    /// Velex 2005); 0 = independent slices. The dynamics keep independent slices.
    #[serde(default)]
    pub slice_coupling_length_mm: f64,
}

/// `[modifications]`: tip relief and lead crowning, µm and mm.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModifications {
    #[serde(default)]
    pub pinion_tip_relief_um: f64,
    /// Roll length along the transverse line of action from the pinion's tip end of the path.
    #[serde(default)]
    pub pinion_tip_relief_length_mm: f64,
    #[serde(default)]
    pub gear_tip_relief_um: f64,
    #[serde(default)]
    pub gear_tip_relief_length_mm: f64,
    /// "linear" or "parabolic".
    pub tip_relief_shape: Option<Spelling<ReliefShape>>,
    /// Lead crowning: the gap added at each face, `C_β (2z/b − 1)²`.
    #[serde(default)]
    pub lead_crowning_um: f64,
}

/// `[errors]`: position error of each tooth along the line of action
/// (index = tooth number; > 0 the tooth lags and the gap opens), µm.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawErrors {
    #[serde(default)]
    pub pinion_pitch_errors_um: Vec<f64>,
    #[serde(default)]
    pub gear_pitch_errors_um: Vec<f64>,
    /// ISO 1328-1:2013 flank tolerance class (1 to 11): both wheels' pitch,
    /// profile and runout errors drawn within it ([`crate::gear::accuracy`]),
    /// added to the errors given here.
    pub iso1328_class: Option<i64>,
    /// Seed of that draw; default 1.
    #[serde(default = "one_seed")]
    pub seed: i64,
    /// Eccentricity of each wheel (its centre off the axis of rotation) and its phase.
    #[serde(default)]
    pub pinion_eccentricity_um: f64,
    #[serde(default)]
    pub pinion_eccentricity_phase_deg: f64,
    #[serde(default)]
    pub gear_eccentricity_um: f64,
    #[serde(default)]
    pub gear_eccentricity_phase_deg: f64,
}

fn one_seed() -> i64 {
    1
}
fn yes() -> bool {
    true
}

impl Default for RawModel {
    fn default() -> Self {
        RawModel {
            fillet_foundation: true,
            tooth_beam: default_beam(),
            tooth_compliance: default_compliance(),
            fe_plane: default_plane(),
            slices: 0,
            angle_step_deg: default_angle_step(),
            mesh_axial_layers: 0,
            mesh_flank_points: default_flank_points(),
            contact: default_contact(),
            gap_reach_factor: default_gap_reach(),
            slice_coupling_length_mm: 0.0,
        }
    }
}

/// Values stated by a source; compared, never used.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStated {
    pub centre_distance_mm: Option<f64>,
    pub pinion_root_radius_mm: Option<f64>,
    pub pinion_base_radius_mm: Option<f64>,
    pub equivalent_mass_kg: Option<f64>,
    pub profile_shift_coefficient: Option<f64>,
    pub pinion_inertia_kg_mm2: Option<f64>,
    pub gear_inertia_kg_mm2: Option<f64>,
}
