//! The responses over time: dynamic transmission error [µm], vibration
//! acceleration [m/s²] and velocity [mm/s]. Each opens on two revolutions
//! around a fault impulse (stored time-axis range); a tab shows the whole
//! record (min–max decimated), another the conditions side by side on one
//! value range with their difference (faulty − healthy, or B − A).

use anyhow::Result;
use rerun::blueprint::{ContainerLike, Horizontal, TimeSeriesView};

use super::{
    Slot, legible_range, min_max, resample, send_series, series_props, series_style, shown_samples,
    value_axis_px, zoom_window,
};
use crate::viz::board::Board;
use crate::viz::paths;
use crate::viz::{Ctx, DIFFERENCE_COLOR};

/// Bins of the whole-record views (each gives a minimum and a maximum).
const WHOLE_BINS: usize = 3000;

/// A response quantity: its series group (whose last part also keys its
/// difference and whole-record series), view title, scale from SI, samples.
struct Quantity {
    group: &'static str,
    title: &'static str,
    scale: f64,
    get: fn(&crate::dynamics::Response) -> &[f64],
    slot: Slot,
}

impl Quantity {
    const fn new(
        group: &'static str,
        title: &'static str,
        scale: f64,
        get: fn(&crate::dynamics::Response) -> &[f64],
        slot: Slot,
    ) -> Self {
        Quantity {
            group,
            title,
            scale,
            get,
            slot,
        }
    }

    /// `dte`, `acceleration`, `velocity`: the key under `difference/` and `whole/`.
    fn key(&self) -> &'static str {
        self.group.rsplit('/').next().unwrap_or(self.group)
    }
}

#[rustfmt::skip]
const DTE: Quantity = Quantity::new(paths::DTE, "Dynamic transmission error [µm]", 1e6, |r| &r.dte_m, Slot::Dte);
#[rustfmt::skip]
const ACC: Quantity = Quantity::new(paths::ACCELERATION, "Vibration acceleration [m/s²]", 1.0, |r| &r.acceleration_m_s2, Slot::Acc);
#[rustfmt::skip]
const VEL: Quantity = Quantity::new(paths::VELOCITY, "Vibration velocity [mm/s]", 1e3, |r| &r.velocity_m_s, Slot::Velocity);

fn origin(p: &str) -> String {
    format!("/{p}")
}

/// The shown part of a quantity of every trace, scaled, for a shared range.
fn shown_values(ctx: &Ctx, q: &Quantity) -> Vec<Vec<f64>> {
    ctx.traces
        .iter()
        .map(|t| {
            let r = &t.cond.response;
            (q.get)(r)[..shown_samples(ctx, t.run, r)]
                .iter()
                .map(|v| v * q.scale)
                .collect()
        })
        .collect()
}

/// Legend entries of a view of `q` holding `traces` traces: the static
/// LTE of the first run joins the DTE's (two more lines).
fn entries(ctx: &Ctx, q: &Quantity, traces: usize, with_lte: bool) -> usize {
    let lte = if with_lte && q.key() == "dte" && ctx.main().result.loaded.is_some() {
        1 + usize::from(ctx.main().result.faulty.is_some())
    } else {
        0
    };
    traces + lte
}

