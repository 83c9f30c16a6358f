//! Line plots against a non-time abscissa (spectra, sweep curves), drawn in a
//! 2D view with axes we draw ourselves: Rerun 0.36 has no x–y plot view
//! (rerun-notes §3; open requests #7346, #8286), and a time-series view on a
//! "frequency" timeline would take the time cursor from every other view.
//!
//! A plot is laid out for the panel it is shown in, in pixels: one scene
//! unit is one pixel of that panel at [`DESIGN_WINDOW`] (1440 × 900, between
//! the two sizes a layout must read at, 1280 × 800 and 1600 × 1000, where a
//! panel is 0.89 and 1.11 times as large: a label, whose size is fixed in
//! pixels, then sits within 1.5 px of where it was placed). The viewer draws
//! a point's label with the top centre of its text 5 px below the point, on
//! a box 6 px wider and 4 px taller on each side than the text
//! (`re_view_spatial` 0.36, `ui.rs`, `create_labels`; measured in a render:
//! 23 px tall): so each label's box is known in scene units, the tick labels
//! sit centred on their grid lines, the titles inside the stored bounds, and
//! a test can check that no label leaves the view or covers another
//! ([`Axes::label_boxes`]).
//! The data `(x, y)` maps into the frame (y pointing down in a 2D view, so
//! the data's y is flipped); the stored `VisualBounds2D` is the panel.

use anyhow::Result;
use rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D;

/// The window size the plots are laid out for, px.
pub const DESIGN_WINDOW: (f64, f64) = (1440.0, 900.0);

/// Width of one character of a label (the viewer's 12 px proportional
/// font, digits and lower case; an upper estimate), px.
pub const CHAR_PX: f64 = 7.0;
/// Height of a label's box (text and 4 px padding above and below; 23 px
/// measured, one more for the window sizes around the design size), px.
pub const LABEL_H: f64 = 24.0;
/// From a label's anchor point to the top of its box (5 px offset less the
/// 4 px padding), px.
const LABEL_TOP: f64 = 1.0;
/// Least distance between the centres of two value-axis tick labels, px.
pub const Y_TICK_GAP: f64 = LABEL_H + 6.0;
/// From the frame's bottom to the anchor of the abscissa's tick labels, px:
/// their boxes start below the half box of a value tick at the bottom edge.
pub const X_TICK_DROP: f64 = 0.5 * LABEL_H;
/// Room above the frame (the value axis' title), below it (tick labels and
/// the abscissa's title), px.
pub const TOP: f64 = LABEL_H + 3.0;
pub const BOTTOM: f64 = X_TICK_DROP + 2.0 * LABEL_H + 12.0;

/// Distinct colours for up to eight curves (the sweep's lines, the load share's tooth pairs) (Okabe & Ito 2008, colour-blind safe).
pub const CATEGORICAL: [[u8; 3]; 8] = [
    [86, 180, 233],
    [230, 159, 0],
    [0, 158, 115],
    [240, 228, 66],
    [204, 121, 167],
    [213, 94, 0],
    [0, 114, 178],
    [200, 200, 200],
];

const FRAME: [u8; 3] = [170, 170, 170];
const GRID: [u8; 3] = [70, 70, 70];

/// The box a label of `text` anchored at `at` covers: `[x0, y0, x1, y1]`.
pub fn label_box(at: [f32; 2], text: &str) -> [f64; 4] {
    let w = label_width(text);
    let (x, y) = (f64::from(at[0]), f64::from(at[1]));
    [
        x - 0.5 * w,
        y + LABEL_TOP,
        x + 0.5 * w,
        y + LABEL_TOP + LABEL_H,
    ]
}

/// Width of the box of a one-line label, px.
pub fn label_width(text: &str) -> f64 {
    text.chars().count() as f64 * CHAR_PX + 12.0
}

