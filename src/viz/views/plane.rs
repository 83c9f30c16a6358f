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
use crate::viz::plot::{self, rgb};

const ZONE: [u8; 3] = [150, 150, 150];
const PITCH: [u8; 3] = [110, 110, 230];
const TEXT: [u8; 3] = [200, 200, 200];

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

/// Width of the legend column right of the diagram (the load scale, the
/// extended contact and the missing material), px.
const LEGEND_PX: f64 = 150.0;

/// The diagram laid out in its panel: scene units are px at the design
/// window; the zone at true aspect, `k` px per mm.
struct Frame {
    /// Roll extent (mm), face width (mm), px per mm.
    lo: f64,
    hi: f64,
    width_mm: f64,
    k: f64,
    /// Left margin (face tick labels), px.
    left: f64,
    /// Ticks of the roll (mm) under the zone and of the face (mm) at its left.
    roll_ticks: Vec<f64>,
    face_ticks: Vec<f64>,
}

/// Ticks across the face width (mm) over `h` px: round ones a label apart,
/// else its ends and middle (16 mm over 74 px: 0, 8, 16).
fn face_ticks(width_mm: f64, h: f64) -> Vec<f64> {
    let t = plot::fitting_ticks(0.0, width_mm, h, |_| plot::Y_TICK_GAP);
    match t[..] {
        [a, b, ..] if (b - a) / width_mm * h >= plot::Y_TICK_GAP => t,
        _ => vec![0.0, 0.5 * width_mm, width_mm],
    }
}

/// Rows above the diagram: the value axis' title, then SAP / pitch / EAP.
const ABOVE: f64 = 2.0 * (plot::LABEL_H + 3.0);

impl Frame {
    fn new(ctx: &Ctx) -> Self {
        let (lo, hi) = roll_extent(ctx);
        let width_mm = ctx.main().case.pair.face_width_m * 1e3;
        let (pw, ph) = super::slot_px(ctx, super::Slot::Plane);
        let left = plot::label_width("00") + 8.0;
        let k = ((pw - left - LEGEND_PX - 16.0) / (hi - lo))
            .min((ph - ABOVE - plot::BOTTOM) / width_mm)
            .max(1.0);
        let roll_ticks =
            plot::fitting_ticks(lo, hi, (hi - lo) * k, |_| plot::label_width("00") + 10.0);
        Frame {
            lo,
            hi,
            width_mm,
            k,
            left,
            roll_ticks,
            face_ticks: face_ticks(width_mm, width_mm * k),
        }
    }

    /// Scene position of roll `r` mm, face position `z` mm.
    fn at(&self, r: f64, z: f64) -> [f32; 2] {
        [((r - self.lo) * self.k) as f32, (z * self.k) as f32]
    }

    fn size(&self) -> (f64, f64) {
        ((self.hi - self.lo) * self.k, self.width_mm * self.k)
    }

    /// The stored bounds: the diagram, its labels and the legend.
    fn bounds(&self) -> [f64; 4] {
        let (w, h) = self.size();
        [-self.left, -ABOVE, w + 16.0 + LEGEND_PX, h + plot::BOTTOM]
    }
}

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let [x0, y0, x1, y1] = Frame::new(ctx).bounds();
    let name = "Plane of action [mm]: contact lines by load per length";
    b.view(
        name,
        Spatial2DView::new(name).with_origin(format!("/{}", paths::PLANE)),
        vec![prop(&VisualBounds2D::new(rerun::datatypes::Range2D {
            x_range: rerun::datatypes::Range1D([x0, x1]),
            y_range: rerun::datatypes::Range1D([y0, y1]),
        }))],
    )
}

