//! Measured signals (`gearscope analyze`): reading the files data acquisition
//! writes ([`input`], [`wav`]), the shaft speed from the signal or a tachometer
//! ([`speed`]), the stages of a gear train ([`train`]) and the analysis that
//! puts them together ([`analyze`]) for the terminal and the dashboard.
//!
//! No Rerun here: `viz::measured` converts a [`Measured`] into a recording.

pub mod input;
pub mod mat;
pub mod speed;
pub mod synthetic;
pub mod train;
pub mod wav;

use crate::analysis::{self, Diagnosis};
use crate::signal::{self, Spectrum, Window};

/// How the shaft speed is found.
#[derive(Debug, Clone)]
pub enum SpeedMode<'a> {
    /// The nominal speed as given.
    Nominal,
    /// Refined from the spectrum within ± this fraction of the nominal ([`speed::refine`]).
    Refine(f64),
    /// Order tracking from a tachometer channel (its samples and name) with this many pulses per revolution.
    Tach(&'a [f64], &'a str, usize),
}

/// What the analysis of a measured signal needs.
#[derive(Debug, Clone)]
pub struct Options<'a> {
    /// Teeth of the gear of interest, on shaft 1.
    pub teeth: usize,
    /// Nominal speed of shaft 1 (rpm).
    pub rpm: f64,
    /// Further stages of the train, from shaft 1 on.
    pub stages: Vec<train::Stage>,
    pub window: Window,
    pub speed: SpeedMode<'a>,
}

/// The speed the analysis used and where it came from.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SpeedUsed {
    /// "nominal", "refined" or "tachometer".
    pub source: &'static str,
    pub rpm: f64,
    pub nominal_rpm: f64,
    pub refinement: Option<speed::Refined>,
    /// With a tachometer: (time of the revolution's start s, rpm) per revolution.
    pub per_revolution_rpm: Vec<(f64, f64)>,
}

/// Indicators of one revolution of the angular-resampled signal.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct RevolutionFigures {
    pub rms: f64,
    pub kurtosis: f64,
    /// NA4 of this revolution against the running baseline of all revolutions so far.
    pub na4: f64,
}

/// Everything the terminal and the dashboard show of one measured signal.
#[derive(Debug, Clone)]
pub struct Measured {
    pub speed: SpeedUsed,
    pub train: train::Train,
    pub diagnosis: Diagnosis,
    /// The signal at constant angle: whole revolutions of `diagnosis.samples_per_revolution`.
    pub angular: Vec<f64>,
    /// Time-synchronous average (one revolution), its residual (shaft orders
    /// 0–2 and mesh harmonics removed) and difference signals (the residual
    /// without the first sidebands as well).
    pub tsa: Vec<f64>,
    pub residual: Vec<f64>,
    pub difference: Vec<f64>,
    pub per_revolution: Vec<RevolutionFigures>,
    /// Short-time spectra of the angular signal, one per half revolution: (time s, spectrum).
    pub short_time: Vec<(f64, Spectrum)>,
}

/// Why a measured signal could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeasuredError {
    #[error("{revolutions:.2} revolutions recorded at {rpm} rpm; need at least 2")]
    TooFewRevolutions { revolutions: f64, rpm: f64 },
    #[error(
        "sample rate {fs:.1} Hz is below 2.5 × the mesh frequency {fm:.1} Hz (the highest stage's, at {rpm} rpm)"
    )]
    SampleRateTooLow { fs: f64, fm: f64, rpm: f64 },
    #[error(
        "--tach: {tach} samples, the signal has {signal}; both must be channels of one recording"
    )]
    TachLength { tach: usize, signal: usize },
    #[error(transparent)]
    Tach(#[from] speed::TachError),
    #[error(
        "{what} sample {index}: |x| = {value:e}; allowed up to {MAX_ABS_VALUE:e} (beyond it the indicators' eighth powers overflow to NaN; give the signal in a smaller unit)"
    )]
    ValueTooLarge {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error(
        "{what}: its largest |x| is {value:e}; allowed from {MIN_PEAK_VALUE:e} (below it the indicators' eighth powers underflow to zero; give the signal in a larger unit)"
    )]
    ValuesTooSmall { what: &'static str, value: f64 },
}