/// Whether two boxes `[x0, y0, x1, y1]` overlap.
pub fn overlap(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// The anchor that centres a label's box vertically on `y`.
pub fn centred_on(x: f64, y: f64) -> [f32; 2] {
    [x as f32, (y - LABEL_TOP - 0.5 * LABEL_H) as f32]
}

/// The axes of one plot, laid out for a panel.
#[derive(Debug, Clone)]
pub struct Axes {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub x_title: String,
    pub y_title: String,
    /// Frame size (scene units = px) and the margins left, right.
    w: f64,
    h: f64,
    left: f64,
    right: f64,
    xt: Vec<f64>,
    yt: Vec<f64>,
    /// A legend: each name in its colour ([`legend_anchors`] places it).
    legend: Vec<(String, [u8; 3])>,
}

impl Axes {
    /// Axes for a panel of the default size (a spectrum's panel of the teach layout).
    pub fn new(x: (f64, f64), y: (f64, f64), x_title: &str, y_title: &str) -> Self {
        let widen = |(a, b): (f64, f64)| {
            if (b - a).abs() > 1e-300 && a.is_finite() && b.is_finite() {
                (a.min(b), a.max(b))
            } else if a.is_finite() {
                (a - 1.0, a + 1.0)
            } else {
                (0.0, 1.0)
            }
        };
        let mut a = Self {
            x: widen(x),
            y: widen(y),
            x_title: x_title.into(),
            y_title: y_title.into(),
            w: 0.0,
            h: 0.0,
            left: 0.0,
            right: 0.0,
            xt: Vec::new(),
            yt: Vec::new(),
            legend: Vec::new(),
        };
        a.lay_out(DEFAULT_PANEL);
        a
    }

    /// The same axes with a legend of `entries` (name, colour).
    pub fn with_legend(mut self, entries: Vec<(String, [u8; 3])>) -> Self {
        self.legend = entries;
        self
    }

    /// The legend's labels: (anchor, text, colour).
    pub fn legend_labels(&self) -> Vec<([f32; 2], String, [u8; 3])> {
        let names: Vec<String> = self.legend.iter().map(|e| e.0.clone()).collect();
        legend_anchors(self, &names)
            .into_iter()
            .zip(&self.legend)
            .map(|(at, (n, c))| (at, n.clone(), *c))
            .collect()
    }

    /// The same axes laid out for a drawing area `width` × `height` px at
    /// [`DESIGN_WINDOW`] (at least 160 × 110).
    pub fn in_panel(mut self, width: f64, height: f64) -> Self {
        self.lay_out((width.max(160.0), height.max(110.0)));
        self
    }

    /// Ticks that fit the frame, then the margins their labels need.
    fn lay_out(&mut self, panel: (f64, f64)) {
        self.h = panel.1 - TOP - BOTTOM;
        self.y = widened_for_ticks(self.y, self.h, Y_TICK_GAP);
        self.yt = fitting_ticks(self.y.0, self.y.1, self.h, |_| Y_TICK_GAP);
        let widest = self
            .yt
            .iter()
            .map(|t| label_width(&tick_label(*t, &self.yt)))
            .fold(0.0, f64::max);
        self.left = widest + 6.0;
        // The right margin holds half the last tick label: start from a
        // guess, widen once if the last label is wider.
        self.right = 0.5 * label_width("00000") + 2.0;
        for _ in 0..2 {
            self.w = panel.0 - self.left - self.right;
            let (x, w) = (self.x, self.w);
            self.xt = fitting_ticks(x.0, x.1, w, |s| {
                label_width(&tick_label(x.1, &[0.0, s])) + 10.0
            });
            let last = self
                .xt
                .last()
                .map(|t| {
                    let frac = (t - x.0) / (x.1 - x.0);
                    0.5 * label_width(&tick_label(*t, &self.xt)) - (1.0 - frac) * w + 2.0
                })
                .unwrap_or(0.0);
            if last <= self.right {
                break;
            }
            self.right = last;
        }
    }

    /// The frame's size in scene units.
    pub fn size(&self) -> (f64, f64) {
        (self.w, self.h)
    }

    /// Scene position of the data point `(x, y)` (clamped into the frame).
    pub fn map(&self, x: f64, y: f64) -> [f32; 2] {
        let u = ((x - self.x.0) / (self.x.1 - self.x.0)).clamp(-0.02, 1.02);
        let v = ((y - self.y.0) / (self.y.1 - self.y.0)).clamp(-0.02, 1.02);
        [(u * self.w) as f32, ((1.0 - v) * self.h) as f32]
    }

    /// A polyline through the points.
    pub fn line(&self, x: &[f64], y: &[f64]) -> Vec<[f32; 2]> {
        x.iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| self.map(*a, *b))
            .collect()
    }

    /// The stored visual bounds `[x0, y0, x1, y1]`: the whole panel.
    pub fn bounds_rect(&self) -> [f64; 4] {
        [-self.left, -TOP, self.w + self.right, self.h + BOTTOM]
    }

    /// The stored visual bounds.
    pub fn bounds(&self) -> VisualBounds2D {
        self.bounds_widened(0.0)
    }

    /// The stored visual bounds with `px` more on the right (a colour scale).
    pub fn bounds_widened(&self, px: f64) -> VisualBounds2D {
        let [x0, y0, x1, y1] = self.bounds_rect();
        let x1 = x1 + px;
        VisualBounds2D::new(rerun::datatypes::Range2D {
            x_range: rerun::datatypes::Range1D([x0, x1]),
            y_range: rerun::datatypes::Range1D([y0, y1]),
        })
    }

    /// The tick values of the abscissa and of the value axis.
    pub fn ticks(&self) -> (&[f64], &[f64]) {
        (&self.xt, &self.yt)
    }

    /// Every label of the axes: (anchor, text), the abscissa's ticks, the
    /// value axis' ticks, then the two titles.
    pub fn labels(&self) -> Vec<([f32; 2], String)> {
        let (w, h) = (self.w, self.h);
        let mut v = Vec::new();
        for &t in &self.xt {
            let [x, _] = self.map(t, self.y.0);
            v.push(([x, (h + X_TICK_DROP) as f32], tick_label(t, &self.xt)));
        }
        for &t in &self.yt {
            let [_, y] = self.map(self.x.0, t);
            let text = tick_label(t, &self.yt);
            // Right-aligned 4 px left of the frame, centred on its grid line.
            let x = -4.0 - 0.5 * label_width(&text);
            v.push((centred_on(x, f64::from(y)), text));
        }
        v.push((
            [(0.5 * w) as f32, (h + X_TICK_DROP + LABEL_H + 3.0) as f32],
            self.x_title.clone(),
        ));
        // The value axis' title above the frame, left-aligned at its edge
        // (clear of the tick labels, which end left of it), its centre 13 %
        // further right: at 1280 × 800 a label is 1.13 times as wide in scene
        // units as at the design window, and still starts right of the edge.
        let yw = label_width(&self.y_title);
        v.push((
            [(0.565 * yw + 2.0) as f32, -(TOP as f32)],
            self.y_title.clone(),
        ));
        v
    }

    /// The boxes of [`Axes::labels`] and of the legend (for checks: inside
    /// the bounds, none over another; and for placing labels clear of them).
    pub fn label_boxes(&self) -> Vec<[f64; 4]> {
        self.labels()
            .iter()
            .map(|(at, t)| label_box(*at, t))
            .chain(
                self.legend_labels()
                    .iter()
                    .map(|(at, t, _)| label_box(*at, t)),
            )
            .collect()
    }

    /// Log the frame, grid, tick labels and titles under `path`.
    pub fn log(&self, rec: &rerun::RecordingStream, path: &str) -> Result<()> {
        let (w, h) = (self.w as f32, self.h as f32);
        rec.log_static(
            format!("{path}/frame"),
            &rerun::LineStrips2D::new([[[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]])
                .with_colors([rgb(FRAME)])
                .with_radii([rerun::Radius::new_ui_points(0.7)])
                .with_draw_order(1.0),
        )?;
        let mut grid: Vec<Vec<[f32; 2]>> = Vec::new();
        for &t in &self.xt {
            let [x, _] = self.map(t, self.y.0);
            grid.push(vec![[x, 0.0], [x, h]]);
        }
        for &t in &self.yt {
            let [_, y] = self.map(self.x.0, t);
            grid.push(vec![[0.0, y], [w, y]]);
        }
        rec.log_static(
            format!("{path}/grid"),
            &rerun::LineStrips2D::new(grid)
                .with_colors([rgb(GRID)])
                .with_radii([rerun::Radius::new_ui_points(0.5)])
                .with_draw_order(0.5),
        )?;
        let mut all = self.labels();
        let titles = all.split_off(all.len() - 2);
        let (pos, text): (Vec<_>, Vec<_>) = all.into_iter().unzip();
        labels(rec, format!("{path}/ticks"), pos, text, FRAME)?;
        let (pos, text): (Vec<_>, Vec<_>) = titles.into_iter().unzip();
        labels(rec, format!("{path}/titles"), pos, text, FRAME)?;
        let legend = self.legend_labels();
        if !legend.is_empty() {
            rec.log_static(
                format!("{path}/legend"),
                &rerun::Points2D::new(legend.iter().map(|l| l.0))
                    .with_labels(legend.iter().map(|l| l.1.clone()))
                    .with_show_labels(true)
                    .with_radii([rerun::Radius::new_ui_points(0.0)])
                    .with_colors(legend.iter().map(|l| rgb(l.2))),
            )?;
        }
        Ok(())
    }
}

/// Labels over points, placed without covering one another, the axes'
/// labels or the boxes `dots` (the marked points, labelled or not): each (in
/// the order given, so the first are the most important) at the lowest of a
/// few heights above its point where its box lies clear and inside the
/// bounds; one with no room is left out (its point keeps its hover text).
/// Returns the index and anchor of each label placed, and whether it was
/// lifted off its point (it then wants a leader line).
pub fn place_labels(
    ax: &Axes,
    items: &[([f32; 2], String)],
    dots: Vec<[f64; 4]>,
) -> Vec<(usize, [f32; 2], bool)> {
    let b = ax.bounds_rect();
    let mut taken = ax.label_boxes();
    taken.extend(dots);
    let mut out = Vec::new();
    for (i, (p, text)) in items.iter().enumerate() {
        for lift in 0..6 {
            let y = f64::from(p[1]) - 4.0 - LABEL_TOP - LABEL_H - f64::from(lift) * (LABEL_H + 2.0);
            let at = [p[0], y as f32];
            let bx = label_box(at, text);
            let inside = bx[0] >= b[0] && bx[2] <= b[2] && bx[1] >= b[1] && bx[3] <= b[3];
            if inside && !taken.iter().any(|t| overlap(t, &bx)) {
                taken.push(bx);
                out.push((i, at, lift > 0));
                break;
            }
        }
    }
    out
}

/// The box a marked point's dot covers.
pub fn dot_box(p: [f32; 2]) -> [f64; 4] {
    let (x, y) = (f64::from(p[0]), f64::from(p[1]));
    [x - DOT_PX, y - DOT_PX, x + DOT_PX, y + DOT_PX]
}

/// Half the size of a marked point's dot, px.
const DOT_PX: f64 = 4.0;

/// Anchors of a legend, one label per name: in the top margin right of the
/// value axis' title, right-aligned at the frame's right edge; when the row
/// has no room for them, a column inside the frame's top-right corner (as
/// the viewer's own legends sit).
pub fn legend_anchors(ax: &Axes, names: &[String]) -> Vec<[f32; 2]> {
    let widths: Vec<f64> = names.iter().map(|n| label_width(n)).collect();
    let row: f64 = widths.iter().sum::<f64>() + 6.0 * names.len() as f64;
    let title_end = 1.13 * label_width(&ax.y_title) + 8.0;
    if ax.w - row >= title_end {
        let mut right = ax.w;
        return widths
            .iter()
            .map(|w| {
                let at = [(right - 0.5 * w) as f32, -(TOP as f32)];
                right -= w + 6.0;
                at
            })
            .collect();
    }
    widths
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let y = 2.0 + i as f64 * (LABEL_H + 2.0);
            [(ax.w - 4.0 - 0.5 * w) as f32, y as f32]
        })
        .collect()
}

