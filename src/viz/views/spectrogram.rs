//! The spectrogram of the (faulty) acceleration as a colour-mapped image
//! (`DepthImage` with a colormap: `Image` has none in 0.36, rerun-notes §4),
//! high frequencies at the top, with drawn axes and a cursor that follows the
//! time line.

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Spatial2DView};

use crate::viz::Ctx;
use crate::viz::board::{Board, prop};
use crate::viz::paths;
use crate::viz::plot::{Axes, rgb};

/// Dynamic range of the colours below the strongest cell, dB.
const RANGE_DB: f64 = 60.0;

/// Room right of the frame for the colour scale and its labels, px.
pub(crate) const COLOUR_SCALE_PX: f64 = 76.0;

fn axes(ctx: &Ctx, sg: &crate::analysis::views::Spectrogram) -> Axes {
    let hop = match sg.time_s.as_slice() {
        [a, b, ..] => b - a,
        _ => 1e-3,
    };
    let t0 = sg.time_s.first().copied().unwrap_or(0.0) - 0.5 * hop;
    let t1 = sg.time_s.last().copied().unwrap_or(1.0) + 0.5 * hop;
    let df = match sg.freq_hz.as_slice() {
        [a, b, ..] => b - a,
        _ => 1.0,
    };
    let f1 = sg.freq_hz.last().copied().unwrap_or(1.0) + 0.5 * df;
    let (w, h) = super::slot_px(ctx, super::Slot::Spectrogram);
    let w = w - COLOUR_SCALE_PX;
    Axes::new(
        (t0 * 1e3, t1 * 1e3),
        // Each row is a bin centred on its frequency: the image spans half
        // a bin below the first row.
        (-0.5 * df, f1),
        "time on the timeline [ms]",
        "frequency [Hz]",
    )
    .in_panel(w, h)
}

fn spectrogram<'a>(ctx: &'a Ctx) -> Option<&'a crate::analysis::views::Spectrogram> {
    ctx.main().result.views.as_ref().map(|v| &v.spectrogram)
}

fn title(ctx: &Ctx) -> String {
    let run = ctx.main();
    let which = if run.result.faulty.is_some() {
        "faulty"
    } else {
        "healthy"
    };
    let who = if run.name.is_empty() {
        String::new()
    } else {
        format!("{} ", run.name)
    };
    format!("Spectrogram, {who}{which} acceleration [dB re 1 µm/s², {RANGE_DB:.0} dB of colour]")
}

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let bounds = spectrogram(ctx).map(|s| axes(ctx, s).bounds_widened(COLOUR_SCALE_PX));
    let name = title(ctx);
    b.view(
        &name,
        Spatial2DView::new(name.clone()).with_origin(format!("/{}", paths::SPECTROGRAM)),
        bounds.map(|b| vec![prop(&b)]).unwrap_or_default(),
    )
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let Some(sg) = spectrogram(ctx) else {
        return Ok(());
    };
    let (cols, rows) = (sg.amplitude.len(), sg.freq_hz.len());
    if cols == 0 || rows == 0 {
        return Ok(());
    }
    let ax = axes(ctx, sg);
    let (width, height) = ax.size();
    ax.log(rec, &paths::join(paths::SPECTROGRAM, "axes"))?;
    let level = |a: &f64| (20.0 * (a / 1e-6).max(1e-12).log10()) as f32;
    let levels: Vec<Vec<f32>> = sg
        .amplitude
        .iter()
        .map(|c| c.iter().map(level).collect())
        .collect();
    let cell = [(width / cols as f64) as f32, (height / rows as f64) as f32];
    let top = log_levels(
        rec,
        &paths::join(paths::SPECTROGRAM, "image"),
        &levels,
        RANGE_DB as f32,
        cell,
    )?;
    log_colour_scale(
        rec,
        &paths::join(paths::SPECTROGRAM, "colour_scale"),
        (f64::from(top) - RANGE_DB, f64::from(top)),
        width,
        height,
    )?;
    // The cursor: a vertical line at each window's centre time.
    let cursor = paths::join(paths::SPECTROGRAM, "cursor");
    for &t in &sg.time_s {
        rec.set_duration_secs("time", t);
        let [x, _] = ax.map(t * 1e3, 0.0);
        rec.log(
            cursor.as_str(),
            &rerun::LineStrips2D::new([[[x, 0.0], [x, height as f32]]])
                .with_colors([rgb([255, 255, 255])])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                .with_draw_order(4.0),
        )?;
    }
    rec.reset_time();
    Ok(())
}

