//! The gears in 3D: the whole pair framed by a stored camera, and a second
//! view close on the mesh zone; contact lines coloured by load, the mesh
//! force along the line of action, base circles and the line of action.

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Spatial3DView};
use rerun::external::re_sdk_types::blueprint::archetypes::{Background, EyeControls3D, LineGrid3D};
use rerun::external::re_sdk_types::blueprint::components::{BackgroundKind, Eye3DKind};

use crate::gear::fault::{FaultKind, FaultMap};
use crate::gear::mesh::GearMesh;
use crate::gear::{GearPair, Member};
use crate::viz::Ctx;
use crate::viz::board::{Board, Property, prop};
use crate::viz::paths;
use crate::viz::plot::rgb;

/// Colour of broken teeth and of slices that should carry but find no material.
pub const BROKEN: [u8; 3] = [230, 40, 30];
/// Colour of a spall's pit on the 3D flank (the bottom, where the mesh is
/// carved: [`GearMesh::spall_m`]): the broken tooth's red, material missing.
pub const PITTED: [u8; 3] = BROKEN;
/// Colour of a worn flank on the 3D mesh ([`GearMesh::wear_m`]).
pub const WORN: [u8; 3] = [190, 90, 230];
/// Colour of extended contact (outside the nominal path).
pub const EXTENDED: [u8; 3] = [40, 220, 230];

/// How far the 3D contact lines sit off the pinion flank, m.
const LIFT_M: f64 = 3e-4;

/// The colour of a slice carrying `load` of `max`: pale yellow to orange,
/// stopping short of the broken tooth's red.
pub fn load_color(load: f64, max: f64) -> [u8; 3] {
    let u = (load / max.max(1e-300)).clamp(0.0, 1.0);
    [255, (240.0 - 110.0 * u) as u8, (150.0 * (1.0 - u)) as u8]
}

/// A camera looking at `target` from `eye` (m), z up.
fn camera(eye: [f64; 3], target: [f64; 3]) -> Vec<Property> {
    let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
    vec![
        prop(
            &EyeControls3D::new()
                .with_kind(Eye3DKind::Orbital)
                .with_position(f(eye))
                .with_look_target(f(target))
                .with_eye_up([0.0f32, 0.0, 1.0]),
        ),
        prop(&Background::new(BackgroundKind::GradientDark)),
        prop(&LineGrid3D::new().with_visible(true).with_spacing(0.01f32)),
    ]
}

/// The camera of the whole pair and of the mesh zone: (eye, target).
pub fn cameras(pair: &GearPair) -> [([f64; 3], [f64; 3]); 2] {
    let a = pair.centre_distance_m;
    let (r1, r2) = (pair.gears[0].tip_radius_m, pair.gears[1].tip_radius_m);
    let b = pair.face_width_m;
    // Whole pair: the centre of the span from the pinion's left tip to the
    // gear's right tip, seen obliquely from the front at a distance that
    // fits the span into a 50° field of view.
    let (x0, x1) = (-r1, a + r2);
    let target = [0.5 * (x0 + x1), 0.0, 0.5 * b];
    let d = 0.85 * (x1 - x0);
    let whole = (
        [target[0], target[1] - 0.8 * d, target[2] + 0.6 * d],
        target,
    );
    // Mesh zone (the gear hidden): the pitch point at mid face, seen
    // obliquely across the plane of action from the gear's side and from
    // ahead along the line of action, so the pinion flanks facing the gear,
    // and the contact lines on them, are seen at an angle (from straight
    // above they are seen end-on, from along the line of action edge-on).
    let pp = pair.line_of_action_point(pair.roll_pitch_m);
    let (t1, t2) = (
        pair.line_of_action_point(0.0),
        pair.line_of_action_point(pair.line_of_action_m),
    );
    let l = (t2[0] - t1[0]).hypot(t2[1] - t1[1]).max(1e-300);
    let u = [(t2[0] - t1[0]) / l, (t2[1] - t1[1]) / l];
    let mut n = [-u[1], u[0]];
    if n[0] * (a - pp[0]) + n[1] * (0.0 - pp[1]) < 0.0 {
        n = [-n[0], -n[1]];
    }
    let t = [pp[0], pp[1], 0.5 * b];
    let d = 12.0 * pair.normal_module_m;
    let close = (
        [
            t[0] + d * (0.75 * n[0] + 0.45 * u[0]),
            t[1] + d * (0.75 * n[1] + 0.45 * u[1]),
            t[2] + 0.55 * d,
        ],
        t,
    );
    [whole, close]
}

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let [whole, close] = cameras(&ctx.main().case.pair);
    let marks = colour_words(&ctx.main().case.faults);
    let title = if ctx.comparing() {
        format!("Gears of {} ({marks})", ctx.main().name)
    } else {
        format!("Gears ({marks})")
    };
    let v1 = b.view(
        &title,
        Spatial3DView::new(title.clone()).with_origin(format!("/{}", paths::GEARS)),
        camera(whole.0, whole.1),
    );
    // The contact lines lie between touching flanks, where the gear's
    // teeth hide them: the close-up leaves the gear out and shows them on
    // the pinion's flanks.
    let name = "Mesh zone, close up, gear hidden (contact lines by load)";
    let v2 = b.view(
        name,
        Spatial3DView::new(name)
            .with_origin(format!("/{}", paths::GEARS))
            .with_contents(["$origin/**".to_string(), format!("- /{}", paths::GEAR)]),
        camera(close.0, close.1),
    );
    b.tabs(vec![v1, v2])
}

