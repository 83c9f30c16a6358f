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
    Order,
    Envelope,
    Cepstrum,
    Dte,
}

const KINDS: [Kind; 5] = [
    Kind::Acceleration,
    Kind::Order,
    Kind::Envelope,
    Kind::Cepstrum,
    Kind::Dte,
];

impl Kind {
    fn key(self) -> &'static str {
        match self {
            Kind::Acceleration => "acceleration",
            Kind::Order => "order",
            Kind::Envelope => "envelope",
            Kind::Cepstrum => "cepstrum",
            Kind::Dte => "dte",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Kind::Acceleration => "Acceleration spectrum [dB re 1 µm/s² vs Hz]",
            Kind::Order => "Order spectrum [dB re 1 µm/s² vs pinion order]",
            Kind::Envelope => "Envelope spectrum [m/s² vs Hz]",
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
            Kind::Order => {
                let (x, y) = pooled(&c.spectrum_acc, 3.5 * fm, db);
                (x.iter().map(|f| f / fr).collect(), y)
            }
            Kind::Envelope => pooled(&c.envelope_spectrum, 12.0 * fr, |a| a),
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
            // Labels always shown: the harmonics and the first sidebands of
            // the first two; the rest on hover.
            let shown = l.order == 0 || (l.order.abs() == 1 && l.harmonic <= 2);
            Mark {
                x,
                y: db(l.amplitude),
                short,
                full,
                shown,
                colour,
            }
        };
        match self {
            Kind::Acceleration | Kind::Order => c.sidebands.lines.iter().map(order_mark).collect(),
            Kind::Envelope => (1..=10)
                .map(|k| {
                    let f = k as f64 * fr;
                    let a = at(&c.envelope_spectrum, f, 0.3 * fr);
                    Mark {
                        x: f,
                        y: a,
                        short: format!("{k}f_r"),
                        full: format!("{k}f_r: {f:.1} Hz, {a:.3e} m/s²"),
                        shown: k <= 4,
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
                            shown: true,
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
                        shown: true,
                        colour: MESH_MARK,
                    }
                })
                .collect(),
        }
    }

    /// Whether the ordinate is a level in dB (its range is then fixed below the top).
    fn in_db(self) -> bool {
        matches!(self, Kind::Acceleration | Kind::Order)
    }

    fn x_title(self) -> &'static str {
        match self {
            Kind::Acceleration | Kind::Envelope | Kind::Dte => "frequency [Hz]",
            Kind::Order => "order [per pinion revolution]",
            Kind::Cepstrum => "quefrency [ms]",
        }
    }

    fn y_title(self) -> &'static str {
        match self {
            Kind::Acceleration | Kind::Order => "dB re 1 µm/s²",
            Kind::Envelope => "m/s²",
            Kind::Cepstrum => "real cepstrum [-]",
            Kind::Dte => "µm",
        }
    }
}

/// A marked line: where, its short (always shown) and full (on hover) label.
struct Mark {
    x: f64,
    y: f64,
    short: String,
    full: String,
    shown: bool,
    colour: [u8; 3],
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
    let x0 = if kind == Kind::Cepstrum { x_lo } else { 0.0 };
    Axes::new((x0, x_hi), (lo, hi), kind.x_title(), kind.y_title())
}

fn origin(kind: Kind, t: &Trace) -> String {
    format!("{}/{}/{}", paths::SPECTRUM, kind.key(), t.key)
}

pub fn view(ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let mut tabs = Vec::new();
    for kind in KINDS {
        let ax = axes(ctx, kind);
        for t in ctx.traces.iter().rev() {
            let name = format!("{}, {}", kind.title(), t.name);
            tabs.push(b.view(
                &name,
                Spatial2DView::new(name.clone()).with_origin(format!("/{}", origin(kind, t))),
                vec![prop(&ax.bounds())],
            ));
        }
    }
    b.tabs(tabs)
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    for kind in KINDS {
        let ax = axes(ctx, kind);
        for t in &ctx.traces {
            let base = origin(kind, t);
            ax.log(rec, &format!("{base}/axes"))?;
            let (x, y) = kind.curve(t);
            rec.log_static(
                format!("{base}/line"),
                &rerun::LineStrips2D::new([ax.line(&x, &y)])
                    .with_colors([rgb(t.color)])
                    .with_radii([rerun::Radius::new_ui_points(1.0)])
                    .with_draw_order(2.0),
            )?;
            // Every mark with its full label (on hover), then the short
            // labels of the main ones over them.
            let marks = kind.marks(t);
            let points =
                |m: &[&Mark], label: fn(&Mark) -> String, show: bool, r: f32, order: f32| {
                    rerun::Points2D::new(m.iter().map(|m| ax.map(m.x, m.y)))
                        .with_labels(m.iter().map(|m| label(m)))
                        .with_show_labels(show)
                        .with_colors(m.iter().map(|m| rgb(m.colour)))
                        .with_radii([rerun::Radius::new_ui_points(r)])
                        .with_draw_order(order)
                };
            let all: Vec<&Mark> = marks.iter().collect();
            let main: Vec<&Mark> = marks.iter().filter(|m| m.shown).collect();
            if !all.is_empty() {
                rec.log_static(
                    format!("{base}/marks/all"),
                    &points(&all, |m| m.full.clone(), false, 3.5, 4.0),
                )?;
            }
            if !main.is_empty() {
                rec.log_static(
                    format!("{base}/marks/labelled"),
                    &points(&main, |m| m.short.clone(), true, 2.0, 3.0),
                )?;
            }
        }
    }
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let r = ctx.main().result;
    let z1 = ctx.main().case.pair.gears[0].teeth;
    let (fm, fr) = (r.mesh_frequency_hz, r.rotation_frequency_hz);
    let j = crate::signal::MESH_BAND_ORDERS;
    format!(
        "**Spectra** (tabs, the faulty run first; each a line plot with its axes): the acceleration spectrum shows the mesh harmonics k·f_m (white dots; f_m = {fm:.1} Hz = {z1} × f_r) and the sidebands k·f_m ± j·f_r (yellow; f_r = {fr:.2} Hz, j up to {j}); hover a dot for its order and frequency. A broken tooth raises the sidebands: orders {lo} and {hi} around the first mesh harmonic ({:.1} and {:.1} Hz), {lo2} and {hi2} around the second. The order spectrum shows the same against pinion orders; the envelope spectrum shows f_r and its harmonics (the impulse once per revolution); the cepstrum has rahmonics at k/f_r = {:.2} ms, {:.2} ms, … The level axis spans {DB_RANGE:.0} dB below the 10 dB step above the strongest line.",
        fm - fr,
        fm + fr,
        1e3 / fr,
        2e3 / fr,
        lo = z1 - 1,
        hi = z1 + 1,
        lo2 = 2 * z1 - 1,
        hi2 = 2 * z1 + 1,
    )
}
