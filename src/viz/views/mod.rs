//! The recording's views, one file each: its blueprint part, its logging and
//! its paragraph of the guide. This file puts them into the two layouts and
//! holds what several views share (series logging, the zoom window).

pub mod gears;
pub mod notes;
pub mod plane;
pub mod response;
pub mod runup;
pub mod spectra;
pub mod spectrogram;
pub mod stiffness;
pub mod sweep;
pub mod time;

use anyhow::Result;
use rerun::blueprint::components::{LoopMode, PanelState};
use rerun::blueprint::{Blueprint, ContainerLike, Horizontal, TimePanel, Vertical};
use rerun::external::re_sdk_types::blueprint::archetypes::{PlotLegend, ScalarAxis, TimeAxis};
use rerun::external::re_sdk_types::blueprint::components::Corner2D;

use super::board::{Board, Property, prop};
use super::{Ctx, Layout};
use crate::analysis::views::SHOWN_REVOLUTIONS;

/// The blueprint of `ctx` and the properties of its views; an error when
/// `--show` names no view.
pub fn blueprint(ctx: &Ctx) -> Result<(Blueprint, Board)> {
    let mut b = Board::focused(ctx.look.show.as_deref());
    // Each slot's views, and whether the `--show` view is among them (its
    // tab then opens first where a cell holds several slots).
    fn built(
        b: &mut Board,
        build: impl FnOnce(&mut Board) -> ContainerLike,
    ) -> (ContainerLike, bool) {
        let before = b.names().count();
        let v = build(b);
        let focused = b.names().skip(before).any(|n| b.is_focus(n));
        (v, focused)
    }
    let mut slots: Vec<(Slot, ContainerLike, bool)> = Vec::new();
    for (slot, (v, f)) in [
        (Slot::Gears, built(&mut b, |b| gears::view(ctx, b))),
        (Slot::Plane, built(&mut b, |b| plane::view(ctx, b))),
        (Slot::Notes, built(&mut b, |b| notes::view(ctx, b))),
        (Slot::Stiffness, built(&mut b, |b| stiffness::view(ctx, b))),
    ] {
        slots.push((slot, v, f));
    }
    // The three time slots are built together: each says whether the focus
    // is one of the time views (enough to open its cell's tab).
    let ([dte, acc, vel], time_focus) = {
        let before = b.names().count();
        let views = time::views(ctx, &mut b);
        (views, b.names().skip(before).any(|n| b.is_focus(n)))
    };
    slots.extend([
        (Slot::Dte, dte, time_focus),
        (Slot::Acc, acc, time_focus),
        (Slot::Velocity, vel, time_focus),
    ]);
    for (slot, (v, f)) in [
        (Slot::Spectra, built(&mut b, |b| spectra::view(ctx, b))),
        (
            Slot::Spectrogram,
            built(&mut b, |b| spectrogram::view(ctx, b)),
        ),
    ] {
        slots.push((slot, v, f));
    }
    let mut take = |s: Slot| {
        let i = slots.iter().position(|(k, _, _)| *k == s);
        i.map(|i| {
            let (_, v, f) = slots.swap_remove(i);
            (v, f)
        })
    };
    let mut rows: Vec<ContainerLike> = Vec::new();
    for (_, row) in layout_of(ctx.look.layout) {
        let mut views = Vec::new();
        let mut shares = Vec::new();
        for (cell, share) in row.iter() {
            // A cell of several slots shows them as tabs, each named, the
            // one holding the `--show` view first.
            let mut focus = 0;
            let mut here: Vec<ContainerLike> = Vec::new();
            for s in cell.iter() {
                let Some((v, focused)) = take(*s) else {
                    continue;
                };
                if focused && focus == 0 {
                    focus = here.len();
                }
                here.push(if cell.len() > 1 {
                    Vertical::new([v]).with_name(s.name()).into()
                } else {
                    v
                });
            }
            let v = match here.len() {
                0 => continue,
                1 => here.remove(0),
                _ => b.tabs_opening(here, focus),
            };
            views.push(v);
            shares.push(*share as f32);
        }
        rows.push(Horizontal::new(views).with_column_shares(shares).into());
    }
    let shares: Vec<f32> = layout_of(ctx.look.layout)
        .iter()
        .map(|(r, _)| *r as f32)
        .collect();
    let root: ContainerLike = Vertical::new(rows).with_row_shares(shares).into();
    // The side panels start collapsed so the dashboard has the window; the
    // time panel keeps its scrubber on `time`, with the animated revolutions
    // selected for looping at 1/50 of real time (press play: the 3D gears
    // and the plane of action turn at a speed the eye can follow).
    let (a, end) = animated_span(ctx);
    let ns = |t: f64| rerun::time::TimeInt::new_temporal((t * 1e9).round() as i64);
    let bp = super::board::dashboard(
        root,
        TimePanel::new()
            .with_timeline("time")
            .with_state(PanelState::Collapsed)
            .with_time_selection(ns(a)..=ns(end))
            .with_loop_mode(LoopMode::Selection)
            .with_playback_speed(ANIMATION_SPEED),
    );
    if !b.focus_found() {
        return Err(super::UnknownView {
            asked: ctx.look.show.clone().unwrap_or_default(),
            views: b.names().collect::<Vec<_>>().join("; "),
        }
        .into());
    }
    Ok((bp, b))
}

