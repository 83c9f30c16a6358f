//! A frequency-response recording (`gearscope response --out F.rrd`): per
//! torque, the RMS DTE and the dynamic factor against the mesh frequency,
//! the up branch blue and the down branch orange, the points in contact loss
//! ringed in red, the linear natural frequency and its superharmonic marked
//! as vertical lines labelled with their speed; the guide in words beside.

use anyhow::Result;
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{Grid, Horizontal, Spatial2DView, TextDocumentView, TimePanel};

use crate::response::{Branch, Curve, HYSTERESIS_SHARE, JUMP_RATIO};
use crate::viz::board::{self, Board, Sink, prop};
use crate::viz::plot::{Axes, CATEGORICAL, rgb};

/// Root of the recording's entities.
const ROOT: &str = "response";
/// Colours of the up and down branches (the categorical palette's first two)
/// and of the contact-loss rings.
const UP: [u8; 3] = CATEGORICAL[0];
const DOWN: [u8; 3] = CATEGORICAL[1];
const LOSS: [u8; 3] = [230, 60, 60];
const MARK: [u8; 3] = [200, 200, 200];

/// One plotted figure: its id, its axis title and its value at a point.
struct Figure {
    id: &'static str,
    /// The view's name (short: the panel's title bar at 1280 px holds about 40 characters).
    name: &'static str,
    title: &'static str,
    value: fn(&crate::response::Point) -> f64,
}

const FIGURES: [Figure; 2] = [
    Figure {
        id: "dte_rms",
        name: "RMS DTE",
        title: "RMS DTE (alternating part) [µm]",
        value: |p| p.dte_rms_m * 1e6,
    },
    Figure {
        id: "dynamic_factor",
        name: "dynamic factor",
        title: "dynamic factor max F / F̄ [–]",
        value: |p| p.dynamic_factor,
    },
];

/// The plot's axes for figure `f` of curve `c`, in a cell of a grid of
/// `rows` rows and two columns over 0.7 of the window's width.
fn axes_of(c: &Curve, f: &Figure, rows: usize, z1: f64) -> Axes {
    let xs: Vec<f64> = c.points.iter().map(|p| p.mesh_frequency_hz).collect();
    let ys: Vec<f64> = c.points.iter().map(f.value).collect();
    let fold = |v: &[f64]| {
        v.iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            })
    };
    let (x0, x1) = fold(&xs);
    let (y0, y1) = fold(&ys);
    let pad = 0.08 * (y1 - y0).abs().max(1e-9 * y1.abs().max(1e-30));
    let (w, h) = crate::viz::views::area_px(0.35, 1.0 / rows.max(1) as f64);
    Axes::new(
        (x0, x1),
        (y0.min(0.0) - pad, y1 + pad),
        &format!(
            "mesh frequency [Hz] (pinion speed [rpm] = {:.3} × f_m)",
            60.0 / z1
        ),
        f.title,
    )
    .with_legend(vec![
        ("speed up".to_string(), UP),
        ("speed down".to_string(), DOWN),
        ("contact loss".to_string(), LOSS),
    ])
    .in_panel(w, h)
}

