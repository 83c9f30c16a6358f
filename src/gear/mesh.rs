//! Closed triangle meshes of the gears: the transverse outline swept along a
//! helix, two end faces and the bore. Broken teeth lose their material above
//! the break line of their [`crate::gear::fault::BreakLine`]; spalls and worn
//! profiles are carved into the loaded flank ([`build`]).
//!
//! Frame: gear centre at the origin, axis +z from the start face (z = 0) to the
//! end face (z = b), metres. Pinion tooth k is centred at angle −k·2π/z1 (it
//! trails tooth 0 in the pinion's counter-clockwise rotation); gear tooth k at
//! +k·2π/z2 (the gear turns clockwise). The transverse section at z is turned by
//! [`section_twist`].
//!
//! **The loaded flank** of both wheels is the tooth's counter-clockwise side
//! (the outline's upper flank, positive half angle): the pinion, turning
//! counter-clockwise, drives with its leading flank, and the gear, turning
//! clockwise, is driven on its trailing one. It is the flank whose involute
//! has the polar angle `φ0 − inv α(r)` in the loaded contact
//! ([`crate::stiffness::loaded`]) and on which [`mesh_poses`] puts the contact
//! point (tooth centreline + half angle), for both wheels.

use std::f64::consts::PI;
use std::ops::Range;

use nalgebra::Vector3;

use crate::gear::fault::{FaultKind, FaultMap, SpallShape, Wear, involute_arc_radius_m};
use crate::gear::{GearPair, Member};

/// A triangle mesh with per-vertex normals and the tooth each vertex belongs to.
#[derive(Debug, Clone, Default)]
pub struct GearMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Tooth index of each vertex; `u32::MAX` for bore vertices.
    pub vertex_tooth: Vec<u32>,
    /// Depth of flank material a spall removed at each vertex (transverse,
    /// along the base tangent, m; 0 off the pits). Empty for a mesh not
    /// built by [`build`].
    pub spall_m: Vec<f32>,
    /// Depth of flank material the wear removed at each vertex, likewise.
    pub wear_m: Vec<f32>,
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

/// Share of a surface fault's extent (along the profile, across the face)
/// its edge spans: each edge gets two points this far apart, one outside
/// the outline and one inside, so the pit's wall is this steep and, the
/// mesh being linear between them, its outline sits half way, where the
/// fault puts it.
const EDGE_SHARE: f64 = 0.02;

/// Intervals across an elliptical spall's extent (profile and face width)
/// and across a worn active profile: points inside the outline, so an
/// elliptical pit's rim and a worn profile's depth are followed to an
/// eighth of their extent (a rectangular pit needs only its edges: the
/// carving turns the outline's own points, which stay on the involute).
const FAULT_DIVISIONS: usize = 8;

/// Positions over `[a0, a1]`: both edges straddled by a pair `EDGE_SHARE`
/// of the extent apart, and, if `inside`, the [`FAULT_DIVISIONS`] − 1
/// interior points.
fn straddle(a0: f64, a1: f64, inside: bool) -> Vec<f64> {
    let (ext, w) = (a1 - a0, 0.5 * EDGE_SHARE * (a1 - a0));
    let mut out = vec![a0 - w, a0 + w, a1 - w, a1 + w];
    if inside {
        out.extend((1..FAULT_DIVISIONS).map(|k| a0 + ext * k as f64 / FAULT_DIVISIONS as f64));
    }
    out
}

/// Whether `kind` removes flank material (a spall, a worn profile).
fn is_surface(kind: &FaultKind) -> bool {
    matches!(kind, FaultKind::Spall(_) | FaultKind::Wear(_))
}

/// The radii `member`'s tooth `tooth` needs on its loaded flank beyond the
/// resolution's, for its spalls and wear (m; empty without such a fault).
fn loaded_flank_radii(pair: &GearPair, member: Member, faults: &FaultMap, tooth: u32) -> Vec<f64> {
    let g = &pair.gears[member.index()];
    let rb = g.base_radius_m;
    let mut out = Vec::new();
    for f in faults.on_tooth(member, tooth) {
        match &f.kind {
            FaultKind::Spall(s) => {
                let (c, h) = (s.centre_arc_m(g), 0.5 * s.length_m);
                let arcs = straddle(c - h, c + h, s.shape == SpallShape::Elliptical);
                out.extend(arcs.iter().map(|&a| involute_arc_radius_m(rb, a)));
            }
            FaultKind::Wear(_) => {
                let [lo, hi] = Wear::active_roll_m(pair, member.index());
                let r = |rho: f64| (rb * rb + rho * rho).sqrt();
                out.extend(straddle(r(lo), r(hi), true));
            }
            FaultKind::Breakage(_) | FaultKind::Crack(_) => {}
        }
    }
    out
}

