//! Run description: TOML in engineering units, parsed strictly, then validated
//! into a typed [`Case`] in SI units.
//!
//! Once a [`Case`] exists it is valid: nothing downstream re-checks it.
//! Every rejected value gives one [`ConfigError`] that names the key, the
//! value and the allowed range.

use serde::Serialize;

use crate::gear::{FaultSpec, GearPair};

/// `name: Type = value;` → `fn name() -> Type { value }`, for serde's
/// `#[serde(default = "name")]`: the defaults of a section in one table.
macro_rules! defaults {
    ($($name:ident: $t:ty = $v:expr;)*) => {
        $(fn $name() -> $t {
            $v
        })*
    };
}

mod choices;
mod fault;
mod modifications;
mod raw;
mod sections;
mod spelling;

pub use choices::*;
pub use fault::{RawBreakage, RawCrack, RawFault};
pub use modifications::{Modifications, TipRelief};
pub use raw::*;
pub use spelling::{Listed, Spelling, spellings};

/// A configuration value that cannot be used. Displayed as one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The TOML could not be parsed (syntax, unknown key, wrong type, missing key).
    #[error("config: {0}")]
    Parse(String),
    /// A value is outside its allowed range. `key` is the dotted TOML path.
    #[error("config: `{key}` = {value}: {allowed}")]
    Range {
        key: String,
        value: String,
        allowed: String,
    },
    /// A preset name that does not exist.
    #[error("unknown preset `{0}` (known: {1})")]
    UnknownPreset(String, String),
}

/// `s` with its control characters (newlines among them) escaped, so that an
/// error message quoting the user's file stays one line.
pub(crate) fn one_line(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_debug().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// toml's message for `e` (which spans several lines), on one line.
pub(crate) fn toml_message(e: &toml::de::Error) -> String {
    one_line(&e.message().replace('\n', " "))
}

impl ConfigError {
    pub(crate) fn range(key: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        // A value from the file may hold control characters: escape them so
        // the message stays one line.
        let value = one_line(&value.to_string());
        ConfigError::Range {
            key: key.to_string(),
            value,
            allowed: allowed.to_string(),
        }
    }
}

/// Material, SI.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Material {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
}

impl Material {
    /// Shear modulus `G = E / (2(1+ν))`.
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// Operating point, SI.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Operating {
    pub pinion_speed_rad_s: f64,
    pub pinion_torque_nm: f64,
}

impl Operating {
    pub fn speed_rpm(&self) -> f64 {
        rpm_from_rad_s(self.pinion_speed_rad_s)
    }
}

/// Angular speed of `rpm` revolutions per minute, rad/s (2π / 60 per rpm):
/// the one conversion at the config/CLI edge.
pub fn rad_s_from_rpm(rpm: f64) -> f64 {
    rpm * 2.0 * std::f64::consts::PI / 60.0
}

/// Revolutions per minute of an angular speed `w` rad/s.
pub fn rpm_from_rad_s(w: f64) -> f64 {
    w * 60.0 / (2.0 * std::f64::consts::PI)
}

/// Model options.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ModelOptions {
    pub fillet_foundation: bool,
    pub tooth_beam: ToothBeam,
    /// The tooth compliance: finite elements (default) or the beam.
    pub tooth_compliance: ToothCompliance,
    /// The finite elements' section: plane stress (default) or plane strain.
    pub fe_plane: Plane,
    /// `None`: automatic.
    pub slices: Option<usize>,
    pub angle_step_rad: f64,
    pub mesh_axial_layers: Option<usize>,
    pub mesh_flank_points: usize,
    pub contact: ContactLaw,
    pub gap_reach_factor: f64,
    /// Coupling length of the slices in the static loaded contact, m (0: independent).
    pub slice_coupling_length_m: f64,
}

/// Dynamic-model parameters, SI.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DynamicsSpec {
    pub pinion_inertia_kg_m2: Option<f64>,
    pub gear_inertia_kg_m2: Option<f64>,
    pub mesh_damping_ratio: f64,
    pub bearing_damping_ratio: f64,
    pub friction_coefficient: f64,
    pub friction_model: FrictionModel,
    /// Mean of the static transmission error, m.
    pub ste_mean_m: f64,
    /// Amplitudes of the first four mesh harmonics of the STE, m.
    pub ste_harmonics_m: [f64; 4],
    pub model: DynamicModel,
    pub solver: SolverKind,
    /// Radial (along the line of action) and axial bearing stiffness, N/m.
    pub bearing_stiffness_n_per_m: [f64; 2],
    pub pinion_mass_kg: Option<f64>,
    pub gear_mass_kg: Option<f64>,
    pub steps_per_mesh_period: Option<u32>,
    pub record_revolutions: Option<u32>,
    /// Backlash along the transverse line of action, m.
    pub backlash_m: f64,
}

