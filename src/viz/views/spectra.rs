//! Spectra as true line plots with drawn axes (2D views, `viz::plot`): the
//! acceleration spectrum in dB re 1 µm/s² (ISO 1683) with the mesh
//! harmonics and their sidebands marked and labelled with their order
//! (`2f_m − 1f_r`), the order spectrum, the envelope spectrum with the
//! rotation harmonics, the cepstrum with the rahmonics of the pinion period,
//! and the DTE spectrum. Every line sits at its frequency (no bars: a bar's
//! abscissa is its left edge in 0.36, rerun-notes §2), and hovering a mark
//! shows its order and frequency.

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Spatial2DView};

use crate::signal::{Line, Spectrum};
use crate::viz::board::{Board, prop};
use crate::viz::paths;
use crate::viz::plot::{Axes, rgb};
use crate::viz::{Ctx, Trace};

/// Markers drawn over the spectra: mesh harmonics and their sidebands.
const MESH_MARK: [u8; 3] = [240, 240, 240];
const SIDEBAND_MARK: [u8; 3] = [250, 215, 40];
/// Dynamic range of the dB spectra below their strongest line.
pub const DB_RANGE: f64 = 80.0;
/// Points a spectrum line keeps at most (max-pooled, so every line survives).
const MAX_POINTS: usize = 1600;

/// The kinds of spectrum, in the order of their tabs.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Acceleration,
    /// The acceleration spectrum around the `h`-th mesh harmonic, every
    /// condition overlaid: each sideband labelled by its order.
    Sidebands(u32),
    Order,
    Envelope,
    Cepstrum,
    Dte,
}

const KINDS: [Kind; 7] = [
    Kind::Acceleration,
    Kind::Sidebands(1),
    Kind::Sidebands(2),
    Kind::Order,
    Kind::Envelope,
    Kind::Cepstrum,
    Kind::Dte,
];

/// Shaft orders either side of a mesh harmonic in its close-up.
const CLOSE_UP_ORDERS: f64 = 4.5;

