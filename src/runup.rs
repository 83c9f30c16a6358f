//! The `runup` command's analysis: a speed that changes during the record
//! (a run-up, a coast-down, a table of time/speed points), simulated from
//! the static state at the first speed ([`crate::dynamics::simulate_profile`]),
//! with the tachometer a test rig records beside the vibration, and the
//! order tracking of that record by the measured-signal pipeline
//! ([`crate::measured::analyze`] with the simulated tachometer, as
//! `gearscope analyze --tach` does on the written CSV).
//!
//! **Order tracking** (computed order tracking, Fyfe & Munck, MSSP 11
//! (1997) 187–205): resampled at constant shaft angle between the
//! tachometer's pulses, a signal locked to the rotation (the mesh at order
//! z1) stays at its order however the speed changes; resampled at constant
//! time, a ±10 % change smears it over ±0.1 z1 orders. The check of the
//! command is that share: the energy of the time-synchronous average at the
//! mesh orders (every multiple of z1) over its whole energy, tracked and not.

use crate::analysis::{Prepared, RunOptions, prepare};
use crate::config::{Case, rad_s_from_rpm, rpm_from_rad_s};
use crate::dynamics::{DynamicsError, SpeedProfile};
use crate::measured::{self, MeasuredError, SpeedMode};

/// What can go wrong in a run-up.
#[derive(Debug, thiserror::Error)]
pub enum RunUpError {
    #[error(
        "{key} = {value}: a profile needs times from 0 s increasing and values above 0 (rpm, N·m)"
    )]
    Profile { key: &'static str, value: String },
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    #[error("order tracking of the run-up: {0}")]
    Tracking(#[from] MeasuredError),
}

/// A simulated run-up and its order tracking.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunUp {
    pub condition: &'static str,
    /// The profile's points: (time s, pinion speed rpm).
    pub profile_rpm: Vec<(f64, f64)>,
    pub sample_rate_hz: f64,
    pub tach_pulses_per_rev: u32,
    #[serde(skip)]
    pub time_s: Vec<f64>,
    /// The nominal pinion speed at each sample, rpm.
    #[serde(skip)]
    pub speed_rpm: Vec<f64>,
    /// Mesh acceleration along the line of action (the vibration), m/s².
    #[serde(skip)]
    pub acceleration_m_s2: Vec<f64>,
    #[serde(skip)]
    pub dte_m: Vec<f64>,
    /// The tachometer: `sin(n θ1)`, n pulses (rising zeros) per pinion revolution.
    #[serde(skip)]
    pub tach: Vec<f64>,
    pub max_dte_m: f64,
    pub max_acceleration_m_s2: f64,
    /// Mean speed over the tracked revolutions, rpm (from the tachometer).
    pub tracked_mean_rpm: f64,
    /// Share of the TSA's energy at the mesh orders, order-tracked and
    /// resampled at the mean speed without the tachometer.
    pub mesh_order_share_tracked: f64,
    pub mesh_order_share_untracked: f64,
    /// The linear natural frequency at the loaded mean mesh stiffness, Hz
    /// (where an order line crossing it resonates).
    pub natural_frequency_hz: f64,
    /// Its range over the mesh cycle (the tangent stiffness's least and
    /// largest), Hz: the resonance band.
    pub natural_frequency_range_hz: [f64; 2],
    /// The Campbell diagram of the acceleration.
    #[serde(skip)]
    pub campbell: Campbell,
    /// The order-tracked spectrum: orders of the pinion and amplitudes.
    #[serde(skip)]
    pub order_spectrum: (Vec<f64>, Vec<f64>),
    pub seconds: f64,
}

/// Short-time amplitude spectra of the time signal on a uniform grid of
/// pinion speeds (a Campbell or waterfall diagram: orders are lines through
/// the origin, a resonance a horizontal band where they cross it).
#[derive(Debug, Clone, Default)]
pub struct Campbell {
    /// Column centres, rpm (uniform).
    pub rpm: Vec<f64>,
    /// Row centres, Hz (uniform, from 0).
    pub freq_hz: Vec<f64>,
    /// `amplitude[column][row]`, in the signal's unit.
    pub amplitude: Vec<Vec<f64>>,
}

/// Columns of the Campbell diagram.
pub const CAMPBELL_COLUMNS: usize = 240;