/// A spectrum's drawing area in the teach layout at [`DESIGN_WINDOW`], px.
pub const DEFAULT_PANEL: (f64, f64) = (640.0, 210.0);

/// Ticks of `[lo, hi]` drawn over `len_px`: the finest nice step whose ticks
/// lie at least `gap(step)` px apart, and at least three ticks whatever the
/// gap (a value axis a reader cannot read off two ticks).
pub fn fitting_ticks(lo: f64, hi: f64, len_px: f64, gap: impl Fn(f64) -> f64) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    let span = hi - lo;
    let mut step = nice_step(span / 200.0);
    let mut best: Option<Vec<f64>> = None;
    for _ in 0..40 {
        let t = ticks_at(lo, hi, step);
        if t.len() >= 3 {
            best = Some(t.clone());
        }
        if len_px * step / span >= gap(step) {
            return if t.len() >= 3 { t } else { best.unwrap_or(t) };
        }
        step = nice_step(step * 1.0001);
    }
    best.unwrap_or_default()
}

/// `(lo, hi)` extended until it holds three ticks of a nice step at least
/// `gap` px apart over `len_px` (a short value axis whose fitting step
/// leaves two ticks: 100–185 dB over 82 px becomes 100–200 dB, ticked every
/// 50 dB, rather than crowded at 20 dB).
pub fn widened_for_ticks((mut lo, mut hi): (f64, f64), len_px: f64, gap: f64) -> (f64, f64) {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() || len_px <= 2.0 * gap {
        return (lo, hi);
    }
    for _ in 0..10 {
        let mut step = nice_step((hi - lo) / 200.0);
        while len_px * step / (hi - lo) < gap {
            step = nice_step(step * 1.0001);
        }
        let t = ticks_at(lo, hi, step);
        if t.len() >= 3 {
            break;
        }
        // The tick just outside each end; extend to the nearer.
        let below = t.first().map_or((lo / step).floor() * step, |f| f - step);
        let above = t.last().map_or((hi / step).ceil() * step, |l| l + step);
        if lo - below <= above - hi {
            lo = below;
        } else {
            hi = above;
        }
    }
    (lo, hi)
}