/// A place in a layout.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Slot {
    Gears,
    Plane,
    Notes,
    Stiffness,
    Dte,
    Acc,
    Velocity,
    Spectra,
    Spectrogram,
}

impl Slot {
    /// The name of its tab where a cell holds several slots.
    fn name(self) -> &'static str {
        match self {
            Slot::Gears => "Gears (3D)",
            Slot::Plane => "Plane of action",
            Slot::Notes => "Notes",
            Slot::Stiffness => "Mesh stiffness",
            Slot::Dte => "DTE",
            Slot::Acc => "Acceleration",
            Slot::Velocity => "Velocity",
            Slot::Spectra => "Spectra",
            Slot::Spectrogram => "Spectrogram",
        }
    }
}

/// A layout: rows (share of the height) of cells (share of the width), each
/// cell one slot or several shown as tabs.
type LayoutTable = [(f64, &'static [(&'static [Slot], f64)]); 3];

/// The teach layout: the gears, the plane of action and the guide on top,
/// the responses in the middle (tall enough for three labelled value ticks
/// at 1280 × 800), the spectra at the bottom.
const TEACH: LayoutTable = [
    (
        0.38,
        &[
            (&[Slot::Gears], 0.42),
            (&[Slot::Plane], 0.33),
            (&[Slot::Notes], 0.25),
        ],
    ),
    (
        0.34,
        &[
            (&[Slot::Stiffness], 0.3),
            (&[Slot::Dte], 0.35),
            (&[Slot::Acc], 0.35),
        ],
    ),
    (
        0.28,
        &[
            (&[Slot::Spectra], 0.45),
            (&[Slot::Spectrogram], 0.3),
            (&[Slot::Velocity], 0.25),
        ],
    ),
];

/// The diagnose layout: responses on top, spectra, then geometry.
const DIAGNOSE: LayoutTable = [
    (
        0.35,
        &[
            (&[Slot::Dte], 1.0 / 3.0),
            (&[Slot::Acc], 1.0 / 3.0),
            (&[Slot::Velocity], 1.0 / 3.0),
        ],
    ),
    (
        0.38,
        &[
            (&[Slot::Spectra], 0.45),
            (&[Slot::Spectrogram], 0.3),
            (&[Slot::Notes], 0.25),
        ],
    ),
    (
        0.27,
        &[
            (&[Slot::Gears], 1.0 / 3.0),
            (&[Slot::Plane], 1.0 / 3.0),
            (&[Slot::Stiffness], 1.0 / 3.0),
        ],
    ),
];

