//! The shaft speed of a measured signal: refined from the signal itself when
//! only a nominal speed is known, or tracked from a tachometer channel when
//! the speed varies (computed order tracking).

use crate::signal::{self, Window};

/// A speed refined from the spectrum.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Refined {
    /// The nominal rotation frequency given (Hz).
    pub nominal_hz: f64,
    /// The rotation frequency that best explains the comb of lines (Hz).
    pub refined_hz: f64,
    /// `refined / nominal − 1`.
    pub deviation: f64,
    /// Half-width of the search, relative to the nominal.
    pub search: f64,
    /// True when the best speed lies at the edge of the search (the nominal is further off).
    pub at_edge: bool,
    /// The shaft order whose line fixed the speed in the last step.
    pub line_order: f64,
}

/// Refine a nominal rotation frequency `nominal_hz` of the shaft whose
/// `orders` (mesh harmonics `k·Z`, their sidebands `k·Z ± j`, the mesh orders
/// of the other stages) should carry lines, searching within
/// `±search · nominal_hz`.
///
/// Two steps. (1) A harmonic comb: the rotation frequency `f` maximising
/// `S(f) = Σ_o A(o·f)` over the Hann amplitude spectrum `A` (linearly
/// interpolated between bins), on a grid fine enough that the highest order
/// moves by a quarter bin per step — the harmonic-sum pitch estimator
/// (Schroeder, "Period histogram and product spectrum", JASA 43 (1968) 829;
/// Noll 1969), here over the orders a gear signal carries
/// (Randall, *Vibration-based Condition Monitoring*, 2011, §3.6: mesh
/// harmonics and their sidebands at the shaft rate). (2) Each of the three
/// strongest comb lines is located to a fraction of a bin by fitting a
/// parabola to the log amplitude of its three highest bins (quadratic
/// interpolation of the log spectrum, exact for a Gaussian window and within
/// about 1 % of a bin for Hann: Smith & Serra, ICMC 1987; Grandke, IEEE
/// Trans. Instrum. Meas. 32 (1983) 350), and `f` is the amplitude-weighted
/// mean of `f_o / o`.
///
/// The spectrum is of the first [`signal::fast_fft_len_at_most`] samples
/// (a length the FFT plans cheaply: 1 000 003 samples, a prime, held 240 MB
/// against 170 MB for 1 000 000; at most 0.7 % of the samples dropped above
/// 10 000 of them, 0.3 % above 100 000).
pub fn refine(x: &[f64], fs: f64, nominal_hz: f64, orders: &[f64], search: f64) -> Refined {
    let n = signal::fast_fft_len_at_most(x.len()).min(x.len());
    let sp = signal::amplitude_spectrum(&x[..n], fs, Window::Hann);
    refine_in(&sp, nominal_hz, orders, search)
}