/// The smallest 1, 2 or 5 × 10^k at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * mag)
}

fn ticks_at(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}
/// Text `text` at the points `at` (no dot: the label alone), in `color`.
pub fn labels(
    rec: &rerun::RecordingStream,
    path: String,
    at: Vec<[f32; 2]>,
    text: Vec<String>,
    color: [u8; 3],
) -> Result<()> {
    rec.log_static(
        path,
        &rerun::Points2D::new(at)
            .with_labels(text)
            .with_show_labels(true)
            .with_radii([rerun::Radius::new_ui_points(0.0)])
            .with_colors([rgb(color)]),
    )?;
    Ok(())
}

/// A Rerun colour from RGB bytes.
pub fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

/// A tick's text with as many decimals as the tick spacing needs.
fn tick_label(t: f64, ticks: &[f64]) -> String {
    let step = match ticks {
        [a, b, ..] => (b - a).abs(),
        _ => t.abs().max(1.0),
    };
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    if t.abs() >= 1e5 || (t != 0.0 && t.abs() < 1e-3) {
        // As many mantissa digits as tell neighbouring ticks apart.
        let digits = (t.abs().log10().floor() - step.log10().floor()).max(1.0) as usize;
        format!("{t:.digits$e}")
    } else {
        format!("{t:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_tell_neighbours_apart() {
        let t = [2.70e8, 2.75e8, 2.80e8];
        let l: Vec<String> = t.iter().map(|v| tick_label(*v, &t)).collect();
        assert_eq!(l, ["2.70e8", "2.75e8", "2.80e8"]);
        assert_eq!(tick_label(2.5, &[2.0, 2.5, 3.0]), "2.5");
    }

    #[test]
    fn the_frame_maps_corners_and_flips_y() {
        let a = Axes::new((0.0, 10.0), (-1.0, 1.0), "x", "y");
        let (w, h) = a.size();
        assert_eq!(a.map(0.0, -1.0), [0.0, h as f32]);
        assert_eq!(a.map(10.0, 1.0), [w as f32, 0.0]);
        assert_eq!(a.map(5.0, 0.0), [(w / 2.0) as f32, (h / 2.0) as f32]);
    }

    #[test]
    fn fitting_ticks_give_three_or_more_labelled_ticks_a_label_apart() {
        // 85 dB over 100 px: 20 dB steps are 23.5 px apart (under the gap),
        // so 50 dB steps (59 px) would leave two ticks: three at 20 dB instead.
        let t = fitting_ticks(100.0, 185.0, 100.0, |_| Y_TICK_GAP);
        assert_eq!(t, vec![100.0, 120.0, 140.0, 160.0, 180.0]);
        // Room enough: the finest step whose ticks are a label apart.
        let t = fitting_ticks(0.0, 175.0, 300.0, |_| Y_TICK_GAP);
        assert_eq!(
            t,
            vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0, 160.0]
        );
        assert!(fitting_ticks(1.0, 1.0, 100.0, |_| 10.0).is_empty());
    }

    /// Every plot shape the recordings use, at the layout's panel sizes:
    /// three or more ticks on each axis, every label inside the stored
    /// bounds and none over another.
    #[test]
    fn labels_stay_inside_the_bounds_and_apart() {
        let ranges = [
            (
                (0.0, 4200.0),
                (100.0, 185.0),
                "frequency [Hz]",
                "dB re 1 µm/s²",
            ),
            (
                (0.0, 66.5),
                (100.0, 185.0),
                "order [per pinion revolution]",
                "dB re 1 µm/s²",
            ),
            ((0.0, 220.0), (0.0, 3.1e-3), "frequency [Hz]", "m/s²"),
            (
                (0.2, 80.0),
                (-0.02, 0.31),
                "quefrency [ms]",
                "real cepstrum [-]",
            ),
            (
                (0.0, 1.0),
                (2.6e8, 3.3e8),
                "remaining height",
                "mesh stiffness [N/µm]",
            ),
            (
                (1000.0, 25_000.0),
                (1.5e-4, 9.5e-4),
                "speed [rpm]",
                "max DTE [µm]",
            ),
        ];
        for (x, y, xt, yt) in ranges {
            for panel in [
                (640.0, 210.0),
                (430.0, 175.0),
                (1400.0, 160.0),
                (330.0, 290.0),
            ] {
                let a = Axes::new(x, y, xt, yt).in_panel(panel.0, panel.1);
                let (tx, ty) = a.ticks();
                assert!(
                    tx.len() >= 3 && ty.len() >= 3,
                    "{xt} {panel:?}: {tx:?} {ty:?}"
                );
                let b = a.bounds_rect();
                let boxes = a.label_boxes();
                let labels = a.labels();
                for (i, bx) in boxes.iter().enumerate() {
                    assert!(
                        bx[0] >= b[0] && bx[1] >= b[1] && bx[2] <= b[2] && bx[3] <= b[3],
                        "{panel:?}: label {:?} {bx:?} outside {b:?}",
                        labels[i].1
                    );
                    for (j, other) in boxes.iter().enumerate().skip(i + 1) {
                        assert!(
                            !overlap(bx, other),
                            "{panel:?}: {:?} over {:?}",
                            labels[i].1,
                            labels[j].1
                        );
                    }
                }
                // The bounds are the panel: the view fills it, labels keep their size.
                assert!(((b[2] - b[0]) - panel.0).abs() < 1e-9);
                assert!(((b[3] - b[1]) - panel.1).abs() < 1e-9);
            }
        }
    }
}