/// The Campbell diagram of `x` (rate `fs`) under `profile` up to `f_max`:
/// Hann spectra of windows of `2^k` samples (about 40 Hz resolution,
/// Harris 1978 for the window), each column the window whose centre's speed
/// is nearest to the column's (where the speed passes a value twice, the
/// later window).
pub fn campbell(x: &[f64], fs: f64, profile: &SpeedProfile, f_max: f64) -> Campbell {
    use crate::signal::{Window, amplitude_spectrum};
    let win = ((fs / 40.0).log2().round().exp2() as usize).clamp(256, 1 << 16);
    if x.len() < win + 1 {
        return Campbell::default();
    }
    let hop = ((x.len() - win) / (4 * CAMPBELL_COLUMNS)).max(1);
    let centres: Vec<usize> = (0..=(x.len() - win) / hop).map(|i| i * hop).collect();
    let rpm_at = |s: usize| rpm_from_rad_s(profile.speed((s + win / 2) as f64 / fs));
    let speeds: Vec<f64> = centres.iter().map(|&s| rpm_at(s)).collect();
    let lo = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = speeds.iter().copied().fold(0.0, f64::max);
    let cols = if hi > lo { CAMPBELL_COLUMNS } else { 1 };
    let rpm: Vec<f64> = (0..cols)
        .map(|c| lo + (hi - lo) * (c as f64 + 0.5) / cols as f64)
        .collect();
    let mut freq_hz = Vec::new();
    let amplitude = rpm
        .iter()
        .map(|&r| {
            let k = (0..speeds.len())
                .rev()
                .min_by(|&a, &b| (speeds[a] - r).abs().total_cmp(&(speeds[b] - r).abs()))
                .unwrap_or(0);
            let sp = amplitude_spectrum(&x[centres[k]..centres[k] + win], fs, Window::Hann);
            let rows = sp.freq_hz.partition_point(|&f| f <= f_max);
            if freq_hz.is_empty() {
                freq_hz = sp.freq_hz[..rows].to_vec();
            }
            sp.amplitude[..rows.min(freq_hz.len())].to_vec()
        })
        .collect();
    Campbell {
        rpm,
        freq_hz,
        amplitude,
    }
}

/// The profile of `points` (time s, rpm), or the error naming `key`.
pub fn profile_of(points: &[(f64, f64)], key: &'static str) -> Result<SpeedProfile, RunUpError> {
    let rad: Vec<(f64, f64)> = points
        .iter()
        .map(|&(t, rpm)| (t, rad_s_from_rpm(rpm)))
        .collect();
    SpeedProfile::new(rad).ok_or_else(|| RunUpError::Profile {
        key,
        value: format!("{points:?}"),
    })
}

