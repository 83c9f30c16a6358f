//! `gearscope response`: the frequency response of the nonlinear mesh by
//! continuation over speed, up and down, for one or several torques.

use super::table::{Fixed, Sci, write_table};
use super::*;
use gearscope::response::{self, Curve, Direction};

#[derive(Debug, Clone, Copy, Default, clap::ValueEnum)]
pub(crate) enum DirectionArg {
    /// Increasing speed.
    Up,
    /// Decreasing speed.
    Down,
    /// Both, each branch continued on its own (default).
    #[default]
    Both,
}

#[derive(Debug, Args)]
pub(crate) struct ResponseArgs {
    #[command(flatten)]
    pub report: Report,
    /// Pinion speeds, rpm: `A:B` or `A:B:N` (N evenly spaced points from A to B, 25 if not given).
    #[arg(long, value_name = "A:B[:N]")]
    pub rpm: String,
    /// Pinion torque(s) in N·m (a comma list; the torques run in parallel);
    /// default: the run file's torque.
    #[arg(long = "torque-nm", value_delimiter = ',', num_args = 1.., allow_negative_numbers = true)]
    pub torque_nm: Vec<f64>,
    /// Sweep direction: each point starts from the previous point's final state.
    #[arg(long, value_enum, default_value_t)]
    pub direction: DirectionArg,
    /// Sweep the faulty condition (default: the healthy pair).
    #[arg(long)]
    pub faulty: bool,
    /// Write every point as CSV (DTE in µm).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write the response as a Rerun recording (RMS DTE and dynamic factor
    /// against the mesh frequency, up and down, contact loss marked, the
    /// linear resonances, the guide); needs the `viz` feature.
    #[arg(long, value_name = "F.rrd")]
    pub out: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub(crate) fn cmd_response(a: ResponseArgs) -> Result<()> {
    let case = load(&a.report.source)?;
    let speeds = response::parse_speeds(&a.rpm).map_err(|e| UsageError(e.to_string()))?;
    for p in a.csv.iter().chain(&a.out) {
        gearscope::io::check_writable_target(p)?;
    }
    #[cfg(not(feature = "viz"))]
    if a.out.is_some() {
        return Err(no_viz("write the response's recording (--out)"));
    }
    let torques = if a.torque_nm.is_empty() {
        vec![case.operating.pinion_torque_nm]
    } else {
        a.torque_nm.clone()
    };
    let direction = match a.direction {
        DirectionArg::Up => Direction::Up,
        DirectionArg::Down => Direction::Down,
        DirectionArg::Both => Direction::Both,
    };
    let branches = direction.branches().len();
    let base = &case;
    let probes = torques.iter().flat_map(|&t| {
        speeds
            .iter()
            .flat_map(move |&r| std::iter::repeat_n(r, branches))
            .map(move |r| response::point_case(base, t, r))
    });
    let points = torques.len() * speeds.len() * branches;
    let threads = rayon::current_num_threads().min(torques.len() * branches);
    within_budget(
        "response",
        &gearscope::budget::sweep(probes, points, 1, torques.len(), threads, torques.len()),
    )?;
    let bar = if a.quiet || a.report.json {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(points as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} points {elapsed_precise} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let t0 = std::time::Instant::now();
    let curves =
        response::frequency_response(&case, &torques, &speeds, direction, a.faulty, &|| {
            bar.inc(1)
        })?;
    bar.finish_and_clear();
    if a.report.json {
        println!("{}", serde_json::to_string_pretty(&curves)?);
    } else {
        print!("{}", response::markdown(&curves));
        println!(
            "\n{points} points in {:.1} s ({:.3} s per point on {threads} threads)",
            t0.elapsed().as_secs_f64(),
            t0.elapsed().as_secs_f64() * threads as f64 / points.max(1) as f64
        );
    }
    write_and_tell(a.csv.as_ref(), a.report.json, |p| {
        write_response_csv(p, &curves)
    })?;
    #[cfg(feature = "viz")]
    write_and_tell(a.out.as_ref(), a.report.json, |p| {
        gearscope::viz::record_response(
            &curves,
            case.pair.gears[0].teeth,
            &gearscope::viz::Sink::File(p.clone()),
        )
    })?;
    Ok(())
}

/// One row per point: torque, branch, speed, mesh frequency, the DTE figures
/// (µm), the dynamic factor, the contact-loss fraction, settling.
pub(crate) fn write_response_csv(path: &Path, curves: &[Curve]) -> Result<()> {
    gearscope::io::write_atomic(path, |w| {
        let header = [
            "torque_nm",
            "condition",
            "branch",
            "rpm",
            "mesh_frequency_hz",
            "dte_mean_um",
            "dte_rms_um",
            "dte_peak_um",
            "dte_min_um",
            "dynamic_factor",
            "contact_loss_fraction",
            "settled",
            "settle_revolutions",
            "steps_per_mesh",
            "linear_natural_frequency_hz",
        ]
        .map(String::from);
        let rows = curves.iter().flat_map(|c| {
            c.points.iter().map(move |p| {
                vec![
                    Sci::<6>(c.torque_nm).to_string(),
                    c.condition.to_string(),
                    p.branch.name().to_string(),
                    Fixed::<3>(p.rpm).to_string(),
                    Fixed::<3>(p.mesh_frequency_hz).to_string(),
                    Fixed::<5>(p.dte_mean_m * 1e6).to_string(),
                    Fixed::<5>(p.dte_rms_m * 1e6).to_string(),
                    Fixed::<5>(p.dte_peak_m * 1e6).to_string(),
                    Fixed::<5>(p.dte_min_m * 1e6).to_string(),
                    Fixed::<5>(p.dynamic_factor).to_string(),
                    Fixed::<5>(p.contact_loss_fraction).to_string(),
                    p.settled.to_string(),
                    Fixed::<2>(p.settle_revolutions).to_string(),
                    p.steps_per_mesh.to_string(),
                    Fixed::<2>(c.linear.natural_frequency_hz).to_string(),
                ]
            })
        });
        write_table(w, header, rows)
    })?;
    Ok(())
}