/// A validated run description in SI units.
#[derive(Debug, Clone)]
pub struct Case {
    pub title: String,
    pub pair: GearPair,
    pub material: Material,
    pub operating: Operating,
    pub dynamics: DynamicsSpec,
    pub model: ModelOptions,
    pub faults: Vec<FaultSpec>,
    /// Tip relief, crowning and tooth position errors (they add to the gaps).
    pub modifications: Modifications,
    pub stated: RawStated,
    /// Warnings found while validating (undercut, thin tip, backlash, ...).
    pub warnings: Vec<String>,
    /// The raw file, kept for reports.
    pub raw: RawConfig,
}

/// Largest face width, in normal modules.
pub const MAX_FACE_WIDTH_MODULES: f64 = 100.0;

pub(crate) fn finite(key: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ConfigError::range(key, v, "must be a finite number"))
    }
}

pub(crate) fn in_range(
    key: &str,
    v: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, ConfigError> {
    let v = finite(key, v)?;
    if v < lo || v > hi {
        return Err(ConfigError::range(
            key,
            v,
            &format!("allowed range is [{lo}, {hi}]{unit}"),
        ));
    }
    Ok(v)
}

pub(crate) fn positive(key: &str, v: f64, unit: &str) -> Result<f64, ConfigError> {
    let v = finite(key, v)?;
    if v <= 0.0 {
        return Err(ConfigError::range(key, v, &format!("must be > 0{unit}")));
    }
    Ok(v)
}

impl Case {
    /// Parse and validate a TOML text.
    pub fn from_toml(text: &str) -> Result<Case, ConfigError> {
        let raw: RawConfig = toml::from_str(text).map_err(|e| {
            // toml's message spans several lines; keep one.
            let msg = toml_message(&e);
            let at = e
                .span()
                .map(|s| {
                    let before = &text.as_bytes()[..s.start.min(text.len())];
                    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
                    format!(" (line {line})")
                })
                .unwrap_or_default();
            ConfigError::Parse(format!("{msg}{at}"))
        })?;
        Case::from_raw(raw)
    }

    /// A built-in preset by name (see [`crate::presets`]).
    pub fn from_preset(name: &str) -> Result<Case, ConfigError> {
        let text = crate::presets::get(name).ok_or_else(|| {
            ConfigError::UnknownPreset(name.to_string(), crate::presets::names().join(", "))
        })?;
        Case::from_toml(text)
    }

    /// Validate a parsed file, section by section (see [`sections`]).
    pub fn from_raw(raw: RawConfig) -> Result<Case, ConfigError> {
        let spec = sections::pair(&raw.pair)?;
        let material = sections::material(&raw.material)?;
        let (pair, mut warnings) = sections::geometry(&spec)?;
        let operating = sections::operating(&raw.operating)?;
        let dynamics = sections::dynamics(&raw.dynamics, &pair)?;
        let model = sections::model(&raw.model, &pair)?;
        let modifications = sections::modifications(&raw, &pair)?;
        let faults = (raw.faults.iter().enumerate())
            .map(|(i, f)| fault::fault(i, f, &pair))
            .collect::<Result<Vec<_>, _>>()?;
        let nominal = model.contact == ContactLaw::NominalPath;
        if nominal
            && faults
                .iter()
                .any(|f| matches!(f.kind, crate::gear::FaultKind::Wear(_)))
        {
            warnings.push(
                "a worn profile enters only through the loaded law's gaps: with model.contact = \"nominal-path\" it has no effect".into(),
            );
        }
        if tooth_rim_thin(&pair) {
            warnings.push("a bore radius leaves a rim thinner than 1 module under the root".into());
        }
        Ok(Case {
            title: raw.title.clone().unwrap_or_else(|| "gearscope run".into()),
            pair,
            material,
            operating,
            dynamics,
            model,
            faults,
            modifications,
            stated: raw.stated.clone(),
            warnings,
            raw,
        })
    }

    /// The configured faults (empty slice for a healthy run).
    pub fn healthy(&self) -> Case {
        let mut c = self.clone();
        c.faults.clear();
        c
    }
}

/// AGMA minimum normal backlash `j_bn,min = (2/3)(0.06 + 0.0005 a + 0.03 m_n)`
/// (mm, a and m_n in mm; ANSI/AGMA 2002-B88 and Shigley's *Mechanical
/// Engineering Design*, backlash recommendations), over cos β_b to the
/// transverse line of action, plus the backlash the centre distance gives.
pub fn default_backlash_m(pair: &GearPair) -> f64 {
    let a_mm = pair.centre_distance_m * 1e3;
    let mn_mm = pair.normal_module_m * 1e3;
    let jbn = 2.0 / 3.0 * (0.06 + 0.0005 * a_mm + 0.03 * mn_mm) * 1e-3;
    jbn / pair.base_helix_angle_rad.cos() + pair.backlash_base_m
}

fn tooth_rim_thin(pair: &GearPair) -> bool {
    pair.gears
        .iter()
        .any(|g| g.root_radius_m - g.bore_radius_m < pair.normal_module_m)
}

#[cfg(test)]
mod tests {
    use super::Case;

    /// Every choice in a run file, given a spelling it does not have, gives
    /// the message it gave when the spellings were matched by hand (issue 11:
    /// the texts of 0279ed3, copied here): key, value and every allowed spelling.
    #[test]
    fn an_unknown_spelling_gives_the_same_message_for_every_choice() {
        let seed = crate::presets::get("seed").expect("seed");
        let crack = crate::presets::get("seed-crack").expect("seed-crack");
        let cases = [
            (
                seed,
                "pinion_hand = \"right\"",
                "pinion_hand = \"x\"",
                "`pair.pinion_hand` = \"x\": must be \"right\" or \"left\"",
            ),
            (
                seed,
                "[dynamics]",
                "[dynamics]\nfriction_model = \"x\"",
                "`dynamics.friction_model` = \"x\": allowed: \"constant\", \"benedict-kelley\"",
            ),
            (
                seed,
                "[dynamics]",
                "[dynamics]\nmodel = \"x\"",
                "`dynamics.model` = \"x\": allowed: \"torsional\", \"lateral-torsional-axial\", \"single-dof\"",
            ),
            (
                seed,
                "[dynamics]",
                "[dynamics]\nsolver = \"x\"",
                "`dynamics.solver` = \"x\": allowed: \"rk4\", \"dormand-prince\"",
            ),
            (
                seed,
                "tooth_beam = \"real_profile\"",
                "tooth_beam = \"x\"",
                "`model.tooth_beam` = \"x\": must be \"real_profile\" or \"involute_from_base_circle\"",
            ),
            (
                seed,
                "tooth_beam = \"real_profile\"",
                "tooth_compliance = \"fem\"",
                "`model.tooth_compliance` = \"fem\": must be \"fe\" or \"pe\"",
            ),
            (
                seed,
                "tooth_beam = \"real_profile\"",
                "fe_plane = \"plane_strain\"",
                "`model.fe_plane` = \"plane_strain\": must be \"stress\" or \"strain\"",
            ),
            (
                seed,
                "[model]",
                "[model]\ncontact = \"x\"",
                "`model.contact` = \"x\": must be \"loaded\" or \"nominal-path\"",
            ),
            (
                seed,
                "[[fault]]",
                "[modifications]\ntip_relief_shape = \"x\"\n[[fault]]",
                "`modifications.tip_relief_shape` = \"x\": must be \"linear\" or \"parabolic\"",
            ),
            (
                seed,
                "on = \"pinion\"",
                "on = \"x\"",
                "`fault[0].on` = \"x\": must be \"pinion\" or \"gear\"",
            ),
            (
                seed,
                "kind = \"breakage\"",
                "kind = \"x\"",
                "`fault[0].kind` = \"x\": must be \"breakage\", \"crack\", \"spall\" or \"wear\"",
            ),
            (
                crack,
                "crack_front = \"parabolic\"",
                "crack_front = \"x\"",
                "`fault[0].crack_front` = \"x\": must be \"uniform\", \"linear\" or \"parabolic\"",
            ),
            (
                crack,
                "crack_start = \"critical_section\"",
                "crack_start = \"x\"",
                "`fault[0].crack_start` = \"x\": must be \"critical_section\" or \"involute_start\"",
            ),
        ];
        for (base, from, to, expect) in cases {
            assert!(base.contains(from), "{from}");
            let e = Case::from_toml(&base.replacen(from, to, 1)).expect_err(expect);
            assert_eq!(e.to_string(), format!("config: {expect}"));
        }
    }
}
