//! Closed triangle meshes of the gears: the transverse outline swept along a
//! helix, two end faces and the bore. Broken teeth lose their material above
//! the break line of their [`crate::gear::fault::BreakLine`].
//!
//! Frame: gear centre at the origin, axis +z from the start face (z = 0) to the
//! end face (z = b), metres. Pinion tooth k is centred at angle −k·2π/z1 (it
//! trails tooth 0 in the pinion's counter-clockwise rotation); gear tooth k at
//! +k·2π/z2 (the gear turns clockwise). The transverse section at z is turned by
//! [`section_twist`].

use std::f64::consts::PI;

use nalgebra::Vector3;

use crate::gear::{GearPair, Member, fault::FaultMap};

/// A triangle mesh with per-vertex normals and the tooth each vertex belongs to.
#[derive(Debug, Clone, Default)]
pub struct GearMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Tooth index of each vertex; `u32::MAX` for bore vertices.
    pub vertex_tooth: Vec<u32>,
    /// Triangles before this index are the outer side and the bore; the end faces follow.
    pub first_end_face_triangle: usize,
}

/// Mesh resolution.
#[derive(Debug, Clone, Copy)]
pub struct MeshResolution {
    pub flank_points: usize,
    pub tip_points: usize,
    pub root_points: usize,
    /// Axial layers (≥ 1).
    pub axial_layers: usize,
}

impl MeshResolution {
    /// Layers so that the helix turns at most 0.4° per layer (at least 2).
    pub fn auto(pair: &GearPair, flank_points: usize) -> MeshResolution {
        let twist = pair.face_width_m * pair.helix_angle_rad.tan() / pair.gears[0].pitch_radius_m;
        let layers = ((twist.to_degrees() / 0.4).ceil() as usize).clamp(2, 400);
        MeshResolution {
            flank_points,
            tip_points: 4,
            root_points: 3,
            axial_layers: layers,
        }
    }
}

/// Axial distance from the face where a tooth enters mesh first (the start
/// face for a right-hand pinion, the end face for a left-hand one).
pub fn lead_axial(pair: &GearPair, z: f64) -> f64 {
    match pair.hand {
        crate::gear::Hand::Right => z,
        crate::gear::Hand::Left => pair.face_width_m - z,
    }
}

/// Rotation of the transverse section at axial position `z` about the gear
/// axis: the pinion's sections trail (clockwise) by `lead(z) tan β / r1`, the
/// gear's lead by `lead(z) tan β / r2`, so both helices meet on the pitch
/// cylinders and the transverse contact point moves back by `lead(z) tan β_b`.
pub fn section_twist(pair: &GearPair, member: Member, z: f64) -> f64 {
    let g = &pair.gears[member.index()];
    let t = lead_axial(pair, z) * pair.helix_angle_rad.tan() / g.pitch_radius_m;
    match member {
        Member::Pinion => -t,
        Member::Gear => t,
    }
}

/// Angle of tooth `k`'s centreline in the mesh frame (before twist).
pub fn tooth_angle(pair: &GearPair, member: Member, k: u32) -> f64 {
    let z = pair.gears[member.index()].teeth as f64;
    let step = 2.0 * PI / z;
    match member {
        Member::Pinion => -(k as f64) * step,
        Member::Gear => k as f64 * step,
    }
}