/// The largest |value| of a signal analysed: its eighth power summed over
/// 10⁹ samples (M8A; kurtosis, NA4 and FM4 take the fourth) stays far inside
/// `f64` (1e30⁸ · 1e9 = 1e249).
pub const MAX_ABS_VALUE: f64 = 1e30;

/// The smallest largest-|value| of a signal that is not all zero: its eighth
/// power (1e-240) and its variance squared (NA4's denominator, 1e-120) stay
/// normal `f64` numbers, above NA4's floor of 1e-300.
pub const MIN_PEAK_VALUE: f64 = 1e-30;

/// The highest shaft speed analysed (rpm), as `--rpm` allows.
pub const MAX_RPM: f64 = 1e5;

/// The first sample beyond [`MAX_ABS_VALUE`], refused; so is a signal whose
/// largest |value| is below [`MIN_PEAK_VALUE`] without being all zero.
fn check_values(what: &'static str, x: &[f64]) -> Result<(), MeasuredError> {
    if let Some(i) = x.iter().position(|v| v.is_nan() || v.abs() > MAX_ABS_VALUE) {
        return Err(MeasuredError::ValueTooLarge {
            what,
            index: i + 1,
            value: x[i].abs(),
        });
    }
    let peak = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if peak > 0.0 && peak < MIN_PEAK_VALUE {
        return Err(MeasuredError::ValuesTooSmall { what, value: peak });
    }
    Ok(())
}

/// Orders whose lines fix the speed: for every stage, mesh harmonics 1–3 and
/// their first two sidebands at the driving shaft's rate.
pub fn comb_orders(teeth: usize, tr: &train::Train) -> Vec<f64> {
    let mut meshes = vec![(teeth as f64, 1.0)];
    for (k, m) in tr.mesh_orders.iter().enumerate() {
        meshes.push((*m, tr.shaft_orders[k]));
    }
    let mut out = Vec::new();
    for (m, s) in meshes {
        for h in 1..=signal::MESH_HARMONICS {
            for j in -2i32..=2 {
                out.push(h as f64 * m + j as f64 * s);
            }
        }
    }
    out.retain(|o| *o > 0.0);
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    out
}

