//! One conversion per section of the run file, from the raw TOML values to
//! the SI parameters of the physics. Each names the key of every value it
//! refuses (see [`ConfigError::range`]).

use super::raw::{RawConfig, RawDynamics, RawMaterial, RawModel, RawOperating, RawPair};
use super::spelling::Listed;
use super::{
    ConfigError, DynamicModel, DynamicsSpec, FrictionModel, FrictionName, MAX_FACE_WIDTH_MODULES,
    Material, ModelOptions, Modifications, Operating, ReliefShape, SolverKind, SolverName,
    TipRelief, default_backlash_m, in_range, positive,
};
use crate::gear::{GearPair, GearPairSpec, GeometryError, Member};

/// `[pair]`: the normal-plane data, before the geometry is derived.
pub(super) fn pair(p: &RawPair) -> Result<GearPairSpec, ConfigError> {
    let teeth = teeth(p)?;
    let mn = positive("pair.normal_module_mm", p.normal_module_mm, " mm")? * 1e-3;
    let alpha_n = in_range(
        "pair.normal_pressure_angle_deg",
        p.normal_pressure_angle_deg,
        10.0,
        35.0,
        " deg",
    )?
    .to_radians();
    let helix_angle_rad = helix(p)?;
    let hand = p.pinion_hand.get("pair.pinion_hand", Listed::MustBe)?;
    let b = positive("pair.face_width_mm", p.face_width_mm, " mm")? * 1e-3;
    // Wide-faced gears reach about 40 modules; beyond 100 the pair is not
    // a gear and the slices, meshes and run time grow without use.
    if b > MAX_FACE_WIDTH_MODULES * mn {
        return Err(ConfigError::range(
            "pair.face_width_mm",
            p.face_width_mm,
            &format!(
                "allowed range is (0, {:.1}] mm: at most {MAX_FACE_WIDTH_MODULES} normal modules (wide-faced gears reach about 40)",
                MAX_FACE_WIDTH_MODULES * mn * 1e3
            ),
        ));
    }
    let shift = [
        in_range(
            "pair.pinion_profile_shift",
            p.pinion_profile_shift,
            -1.0,
            1.5,
            "",
        )?,
        in_range(
            "pair.gear_profile_shift",
            p.gear_profile_shift,
            -1.5,
            1.5,
            "",
        )?,
    ];
    let [ha, c, rho] = rack(p, alpha_n)?;
    let centre = match p.centre_distance_mm {
        Some(a) => Some(positive("pair.centre_distance_mm", a, " mm")? * 1e-3),
        None => None,
    };
    let bore1 = positive("pair.pinion_bore_radius_mm", p.pinion_bore_radius_mm, " mm")? * 1e-3;
    let bore2 = positive("pair.gear_bore_radius_mm", p.gear_bore_radius_mm, " mm")? * 1e-3;
    Ok(GearPairSpec {
        teeth,
        normal_module_m: mn,
        normal_pressure_angle_rad: alpha_n,
        helix_angle_rad,
        hand,
        face_width_m: b,
        profile_shift: shift,
        addendum_coefficient: ha,
        tip_clearance_coefficient: c,
        cutter_tip_radius_coefficient: rho,
        centre_distance_m: centre,
        bore_radius_m: [bore1, bore2],
    })
}

/// `pair.pinion_teeth`, `pair.gear_teeth`: the pinion is the smaller gear.
fn teeth(p: &RawPair) -> Result<[u32; 2], ConfigError> {
    let (z1, z2) = (p.pinion_teeth, p.gear_teeth);
    if !(7..=400).contains(&z1) {
        return Err(ConfigError::range(
            "pair.pinion_teeth",
            z1,
            "allowed range is [7, 400] teeth",
        ));
    }
    if !(7..=1000).contains(&z2) {
        return Err(ConfigError::range(
            "pair.gear_teeth",
            z2,
            "allowed range is [7, 1000] teeth",
        ));
    }
    if z2 < z1 {
        return Err(ConfigError::range(
            "pair.gear_teeth",
            z2,
            &format!("must be >= pair.pinion_teeth = {z1} (the pinion is the smaller gear)"),
        ));
    }
    Ok([z1 as u32, z2 as u32])
}

