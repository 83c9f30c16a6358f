//! Mass properties of the gear bodies from their meshes, and an interference
//! check of the two meshes placed at the centre distance (both with `parry3d`).

use parry3d::math::Vector;

use crate::gear::{GearPair, fault::FaultMap, mesh::GearMesh};

/// Mass properties of one body about its own axis (z through the origin).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct BodyProps {
    pub volume_m3: f64,
    pub mass_kg: f64,
    /// Polar moment of inertia about the gear axis.
    pub polar_inertia_kg_m2: f64,
    /// Distance of the centre of mass from the axis (non-zero for a broken tooth).
    pub com_offset_m: f64,
}

fn vertices(mesh: &GearMesh) -> Vec<Vector> {
    mesh.positions
        .iter()
        .map(|p| Vector::new(p[0], p[1], p[2]))
        .collect()
}

/// Mass properties by parry3d's tetrahedral decomposition of the closed mesh.
pub fn body_props(mesh: &GearMesh, density_kg_m3: f64) -> BodyProps {
    let mp = parry3d::mass_properties::MassProperties::from_trimesh(
        density_kg_m3 as f32,
        &vertices(mesh),
        &mesh.triangles,
    );
    let m = mp.mass() as f64;
    let com = mp.local_com;
    let izz_com = mp.reconstruct_inertia_matrix().z_axis.z as f64;
    let d2 = (com.x as f64).powi(2) + (com.y as f64).powi(2);
    BodyProps {
        volume_m3: m / density_kg_m3,
        mass_kg: m,
        polar_inertia_kg_m2: izz_com + m * d2,
        com_offset_m: d2.sqrt(),
    }
}

/// Solid disc (or ring) inertia `m (r_o² + r_i²)/2`, `m = ρ π (r_o² − r_i²) b`.
pub fn disc_inertia_kg_m2(r_outer: f64, r_inner: f64, width: f64, density: f64) -> f64 {
    let m = density * std::f64::consts::PI * (r_outer.powi(2) - r_inner.powi(2)) * width;
    0.5 * m * (r_outer.powi(2) + r_inner.powi(2))
}

/// Result of the interference check.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Interference {
    /// Pinion rotations (degrees, within one mesh period) at which the bodies were placed.
    pub angles_deg: Vec<f64>,
    /// Transverse sections checked along the face width.
    pub sections: usize,
    /// Deepest penetration of a pinion outline point into the gear body at the
    /// configured centre distance (0 = no overlap).
    pub max_penetration_m: f64,
    /// Centre-distance reduction used to show that the check detects overlap.
    pub probe_m: f64,
    /// Deepest penetration with the gear moved closer by `probe_m` (must be > 0).
    pub max_penetration_when_closer_m: f64,
}

/// Place both gears as they mesh (at 12 pinion angles in one mesh period and 9
/// sections along the face width) and measure how deep the pinion's outline
/// (flanks and tip, all teeth) reaches into the gear's body, using the same
/// generated profiles and helix twist as the meshes.
///
/// The check is sectional, not a `parry3d` mesh–mesh query: parry3d 0.31's
/// triangle–triangle GJK reported contact between these meshes at 1 mm
/// separation, which makes it useless as an interference test.
pub fn interference(pair: &GearPair, faults: &FaultMap, probe_m: f64) -> Interference {
    use crate::gear::Member;
    use crate::gear::mesh::{mesh_poses, section_twist, tooth_angle};
    let period = 2.0 * std::f64::consts::PI / pair.pinion().teeth as f64;
    let angles: Vec<f64> = (0..12).map(|i| period * i as f64 / 12.0).collect();
    let sections = 9;
    let (g1, g2) = (&pair.gears[0], &pair.gears[1]);
    let outline = g1.profile.outline(40, 8, 2);
    let pitch2 = g2.angular_pitch();
    let depth = |a: f64| -> f64 {
        let mut worst: f64 = 0.0;
        for &th in &angles {
            let (ap, ag) = mesh_poses(pair, th);
            for s in 0..sections {
                let z = pair.face_width_m * s as f64 / (sections - 1) as f64;
                let u = z / pair.face_width_m;
                let ap = ap + section_twist(pair, Member::Pinion, z);
                let ag = ag + section_twist(pair, Member::Gear, z);
                for k in 0..g1.teeth {
                    let r_break = faults.break_radius(g1, Member::Pinion, k, u);
                    let c = ap + tooth_angle(pair, Member::Pinion, k);
                    for p in &outline {
                        let rad = p[0].min(r_break);
                        let ang = c + p[1];
                        let (x, y) = (rad * ang.cos() - a, rad * ang.sin());
                        let rr = (x * x + y * y).sqrt();
                        if rr >= g2.tip_radius_m || rr <= g2.root_radius_m {
                            continue;
                        }
                        let local = y.atan2(x) - ag;
                        let off = local - (local / pitch2).round() * pitch2;
                        let half = g2.profile.half_angle_at(rr);
                        if off.abs() < half {
                            worst = worst.max((half - off.abs()) * rr);
                        }
                    }
                }
            }
        }
        worst
    };
    let a = pair.centre_distance_m;
    Interference {
        angles_deg: angles.iter().map(|a| a.to_degrees()).collect(),
        sections,
        max_penetration_m: depth(a),
        probe_m,
        max_penetration_when_closer_m: depth(a - probe_m),
    }
}