/// What the 3D view colours, in words for its title: "broken tooth red",
/// "pit red", "worn flank violet" for the faults of `faults`' kinds.
fn colour_words(faults: &[crate::gear::fault::FaultSpec]) -> String {
    let has = |f: fn(&FaultKind) -> bool| faults.iter().any(|s| f(&s.kind));
    let words: Vec<&str> = [
        (
            has(|k| matches!(k, FaultKind::Breakage(_))),
            "broken tooth red",
        ),
        (
            has(|k| matches!(k, FaultKind::Crack(_))),
            "cracked tooth red",
        ),
        (has(|k| matches!(k, FaultKind::Spall(_))), "pit red"),
        (
            has(|k| matches!(k, FaultKind::Wear(_))),
            "worn flank violet",
        ),
    ]
    .into_iter()
    .filter_map(|(on, w)| on.then_some(w))
    .collect();
    if words.is_empty() {
        "no fault".to_string()
    } else {
        words.join(", ")
    }
}

/// The part of a mesh a colour marks.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    Plain,
    /// A broken or cracked tooth (every triangle of it).
    Broken,
    /// The bottom of a pit (every vertex carved by a spall).
    Pitted,
    /// Worn flank (every vertex carved by the wear).
    Worn,
}

impl Part {
    const MARKED: [(Part, &'static str, [u8; 3]); 3] = [
        (Part::Broken, "broken", BROKEN),
        (Part::Pitted, "pitted", PITTED),
        (Part::Worn, "worn", WORN),
    ];
}

/// Which part triangle `t` of `m` is.
fn part_of(m: &GearMesh, faults: &FaultMap, member: Member, t: &[u32; 3]) -> Part {
    let broken = |v: u32| {
        let k = m.vertex_tooth[v as usize];
        k != u32::MAX
            && faults
                .on_tooth(member, k)
                .any(|f| matches!(f.kind, FaultKind::Breakage(_) | FaultKind::Crack(_)))
    };
    let carved = |depths: &[f32]| {
        t.iter()
            .all(|&v| depths.get(v as usize).is_some_and(|&d| d > 0.0))
    };
    if t.iter().all(|&v| broken(v)) {
        Part::Broken
    } else if carved(&m.spall_m) {
        Part::Pitted
    } else if carved(&m.wear_m) {
        Part::Worn
    } else {
        Part::Plain
    }
}

/// `tris` of `m` as a mesh of their own vertices (per-vertex colours on
/// shared vertices would run a red wedge from a stump to the bore) in `colour`.
fn sub_mesh(m: &GearMesh, tris: &[[u32; 3]], colour: [u8; 3]) -> rerun::Mesh3D {
    let mut index = std::collections::HashMap::new();
    let (mut pos, mut nor) = (Vec::new(), Vec::new());
    let mut out = Vec::with_capacity(tris.len());
    for t in tris {
        out.push(t.map(|v| {
            *index.entry(v).or_insert_with(|| {
                pos.push(m.positions[v as usize]);
                nor.push(m.normals[v as usize]);
                (pos.len() - 1) as u32
            })
        }));
    }
    rerun::Mesh3D::new(pos)
        .with_vertex_normals(nor)
        .with_triangle_indices(out.iter().map(tri))
        .with_albedo_factor(rerun::datatypes::Rgba32::from_rgb(
            colour[0], colour[1], colour[2],
        ))
}

fn tri(t: &[u32; 3]) -> rerun::TriangleIndices {
    rerun::TriangleIndices(rerun::datatypes::UVec3D(*t))
}

/// A gear's mesh in `base` colour and, apart, its marked parts (broken
/// teeth, pit bottoms, worn flanks), each with its entity name.
fn mesh3d(
    m: &GearMesh,
    faults: &FaultMap,
    member: Member,
    base: [u8; 3],
) -> (rerun::Mesh3D, Vec<(&'static str, rerun::Mesh3D)>) {
    let parts: Vec<Part> = (m.triangles.iter())
        .map(|t| part_of(m, faults, member, t))
        .collect();
    let of = |p: Part| -> Vec<[u32; 3]> {
        (m.triangles.iter().zip(&parts))
            .filter(|(_, q)| **q == p)
            .map(|(t, _)| *t)
            .collect()
    };
    let whole = rerun::Mesh3D::new(m.positions.iter().copied())
        .with_vertex_normals(m.normals.iter().copied())
        .with_triangle_indices(of(Part::Plain).iter().map(tri))
        .with_albedo_factor(rerun::datatypes::Rgba32::from_rgb(
            base[0], base[1], base[2],
        ));
    let marked = (Part::MARKED.iter())
        .filter_map(|&(p, name, colour)| {
            let tris = of(p);
            (!tris.is_empty()).then(|| (name, sub_mesh(m, &tris, colour)))
        })
        .collect();
    (whole, marked)
}

/// The two meshes, each with its marked parts as children (they turn with
/// their gear), and the base circles and line of action, all static.
fn log_solids(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let case = ctx.main().case;
    let pair = &case.pair;
    let faults = FaultMap::new(&case.faults);
    rec.log_static(paths::GEARS, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    for (path, mesh, member, colour) in [
        (
            paths::PINION,
            ctx.meshes[0],
            Member::Pinion,
            [150, 160, 175],
        ),
        (paths::GEAR, ctx.meshes[1], Member::Gear, [190, 175, 140]),
    ] {
        let (whole, marked) = mesh3d(mesh, &faults, member, colour);
        rec.log_static(path, &whole)?;
        for (name, part) in marked {
            rec.log_static(paths::join(path, name), &part)?;
        }
    }
    // Base circles and the line of action, static guides.
    let a = pair.centre_distance_m as f32;
    let circle = |cx: f32, r: f64| -> Vec<[f32; 3]> {
        (0..=128)
            .map(|i| {
                let t = i as f64 / 128.0 * std::f64::consts::TAU;
                [cx + (r * t.cos()) as f32, (r * t.sin()) as f32, 0.0]
            })
            .collect()
    };
    let t1 = pair.line_of_action_point(0.0);
    let t2 = pair.line_of_action_point(pair.line_of_action_m);
    rec.log_static(
        paths::GUIDES,
        &rerun::LineStrips3D::new([
            circle(0.0, pair.gears[0].base_radius_m),
            circle(a, pair.gears[1].base_radius_m),
            vec![
                [t1[0] as f32, t1[1] as f32, 0.0],
                [t2[0] as f32, t2[1] as f32, 0.0],
            ],
        ])
        .with_colors([rgb([120, 120, 120])])
        .with_radii([rerun::Radius::new_ui_points(0.5)]),
    )?;
    Ok(())
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let run = ctx.main();
    let (case, result) = (run.case, run.result);
    let pair = &case.pair;
    log_solids(rec, ctx)?;
    let a = pair.centre_distance_m as f32;
    let t1 = pair.line_of_action_point(0.0);
    let t2 = pair.line_of_action_point(pair.line_of_action_m);
    let Some(views) = &result.views else {
        return Err(anyhow::anyhow!("the run computed no animation frames"));
    };
    let fr = &views.frames;
    let times = &fr.time_s;
    let axis = rerun::datatypes::Vec3D::new(0.0, 0.0, 1.0);
    let rot = |a: f64| rerun::RotationAxisAngle::new(axis, rerun::Angle::from_radians(a as f32));
    let time_col = || rerun::TimeColumn::new_duration_secs("time", times.iter().copied());
    rec.log_static(
        paths::GEAR_AXIS,
        &rerun::Transform3D::from_translation([a, 0.0, 0.0]),
    )?;
    // Each member's rotation about its own axis, one row per frame.
    for (path, member) in [(paths::PINION, 0), (paths::GEAR, 1)] {
        let angle = |p: &(f64, f64)| if member == 0 { p.0 } else { p.1 };
        rec.send_columns(
            path,
            [time_col()],
            rerun::Transform3D::update_fields()
                .with_many_rotation_axis_angle(fr.poses.iter().map(|p| rot(angle(p))))
                .columns_of_unit_batches()?,
        )?;
    }
    let max_load = fr.max_load_n_per_m();
    let cond = result.faulty.as_ref().unwrap_or(&result.healthy);
    let (s, co) = pair.working_pressure_angle_rad.sin_cos();
    // Unit vector along the line of action from T1 to T2: the pinion
    // flank's outward normal at a contact point (its centre of curvature is
    // T1). The contact lines are lifted off the pinion flank by `LIFT`, so
    // they lie on it, not inside it, where the gear is hidden.
    let (dx, dy) = (t2[0] - t1[0], t2[1] - t1[1]);
    let norm = dx.hypot(dy).max(1e-300);
    let lift = [LIFT_M * dx / norm, LIFT_M * dy / norm];
    // Every frame's contact lines and mesh force, one column each over the
    // frames (one chunk instead of a log call per frame); the styles that do
    // not change from frame to frame are stored once, static.
    let (mut strips, mut colors, mut lengths): (Vec<[[f32; 3]; 2]>, Vec<rerun::Color>, Vec<usize>) =
        (Vec::new(), Vec::new(), Vec::with_capacity(times.len()));
    let (mut arrows, mut origins, mut arrow_lengths) =
        (Vec::new(), Vec::new(), Vec::with_capacity(times.len()));
    for (i, contacts) in fr.contacts.iter().enumerate() {
        let before = strips.len();
        let (mut fsum, mut fx, mut fy, mut fz) = (0.0, 0.0, 0.0, 0.0);
        for c in contacts.iter().filter(|c| !c.missing) {
            let p = pair.line_of_action_point(c.roll_m);
            let p = [p[0] + lift[0], p[1] + lift[1]];
            let (z0, z1) = (
                (c.z_m - 0.5 * fr.slice_width_m) as f32,
                (c.z_m + 0.5 * fr.slice_width_m) as f32,
            );
            strips.push([
                [p[0] as f32, p[1] as f32, z0],
                [p[0] as f32, p[1] as f32, z1],
            ]);
            colors.push(rgb(if c.extended {
                EXTENDED
            } else {
                load_color(c.load_n_per_m, max_load)
            }));
            fsum += c.load_n_per_m;
            fx += c.load_n_per_m * p[0];
            fy += c.load_n_per_m * p[1];
            fz += c.load_n_per_m * c.z_m;
        }
        lengths.push(strips.len() - before);
        // A frame without load shows no arrow (an empty batch at its time).
        if fsum > 0.0 {
            // Force on the gear along the line of action at the load centre, 1 cm per 10 kN.
            let idx = ((times[i] / cond.response.dt_s) as usize)
                .min(cond.response.force_n.len().saturating_sub(1));
            let f = cond.response.force_n.get(idx).copied().unwrap_or(0.0);
            let len = (f / 1e4 * 0.01) as f32;
            arrows.push([len * s as f32, len * co as f32, 0.0]);
            origins.push([(fx / fsum) as f32, (fy / fsum) as f32, (fz / fsum) as f32]);
        }
        arrow_lengths.push(usize::from(fsum > 0.0));
    }
    rec.log_static(
        paths::CONTACT_3D,
        &rerun::LineStrips3D::update_fields().with_radii([rerun::Radius::new_ui_points(2.5)]),
    )?;
    rec.send_columns(
        paths::CONTACT_3D,
        [time_col()],
        rerun::LineStrips3D::update_fields()
            .with_strips(strips)
            .with_colors(colors)
            .columns(lengths)?,
    )?;
    rec.log_static(
        paths::MESH_FORCE,
        &rerun::Arrows3D::update_fields()
            .with_colors([rgb([30, 120, 255])])
            .with_radii([rerun::Radius::new_ui_points(2.0)]),
    )?;
    rec.send_columns(
        paths::MESH_FORCE,
        [time_col()],
        rerun::Arrows3D::update_fields()
            .with_vectors(arrows)
            .with_origins(origins)
            .columns(arrow_lengths)?,
    )?;
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let f = ctx.main().case.faults.first();
    format!(
        "**Gears** (3D; tab *Mesh zone* for a close-up with the gear hidden, so the contact lines show on the pinion's flanks; in the whole view the gear's teeth cover them): {}. Scrub the time line: the contact lines sweep diagonally across the flanks (helical teeth), pale yellow with little load to orange with the most, cyan where the contact extends beyond the nominal path under load. The blue arrow is the mesh force along the line of action (1 cm per 10 kN).",
        match f {
            Some(f) => {
                let drawn = match f.kind {
                    FaultKind::Breakage(_) | FaultKind::Crack(_) => "drawn red",
                    FaultKind::Spall(_) => {
                        "carved into the loaded flank, the pit's bottom drawn red (a pit of a tenth of a millimetre is hard to see by its shape alone)"
                    }
                    FaultKind::Wear(_) => {
                        "carved into the loaded flank, the worn flank drawn violet"
                    }
                };
                let tooth = if f.kind.all_teeth() {
                    "every tooth".to_string()
                } else {
                    format!("tooth {}", f.tooth)
                };
                format!("{} on {} {tooth}, {drawn}", f.kind, f.on.name())
            }
            None => "no fault".to_string(),
        }
    )
}