/// The comparison layout: the DTE and the acceleration each the full
/// width (the conditions overlaid, each run on its own range, the fault's
/// own effect and the difference in tabs), then the spectra, the notes and
/// the rest in tabs.
const COMPARE: LayoutTable = [
    (0.34, &[(&[Slot::Dte], 1.0)]),
    (0.33, &[(&[Slot::Acc], 1.0)]),
    (
        0.33,
        &[
            (&[Slot::Spectra], 0.42),
            (&[Slot::Notes, Slot::Gears, Slot::Plane], 0.3),
            (&[Slot::Stiffness, Slot::Velocity, Slot::Spectrogram], 0.28),
        ],
    ),
];

fn layout_of(l: Layout) -> &'static LayoutTable {
    match l {
        Layout::Teach => &TEACH,
        Layout::Diagnose => &DIAGNOSE,
        Layout::Compare => &COMPARE,
    }
}

/// The viewer's chrome at the top and bottom of the window (menu bar, the
/// collapsed time panel) and each view's tab bar, px.
const WINDOW_CHROME_PX: f64 = 70.0;
pub(crate) const TAB_BAR_PX: f64 = 26.0;

/// The drawing area of a view of width share `col` in a row of height
/// share `row`, px at [`crate::viz::plot::DESIGN_WINDOW`] (a little on the
/// small side: what fits there fits any larger window).
pub fn area_px(col: f64, row: f64) -> (f64, f64) {
    let (w, h) = crate::viz::plot::DESIGN_WINDOW;
    (
        col * w - 8.0,
        row * (h - WINDOW_CHROME_PX) - TAB_BAR_PX - 4.0,
    )
}

/// The drawing area of `slot` in the layout of `ctx`, px.
pub fn slot_px(ctx: &Ctx, slot: Slot) -> (f64, f64) {
    layout_of(ctx.look.layout)
        .iter()
        .find_map(|(r, row)| {
            row.iter()
                .find(|(cell, _)| cell.contains(&slot))
                .map(|(cell, c)| {
                    let (w, h) = area_px(*c, *r);
                    // A slot in a tabbed cell loses a second tab bar.
                    let inner = if cell.len() > 1 { TAB_BAR_PX } else { 0.0 };
                    (w, h - inner)
                })
        })
        .unwrap_or(crate::viz::plot::DEFAULT_PANEL)
}

/// Height of a time-series view's value axis in `slot`, px: the drawing
/// area less the time axis' tick labels.
pub fn value_axis_px(ctx: &Ctx, slot: Slot) -> f64 {
    slot_px(ctx, slot).1 - 22.0
}

/// Playback speed of the animation (a fraction of real time).
pub const ANIMATION_SPEED: f64 = 0.02;

/// First and last time of the animation frames of the first run, s.
pub fn animated_span(ctx: &Ctx) -> (f64, f64) {
    let t = ctx
        .main()
        .result
        .views
        .as_ref()
        .map(|v| v.frames.time_s.as_slice())
        .unwrap_or(&[]);
    (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(0.0),
    )
}

/// Log every view of `ctx`.
pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    use rayon::prelude::*;
    type Part = fn(&rerun::RecordingStream, &Ctx) -> Result<()>;
    // The views log disjoint entities, so they are converted at once (the
    // stream is shared between threads; the order of its messages does not
    // matter to the viewer).
    let parts: [Part; 7] = [
        gears::log,
        plane::log,
        stiffness::log,
        time::log,
        spectra::log,
        spectrogram::log,
        notes::log,
    ];
    parts.par_iter().try_for_each(|f| f(rec, ctx))
}

/// Samples of the shown revolutions of a response of run `run` (its own pinion).
pub fn shown_samples(ctx: &Ctx, run: usize, r: &crate::dynamics::Response) -> usize {
    let z1 = ctx.runs[run].case.pair.gears[0].teeth;
    ((SHOWN_REVOLUTIONS * z1 * r.steps_per_mesh) as usize).min(r.time_s.len())
}