/// Levels in dB, `levels[column][row]` (time to the right, row 0 the lowest
/// frequency), as a `DepthImage` with the viridis colormap (`Image` has none
/// in 0.36, rerun-notes §4) spanning `range_db` below the highest level, each
/// cell `cell` view units wide and high. The simulation's and the measured
/// dashboard's spectrograms both use it. Nothing is logged for no cells.
/// Returns the top of the colour range, dB.
pub(crate) fn log_levels(
    rec: &rerun::RecordingStream,
    path: &str,
    levels: &[Vec<f32>],
    range_db: f32,
    cell: [f32; 2],
) -> Result<f32> {
    let cols = levels.len();
    let rows = levels.iter().map(Vec::len).min().unwrap_or(0);
    if cols == 0 || rows == 0 {
        return Ok(0.0);
    }
    let top = levels
        .iter()
        .flatten()
        .fold(f32::NEG_INFINITY, |a, b| a.max(*b));
    // Row 0 of the image is the highest frequency (y points down in a 2D view).
    let mut bytes = Vec::with_capacity(cols * rows * 4);
    for r in (0..rows).rev() {
        for col in levels {
            bytes.extend_from_slice(&col[r].max(top - range_db).to_le_bytes());
        }
    }
    rec.log_static(
        path,
        &rerun::Transform3D::from_scale([cell[0], cell[1], 1.0]),
    )?;
    rec.log_static(
        path,
        &rerun::DepthImage::from_data_type_and_bytes(
            bytes,
            [cols as u32, rows as u32],
            rerun::ChannelDatatype::F32,
        )
        .with_colormap(rerun::components::Colormap::Viridis)
        .with_depth_range([f64::from(top - range_db), f64::from(top)])
        .with_draw_order(-1.0),
    )?;
    Ok(top)
}

/// Steps of the colour scale's ramp.
const SCALE_STEPS: usize = 64;

/// The colour scale of levels `range` (dB) right of a frame `frame_w` ×
/// `height`: a viridis ramp (the same colormap and range as the image),
/// its ticks labelled in dB and "dB" above it.
pub(crate) fn log_colour_scale(
    rec: &rerun::RecordingStream,
    path: &str,
    (lo, hi): (f64, f64),
    frame_w: f64,
    height: f64,
) -> Result<()> {
    let (x0, bar) = (frame_w + 10.0, 12.0);
    // Row 0 is the top of the ramp: the highest level.
    let bytes: Vec<u8> = (0..SCALE_STEPS)
        .rev()
        .flat_map(|i| {
            let v = lo + (hi - lo) * (i as f64 + 0.5) / SCALE_STEPS as f64;
            (v as f32).to_le_bytes()
        })
        .collect();
    let ramp = format!("{path}/ramp");
    rec.log_static(
        ramp.as_str(),
        &rerun::Transform3D::from_translation_scale(
            [x0 as f32, 0.0, 0.0],
            rerun::Scale3D::from([bar as f32, (height / SCALE_STEPS as f64) as f32, 1.0]),
        ),
    )?;
    rec.log_static(
        ramp.as_str(),
        &rerun::DepthImage::from_data_type_and_bytes(
            bytes,
            [1, SCALE_STEPS as u32],
            rerun::ChannelDatatype::F32,
        )
        .with_colormap(rerun::components::Colormap::Viridis)
        .with_depth_range([lo, hi])
        .with_draw_order(-1.0),
    )?;
    let ticks =
        crate::viz::plot::fitting_ticks(lo, hi, height, |_| crate::viz::plot::LABEL_H + 6.0);
    let text: Vec<String> = ticks.iter().map(|t| format!("{t:.0}")).collect();
    let mut at: Vec<[f32; 2]> = ticks
        .iter()
        .zip(&text)
        .map(|(t, s)| {
            let y = (hi - t) / (hi - lo) * height;
            let x = x0 + bar + 4.0 + 0.5 * crate::viz::plot::label_width(s);
            [x as f32, (y - 1.0 - 0.5 * crate::viz::plot::LABEL_H) as f32]
        })
        .collect();
    let mut text = text;
    at.push([
        (x0 + 0.5 * bar) as f32,
        (-crate::viz::plot::LABEL_H - 3.0) as f32,
    ]);
    text.push("dB".into());
    crate::viz::plot::labels(rec, format!("{path}/labels"), at, text, [170, 170, 170])
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    match spectrogram(ctx) {
        Some(sg) => format!(
            "**Spectrogram**: frequency (up) against time on the timeline (right, ms), colour the level in dB re 1 µm/s² (the scale on the right; bright = strong), from windows {:.2} ms long (a quarter revolution). The mesh harmonics run as horizontal bands; a broken tooth adds a vertical broadband stripe once per revolution. The white line follows the time cursor.",
            sg.window_s * 1e3
        ),
        None => String::new(),
    }
}