impl Kind {
    fn key(self) -> &'static str {
        match self {
            Kind::Acceleration => "acceleration",
            Kind::Sidebands(1) => "sidebands1",
            Kind::Sidebands(_) => "sidebands2",
            Kind::Order => "order",
            Kind::Envelope => "envelope",
            Kind::Cepstrum => "cepstrum",
            Kind::Dte => "dte",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Kind::Acceleration => "Acceleration spectrum [dB re 1 µm/s² vs Hz]",
            Kind::Sidebands(1) => "Sidebands of 1f_m, every condition [dB re 1 µm/s² vs Hz]",
            Kind::Sidebands(_) => "Sidebands of 2f_m, every condition [dB re 1 µm/s² vs Hz]",
            Kind::Order => "Order spectrum [dB re 1 µm/s² vs pinion order]",
            Kind::Envelope => "Envelope spectrum of the band f_m ± 3.5 f_r [m/s² vs Hz]",
            Kind::Cepstrum => "Cepstrum [vs quefrency ms; rahmonics k/f_r]",
            Kind::Dte => "DTE spectrum [µm vs Hz]",
        }
    }

    /// (x, y) of the curve of `c`, max-pooled.
    fn curve(self, t: &Trace) -> (Vec<f64>, Vec<f64>) {
        let c = t.cond;
        let (fm, fr) = (
            c.sidebands.mesh_frequency_hz,
            c.sidebands.rotation_frequency_hz,
        );
        match self {
            Kind::Acceleration => pooled(&c.spectrum_acc, 3.5 * fm, db),
            Kind::Sidebands(h) => {
                let (lo, hi) = close_up(h, fm, fr);
                let (x, y): (Vec<f64>, Vec<f64>) = c
                    .spectrum_acc
                    .freq_hz
                    .iter()
                    .zip(&c.spectrum_acc.amplitude)
                    .filter(|(f, _)| (lo..=hi).contains(*f))
                    .map(|(f, a)| (*f, db(*a)))
                    .unzip();
                pool(&x, &y)
            }
            Kind::Order => {
                let (x, y) = pooled(&c.spectrum_acc, 3.5 * fm, db);
                (x.iter().map(|f| f / fr).collect(), y)
            }
            Kind::Envelope => pooled(&c.envelope_spectrum, ENVELOPE_ORDERS * fr, |a| a),
            Kind::Cepstrum => {
                let q = crate::viz::measured::cepstrum_ms(&c.cepstrum, fr);
                pool(&q.freq_hz, &q.amplitude)
            }
            Kind::Dte => pooled(&c.spectrum_dte, 3.5 * fm, |a| a * 1e6),
        }
    }

    /// The marks of `c`.
    fn marks(self, t: &Trace) -> Vec<Mark> {
        let c = t.cond;
        let fr = c.sidebands.rotation_frequency_hz;
        let z1 = (c.sidebands.mesh_frequency_hz / fr).round();
        let order_mark = |l: &Line| {
            let order = l.harmonic as f64 * z1 + l.order as f64;
            let (x, short) = match self {
                Kind::Order => (l.found_hz / fr, format!("{order:.0}")),
                // In a close-up the harmonic is named once, each sideband by its order.
                Kind::Sidebands(_) if l.order != 0 => (l.found_hz, format!("{:+}", l.order)),
                _ => (l.found_hz, line_name(l)),
            };
            let full = format!(
                "{}: order {order:.0}, {:.1} Hz, {:.1} dB",
                line_name(l),
                l.found_hz,
                db(l.amplitude)
            );
            let colour = if l.order == 0 {
                MESH_MARK
            } else {
                SIDEBAND_MARK
            };
            // Labelled where there is room, by rank: the harmonics, then
            // the sidebands by their order (all on hover).
            Mark {
                x,
                y: db(l.amplitude),
                short,
                full,
                rank: l.order.unsigned_abs(),
                colour,
            }
        };
        match self {
            Kind::Acceleration | Kind::Order => c.sidebands.lines.iter().map(order_mark).collect(),
            Kind::Sidebands(h) => c
                .sidebands
                .lines
                .iter()
                .filter(|l| l.harmonic == h as i32)
                .map(order_mark)
                .collect(),
            Kind::Envelope => (1..=crate::signal::MESH_BAND_ORDERS as u32)
                .map(|k| {
                    let f = k as f64 * fr;
                    let a = at(&c.envelope_spectrum, f, 0.3 * fr);
                    Mark {
                        x: f,
                        y: a,
                        short: format!("{k}f_r"),
                        full: format!("{k}f_r: {f:.1} Hz, {a:.3} m/s²"),
                        rank: k,
                        colour: SIDEBAND_MARK,
                    }
                })
                .collect(),
            Kind::Cepstrum => {
                let (q, v) = &c.cepstrum;
                (1..=5)
                    .map(|k| {
                        let qk = k as f64 / fr;
                        // The largest value within ±2 % of the rahmonic.
                        let y = q
                            .iter()
                            .zip(v)
                            .filter(|(x, _)| (**x - qk).abs() <= 0.02 * qk)
                            .map(|(_, y)| *y)
                            .fold(f64::NEG_INFINITY, f64::max);
                        Mark {
                            x: qk * 1e3,
                            y,
                            short: format!("{k}/f_r"),
                            full: format!("rahmonic {k}/f_r: {:.2} ms", qk * 1e3),
                            rank: k,
                            colour: SIDEBAND_MARK,
                        }
                    })
                    .filter(|m| m.y.is_finite())
                    .collect()
            }
            Kind::Dte => (1..=3)
                .map(|k| {
                    let f = k as f64 * c.sidebands.mesh_frequency_hz;
                    let a = at(&c.spectrum_dte, f, 0.3 * fr) * 1e6;
                    Mark {
                        x: f,
                        y: a,
                        short: format!("{k}f_m"),
                        full: format!("{k}f_m: {f:.1} Hz, {a:.3} µm"),
                        rank: 0,
                        colour: MESH_MARK,
                    }
                })
                .collect(),
        }
    }

    /// Whether the ordinate is a level in dB (its range is then fixed below the top).
    fn in_db(self) -> bool {
        matches!(self, Kind::Acceleration | Kind::Order | Kind::Sidebands(_))
    }

    /// Whether one view overlays every condition (else one view per
    /// condition): the close-ups always, every spectrum in the comparison
    /// layout (two spectra of a comparison are read on one axis, never as
    /// two tabs that cannot be seen together).
    fn overlaid(self, ctx: &Ctx) -> bool {
        matches!(self, Kind::Sidebands(_)) || ctx.look.layout == crate::viz::Layout::Compare
    }

    fn x_title(self) -> &'static str {
        match self {
            Kind::Acceleration | Kind::Sidebands(_) | Kind::Envelope | Kind::Dte => {
                "frequency [Hz]"
            }
            Kind::Order => "order [per pinion revolution]",
            Kind::Cepstrum => "quefrency [ms]",
        }
    }

    fn y_title(self) -> &'static str {
        match self {
            Kind::Acceleration | Kind::Order | Kind::Sidebands(_) => "dB re 1 µm/s²",
            Kind::Envelope => "m/s²",
            Kind::Cepstrum => "real cepstrum [-]",
            Kind::Dte => "µm",
        }
    }
}

