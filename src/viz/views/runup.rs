//! A run-up recording (`gearscope runup --out F.rrd`): the Campbell diagram
//! of the acceleration (frequency against pinion speed, the mesh orders as
//! lines through the origin, the linear natural frequency as a horizontal
//! line with the speeds where each order crosses it), the order-tracked
//! spectrum (sharp lines at the mesh orders however the speed changed), and
//! the guide in words.

use anyhow::Result;
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{Horizontal, Spatial2DView, TextDocumentView, TimePanel, Vertical};

use super::spectrogram::{COLOUR_SCALE_PX, log_colour_scale, log_levels};
use crate::runup::RunUp;
use crate::viz::board::{self, Board, Sink, prop};
use crate::viz::plot::{Axes, CATEGORICAL, rgb};

const ROOT: &str = "runup";
/// Dynamic range of the Campbell diagram's colours, dB.
const RANGE_DB: f32 = 60.0;
/// Mesh harmonics drawn as order lines.
const HARMONICS: u32 = 3;
const ORDER_LINE: [u8; 3] = [235, 235, 235];
const RESONANCE: [u8; 3] = [240, 90, 80];

/// Share of the window's height the Campbell diagram takes (the order
/// spectrum the rest), and of its width the plots take (the guide the rest).
const CAMPBELL_ROW: f64 = 0.62;
const PLOTS_COLUMN: f64 = 0.7;

fn campbell_axes(r: &RunUp) -> Option<Axes> {
    let c = &r.campbell;
    let (&lo, &hi) = (c.rpm.first()?, c.rpm.last()?);
    let dr = if c.rpm.len() > 1 {
        (hi - lo) / (c.rpm.len() - 1) as f64
    } else {
        1.0
    };
    let df = match c.freq_hz.as_slice() {
        [a, b, ..] => b - a,
        _ => return None,
    };
    let top = c.freq_hz.last()? + 0.5 * df;
    let (w, h) = super::area_px(PLOTS_COLUMN, CAMPBELL_ROW);
    Some(
        Axes::new(
            (lo - 0.5 * dr, hi + 0.5 * dr),
            (-0.5 * df, top),
            "pinion speed [rpm]",
            "frequency [Hz]",
        )
        .in_panel(w - COLOUR_SCALE_PX, h),
    )
}

fn order_axes(r: &RunUp, z1: f64) -> Axes {
    let (xs, ys) = &r.order_spectrum;
    let top = ys.iter().copied().fold(0.0, f64::max).max(1e-30);
    let right = xs.last().copied().unwrap_or(3.5 * z1);
    let (w, h) = super::area_px(PLOTS_COLUMN, 1.0 - CAMPBELL_ROW);
    Axes::new(
        (0.0, right),
        (0.0, 1.08 * top),
        "order of the pinion [–] (order-tracked with the tachometer)",
        "amplitude [m/s²]",
    )
    .in_panel(w, h)
}