/// As [`refine`], on a spectrum already computed (Hann window).
pub fn refine_in(sp: &signal::Spectrum, nominal_hz: f64, orders: &[f64], search: f64) -> Refined {
    let df = sp.resolution_hz;
    let a = &sp.amplitude;
    let amp_at = |f: f64| -> f64 {
        let p = f / df;
        let k = p.floor();
        if k < 0.0 || k as usize + 1 >= a.len() {
            return 0.0;
        }
        let (k, w) = (k as usize, p - k);
        a[k] * (1.0 - w) + a[k + 1] * w
    };
    let orders: Vec<f64> = orders
        .iter()
        .copied()
        .filter(|o| {
            *o > 0.0 && o * nominal_hz * (1.0 + search) < sp.freq_hz.last().copied().unwrap_or(0.0)
        })
        .collect();
    let o_max = orders.iter().copied().fold(1.0, f64::max);
    let step = 0.25 * df / o_max;
    let n = ((2.0 * search * nominal_hz / step).ceil() as usize).clamp(1, 2_000_000);
    let lo = nominal_hz * (1.0 - search);
    let score = |f: f64| {
        #[cfg(test)]
        comb::add(orders.len());
        orders.iter().map(|o| amp_at(o * f)).sum::<f64>()
    };
    let (mut best, mut best_s) = (nominal_hz, f64::NEG_INFINITY);
    let mut best_i = 0;
    for i in 0..=n {
        let f = lo + 2.0 * search * nominal_hz * i as f64 / n as f64;
        let s = score(f);
        if s > best_s {
            (best, best_s, best_i) = (f, s, i);
        }
    }
    let at_edge = best_i == 0 || best_i == n;
    // Step 2: sub-bin peaks of the strongest comb lines.
    let mut lines: Vec<(f64, f64)> = orders.iter().map(|o| (*o, amp_at(o * best))).collect();
    lines.sort_by(|p, q| q.1.total_cmp(&p.1));
    let (mut num, mut den) = (0.0, 0.0);
    let mut line_order = 0.0;
    for &(o, _) in lines.iter().take(3) {
        let k = (o * best / df).round() as usize;
        // The highest bin within ±2 of the comb line.
        let Some(k) = (k.saturating_sub(2)..=(k + 2).min(a.len().saturating_sub(2)))
            .filter(|&j| j >= 1)
            .max_by(|&p, &q| a[p].total_cmp(&a[q]))
        else {
            continue;
        };
        let (l, c, r) = (
            a[k - 1].max(1e-300).ln(),
            a[k].max(1e-300).ln(),
            a[k + 1].max(1e-300).ln(),
        );
        let d = l - 2.0 * c + r;
        let delta = if d < 0.0 {
            (0.5 * (l - r) / d).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let w = a[k] * a[k];
        if line_order == 0.0 {
            line_order = o;
        }
        num += w * (k as f64 + delta) * df / o;
        den += w;
    }
    // The sub-bin estimate stands where it lies within one bin (at the
    // strongest line's order) of the comb's best grid point.
    let refined_hz = if den > 0.0 && (num / den - best).abs() < df / line_order.max(1.0) {
        num / den
    } else {
        best
    };
    Refined {
        nominal_hz,
        refined_hz,
        deviation: refined_hz / nominal_hz - 1.0,
        search,
        at_edge,
        line_order,
    }
}

/// A count of the comb's line evaluations (one interpolated amplitude each),
/// for the test of the work estimate (`budget::speed_comb`), per thread.
#[cfg(test)]
pub(crate) mod comb {
    use std::cell::Cell;
    thread_local! {
        static LINES: Cell<u64> = const { Cell::new(0) };
    }
    pub(crate) fn add(n: usize) {
        LINES.with(|c| c.set(c.get() + n as u64));
    }
    /// The count since the last call, reset.
    pub(crate) fn take() -> u64 {
        LINES.with(|c| c.replace(0))
    }
}

/// Why a tachometer channel could not be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TachError {
    #[error("--tach `{0}`: the channel is flat (no pulses)")]
    Flat(String),
    #[error(
        "--tach `{name}`: {found} pulses found; need at least {needed} (two revolutions at --pulses-per-rev {ppr})"
    )]
    TooFewPulses {
        name: String,
        found: usize,
        needed: usize,
        ppr: usize,
    },
    #[error(
        "--tach `{name}`: its pulses give {rpm:.0} rpm; allowed up to {max_rpm:.0} rpm (the mesh must stay below the sample rate / 2.5, and --rpm allows up to 100000)"
    )]
    TooFast {
        name: String,
        rpm: f64,
        max_rpm: f64,
    },
}

/// Times (s) of the rising crossings of the middle level of a tachometer
/// signal, with a hysteresis of ±10 % of its range against noise, each
/// interpolated linearly between the two samples around it.
pub fn pulse_times(tach: &[f64], fs: f64) -> Vec<f64> {
    let (lo, hi) = tach
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let mid = 0.5 * (lo + hi);
    let hyst = 0.1 * (hi - lo);
    let mut armed = tach.first().is_some_and(|v| *v < mid);
    let mut out = Vec::new();
    for (i, w) in tach.windows(2).enumerate() {
        if w[1] < mid - hyst {
            armed = true;
        }
        if armed && w[0] < mid && w[1] >= mid {
            let frac = (mid - w[0]) / (w[1] - w[0]);
            out.push((i as f64 + frac) / fs);
            armed = false;
        }
    }
    out
}