/// The helix angle, from exactly one of `pair.helix_angle_rad` and `pair.helix_angle_deg`.
fn helix(p: &RawPair) -> Result<f64, ConfigError> {
    match (p.helix_angle_rad, p.helix_angle_deg) {
        (Some(_), Some(_)) => Err(ConfigError::range(
            "pair.helix_angle_deg",
            "given twice",
            "give either pair.helix_angle_rad or pair.helix_angle_deg, not both",
        )),
        (Some(r), None) => in_range("pair.helix_angle_rad", r, 0.0, 45f64.to_radians(), " rad"),
        (None, Some(d)) => Ok(in_range("pair.helix_angle_deg", d, 0.0, 45.0, " deg")?.to_radians()),
        (None, None) => Err(ConfigError::Parse(
            "missing field `helix_angle_rad` or `helix_angle_deg` in [pair]".into(),
        )),
    }
}

/// The generating rack: addendum `h_a*`, tip clearance `c*` and tip radius `ρ*`
/// (default the largest that fits, `c*/(1 − sin αn)`, capped at 0.38).
fn rack(p: &RawPair, alpha_n: f64) -> Result<[f64; 3], ConfigError> {
    let ha = in_range(
        "pair.addendum_coefficient",
        p.addendum_coefficient,
        0.5,
        1.5,
        "",
    )?;
    let c = in_range(
        "pair.tip_clearance_coefficient",
        p.tip_clearance_coefficient,
        0.1,
        0.5,
        "",
    )?;
    let rho_max = c / (1.0 - alpha_n.sin());
    let rho = match p.cutter_tip_radius_coefficient {
        Some(r) => in_range(
            "pair.cutter_tip_radius_coefficient",
            r,
            0.0,
            rho_max,
            " (the upper bound c*/(1 − sin αn) is a full round tip)",
        )?,
        None => rho_max.min(0.38),
    };
    Ok([ha, c, rho])
}

/// The derived pair; a geometry that does not work is reported at the key
/// that decides it.
pub(super) fn geometry(spec: &GearPairSpec) -> Result<(GearPair, Vec<String>), ConfigError> {
    GearPair::new(spec).map_err(|e| {
        let shift = |m: Member| ["pair.pinion_profile_shift", "pair.gear_profile_shift"][m.index()];
        let reason = e.to_string();
        match e {
            GeometryError::NoInvolute {
                member,
                profile_shift,
            }
            | GeometryError::PointedTip {
                member,
                profile_shift,
                ..
            } => ConfigError::range(shift(member), profile_shift, &reason),
            GeometryError::BoreBeyondRoot {
                member,
                bore_radius_m,
                ..
            } => ConfigError::range(
                ["pair.pinion_bore_radius_mm", "pair.gear_bore_radius_mm"][member.index()],
                bore_radius_m * 1e3,
                &reason,
            ),
            GeometryError::CentreDistanceTooSmall {
                centre_distance_m, ..
            } => ConfigError::range("pair.centre_distance_mm", centre_distance_m * 1e3, &reason),
            GeometryError::TipInterference { gear_profile_shift } => {
                ConfigError::range("pair.gear_profile_shift", gear_profile_shift, &reason)
            }
            GeometryError::ContactRatioBelowOne {
                transverse_contact_ratio,
            } => ConfigError::range(
                "pair",
                format!("ε_α = {transverse_contact_ratio:.4}"),
                &reason,
            ),
        }
    })
}

/// `[material]`.
pub(super) fn material(m: &RawMaterial) -> Result<Material, ConfigError> {
    Ok(Material {
        youngs_modulus_pa: in_range(
            "material.youngs_modulus_gpa",
            m.youngs_modulus_gpa,
            1.0,
            1000.0,
            " GPa",
        )? * 1e9,
        poisson_ratio: in_range("material.poisson_ratio", m.poisson_ratio, 0.0, 0.49, "")?,
        density_kg_m3: in_range(
            "material.density_kg_m3",
            m.density_kg_m3,
            100.0,
            30000.0,
            " kg/m³",
        )?,
    })
}

/// `[operating]`.
pub(super) fn operating(o: &RawOperating) -> Result<Operating, ConfigError> {
    let rpm = in_range("operating.speed_rpm", o.speed_rpm, 1.0, 100_000.0, " rpm")?;
    Ok(Operating {
        pinion_speed_rad_s: super::rad_s_from_rpm(rpm),
        pinion_torque_nm: in_range("operating.torque_nm", o.torque_nm, 0.0, 1.0e6, " N·m")?,
    })
}

