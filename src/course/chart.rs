//! The pictures on a course's pages: line charts as SVG (axes with round
//! ticks, titles, a legend) drawn from a run's curves.

use std::fmt::Write as _;

use super::{Chart, digits, escape};
use crate::analysis::RunResult;

/// A series of a chart: name, colour (CSS), abscissae, ordinates.
pub type Series = (String, &'static str, Vec<f64>, Vec<f64>);

/// Round ticks (1, 2 or 5 × 10ⁿ) over `[lo, hi]`, about `n` of them.
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-300);
    let raw = span / n.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A line chart as SVG, 860 × 300 px: axes with round ticks, titles, a legend.
pub fn svg_chart(title: &str, x_title: &str, y_title: &str, series: &[Series]) -> String {
    let (w, h, l, r, t, bm) = (860.0, 300.0, 70.0, 20.0, 40.0, 50.0);
    let fin = |v: &f64| v.is_finite();
    let all = |f: fn(&Series) -> &Vec<f64>| {
        series
            .iter()
            .flat_map(move |s| f(s).iter().copied())
            .filter(fin)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let (x0, x1) = all(|s| &s.2);
    let (mut y0, mut y1) = all(|s| &s.3);
    if !(x0.is_finite() && x1 > x0 && y0.is_finite()) {
        return String::new();
    }
    let pad = 0.05 * (y1 - y0).max(1e-12);
    y0 -= pad;
    y1 += pad;
    let px = |x: f64| l + (x - x0) / (x1 - x0) * (w - l - r);
    let py = |y: f64| h - bm - (y - y0) / (y1 - y0) * (h - t - bm);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" font-family=\"system-ui,sans-serif\" font-size=\"13\" role=\"img\" aria-label=\"{t0}\">\n<text x=\"{l}\" y=\"22\" fill=\"#e6e6e6\" font-size=\"15\">{t0}</text>\n",
        t0 = escape(title)
    );
    for x in ticks(x0, x1, 8) {
        let xp = px(x);
        let _ = writeln!(
            s,
            "<line x1=\"{xp:.1}\" y1=\"{t}\" x2=\"{xp:.1}\" y2=\"{:.1}\" stroke=\"#333\"/><text x=\"{xp:.1}\" y=\"{:.1}\" fill=\"#bbb\" text-anchor=\"middle\">{}</text>",
            h - bm,
            h - bm + 17.0,
            digits(x)
        );
    }
    for y in ticks(y0, y1, 5) {
        let yp = py(y);
        let _ = writeln!(
            s,
            "<line x1=\"{l}\" y1=\"{yp:.1}\" x2=\"{:.1}\" y2=\"{yp:.1}\" stroke=\"#333\"/><text x=\"{:.1}\" y=\"{:.1}\" fill=\"#bbb\" text-anchor=\"end\">{}</text>",
            w - r,
            l - 6.0,
            yp + 4.0,
            digits(y)
        );
    }
    let _ = writeln!(
        s,
        "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"#bbb\" text-anchor=\"middle\">{}</text><text x=\"16\" y=\"{:.1}\" fill=\"#bbb\" text-anchor=\"middle\" transform=\"rotate(-90 16 {:.1})\">{}</text>",
        (l + w - r) / 2.0,
        h - 10.0,
        escape(x_title),
        (t + h - bm) / 2.0,
        (t + h - bm) / 2.0,
        escape(y_title)
    );
    let mut lx = w - r;
    for (name, colour, xs, ys) in series.iter().rev() {
        let pts: Vec<String> = xs
            .iter()
            .zip(ys)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| format!("{:.1},{:.1}", px(*x), py(*y)))
            .collect();
        let _ = writeln!(
            s,
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\" points=\"{}\"/>",
            pts.join(" ")
        );
        let tw = 8.0 * name.chars().count() as f64 + 24.0;
        lx -= tw;
        let _ = writeln!(
            s,
            "<rect x=\"{:.1}\" y=\"12\" width=\"12\" height=\"4\" fill=\"{colour}\"/><text x=\"{:.1}\" y=\"19\" fill=\"#e6e6e6\">{}</text>",
            lx,
            lx + 16.0,
            escape(name)
        );
    }
    s += "</svg>";
    s
}

/// Thin a curve to at most about `n` points, every peak kept ([`crate::analysis::views::min_max`]).
fn thin(x: &[f64], y: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let len = x.len().min(y.len());
    crate::analysis::views::min_max(&x[..len], &y[..len], n / 2)
}

