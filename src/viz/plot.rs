//! Line plots against a non-time abscissa (spectra, sweep curves), drawn in a
//! 2D view with axes we draw ourselves: Rerun 0.36 has no x–y plot view
//! (rerun-notes §3; open requests #7346, #8286), and a time-series view on a
//! "frequency" timeline would take the time cursor from every other view.
//!
//! A plot maps data `(x, y)` into a frame `WIDTH` × `HEIGHT` scene units
//! (y pointing down in a 2D view, so the data's y is flipped), draws the
//! frame, grid lines at "nice" ticks, tick labels and axis titles, and its
//! `VisualBounds2D` (stored in the blueprint) shows the frame with margins.

use anyhow::Result;
use rerun::external::re_sdk_types::blueprint::archetypes::VisualBounds2D;

/// Width and height of the plot frame in scene units (aspect of a wide panel).
pub const WIDTH: f64 = 160.0;
pub const HEIGHT: f64 = 80.0;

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

/// The axes of one plot.
#[derive(Debug, Clone)]
pub struct Axes {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub x_title: String,
    pub y_title: String,
    /// Frame size in scene units (default [`WIDTH`] × [`HEIGHT`]); a 2D
    /// view keeps the aspect, so a wide, short panel wants a wide frame.
    pub size: (f64, f64),
}

impl Axes {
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
        Self {
            x: widen(x),
            y: widen(y),
            x_title: x_title.into(),
            y_title: y_title.into(),
            size: (WIDTH, HEIGHT),
        }
    }

    /// The same axes in a frame `width` × `height` scene units.
    pub fn with_size(mut self, width: f64, height: f64) -> Self {
        self.size = (width, height);
        self
    }

    /// Scene position of the data point `(x, y)` (clamped into the frame).
    pub fn map(&self, x: f64, y: f64) -> [f32; 2] {
        let u = ((x - self.x.0) / (self.x.1 - self.x.0)).clamp(-0.02, 1.02);
        let v = ((y - self.y.0) / (self.y.1 - self.y.0)).clamp(-0.02, 1.02);
        [(u * self.size.0) as f32, ((1.0 - v) * self.size.1) as f32]
    }

    /// A polyline through the points.
    pub fn line(&self, x: &[f64], y: &[f64]) -> Vec<[f32; 2]> {
        x.iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| self.map(*a, *b))
            .collect()
    }

    /// The stored visual bounds: the frame with room for labels.
    pub fn bounds(&self) -> VisualBounds2D {
        VisualBounds2D::new(rerun::datatypes::Range2D {
            x_range: rerun::datatypes::Range1D([-0.09 * self.size.0, 1.03 * self.size.0]),
            y_range: rerun::datatypes::Range1D([-0.05 * self.size.1, 1.16 * self.size.1]),
        })
    }

    /// Log the frame, grid, tick labels and titles under `path`.
    pub fn log(&self, rec: &rerun::RecordingStream, path: &str) -> Result<()> {
        let (w, h) = (self.size.0 as f32, self.size.1 as f32);
        rec.log_static(
            format!("{path}/frame"),
            &rerun::LineStrips2D::new([[[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]])
                .with_colors([rgb(FRAME)])
                .with_radii([rerun::Radius::new_ui_points(0.7)])
                .with_draw_order(1.0),
        )?;
        let xt = nice_ticks(self.x.0, self.x.1, 8);
        // Fewer value ticks in a flat frame.
        let yt = nice_ticks(self.y.0, self.y.1, if w > 4.0 * h { 3 } else { 5 });
        let mut grid: Vec<Vec<[f32; 2]>> = Vec::new();
        let mut pos: Vec<[f32; 2]> = Vec::new();
        let mut text: Vec<String> = Vec::new();
        for &t in &xt {
            let [x, _] = self.map(t, self.y.0);
            grid.push(vec![[x, 0.0], [x, h]]);
            pos.push([x, h + 0.045 * h]);
            text.push(tick_label(t, &xt));
        }
        for &t in &yt {
            let [_, y] = self.map(self.x.0, t);
            grid.push(vec![[0.0, y], [w, y]]);
            pos.push([-0.045 * w, y]);
            text.push(tick_label(t, &yt));
        }
        rec.log_static(
            format!("{path}/grid"),
            &rerun::LineStrips2D::new(grid)
                .with_colors([rgb(GRID)])
                .with_radii([rerun::Radius::new_ui_points(0.5)])
                .with_draw_order(0.5),
        )?;
        labels(rec, format!("{path}/ticks"), pos, text, FRAME)?;
        let at = vec![[0.5 * w, 1.12 * h], [0.0, -0.03 * h]];
        let titles = vec![self.x_title.clone(), self.y_title.clone()];
        labels(rec, format!("{path}/titles"), at, titles, FRAME)?;
        Ok(())
    }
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

/// Ticks inside `[lo, hi]` at the smallest step of 1, 2 or 5 × 10^k that
/// gives at most `n` intervals (after Heckbert, "Nice numbers for graph
/// labels", Graphics Gems, 1990).
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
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
    fn nice_ticks_are_round_and_cover_the_range() {
        // (4200 − 0) / 8 = 525: the next nice step is 1000.
        assert_eq!(
            nice_ticks(0.0, 4200.0, 8),
            vec![0.0, 1000.0, 2000.0, 3000.0, 4000.0]
        );
        // 24 / 8 = 3: step 5.
        assert_eq!(nice_ticks(-1.0, 23.0, 8), vec![0.0, 5.0, 10.0, 15.0, 20.0]);
        assert_eq!(nice_ticks(-0.3, 0.3, 5), vec![-0.2, 0.0, 0.2]);
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
    }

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
        assert_eq!(a.map(0.0, -1.0), [0.0, HEIGHT as f32]);
        assert_eq!(a.map(10.0, 1.0), [WIDTH as f32, 0.0]);
        assert_eq!(
            a.map(5.0, 0.0),
            [(WIDTH / 2.0) as f32, (HEIGHT / 2.0) as f32]
        );
    }
}