/// The views of one quantity: zoom, whole record, side by side with the difference.
fn quantity_views(ctx: &Ctx, b: &mut Board, q: &Quantity) -> ContainerLike {
    if ctx.look.layout == crate::viz::Layout::Compare {
        return compare_views(ctx, b, q);
    }
    let z = Some(zoom_window(ctx));
    let height = value_axis_px(ctx, q.slot);
    let shown = shown_values(ctx, q);
    let legend = entries(ctx, q, ctx.traces.len(), true);
    let range = legible_range(shown.iter().map(|v| v.as_slice()), height, legend);
    let zoom_name = format!("{}, {}", q.title, zoom_label(ctx));
    let zoom = b.view(
        &zoom_name,
        TimeSeriesView::new(zoom_name.clone()).with_origin(origin(q.group)),
        series_props(z, Some(range)),
    );
    let whole = whole_view(b, q, range);
    // Side by side: each condition (single run) or each run (comparison) on
    // the same value range, then their difference.
    let mut side: Vec<ContainerLike> = Vec::new();
    if ctx.comparing() {
        for run in &ctx.runs {
            let n = format!("{}: {}", run.name, q.title);
            side.push(b.view(
                &n,
                TimeSeriesView::new(n.clone()).with_origin(format!("/{}/{}", q.group, run.key)),
                series_props(z, Some(range)),
            ));
        }
    } else {
        for t in &ctx.traces {
            let n = format!("{}, {}", q.title, t.name);
            side.push(
                b.view(
                    &n,
                    TimeSeriesView::new(n.clone())
                        .with_origin(origin(q.group))
                        .with_contents([format!("$origin/{}", t.key)]),
                    series_props(z, Some(range)),
                ),
            );
        }
    }
    let any_difference = ctx.comparing() || ctx.main().result.faulty.is_some();
    if any_difference {
        side.push(difference_view(ctx, b, q, height));
    }
    let side: ContainerLike = Horizontal::new(side)
        .with_name(format!("{}: side by side and difference", q.title))
        .into();
    // A comparison opens on the runs side by side (overlaid, four traces
    // hide each other); a single run on its two conditions overlaid.
    let mut tabs = if ctx.comparing() {
        vec![side, zoom]
    } else {
        vec![zoom, side]
    };
    tabs.push(whole);
    b.tabs(tabs)
}

/// The whole record of `q` (min–max decimated) on the value range `range`.
fn whole_view(b: &mut Board, q: &Quantity, range: (f64, f64)) -> ContainerLike {
    let name = format!("{}, whole record", q.title);
    b.view(
        &name,
        TimeSeriesView::new(name.clone()).with_origin(format!("/{}/{}", paths::WHOLE, q.key())),
        series_props(None, Some(range)),
    )
}

/// The difference view of `q` (B − A, or faulty − healthy) on the zoom window.
fn difference_view(ctx: &Ctx, b: &mut Board, q: &Quantity, height: f64) -> ContainerLike {
    let name = format!("{}, {}", q.title, difference_label(ctx));
    b.view(
        &name,
        TimeSeriesView::new(name.clone()).with_origin(format!(
            "/{}/{}",
            paths::DIFFERENCE,
            q.key()
        )),
        series_props(
            Some(zoom_window(ctx)),
            Some(difference_range(ctx, q, height)),
        ),
    )
}

/// Peaks of two ranges further apart than this ratio open the comparison on
/// each run's own range (on one range the smaller run is a flat line).
const OWN_RANGE_RATIO: f64 = 5.0;

