//! `gearscope geometry`: the 3D solids, their mass properties, STL files and the profile export for the FE check.

use super::*;

#[derive(Debug, Args)]
pub(crate) struct GeometryArgs {
    #[command(flatten)]
    pub report: Report,
    /// Folder to write `pinion.stl` and `gear.stl` into (millimetres; created if missing).
    #[arg(long)]
    pub stl: Option<PathBuf>,
    /// Write only this file and nothing else: the pinion's transverse outline
    /// (tooth 0, repeat it for the body), its bore radius and, at
    /// --profile-positions contact positions along the path of tooth 0, the
    /// load point, the line-of-action direction, the centreline crossing and
    /// the potential-energy compliances per unit face width (bending, shear,
    /// axial, fillet foundation, total; m²/N) healthy, with each crack of the
    /// config and with its break. JSON, SI units, tooth frame (centreline +x,
    /// loaded flank y > 0). Read by scripts/fe/ (the finite-element check).
    #[arg(long, value_name = "FILE")]
    pub profile_json: Option<PathBuf>,
    /// Contact positions along the path for --profile-json, at (i + ½)/N of the path.
    #[arg(long, default_value_t = 9, value_name = "N")]
    pub profile_positions: usize,
}

pub(crate) fn cmd_geometry(a: GeometryArgs) -> Result<()> {
    let case = load(&a.report.source)?;
    if let Some(path) = &a.profile_json {
        use gearscope::stiffness::profile_export::{POSITIONS_RANGE, profile_export};
        let (lo, hi) = POSITIONS_RANGE;
        if !(lo..=hi).contains(&a.profile_positions) {
            bail!(UsageError(format!(
                "--profile-positions: {} is outside the allowed range [{lo}, {hi}]",
                a.profile_positions
            )));
        }
        gearscope::io::check_writable_target(path)?;
        within_budget("the profile export", &gearscope::budget::stiffness(&case))?;
        let export = profile_export(&case, a.profile_positions);
        gearscope::io::write_string_atomic(path, &serde_json::to_string_pretty(&export)?)?;
        return Ok(());
    }
    within_budget("geometry", &gearscope::budget::solids(&case))?;
    if let Some(dir) = &a.stl {
        ensure_folder("--stl", dir)?;
    }
    let faults = FaultMap::new(&case.faults);
    let [pm, gm] = gearscope::analysis::solids(&case);
    let rho = case.material.density_kg_m3;
    let props = [mass::body_props(&pm, rho), mass::body_props(&gm, rho)];
    let inter = mass::interference(&case.pair, &faults, 20e-6);
    let given = [
        case.dynamics.pinion_inertia_kg_m2,
        case.dynamics.gear_inertia_kg_m2,
    ];
    if a.report.json {
        let v = serde_json::json!({
            "pinion": {"triangles": pm.triangles.len(), "props": props[0], "config_inertia_kg_m2": given[0]},
            "gear": {"triangles": gm.triangles.len(), "props": props[1], "config_inertia_kg_m2": given[1]},
            "interference": inter,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        for (i, (name, m)) in [("pinion", &pm), ("gear", &gm)].iter().enumerate() {
            let p = props[i];
            print!(
                "{name:<7} {:>7} triangles  mass {:.4} kg  I_z {:.2} kg·mm²",
                m.triangles.len(),
                p.mass_kg,
                p.polar_inertia_kg_m2 * 1e6
            );
            if let Some(g) = given[i] {
                print!(
                    "  (config {:.1} kg·mm², mesh/config {:.3})",
                    g * 1e6,
                    p.polar_inertia_kg_m2 / g
                );
            }
            println!("  centre-of-mass offset {:.4} mm", p.com_offset_m * 1e3);
        }
        println!(
            "interference at a = {:.4} mm ({} mesh positions × {} sections): max penetration {:.3} µm{}; with the gear {:.0} µm closer: {:.2} µm (the check can see overlap)",
            case.pair.centre_distance_m * 1e3,
            inter.angles_deg.len(),
            inter.sections,
            inter.max_penetration_m * 1e6,
            if inter.max_penetration_m > 0.0 {
                " — OVERLAP"
            } else {
                " (none)"
            },
            inter.probe_m * 1e6,
            inter.max_penetration_when_closer_m * 1e6,
        );
    }
    if let Some(dir) = &a.stl {
        pm.write_stl(&dir.join("pinion.stl"))?;
        gm.write_stl(&dir.join("gear.stl"))?;
        if !a.report.json {
            println!(
                "wrote {} and {}",
                dir.join("pinion.stl").display(),
                dir.join("gear.stl").display()
            );
        }
    }
    Ok(())
}