/// `[dynamics]`.
pub(super) fn dynamics(d: &RawDynamics, pair: &GearPair) -> Result<DynamicsSpec, ConfigError> {
    let inertia = |key: &str, v: Option<f64>| -> Result<Option<f64>, ConfigError> {
        v.map(|v| positive(key, v, " kg·mm²").map(|v| v * 1e-6))
            .transpose()
    };
    let mass = |key: &str, v: Option<f64>| v.map(|v| positive(key, v, " kg")).transpose();
    let ratio = |key: &str, v: f64| in_range(key, v, 0.0, 1.0, "");
    let bearing = |key: &str, v: f64| in_range(key, v, 1e5, 1e13, " N/m");
    Ok(DynamicsSpec {
        pinion_inertia_kg_m2: inertia("dynamics.pinion_inertia_kg_mm2", d.pinion_inertia_kg_mm2)?,
        gear_inertia_kg_m2: inertia("dynamics.gear_inertia_kg_mm2", d.gear_inertia_kg_mm2)?,
        mesh_damping_ratio: ratio("dynamics.mesh_damping_ratio", d.mesh_damping_ratio)?,
        bearing_damping_ratio: ratio("dynamics.bearing_damping_ratio", d.bearing_damping_ratio)?,
        friction_coefficient: in_range(
            "dynamics.friction_coefficient",
            d.friction_coefficient,
            0.0,
            0.3,
            "",
        )?,
        friction_model: friction(d)?,
        ste_mean_m: in_range("dynamics.ste_mean_um", d.ste_mean_um, -100.0, 100.0, " µm")? * 1e-6,
        ste_harmonics_m: ste_harmonics(&d.ste_harmonics_um)?,
        model: dynamic_model(d)?,
        solver: solver(d)?,
        bearing_stiffness_n_per_m: [
            bearing(
                "dynamics.bearing_stiffness_n_per_m",
                d.bearing_stiffness_n_per_m,
            )?,
            bearing(
                "dynamics.bearing_axial_stiffness_n_per_m",
                d.bearing_axial_stiffness_n_per_m,
            )?,
        ],
        pinion_mass_kg: mass("dynamics.pinion_mass_kg", d.pinion_mass_kg)?,
        gear_mass_kg: mass("dynamics.gear_mass_kg", d.gear_mass_kg)?,
        steps_per_mesh_period: match d.steps_per_mesh_period {
            0 => None,
            n if n < 8 => {
                return Err(ConfigError::range(
                    "dynamics.steps_per_mesh_period",
                    n,
                    "must be 0 (automatic) or >= 8",
                ));
            }
            n => Some(n),
        },
        record_revolutions: (d.record_revolutions > 0).then_some(d.record_revolutions),
        backlash_m: match d.backlash_um {
            None => default_backlash_m(pair),
            Some(b) => in_range("dynamics.backlash_um", b, 0.0, 2000.0, " µm")? * 1e-6,
        },
    })
}

/// `dynamics.friction_model` with its parameters.
fn friction(d: &RawDynamics) -> Result<FrictionModel, ConfigError> {
    Ok(
        match d
            .friction_model
            .get("dynamics.friction_model", Listed::Allowed)?
        {
            FrictionName::Constant => FrictionModel::Constant,
            FrictionName::BenedictKelley => {
                let visc = in_range(
                    "dynamics.oil_viscosity_cp",
                    d.oil_viscosity_cp,
                    0.1,
                    10000.0,
                    " cP",
                )?;
                // S_avg in µin; C_R = 50 / (50 − S_avg) needs S_avg < 50 µin = 1.27 µm.
                let s_uin = in_range(
                    "dynamics.surface_roughness_um",
                    d.surface_roughness_um,
                    0.0,
                    1.2,
                    " µm",
                )? / 0.0254;
                FrictionModel::BenedictKelley {
                    viscosity_cp: visc,
                    roughness_factor: 50.0 / (50.0 - s_uin),
                }
            }
        },
    )
}

/// `dynamics.ste_harmonics_um`: at most four amplitudes, m.
fn ste_harmonics(um: &[f64]) -> Result<[f64; 4], ConfigError> {
    if um.len() > 4 {
        return Err(ConfigError::range(
            "dynamics.ste_harmonics_um",
            format!("{} values", um.len()),
            "at most 4 harmonics",
        ));
    }
    let mut h = [0.0; 4];
    for (i, &a) in um.iter().enumerate() {
        let key = format!("dynamics.ste_harmonics_um[{i}]");
        h[i] = in_range(&key, a, -100.0, 100.0, " µm")? * 1e-6;
    }
    Ok(h)
}

/// `dynamics.model`; the single-dof model has no friction moments.
fn dynamic_model(d: &RawDynamics) -> Result<DynamicModel, ConfigError> {
    let model = d.model.get("dynamics.model", Listed::Allowed)?;
    if model == DynamicModel::SingleDof && d.friction_coefficient != 0.0 {
        return Err(ConfigError::range(
            "dynamics.friction_coefficient",
            d.friction_coefficient,
            "must be 0 with dynamics.model = \"single-dof\" (it has no friction moments)",
        ));
    }
    Ok(model)
}