/// How far the zoom window starts before the fault impulse, pinion
/// revolutions: the two impulses in it sit at 0.1 and 0.6 of its width, clear
/// of the legend in the top-right corner (at half a revolution the legend
/// covered the second impulse's top: the viewer drew 165 µm as 119 µm).
const ZOOM_LEAD_REV: f64 = 0.2;

/// The zoom window of the time views, s: two pinion revolutions starting
/// [`ZOOM_LEAD_REV`] before the largest faulty acceleration of the first
/// run (its fault impulse), inside the shown revolutions.
pub fn zoom_window(ctx: &Ctx) -> (f64, f64) {
    let run = ctx.main();
    let rev = 1.0 / run.result.rotation_frequency_hz;
    let c = run.result.faulty.as_ref().unwrap_or(&run.result.healthy);
    let r = &c.response;
    let n = shown_samples(ctx, 0, r);
    let t0 = r.time_s.first().copied().unwrap_or(0.0);
    let t_end = r.time_s.get(n.saturating_sub(1)).copied().unwrap_or(t0);
    let peak = r.acceleration_m_s2[..n]
        .iter()
        .enumerate()
        .fold(
            (0, 0.0f64),
            |m, (i, a)| if a.abs() > m.1 { (i, a.abs()) } else { m },
        )
        .0;
    let tp = r.time_s.get(peak).copied().unwrap_or(t0);
    let start = (tp - ZOOM_LEAD_REV * rev).clamp(t0, (t_end - 2.0 * rev).max(t0));
    (start, (start + 2.0 * rev).min(t_end))
}

/// Time-series view properties: the time axis showing `window` (s), the
/// value axis `range` when given, the legend in the top right corner.
pub fn series_props(window: Option<(f64, f64)>, range: Option<(f64, f64)>) -> Vec<Property> {
    use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary};
    let mut v = vec![prop(
        &PlotLegend::new()
            .with_corner(Corner2D::RightTop)
            .with_visible(true),
    )];
    if let Some((a, b)) = window {
        let ns = |t: f64| TimeRangeBoundary::Absolute(TimeInt((t * 1e9).round() as i64));
        v.push(prop(&TimeAxis::new().with_view_range(TimeRange {
            start: ns(a),
            end: ns(b),
        })));
    }
    if let Some((lo, hi)) = range {
        v.push(prop(
            &ScalarAxis::new().with_range(rerun::components::Range1D::new(lo, hi)),
        ));
    }
    v
}

/// Times (s, at pinion speed `omega`) of the static analysis' angles,
/// repeated over the shown revolutions: the abscissa of its static curves.
pub fn static_times(st: &crate::stiffness::loaded::StaticAnalysis, omega: f64) -> Vec<f64> {
    let shown = SHOWN_REVOLUTIONS as f64 * std::f64::consts::TAU;
    let period = st.period_rad();
    let n = st.angle_rad.len();
    let reps = (shown / period).ceil() as usize;
    (0..n * reps)
        .map(|i| i as f64 * period / n as f64 / omega)
        .collect()
}

/// A value range for a time-series view `height_px` tall that shows
/// `values` with at least three labelled ticks, the data clear of a legend
/// of `legend` entries in the top-right corner. The viewer (egui_plot 0.3x,
/// `log_grid_spacer(10)`, y labels drawn from 20 px and fully from 30 px
/// apart, `AxisHints::new_y`) ticks at powers of ten only: the range is the
/// data widened by 5 % below and above by the legend's height (20 px an
/// entry and 12 px; at least a quarter of the span), then at the finest power
/// of ten whose ticks are 30 px apart it is extended, on the side that costs
/// less, until it holds three of them.
pub fn legible_range<'a>(
    values: impl Iterator<Item = &'a [f64]>,
    height_px: f64,
    legend: usize,
) -> (f64, f64) {
    let (lo, hi) = values
        .flat_map(|v| v.iter())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-12 * hi.abs().max(1e-300));
    let lo = lo - 0.05 * span;
    // The legend's share of the height, as a share of the data's span.
    let h = height_px.max(3.0 * SERIES_TICK_PX + 10.0);
    let box_px = (LEGEND_ENTRY_PX * legend as f64 + 12.0).min(0.6 * h);
    let room = (box_px / (h - box_px)).max(0.25);
    legible((lo, hi + room * (hi - lo)), height_px)
}

