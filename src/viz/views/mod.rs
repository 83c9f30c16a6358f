//! The recording's views, one file each: its blueprint part, its logging and
//! its paragraph of the guide. This file puts them into the two layouts and
//! holds what several views share (series logging, the zoom window).

pub mod gears;
pub mod notes;
pub mod plane;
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
use crate::views::SHOWN_REVOLUTIONS;

/// The blueprint of `ctx` and the properties of its views; an error when
/// `--show` names no view.
pub fn blueprint(ctx: &Ctx) -> Result<(Blueprint, Board)> {
    let mut b = Board::focused(ctx.look.show.as_deref());
    let gears = gears::view(ctx, &mut b);
    let plane = plane::view(ctx, &mut b);
    let notes = notes::view(ctx, &mut b);
    let stiff = stiffness::view(ctx, &mut b);
    let [dte, acc, vel] = time::views(ctx, &mut b);
    let spectra = spectra::view(ctx, &mut b);
    let sgram = spectrogram::view(ctx, &mut b);
    let root: ContainerLike = match ctx.look.layout {
        Layout::Teach => Vertical::new([
            Horizontal::new([gears, plane, notes])
                .with_column_shares([0.42, 0.33, 0.25])
                .into(),
            Horizontal::new([stiff, dte, acc]).into(),
            Horizontal::new([spectra, sgram, vel])
                .with_column_shares([0.45, 0.3, 0.25])
                .into(),
        ])
        .with_row_shares([0.42, 0.3, 0.28])
        .into(),
        Layout::Diagnose => Vertical::new([
            Horizontal::new([dte, acc, vel]).into(),
            Horizontal::new([spectra, sgram, notes])
                .with_column_shares([0.45, 0.3, 0.25])
                .into(),
            Horizontal::new([gears, plane, stiff]).into(),
        ])
        .with_row_shares([0.35, 0.38, 0.27])
        .into(),
    };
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
    gears::log(rec, ctx)?;
    plane::log(rec, ctx)?;
    stiffness::log(rec, ctx)?;
    time::log(rec, ctx)?;
    spectra::log(rec, ctx)?;
    spectrogram::log(rec, ctx)?;
    notes::log(rec, ctx)?;
    Ok(())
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

/// The range of `values` widened by 5 % below and 25 % above (a value axis
/// shared by views): the top fifth is room for the legend in the top-right
/// corner, which otherwise hides the tops of the impulses under it.
pub fn padded_range<'a>(values: impl Iterator<Item = &'a [f64]>) -> (f64, f64) {
    let (lo, hi) = values
        .flat_map(|v| v.iter())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-12);
    (lo - 0.05 * span, hi + 0.25 * span)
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

/// Min–max decimation of `(t, v)` into `bins` bins: each bin gives its
/// minimum and maximum in time order, so the envelope of a long record (and
/// every impulse in it) survives at a few thousand points.
pub fn min_max(t: &[f64], v: &[f64], bins: usize) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(v.len());
    if n <= 2 * bins {
        return (t[..n].to_vec(), v[..n].to_vec());
    }
    let per = n.div_ceil(bins);
    let (mut to, mut vo) = (Vec::with_capacity(2 * bins), Vec::with_capacity(2 * bins));
    for s in (0..n).step_by(per) {
        let e = (s + per).min(n);
        let (mut lo, mut hi) = (s, s);
        for i in s..e {
            if v[i] < v[lo] {
                lo = i;
            }
            if v[i] > v[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            to.push(t[i]);
            vo.push(v[i]);
        }
    }
    (to, vo)
}

#[cfg(test)]
mod tests {
    use super::*;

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