/// `dynamics.solver` with its tolerance.
fn solver(d: &RawDynamics) -> Result<SolverKind, ConfigError> {
    Ok(match d.solver.get("dynamics.solver", Listed::Allowed)? {
        SolverName::Rk4 => SolverKind::Rk4,
        SolverName::DormandPrince => SolverKind::DormandPrince {
            rtol: in_range(
                "dynamics.solver_tolerance",
                d.solver_tolerance,
                1e-13,
                1e-3,
                "",
            )?,
        },
    })
}

/// `[model]`.
pub(super) fn model(md: &RawModel, pair: &GearPair) -> Result<ModelOptions, ConfigError> {
    // 0 is "automatic"; beyond `max` the count is refused.
    let count = |key: &str, n: u32, max: u32| -> Result<Option<usize>, ConfigError> {
        if n > max {
            let allowed = format!("allowed range is [0, {max}]");
            return Err(ConfigError::range(key, n, &allowed));
        }
        Ok((n > 0).then_some(n as usize))
    };
    let flank_points = md.mesh_flank_points;
    if !(4..=200).contains(&flank_points) {
        return Err(ConfigError::range(
            "model.mesh_flank_points",
            flank_points,
            "allowed range is [4, 200]",
        ));
    }
    let angle_step = in_range(
        "model.angle_step_deg",
        md.angle_step_deg,
        0.001,
        1.0,
        " deg",
    )?;
    Ok(ModelOptions {
        fillet_foundation: md.fillet_foundation,
        tooth_beam: md.tooth_beam.get("model.tooth_beam", Listed::MustBe)?,
        tooth_compliance: md
            .tooth_compliance
            .get("model.tooth_compliance", Listed::MustBe)?,
        fe_plane: md.fe_plane.get("model.fe_plane", Listed::MustBe)?,
        slices: count("model.slices", md.slices, 4096)?,
        angle_step_rad: angle_step.to_radians(),
        mesh_axial_layers: count("model.mesh_axial_layers", md.mesh_axial_layers, 2000)?,
        mesh_flank_points: flank_points as usize,
        contact: md.contact.get("model.contact", Listed::MustBe)?,
        gap_reach_factor: in_range(
            "model.gap_reach_factor",
            md.gap_reach_factor,
            2.0,
            100.0,
            "",
        )?,
        slice_coupling_length_m: in_range(
            "model.slice_coupling_length_mm",
            md.slice_coupling_length_mm,
            0.0,
            1e3 * pair.face_width_m,
            " mm (at most the face width)",
        )? * 1e-3,
    })
}

/// `[modifications]` and `[errors]`: what adds to the no-load gaps.
pub(super) fn modifications(
    raw: &RawConfig,
    pair: &GearPair,
) -> Result<Modifications, ConfigError> {
    let m = &raw.modifications;
    let shape = match &m.tip_relief_shape {
        None => ReliefShape::Linear,
        Some(s) => s.get("modifications.tip_relief_shape", Listed::MustBe)?,
    };
    let e = &raw.errors;
    let mut mods = Modifications {
        tip_relief: [
            tip_relief(
                "pinion",
                m.pinion_tip_relief_um,
                m.pinion_tip_relief_length_mm,
                pair,
            )?,
            tip_relief(
                "gear",
                m.gear_tip_relief_um,
                m.gear_tip_relief_length_mm,
                pair,
            )?,
        ],
        relief_shape: shape,
        lead_crowning_m: in_range(
            "modifications.lead_crowning_um",
            m.lead_crowning_um,
            0.0,
            100.0,
            " µm",
        )? * 1e-6,
        pitch_errors_m: [
            pitch_errors("pinion", &e.pinion_pitch_errors_um, pair.gears[0].teeth)?,
            pitch_errors("gear", &e.gear_pitch_errors_um, pair.gears[1].teeth)?,
        ],
        eccentricity_m: [
            in_range(
                "errors.pinion_eccentricity_um",
                e.pinion_eccentricity_um,
                0.0,
                500.0,
                " µm",
            )? * 1e-6,
            in_range(
                "errors.gear_eccentricity_um",
                e.gear_eccentricity_um,
                0.0,
                500.0,
                " µm",
            )? * 1e-6,
        ],
        eccentricity_phase_rad: [
            in_range(
                "errors.pinion_eccentricity_phase_deg",
                e.pinion_eccentricity_phase_deg,
                -360.0,
                360.0,
                " deg",
            )?
            .to_radians(),
            in_range(
                "errors.gear_eccentricity_phase_deg",
                e.gear_eccentricity_phase_deg,
                -360.0,
                360.0,
                " deg",
            )?
            .to_radians(),
        ],
        ..Modifications::default()
    };
    if let Some(class) = e.iso1328_class {
        add_accuracy(&mut mods, class, e.seed, pair)?;
    }
    Ok(mods)
}

