//! The measured-signal dashboard (`gearscope analyze FILE --out F.rrd`): the
//! conversion of [`crate::measured::Measured`] results to Rerun archetypes, on
//! the simulation's conventions (timeline `time` in seconds from the start of
//! the record; spectra as line plots with drawn axes, `viz::plot`, their
//! bounds stored in the blueprint; the lines found marked, named on hover;
//! levels in dB re each trace's strongest line).
//!
//! Entity tree, one `{key}` per trace (`baseline`, `measured`, `model`):
//! * `signal/raw/{key}`: the signal as read (min/max-pooled to at most 20 000 points);
//!   `signal/{tsa,residual,difference}/{key}`: one revolution, on the time of the first.
//! * `spectrum/{frequency,order,envelope,cepstrum}/{key}` with children `axes/*`, `line`
//!   and `marks` (mesh harmonics, sidebands, stage meshes; shaft rates; rahmonics; ms for the cepstrum).
//! * `spectrogram/{key}`: an image, time to the right, frequency up.
//! * `indicators/{na4,kurtosis,rms}/{key}` at the end of each revolution;
//!   `indicators/na4/measured/after_baseline` with the running baseline carried from the baseline.
//! * `notes/summary`: markdown.

use anyhow::Result;
use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, TextDocumentView, TimeSeriesView, Vertical,
};

use rerun::external::re_sdk_types::blueprint::archetypes::PlotLegend;

use super::Sink;
use super::board::{self, Board, prop};
use super::plot::{Axes, rgb};
use super::views::send_series;

/// A series' legend name and colour (the simulation's style, 1.5 px).
fn series_style(
    rec: &rerun::RecordingStream,
    path: &str,
    name: &str,
    color: [u8; 3],
) -> Result<()> {
    super::views::series_style(rec, path, name, color, 1.5)
}

/// The dashboard's frame ([`board::dashboard`]), the scrubber on `time`.
fn dashboard_blueprint(root: impl Into<rerun::blueprint::ContainerLike>) -> Blueprint {
    use rerun::blueprint::components::PanelState;
    board::dashboard(
        root,
        rerun::blueprint::TimePanel::new()
            .with_timeline("time")
            .with_state(PanelState::Collapsed),
    )
}

/// The spectrum up to `fmax`, max-pooled as the simulation's spectra are.
fn crop(s: &crate::signal::Spectrum, fmax: f64) -> (Vec<f64>, Vec<f64>) {
    super::views::spectra::pooled(s, fmax, |a| a)
}
use crate::measured::Measured;

mod layout;
pub use layout::MeasuredLayout;
use layout::{Group, blueprint, shown};

/// One signal on the dashboard.
pub struct MeasuredTrace<'a> {
    /// Entity key: `baseline`, `measured`, `model`.
    pub key: String,
    /// What the views call it (a file's name, not its path).
    pub label: String,
    /// The unit of its values (`--unit`; "signal units" when not given; the model's m/s²).
    pub unit: String,
    /// The signal as read, and its rate.
    pub raw: &'a [f64],
    pub raw_rate_hz: f64,
    pub m: &'a Measured,
}

const MESH_MARK: [u8; 3] = [235, 235, 235];
const SIDEBAND_MARK: [u8; 3] = [250, 215, 40];
const STAGE_MARK: [u8; 3] = [40, 200, 230];

fn color(key: &str) -> [u8; 3] {
    match key {
        "baseline" => [46, 139, 87],
        "model" => [255, 150, 30],
        _ => [80, 140, 240],
    }
}

/// Levels shown: this far below each trace's strongest line.
const DB_RANGE: f64 = 80.0;

/// Points of the raw-signal plot at most; longer signals are min/max pooled.
const MAX_POINTS: usize = 20_000;