/// Height of one legend entry of a time-series view, px.
const LEGEND_ENTRY_PX: f64 = 20.0;

/// Least distance of two labelled value ticks in a time-series view, px.
pub const SERIES_TICK_PX: f64 = 30.0;

/// `(lo, hi)` extended to hold three ticks of a power of ten at least
/// [`SERIES_TICK_PX`] apart over `height_px`.
pub fn legible((mut lo, mut hi): (f64, f64), height_px: f64) -> (f64, f64) {
    let h = height_px.max(3.0 * SERIES_TICK_PX + 10.0);
    let mut step = 10f64.powf(((hi - lo) / 100.0).log10().floor());
    while h * step / (hi - lo) < SERIES_TICK_PX {
        step *= 10.0;
    }
    // A margin, so that a tick near an edge is drawn, label and all, inside.
    let edge = |lo: f64, hi: f64| 0.04 * (hi - lo);
    let count = |lo: f64, hi: f64| {
        let e = edge(lo, hi);
        ((hi - e) / step).floor() - ((lo + e) / step).ceil() + 1.0
    };
    while count(lo, hi) < 3.0 {
        let below = ((lo + edge(lo, hi)) / step).ceil() * step - step;
        let above = ((hi - edge(lo, hi)) / step).floor() * step + step;
        if lo - below <= above - hi {
            lo = below - 0.06 * (hi - below);
        } else {
            hi = above + 0.06 * (above - lo);
        }
    }
    (lo, hi)
}

/// How many ticks the viewer labels on a value axis `(lo, hi)` drawn
/// `height_px` tall: the multiples of the finest power of ten at least
/// [`SERIES_TICK_PX`] apart (for checks).
#[cfg(test)]
pub fn labelled_ticks((lo, hi): (f64, f64), height_px: f64) -> usize {
    let mut step = 10f64.powf(((hi - lo) / 1000.0).log10().floor());
    while height_px * step / (hi - lo) < SERIES_TICK_PX {
        step *= 10.0;
    }
    ((hi / step).floor() - (lo / step).ceil() + 1.0).max(0.0) as usize
}

/// Style of a series: legend name, colour, width, and min–max aggregation
/// stored with it: where a pixel covers several samples the viewer draws their
/// range, so every impulse keeps its peak at any zoom (an averaging policy,
/// which a viewer may default to or a user pick, halves a broken tooth's
/// impulse in the whole-record view).
pub fn series_style(
    rec: &rerun::RecordingStream,
    path: &str,
    name: &str,
    color: [u8; 3],
    width: f32,
) -> Result<()> {
    series_style_color(rec, path, name, super::plot::rgb(color), width)
}

/// [`series_style`] with any colour (a translucent one, say).
pub fn series_style_color(
    rec: &rerun::RecordingStream,
    path: &str,
    name: &str,
    color: rerun::Color,
    width: f32,
) -> Result<()> {
    rec.log_static(
        path,
        &rerun::SeriesLines::new()
            .with_names([name])
            .with_colors([color])
            .with_widths([width])
            .with_aggregation_policy(rerun::components::AggregationPolicy::MinMax),
    )?;
    Ok(())
}

/// Values `v` at times `t` (s) on the `time` timeline.
pub fn send_series(
    rec: &rerun::RecordingStream,
    path: &str,
    t: &[f64],
    v: impl Iterator<Item = f64>,
) -> Result<()> {
    rec.send_columns(
        path,
        [rerun::TimeColumn::new_duration_secs(
            "time",
            t.iter().copied(),
        )],
        rerun::Scalars::new(v).columns_of_unit_batches()?,
    )?;
    Ok(())
}