/// Axial positions of `member`'s layers, m, ascending: the resolution's
/// `b l / L` and, for each spall on the member, its axial edges straddled
/// and its width divided ([`straddle`]).
fn layer_positions(pair: &GearPair, member: Member, faults: &FaultMap, layers: usize) -> Vec<f64> {
    let b = pair.face_width_m;
    // (position, whether it is one of the resolution's).
    let mut z: Vec<(f64, bool)> = (0..=layers)
        .map(|l| (b * l as f64 / layers as f64, true))
        .collect();
    for f in faults.faults.iter().filter(|f| f.on == member) {
        if let FaultKind::Spall(s) = &f.kind {
            let h = 0.5 * s.width_fraction;
            let elliptical = s.shape == SpallShape::Elliptical;
            let inside = straddle(s.centre_axial - h, s.centre_axial + h, elliptical);
            z.extend(
                (inside.iter())
                    .filter(|&&u| u > 0.0 && u < 1.0)
                    .map(|&u| (u * b, false)),
            );
        }
    }
    z.sort_by(|p, q| p.0.total_cmp(&q.0));
    // A layer within 1 nm of another is dropped, the resolution's kept.
    let mut out: Vec<(f64, bool)> = Vec::with_capacity(z.len());
    for v in z {
        match out.last_mut() {
            Some(last) if v.0 - last.0 < 1e-9 => {
                if v.1 {
                    *last = v;
                }
            }
            _ => out.push(v),
        }
    }
    out.into_iter().map(|v| v.0).collect()
}

/// What [`build`] sweeps: the layers' axial positions, each tooth's outline
/// (polar, tooth frame) with the index range of its loaded flank, and whether
/// the tooth has a surface fault to carve.
struct Layout {
    z: Vec<f64>,
    outlines: Vec<(Vec<[f64; 2]>, Range<usize>, bool)>,
    /// Bore points per ring: a quarter of the healthy outline's, at least 48.
    bore_points: usize,
}

/// The [`Layout`] of `member`'s mesh at resolution `res` with `faults`.
fn layout(pair: &GearPair, member: Member, faults: &FaultMap, res: MeshResolution) -> Layout {
    let g = &pair.gears[member.index()];
    let (nf, nt, nr) = (res.flank_points, res.tip_points, res.root_points);
    let healthy = g.profile.outline_refined(nf, nt, nr, &[]);
    let outlines = (0..g.teeth)
        .map(|t| {
            let surface = faults.on_tooth(member, t).any(|f| is_surface(&f.kind));
            if !surface {
                return (healthy.0.clone(), healthy.1.clone(), false);
            }
            let extra = loaded_flank_radii(pair, member, faults, t);
            let (o, r) = g.profile.outline_refined(nf, nt, nr, &extra);
            (o, r, true)
        })
        .collect();
    Layout {
        z: layer_positions(pair, member, faults, res.axial_layers.max(1)),
        outlines,
        bore_points: (healthy.0.len() * g.teeth as usize / 4).max(48),
    }
}

/// Vertices [`build`] makes for `member` (the work estimate's count).
pub fn vertex_count(
    pair: &GearPair,
    member: Member,
    faults: &FaultMap,
    res: MeshResolution,
) -> usize {
    let l = layout(pair, member, faults, res);
    let ring: usize = l.outlines.iter().map(|o| o.0.len()).sum();
    (l.z.len() + 2) * (ring + l.bore_points)
}