/// Build the closed mesh of one gear.
pub fn build(pair: &GearPair, member: Member, faults: &FaultMap, res: MeshResolution) -> GearMesh {
    let g = &pair.gears[member.index()];
    let z = g.teeth;
    let b = pair.face_width_m;
    let outline = g
        .profile
        .outline(res.flank_points, res.tip_points, res.root_points);
    let per_tooth = outline.len();
    let ring = per_tooth * z as usize;
    let layers = res.axial_layers.max(1);
    // Slots in counter-clockwise order; slot m is centred at angle m·2π/z.
    let slot_tooth = |m: u32| -> u32 {
        match member {
            Member::Pinion => (z - m) % z,
            Member::Gear => m,
        }
    };

    // One outer ring per layer, in polar form (radius, angle) with unwrapped angle.
    let mut rings: Vec<Vec<[f64; 2]>> = Vec::with_capacity(layers + 1);
    let mut ring_tooth: Vec<u32> = Vec::with_capacity(ring);
    for m in 0..z {
        for _ in 0..per_tooth {
            ring_tooth.push(slot_tooth(m));
        }
    }
    for l in 0..=layers {
        let zz = b * l as f64 / layers as f64;
        let u = zz / b;
        let twist = section_twist(pair, member, zz);
        let mut pts = Vec::with_capacity(ring);
        for m in 0..z {
            let tooth = slot_tooth(m);
            let centre = m as f64 * 2.0 * PI / z as f64;
            let r_break = faults.break_radius(g, member, tooth, u);
            for p in &outline {
                let rad = p[0].min(r_break);
                pts.push([rad, centre + p[1] + twist]);
            }
        }
        rings.push(pts);
    }

    let mut mesh = GearMesh::default();
    let to_xyz = |rad: f64, ang: f64, zz: f64| -> [f32; 3] {
        [
            (rad * ang.cos()) as f32,
            (rad * ang.sin()) as f32,
            zz as f32,
        ]
    };
    // Outer side.
    for (l, pts) in rings.iter().enumerate() {
        let zz = b * l as f64 / layers as f64;
        for (i, p) in pts.iter().enumerate() {
            mesh.positions.push(to_xyz(p[0], p[1], zz));
            mesh.vertex_tooth.push(ring_tooth[i]);
        }
    }
    let n = ring as u32;
    for l in 0..layers as u32 {
        for i in 0..n {
            let a = l * n + i;
            let bq = l * n + (i + 1) % n;
            let c = (l + 1) * n + (i + 1) % n;
            let d = (l + 1) * n + i;
            // Outward normal: counter-clockwise outline, +z upward.
            mesh.triangles.push([a, bq, c]);
            mesh.triangles.push([a, c, d]);
        }
    }
    // Bore: a cylinder with as many points as a fraction of the outline.
    let nb = (ring / 4).max(48);
    let bore_base = mesh.positions.len() as u32;
    for (l, ring_l) in rings.iter().enumerate() {
        let zz = b * l as f64 / layers as f64;
        let start = ring_l[0][1];
        for j in 0..nb {
            let ang = start + 2.0 * PI * j as f64 / nb as f64;
            mesh.positions.push(to_xyz(g.bore_radius_m, ang, zz));
            mesh.vertex_tooth.push(u32::MAX);
        }
    }
    let nbu = nb as u32;
    for l in 0..layers as u32 {
        for j in 0..nbu {
            let a = bore_base + l * nbu + j;
            let bq = bore_base + l * nbu + (j + 1) % nbu;
            let c = bore_base + (l + 1) * nbu + (j + 1) % nbu;
            let d = bore_base + (l + 1) * nbu + j;
            // Inward-facing (normal towards the axis).
            mesh.triangles.push([a, c, bq]);
            mesh.triangles.push([a, d, c]);
        }
    }
    let side_count = mesh.positions.len();
    mesh.first_end_face_triangle = mesh.triangles.len();
    // End faces: separate vertices (sharp edge) at the same positions.
    for (layer, top) in [(0usize, false), (layers, true)] {
        let zz = b * layer as f64 / layers as f64;
        let outer = &rings[layer];
        let o0 = mesh.positions.len() as u32;
        for (i, p) in outer.iter().enumerate() {
            mesh.positions.push(to_xyz(p[0], p[1], zz));
            mesh.vertex_tooth.push(ring_tooth[i]);
        }
        let b0 = mesh.positions.len() as u32;
        let start = outer[0][1];
        for j in 0..nb {
            let ang = start + 2.0 * PI * j as f64 / nb as f64;
            mesh.positions.push(to_xyz(g.bore_radius_m, ang, zz));
            mesh.vertex_tooth.push(u32::MAX);
        }
        // Zipper the outer outline and the bore circle by angle.
        let (mut i, mut j) = (0usize, 0usize);
        let oa = |i: usize| -> f64 {
            if i < ring {
                outer[i][1] - start
            } else {
                2.0 * PI
            }
        };
        let ba = |j: usize| -> f64 { 2.0 * PI * j as f64 / nb as f64 };
        while i < ring || j < nb {
            let oi = o0 + (i % ring) as u32;
            let bj = b0 + (j % nb) as u32;
            let advance_outer = j >= nb || (i < ring && oa(i + 1) <= ba(j + 1));
            let tri = if advance_outer {
                let on = o0 + ((i + 1) % ring) as u32;
                i += 1;
                [oi, bj, on]
            } else {
                let bn = b0 + ((j + 1) % nb) as u32;
                j += 1;
                [oi, bj, bn]
            };
            // [oi, bj, on] is clockwise seen from +z (outer ccw, bore inside).
            mesh.triangles
                .push(if top { [tri[0], tri[2], tri[1]] } else { tri });
        }
    }
    mesh.normals = vertex_normals(&mesh.positions, &mesh.triangles, side_count);
    mesh
}