/// A signal resampled at constant shaft angle.
#[derive(Debug, Clone)]
pub struct Tracked {
    /// Whole revolutions of `samples_per_revolution` samples each, from the first pulse.
    pub samples: Vec<f64>,
    pub samples_per_revolution: usize,
    /// Mean rotation frequency over the revolutions kept (Hz).
    pub mean_hz: f64,
    /// Speed per revolution (rpm) and the time at its start (s).
    pub rpm: Vec<(f64, f64)>,
}

/// Computed order tracking (Fyfe & Munck, "Analysis of computed order
/// tracking", Mech. Syst. Signal Process. 11 (1997) 187–205): the pulses of
/// a tachometer with `ppr` pulses per revolution give the shaft angle
/// `θ_i = 2π i / ppr` at their times `t_i`; the time of every angle between
/// them comes from a quadratic through three successive pulses (as their
/// quadratic fit of θ(t), here of its inverse t(θ), so that no root has to be
/// chosen), and the signal is interpolated linearly at those times. The
/// number of samples per revolution keeps the mean sample spacing.
pub fn order_track(
    x: &[f64],
    fs: f64,
    tach: &[f64],
    tach_name: &str,
    ppr: usize,
    max_hz: f64,
) -> Result<Tracked, TachError> {
    let ppr = ppr.max(1);
    let pulses = pulse_times(tach, fs);
    if pulses.is_empty() {
        return Err(TachError::Flat(tach_name.to_string()));
    }
    let needed = 2 * ppr + 1;
    if pulses.len() < needed.max(3) {
        return Err(TachError::TooFewPulses {
            name: tach_name.to_string(),
            found: pulses.len(),
            needed: needed.max(3),
            ppr,
        });
    }
    let revs = (pulses.len() - 1) / ppr;
    let span = pulses[revs * ppr] - pulses[0];
    let mean_hz = revs as f64 / span;
    // A speed beyond what the signal can resolve (a pulse every other sample
    // read at one pulse a revolution) would give few samples a revolution
    // and many revolutions: refused before the resampled signal is allocated.
    if !(mean_hz.is_finite() && mean_hz <= max_hz) {
        return Err(TachError::TooFast {
            name: tach_name.to_string(),
            rpm: 60.0 * mean_hz,
            max_rpm: 60.0 * max_hz,
        });
    }
    let spr = ((fs / mean_hz).round() as usize).max(8);
    // t(θ) at θ in pulse units (pulse index, fractional).
    let t_at = |u: f64| -> f64 {
        let i = (u.floor() as usize).min(pulses.len() - 2);
        // Three pulses around the interval [i, i+1].
        let j = if i + 2 < pulses.len() { i } else { i - 1 };
        let (u0, u1, u2) = (j as f64, j as f64 + 1.0, j as f64 + 2.0);
        let (t0, t1, t2) = (pulses[j], pulses[j + 1], pulses[j + 2]);
        t0 * (u - u1) * (u - u2) / ((u0 - u1) * (u0 - u2))
            + t1 * (u - u0) * (u - u2) / ((u1 - u0) * (u1 - u2))
            + t2 * (u - u0) * (u - u1) / ((u2 - u0) * (u2 - u1))
    };
    let last = x.len().saturating_sub(2);
    let samples: Vec<f64> = (0..revs * spr)
        .map(|k| {
            let u = k as f64 * ppr as f64 / spr as f64;
            let p = (t_at(u) * fs).clamp(0.0, last as f64);
            let i = (p.floor() as usize).min(last);
            let w = p - i as f64;
            x[i] * (1.0 - w) + x[i + 1] * w
        })
        .collect();
    let rpm = (0..revs)
        .map(|r| {
            let (a, b) = (pulses[r * ppr], pulses[(r + 1) * ppr]);
            (a, 60.0 / (b - a))
        })
        .collect();
    Ok(Tracked {
        samples,
        samples_per_revolution: spr,
        mean_hz,
        rpm,
    })
}