/// The views of one quantity in the comparison layout, each the full width:
/// every condition of every run overlaid on one range; each run (or, for a
/// single run, each condition) on its own range side by side; the fault's
/// own effect (faulty − healthy) of each run side by side, each on its own
/// range; B − A; the whole record. It opens on the overlay, or on the own
/// ranges when the runs' peaks differ by more than [`OWN_RANGE_RATIO`].
fn compare_views(ctx: &Ctx, b: &mut Board, q: &Quantity) -> ContainerLike {
    let z = Some(zoom_window(ctx));
    let height = value_axis_px(ctx, q.slot);
    let shown = shown_values(ctx, q);
    let range = legible_range(shown.iter().map(|v| v.as_slice()), height, ctx.traces.len());
    // A run's own faulty − healthy is logged beside its traces: left out of
    // the overlay and the own-range views, shown in its own tab.
    let own_effects: Vec<String> = ctx
        .runs
        .iter()
        .filter(|r| ctx.comparing() && !r.key.is_empty())
        .map(|r| format!("- /{}/{}/faulty_minus_healthy", q.group, r.key))
        .collect();
    let contents = |base: &str| {
        let mut c = vec![format!("{base}/**")];
        c.extend(own_effects.iter().cloned());
        c
    };
    let name = format!(
        "{}: every condition overlaid, one range, {}",
        q.title,
        zoom_label(ctx)
    );
    // The overlay leaves the static LTE to the own-range view of its run.
    let mut in_overlay = contents("$origin");
    in_overlay.extend(["healthy", "faulty"].map(|c| {
        let run = ctx.main();
        let prefix = if run.key.is_empty() {
            String::new()
        } else {
            format!("{}/", run.key)
        };
        format!("- /{}/{prefix}static_lte_{c}", q.group)
    }));
    let overlay = b.view(
        &name,
        TimeSeriesView::new(name.clone())
            .with_origin(origin(q.group))
            .with_contents(in_overlay),
        series_props(z, Some(range)),
    );
    // Each run (or condition) on its own range.
    let groups: Vec<(String, String, Vec<usize>)> = if ctx.comparing() {
        ctx.runs
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let idx = (0..ctx.traces.len())
                    .filter(|&j| ctx.traces[j].run == i)
                    .collect();
                (r.name.clone(), format!("/{}/{}", q.group, r.key), idx)
            })
            .collect()
    } else {
        ctx.traces
            .iter()
            .enumerate()
            .map(|(j, t)| (t.name.clone(), format!("/{}/{}", q.group, t.key), vec![j]))
            .collect()
    };
    let peak = |idx: &[usize]| {
        idx.iter()
            .flat_map(|&j| shown[j].iter())
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let mut own = Vec::new();
    // The tab holding the `--show` view, where that is inside a container.
    let mut focus_tab = None;
    for (who, path, idx) in &groups {
        let n = format!("{who}: {} on its own range", q.title);
        if b.is_focus(&n) {
            focus_tab = Some(1);
        }
        let legend = entries(
            ctx,
            q,
            idx.len(),
            idx.iter().any(|&j| ctx.traces[j].run == 0),
        );
        let r = legible_range(idx.iter().map(|&j| shown[j].as_slice()), height, legend);
        own.push(
            b.view(
                &n,
                TimeSeriesView::new(n.clone())
                    .with_origin(path.clone())
                    .with_contents(contents("$origin")),
                series_props(z, Some(r)),
            ),
        );
    }
    let own: ContainerLike = Horizontal::new(own)
        .with_name(format!("{}: each on its own range", q.title))
        .into();
    // The fault's own effect of each run, side by side on its own range.
    let mut effect = Vec::new();
    for p in difference_pairs(ctx)
        .iter()
        .filter(|p| p.0.ends_with("faulty_minus_healthy"))
    {
        let run = &ctx.runs[p.4];
        let who = if run.name.is_empty() {
            String::new()
        } else {
            format!("{}: ", run.name)
        };
        let n = format!("{who}{} faulty − healthy", q.title);
        if b.is_focus(&n) {
            focus_tab = Some(2);
        }
        let path = if ctx.comparing() {
            format!("/{}/{}", q.group, p.0)
        } else {
            format!("/{}/{}/{}", paths::DIFFERENCE, q.key(), p.0)
        };
        let (_, d) = difference(ctx, q, p);
        effect.push(b.view(
            &n,
            TimeSeriesView::new(n.clone()).with_origin(path),
            series_props(
                z,
                Some(legible_range(std::iter::once(d.as_slice()), height, 1)),
            ),
        ));
    }
    let mut tabs = vec![overlay, own];
    if !effect.is_empty() {
        tabs.push(
            Horizontal::new(effect)
                .with_name(format!(
                    "{}: the fault's own effect (faulty − healthy)",
                    q.title
                ))
                .into(),
        );
    }
    if ctx.comparing() {
        tabs.push(difference_view(ctx, b, q, height));
    }
    tabs.push(whole_view(b, q, range));
    let peaks: Vec<f64> = groups.iter().map(|g| peak(&g.2)).collect();
    let (lo, hi) = peaks
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(*p), b.max(*p)));
    let first = usize::from(ctx.comparing() && hi > OWN_RANGE_RATIO * lo.max(1e-300));
    b.tabs_opening(tabs, focus_tab.unwrap_or(first))
}