/// `v` (sampled at `t`) linearly interpolated at `at`; NaN outside.
pub fn resample(t: &[f64], v: &[f64], at: &[f64]) -> Vec<f64> {
    let mut j = 0;
    at.iter()
        .map(|&x| {
            if t.is_empty() || x < t[0] || x > t[t.len() - 1] {
                return f64::NAN;
            }
            while j + 1 < t.len() && t[j + 1] < x {
                j += 1;
            }
            if j + 1 >= t.len() {
                return v[t.len() - 1];
            }
            let w = (x - t[j]) / (t[j + 1] - t[j]).max(1e-300);
            v[j] * (1.0 - w) + v[j + 1] * w
        })
        .collect()
}

pub use crate::analysis::views::min_max;

#[cfg(test)]
mod tests {
    use super::*;

    /// The value ranges of the time views: what the seed run's views hold
    /// (DTE 49–205 µm, stiffness 160–400 N/µm, velocity ±600 mm/s, an
    /// acceleration of ±12 000 m/s², a difference of ±1 µm) and a sweep of
    /// spans and offsets, at the layouts' heights: at least three ticks the
    /// viewer labels, and the data inside.
    #[test]
    fn legible_ranges_give_three_labelled_ticks_and_hold_the_data() {
        let mut cases = vec![
            (49.0, 205.0),
            (160.0, 400.0),
            (-655.0, 775.0),
            (-1.3e4, 1.6e4),
            (-1.05, 1.3),
            (0.0, 1.0),
        ];
        for e in -6..6 {
            for m in [1.0, 1.2, 1.5, 1.9, 2.5, 3.7, 5.0, 7.7] {
                let span = m * 10f64.powi(e);
                for off in [-0.5, 0.0, 0.3, 7.0] {
                    cases.push((off * span, off * span + span));
                }
            }
        }
        for h in [120.0, 160.0, 195.0, 240.0, 330.0] {
            for &(lo, hi) in &cases {
                let (a, b) = legible((lo, hi), h);
                assert!(a <= lo && b >= hi, "({lo}, {hi}) → ({a}, {b})");
                let n = labelled_ticks((a, b), h);
                assert!(n >= 3, "({lo}, {hi}) at {h} px → ({a}, {b}): {n} ticks");
                // Not widened more than needed: with ticks at powers of ten
                // only, the data keep at least a fifth of the axis (a span of
                // half a step centred on a tick, on a short axis: a quarter).
                assert!((hi - lo) >= 0.2 * (b - a), "({lo}, {hi}) → ({a}, {b})");
            }
        }
        // 49–205 µm over 195 px: 0, 100, 200 (10 µm steps are 12 px apart),
        // the 0 a margin inside.
        let (a, b) = legible((49.0, 205.0), 195.0);
        assert!(
            a < -8.0 && a > -15.0 && b > 205.0 && b < 212.0,
            "({a}, {b})"
        );
    }

    #[test]
    fn the_slots_fill_the_design_window() {
        for table in [&TEACH, &DIAGNOSE, &COMPARE] {
            let rows: f64 = table.iter().map(|(r, _)| r).sum();
            assert!((rows - 1.0).abs() < 1e-9);
            for (_, row) in table.iter() {
                let cols: f64 = row.iter().map(|(_, c)| c).sum();
                assert!((cols - 1.0).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn min_max_keeps_every_extreme_of_each_bin() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        let mut v = vec![0.0; 1000];
        v[123] = 5.0;
        v[877] = -7.0;
        let (to, vo) = min_max(&t, &v, 50);
        assert!(to.len() <= 100);
        assert!(vo.contains(&5.0) && vo.contains(&-7.0));
        assert!(to.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn resample_interpolates_and_is_nan_outside() {
        let r = resample(
            &[0.0, 1.0, 2.0],
            &[0.0, 10.0, 0.0],
            &[-1.0, 0.5, 1.5, 2.0, 3.0],
        );
        assert!(r[0].is_nan() && r[4].is_nan());
        assert_eq!(&r[1..4], &[5.0, 5.0, 0.0]);
    }
}
