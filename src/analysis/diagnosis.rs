//! One signal diagnosed: angular resampling to whole revolutions, spectra,
//! envelope, cepstrum, mesh sidebands and indicators ([`diagnose`]), each
//! condition's acceleration analysed against both shafts, and NA4 carried
//! across the runs.

use super::{Condition, Detail, ShaftAnalysis};
use crate::config::Case;
use crate::dynamics::Response;
use crate::gear::Member;
use crate::gear::fault::FaultMap;
use crate::signal::{self, Indicators, Sidebands, Spectrum, Window};

/// Diagnostics of one signal: what `run` computes for each condition and what
/// `analyze` computes for a user's own measurement.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Diagnosis {
    pub sample_rate_hz: f64,
    /// Samples per revolution after angular resampling (whole revolutions are analysed).
    pub samples_per_revolution: usize,
    pub revolutions: usize,
    pub mesh_frequency_hz: f64,
    pub rotation_frequency_hz: f64,
    #[serde(skip)]
    pub spectrum: Spectrum,
    #[serde(skip)]
    pub envelope_spectrum: Spectrum,
    #[serde(skip)]
    pub cepstrum: (Vec<f64>, Vec<f64>),
    /// Cepstrum at the rahmonics k / f_r, k = 1..=5: (quefrency s, value).
    pub rahmonics: Vec<(f64, f64)>,
    pub sidebands: Sidebands,
    pub indicators: Indicators,
    /// Residual moments per revolution (the NA4 records).
    pub residual_moments: Vec<signal::ResidualMoments>,
}

/// Resample `x` (rate `fs`) to a whole number of samples per revolution of a
/// shaft turning at `fr` by linear interpolation (angular resampling at constant
/// speed), and cut it to whole revolutions. Returns (signal, new rate, samples per revolution).
pub fn resample_to_revolutions(x: &[f64], fs: f64, fr: f64) -> (Vec<f64>, f64, usize) {
    let spr_f = fs / fr;
    let spr = spr_f.round().max(8.0) as usize;
    let fs2 = spr as f64 * fr;
    let y: Vec<f64> = if (spr_f - spr as f64).abs() < 1e-9 {
        x.to_vec()
    } else {
        let n2 = ((x.len() - 1) as f64 * fs2 / fs).floor() as usize + 1;
        (0..n2)
            .map(|i| {
                let pos = i as f64 * fs / fs2;
                let k = (pos.floor() as usize).min(x.len() - 2);
                let w = pos - k as f64;
                x[k] * (1.0 - w) + x[k + 1] * w
            })
            .collect()
    };
    let revs = y.len() / spr;
    (y[..revs * spr].to_vec(), fs2, spr)
}

fn empty_spectrum() -> Spectrum {
    Spectrum {
        freq_hz: Vec::new(),
        amplitude: Vec::new(),
        resolution_hz: f64::NAN,
    }
}

/// Spectrum, envelope spectrum, cepstrum, mesh sidebands and condition indicators
/// of a signal sampled at `fs` from a gear of `teeth` teeth turning at `fr`.
pub fn diagnose(x: &[f64], fs: f64, fr: f64, teeth: usize, window: Window) -> Diagnosis {
    diagnose_with(x, fs, fr, teeth, window, Detail::Full)
}

/// As [`diagnose`], computing only what `detail` asks for.
pub fn diagnose_with(
    x: &[f64],
    fs: f64,
    fr: f64,
    teeth: usize,
    window: Window,
    detail: Detail,
) -> Diagnosis {
    let (y, fs, spr) = resample_to_revolutions(x, fs, fr);
    let fm = teeth as f64 * fr;
    let spectrum = signal::amplitude_spectrum(&y, fs, window);
    let (envelope_spectrum, cepstrum) = match detail {
        Detail::Full => {
            let half = (signal::MESH_BAND_ORDERS as f64 + 0.5) * fr;
            let band = signal::bandpass(&y, fs, fm - half, fm + half);
            (
                signal::amplitude_spectrum(&signal::envelope(&band), fs, window),
                signal::cepstrum(&y, fs),
            )
        }
        Detail::Figures => (empty_spectrum(), (Vec::new(), Vec::new())),
    };
    let rahmonics = (1..=5)
        .filter_map(|k| {
            let q = k as f64 / fr;
            let i = (q * fs).round() as usize;
            cepstrum.1.get(i).map(|v| (q, *v))
        })
        .collect();
    let residual_moments = signal::residual_moments(&y, spr, teeth, signal::MESH_HARMONICS);
    Diagnosis {
        sample_rate_hz: fs,
        samples_per_revolution: spr,
        revolutions: y.len() / spr,
        mesh_frequency_hz: fm,
        rotation_frequency_hz: fr,
        sidebands: signal::sidebands(
            &spectrum,
            fm,
            fr,
            signal::MESH_HARMONICS as i32,
            signal::MESH_BAND_ORDERS as i32,
        ),
        indicators: signal::indicators_with(
            &y,
            spr,
            teeth,
            signal::MESH_HARMONICS,
            &residual_moments,
        ),
        residual_moments,
        spectrum,
        envelope_spectrum,
        cepstrum,
        rahmonics,
    }
}