/// The guide: what the diagram shows and the run-up's figures.
fn guide(r: &RunUp, z1: f64) -> String {
    let first = r.profile_rpm.first().map_or(0.0, |p| p.1);
    let last = r.profile_rpm.last().map_or(0.0, |p| p.1);
    let fnat = r.natural_frequency_hz;
    let crossings: Vec<String> = (1..=HARMONICS)
        .map(|k| (k, 60.0 * fnat / (f64::from(k) * z1)))
        .map(|(k, rpm)| format!("order {} at {rpm:.0} rpm", f64::from(k) * z1))
        .collect();
    format!(
        "# Run-up\n\nThe {} pair from **{first:.0} to {last:.0} rpm** in {:.3} s, simulated from the static state at the first speed with the speed prescribed (the drive supplies the train's inertia torque), and a tachometer of {} pulse(s) per pinion revolution.\n\n\
         ## Campbell diagram (top)\n\nEach column is the spectrum of the acceleration at one speed ({RANGE_DB:.0} dB of colour). The white lines are the mesh orders {z1:.0}×, {:.0}×, {:.0}× the pinion's rotation: lines through the origin, which the mesh lines follow as the speed rises. The red line is the drivetrain's natural frequency linearised at the loaded mean mesh stiffness, **{fnat:.0} Hz**, the thin red lines its range over the mesh cycle ({:.0}–{:.0} Hz, the resonance band): where an order line crosses it the response grows; the mesh orders cross it at {}.\n\n\
         ## Order-tracked spectrum (bottom)\n\nResampled at constant pinion angle between the tachometer's pulses, the mesh stays at its order while the speed changes: the lines stay sharp. The share of the averaged signal's energy at the mesh orders is **{:.4}** tracked and **{:.4}** resampled at the mean speed without the tachometer (smeared).\n\n\
         ## Figures\n\n- max DTE {:.2} µm, max acceleration {:.0} m/s²\n- mean speed from the tachometer {:.1} rpm\n",
        r.condition,
        r.profile_rpm.last().map_or(0.0, |p| p.0),
        r.tach_pulses_per_rev,
        2.0 * z1,
        3.0 * z1,
        r.natural_frequency_range_hz[0],
        r.natural_frequency_range_hz[1],
        crossings.join(", "),
        r.mesh_order_share_tracked,
        r.mesh_order_share_untracked,
        r.max_dte_m * 1e6,
        r.max_acceleration_m_s2,
        r.tracked_mean_rpm
    )
}

/// Write the recording of run-up `r` (pinion teeth `z1`) to `sink`.
pub fn record_runup(r: &RunUp, z1: u32, sink: &Sink) -> Result<()> {
    let z1 = f64::from(z1);
    let mut b = Board::new();
    let ca = campbell_axes(r);
    let oa = order_axes(r, z1);
    let campbell_name = "Campbell diagram: acceleration [dB re 1 µm/s²] against speed";
    let campbell = b.view(
        campbell_name,
        Spatial2DView::new(campbell_name).with_origin(format!("/{ROOT}/campbell")),
        ca.as_ref()
            .map(|a| vec![prop(&a.bounds_widened(COLOUR_SCALE_PX))])
            .unwrap_or_default(),
    );
    let order_name = "Order-tracked spectrum of the acceleration";
    let orders = b.view(
        order_name,
        Spatial2DView::new(order_name).with_origin(format!("/{ROOT}/orders")),
        vec![prop(&oa.bounds())],
    );
    let guide_name = "What the run-up shows";
    let text = b.view(
        guide_name,
        TextDocumentView::new(guide_name).with_origin(format!("/{ROOT}/guide")),
        Vec::new(),
    );
    let plots = Vertical::new([campbell, orders])
        .with_row_shares([CAMPBELL_ROW as f32, (1.0 - CAMPBELL_ROW) as f32]);
    let root = Horizontal::new([plots.into(), text])
        .with_column_shares([PLOTS_COLUMN as f32, (1.0 - PLOTS_COLUMN) as f32]);
    let bp = board::dashboard(root, TimePanel::new().with_state(PanelState::Collapsed));
    board::send(bp, &b, sink, |rec| {
        rec.log_static(
            format!("{ROOT}/guide"),
            &rerun::TextDocument::from_markdown(guide(r, z1)),
        )?;
        if let Some(ax) = &ca {
            log_campbell(rec, r, ax, z1)?;
        }
        let base = format!("{ROOT}/orders");
        oa.log(rec, &format!("{base}/axes"))?;
        let (xs, ys) = &r.order_spectrum;
        rec.log_static(
            format!("{base}/line"),
            &rerun::LineStrips2D::new([oa.line(xs, ys)])
                .with_colors([rgb(CATEGORICAL[0])])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                .with_draw_order(3.0),
        )?;
        Ok(())
    })
}

