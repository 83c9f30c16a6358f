//! Signal analysis: amplitude spectra with window correction, mesh-frequency
//! sidebands, envelope spectrum, cepstrum, time-synchronous average and the
//! gear condition indicators (gear-physics.md §6).

use std::f64::consts::PI;

use realfft::RealFftPlanner;
use rustfft::num_complex::Complex;

/// Spectral window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Window {
    Rectangular,
    Hann,
    /// ISO 18431-1 / HFT flat-top (5 terms), amplitude error < 0.01 dB.
    FlatTop,
}

impl Window {
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        let x = |i: usize| 2.0 * PI * i as f64 / n as f64;
        match self {
            Window::Rectangular => vec![1.0; n],
            Window::Hann => (0..n).map(|i| 0.5 - 0.5 * x(i).cos()).collect(),
            Window::FlatTop => (0..n)
                .map(|i| {
                    let t = x(i);
                    0.21557895 - 0.41663158 * t.cos() + 0.277263158 * (2.0 * t).cos()
                        - 0.083578947 * (3.0 * t).cos()
                        + 0.006947368 * (4.0 * t).cos()
                })
                .collect(),
        }
    }
}

/// One-sided amplitude spectrum.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Spectrum {
    pub freq_hz: Vec<f64>,
    /// Amplitude: a sine of amplitude A at a bin frequency reads A.
    pub amplitude: Vec<f64>,
    pub resolution_hz: f64,
}

/// Amplitude spectrum of `x` (mean removed) sampled at `fs`, window-corrected
/// by the coherent gain `Σw/N` (Harris, Proc. IEEE 66 (1978) 51–83).
pub fn amplitude_spectrum(x: &[f64], fs: f64, window: Window) -> Spectrum {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n.max(1) as f64;
    let w = window.coefficients(n);
    let gain: f64 = w.iter().sum::<f64>();
    let mut buf: Vec<f64> = x.iter().zip(&w).map(|(v, w)| (v - mean) * w).collect();
    let spec = rfft(&mut buf);
    let amplitude = spec
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let a = c.norm() / gain;
            if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                a
            } else {
                2.0 * a
            }
        })
        .collect();
    let df = fs / n as f64;
    Spectrum {
        freq_hz: (0..spec.len()).map(|k| k as f64 * df).collect(),
        amplitude,
        resolution_hz: df,
    }
}

/// FFT planners kept per thread, so that the twiddle factors of a length are
/// computed once, not at every transform (a sweep point transforms the same
/// lengths several times). Bounded: past [`PLANNED_LENGTHS`] distinct lengths
/// the planners start afresh.
struct Planners {
    real: RealFftPlanner<f64>,
    complex: rustfft::FftPlanner<f64>,
    lengths: Vec<usize>,
}

impl Planners {
    fn new() -> Planners {
        Planners {
            real: RealFftPlanner::new(),
            complex: rustfft::FftPlanner::new(),
            lengths: Vec::new(),
        }
    }
}

/// Distinct transform lengths a thread keeps plans for.
const PLANNED_LENGTHS: usize = 16;

thread_local! {
    static PLANNERS: std::cell::RefCell<Planners> = std::cell::RefCell::new(Planners::new());
}

/// Run `f` with this thread's planners, having noted length `n`.
fn with_planners<R>(n: usize, f: impl FnOnce(&mut Planners) -> R) -> R {
    PLANNERS.with(|p| {
        let mut p = p.borrow_mut();
        if !p.lengths.contains(&n) {
            if p.lengths.len() >= PLANNED_LENGTHS {
                *p = Planners::new();
            }
            p.lengths.push(n);
        }
        f(&mut p)
    })
}