/// The guide: what the plots show, the linear frequencies, the jumps and the hysteresis.
fn guide(curves: &[Curve]) -> String {
    let mut g = String::from(
        "# Frequency response\n\nEach point is the settled response at one pinion speed, started from the previous speed's final state (continuation): **blue** sweeping the speed up, **orange** sweeping it down; a **red ring** marks a point where the flanks lose contact. The grey vertical lines are the natural frequency of the drivetrain linearised at the loaded mean mesh stiffness (the primary resonance, f_m = f_n) and half of it (the superharmonic, 2 f_m = f_n).\n",
    );
    for c in curves {
        let l = &c.linear;
        g += &format!(
            "\n## {} N·m ({})\n\n- linear natural frequency **{:.0} Hz** ({:.0}–{:.0} Hz over the mesh cycle): primary resonance expected near **{:.0} rpm**, superharmonic near {:.0} rpm\n",
            c.torque_nm,
            c.condition,
            l.natural_frequency_hz,
            l.natural_frequency_range_hz[0],
            l.natural_frequency_range_hz[1],
            l.primary_resonance_rpm,
            l.superharmonic_rpm
        );
        if let Some(p) = c
            .points
            .iter()
            .max_by(|a, b| a.dte_rms_m.total_cmp(&b.dte_rms_m))
        {
            g += &format!(
                "- largest response: RMS DTE {:.2} µm at {:.0} rpm ({:.0} Hz, {} branch), dynamic factor {:.3}\n",
                p.dte_rms_m * 1e6,
                p.rpm,
                p.mesh_frequency_hz,
                p.branch.name(),
                p.dynamic_factor
            );
        }
        let lost = c
            .points
            .iter()
            .filter(|p| p.contact_loss_fraction > 0.0)
            .count();
        if lost == 0 {
            g += "- the flanks never part: the mesh stays linear enough that up and down give one curve\n";
        } else {
            g += &format!(
                "- the flanks part at {lost} of {} points: while they are apart the mesh carries no load, so the mean stiffness falls as the response grows (a **softening** nonlinearity) and the peak bends towards lower speed\n",
                c.points.len()
            );
        }
        for j in &c.jumps {
            g += &format!(
                "- **jump** {} (more than {JUMP_RATIO}×): the branch followed ceases to exist and the response falls to the other one\n",
                j.words()
            );
        }
        if !c.hysteresis_rpm.is_empty() {
            g += &format!(
                "- **hysteresis** at {} rpm: up and down differ by more than {:.0} %: two stable responses coexist there, and which one the gears run on depends on where the speed came from\n",
                c.hysteresis_words(),
                HYSTERESIS_SHARE * 100.0
            );
        }
    }
    g
}