/// A marked line: where, its short label (shown where there is room, by
/// `rank`, lowest first) and its full label (on hover).
struct Mark {
    x: f64,
    y: f64,
    short: String,
    full: String,
    rank: u32,
    colour: [u8; 3],
}

/// Rotation orders the envelope spectrum shows: it demodulates the band
/// f_m ± ([`crate::signal::MESH_BAND_ORDERS`] + ½) f_r, which carries the
/// rotation harmonics up to that order (its marks) and nothing beyond it
/// but their mixing products; one order more is shown for context.
const ENVELOPE_ORDERS: f64 = crate::signal::MESH_BAND_ORDERS as f64 + 1.0;

/// The abscissa of the close-up of the `h`-th mesh harmonic, Hz.
fn close_up(h: u32, fm: f64, fr: f64) -> (f64, f64) {
    let c = f64::from(h) * fm;
    (c - CLOSE_UP_ORDERS * fr, c + CLOSE_UP_ORDERS * fr)
}

/// Level in dB re 1 µm/s² (ISO 1683).
fn db(a: f64) -> f64 {
    20.0 * (a / 1e-6).max(1e-12).log10()
}

/// The spectrum's amplitude at `f`: the largest bin within `tol`.
fn at(s: &Spectrum, f: f64, tol: f64) -> f64 {
    s.freq_hz
        .iter()
        .zip(&s.amplitude)
        .filter(|(x, _)| (**x - f).abs() <= tol)
        .map(|(_, a)| *a)
        .fold(0.0, f64::max)
}

/// The spectrum up to `fmax`, amplitudes mapped by `f`, max-pooled.
pub(crate) fn pooled(s: &Spectrum, fmax: f64, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let n = s.freq_hz.iter().take_while(|x| **x <= fmax).count();
    let y: Vec<f64> = s.amplitude[..n].iter().map(|a| f(*a)).collect();
    pool(&s.freq_hz[..n], &y)
}

/// At most [`MAX_POINTS`] points: each group of bins keeps its largest (at its own abscissa).
fn pool(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    let group = n.div_ceil(MAX_POINTS).max(1);
    (0..n)
        .step_by(group)
        .map(|i| {
            let j = (i..(i + group).min(n))
                .max_by(|&p, &q| y[p].total_cmp(&y[q]))
                .unwrap_or(i);
            (x[j], y[j])
        })
        .unzip()
}

/// The name of a mesh line by its order: `2f_m`, `2f_m + 1f_r`, `2f_m − 3f_r`.
pub fn line_name(l: &Line) -> String {
    match l.order {
        0 => format!("{}f_m", l.harmonic),
        j if j > 0 => format!("{}f_m + {}f_r", l.harmonic, j),
        j => format!("{}f_m − {}f_r", l.harmonic, -j),
    }
}

/// The axes of `kind`, shared by every trace so that views compare.
fn axes(ctx: &Ctx, kind: Kind) -> Axes {
    let curves: Vec<(Vec<f64>, Vec<f64>)> = ctx.traces.iter().map(|t| kind.curve(t)).collect();
    let x_hi = curves
        .iter()
        .filter_map(|c| c.0.last().copied())
        .fold(0.0, f64::max);
    let x_lo = curves
        .iter()
        .filter_map(|c| c.0.first().copied())
        .fold(f64::INFINITY, f64::min)
        .min(x_hi);
    let (y_lo, y_hi) = curves
        .iter()
        .flat_map(|c| c.1.iter())
        .copied()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let (lo, hi) = if kind.in_db() {
        let top = (y_hi / 10.0).ceil() * 10.0;
        (top - DB_RANGE, top + 5.0)
    } else if kind == Kind::Cepstrum {
        let pad = 0.05 * (y_hi - y_lo);
        (y_lo - pad, y_hi + 3.0 * pad)
    } else {
        (0.0, 1.1 * y_hi)
    };
    let x0 = match kind {
        Kind::Cepstrum | Kind::Sidebands(_) => x_lo,
        _ => 0.0,
    };
    let (w, h) = super::slot_px(ctx, super::Slot::Spectra);
    // A fault on the gear is analysed against the gear shaft: its orders
    // (and sidebands) are per gear revolution.
    let r = ctx.main().result;
    let x_title = match kind {
        Kind::Order
            if (r.fault_rotation_frequency_hz - r.rotation_frequency_hz).abs()
                > 1e-9 * r.rotation_frequency_hz =>
        {
            "order [per gear revolution]"
        }
        _ => kind.x_title(),
    };
    Axes::new((x0, x_hi), (lo, hi), x_title, kind.y_title()).in_panel(w, h)
}