/// The largest length `m ≤ n` (at least 1) whose prime factors are 2, 3,
/// 5, 7 and 11 and at most one of 13, 17, 19, 23, 29 and 31: the radices
/// and butterflies rustfft 6.4 plans directly (`PartialFactors` and
/// `is_butterfly` in its AVX planner). The other factors of a length are
/// transformed together as one base FFT, by Bluestein's algorithm unless
/// they are a single small prime: a base of up to the whole length
/// (`n = 317 × 6623`, 2.1 M samples) whose padded inner transform
/// (≥ 2n − 1) and chirp every plan keeps; `analyze` at 2.1 M samples
/// peaked at 998 MB (475 B a sample), 351 MB at a smooth length. At most
/// 2.7 % of `n` is dropped (37 → 36), 1.1 % above 1000, 0.3 % above 100 000
/// (computed over every `n` up to 10⁸).
pub fn fast_fft_len_at_most(n: usize) -> usize {
    let fast = |mut m: usize| {
        for p in [2, 3, 5, 7, 11] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        matches!(m, 1 | 13 | 17 | 19 | 23 | 29 | 31)
    };
    (1..=n.max(1)).rev().find(|&m| fast(m)).unwrap_or(1)
}

fn rfft(buf: &mut [f64]) -> Vec<Complex<f64>> {
    let r2c = with_planners(buf.len(), |p| p.real.plan_fft_forward(buf.len()));
    let mut out = r2c.make_output_vec();
    // Lengths match by construction.
    let _ = r2c.process(buf, &mut out);
    out
}

/// Welch power spectral density (Hann, 50 % overlap), one-sided, unit²/Hz.
/// Its integral equals the variance of the signal (Parseval).
pub fn welch_psd(x: &[f64], fs: f64, segment: usize) -> Spectrum {
    let seg = segment.min(x.len()).max(8);
    let w = Window::Hann.coefficients(seg);
    let u: f64 = w.iter().map(|v| v * v).sum();
    let step = seg / 2;
    let mut acc = vec![0.0; seg / 2 + 1];
    let mut count = 0;
    let mut start = 0;
    while start + seg <= x.len() {
        let s = &x[start..start + seg];
        let mean = s.iter().sum::<f64>() / seg as f64;
        let mut buf: Vec<f64> = s.iter().zip(&w).map(|(v, w)| (v - mean) * w).collect();
        for (k, c) in rfft(&mut buf).iter().enumerate() {
            let one_sided = if k == 0 || k == seg / 2 { 1.0 } else { 2.0 };
            acc[k] += one_sided * c.norm_sqr() / (fs * u);
        }
        count += 1;
        start += step;
    }
    let df = fs / seg as f64;
    Spectrum {
        freq_hz: (0..acc.len()).map(|k| k as f64 * df).collect(),
        amplitude: acc.iter().map(|v| v / count.max(1) as f64).collect(),
        resolution_hz: df,
    }
}

impl Spectrum {
    /// Largest amplitude within ±`tol_hz` of `f`: (frequency, amplitude).
    pub fn peak_near(&self, f: f64, tol_hz: f64) -> (f64, f64) {
        let lo = ((f - tol_hz) / self.resolution_hz).floor().max(0.0) as usize;
        let hi =
            (((f + tol_hz) / self.resolution_hz).ceil() as usize).min(self.amplitude.len() - 1);
        (lo..=hi)
            .map(|k| (self.freq_hz[k], self.amplitude[k]))
            .fold((f, 0.0), |b, p| if p.1 > b.1 { p } else { b })
    }
}

/// Analytic-signal envelope `|x + j H{x}|` by FFT (Marple 1999).
pub fn envelope(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let (fwd, inv) = with_planners(n, |p| {
        (p.complex.plan_fft_forward(n), p.complex.plan_fft_inverse(n))
    });
    let mut buf: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
    fwd.process(&mut buf);
    for (k, c) in buf.iter_mut().enumerate() {
        let h = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
            1.0
        } else if k < n.div_ceil(2) {
            2.0
        } else {
            0.0
        };
        *c *= h;
    }
    inv.process(&mut buf);
    buf.iter().map(|c| c.norm() / n as f64).collect()
}