/// Every static label of the diagram: (anchor, text).
fn static_labels(ctx: &Ctx, f: &Frame) -> Vec<([f32; 2], String)> {
    let pair = &ctx.main().case.pair;
    let h = f.size().1;
    let mut v = Vec::new();
    // Ticks: roll under the zone, face width at its left.
    for t in &f.roll_ticks {
        let [x, _] = f.at(*t, 0.0);
        v.push(([x, (h + plot::X_TICK_DROP) as f32], format!("{t:.0}")));
    }
    for &t in &f.face_ticks {
        let [_, y] = f.at(f.lo, t);
        let text = if t.fract().abs() < 1e-9 {
            format!("{t:.0}")
        } else {
            format!("{t:.1}")
        };
        v.push((
            plot::centred_on(-4.0 - 0.5 * plot::label_width(&text), f64::from(y)),
            text,
        ));
    }
    // Centred under the whole panel (it is wider than the zone), in the
    // long words where they fit.
    let [bx0, _, bx1, _] = f.bounds();
    let long = "roll distance from T1 along the line of action [mm]";
    let title = if plot::label_width(long) <= bx1 - bx0 - 4.0 {
        long
    } else {
        "roll from T1 [mm]"
    };
    v.push((
        [
            (0.5 * (bx0 + bx1)) as f32,
            (h + plot::X_TICK_DROP + plot::LABEL_H + 3.0) as f32,
        ],
        title.into(),
    ));
    let title = "face [mm]";
    v.push((
        [
            (-f.left + 0.5 * plot::label_width(title)) as f32,
            -(ABOVE as f32),
        ],
        title.into(),
    ));
    // SAP, pitch point, EAP in the row above the zone, each lifted clear of
    // the one before (they are a few mm apart).
    let marks = [
        (pair.roll_start_m, "SAP"),
        (pair.roll_pitch_m, "pitch point"),
        (pair.roll_end_m, "EAP"),
    ];
    let mut taken: Vec<[f64; 4]> = v.iter().map(|(a, t)| plot::label_box(*a, t)).collect();
    for (r, t) in marks {
        let [x, _] = f.at(r * 1e3, 0.0);
        for row in [0.0, 1.0] {
            let at = [x, (-(plot::LABEL_H + 3.0) * (1.0 + row) + 2.0) as f32];
            let bx = plot::label_box(at, t);
            if !taken.iter().any(|o| plot::overlap(o, &bx)) {
                taken.push(bx);
                v.push((at, t.to_string()));
                break;
            }
        }
    }
    v
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let run = ctx.main();
    let pair = &run.case.pair;
    let f = Frame::new(ctx);
    let p = |k: &str| paths::join(paths::PLANE, k);
    let [s0, _] = f.at(pair.roll_start_m * 1e3, 0.0);
    let [e0, _] = f.at(pair.roll_end_m * 1e3, 0.0);
    let [pitch, _] = f.at(pair.roll_pitch_m * 1e3, 0.0);
    let hf = f.size().1;
    let h = hf as f32;
    rec.log_static(
        p("active_zone"),
        &rerun::LineStrips2D::new([[[s0, 0.0], [e0, 0.0], [e0, h], [s0, h], [s0, 0.0]]])
            .with_colors([rgb(ZONE)])
            .with_radii([rerun::Radius::new_ui_points(1.0)]),
    )?;
    rec.log_static(
        p("pitch_line"),
        &rerun::LineStrips2D::new([[[pitch, 0.0], [pitch, h]]])
            .with_colors([rgb(PITCH)])
            .with_radii([rerun::Radius::new_ui_points(1.0)]),
    )?;
    let mut ticks: Vec<[[f32; 2]; 2]> = Vec::new();
    for &t in &f.roll_ticks {
        let [x, _] = f.at(t, 0.0);
        ticks.push([[x, h], [x, h + 5.0]]);
    }
    for &t in &f.face_ticks {
        let [_, y] = f.at(f.lo, t);
        ticks.push([[-4.0, y], [0.0, y]]);
    }
    rec.log_static(
        p("ticks"),
        &rerun::LineStrips2D::new(ticks)
            .with_colors([rgb(TEXT)])
            .with_radii([rerun::Radius::new_ui_points(0.7)]),
    )?;
    let (at, text): (Vec<_>, Vec<_>) = static_labels(ctx, &f).into_iter().unzip();
    plot::labels(rec, p("labels"), at, text, TEXT)?;
    let Some(views) = &run.result.views else {
        return Err(anyhow::anyhow!("the run computed no animation frames"));
    };
    let fr = &views.frames;
    let top = fr.max_load_n_per_m();
    log_legend(rec, &f, top)?;
    // Every frame's contact lines and the broken tooth's mark, one column
    // each over the frames (one chunk instead of a log call per frame).
    let (mut strips, mut colors, mut radii, mut lengths): (
        Vec<[[f32; 2]; 2]>,
        Vec<_>,
        Vec<_>,
        Vec<usize>,
    ) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::with_capacity(fr.time_s.len()),
    );
    let (mut marks, mut mark_lengths) = (Vec::new(), Vec::with_capacity(fr.time_s.len()));
    for contacts in &fr.contacts {
        let before = strips.len();
        let mut broken: Option<[f32; 2]> = None;
        for c in contacts {
            let r = c.roll_m * 1e3;
            let (z0, z1) = (
                (c.z_m - 0.5 * fr.slice_width_m) * 1e3,
                (c.z_m + 0.5 * fr.slice_width_m) * 1e3,
            );
            strips.push([f.at(r, z0), f.at(r, z1)]);
            let (col, rad) = if c.missing {
                broken.get_or_insert(f.at(r, 0.5 * (z0 + z1)));
                (BROKEN, 1.0)
            } else if c.extended {
                (EXTENDED, 2.0)
            } else {
                (load_color(c.load_n_per_m, top), 2.0)
            };
            colors.push(rgb(col));
            radii.push(rerun::Radius::new_ui_points(rad));
        }
        lengths.push(strips.len() - before);
        // A frame without a broken tooth in contact shows no mark.
        marks.extend(broken);
        mark_lengths.push(usize::from(broken.is_some()));
    }
    let time_col = || rerun::TimeColumn::new_duration_secs("time", fr.time_s.iter().copied());
    rec.send_columns(
        paths::PLANE_CONTACT,
        [time_col()],
        rerun::LineStrips2D::update_fields()
            .with_strips(strips)
            .with_colors(colors)
            .with_radii(radii)
            .columns(lengths)?,
    )?;
    let n_marks = marks.len();
    rec.log_static(
        p("broken_tooth"),
        &rerun::Points2D::update_fields()
            .with_show_labels(true)
            .with_radii([rerun::Radius::new_ui_points(0.0)])
            .with_colors([rgb(BROKEN)]),
    )?;
    rec.send_columns(
        p("broken_tooth"),
        [time_col()],
        rerun::Points2D::update_fields()
            .with_positions(marks)
            .with_labels(std::iter::repeat_n("broken tooth", n_marks))
            .columns(mark_lengths)?,
    )?;
    Ok(())
}