/// `errors.iso1328_class`: both wheels drawn within the class (within the
/// standard's range of teeth, diameter and module), added to the given errors.
fn add_accuracy(
    mods: &mut Modifications,
    class: i64,
    seed: i64,
    pair: &GearPair,
) -> Result<(), ConfigError> {
    let class = in_range(
        "errors.iso1328_class",
        class as f64,
        1.0,
        11.0,
        " (ISO 1328-1:2013 flank tolerance classes)",
    )? as u8;
    if seed < 0 {
        return Err(ConfigError::range("errors.seed", seed, "must be ≥ 0"));
    }
    let mn = pair.normal_module_m * 1e3;
    if !(0.5..=70.0).contains(&mn) {
        return Err(ConfigError::range(
            "pair.normal_module_mm",
            mn,
            "ISO 1328-1:2013 tolerances hold for 0.5 to 70 mm (errors.iso1328_class is set)",
        ));
    }
    for (i, who) in ["pinion", "gear"].into_iter().enumerate() {
        let d = 2.0 * pair.gears[i].pitch_radius_m * 1e3;
        if !(5.0..=15_000.0).contains(&d) {
            return Err(ConfigError::range(
                &format!("pair.{who}_teeth"),
                pair.gears[i].teeth,
                &format!(
                    "gives a reference diameter of {d:.1} mm; ISO 1328-1:2013 tolerances hold for 5 to 15000 mm (errors.iso1328_class is set)"
                ),
            ));
        }
    }
    let wheels = crate::gear::accuracy::draw(pair, class, seed as u64);
    for (i, w) in wheels.iter().enumerate() {
        let z = pair.gears[i].teeth as usize;
        let given = &mut mods.pitch_errors_m[i];
        given.resize(z, 0.0);
        for (g, r) in given.iter_mut().zip(&w.position_m) {
            *g += r;
        }
        mods.profile_errors[i] = w.profile.clone();
        // Two eccentricities at their phases add as vectors.
        let (e0, p0) = (mods.eccentricity_m[i], mods.eccentricity_phase_rad[i]);
        let (x, y) = (
            e0 * p0.cos() + w.eccentricity_m * w.eccentricity_phase_rad.cos(),
            e0 * p0.sin() + w.eccentricity_m * w.eccentricity_phase_rad.sin(),
        );
        mods.eccentricity_m[i] = x.hypot(y);
        mods.eccentricity_phase_rad[i] = y.atan2(x);
    }
    mods.accuracy = Some(crate::gear::accuracy::Accuracy {
        class,
        seed: seed as u64,
        wheels,
    });
    Ok(())
}

/// `modifications.{who}_tip_relief_um` and `_length_mm`; none when the amount is 0.
fn tip_relief(
    who: &str,
    amount: f64,
    length: f64,
    pair: &GearPair,
) -> Result<Option<TipRelief>, ConfigError> {
    let path_mm = pair.path_of_contact_m() * 1e3;
    let amount_key = format!("modifications.{who}_tip_relief_um");
    let length_key = format!("modifications.{who}_tip_relief_length_mm");
    let amount = in_range(&amount_key, amount, 0.0, 200.0, " µm")?;
    let length = in_range(
        &length_key,
        length,
        0.0,
        path_mm,
        " mm (at most the path of contact)",
    )?;
    if amount > 0.0 && length == 0.0 {
        return Err(ConfigError::range(
            &length_key,
            length,
            "must be > 0 mm when the tip relief amount is set",
        ));
    }
    Ok((amount > 0.0).then_some(TipRelief {
        amount_m: amount * 1e-6,
        length_m: length * 1e-3,
    }))
}

/// `errors.{who}_pitch_errors_um`: at most one per tooth, m.
fn pitch_errors(who: &str, v: &[f64], z: u32) -> Result<Vec<f64>, ConfigError> {
    let key = format!("errors.{who}_pitch_errors_um");
    if v.len() > z as usize {
        return Err(ConfigError::range(
            &key,
            format!("{} values", v.len()),
            &format!("at most one per tooth ({z})"),
        ));
    }
    v.iter()
        .enumerate()
        .map(|(i, &e)| in_range(&format!("{key}[{i}]"), e, -100.0, 100.0, " µm").map(|e| e * 1e-6))
        .collect()
}