/// Ideal band-pass by FFT masking between `lo` and `hi` Hz.
pub fn bandpass(x: &[f64], fs: f64, lo: f64, hi: f64) -> Vec<f64> {
    let df = fs / x.len() as f64;
    mask_bins(x, |k| {
        let f = k as f64 * df;
        f < lo || f > hi
    })
}

/// Zero the real-FFT bins `k` with `remove(k)` and transform back.
fn mask_bins(x: &[f64], remove: impl Fn(usize) -> bool) -> Vec<f64> {
    let n = x.len();
    let mut buf = x.to_vec();
    let mut spec = rfft(&mut buf);
    for (k, c) in spec.iter_mut().enumerate() {
        if remove(k) {
            *c = Complex::new(0.0, 0.0);
        }
    }
    let c2r = with_planners(n, |p| p.real.plan_fft_inverse(n));
    let mut out = c2r.make_output_vec();
    spec[0].im = 0.0;
    if n.is_multiple_of(2) {
        let last = spec.len() - 1;
        spec[last].im = 0.0;
    }
    let _ = c2r.process(&mut spec, &mut out);
    out.iter().map(|v| v / n as f64).collect()
}

/// Real cepstrum `IFFT{log |X(f)|}` (Randall 1982), against quefrency in s.
pub fn cepstrum(x: &[f64], fs: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let (fwd, inv) = with_planners(n, |p| {
        (p.complex.plan_fft_forward(n), p.complex.plan_fft_inverse(n))
    });
    let mean = x.iter().sum::<f64>() / n as f64;
    let w = Window::Hann.coefficients(n);
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .zip(&w)
        .map(|(&v, w)| Complex::new((v - mean) * w, 0.0))
        .collect();
    fwd.process(&mut buf);
    let floor = buf.iter().map(|c| c.norm()).fold(0.0, f64::max) * 1e-12 + 1e-300;
    for c in buf.iter_mut() {
        *c = Complex::new((c.norm() + floor).ln(), 0.0);
    }
    inv.process(&mut buf);
    let half = n / 2;
    (
        (0..half).map(|i| i as f64 / fs).collect(),
        buf[..half].iter().map(|c| c.re / n as f64).collect(),
    )
}

/// Time-synchronous average over whole revolutions of `samples_per_rev` samples
/// (Braun 1975; McFadden 1987): `y(θ) = (1/N_r) Σ x(θ + 2πn)`.
pub fn tsa(x: &[f64], samples_per_rev: usize) -> Vec<f64> {
    let revs = x.len() / samples_per_rev;
    let mut y = vec![0.0; samples_per_rev];
    for r in 0..revs {
        for (i, v) in y.iter_mut().enumerate() {
            *v += x[r * samples_per_rev + i];
        }
    }
    y.iter().map(|v| v / revs.max(1) as f64).collect()
}

fn moment_ratio(d: &[f64], p: i32) -> f64 {
    let n = d.len() as f64;
    let m = d.iter().sum::<f64>() / n;
    let m2: f64 = d.iter().map(|v| (v - m).powi(2)).sum();
    let mp: f64 = d.iter().map(|v| (v - m).powi(p)).sum();
    let q = (p / 2) as f64;
    n.powf(q - 1.0) * mp / m2.powf(q)
}

/// Kurtosis `N Σ x⁴ / (Σ x²)²` (mean removed).
pub fn kurtosis(x: &[f64]) -> f64 {
    moment_ratio(x, 4)
}