/// What the zoomed views show: two revolutions from just before the fault impulse,
/// or (no fault) from just before the largest acceleration.
fn zoom_label(ctx: &Ctx) -> &'static str {
    if ctx.main().result.faulty.is_some() {
        "2 revolutions from the fault impulse"
    } else {
        "2 revolutions from the largest acceleration"
    }
}

fn difference_label(ctx: &Ctx) -> String {
    if ctx.runs.len() > 2 {
        format!(
            "difference from {} (each run − {})",
            ctx.runs[0].name, ctx.runs[0].name
        )
    } else if ctx.comparing() {
        format!("difference {} − {}", ctx.runs[1].name, ctx.runs[0].name)
    } else {
        "difference faulty − healthy".into()
    }
}

/// The three time views: DTE, acceleration (with the bearing tabs), velocity.
pub fn views(ctx: &Ctx, b: &mut Board) -> [ContainerLike; 3] {
    let z = Some(zoom_window(ctx));
    let dte = quantity_views(ctx, b, &DTE);
    let mut acc = quantity_views(ctx, b, &ACC);
    if ctx.traces.iter().any(|t| t.cond.response.bearing.is_some()) {
        let n1 = "Pinion-bearing acceleration [m/s²]";
        let n2 = "Pinion-bearing velocity [mm/s]";
        let v1 = b.view(
            n1,
            TimeSeriesView::new(n1).with_origin(origin(paths::BEARING_ACCELERATION)),
            series_props(z, None),
        );
        let v2 = b.view(
            n2,
            TimeSeriesView::new(n2).with_origin(origin(paths::BEARING_VELOCITY)),
            series_props(z, None),
        );
        acc = b.tabs(vec![acc, v1, v2]);
    }
    let name = format!("{}, {}", VEL.title, zoom_label(ctx));
    let shown = shown_values(ctx, &VEL);
    let range = legible_range(
        shown.iter().map(|v| v.as_slice()),
        value_axis_px(ctx, VEL.slot),
        ctx.traces.len(),
    );
    let vel = b.view(
        &name,
        TimeSeriesView::new(name.clone()).with_origin(origin(VEL.group)),
        series_props(z, Some(range)),
    );
    [dte, acc, vel]
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    for tr in &ctx.traces {
        let r = &tr.cond.response;
        let n = shown_samples(ctx, tr.run, r);
        let t = &r.time_s[..n];
        for q in [&DTE, &ACC, &VEL] {
            let path = paths::join(q.group, &tr.key);
            series_style(rec, &path, &tr.name, tr.color, 1.5)?;
            send_series(rec, &path, t, (q.get)(r)[..n].iter().map(|v| v * q.scale))?;
        }
        for q in [&DTE, &ACC] {
            let path = format!("{}/{}/{}", paths::WHOLE, q.key(), tr.key);
            let scaled: Vec<f64> = (q.get)(r).iter().map(|v| v * q.scale).collect();
            let (tw, vw) = min_max(&r.time_s, &scaled, WHOLE_BINS);
            series_style(rec, &path, &tr.name, tr.color, 1.0)?;
            send_series(rec, &path, &tw, vw.into_iter())?;
        }
        if let Some(bearing) = &r.bearing {
            for (group, scale, values) in [
                (paths::BEARING_VELOCITY, 1e3, &bearing.velocity_m_s),
                (paths::BEARING_ACCELERATION, 1.0, &bearing.acceleration_m_s2),
            ] {
                let path = paths::join(group, &tr.key);
                series_style(rec, &path, &tr.name, tr.color, 1.5)?;
                send_series(rec, &path, t, values[..n].iter().map(|v| v * scale))?;
            }
        }
    }
    log_differences(rec, ctx)?;
    log_static_lte(rec, ctx)
}