/// Flank material removed at the loaded-flank point of `member`'s tooth
/// `tooth` at radius `r` and axial fraction `u`: (spall, wear), m, each the
/// depth the contact model adds to the no-load gap there
/// ([`crate::stiffness::MeshModel::surface_gap_m`]: the deepest spall plus
/// the wear). Only the involute is carved (from the form circle up): a
/// worn profile only over the active profile (outside it the flank never
/// slides under load), where [`Wear::depth_at`] would hold its end value.
fn removed_m(
    pair: &GearPair,
    member: Member,
    faults: &FaultMap,
    tooth: u32,
    r: f64,
    u: f64,
) -> (f64, f64) {
    let g = &pair.gears[member.index()];
    let rb = g.base_radius_m;
    if r < rb.max(g.form_radius_m) {
        return (0.0, 0.0);
    }
    let rho = (r * r - rb * rb).sqrt();
    let spall = faults.spall_depth(g, member, tooth, rho, u);
    let [lo, hi] = Wear::active_roll_m(pair, member.index());
    let wear = if faults.has_wear() && (lo..=hi).contains(&rho) {
        faults.wear_depth(pair, member, tooth, rho)
    } else {
        0.0
    };
    (spall, wear)
}

/// Build the closed mesh of one gear.
///
/// **Carving** a spall or a worn profile: the contact model takes a surface
/// fault's depth `d` as an addition to the no-load gap, which is measured
/// along the transverse line of action, the common normal of the involutes
/// ([`crate::stiffness::loaded`]). In the transverse section the involute's
/// normal at every point is the tangent to the base circle, and turning an
/// involute of base radius `r_b` about the gear axis by Δφ moves it by
/// `r_b Δφ` along that normal everywhere (ISO 21771:2007 §4.3; Litvin &
/// Fuentes, *Gear Geometry and Applied Theory*, 2nd ed. 2004, §10.2). So
/// a loaded-flank vertex at radius `r` and axial fraction `u` is moved to
/// the half angle `θ(r) − d(ρ, u) / r_b`, `ρ = √(r² − r_b²)` its roll
/// distance: it then lies `d` below the involute along the transverse
/// normal, exactly (the helicoid's own normal is inclined by β_b to the
/// transverse plane, so the depth normal to the flank surface is `d cos β_b`).
/// The removed volume follows: in a section the band between the involute
/// and the one turned by Δφ, from radius r1 to r2, has the area
/// `∫ r Δφ dr = Δφ (r2² − r1²)/2 = Δφ (ρ2² − ρ1²)/2 = d ΔS` (`S = ρ²/(2 r_b)`
/// the involute's arc length, [`crate::gear::fault::involute_arc_m`]), and
/// the twist only turns the sections, so a rectangular pit removes
/// `d × L × w b` (profile length L, face width share w); the same as the
/// normal depth `d cos β_b` times the flank area `L w b / cos β_b`.
/// The flank of a faulty tooth gets points at the fault's edges and inside
/// it ([`straddle`]), the member's layers the spalls' axial edges, so the
/// mesh stays closed (the same rings, only more of them) and a tooth
/// without a fault keeps its vertices.
pub fn build(pair: &GearPair, member: Member, faults: &FaultMap, res: MeshResolution) -> GearMesh {
    let g = &pair.gears[member.index()];
    let lay = layout(pair, member, faults, res);
    let layers = lay.z.len() - 1;
    let ring_tooth: Vec<u32> = (0..g.teeth)
        .flat_map(|m| {
            let t = slot_tooth(g.teeth, member, m);
            std::iter::repeat_n(t, lay.outlines[t as usize].0.len())
        })
        .collect();
    let ring = ring_tooth.len();
    let rings = outer_rings(pair, member, faults, &lay);

    let mut mesh = GearMesh::default();
    // Outer side.
    for (l, pts) in rings.iter().enumerate() {
        for (i, p) in pts.iter().enumerate() {
            mesh.push(
                to_xyz(p.radius, p.angle, lay.z[l]),
                ring_tooth[i],
                p.removed,
            );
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
    let nb = lay.bore_points;
    let bore_base = mesh.positions.len() as u32;
    for (l, ring_l) in rings.iter().enumerate() {
        let start = ring_l[0].healthy_angle;
        for j in 0..nb {
            let ang = start + 2.0 * PI * j as f64 / nb as f64;
            mesh.push(to_xyz(g.bore_radius_m, ang, lay.z[l]), u32::MAX, (0.0, 0.0));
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
    for (layer, top) in [(0usize, false), (layers, true)] {
        let face = EndFace {
            outer: &rings[layer],
            ring_tooth: &ring_tooth,
            bore_points: nb,
            bore_radius_m: g.bore_radius_m,
            z_m: lay.z[layer],
            top,
        };
        face.add_to(&mut mesh);
    }
    mesh.normals = vertex_normals(&mesh.positions, &mesh.triangles, side_count);
    mesh
}

/// The tooth in slot `m` (slots counter-clockwise, slot m centred at m·2π/z).
fn slot_tooth(z: u32, member: Member, m: u32) -> u32 {
    match member {
        Member::Pinion => (z - m) % z,
        Member::Gear => m,
    }
}

/// Cartesian point of polar `(rad, ang)` at axial position `zz`, in f32.
fn to_xyz(rad: f64, ang: f64, zz: f64) -> [f32; 3] {
    [
        (rad * ang.cos()) as f32,
        (rad * ang.sin()) as f32,
        zz as f32,
    ]
}

/// A point of an outer ring.
struct RingPoint {
    radius: f64,
    /// Polar angle (unwrapped), carved.
    angle: f64,
    /// Polar angle before the carving (the end faces are zipped by it).
    healthy_angle: f64,
    /// (spall, wear) depth removed there, m.
    removed: (f64, f64),
}

/// One outer ring per layer: every tooth's outline turned to its slot and
/// the layer's twist, clamped to its break radius and carved ([`build`]).
fn outer_rings(
    pair: &GearPair,
    member: Member,
    faults: &FaultMap,
    lay: &Layout,
) -> Vec<Vec<RingPoint>> {
    let g = &pair.gears[member.index()];
    let z = g.teeth;
    lay.z
        .iter()
        .map(|&zz| {
            let u = zz / pair.face_width_m;
            let twist = section_twist(pair, member, zz);
            let mut pts = Vec::new();
            for m in 0..z {
                let tooth = slot_tooth(z, member, m);
                let (outline, loaded, surface) = &lay.outlines[tooth as usize];
                let centre = m as f64 * 2.0 * PI / z as f64;
                let r_break = faults.break_radius(g, member, tooth, u);
                for (k, p) in outline.iter().enumerate() {
                    let healthy_angle = centre + p[1] + twist;
                    let removed = if *surface && loaded.contains(&k) && p[0] <= r_break {
                        removed_m(pair, member, faults, tooth, p[0], u)
                    } else {
                        (0.0, 0.0)
                    };
                    pts.push(RingPoint {
                        radius: p[0].min(r_break),
                        angle: healthy_angle - (removed.0 + removed.1) / g.base_radius_m,
                        healthy_angle,
                        removed,
                    });
                }
            }
            pts
        })
        .collect()
}

/// An end face: the outer ring and the bore circle of one layer, zipped.
struct EndFace<'a> {
    outer: &'a [RingPoint],
    ring_tooth: &'a [u32],
    bore_points: usize,
    bore_radius_m: f64,
    z_m: f64,
    /// The end face (normal +z), else the start face (−z).
    top: bool,
}

impl EndFace<'_> {
    /// Add its vertices (separate from the side's: a sharp edge) and triangles.
    fn add_to(&self, mesh: &mut GearMesh) {
        let (outer, ring, nb) = (self.outer, self.outer.len(), self.bore_points);
        let o0 = mesh.positions.len() as u32;
        for (i, p) in outer.iter().enumerate() {
            mesh.push(
                to_xyz(p.radius, p.angle, self.z_m),
                self.ring_tooth[i],
                p.removed,
            );
        }
        let b0 = mesh.positions.len() as u32;
        let start = outer[0].healthy_angle;
        for j in 0..nb {
            let ang = start + 2.0 * PI * j as f64 / nb as f64;
            mesh.push(
                to_xyz(self.bore_radius_m, ang, self.z_m),
                u32::MAX,
                (0.0, 0.0),
            );
        }
        // Zipper the outer outline and the bore circle by the healthy angle
        // (monotonic; a pit's wall may step back).
        let (mut i, mut j) = (0usize, 0usize);
        let oa = |i: usize| -> f64 {
            if i < ring {
                outer[i].healthy_angle - start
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
            mesh.triangles.push(if self.top {
                [tri[0], tri[2], tri[1]]
            } else {
                tri
            });
        }
    }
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
    /// Add a vertex of tooth `tooth` (`u32::MAX`: the bore) with the
    /// (spall, wear) depth removed there.
    fn push(&mut self, xyz: [f32; 3], tooth: u32, removed: (f64, f64)) {
        self.positions.push(xyz);
        self.vertex_tooth.push(tooth);
        self.spall_m.push(removed.0 as f32);
        self.wear_m.push(removed.1 as f32);
    }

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