/// Root mean square.
pub fn rms(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// Condition indicators of one signal (definitions: gear-physics.md §6).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Indicators {
    pub rms: f64,
    pub peak: f64,
    pub crest_factor: f64,
    pub kurtosis: f64,
    /// Peak-to-peak TSA over the sum of mesh-harmonic amplitudes (Stewart 1977).
    pub fm0: f64,
    /// Kurtosis of the difference signal (Stewart 1977).
    pub fm4: f64,
    /// `N² Σ d⁶ / (Σ d²)³` (Martin 1989).
    pub m6a: f64,
    /// `N³ Σ d⁸ / (Σ d²)⁴` (Martin 1989).
    pub m8a: f64,
    /// Kurtosis of the residual over the squared run-ensemble variance (Zakrajsek 1993),
    /// with the revolutions of this record as the ensemble ([`Na4Baseline`]).
    pub na4: f64,
    /// NA4 of the envelope of the band around the mesh frequency (Zakrajsek 1994).
    pub nb4: f64,
    /// RMS of the difference signal over RMS of the regular signal (Swansson 1980).
    pub energy_ratio: f64,
    /// First-order sidebands around the mesh fundamental over the TSA RMS (Večeř 2005).
    pub sideband_level_factor: f64,
    /// Mean of the two first-order sidebands (Večeř 2005).
    pub sideband_index: f64,
}

/// Half-width, in shaft orders, of the band around a mesh harmonic that the
/// analysis looks at: the sidebands it lists (`f_m ± k f_r`, k = 1..=3), the
/// band NB4 takes its envelope of, and the band of the envelope spectrum
/// (mesh frequency ± (3 + ½) f_r, so that the lines at ± 3 f_r are inside).
pub const MESH_BAND_ORDERS: usize = 3;

/// Mesh harmonics the sidebands, residual and difference signals consider.
pub const MESH_HARMONICS: usize = 3;

/// One condition indicator as every table, file and view shows it.
#[derive(Debug, Clone, Copy)]
pub struct IndicatorDef {
    /// Key in JSON and column name in CSV (the field name).
    pub id: &'static str,
    /// Name in tables and views.
    pub label: &'static str,
    /// Unit of the value for an acceleration signal ("" for a ratio).
    pub unit: &'static str,
    pub get: fn(&Indicators) -> f64,
    pub set: fn(&mut Indicators, f64),
}

impl IndicatorDef {
    /// `label (unit)`, or the label alone for a ratio.
    pub fn label_with_unit(&self) -> String {
        if self.unit.is_empty() {
            self.label.to_string()
        } else {
            format!("{} ({})", self.label, self.unit)
        }
    }
}

/// The registry of the condition indicators, in table order: the struct
/// above, the JSON and CSV of runs and sweeps, the terminal tables and the
/// views are all produced from it. A new indicator is a field of
/// [`Indicators`], its computation in [`indicators_with`] and a line here.
pub const INDICATORS: [IndicatorDef; 13] = {
    macro_rules! def {
        ($id:ident, $label:expr, $unit:expr) => {
            IndicatorDef {
                id: stringify!($id),
                label: $label,
                unit: $unit,
                get: |i| i.$id,
                set: |i, v| i.$id = v,
            }
        };
    }
    [
        // Statistics of the signal.
        def!(rms, "RMS", "m/s²"),
        def!(peak, "peak", "m/s²"),
        def!(crest_factor, "crest factor", ""),
        def!(kurtosis, "kurtosis", ""),
        // Of the time-synchronous average and its residual and difference signals.
        def!(fm0, "FM0", ""),
        def!(fm4, "FM4", ""),
        def!(m6a, "M6A", ""),
        def!(m8a, "M8A", ""),
        def!(na4, "NA4", ""),
        def!(nb4, "NB4", ""),
        // Of the sidebands.
        def!(energy_ratio, "energy ratio", ""),
        def!(sideband_level_factor, "sideband level factor", ""),
        def!(sideband_index, "sideband index", "m/s²"),
    ]
};

impl Indicators {
    /// Every indicator NaN (a failed sweep point).
    pub fn nan() -> Indicators {
        let mut i = Indicators::default();
        for d in &INDICATORS {
            (d.set)(&mut i, f64::NAN);
        }
        i
    }
}