/// (times, values) of `x` at `fs`, min/max pooled to at most [`MAX_POINTS`] so that peaks stay.
fn pooled(x: &[f64], fs: f64) -> (Vec<f64>, Vec<f64>) {
    let group = x.len().div_ceil(MAX_POINTS / 2).max(1);
    if group <= 2 {
        return ((0..x.len()).map(|i| i as f64 / fs).collect(), x.to_vec());
    }
    let mut t = Vec::new();
    let mut v = Vec::new();
    for (c, chunk) in x.chunks(group).enumerate() {
        let (mut lo, mut hi) = (0, 0);
        for (i, y) in chunk.iter().enumerate() {
            if *y < chunk[lo] {
                lo = i;
            }
            if *y > chunk[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            t.push((c * group + i) as f64 / fs);
            v.push(chunk[i]);
        }
    }
    (t, v)
}

/// Record the dashboard of `traces` (the gear of interest has `teeth` teeth) to `sink`.
/// opened on the view named like `show` (`--show`; an error when none is).
pub fn record_measured(
    traces: &[MeasuredTrace],
    teeth: usize,
    show: Option<&str>,
    layout: MeasuredLayout,
    sink: &Sink,
) -> Result<()> {
    let (bp, board) = blueprint(traces, show, layout)?;
    board::send(bp, &board, sink, |rec| {
        log_measured(rec, traces, teeth, layout)
    })
}

/// The whole dashboard of `traces`, blueprint and entities, into `rec`
/// (what [`record_measured`] sends; tests read it from the memory sink).
pub fn send_measured(
    rec: &rerun::RecordingStream,
    traces: &[MeasuredTrace],
    teeth: usize,
    show: Option<&str>,
    layout: MeasuredLayout,
) -> Result<()> {
    let (bp, board) = blueprint(traces, show, layout)?;
    board::send_blueprint(rec, &bp, &board)?;
    log_measured(rec, traces, teeth, layout)
}

/// Log the dashboard's entities of `traces` into `rec` (no blueprint), the
/// drawn plots laid out for their panels in `layout`.
pub fn log_measured(
    rec: &rerun::RecordingStream,
    traces: &[MeasuredTrace],
    teeth: usize,
    layout: MeasuredLayout,
) -> Result<()> {
    let stacked = shown(traces).len();
    for t in traces {
        let top =
            t.m.diagnosis
                .spectrum
                .amplitude
                .iter()
                .fold(1e-300f64, |m, a| m.max(*a));
        log_trace(rec, t, top, stacked, layout)?;
    }
    if let (Some(b), Some(m)) = (
        traces.iter().find(|t| t.key == "baseline"),
        traces.iter().find(|t| t.key == "measured"),
    ) {
        let trend = crate::measured::na4_carried(b.m, m.m);
        let fr = m.m.diagnosis.rotation_frequency_hz;
        let t: Vec<f64> = (1..=trend.len()).map(|r| r as f64 / fr).collect();
        let path = "indicators/na4/measured/after_baseline";
        series_style(
            rec,
            path,
            "measured, baseline carried from the healthy record",
            [214, 39, 40],
        )?;
        send_series(rec, path, &t, trend.into_iter())?;
    }
    rec.log_static(
        "notes/summary",
        &rerun::TextDocument::from_markdown(notes(traces, teeth)),
    )?;
    Ok(())
}

fn log_trace(
    rec: &rerun::RecordingStream,
    t: &MeasuredTrace,
    top: f64,
    stacked: usize,
    layout: MeasuredLayout,
) -> Result<()> {
    let (key, c, m) = (&t.key, color(&t.key), t.m);
    let d = &m.diagnosis;
    let (fs, fr, fm) = (
        d.sample_rate_hz,
        d.rotation_frequency_hz,
        d.mesh_frequency_hz,
    );
    let (tt, v) = pooled(t.raw, t.raw_rate_hz);
    let path = format!("signal/raw/{key}");
    series_style(rec, &path, &t.label, c)?;
    send_series(rec, &path, &tt, v.into_iter())?;
    for (kind, y) in [
        ("tsa", &m.tsa),
        ("residual", &m.residual),
        ("difference", &m.difference),
    ] {
        let path = format!("signal/{kind}/{key}");
        series_style(rec, &path, &t.label, c)?;
        let tt: Vec<f64> = (0..y.len()).map(|i| i as f64 / fs).collect();
        send_series(rec, &path, &tt, y.iter().copied())?;
    }
    for sp in [Spec::Frequency, Spec::Order, Spec::Envelope, Spec::Cepstrum] {
        sp.log(rec, t, top, c, stacked, layout)?;
    }
    log_spectrogram(rec, &format!("spectrogram/{key}"), m, 3.5 * fm)?;
    // Indicators per revolution, at the end of each.
    let tt: Vec<f64> = (1..=m.per_revolution.len())
        .map(|r| r as f64 / fr)
        .collect();
    for (kind, get) in [
        (
            "na4",
            (|r: &crate::measured::RevolutionFigures| r.na4) as fn(&_) -> f64,
        ),
        ("kurtosis", |r| r.kurtosis),
        ("rms", |r| r.rms),
    ] {
        let path = format!("indicators/{kind}/{key}");
        series_style(rec, &path, &t.label, c)?;
        send_series(rec, &path, &tt, m.per_revolution.iter().map(get))?;
    }
    Ok(())
}

/// The cepstrum from 0.5 ms to six shaft periods (`fr` the shaft rate), the
/// abscissa in ms, as a spectrum for [`crop`]: the rahmonics of the shaft
/// period sit at k·1000/f_r ms.
pub(crate) fn cepstrum_ms(cepstrum: &(Vec<f64>, Vec<f64>), fr: f64) -> crate::signal::Spectrum {
    let (q, v) = cepstrum;
    let (qs, vs): (Vec<f64>, Vec<f64>) = q
        .iter()
        .zip(v)
        .filter(|(q, _)| **q >= 5e-4 && **q <= 6.0 / fr)
        .map(|(q, v)| (q * 1e3, *v))
        .unzip();
    crate::signal::Spectrum {
        resolution_hz: qs.get(1).zip(qs.first()).map_or(1.0, |(a, b)| a - b),
        freq_hz: qs,
        amplitude: vs,
    }
}

/// Shaft-1 orders the envelope spectra show: the band they demodulate holds
/// the mesh harmonics ± ([`crate::signal::MESH_BAND_ORDERS`] + ½) f_r, so
/// the envelope carries the shaft rates up to that order (as the simulation's).
const ENVELOPE_ORDERS: f64 = crate::signal::MESH_BAND_ORDERS as f64 + 1.0;

/// The spectra of a trace, drawn as line plots with axes ([`Axes`]).
#[derive(Clone, Copy)]
enum Spec {
    Frequency,
    Order,
    Envelope,
    Cepstrum,
}

impl Spec {
    /// The spectrum whose views have the entity prefix `kind`.
    fn of(kind: &str) -> Option<Spec> {
        match kind {
            "spectrum/frequency" => Some(Spec::Frequency),
            "spectrum/order" => Some(Spec::Order),
            "spectrum/envelope" => Some(Spec::Envelope),
            "spectrum/cepstrum" => Some(Spec::Cepstrum),
            _ => None,
        }
    }

    fn kind(self) -> &'static str {
        match self {
            Spec::Frequency => "spectrum/frequency",
            Spec::Order => "spectrum/order",
            Spec::Envelope => "spectrum/envelope",
            Spec::Cepstrum => "spectrum/cepstrum",
        }
    }

    /// Highest frequency of the spectra: 3.5 mesh harmonics of the highest stage.
    fn fmax(m: &Measured) -> f64 {
        let fr = m.diagnosis.rotation_frequency_hz;
        let top_order = m
            .train
            .mesh_orders
            .iter()
            .copied()
            .fold(m.diagnosis.mesh_frequency_hz / fr, f64::max);
        3.5 * top_order * fr
    }

    /// The curve of `t` (levels in dB re the trace's strongest line `top`).
    fn curve(self, t: &MeasuredTrace, top: f64) -> (Vec<f64>, Vec<f64>) {
        let d = &t.m.diagnosis;
        let fr = d.rotation_frequency_hz;
        match self {
            Spec::Frequency | Spec::Order => {
                let (f, a) = crop(&d.spectrum, Self::fmax(t.m));
                let y = a.iter().map(|v| level(*v, top)).collect();
                let x = match self {
                    Spec::Order => f.iter().map(|f| f / fr).collect(),
                    _ => f,
                };
                (x, y)
            }
            Spec::Envelope => crop(&d.envelope_spectrum, ENVELOPE_ORDERS * fr),
            Spec::Cepstrum => crop(&cepstrum_ms(&d.cepstrum, fr), f64::INFINITY),
        }
    }

    fn top(t: &MeasuredTrace) -> f64 {
        t.m.diagnosis
            .spectrum
            .amplitude
            .iter()
            .fold(1e-300f64, |m, a| m.max(*a))
    }

    /// The axes of `t` in a row of `stacked` views side by side.
    fn axes(self, t: &MeasuredTrace, stacked: usize, layout: MeasuredLayout) -> Axes {
        let (x, y) = self.curve(t, Self::top(t));
        let x1 = x.last().copied().unwrap_or(1.0);
        let (lo, hi) = y
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        // Each view a share of its group's cell: the spectra side by side
        // in theirs, the envelope spectra and cepstra in theirs.
        let n = stacked.max(1) as f64;
        let (col, row) = layout.share(match self {
            Spec::Frequency | Spec::Order => Group::Spectra,
            _ => Group::Other,
        });
        let (w, h) = crate::viz::views::area_px(col / n, row);
        let ax = match self {
            Spec::Frequency => Axes::new(
                (0.0, x1),
                (-DB_RANGE, 5.0),
                "frequency [Hz]",
                "dB re strongest line",
            ),
            Spec::Order => Axes::new(
                (0.0, x1),
                (-DB_RANGE, 5.0),
                "order [shaft 1]",
                "dB re strongest line",
            ),
            Spec::Envelope => Axes::new(
                (0.0, x1),
                (0.0, 1.1 * hi),
                "frequency [Hz]",
                "envelope [signal units]",
            ),
            Spec::Cepstrum => Axes::new(
                (x.first().copied().unwrap_or(0.0), x1),
                (lo - 0.05 * (hi - lo), hi + 0.15 * (hi - lo)),
                "quefrency [ms]",
                "real cepstrum [-]",
            ),
        };
        ax.in_panel(w, h)
    }

    /// The marked lines: (x, y, label, colour).
    fn marks(self, t: &MeasuredTrace, top: f64) -> Vec<(f64, f64, String, [u8; 3])> {
        let (m, d) = (t.m, &t.m.diagnosis);
        let fr = d.rotation_frequency_hz;
        let fmax = Self::fmax(m);
        let x = |f: f64| {
            if matches!(self, Spec::Order) {
                f / fr
            } else {
                f
            }
        };
        match self {
            Spec::Frequency | Spec::Order => {
                let mut v: Vec<_> = d
                    .sidebands
                    .lines
                    .iter()
                    .map(|l| {
                        let colour = if l.order == 0 {
                            MESH_MARK
                        } else {
                            SIDEBAND_MARK
                        };
                        (
                            x(l.found_hz),
                            level(l.amplitude, top),
                            format!(
                                "{}: {:.1} Hz",
                                super::views::spectra::line_name(l),
                                l.found_hz
                            ),
                            colour,
                        )
                    })
                    .collect();
                for (k, o) in m.train.mesh_orders.iter().enumerate() {
                    for h in 1..=3 {
                        let f = h as f64 * o * fr;
                        if f <= fmax {
                            let a = d.spectrum.peak_near(f, 1.5 * d.spectrum.resolution_hz).1;
                            v.push((
                                x(f),
                                level(a, top),
                                format!("stage {} mesh ×{h}: {f:.1} Hz", k + 1),
                                STAGE_MARK,
                            ));
                        }
                    }
                }
                v
            }
            Spec::Envelope => m
                .train
                .shaft_orders
                .iter()
                .enumerate()
                .flat_map(|(k, o)| (1..=3).map(move |h| (k, h, h as f64 * o * fr)))
                .filter(|(_, _, f)| *f <= ENVELOPE_ORDERS * fr)
                .map(|(k, h, f)| {
                    let a = d
                        .envelope_spectrum
                        .peak_near(f, 1.5 * d.envelope_spectrum.resolution_hz)
                        .1;
                    (f, a, format!("shaft {} ×{h}: {f:.2} Hz", k + 1), STAGE_MARK)
                })
                .collect(),
            Spec::Cepstrum => {
                let c = cepstrum_ms(&d.cepstrum, fr);
                (1..=5)
                    .map(|k| {
                        let q = k as f64 * 1e3 / fr;
                        let y = c
                            .freq_hz
                            .iter()
                            .zip(&c.amplitude)
                            .filter(|(x, _)| (**x - q).abs() <= 0.02 * q)
                            .map(|(_, y)| *y)
                            .fold(f64::NEG_INFINITY, f64::max);
                        (q, y, format!("{k}/f_r: {q:.2} ms"), SIDEBAND_MARK)
                    })
                    .filter(|m| m.1.is_finite())
                    .collect()
            }
        }
    }

    /// Log the axes, curve and marks of `t` under `{kind}/{key}`.
    fn log(
        self,
        rec: &rerun::RecordingStream,
        t: &MeasuredTrace,
        top: f64,
        c: [u8; 3],
        stacked: usize,
        layout: MeasuredLayout,
    ) -> Result<()> {
        let base = format!("{}/{}", self.kind(), t.key);
        let ax = self.axes(t, stacked, layout);
        ax.log(rec, &format!("{base}/axes"))?;
        let (x, y) = self.curve(t, top);
        rec.log_static(
            format!("{base}/line"),
            &rerun::LineStrips2D::new([ax.line(&x, &y)])
                .with_colors([rgb(c)])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                .with_draw_order(2.0),
        )?;
        let marks = self.marks(t, top);
        if !marks.is_empty() {
            rec.log_static(
                format!("{base}/marks"),
                &rerun::Points2D::new(marks.iter().map(|m| ax.map(m.0, m.1)))
                    .with_labels(marks.iter().map(|m| m.2.clone()))
                    .with_show_labels(false)
                    .with_colors(marks.iter().map(|m| rgb(m.3)))
                    .with_radii([rerun::Radius::new_ui_points(3.0)])
                    .with_draw_order(3.0),
            )?;
        }
        Ok(())
    }
}