/// The diagram's image, colour scale, order lines and resonance line.
fn log_campbell(rec: &rerun::RecordingStream, r: &RunUp, ax: &Axes, z1: f64) -> Result<()> {
    let c = &r.campbell;
    let base = format!("{ROOT}/campbell");
    ax.log(rec, &format!("{base}/axes"))?;
    let (width, height) = ax.size();
    let level = |a: &f64| (20.0 * (a / 1e-6).max(1e-12).log10()) as f32;
    let levels: Vec<Vec<f32>> = c
        .amplitude
        .iter()
        .map(|col| col.iter().map(level).collect())
        .collect();
    let rows = c.freq_hz.len().max(1);
    let cell = [
        (width / c.rpm.len().max(1) as f64) as f32,
        (height / rows as f64) as f32,
    ];
    let top = log_levels(rec, &format!("{base}/image"), &levels, RANGE_DB, cell)?;
    log_colour_scale(
        rec,
        &format!("{base}/colour_scale"),
        (f64::from(top - RANGE_DB), f64::from(top)),
        width,
        height,
    )?;
    // Order lines f = k z1 n / 60, clipped at the top of the diagram.
    let (lo, hi) = ax.x;
    let f_top = ax.y.1;
    let mut lines = Vec::new();
    let mut labels = Vec::new();
    let mut at = Vec::new();
    for k in 1..=HARMONICS {
        let order = f64::from(k) * z1;
        let f = |rpm: f64| order * rpm / 60.0;
        if f(lo) >= f_top {
            continue;
        }
        let end = hi.min(60.0 * f_top / order);
        lines.push(vec![ax.map(lo, f(lo)), ax.map(end, f(end))]);
        labels.push(format!("{order:.0}×"));
        at.push(ax.map(end, f(end)));
    }
    rec.log_static(
        format!("{base}/orders"),
        &rerun::LineStrips2D::new(lines)
            .with_colors([rgb(ORDER_LINE)])
            .with_radii([rerun::Radius::new_ui_points(0.8)])
            .with_draw_order(3.0),
    )?;
    rec.log_static(
        format!("{base}/orders/labels"),
        &rerun::Points2D::new(at)
            .with_labels(labels)
            .with_show_labels(true)
            .with_colors([rgb(ORDER_LINE)])
            .with_radii([rerun::Radius::new_ui_points(0.0)]),
    )?;
    let fnat = r.natural_frequency_hz;
    // The band the natural frequency sweeps over the mesh cycle (the tangent
    // stiffness's least and largest): thin lines either side.
    let band: Vec<Vec<[f32; 2]>> = r
        .natural_frequency_range_hz
        .iter()
        .filter(|f| **f > ax.y.0 && **f < f_top)
        .map(|&f| vec![ax.map(lo, f), ax.map(hi, f)])
        .collect();
    rec.log_static(
        format!("{base}/resonance_band"),
        &rerun::LineStrips2D::new(band)
            .with_colors([rgb(RESONANCE)])
            .with_radii([rerun::Radius::new_ui_points(0.4)])
            .with_draw_order(2.5),
    )?;
    if fnat > ax.y.0 && fnat < f_top {
        rec.log_static(
            format!("{base}/resonance"),
            &rerun::LineStrips2D::new([vec![ax.map(lo, fnat), ax.map(hi, fnat)]])
                .with_colors([rgb(RESONANCE)])
                .with_radii([rerun::Radius::new_ui_points(1.0)])
                .with_draw_order(3.0),
        )?;
        rec.log_static(
            format!("{base}/resonance/label"),
            // Centred on its point: a quarter in, just above the line, clear of the y axis.
            &rerun::Points2D::new([ax.map(lo + 0.25 * (hi - lo), fnat + 0.035 * (f_top - ax.y.0))])
                .with_labels([format!(
                    "f_n = {fnat:.0} Hz (linear, loaded mean stiffness)"
                )])
                .with_show_labels(true)
                .with_colors([rgb(RESONANCE)])
                .with_radii([rerun::Radius::new_ui_points(0.0)]),
        )?;
    }
    Ok(())
}