/// Read back what `Serialize` wrote, through the registry: a missing key (a
/// table written before the indicator existed) or a JSON `null` (NaN) reads as NaN.
impl<'de> serde::Deserialize<'de> for Indicators {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let m =
            <std::collections::HashMap<String, Option<f64>> as serde::Deserialize>::deserialize(d)?;
        let mut out = Indicators::nan();
        for def in &INDICATORS {
            if let Some(Some(v)) = m.get(def.id) {
                (def.set)(&mut out, *v);
            }
        }
        Ok(out)
    }
}

/// Indicators from a signal of whole revolutions (`samples_per_rev` each) of a
/// gear with `teeth` teeth, harmonics up to `harmonics`.
pub fn indicators(x: &[f64], samples_per_rev: usize, teeth: usize, harmonics: usize) -> Indicators {
    let moments = residual_moments(x, samples_per_rev, teeth, harmonics);
    indicators_with(x, samples_per_rev, teeth, harmonics, &moments)
}

/// As [`indicators`], with the residual moments of each revolution
/// ([`residual_moments`] of the same arguments) already computed.
pub fn indicators_with(
    x: &[f64],
    samples_per_rev: usize,
    teeth: usize,
    harmonics: usize,
    moments: &[ResidualMoments],
) -> Indicators {
    let y = tsa(x, samples_per_rev);
    let n = y.len();
    let h_max = harmonics.min(n / 2 / teeth.max(1));
    let is_mesh = |k: usize| k > 0 && k.is_multiple_of(teeth) && k / teeth <= h_max;
    let is_shaft = |k: usize| k <= 2; // shaft order 1, 2 and mean
    // One revolution of TSA: bin k is shaft order k, so masking bins removes orders.
    let mut buf = y.clone();
    let spec = rfft(&mut buf);
    let amp = |k: usize| {
        if k < spec.len() {
            2.0 * spec[k].norm() / n as f64
        } else {
            0.0
        }
    };
    let regular = mask_bins(&y, |k| !(is_mesh(k) || is_shaft(k)));
    let difference = difference_of(&y, teeth, harmonics);
    let pp = y.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - y.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let mesh_sum: f64 = (1..=h_max).map(|h| amp(h * teeth)).sum();
    // NA4: residual of each revolution against the running mean variance of
    // the revolutions so far; the value is that of the last revolution.
    let mut baseline = Na4Baseline::default();
    let na4 = moments
        .iter()
        .map(|m| baseline.push(*m))
        .last()
        .unwrap_or(f64::NAN);
    // NB4: envelope of the band mesh ± 1 shaft orders... use the band (z−3 .. z+3) orders.
    let band = mask_bins(&y, |k| {
        k + MESH_BAND_ORDERS < teeth || k > teeth + MESH_BAND_ORDERS
    });
    let env = envelope(&band);
    let env_m = env.iter().sum::<f64>() / n as f64;
    let env_d: Vec<f64> = env.iter().map(|v| v - env_m).collect();
    let nb4 = kurtosis(&env_d);
    let r = rms(&y);
    let peak = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let (sl, su) = (amp(teeth - 1), amp(teeth + 1));
    Indicators {
        rms: r,
        peak,
        crest_factor: peak / r.max(1e-300),
        kurtosis: kurtosis(&y),
        fm0: pp / mesh_sum.max(1e-300),
        fm4: kurtosis(&difference),
        m6a: moment_ratio(&difference, 6),
        m8a: moment_ratio(&difference, 8),
        na4,
        nb4,
        energy_ratio: rms(&difference) / rms(&regular).max(1e-300),
        sideband_level_factor: (sl + su) / r.max(1e-300),
        sideband_index: 0.5 * (sl + su),
    }
}