const COLOURS: [[&str; 2]; 6] = [
    ["#2ca02c", "#d62728"],
    ["#1f77b4", "#ff7f0e"],
    ["#9467bd", "#e377c2"],
    ["#17becf", "#bcbd22"],
    ["#8c564b", "#7f7f7f"],
    ["#aec7e8", "#ffbb78"],
];

/// The picture of `chart` from the runs `(name, result)`: each run's
/// healthy and faulty curves (the faulty one where a run has it); empty for
/// [`Chart::Grow`], which is drawn from its growth ([`GrowRun::chart_svg`]).
pub fn chart_svg(chart: Chart, runs: &[(String, &RunResult)]) -> String {
    let mut series: Vec<Series> = Vec::new();
    let many = runs.len() > 1;
    let label = |name: &str, cond: &str| {
        if many {
            format!("{name} {cond}")
        } else {
            cond.to_string()
        }
    };
    for (k, (name, r)) in runs.iter().enumerate() {
        let col = COLOURS[k.min(COLOURS.len() - 1)];
        match chart {
            Chart::Stiffness => {
                let rev = std::f64::consts::TAU;
                let mut one = |c: &crate::stiffness::StiffnessCurve, cond: &str, colour| {
                    let (x, y): (Vec<f64>, Vec<f64>) = c
                        .angle_rad
                        .iter()
                        .zip(&c.total_n_per_m)
                        .filter(|(a, _)| **a <= rev)
                        .map(|(a, k)| (a.to_degrees(), k * 1e-6))
                        .unzip();
                    let (x, y) = thin(&x, &y, 1500);
                    series.push((label(name, cond), colour, x, y));
                };
                one(&r.stiffness.healthy, "healthy", col[0]);
                if let Some(f) = &r.stiffness.faulty {
                    one(f, "faulty", col[1]);
                }
            }
            Chart::Dte => {
                let fr = r.rotation_frequency_hz;
                let mut one = |c: &crate::analysis::Condition, cond: &str, colour| {
                    let t = &c.response.time_s;
                    let t_end = t.last().copied().unwrap_or(0.0);
                    let (x, y): (Vec<f64>, Vec<f64>) = t
                        .iter()
                        .zip(&c.response.dte_m)
                        .filter(|(s, _)| **s >= t_end - 2.0 / fr)
                        .map(|(s, d)| (s * 1e3, d * 1e6))
                        .unzip();
                    let (x, y) = thin(&x, &y, 1500);
                    series.push((label(name, cond), colour, x, y));
                };
                one(&r.healthy, "healthy", col[0]);
                if let Some(f) = &r.faulty {
                    one(f, "faulty", col[1]);
                }
            }
            Chart::Grow => {}
            Chart::Spectrum => {
                let c = r.faulty.as_ref().unwrap_or(&r.healthy);
                let fmax = 3.5 * r.mesh_frequency_hz;
                let s = &c.spectrum_acc;
                let (x, y): (Vec<f64>, Vec<f64>) = s
                    .freq_hz
                    .iter()
                    .zip(&s.amplitude)
                    .filter(|(f, _)| **f > 0.0 && **f <= fmax)
                    .map(|(f, a)| (*f, 20.0 * (a / 1e-6).max(1e-12).log10()))
                    .unzip();
                let (x, y) = thin(&x, &y, 1500);
                let cond = if r.faulty.is_some() {
                    "faulty"
                } else {
                    "healthy"
                };
                series.push((label(name, cond), col[1], x, y));
            }
        }
    }
    match chart {
        Chart::Stiffness => svg_chart(
            "Mesh stiffness over one pinion revolution",
            "pinion angle [°]",
            "stiffness [N/µm]",
            &series,
        ),
        Chart::Dte => svg_chart(
            "Dynamic transmission error, the last two pinion revolutions",
            "time [ms]",
            "DTE [µm]",
            &series,
        ),
        Chart::Spectrum => svg_chart(
            "Acceleration spectrum up to 3.5 mesh harmonics",
            "frequency [Hz]",
            "level [dB re 1 µm/s²]",
            &series,
        ),
        // Drawn from the growth's runs, not from cases: [`GrowRun::chart_svg`].
        Chart::Grow => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        let t = ticks(0.0, 360.0, 8);
        assert_eq!(t, vec![0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0]);
        // A span of 0.06 in about 5 steps: steps of 0.02 (the round step at
        // or above 0.012), only those inside the range.
        let t = ticks(-0.013, 0.047, 5);
        assert_eq!(t, vec![0.0, 0.02, 0.04]);
    }
}
