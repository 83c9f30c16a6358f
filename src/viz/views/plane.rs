//! The plane of action as a diagram, at true aspect in mm: the active zone
//! (SAP to EAP along the line of action × the face width) with ticks, the
//! pitch line, every slice in contact coloured by its load per unit length,
//! the extended contact outside SAP–EAP in its own colour, and where the
//! broken tooth should carry but finds no material.

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Spatial2DView};
use rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D;

use super::gears::{BROKEN, EXTENDED, load_color};
use crate::viz::Ctx;
use crate::viz::board::{Board, prop};
use crate::viz::paths;
use crate::viz::plot::{self, nice_ticks, rgb};

const ZONE: [u8; 3] = [150, 150, 150];
const PITCH: [u8; 3] = [110, 110, 230];
const TEXT: [u8; 3] = [200, 200, 200];

/// The largest load per unit length over all frames, N/m (the colour scale's top).
pub fn max_load(fr: &crate::views::Frames) -> f64 {
    fr.contacts
        .iter()
        .flatten()
        .map(|c| c.load_n_per_m)
        .fold(0.0, f64::max)
}

/// Extent of the diagram in mm: (roll min, roll max) covering the zone and every contact.
fn roll_extent(ctx: &Ctx) -> (f64, f64) {
    let pair = &ctx.main().case.pair;
    let (mut lo, mut hi) = (pair.roll_start_m, pair.roll_end_m);
    if let Some(v) = &ctx.main().result.views {
        for c in v.frames.contacts.iter().flatten() {
            lo = lo.min(c.roll_m);
            hi = hi.max(c.roll_m);
        }
    }
    (lo * 1e3 - 1.0, hi * 1e3 + 1.0)
}

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let (lo, hi) = roll_extent(ctx);
    let w = ctx.main().case.pair.face_width_m * 1e3;
    let name = "Plane of action [mm]: contact lines by load per length";
    b.view(
        name,
        Spatial2DView::new(name).with_origin(format!("/{}", paths::PLANE)),
        vec![prop(&VisualBounds2D::new(rerun::datatypes::Range2D {
            x_range: rerun::datatypes::Range1D([lo - 5.0, hi + 0.75 * (hi - lo)]),
            y_range: rerun::datatypes::Range1D([-4.0, w + 5.0]),
        }))],
    )
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let run = ctx.main();
    let pair = &run.case.pair;
    let p = |k: &str| paths::join(paths::PLANE, k);
    let (s, e, pitch) = (
        (pair.roll_start_m * 1e3) as f32,
        (pair.roll_end_m * 1e3) as f32,
        (pair.roll_pitch_m * 1e3) as f32,
    );
    let w = (pair.face_width_m * 1e3) as f32;
    let (lo, hi) = roll_extent(ctx);
    rec.log_static(
        p("active_zone"),
        &rerun::LineStrips2D::new([[[s, 0.0], [e, 0.0], [e, w], [s, w], [s, 0.0]]])
            .with_colors([rgb(ZONE)])
            .with_radii([rerun::Radius::new_ui_points(1.0)]),
    )?;
    rec.log_static(
        p("pitch_line"),
        &rerun::LineStrips2D::new([[[pitch, 0.0], [pitch, w]]])
            .with_colors([rgb(PITCH)])
            .with_radii([rerun::Radius::new_ui_points(1.0)]),
    )?;
    plot::labels(
        rec,
        p("zone_labels"),
        vec![[s, -2.6], [e, -2.6], [pitch, -2.6]],
        vec!["SAP".into(), "EAP".into(), "pitch point".into()],
        TEXT,
    )?;
    // Ticks: roll every 1, 2 or 5 mm under the zone, face width at its left.
    let mut grid: Vec<[[f32; 2]; 2]> = Vec::new();
    let (mut at, mut text) = (Vec::new(), Vec::new());
    for t in nice_ticks(lo, hi, 10) {
        let x = t as f32;
        grid.push([[x, w], [x, w + 0.6]]);
        at.push([x, w + 0.7]);
        text.push(format!("{t:.0}"));
    }
    for t in nice_ticks(0.0, w as f64, 4) {
        let y = t as f32;
        grid.push([[lo as f32 - 0.6, y], [lo as f32, y]]);
        at.push([lo as f32 - 2.2, y - 0.7]);
        text.push(format!("{t:.0}"));
    }
    rec.log_static(
        p("ticks"),
        &rerun::LineStrips2D::new(grid)
            .with_colors([rgb(TEXT)])
            .with_radii([rerun::Radius::new_ui_points(0.7)]),
    )?;
    plot::labels(rec, p("tick_labels"), at, text, TEXT)?;
    plot::labels(
        rec,
        p("axis_titles"),
        vec![[(0.5 * (lo + hi)) as f32, w + 2.6], [lo as f32 - 2.2, -2.6]],
        vec![
            "roll distance from T1 along the line of action [mm]".into(),
            "face [mm]".into(),
        ],
        TEXT,
    )?;
    // Legend: the load scale, extended contact, missing material.
    let Some(views) = &run.result.views else {
        return Err(anyhow::anyhow!("the run computed no animation frames"));
    };
    let fr = &views.frames;
    let top = max_load(fr);
    let x0 = (hi + 0.06 * (hi - lo)) as f32;
    let mut strips = Vec::new();
    let mut colors = Vec::new();
    let (mut at, mut text) = (Vec::new(), Vec::new());
    // One row per entry, its label drawn under its swatch (the viewer puts
    // a point's label below it).
    let row = 0.2 * w;
    for (k, u) in [1.0, 0.5, 0.0].into_iter().enumerate() {
        let y = row * k as f32;
        strips.push([[x0, y], [x0 + 3.0, y]]);
        colors.push(rgb(load_color(u * top, top)));
        at.push([x0 + 1.5, y]);
        text.push(format!("{:.0} N/mm", u * top * 1e-3));
    }
    for (k, c, t) in [
        (3.0, EXTENDED, "extended contact"),
        (4.0, BROKEN, "broken tooth, no material"),
    ] {
        let y = row * k;
        strips.push([[x0, y], [x0 + 3.0, y]]);
        colors.push(rgb(c));
        at.push([x0 + 1.5, y]);
        text.push(t.to_string());
    }
    rec.log_static(
        p("legend/swatches"),
        &rerun::LineStrips2D::new(strips)
            .with_colors(colors)
            .with_radii([rerun::Radius::new_scene_units(0.35)]),
    )?;
    plot::labels(rec, p("legend/labels"), at, text, TEXT)?;
    for (i, contacts) in fr.contacts.iter().enumerate() {
        rec.set_duration_secs("time", fr.time_s[i]);
        let mut strips: Vec<[[f32; 2]; 2]> = Vec::with_capacity(contacts.len());
        let mut colors = Vec::with_capacity(contacts.len());
        let mut radii = Vec::with_capacity(contacts.len());
        let mut broken: Option<[f32; 2]> = None;
        for c in contacts {
            let r = (c.roll_m * 1e3) as f32;
            let (z0, z1) = (
                ((c.z_m - 0.5 * fr.slice_width_m) * 1e3) as f32,
                ((c.z_m + 0.5 * fr.slice_width_m) * 1e3) as f32,
            );
            strips.push([[r, z0], [r, z1]]);
            let (col, rad) = if c.missing {
                broken.get_or_insert([r, 0.5 * (z0 + z1)]);
                (BROKEN, 0.08)
            } else if c.extended {
                (EXTENDED, 0.16)
            } else {
                (load_color(c.load_n_per_m, top), 0.16)
            };
            colors.push(rgb(col));
            radii.push(rerun::Radius::new_scene_units(rad));
        }
        rec.log(
            paths::PLANE_CONTACT,
            &rerun::LineStrips2D::new(strips)
                .with_colors(colors)
                .with_radii(radii),
        )?;
        match broken {
            Some(at) => rec.log(
                p("broken_tooth"),
                &rerun::Points2D::new([at])
                    .with_labels(["broken tooth"])
                    .with_show_labels(true)
                    .with_radii([rerun::Radius::new_ui_points(0.0)])
                    .with_colors([rgb(BROKEN)]),
            )?,
            None => rec.log(p("broken_tooth"), &rerun::Clear::flat())?,
        }
    }
    rec.reset_time();
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let run = ctx.main();
    let mut g = format!(
        "**Plane of action** (true aspect, mm): the grey box is where involute contact can happen, from SAP (start of active profile, left) to EAP (end, right) along the line of action, across the {:.0} mm face width; the blue line is the pitch point. Each short bar is one slice in contact, coloured by its load per unit length of contact line at {:.0} N·m (scale on the right). Scrub the time line: the contact lines of the helical pairs move left to right.",
        run.case.pair.face_width_m * 1e3,
        run.case.operating.pinion_torque_nm
    );
    if let Some(l) = &run.result.loaded {
        let st = l.faulty.as_ref().unwrap_or(&l.healthy);
        g += &format!(
            " Cyan bars lie outside the box: extended contact, the next pair touching up to {:.2} mm before SAP and the last one up to {:.2} mm after EAP, because the loaded teeth deflect.",
            st.extended_m[0] * 1e3,
            st.extended_m[1] * 1e3
        );
    }
    if run.result.faulty.is_some() {
        g += " Thin red bars mark where the broken tooth should carry and finds no material: its neighbours carry the load there.";
    }
    g
}