/// Difference signal of a TSA `y` (one revolution; Stewart 1977, McFadden
/// 1987): shaft orders 0–2, the mesh harmonics up to `harmonics` and their
/// first sidebands removed.
fn difference_of(y: &[f64], teeth: usize, harmonics: usize) -> Vec<f64> {
    let h_max = harmonics.min(y.len() / 2 / teeth.max(1));
    let is_mesh = |k: usize| k > 0 && k.is_multiple_of(teeth) && k / teeth <= h_max;
    mask_bins(y, |k| {
        k <= 2 || is_mesh(k) || is_mesh(k + 1) || (k >= 1 && is_mesh(k - 1))
    })
}

/// The residual and difference signals of a TSA `y` of one revolution (the
/// signals FM4/NA4 and M6A/M8A are moments of; Stewart 1977, McFadden 1987).
pub fn residual_and_difference(y: &[f64], teeth: usize, harmonics: usize) -> (Vec<f64>, Vec<f64>) {
    (
        residual_of(y, teeth, harmonics),
        difference_of(y, teeth, harmonics),
    )
}

/// Residual signal of one revolution: the TSA-like record with the shaft
/// orders 0–2 and the mesh harmonics up to `harmonics` removed.
fn residual_of(seg: &[f64], teeth: usize, harmonics: usize) -> Vec<f64> {
    let n = seg.len();
    let h_max = harmonics.min(n / 2 / teeth.max(1));
    mask_bins(seg, |k| {
        k <= 2 || (k > 0 && k.is_multiple_of(teeth) && k / teeth <= h_max)
    })
}

/// Fourth central moment and variance of the residual of each revolution
/// (`samples_per_rev` samples each) — the records of NA4.
pub fn residual_moments(
    x: &[f64],
    samples_per_rev: usize,
    teeth: usize,
    harmonics: usize,
) -> Vec<ResidualMoments> {
    x.chunks_exact(samples_per_rev.max(1))
        .map(|seg| {
            let r = residual_of(seg, teeth, harmonics);
            let n = r.len() as f64;
            let m = r.iter().sum::<f64>() / n;
            ResidualMoments {
                m4: r.iter().map(|v| (v - m).powi(4)).sum::<f64>() / n,
                variance: r.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n,
            }
        })
        .collect()
}

/// Moments of one residual record.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ResidualMoments {
    pub m4: f64,
    pub variance: f64,
}

/// The running baseline of NA4 (Zakrajsek, Townsend & Decker, NASA TM-105950,
/// 1993): `NA4_M = m4_M / [(1/M) Σ_{j=1..M} var_j]²`, the fourth moment of the
/// current residual record over the squared mean variance of all records so
/// far, so that a fault developing over the records keeps raising it instead
/// of normalising itself away. Records can come from one run (revolutions) or
/// from successive runs (a healthy run, then a faulty one).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Na4Baseline {
    pub records: usize,
    pub variance_sum: f64,
}

impl Na4Baseline {
    /// Add a record; its NA4 against the updated baseline.
    pub fn push(&mut self, m: ResidualMoments) -> f64 {
        self.records += 1;
        self.variance_sum += m.variance;
        m.m4 / self.mean_variance().powi(2).max(1e-300)
    }

    pub fn mean_variance(&self) -> f64 {
        self.variance_sum / self.records.max(1) as f64
    }

    /// NA4* (Decker, Handschuh & Zakrajsek 1994): a record against a fixed
    /// (healthy) baseline, without adding it.
    pub fn na4_star(&self, m: ResidualMoments) -> f64 {
        m.m4 / self.mean_variance().powi(2).max(1e-300)
    }
}

/// A located spectral line.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Line {
    /// Mesh harmonic k.
    pub harmonic: i32,
    /// Sideband order j (0 = the mesh harmonic itself).
    pub order: i32,
    pub expected_hz: f64,
    pub found_hz: f64,
    pub amplitude: f64,
}