/// Steps of the load scale's ramp.
const RAMP_STEPS: usize = 24;

/// The legend right of the diagram: the load per unit length as a colour
/// scale (0 to `top` N/m, ticks in N/mm), then the extended contact and
/// the missing material as swatches.
fn log_legend(rec: &rerun::RecordingStream, f: &Frame, top: f64) -> Result<()> {
    let p = |k: &str| paths::join(paths::PLANE, k);
    let (w, h) = f.size();
    let x0 = w + 16.0;
    let bar = 10.0;
    // The ramp fills the upper half of the diagram's height, highest load on top.
    let ramp_h = 0.5 * h;
    let mut strips = Vec::new();
    let mut colors = Vec::new();
    for i in 0..RAMP_STEPS {
        let u = (i as f64 + 0.5) / RAMP_STEPS as f64;
        let y = (1.0 - u) * ramp_h;
        strips.push([[x0 as f32, y as f32], [(x0 + bar) as f32, y as f32]]);
        colors.push(rgb(load_color(u * top, top)));
    }
    let step_px = (ramp_h / RAMP_STEPS as f64) as f32;
    let (mut at, mut text) = (Vec::new(), Vec::new());
    let top_nmm = top * 1e-3;
    // Round ticks where three fit a label apart, else the two ends.
    let mut ticks = plot::fitting_ticks(0.0, top_nmm, ramp_h, |_| plot::Y_TICK_GAP);
    if let [a, b, ..] = ticks[..]
        && (b - a) / top_nmm.max(1e-300) * ramp_h < plot::Y_TICK_GAP
    {
        ticks = vec![0.0, top_nmm];
    }
    for t in ticks {
        let y = (1.0 - t / top_nmm.max(1e-300)) * ramp_h;
        let s = format!("{t:.0}");
        at.push(plot::centred_on(
            x0 + bar + 4.0 + 0.5 * plot::label_width(&s),
            y,
        ));
        text.push(s);
    }
    let title = "load [N/mm]";
    at.push([
        (x0 + 0.5 * plot::label_width(title)) as f32,
        -(ABOVE as f32),
    ]);
    text.push(title.into());
    // The two swatches below the ramp, each with its label to its right.
    let mut swatches = Vec::new();
    let mut swatch_colors = Vec::new();
    for (k, (c, t)) in [(EXTENDED, "extended contact"), (BROKEN, "no material")]
        .into_iter()
        .enumerate()
    {
        let y = ramp_h + plot::LABEL_H + 6.0 + k as f64 * (plot::LABEL_H + 4.0);
        swatches.push([[x0 as f32, y as f32], [(x0 + bar) as f32, y as f32]]);
        swatch_colors.push(rgb(c));
        at.push(plot::centred_on(
            x0 + bar + 4.0 + 0.5 * plot::label_width(t),
            y,
        ));
        text.push(t.into());
    }
    rec.log_static(
        p("legend/ramp"),
        &rerun::LineStrips2D::new(strips)
            .with_colors(colors)
            .with_radii([rerun::Radius::new_scene_units(0.5 * step_px + 0.3)]),
    )?;
    rec.log_static(
        p("legend/swatches"),
        &rerun::LineStrips2D::new(swatches)
            .with_colors(swatch_colors)
            .with_radii([rerun::Radius::new_scene_units(4.0)]),
    )?;
    plot::labels(rec, p("legend/labels"), at, text, TEXT)
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let run = ctx.main();
    let mut g = format!(
        "**Plane of action** (true aspect, mm): the grey box is where involute contact can happen, from SAP (start of active profile, left) to EAP (end, right) along the line of action, across the {:.0} mm face width; the blue line is the pitch point. Each short bar is one slice in contact, coloured by its load per unit length of contact line at {:.0} N·m (the colour scale on the right, in N/mm). Scrub the time line: the contact lines of the helical pairs move left to right.",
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
        g += " Thin red bars (*no material*) mark where the broken tooth should carry and finds no material: its neighbours carry the load there.";
    }
    g
}
