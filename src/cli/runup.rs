//! `gearscope runup`: a speed ramp during the record (run-up or coast-down),
//! with a simulated tachometer, order-tracked; the record as CSV for
//! `gearscope analyze --tach`.

use super::table::{Fixed, Sci, write_table};
use super::*;
use gearscope::runup::{self, RunUp};

#[derive(Debug, Args)]
pub(crate) struct RunUpArgs {
    #[command(flatten)]
    pub report: Report,
    /// Pinion speed at the start and at the end of the ramp, rpm: `A:B`
    /// (B < A: a coast-down).
    #[arg(
        long,
        value_name = "A:B",
        required_unless_present = "profile",
        conflicts_with = "profile"
    )]
    pub rpm: Option<String>,
    /// Instead of a ramp, a table of time/speed points, linear between them:
    /// `T:RPM,T:RPM,...` (times in s from 0, increasing; pinion rpm).
    #[arg(long, value_name = "T:RPM,...")]
    pub profile: Option<String>,
    /// Duration of the ramp, s (with --rpm).
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
    /// Time held at the first speed before the ramp (the start's transient
    /// dies out there), s.
    #[arg(long = "hold-s", default_value_t = 0.05)]
    pub hold_s: f64,
    /// Pinion torque, N·m; default: the run file's torque.
    #[arg(
        long = "torque-nm",
        allow_negative_numbers = true,
        conflicts_with = "torque_profile"
    )]
    pub torque_nm: Option<f64>,
    /// The pinion torque over time instead: `T:NM,T:NM,...` (times in s
    /// from 0, increasing; N·m above 0), linear between the points.
    #[arg(long = "torque-profile", value_name = "T:NM,...")]
    pub torque_profile: Option<String>,
    /// Simulate the faulty condition (default: the healthy pair).
    #[arg(long)]
    pub faulty: bool,
    /// Tachometer pulses per pinion revolution.
    #[arg(long = "tach-ppr", default_value_t = 1)]
    pub tach_ppr: u32,
    /// Write the record as CSV: time_s, speed_rpm, acceleration_m_s2, dte_um,
    /// tach (for `gearscope analyze F.csv --column acceleration_m_s2 --tach tach`).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write the run-up as a Rerun recording (the Campbell diagram with the
    /// mesh orders and the linear natural frequency, the order-tracked
    /// spectrum, the guide); needs the `viz` feature.
    #[arg(long, value_name = "F.rrd")]
    pub out: Option<PathBuf>,
}

pub(crate) fn cmd_runup(a: RunUpArgs) -> Result<()> {
    let mut case = load(&a.report.source)?;
    if let Some(t) = a.torque_nm {
        case.operating.pinion_torque_nm = t;
    }
    let points = match (&a.rpm, &a.profile) {
        (_, Some(t)) => runup::table_points(t),
        (Some(r), None) => runup::ramp_points(r, a.seconds, a.hold_s),
        (None, None) => runup::table_points(""),
    }
    .map_err(|e| UsageError(e.to_string()))?;
    let torque = a
        .torque_profile
        .as_deref()
        .map(|t| runup::table_points_of(t, "--torque-profile"))
        .transpose()
        .map_err(|e| UsageError(e.to_string()))?;
    for p in a.csv.iter().chain(&a.out) {
        gearscope::io::check_writable_target(p)?;
    }
    #[cfg(not(feature = "viz"))]
    if a.out.is_some() {
        return Err(no_viz("write the run-up's recording (--out)"));
    }
    // The work of a run at the fastest speed recording the whole profile
    // (its settling counted too: the upper side).
    let mut probe = case.clone();
    let fastest = points.iter().map(|p| p.1).fold(0.0, f64::max);
    let duration = points.last().map_or(0.0, |p| p.0);
    probe.operating.pinion_speed_rad_s = gearscope::config::rad_s_from_rpm(fastest);
    probe.dynamics.record_revolutions = Some((duration * fastest / 60.0).ceil().max(1.0) as u32);
    let mut estimate = gearscope::budget::run(&probe);
    // The recorded span is the profile's: say so in the keys a refusal names.
    for part in &mut estimate.parts {
        if part.keys.contains("record_revolutions") {
            part.keys = format!(
                "the profile: {duration} s up to {fastest} rpm (--seconds, --rpm or --profile); {}",
                part.keys.replace(
                    &format!(
                        "dynamics.record_revolutions = {}",
                        probe.dynamics.record_revolutions.unwrap_or(0)
                    ),
                    "its revolutions"
                )
            );
        }
    }
    within_budget("runup", &estimate)?;
    let r = runup::run_up(&case, &points, torque.as_deref(), a.faulty, a.tach_ppr)?;
    if a.report.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print!("{}", markdown(&r));
    }
    write_and_tell(a.csv.as_ref(), a.report.json, |p| write_runup_csv(p, &r))?;
    #[cfg(feature = "viz")]
    write_and_tell(a.out.as_ref(), a.report.json, |p| {
        gearscope::viz::record_runup(
            &r,
            case.pair.gears[0].teeth,
            &gearscope::viz::Sink::File(p.clone()),
        )
    })?;
    Ok(())
}

/// The run-up's figures in words and a table.
fn markdown(r: &RunUp) -> String {
    let first = r.profile_rpm.first().map_or(0.0, |p| p.1);
    let last = r.profile_rpm.last().map_or(0.0, |p| p.1);
    let dur = r.profile_rpm.last().map_or(0.0, |p| p.0);
    format!(
        "run-up ({}): {first:.0} → {last:.0} rpm over {dur:.3} s, {:.0} samples/s, tachometer {} pulse(s) per pinion revolution\n\n\
         | figure | value |\n|---|---|\n\
         | max DTE (µm) | {:.2} |\n\
         | max acceleration (m/s²) | {:.0} |\n\
         | mean speed from the tachometer (rpm) | {:.1} |\n\
         | share of the TSA's energy at the mesh orders, order-tracked | {:.4} |\n\
         | the same resampled at the mean speed, no tachometer | {:.4} |\n\
         | linear natural frequency at the loaded mean stiffness (Hz) | {:.0} |\n\n\
         computed in {:.2} s\n",
        r.condition,
        r.sample_rate_hz,
        r.tach_pulses_per_rev,
        r.max_dte_m * 1e6,
        r.max_acceleration_m_s2,
        r.tracked_mean_rpm,
        r.mesh_order_share_tracked,
        r.mesh_order_share_untracked,
        r.natural_frequency_hz,
        r.seconds
    )
}

/// One row per sample: time, nominal speed, acceleration, DTE (µm), tachometer.
fn write_runup_csv(path: &Path, r: &RunUp) -> Result<()> {
    gearscope::io::write_atomic(path, |w| {
        let header =
            ["time_s", "speed_rpm", "acceleration_m_s2", "dte_um", "tach"].map(String::from);
        let rows = (0..r.time_s.len()).map(|i| {
            vec![
                Sci::<9>(r.time_s[i]).to_string(),
                Fixed::<3>(r.speed_rpm[i]).to_string(),
                Sci::<6>(r.acceleration_m_s2[i]).to_string(),
                Fixed::<5>(r.dte_m[i] * 1e6).to_string(),
                Fixed::<6>(r.tach[i]).to_string(),
            ]
        });
        write_table(w, header, rows)
    })?;
    Ok(())
}