/// Sideband analysis around the mesh harmonics.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Sidebands {
    pub mesh_frequency_hz: f64,
    pub rotation_frequency_hz: f64,
    pub lines: Vec<Line>,
    /// Mean spacing between neighbouring lines that stand out of the spectrum
    /// (> 10× its median), Hz; NaN when fewer than two stand out.
    pub measured_spacing_hz: f64,
    /// Sum of sideband amplitudes (orders ±1..±J) around each harmonic over the harmonic's amplitude.
    pub sideband_ratio: Vec<f64>,
}

/// Locate `k f_m + j f_r` for k = 1..=`harmonics`, |j| ≤ `orders`.
pub fn sidebands(s: &Spectrum, fm: f64, fr: f64, harmonics: i32, orders: i32) -> Sidebands {
    let tol = (0.25 * fr).max(s.resolution_hz);
    // A line stands out when it exceeds 10× the median amplitude of the spectrum
    // and is a peak inside its search window: only such lines measure the spacing
    // (an absent sideband's "peak" is noise or a neighbour's leakage at the window edge).
    let mut sorted: Vec<f64> = s.amplitude.clone();
    sorted.sort_by(f64::total_cmp);
    let floor = 10.0 * sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let mut lines = Vec::new();
    let mut ratio = Vec::new();
    let mut spacings = Vec::new();
    for k in 1..=harmonics {
        let mut sum = 0.0;
        let mut carrier = 0.0;
        let mut prev: Option<(i32, f64)> = None;
        for j in -orders..=orders {
            let f = k as f64 * fm + j as f64 * fr;
            if f <= 0.0 || f >= *s.freq_hz.last().unwrap_or(&0.0) {
                continue;
            }
            let (ff, a) = s.peak_near(f, tol);
            if j == 0 {
                carrier = a;
            } else {
                sum += a;
            }
            if a > floor && (ff - f).abs() < tol - 1.5 * s.resolution_hz {
                if let Some((pj, pf)) = prev {
                    spacings.push((ff - pf) / (j - pj) as f64);
                }
                prev = Some((j, ff));
            }
            lines.push(Line {
                harmonic: k,
                order: j,
                expected_hz: f,
                found_hz: ff,
                amplitude: a,
            });
        }
        ratio.push(sum / carrier.max(1e-300));
    }
    let spacing = if spacings.is_empty() {
        f64::NAN
    } else {
        spacings.iter().sum::<f64>() / spacings.len() as f64
    };
    Sidebands {
        mesh_frequency_hz: fm,
        rotation_frequency_hz: fr,
        lines,
        measured_spacing_hz: spacing,
        sideband_ratio: ratio,
    }
}

#[cfg(test)]
mod tests {
    /// Lengths worked by hand: 37 (prime) → 36 = 2²·3²; 13 is a butterfly;
    /// 169 = 13² has two → 168 = 2³·3·7; 1 000 003 (prime): 1 000 002 =
    /// 2·3·166 667 and 1 000 001 = 101·9901 are not → 10⁶ = 2⁶·5⁶; for
    /// 2 099 491 = 317·6623 (the 998 MB record) the bound and the factors.
    #[test]
    fn fast_lengths_drop_only_what_the_planner_cannot_factor() {
        for (n, m) in [
            (37, 36),
            (13, 13),
            (26, 26),
            (169, 168),
            (1_000_003, 1_000_000),
            (1, 1),
            (0, 1),
        ] {
            assert_eq!(super::fast_fft_len_at_most(n), m, "{n}");
        }
        let m = super::fast_fft_len_at_most(2_099_491);
        assert!(m <= 2_099_491 && m as f64 > 0.997 * 2_099_491.0, "{m}");
        let mut r = m;
        for p in [2, 3, 5, 7, 11] {
            while r.is_multiple_of(p) {
                r /= p;
            }
        }
        assert!(r <= 31, "{m}: {r} left");
    }
}