/// `20 log10(a / top)`, no lower than `−DB_RANGE`.
fn level(a: f64, top: f64) -> f64 {
    (20.0 * (a / top).max(1e-300).log10()).max(-DB_RANGE)
}

/// Rows of the spectrogram image at most (frequency bins are max-pooled).
const MAX_ROWS: usize = 300;

/// The short-time spectra as an image: one column per spectrum (time to the
/// right), frequency up to `fmax` upwards, the level in dB over [`DB_RANGE`]
/// below the strongest cell, coloured as the simulation's spectrogram.
fn log_spectrogram(
    rec: &rerun::RecordingStream,
    path: &str,
    m: &Measured,
    fmax: f64,
) -> Result<()> {
    let cols: Vec<Vec<f64>> = m.short_time.iter().map(|(_, s)| crop(s, fmax).1).collect();
    let rows = cols.iter().map(Vec::len).min().unwrap_or(0);
    let group = rows.div_ceil(MAX_ROWS).max(1);
    let levels: Vec<Vec<f32>> = cols
        .iter()
        .map(|col| {
            col[..rows]
                .chunks(group)
                .map(|g| (20.0 * g.iter().fold(1e-300f64, |a, b| a.max(*b)).log10()) as f32)
                .collect()
        })
        .collect();
    let top =
        super::views::spectrogram::log_levels(rec, path, &levels, DB_RANGE as f32, [1.0, 1.0])?;
    // Its colour scale, right of the image (one scene unit a cell).
    let (w, h) = (
        levels.len() as f64,
        levels.first().map_or(0, Vec::len) as f64,
    );
    if w > 0.0 && h > 0.0 {
        super::views::spectrogram::log_colour_scale(
            rec,
            &format!("{path}/colour_scale"),
            (f64::from(top) - DB_RANGE, f64::from(top)),
            w,
            h,
        )?;
    }
    Ok(())
}