/// A difference trace: its key, legend name, the response whose grid is
/// used, the other one, and the run whose shown revolutions it spans.
type DiffPair<'a> = (
    String,
    String,
    &'a crate::dynamics::Response,
    &'a crate::dynamics::Response,
    usize,
);

/// The difference traces: faulty − healthy of a single run, or each run's
/// own faulty − healthy and B − A per condition in a comparison.
fn difference_pairs<'a>(ctx: &'a Ctx) -> Vec<DiffPair<'a>> {
    if ctx.comparing() {
        let a = &ctx.runs[0];
        // Each run's own faulty − healthy (shown with its run), then each
        // run − A per condition.
        let mut v: Vec<_> = ctx
            .runs
            .iter()
            .enumerate()
            .filter_map(|(i, run)| {
                run.result.faulty.as_ref().map(|f| {
                    (
                        format!("{}/faulty_minus_healthy", run.key),
                        format!("{} faulty − healthy", run.name),
                        &run.result.healthy.response,
                        &f.response,
                        i,
                    )
                })
            })
            .collect();
        for b in &ctx.runs[1..] {
            v.push((
                format!("{}/healthy", b.key),
                format!("{} − {}, healthy", b.name, a.name),
                &a.result.healthy.response,
                &b.result.healthy.response,
                0,
            ));
            if let (Some(fa), Some(fb)) = (&a.result.faulty, &b.result.faulty) {
                v.push((
                    format!("{}/faulty", b.key),
                    format!("{} − {}, faulty", b.name, a.name),
                    &fa.response,
                    &fb.response,
                    0,
                ));
            }
        }
        v
    } else {
        let r = ctx.main().result;
        r.faulty
            .iter()
            .map(|f| {
                (
                    "faulty_minus_healthy".to_string(),
                    "faulty − healthy".to_string(),
                    &r.healthy.response,
                    &f.response,
                    0,
                )
            })
            .collect()
    }
}

/// `b − a` of quantity `q` (scaled) on the shown part of `a`'s grid, only
/// where both records have samples (a shorter B gives no NaN tail).
fn difference(ctx: &Ctx, q: &Quantity, p: &DiffPair) -> (Vec<f64>, Vec<f64>) {
    let (_, _, a, b, run) = p;
    let n = shown_samples(ctx, *run, a);
    let t = &a.time_s[..n];
    let bv = resample(&b.time_s, (q.get)(b), t);
    t.iter()
        .zip(bv.iter().zip((q.get)(a)))
        .filter(|(_, (b, _))| b.is_finite())
        .map(|(t, (b, a))| (*t, (b - a) * q.scale))
        .unzip()
}

/// The value range of the difference view of `q` (B − A, or faulty − healthy).
fn difference_range(ctx: &Ctx, q: &Quantity, height: f64) -> (f64, f64) {
    let in_view: Vec<Vec<f64>> = difference_pairs(ctx)
        .iter()
        .filter(|p| !(ctx.comparing() && p.0.ends_with("faulty_minus_healthy")))
        .map(|p| difference(ctx, q, p).1)
        .collect();
    legible_range(in_view.iter().map(|v| v.as_slice()), height, in_view.len())
}