/// Write the recording of `curves` (pinion teeth `z1`) to `sink`.
pub fn record_response(curves: &[Curve], z1: u32, sink: &Sink) -> Result<()> {
    let z1 = f64::from(z1);
    let mut b = Board::new();
    let rows = curves.len().max(1);
    let mut plots = Vec::new();
    for (ci, c) in curves.iter().enumerate() {
        for f in &FIGURES {
            let ax = axes_of(c, f, rows, z1);
            let name = format!("{} against f_m, {} N·m", f.name, c.torque_nm);
            plots.push(b.view(
                &name,
                Spatial2DView::new(name.clone()).with_origin(format!("/{ROOT}/{ci}/{}", f.id)),
                vec![prop(&ax.bounds())],
            ));
        }
    }
    let guide_name = "What the response shows";
    let text = b.view(
        guide_name,
        TextDocumentView::new(guide_name).with_origin(format!("/{ROOT}/guide")),
        Vec::new(),
    );
    let root = Horizontal::new([Grid::new(plots).with_grid_columns(2).into(), text])
        .with_column_shares([0.7, 0.3]);
    let bp = board::dashboard(root, TimePanel::new().with_state(PanelState::Collapsed));
    board::send(bp, &b, sink, |rec| {
        rec.log_static(
            format!("{ROOT}/guide"),
            &rerun::TextDocument::from_markdown(guide(curves)),
        )?;
        for (ci, c) in curves.iter().enumerate() {
            for f in &FIGURES {
                let ax = axes_of(c, f, rows, z1);
                let base = format!("{ROOT}/{ci}/{}", f.id);
                ax.log(rec, &format!("{base}/axes"))?;
                for (branch, colour) in [(Branch::Up, UP), (Branch::Down, DOWN)] {
                    let pts: Vec<&crate::response::Point> =
                        c.points.iter().filter(|p| p.branch == branch).collect();
                    if pts.is_empty() {
                        continue;
                    }
                    let xs: Vec<f64> = pts.iter().map(|p| p.mesh_frequency_hz).collect();
                    let ys: Vec<f64> = pts.iter().map(|p| (f.value)(p)).collect();
                    let line = ax.line(&xs, &ys);
                    rec.log_static(
                        format!("{base}/{}", branch.name()),
                        &rerun::LineStrips2D::new([line.clone()])
                            .with_colors([rgb(colour)])
                            .with_radii([rerun::Radius::new_ui_points(1.2)])
                            .with_draw_order(3.0),
                    )?;
                    rec.log_static(
                        format!("{base}/{}/points", branch.name()),
                        &rerun::Points2D::new(line)
                            .with_colors([rgb(colour)])
                            .with_radii([rerun::Radius::new_ui_points(2.5)])
                            .with_draw_order(4.0),
                    )?;
                    let lost: Vec<[f32; 2]> = pts
                        .iter()
                        .filter(|p| p.contact_loss_fraction > 0.0)
                        .map(|p| ax.map(p.mesh_frequency_hz, (f.value)(p)))
                        .collect();
                    rec.log_static(
                        format!("{base}/{}/contact_loss", branch.name()),
                        &rerun::Points2D::new(lost)
                            .with_colors([rgb(LOSS)])
                            .with_radii([rerun::Radius::new_ui_points(5.0)])
                            .with_draw_order(2.0),
                    )?;
                }
                // The linear resonances, where they fall inside the plot, labelled
                // near the bottom (the legend holds the top right corner).
                let l = &c.linear;
                let marks: Vec<(f64, String)> = [
                    (l.natural_frequency_hz, "f_n", l.primary_resonance_rpm),
                    (0.5 * l.natural_frequency_hz, "f_n / 2", l.superharmonic_rpm),
                ]
                .into_iter()
                .filter(|(x, _, _)| *x >= ax.x.0 && *x <= ax.x.1)
                .map(|(x, n, rpm)| (x, format!("{n} = {x:.0} Hz ({rpm:.0} rpm)")))
                .collect();
                rec.log_static(
                    format!("{base}/linear"),
                    &rerun::LineStrips2D::new(
                        marks
                            .iter()
                            .map(|(x, _)| vec![ax.map(*x, ax.y.0), ax.map(*x, ax.y.1)]),
                    )
                    .with_colors([rgb(MARK)])
                    .with_radii([rerun::Radius::new_ui_points(0.8)])
                    .with_draw_order(1.5),
                )?;
                rec.log_static(
                    format!("{base}/linear/labels"),
                    &rerun::Points2D::new(
                        marks
                            .iter()
                            .map(|(x, _)| ax.map(*x, ax.y.0 + 0.06 * (ax.y.1 - ax.y.0))),
                    )
                    .with_labels(marks.iter().map(|(_, t)| t.clone()))
                    .with_show_labels(true)
                    .with_colors([rgb(MARK)])
                    .with_radii([rerun::Radius::new_ui_points(0.0)]),
                )?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guide_names_the_jump_and_the_hysteresis_where_they_occur() {
        let point = |rpm: f64, branch: Branch, rms: f64, loss: f64| crate::response::Point {
            rpm,
            mesh_frequency_hz: rpm * 19.0 / 60.0,
            branch,
            dte_mean_m: 5e-6,
            dte_rms_m: rms,
            dte_peak_m: 5e-6 + 2.0 * rms,
            dte_min_m: 0.0,
            dynamic_factor: 1.5,
            contact_loss_fraction: loss,
            settled: true,
            settle_revolutions: 3.0,
            continued: true,
            steps_per_mesh: 64,
            seconds: 0.1,
        };
        let linear = crate::analysis::Linear {
            natural_frequency_hz: 6400.0,
            natural_frequency_range_hz: [5400.0, 7000.0],
            natural_frequency_nominal_mean_hz: 6289.0,
            primary_resonance_rpm: 20210.0,
            superharmonic_rpm: 10105.0,
            static_deflection_m: 5e-6,
        };
        let mut c = Curve {
            torque_nm: 20.0,
            condition: "healthy",
            linear,
            points: vec![
                point(18000.0, Branch::Up, 1e-6, 0.0),
                point(18500.0, Branch::Down, 2.4e-6, 0.25),
            ],
            jumps: vec![],
            hysteresis_rpm: vec![],
        };
        let calm = guide(std::slice::from_ref(&c));
        assert!(calm.contains("never part") || calm.contains("part at 1 of 2"));
        assert!(!calm.contains("hysteresis**") && !calm.contains("**jump**"));
        c.hysteresis_rpm = vec![18500.0];
        c.jumps = vec![crate::response::Jump {
            branch: Branch::Down,
            between_rpm: [18500.0, 18000.0],
            dte_peak_m: [9.8e-6, 7.0e-6],
        }];
        let g = guide(&[c]);
        assert!(g.contains("**hysteresis** at 18500 rpm"), "{g}");
        assert!(g.contains("between 18500 and 18000 rpm"), "{g}");
        assert!(
            g.contains("**6400 Hz**") && g.contains("**20210 rpm**"),
            "{g}"
        );
    }
}