fn origin(kind: Kind, t: &Trace) -> String {
    format!("{}/{}/{}", paths::SPECTRUM, kind.key(), t.key)
}

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let mut tabs = Vec::new();
    for kind in KINDS {
        let ax = axes(ctx, kind);
        if kind.overlaid(ctx) {
            let name = overlay_title(ctx, kind);
            tabs.push(b.view(
                &name,
                Spatial2DView::new(name.clone()).with_origin(format!(
                    "/{}/{}",
                    paths::SPECTRUM,
                    kind.key()
                )),
                vec![prop(&ax.bounds())],
            ));
            continue;
        }
        for t in ctx.traces.iter().rev() {
            let name = format!("{}, {}", kind.title(), t.name);
            tabs.push(b.view(
                &name,
                Spatial2DView::new(name.clone()).with_origin(format!("/{}", origin(kind, t))),
                vec![prop(&ax.bounds())],
            ));
        }
    }
    // The level difference B − A next to the first tab (the acceleration spectra).
    if let Some((ax, _, name)) = level_difference(ctx) {
        let v = b.view(
            &name,
            Spatial2DView::new(name.clone())
                .with_origin(format!("/{}/level_difference", paths::SPECTRUM)),
            vec![prop(&ax.bounds())],
        );
        tabs.insert(1.min(tabs.len()), v);
    }
    b.tabs(tabs)
}

/// The title of an overlay of every condition.
fn overlay_title(ctx: &Ctx, kind: Kind) -> String {
    match kind {
        Kind::Sidebands(_) => kind.title().to_string(),
        _ => format!(
            "{}, every condition{}",
            kind.title(),
            match ctx.runs.len() {
                1 => "",
                2 => " of both runs",
                _ => " of every run (the darker shade healthy)",
            }
        ),
    }
}

/// A curve: abscissae and ordinates.
type Curve = (Vec<f64>, Vec<f64>);

/// A named curve in its colour.
type Named = (String, [u8; 3], Curve);