fn notes(traces: &[MeasuredTrace], teeth: usize) -> String {
    let traces = shown(traces);
    let mut s = String::from("# Measured signal\n\n");
    for t in &traces {
        let (m, d) = (t.m, &t.m.diagnosis);
        let sp = &m.speed;
        s += &format!(
            "**{}**: {} revolutions × {} samples per revolution; speed {:.3} rpm ({}{}); mesh {:.2} Hz ({teeth} teeth), shaft 1 at {:.3} Hz\n\n",
            t.label,
            d.revolutions,
            d.samples_per_revolution,
            sp.rpm,
            sp.source,
            sp.refinement
                .as_ref()
                .map(|r| format!(
                    ", {:+.3} % from the nominal {:.1} rpm",
                    100.0 * r.deviation,
                    sp.nominal_rpm
                ))
                .unwrap_or_default(),
            d.mesh_frequency_hz,
            d.rotation_frequency_hz
        );
        for (k, o) in m.train.mesh_orders.iter().enumerate() {
            s += &format!(
                "* stage {}: mesh {:.2} Hz; shaft {} at {:.3} Hz\n",
                k + 1,
                o * d.rotation_frequency_hz,
                k + 2,
                m.train.shaft_orders[k + 1] * d.rotation_frequency_hz
            );
        }
        s += "\n";
    }
    s += "\n| indicator |";
    for t in &traces {
        s += &format!(" {} |", t.key);
    }
    s += "\n|---|";
    s += &"---|".repeat(traces.len());
    s += "\n";
    // A value with a unit is in its trace's units (the measurement's own,
    // the model's m/s²).
    for k in crate::signal::INDICATORS.iter() {
        s += &format!("| {} |", k.label);
        for t in &traces {
            let v = crate::report::sig4((k.get)(&t.m.diagnosis.indicators));
            if k.unit.is_empty() {
                s += &format!(" {v} |");
            } else {
                s += &format!(" {v} {} |", t.unit);
            }
        }
        s += "\n";
    }
    s += "\nSpectra: white dots mark the mesh harmonics found, yellow their sidebands at the shaft rate, cyan the other stages' mesh harmonics; the envelope spectrum marks each shaft's rate and its first harmonics.\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each layout fills the window (its shares sum to one) and shows every
    /// group exactly once (a group left out would drop its views).
    #[test]
    fn every_layout_fills_the_window_with_every_group_once() {
        for layout in [
            MeasuredLayout::Dashboard,
            MeasuredLayout::Spectra,
            MeasuredLayout::Trend,
        ] {
            let t = layout.table();
            let rows: f64 = t.iter().map(|(r, _)| r).sum();
            assert!((rows - 1.0).abs() < 1e-9, "{layout:?}");
            for (_, row) in t {
                let cols: f64 = row.iter().map(|(_, c)| c).sum();
                assert!((cols - 1.0).abs() < 1e-9, "{layout:?}");
            }
            for g in [
                Group::Signals,
                Group::Spectra,
                Group::Other,
                Group::Indicators,
                Group::Notes,
            ] {
                let n = t
                    .iter()
                    .flat_map(|(_, r)| r.iter())
                    .filter(|(x, _)| *x == g)
                    .count();
                assert_eq!(n, 1, "{layout:?}: {g:?}");
            }
        }
    }
}
