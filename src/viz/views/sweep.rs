//! A sweep recording: each headline figure and indicator against the first
//! swept value, one line per value of the second (a family of curves, mean
//! over any further axes), drawn as line plots with axes; the table itself
//! in a dataframe view; the points on their own timeline `point`, so that
//! scrubbing it marks the point in every plot and shows its figures.

use anyhow::Result;
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    DataframeView, Grid, Horizontal, Spatial2DView, TextDocumentView, TimePanel, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::DataframeQuery;

use crate::sweep::Row;
use crate::viz::board::{self, Board, Sink, prop};
use crate::viz::paths;
use crate::viz::plot::{Axes, CATEGORICAL, rgb};

/// The figures plotted (ids of `Row::fields`).
const SHOWN: [&str; 8] = [
    "fm4",
    "na4",
    "kurtosis",
    "sideband_level_factor",
    "energy_ratio",
    "max_dte_m",
    "max_acceleration_m_s2",
    "mean_stiffness_n_per_m",
];

/// The colour of curve `i` of `n`: categorical up to eight, else a ramp
/// from blue to orange (the order of the values).
fn ramp(i: usize, n: usize) -> [u8; 3] {
    if n <= CATEGORICAL.len() {
        return CATEGORICAL[i % CATEGORICAL.len()];
    }
    let u = if n > 1 {
        i as f64 / (n - 1) as f64
    } else {
        0.0
    };
    let mix = |a: f64, b: f64| (a + (b - a) * u) as u8;
    [mix(70.0, 255.0), mix(150.0, 140.0), mix(255.0, 30.0)]
}

/// An axis name short enough for a title: the first key of a multi-key axis.
fn short(axis: &str) -> String {
    match axis.split_once('+') {
        Some((first, _)) => format!("{first} (+)"),
        None => axis.to_string(),
    }
}

fn distinct(rows: &[Row], axis: usize) -> Vec<f64> {
    let mut v: Vec<f64> = rows.iter().map(|r| r.values[axis]).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// The curves of field `fi`: for each value of axis 1 (or one curve), the
/// mean over the other axes at each value of axis 0 (NaN where no point ran).
fn curves(rows: &[Row], n_axes: usize, fi: usize) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let xs = distinct(rows, 0);
    let groups = if n_axes > 1 {
        distinct(rows, 1)
    } else {
        vec![f64::NAN]
    };
    let ys = groups
        .iter()
        .map(|g| {
            xs.iter()
                .map(|x| {
                    let pts: Vec<f64> = rows
                        .iter()
                        .filter(|r| {
                            r.error.is_empty()
                                && r.values[0] == *x
                                && (n_axes < 2 || r.values[1] == *g)
                        })
                        .map(|r| r.figures()[fi])
                        .filter(|v| v.is_finite())
                        .collect();
                    if pts.is_empty() {
                        f64::NAN
                    } else {
                        pts.iter().sum::<f64>() / pts.len() as f64
                    }
                })
                .collect()
        })
        .collect();
    (xs, groups, ys)
}

fn plot_axes(axes: &[String], f: &str, ys: &[Vec<f64>], xs: &[f64]) -> Axes {
    let (lo, hi) = ys
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let pad = 0.08 * (hi - lo).abs().max(1e-9 * hi.abs().max(1e-30));
    Axes::new(
        (
            xs.first().copied().unwrap_or(0.0),
            xs.last().copied().unwrap_or(1.0),
        ),
        (lo - pad, hi + pad),
        &short(&axes[0]),
        f,
    )
}