/// Each run − A of the acceleration levels (faulty, else healthy) on A's
/// bins, dB: the axes, each run's curve with its name and colour (its
/// faulty colour), and the view title.
fn level_difference(ctx: &Ctx) -> Option<(Axes, Vec<Named>, String)> {
    if !ctx.comparing() {
        return None;
    }
    let pick = |i: usize| {
        let r = ctx.runs[i].result;
        r.faulty.as_ref().unwrap_or(&r.healthy)
    };
    let a = pick(0);
    let sa = &a.spectrum_acc;
    let fmax = 3.5 * a.sidebands.mesh_frequency_hz;
    let n = sa.freq_hz.iter().take_while(|f| **f <= fmax).count();
    if n < 2 {
        return None;
    }
    let mut curves = Vec::new();
    for (k, run) in ctx.runs.iter().enumerate().skip(1) {
        let sb = &pick(k).spectrum_acc;
        if sb.freq_hz.len() < 2 {
            continue;
        }
        // B's levels on A's bins (linear in dB between B's bins: the runs'
        // records need not share a sample rate or length).
        let lb: Vec<f64> = sb.amplitude.iter().map(|v| db(*v)).collect();
        let bv = super::resample(&sb.freq_hz, &lb, &sa.freq_hz[..n]);
        let (x, y): (Vec<f64>, Vec<f64>) = (0..n)
            .filter(|&i| bv[i].is_finite())
            .map(|i| (sa.freq_hz[i], bv[i] - db(sa.amplitude[i])))
            .unzip();
        if x.len() >= 2 {
            let colour = if ctx.runs.len() > 2 {
                crate::viz::RUN_COLORS[k.min(crate::viz::MAX_RUNS - 1)][1]
            } else {
                crate::viz::DIFFERENCE_COLOR
            };
            curves.push((
                format!("{} − {}", run.name, ctx.runs[0].name),
                colour,
                (x, y),
            ));
        }
    }
    if curves.is_empty() {
        return None;
    }
    let top = curves
        .iter()
        .flat_map(|c| c.2.1.iter())
        .fold(1.0f64, |m, v| m.max(v.abs()));
    let top = (top / 10.0).ceil() * 10.0;
    let x1 = curves
        .iter()
        .filter_map(|c| c.2.0.last().copied())
        .fold(1.0, f64::max);
    let (w, h) = super::slot_px(ctx, super::Slot::Spectra);
    let ax = Axes::new((0.0, x1), (-top, top), "frequency [Hz]", "dB, run − A")
        .in_panel(w, h)
        .with_legend(if ctx.runs.len() > 2 {
            curves.iter().rev().map(|c| (c.0.clone(), c.1)).collect()
        } else {
            Vec::new()
        });
    let name = if ctx.runs.len() > 2 {
        format!(
            "Level difference from {} of each run's acceleration [dB vs Hz]",
            ctx.runs[0].name
        )
    } else {
        format!(
            "Level difference {} − {} of the {} acceleration [dB vs Hz]",
            ctx.runs[1].name,
            ctx.runs[0].name,
            if ctx.runs[1].result.faulty.is_some() {
                "faulty"
            } else {
                "healthy"
            }
        )
    };
    Some((ax, curves, name))
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    for kind in KINDS {
        let ax = axes(ctx, kind);
        if kind.overlaid(ctx) {
            let base = format!("{}/{}", paths::SPECTRUM, kind.key());
            // One entry a condition, or, beyond two runs, one a run (in its
            // faulty colour; its healthy one a darker shade of it).
            let legend = if ctx.runs.len() > 2 {
                ctx.runs
                    .iter()
                    .enumerate()
                    .rev()
                    .map(|(i, r)| {
                        (
                            r.name.clone(),
                            crate::viz::RUN_COLORS[i.min(crate::viz::MAX_RUNS - 1)][1],
                        )
                    })
                    .collect()
            } else {
                ctx.traces
                    .iter()
                    .rev()
                    .map(|t| (t.name.clone(), t.color))
                    .collect()
            };
            let ax = ax.with_legend(legend);
            ax.log(rec, &format!("{base}/axes"))?;
            // Every condition's line and marks; the labels of the last
            // (the faulty one, or B's).
            for (i, t) in ctx.traces.iter().enumerate() {
                let labelled = i + 1 == ctx.traces.len();
                log_curve(rec, &ax, kind, t, &format!("{base}/{}", t.key), labelled)?;
            }
            continue;
        }
        for t in &ctx.traces {
            let base = origin(kind, t);
            ax.log(rec, &format!("{base}/axes"))?;
            log_curve(rec, &ax, kind, t, &base, true)?;
        }
    }
    if let Some((ax, curves, _)) = level_difference(ctx) {
        let base = format!("{}/level_difference", paths::SPECTRUM);
        ax.log(rec, &format!("{base}/axes"))?;
        rec.log_static(
            format!("{base}/zero"),
            &rerun::LineStrips2D::new([ax.line(&[ax.x.0, ax.x.1], &[0.0, 0.0])])
                .with_colors([rgb([150, 150, 150])])
                .with_radii([rerun::Radius::new_ui_points(0.7)])
                .with_draw_order(1.5),
        )?;
        for (k, (_, colour, (x, y))) in curves.iter().enumerate() {
            rec.log_static(
                format!("{base}/line/{k}"),
                &rerun::LineStrips2D::new([ax.line(x, y)])
                    .with_colors([rgb(*colour)])
                    .with_radii([rerun::Radius::new_ui_points(1.0)])
                    .with_draw_order(2.0),
            )?;
        }
    }
    Ok(())
}