/// Simulate `case` (its faulty condition if `faulty` and it has one) along
/// `points` (time s, pinion rpm), with the pinion torque following `torque`
/// (time s, N·m; `None`: the case's), and track the orders with a
/// tachometer of `pulses_per_rev` pulses per pinion revolution.
pub fn run_up(
    case: &Case,
    points: &[(f64, f64)],
    torque: Option<&[(f64, f64)]>,
    faulty: bool,
    pulses_per_rev: u32,
) -> Result<RunUp, RunUpError> {
    let t0 = std::time::Instant::now();
    let mut profile = profile_of(points, "--rpm")?;
    let mut case = case.clone();
    if let Some(tq) = torque {
        // The drivetrain at the first torque, the table as its multiple.
        let first = tq.first().map_or(0.0, |p| p.1);
        let bad = || RunUpError::Profile {
            key: "--torque-profile",
            value: format!("{tq:?}"),
        };
        if !(first > 0.0 && first.is_finite()) || tq.iter().any(|p| p.1 <= 0.0) {
            return Err(bad());
        }
        case.operating.pinion_torque_nm = first;
        profile = profile
            .with_torque(tq.iter().map(|&(t, v)| (t, v / first)).collect())
            .ok_or_else(bad)?;
    }
    let case = &case;
    let p: Prepared = prepare(
        case,
        &RunOptions {
            cache: None,
            recording: false,
        },
        &|_| {},
    );
    // The grid from the fastest speed: every mesh period keeps its steps.
    let mut drivetrain = p.drivetrain;
    drivetrain.pinion_speed_rad_s = profile.max_speed();
    let faulty = faulty && !case.faults.is_empty();
    let r = p.simulate_profile(&drivetrain, &p.solver, faulty, Some(&profile))?;
    let fs = 1.0 / r.dt_s;
    let n = f64::from(pulses_per_rev.max(1));
    let tach: Vec<f64> = r.pinion_angle_rad.iter().map(|a| (n * a).sin()).collect();
    let time_s: Vec<f64> = r.time_s.clone();
    let speed_rpm = time_s
        .iter()
        .map(|&t| rpm_from_rad_s(profile.speed(t)))
        .collect();
    let z1 = case.pair.gears[0].teeth as usize;
    let mean_rpm = {
        let rpms: Vec<f64> = points.iter().map(|p| p.1).collect();
        0.5 * (rpms.iter().copied().fold(f64::INFINITY, f64::min)
            + rpms.iter().copied().fold(0.0, f64::max))
    };
    let opts = |speed| measured::Options {
        teeth: z1,
        rpm: mean_rpm,
        stages: Vec::new(),
        window: crate::signal::Window::Hann,
        speed,
    };
    let x = &r.acceleration_m_s2;
    let tracked = measured::analyze(
        x,
        fs,
        &opts(SpeedMode::Tach(
            &tach,
            "tach",
            pulses_per_rev.max(1) as usize,
        )),
    )?;
    let plain = measured::analyze(x, fs, &opts(SpeedMode::Nominal))?;
    let linear = crate::analysis::linearise(&p, case);
    let natural_frequency_hz = linear.natural_frequency_hz;
    let fm_max = z1 as f64 * profile.max_speed() / (2.0 * std::f64::consts::PI);
    let f_max = (3.5 * fm_max)
        .max(1.15 * natural_frequency_hz)
        .min(0.45 * fs);
    let fr = tracked.diagnosis.rotation_frequency_hz;
    let sp = &tracked.diagnosis.spectrum;
    let keep = sp.freq_hz.partition_point(|&f| f <= 3.5 * z1 as f64 * fr);
    let order_spectrum = (
        sp.freq_hz[..keep].iter().map(|f| f / fr).collect(),
        sp.amplitude[..keep].to_vec(),
    );
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Ok(RunUp {
        condition: if faulty { "faulty" } else { "healthy" },
        profile_rpm: points.to_vec(),
        sample_rate_hz: fs,
        tach_pulses_per_rev: pulses_per_rev.max(1),
        max_dte_m: r.dte_m.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        max_acceleration_m_s2: max_abs(x),
        tracked_mean_rpm: tracked.speed.rpm,
        mesh_order_share_tracked: mesh_order_share(&tracked.tsa, z1),
        mesh_order_share_untracked: mesh_order_share(&plain.tsa, z1),
        natural_frequency_hz,
        natural_frequency_range_hz: linear.natural_frequency_range_hz,
        campbell: campbell(x, fs, &profile, f_max),
        order_spectrum,
        time_s,
        speed_rpm,
        acceleration_m_s2: r.acceleration_m_s2,
        dte_m: r.dte_m,
        tach,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Share of the energy of one revolution `x` (its mean removed) at the
/// orders that are multiples of `z1` (the mesh and its harmonics, up to
/// half the samples): `(2/N) Σ |X_m|² / Σ x²` by Parseval's theorem for a
/// real signal (each order below N/2 stands for itself and its mirror).
pub fn mesh_order_share(x: &[f64], z1: usize) -> f64 {
    use realfft::RealFftPlanner;
    let n = x.len();
    if n < 4 || z1 == 0 {
        return f64::NAN;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let total: f64 = buf.iter().map(|v| v * v).sum();
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut spec = fft.make_output_vec();
    if fft.process(&mut buf, &mut spec).is_err() {
        return f64::NAN;
    }
    let lines: f64 = (1..)
        .map(|h| h * z1)
        .take_while(|&m| 2 * m < n)
        .map(|m| spec[m].norm_sqr())
        .sum();
    2.0 * lines / n as f64 / total.max(1e-300)
}

/// A table `T:RPM,T:RPM,...` (time s from 0, pinion rpm) as profile points.
pub fn table_points(text: &str) -> Result<Vec<(f64, f64)>, RunUpError> {
    table_points_of(text, "--profile")
}

/// A table `T:V,T:V,...` (time s from 0 increasing, values above 0) for `key`.
pub fn table_points_of(text: &str, key: &'static str) -> Result<Vec<(f64, f64)>, RunUpError> {
    let bad = || RunUpError::Profile {
        key,
        value: text.to_string(),
    };
    let points = text
        .split(',')
        .map(|p| {
            let (t, r) = p.split_once(':').ok_or_else(bad)?;
            let t: f64 = t.trim().parse().map_err(|_| bad())?;
            let r: f64 = r.trim().parse().map_err(|_| bad())?;
            Ok((t, r))
        })
        .collect::<Result<Vec<_>, RunUpError>>()?;
    if points.len() < 2 || points.len() > 10_000 {
        return Err(bad());
    }
    profile_of(&points, key).map_err(|_| bad())?;
    Ok(points)
}

/// A ramp `A:B` over `seconds` after holding A for `hold_s`, as profile points.
pub fn ramp_points(rpm: &str, seconds: f64, hold_s: f64) -> Result<Vec<(f64, f64)>, RunUpError> {
    let bad = || RunUpError::Profile {
        key: "--rpm",
        value: rpm.to_string(),
    };
    let (a, b) = rpm.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
        return Err(bad());
    }
    if !(seconds > 0.0 && seconds.is_finite()) {
        return Err(RunUpError::Profile {
            key: "--seconds",
            value: seconds.to_string(),
        });
    }
    if !(hold_s >= 0.0 && hold_s.is_finite()) {
        return Err(RunUpError::Profile {
            key: "--hold-s",
            value: hold_s.to_string(),
        });
    }
    let mut p = vec![(0.0, a)];
    if hold_s > 0.0 {
        p.push((hold_s, a));
    }
    p.push((hold_s + seconds, b));
    Ok(p)
}