/// Analyse a measured signal `x` sampled at `fs`: find the speed, resample
/// to whole revolutions at constant angle, and compute the diagnosis, the
/// TSA with its residual and difference signals, the figures of each
/// revolution and the short-time spectra.
pub fn analyze(x: &[f64], fs: f64, opts: &Options) -> Result<Measured, MeasuredError> {
    check_values("signal", x)?;
    if let SpeedMode::Tach(tach, _, _) = &opts.speed {
        check_values("--tach", tach)?;
    }
    let tr = train::Train::new(&opts.stages);
    let fr0 = opts.rpm / 60.0;
    let revolutions = x.len() as f64 / fs * fr0;
    if revolutions < 2.0 {
        return Err(MeasuredError::TooFewRevolutions {
            revolutions,
            rpm: opts.rpm,
        });
    }
    let top = tr
        .mesh_orders
        .iter()
        .copied()
        .fold(opts.teeth as f64, f64::max);
    if fs < 2.5 * top * fr0 {
        return Err(MeasuredError::SampleRateTooLow {
            fs,
            fm: top * fr0,
            rpm: opts.rpm,
        });
    }
    let (angular, fs2, spr, speed) = match &opts.speed {
        SpeedMode::Tach(tach, name, ppr) => {
            if tach.len() != x.len() {
                return Err(MeasuredError::TachLength {
                    tach: tach.len(),
                    signal: x.len(),
                });
            }
            // The highest speed the sample rate resolves for the highest mesh
            // order (the rule above), and at most the 100 000 rpm `--rpm` allows.
            let max_hz = (fs / (2.5 * top)).min(MAX_RPM / 60.0);
            let t = speed::order_track(x, fs, tach, name, *ppr, max_hz)?;
            let spr = t.samples_per_revolution;
            let used = SpeedUsed {
                source: "tachometer",
                rpm: 60.0 * t.mean_hz,
                nominal_rpm: opts.rpm,
                refinement: None,
                per_revolution_rpm: t.rpm,
            };
            (t.samples, spr as f64 * t.mean_hz, spr, used)
        }
        mode => {
            let (fr, refinement) = match mode {
                SpeedMode::Refine(search) => {
                    let r = speed::refine(x, fs, fr0, &comb_orders(opts.teeth, &tr), *search);
                    (r.refined_hz, Some(r))
                }
                _ => (fr0, None),
            };
            let (y, fs2, spr) = analysis::resample_to_revolutions(x, fs, fr);
            let used = SpeedUsed {
                source: if refinement.is_some() {
                    "refined"
                } else {
                    "nominal"
                },
                rpm: 60.0 * fr,
                nominal_rpm: opts.rpm,
                refinement,
                per_revolution_rpm: Vec::new(),
            };
            (y, fs2, spr, used)
        }
    };
    // Whole revolutions, as many as keep the record's length cheap to
    // transform: a revolution count the FFT planner factors into its own
    // radices (`signal::fast_fft_len_at_most`), so that its Bluestein base,
    // if any, is the revolution's own factors, not the record's; at most
    // 2.7 % of the revolutions are dropped, 1.1 % above 1000.
    let mut angular = angular;
    let revs = signal::fast_fft_len_at_most(angular.len() / spr.max(1));
    angular.truncate(revs * spr);
    let fr = fs2 / spr as f64;
    let diagnosis = analysis::diagnose(&angular, fs2, fr, opts.teeth, opts.window);
    let tsa = signal::tsa(&angular, spr);
    let (residual, difference) =
        signal::residual_and_difference(&tsa, opts.teeth, signal::MESH_HARMONICS);
    let mut running = signal::Na4Baseline::default();
    let per_revolution = angular
        .chunks_exact(spr)
        .zip(&diagnosis.residual_moments)
        .map(|(rev, m)| RevolutionFigures {
            rms: signal::rms(rev),
            kurtosis: signal::kurtosis(rev),
            na4: running.push(*m),
        })
        .collect();
    let short_time = short_time_spectra(&angular, fs2, spr);
    Ok(Measured {
        speed,
        train: tr,
        diagnosis,
        angular,
        tsa,
        residual,
        difference,
        per_revolution,
        short_time,
    })
}

/// NA4 of each revolution of `m` with the running baseline carried over from
/// the revolutions of a healthy `base` first (Zakrajsek, Townsend & Decker
/// 1993: the baseline is the mean residual variance of every record so far).
pub fn na4_carried(base: &Measured, m: &Measured) -> Vec<f64> {
    let mut running = signal::Na4Baseline::default();
    for r in &base.diagnosis.residual_moments {
        running.push(*r);
    }
    m.diagnosis
        .residual_moments
        .iter()
        .map(|r| running.push(*r))
        .collect()
}

/// Hann spectra of one revolution each, every half revolution (at most 400
/// of them, spread over the record): (time of the window's end s, spectrum).
fn short_time_spectra(y: &[f64], fs: f64, spr: usize) -> Vec<(f64, Spectrum)> {
    let win = spr.max(64);
    if y.len() < win {
        return Vec::new();
    }
    let hop = (spr / 2).max(1).max((y.len() - win) / 400 + 1);
    (0..=(y.len() - win) / hop)
        .map(|i| {
            let s = i * hop;
            (
                (s + win) as f64 / fs,
                signal::amplitude_spectrum(&y[s..s + win], fs, Window::Hann),
            )
        })
        .collect()
}