/// The curve of `t` under `base` with its marks (full labels on hover) and,
/// when `labelled`, the short labels placed where there is room.
fn log_curve(
    rec: &rerun::RecordingStream,
    ax: &Axes,
    kind: Kind,
    t: &Trace,
    base: &str,
    labelled: bool,
) -> Result<()> {
    let (x, y) = kind.curve(t);
    rec.log_static(
        format!("{base}/line"),
        &rerun::LineStrips2D::new([ax.line(&x, &y)])
            .with_colors([rgb(t.color)])
            .with_radii([rerun::Radius::new_ui_points(1.0)])
            .with_draw_order(2.0),
    )?;
    let mut marks = kind.marks(t);
    if marks.is_empty() {
        return Ok(());
    }
    // By rank, then from the left: the harmonics get their labels first.
    marks.sort_by(|a, b| a.rank.cmp(&b.rank).then(a.x.total_cmp(&b.x)));
    let at: Vec<[f32; 2]> = marks.iter().map(|m| ax.map(m.x, m.y)).collect();
    rec.log_static(
        format!("{base}/marks/all"),
        &rerun::Points2D::new(at.iter().copied())
            .with_labels(marks.iter().map(|m| m.full.clone()))
            .with_show_labels(false)
            .with_colors(marks.iter().map(|m| rgb(m.colour)))
            .with_radii([rerun::Radius::new_ui_points(3.0)])
            .with_draw_order(4.0),
    )?;
    if !labelled {
        return Ok(());
    }
    // The whole spectra label the harmonics and first sidebands (the
    // close-ups every sideband), each where it finds room: the marks are
    // sorted by rank, so those are the first ones.
    let top_rank = match kind {
        Kind::Acceleration | Kind::Order => 1,
        _ => u32::MAX,
    };
    let n = marks.iter().take_while(|m| m.rank <= top_rank).count();
    let candidates: Vec<([f32; 2], String)> = marks[..n]
        .iter()
        .zip(&at)
        .map(|(m, p)| (*p, m.short.clone()))
        .collect();
    // Placed clear of every dot, labelled or not.
    let dots = at.iter().map(|p| crate::viz::plot::dot_box(*p)).collect();
    let placed = crate::viz::plot::place_labels(ax, &candidates, dots);
    if placed.is_empty() {
        return Ok(());
    }
    rec.log_static(
        format!("{base}/marks/labelled"),
        &rerun::Points2D::new(placed.iter().map(|(_, a, _)| *a))
            .with_labels(placed.iter().map(|(i, _, _)| candidates[*i].1.clone()))
            .with_show_labels(true)
            .with_colors(placed.iter().map(|(i, _, _)| rgb(marks[*i].colour)))
            .with_radii([rerun::Radius::new_ui_points(0.0)]),
    )?;
    // A leader from the bottom of each lifted label's box down to its mark.
    let leaders: Vec<[[f32; 2]; 2]> = placed
        .iter()
        .filter(|(_, _, lifted)| *lifted)
        .map(|(i, a, _)| {
            let (p, text) = &candidates[*i];
            let bottom = crate::viz::plot::label_box(*a, text)[3] as f32;
            [[a[0], bottom], [p[0], p[1] - 3.0]]
        })
        .collect();
    if !leaders.is_empty() {
        rec.log_static(
            format!("{base}/marks/leaders"),
            &rerun::LineStrips2D::new(leaders)
                .with_colors([rgb([150, 150, 150])])
                .with_radii([rerun::Radius::new_ui_points(0.5)])
                .with_draw_order(3.0),
        )?;
    }
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let r = ctx.main().result;
    // The faulty shaft's rate and teeth (the pinion's unless the fault is on the gear).
    let shaft = r.shafts[0];
    let z1 = ctx.main().case.pair.gears[shaft.index()].teeth;
    let (fm, fr) = (r.mesh_frequency_hz, r.fault_rotation_frequency_hz);
    let j = crate::signal::MESH_BAND_ORDERS;
    format!(
        "**Spectra** ({}; each a line plot with its axes): the acceleration spectrum shows the mesh harmonics k·f_m (white dots; f_m = {fm:.1} Hz = {z1} × f_r) and the sidebands k·f_m ± j·f_r (yellow; f_r = {fr:.2} Hz, the {shaft} shaft's rate, j up to {j}); hover a dot for its order and frequency; the tabs *Sidebands of 1f_m* and *of 2f_m* overlay every condition around a mesh harmonic, each sideband labelled by its order j. A broken tooth raises the sidebands: orders {lo} and {hi} around the first mesh harmonic ({:.1} and {:.1} Hz), {lo2} and {hi2} around the second. The order spectrum shows the same against {shaft} orders; the envelope spectrum shows f_r and its harmonics (the impulse once per revolution); the cepstrum has rahmonics at k/f_r = {:.2} ms, {:.2} ms, … The level axis spans {DB_RANGE:.0} dB below the 10 dB step above the strongest line.",
        if ctx.look.layout == crate::viz::Layout::Compare {
            "tabs, each kind with every condition of every run overlaid on one axis, the level difference from A beside the acceleration spectra"
        } else {
            "tabs, the faulty run first"
        },
        fm - fr,
        fm + fr,
        1e3 / fr,
        2e3 / fr,
        shaft = shaft.name(),
        lo = z1 - 1,
        hi = z1 + 1,
        lo2 = 2 * z1 - 1,
        hi2 = 2 * z1 + 1,
    )
}