/// Rotation frequency of `shaft`, Hz: the pinion's `Ω / 2π`, the gear's
/// `Ω z1 / (2π z2)` (the mesh frequency `z1 f_r1 = z2 f_r2`).
pub fn shaft_frequency_hz(case: &Case, shaft: Member) -> f64 {
    let fr = case.operating.pinion_speed_rad_s / (2.0 * std::f64::consts::PI);
    match shaft {
        Member::Pinion => fr,
        Member::Gear => {
            fr * f64::from(case.pair.gears[0].teeth) / f64::from(case.pair.gears[1].teeth)
        }
    }
}

/// The order the conditions of `case` analyse the shafts in: the first
/// fault's shaft first ([`FaultMap::shafts`]).
pub fn shaft_order(case: &Case) -> [Member; 2] {
    FaultMap::new(&case.faults).shafts()
}

fn shaft_analysis(shaft: Member, teeth: u32, d: &Diagnosis, r: &Response) -> ShaftAnalysis {
    let fr = d.rotation_frequency_hz;
    ShaftAnalysis {
        shaft,
        teeth,
        rotation_frequency_hz: fr,
        revolutions: d.revolutions,
        sidebands: d.sidebands.clone(),
        indicators: d.indicators,
        impulse_spacing_s: r.impulse_spacing_over(1.0 / fr),
        residual_moments: d.residual_moments.clone(),
        na4_trend: Vec::new(),
        na4_star: f64::NAN,
    }
}

pub(super) fn analyse(label: &'static str, r: Response, case: &Case, detail: Detail) -> Condition {
    let fs = r.sample_rate_hz();
    let order = shaft_order(case);
    let teeth = order.map(|m| case.pair.gears[m.index()].teeth);
    let on_shaft = |k: usize, detail| {
        diagnose_with(
            &r.acceleration_m_s2,
            fs,
            shaft_frequency_hz(case, order[k]),
            teeth[k] as usize,
            Window::Hann,
            detail,
        )
    };
    let d = on_shaft(0, detail);
    // The other shaft: its figures only (the spectra shown are the first's).
    let other = on_shaft(1, Detail::Figures);
    let shafts = vec![
        shaft_analysis(order[0], teeth[0], &d, &r),
        shaft_analysis(order[1], teeth[1], &other, &r),
    ];
    let full = detail == Detail::Full;
    let spectrum_dte = if full {
        signal::amplitude_spectrum(&r.dte_m, fs, Window::Hann)
    } else {
        empty_spectrum()
    };
    let spectrum_bearing = r
        .bearing
        .as_ref()
        .filter(|_| full)
        .map(|b| signal::amplitude_spectrum(&b.acceleration_m_s2, fs, Window::Hann));
    let impulse_spacing_s = shafts[0].impulse_spacing_s;
    Condition {
        label,
        peaks: r.peaks(),
        response: r,
        spectrum_dte,
        spectrum_acc: d.spectrum,
        spectrum_bearing,
        envelope_spectrum: d.envelope_spectrum,
        cepstrum: d.cepstrum,
        sidebands: d.sidebands,
        indicators: d.indicators,
        impulse_spacing_s,
        residual_moments: d.residual_moments,
        na4_trend: Vec::new(),
        na4_star: f64::NAN,
        shafts,
        validity: Vec::new(),
    }
}

/// Fill the running-baseline NA4 trend and NA4* of conditions in run order:
/// the baseline accumulates over every revolution of every condition so far;
/// NA4* is against the first condition (the healthy run).
/// Each shaft's analysis ([`Condition::shafts`]) is carried the same way,
/// shaft by shaft.
pub fn na4_across_runs(conds: &mut [&mut Condition]) {
    /// The trend and NA4* of records in run order.
    fn carried(records: &[&[signal::ResidualMoments]]) -> Vec<(Vec<f64>, f64)> {
        let mut running = signal::Na4Baseline::default();
        let mut healthy = signal::Na4Baseline::default();
        for m in records.first().copied().unwrap_or_default() {
            healthy.push(*m);
        }
        records
            .iter()
            .map(|rs| {
                let trend = rs.iter().map(|m| running.push(*m)).collect();
                let star = rs.last().map_or(f64::NAN, |m| healthy.na4_star(*m));
                (trend, star)
            })
            .collect()
    }
    let records: Vec<&[signal::ResidualMoments]> =
        conds.iter().map(|c| &c.residual_moments[..]).collect();
    let out = carried(&records);
    for (c, (trend, star)) in conds.iter_mut().zip(out) {
        c.na4_trend = trend;
        c.na4_star = star;
    }
    let shafts = conds.first().map_or(0, |c| c.shafts.len());
    for k in 0..shafts {
        let records: Vec<&[signal::ResidualMoments]> = conds
            .iter()
            .map(|c| c.shafts.get(k).map_or(&[][..], |s| &s.residual_moments[..]))
            .collect();
        let out = carried(&records);
        for (c, (trend, star)) in conds.iter_mut().zip(out) {
            if let Some(s) = c.shafts.get_mut(k) {
                s.na4_trend = trend;
                s.na4_star = star;
            }
        }
    }
}
