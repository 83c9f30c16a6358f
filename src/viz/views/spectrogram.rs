//! The spectrogram of the (faulty) acceleration as a colour-mapped image
//! (`DepthImage` with a colormap: `Image` has none in 0.36, rerun-notes §4),
//! high frequencies at the top, with drawn axes and a cursor that follows the
//! time line.

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Spatial2DView};

use crate::viz::Ctx;
use crate::viz::board::{Board, prop};
use crate::viz::paths;
use crate::viz::plot::{Axes, HEIGHT, WIDTH, rgb};

/// Dynamic range of the colours below the strongest cell, dB.
const RANGE_DB: f64 = 60.0;

fn axes(sg: &crate::views::Spectrogram) -> Axes {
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
    Axes::new(
        (t0 * 1e3, t1 * 1e3),
        // Each row is a bin centred on its frequency: the image spans half
        // a bin below the first row.
        (-0.5 * df, f1),
        "time [ms]",
        "frequency [Hz]",
    )
}

fn spectrogram<'a>(ctx: &'a Ctx) -> Option<&'a crate::views::Spectrogram> {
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
    let bounds = spectrogram(ctx).map(|s| axes(s).bounds());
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
    let ax = axes(sg);
    ax.log(rec, &paths::join(paths::SPECTROGRAM, "axes"))?;
    let level = |a: &f64| (20.0 * (a / 1e-6).max(1e-12).log10()) as f32;
    let levels: Vec<Vec<f32>> = sg
        .amplitude
        .iter()
        .map(|c| c.iter().map(level).collect())
        .collect();
    let cell = [(WIDTH / cols as f64) as f32, (HEIGHT / rows as f64) as f32];
    log_levels(
        rec,
        &paths::join(paths::SPECTROGRAM, "image"),
        &levels,
        RANGE_DB as f32,
        cell,
    )?;
    // The cursor: a vertical line at each window's centre time.
    let cursor = paths::join(paths::SPECTROGRAM, "cursor");
    for &t in &sg.time_s {
        rec.set_duration_secs("time", t);
        let [x, _] = ax.map(t * 1e3, 0.0);
        rec.log(
            cursor.as_str(),
            &rerun::LineStrips2D::new([[[x, 0.0], [x, HEIGHT as f32]]])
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
pub(crate) fn log_levels(
    rec: &rerun::RecordingStream,
    path: &str,
    levels: &[Vec<f32>],
    range_db: f32,
    cell: [f32; 2],
) -> Result<()> {
    let cols = levels.len();
    let rows = levels.iter().map(Vec::len).min().unwrap_or(0);
    if cols == 0 || rows == 0 {
        return Ok(());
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
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    match spectrogram(ctx) {
        Some(sg) => format!(
            "**Spectrogram**: frequency (up) against time (right), colour the level in dB (bright = strong), from windows {:.2} ms long (a quarter revolution). The mesh harmonics run as horizontal bands; a broken tooth adds a vertical broadband stripe once per revolution. The white line follows the time cursor.",
            sg.window_s * 1e3
        ),
        None => String::new(),
    }
}