/// Write the sweep recording of `rows` (swept `axes`) to `sink`.
pub fn record_sweep(axes: &[String], rows: &[Row], sink: &Sink) -> Result<()> {
    let fields = Row::fields();
    let mut b = Board::new();
    let shown: Vec<(usize, &str)> = SHOWN
        .iter()
        .filter_map(|f| fields.iter().position(|g| g == f).map(|i| (i, *f)))
        .collect();
    let by = |f: &str| {
        if axes.len() > 1 {
            format!(
                "{f} vs {}, one line per {}",
                short(&axes[0]),
                short(&axes[1])
            )
        } else {
            format!("{f} vs {}", short(&axes[0]))
        }
    };
    let mut plots = Vec::new();
    for &(fi, f) in &shown {
        let (xs, _, ys) = curves(rows, axes.len(), fi);
        let ax = plot_axes(axes, f, &ys, &xs);
        let name = by(f);
        plots.push(b.view(
            &name,
            Spatial2DView::new(name.clone()).with_origin(format!("/{}/{f}", paths::SWEEP)),
            vec![prop(&ax.bounds())],
        ));
    }
    let table = b.view(
        "Sweep table (one row per point)",
        DataframeView::new("Sweep table (one row per point)")
            .with_origin(format!("/{}", paths::SWEEP_TABLE)),
        vec![prop(&DataframeQuery::new().with_timeline("point"))],
    );
    let point_name = "The point at the cursor";
    let point = b.view(
        point_name,
        TextDocumentView::new(point_name).with_origin(format!("/{}/point", paths::SWEEP)),
        Vec::new(),
    );
    let root = Horizontal::new([
        Grid::new(plots).with_grid_columns(2).into(),
        Vertical::new([point, table])
            .with_row_shares([0.3, 0.7])
            .into(),
    ])
    .with_column_shares([0.68, 0.32]);
    let bp = board::dashboard(
        root,
        TimePanel::new()
            .with_timeline("point")
            .with_state(PanelState::Collapsed),
    );
    board::send(bp, &b, sink, |rec| {
        let mut plot_of = Vec::new();
        for &(fi, f) in &shown {
            let (xs, groups, ys) = curves(rows, axes.len(), fi);
            let ax = plot_axes(axes, f, &ys, &xs);
            plot_of.push(ax.clone());
            let base = format!("{}/{f}", paths::SWEEP);
            ax.log(rec, &format!("{base}/axes"))?;
            for (gi, (g, y)) in groups.iter().zip(&ys).enumerate() {
                let color = ramp(gi, groups.len());
                let label = if axes.len() > 1 {
                    format!("{g}")
                } else {
                    f.to_string()
                };
                rec.log_static(
                    format!("{base}/curves/{gi}"),
                    &rerun::LineStrips2D::new([ax.line(&xs, y)])
                        .with_colors([rgb(color)])
                        .with_radii([rerun::Radius::new_ui_points(1.2)]),
                )?;
                let pts: Vec<[f32; 2]> = ax.line(&xs, y);
                let last = pts.last().copied().unwrap_or([0.0, 0.0]);
                rec.log_static(
                    format!("{base}/curves/{gi}/points"),
                    &rerun::Points2D::new(pts)
                        .with_colors([rgb(color)])
                        .with_radii([rerun::Radius::new_ui_points(2.5)]),
                )?;
                rec.log_static(
                    format!("{base}/curves/{gi}/label"),
                    &rerun::Points2D::new([last])
                        .with_labels([label])
                        .with_show_labels(axes.len() > 1)
                        .with_colors([rgb(color)])
                        .with_radii([rerun::Radius::new_ui_points(0.0)]),
                )?;
            }
        }
        // The points on their own timeline: the cursor in every plot, the
        // point's figures, and the table.
        for r in rows {
            rec.set_time_sequence("point", r.index as i64);
            let figs = r.figures();
            for (&(fi, f), ax) in shown.iter().zip(&plot_of) {
                if figs[fi].is_finite() {
                    rec.log(
                        format!("{}/{f}/cursor", paths::SWEEP),
                        &rerun::Points2D::new([ax.map(r.values[0], figs[fi])])
                            .with_colors([rgb([255, 255, 255])])
                            .with_radii([rerun::Radius::new_ui_points(5.0)]),
                    )?;
                }
            }
            let mut text = format!("# Point {}\n\n", r.index);
            for (a, v) in axes.iter().zip(&r.values) {
                text += &format!("- **{a}** = {v}\n");
            }
            if !r.error.is_empty() {
                text += &format!("\n> {}\n", r.error);
            }
            text += "\n| figure | value |\n|---|---|\n";
            for (f, v) in fields.iter().zip(&figs) {
                text += &format!("| {f} | {v:.5e} |\n");
            }
            rec.log(
                format!("{}/point", paths::SWEEP),
                &rerun::TextDocument::from_markdown(text),
            )?;
            for (a, v) in axes.iter().zip(&r.values) {
                rec.log(
                    format!("{}/{}", paths::SWEEP_TABLE, a.replace(['.', '[', ']'], "_")),
                    &rerun::Scalars::new([*v]),
                )?;
            }
            for (f, v) in fields.iter().zip(&figs) {
                rec.log(
                    format!("{}/{f}", paths::SWEEP_TABLE),
                    &rerun::Scalars::new([*v]),
                )?;
            }
        }
        rec.reset_time();
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_runs_from_blue_to_orange() {
        assert_eq!(ramp(0, 3), CATEGORICAL[0]);
        assert_eq!(ramp(2, 3), CATEGORICAL[2]);
        assert_eq!(ramp(0, 20), [70, 150, 255]);
        assert_eq!(ramp(19, 20), [255, 140, 30]);
    }
}