/// Vertex `i` of `pos`, in f64.
fn vertex(pos: &[[f32; 3]], i: u32) -> Vector3<f64> {
    Vector3::from(pos[i as usize]).cast::<f64>()
}

/// `(b − a) × (c − a)` of triangle `t`: its normal (right-hand winding), as
/// long as twice its area.
fn area_normal(pos: &[[f32; 3]], t: &[u32; 3]) -> Vector3<f64> {
    let [a, b, c] = t.map(|i| vertex(pos, i));
    (b - a).cross(&(c - a))
}

/// `n` scaled to unit length (zero stays zero), in f32.
fn unit_f32(n: Vector3<f64>) -> [f32; 3] {
    let u = n / n.norm().max(1e-300);
    [u.x as f32, u.y as f32, u.z as f32]
}

/// Area-weighted vertex normals; end-face vertices (index ≥ `side_count`) get the axial normal.
fn vertex_normals(pos: &[[f32; 3]], tris: &[[u32; 3]], side_count: usize) -> Vec<[f32; 3]> {
    let mut acc = vec![Vector3::zeros(); pos.len()];
    for t in tris {
        let n = area_normal(pos, t);
        for &i in t {
            acc[i as usize] += n;
        }
    }
    acc.iter()
        .enumerate()
        .map(|(i, n)| {
            if i >= side_count {
                return [0.0, 0.0, n.z.signum() as f32];
            }
            unit_f32(*n)
        })
        .collect()
}

impl GearMesh {
    /// Write a binary STL in millimetres (the usual STL unit), atomically.
    pub fn write_stl(&self, path: &std::path::Path) -> Result<(), crate::io::OutputError> {
        let tris: Vec<stl_io::Triangle> = self
            .triangles
            .iter()
            .map(|t| stl_io::Triangle {
                normal: stl_io::Vector::new(unit_f32(area_normal(&self.positions, t))),
                vertices: t.map(|i| {
                    let p = self.positions[i as usize];
                    stl_io::Vector::new([p[0] * 1e3, p[1] * 1e3, p[2] * 1e3])
                }),
            })
            .collect();
        crate::io::write_atomic(path, |w| stl_io::write_stl(w, tris.iter()))
    }

    /// Signed volume by the divergence theorem (positive when outward-wound):
    /// the sum of `a · (b × c) / 6` over the triangles.
    pub fn volume_m3(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| vertex(&self.positions, i));
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }
}

/// Rotation of the pinion and gear meshes (about their own axes, radians) at
/// pinion rotation `theta1`, such that pinion tooth 0 enters mesh at its lead
/// face at `theta1 = 0` (its contact point at the start of active profile) and
/// gear tooth 0 is its partner. The pinion turns counter-clockwise, the gear
/// (centre at `(a, 0)`) clockwise.
pub fn mesh_poses(pair: &GearPair, theta1: f64) -> (f64, f64) {
    let xi = pair.roll_start_m;
    let c = pair.line_of_action_point(xi);
    let [r1, r2] = pair.contact_radii(xi);
    let p0 = c[1].atan2(c[0]) - pair.gears[0].involute_half_angle(r1);
    let g0 = c[1].atan2(c[0] - pair.centre_distance_m) - pair.gears[1].involute_half_angle(r2);
    (p0 + theta1, g0 - theta1 / pair.ratio())
}