/// Difference traces on the first trace's time grid: faulty − healthy of a
/// single run, or B − A per condition in a comparison.
fn log_differences(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let pairs = difference_pairs(ctx);
    // (key, legend name, the response whose grid is used, the other, its run)
    for p in &pairs {
        let key = &p.0;
        for q in [&DTE, &ACC] {
            // A run's own faulty − healthy sits with the run's traces (its
            // side-by-side view); B − A in the difference view.
            let path = if key.ends_with("faulty_minus_healthy") && ctx.comparing() {
                format!("{}/{}", q.group, key)
            } else {
                format!("{}/{}/{}", paths::DIFFERENCE, q.key(), key)
            };
            // B − A in B's colours when there are more runs than two.
            let run_of = ctx
                .runs
                .iter()
                .position(|r| key.starts_with(&format!("{}/", r.key)));
            let color = match (run_of, key.ends_with("/healthy")) {
                (Some(i), healthy)
                    if ctx.runs.len() > 2 && !key.ends_with("faulty_minus_healthy") =>
                {
                    crate::viz::RUN_COLORS[i.min(crate::viz::MAX_RUNS - 1)][usize::from(!healthy)]
                }
                (_, true) => [150, 200, 255],
                _ => DIFFERENCE_COLOR,
            };
            series_style(rec, &path, &p.1, color, 1.2)?;
            let (tt, dv) = difference(ctx, q, p);
            send_series(rec, &path, &tt, dv.into_iter())?;
        }
    }
    Ok(())
}

/// The static loaded transmission error of the first run beside its DTE.
fn log_static_lte(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    let run = ctx.main();
    let Some(l) = &run.result.loaded else {
        return Ok(());
    };
    let omega = run.case.operating.pinion_speed_rad_s;
    let prefix = if run.key.is_empty() {
        String::new()
    } else {
        format!("{}/", run.key)
    };
    let who = if run.name.is_empty() {
        String::new()
    } else {
        format!("{} ", run.name)
    };
    for (key, color, st) in [
        ("healthy", [150, 210, 170], Some(&l.healthy)),
        ("faulty", [240, 150, 150], l.faulty.as_ref()),
    ] {
        let Some(st) = st else { continue };
        let t = super::static_times(st, omega);
        let n = st.angle_rad.len();
        let path = format!("{}/{prefix}static_lte_{key}", paths::DTE);
        // Thin and half transparent, so the dynamic curve stays readable over it.
        let [r, g, b] = color;
        let translucent = rerun::Color::from_unmultiplied_rgba(r, g, b, 140);
        let name = format!("{who}{key}, static LTE");
        super::series_style_color(rec, &path, &name, translucent, 1.0)?;
        send_series(rec, &path, &t, (0..t.len()).map(|i| st.lte_m[i % n] * 1e6))?;
    }
    Ok(())
}

/// The guide's paragraph.
pub fn guide(ctx: &Ctx) -> String {
    let run = ctx.main();
    let rev = 1.0 / run.result.rotation_frequency_hz;
    let (a, b) = zoom_window(ctx);
    let tabs = if ctx.look.layout == crate::viz::Layout::Compare {
        format!(
            "In this layout each response has the full width: it opens on every condition overlaid on one range (or, when the runs' peaks differ more than {OWN_RANGE_RATIO:.0} times, on each run on its own range, where the smaller is not a flat line); the tabs show each on its own range, the fault's own effect (faulty − healthy) of each run side by side on its own range{}, and the whole record.",
            if ctx.comparing() {
                format!(", the {}", difference_label(ctx))
            } else {
                String::new()
            }
        )
    } else {
        format!(
            "The tab *whole record* shows all recorded revolutions (every impulse should look alike once the run has settled); the tab *side by side and difference* puts the conditions on one value range beside {}.",
            difference_label(ctx)
        )
    };
    let mut g = format!(
        "**Responses** (DTE in µm, acceleration in m/s², velocity in mm/s): the views open on two revolutions ({:.1}–{:.1} ms) from just before the largest impulse. A broken tooth gives one impulse per pinion revolution ({:.2} ms apart): the mesh loses a pair, the pinion runs ahead, then the next pair takes the load with an impact and the response rings down. {tabs}",
        a * 1e3,
        b * 1e3,
        rev * 1e3,
    );
    if run.result.loaded.is_some() {
        g += " The pale lines under the DTE are the static loaded transmission error at the run torque: the dynamic curve oscillates about it.";
    }
    g
}
