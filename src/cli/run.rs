//! `gearscope run`: the whole job on one case, saved as a recording (or streamed), with its tables.

use super::table::{Fixed, Sci, write_rows, write_table};
use super::*;

#[derive(Debug, Args, Default)]
pub(crate) struct RunArgs {
    #[command(flatten)]
    pub source: Source,
    /// Output recording.
    #[arg(long, default_value = "gearscope.rrd")]
    pub out: PathBuf,
    /// Start a viewer (`rerun` on PATH) and stream to it instead of writing a file.
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
    /// Stream to a running viewer instead of writing a file (default: rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, num_args = 0..=1, value_name = "URL")]
    pub connect: Option<Option<String>>,
    /// Print nothing but errors: no progress, tables or warnings (for scripts).
    #[arg(long)]
    pub quiet: bool,
    /// Dashboard layout stored in the recording.
    #[arg(long, value_enum, default_value = "teach")]
    pub layout: LayoutArg,
    /// Open the recording on this view: its tab is selected (a part of its
    /// name, case-insensitive, e.g. "spectrogram", "mesh zone", "cepstrum").
    #[arg(long, value_name = "VIEW")]
    pub show: Option<String>,
    /// Also write CSV files (responses, spectra, Welch PSDs, indicators) into this folder (created if missing).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the headline figures as JSON.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Compute and print (and write --csv/--summary) without a recording;
    /// works in a build without the `viz` feature.
    #[arg(long, conflicts_with_all = ["spawn", "connect"])]
    pub no_recording: bool,
    /// Print the seconds each stage took (as `sweep` does): solids, mesh
    /// stiffness with the FE tables, gap tables, dynamics and analysis of
    /// each condition, animation frames, recording encode and write.
    #[arg(long)]
    pub timings: bool,
}

/// When each progress stage of a run began, in order (`--timings`).
#[derive(Default)]
pub(crate) struct Marks(std::sync::Mutex<Vec<(String, std::time::Instant)>>);

impl Marks {
    fn mark(&self, stage: &str) {
        let mut v = self.0.lock().unwrap_or_else(|p| p.into_inner());
        v.push((stage.to_string(), std::time::Instant::now()));
    }

    /// Wall seconds from the first mark named `from` to the next mark after
    /// it (or `end`).
    fn span(&self, from: &str, end: std::time::Instant) -> Option<f64> {
        let v = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let i = v.iter().position(|(n, _)| n == from)?;
        let stop = v.get(i + 1).map_or(end, |m| m.1);
        Some(stop.duration_since(v[i].1).as_secs_f64())
    }
}

/// The `--timings` table: the pipeline's own stage times (each condition's
/// on the thread that ran it: the two run at once), the FE tables inside the
/// mesh stiffness, and the wall spans of the views, the recording's encode
/// and the writes.
fn print_timings(
    result: &gearscope::analysis::RunResult,
    marks: &Marks,
    computed: std::time::Instant,
    write_s: f64,
    total_s: f64,
) {
    let mut rows: Vec<(String, f64)> = Vec::new();
    for &(name, t) in &result.stage_seconds {
        rows.push((name.to_string(), t));
        if let (true, Some(fe)) = (
            name.starts_with("mesh stiffness"),
            &result.stiffness.model.fe,
        ) {
            rows.push(("  of which FE tooth tables".into(), fe.seconds));
        }
    }
    if let Some(t) = marks.span("dynamics, spectra and indicators", computed) {
        rows.push(("both conditions at once (wall)".into(), t));
    }
    if let Some(t) = marks.span("animation frames", computed) {
        rows.push(("animation frames and spectrogram (wall)".into(), t));
    }
    if let Some(t) = marks.span("recording", computed) {
        rows.push(("recording: blueprint and encode (wall)".into(), t));
    }
    rows.push(("outputs written (wall)".into(), write_s));
    rows.push(("total (wall)".into(), total_s));
    let width = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    eprintln!("stage times (s):");
    for (name, t) in rows {
        let pad = width - name.chars().count();
        eprintln!("  {name}{} {t:7.3}", " ".repeat(pad));
    }
}

pub(crate) fn cmd_run(a: RunArgs) -> Result<()> {
    let case = load(&a.source)?;
    within_budget("run", &gearscope::budget::run(&case))?;
    let streaming = a.spawn || a.connect.is_some();
    if !streaming && !a.no_recording {
        gearscope::io::check_writable_target(&a.out)?;
    }
    if let Some(p) = &a.summary {
        gearscope::io::check_writable_target(p)?;
    }
    if let Some(d) = &a.csv {
        ensure_folder("--csv", d)?;
    }
    let t0 = std::time::Instant::now();
    // The recording, the summary and the CSV files are one set: written to
    // temporaries, renamed together after the last (all or nothing).
    let rrd = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let marks = Marks::default();
    let result = if a.no_recording {
        run_headless(&case, a.quiet, &marks)?
    } else {
        run_recording(&case, &a, rrd.clone(), &marks)?
    };
    let computed = std::time::Instant::now();
    let mut set = gearscope::io::OutputSet::default();
    if !streaming && !a.no_recording {
        let bytes = std::mem::take(&mut *rrd.lock().unwrap_or_else(|p| p.into_inner()));
        set.write_bytes(&a.out, &bytes)?;
    }
    if !a.quiet {
        println!("{}", gearscope::analysis::headline_table(&case, &result));
        println!("{}", gearscope::analysis::indicator_table(&result));
        for w in &result.warnings {
            super::warn(w);
        }
        if let Some(f) = &result.faulty {
            for s in &f.shafts {
                let shaft = s.shaft.name();
                // A figure the signal does not give is said in words, not as NaN.
                let impulse = s
                    .impulse_spacing_s
                    .filter(|t| t.is_finite())
                    .map_or("no repeating impulse".to_string(), |t| {
                        format!("impulse spacing {t:.5} s")
                    });
                let spacing = s.sidebands.measured_spacing_hz;
                let sidebands = match spacing.is_finite() {
                    true => format!("sideband spacing {spacing:.2} Hz"),
                    false => "no sidebands found".to_string(),
                };
                println!(
                    "{shaft}: {impulse} (one {shaft} revolution {:.5} s); {sidebands} (f_r {:.2} Hz)",
                    1.0 / s.rotation_frequency_hz,
                    s.rotation_frequency_hz
                );
            }
        }
    }
    if let Some(p) = &a.summary {
        let conds: Vec<_> = std::iter::once(&result.healthy)
            .chain(result.faulty.iter())
            .collect();
        let l = &result.linear;
        let v = serde_json::json!({
            "mesh_frequency_hz": result.mesh_frequency_hz,
            "natural_frequency_loaded_mean_hz": l.natural_frequency_hz,
            "natural_frequency_range_hz": l.natural_frequency_range_hz,
            "natural_frequency_nominal_mean_hz": l.natural_frequency_nominal_mean_hz,
            "natural_frequency_stiffest_instant_hz": result.healthy.response.natural_frequency_hz,
            "primary_resonance_rpm": l.primary_resonance_rpm,
            "superharmonic_resonance_rpm": l.superharmonic_rpm,
            "rotation_frequency_hz": result.rotation_frequency_hz,
            "fault_shaft": result.shafts[0].name(),
            "fault_rotation_frequency_hz": result.fault_rotation_frequency_hz,
            "paper_faulty": gearscope::analysis::paper_row(&case),
            "contact_stress_mpa": result.contact_stress_pa / 1e6,
            "warnings": result.warnings,
            "conditions": conds.iter().map(|c| serde_json::json!({
                "label": c.label,
                "peaks": c.peaks,
                "indicators": c.indicators,
                "sideband_spacing_hz": c.sidebands.measured_spacing_hz,
                "sideband_ratio": c.sidebands.sideband_ratio,
                "impulse_spacing_s": c.impulse_spacing_s,
                "shaft": c.shafts.first().map(|s| s.shaft.name()),
                "shafts": c.shafts.iter().map(|s| serde_json::json!({
                    "shaft": s.shaft.name(),
                    "rotation_frequency_hz": s.rotation_frequency_hz,
                    "revolutions": s.revolutions,
                    "indicators": s.indicators,
                    "sideband_spacing_hz": s.sidebands.measured_spacing_hz,
                    "sideband_ratio": s.sidebands.sideband_ratio,
                    "impulse_spacing_s": s.impulse_spacing_s,
                    "na4_carried": s.na4_trend.last(),
                    "na4_star": s.na4_star,
                })).collect::<Vec<_>>(),
                "model": c.response.model,
                "solver": c.response.solver,
                "steps_per_mesh": c.response.steps_per_mesh,
                "natural_frequencies_hz": c.response.natural_frequencies_hz,
                "rhs_evaluations": c.response.rhs_evaluations,
                "settle_time_s": c.response.settle_time_s,
                "settle_change": c.response.settle_change,
                "settled": c.response.settled,
                "separated_samples": c.response.separated_samples,
                "validity": c.validity,
            })).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&v)?;
        set.write_bytes(p, text.as_bytes())?;
    }
    if let Some(d) = &a.csv {
        write_csv_folder(d, &case, &result, &mut set)?;
    }
    set.commit()?;
    if a.timings {
        let now = std::time::Instant::now();
        print_timings(
            &result,
            &marks,
            computed,
            now.duration_since(computed).as_secs_f64(),
            now.duration_since(t0).as_secs_f64(),
        );
    }
    if !a.quiet {
        if a.no_recording {
            eprintln!(
                "computed in {:.2} s (no recording)",
                t0.elapsed().as_secs_f64()
            );
        } else if streaming {
            eprintln!("streamed in {:.2} s", t0.elapsed().as_secs_f64());
        } else {
            let size = std::fs::metadata(&a.out).map(|m| m.len()).unwrap_or(0);
            eprintln!(
                "wrote {} ({:.1} MB) in {:.2} s",
                a.out.display(),
                size as f64 / 1e6,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}

/// `--csv DIR`: each condition's response, spectra and acceleration PSD, and
/// the indicators, into the command's output `set`.
fn write_csv_folder(
    d: &Path,
    case: &Case,
    result: &gearscope::analysis::RunResult,
    set: &mut gearscope::io::OutputSet,
) -> Result<()> {
    for c in std::iter::once(&result.healthy).chain(result.faulty.iter()) {
        let r = &c.response;
        set.write(&d.join(format!("response_{}.csv", c.label)), |w| {
            write_response_csv(w, r)
        })?;
        set.write(&d.join(format!("spectrum_{}.csv", c.label)), |w| {
            write_spectrum_csv(w, c)
        })?;
    }
    for c in std::iter::once(&result.healthy).chain(result.faulty.iter()) {
        // Welch PSD of the acceleration, one pinion revolution per segment.
        let r = &c.response;
        let spr = (r.steps_per_mesh * case.pair.gears[0].teeth) as usize;
        let psd = gearscope::signal::welch_psd(&r.acceleration_m_s2, r.sample_rate_hz(), spr);
        /// One line of the acceleration PSD.
        #[derive(serde::Serialize)]
        struct Psd {
            freq_hz: Fixed<4>,
            acceleration_psd_m2_s4_per_hz: Sci<6>,
        }
        let rows = (psd.freq_hz.iter().zip(&psd.amplitude)).map(|(&f, &v)| Psd {
            freq_hz: Fixed(f),
            acceleration_psd_m2_s4_per_hz: Sci(v),
        });
        set.write(&d.join(format!("psd_{}.csv", c.label)), |w| {
            write_rows(w, rows)
        })?;
    }
    set.write_bytes(
        &d.join("indicators.csv"),
        gearscope::analysis::indicator_csv(result).as_bytes(),
    )?;
    Ok(())
}

/// The response of one condition; the bearing model adds its four columns.
fn write_response_csv(
    w: &mut impl std::io::Write,
    r: &gearscope::dynamics::Response,
) -> std::io::Result<()> {
    let mut header = vec![
        "time_s",
        "dte_m",
        "velocity_m_s",
        "acceleration_m_s2",
        "force_n",
        "stiffness_n_per_m",
    ];
    if r.bearing.is_some() {
        header.extend([
            "bearing_displacement_m",
            "bearing_velocity_m_s",
            "bearing_acceleration_m_s2",
            "bearing_axial_acceleration_m_s2",
        ]);
    }
    let rows = (0..r.time_s.len()).map(|i| {
        let mut row = vec![Fixed::<9>(r.time_s[i]).to_string()];
        let values = [
            r.dte_m[i],
            r.velocity_m_s[i],
            r.acceleration_m_s2[i],
            r.force_n[i],
            r.stiffness_n_per_m[i],
        ];
        row.extend(values.iter().map(|&v| Sci::<6>(v).to_string()));
        if let Some(b) = &r.bearing {
            let values = [
                b.displacement_m[i],
                b.velocity_m_s[i],
                b.acceleration_m_s2[i],
                b.axial_acceleration_m_s2[i],
            ];
            row.extend(values.iter().map(|&v| Sci::<6>(v).to_string()));
        }
        row
    });
    write_table(w, header.into_iter().map(String::from), rows)
}

/// The amplitude spectra of one condition; the bearing model adds its column.
fn write_spectrum_csv(
    w: &mut impl std::io::Write,
    c: &gearscope::analysis::Condition,
) -> std::io::Result<()> {
    let mut header = vec![
        "freq_hz".to_string(),
        "dte_amplitude_m".into(),
        "acceleration_amplitude_m_s2".into(),
    ];
    if c.spectrum_bearing.is_some() {
        header.push("bearing_acceleration_amplitude_m_s2".into());
    }
    let rows = (0..c.spectrum_acc.freq_hz.len()).map(|i| {
        let mut row = vec![
            Fixed::<4>(c.spectrum_acc.freq_hz[i]).to_string(),
            Sci::<6>(c.spectrum_dte.amplitude[i]).to_string(),
            Sci::<6>(c.spectrum_acc.amplitude[i]).to_string(),
        ];
        if let Some(b) = &c.spectrum_bearing {
            row.push(Sci::<6>(b.amplitude[i]).to_string());
        }
        row
    });
    write_table(w, header, rows)
}

#[cfg(feature = "viz")]
/// The run with its recording: streamed to a viewer, or encoded into `rrd`
/// for the caller to write with the other outputs.
pub(crate) fn run_recording(
    case: &Case,
    a: &RunArgs,
    rrd: std::sync::Arc<std::sync::Mutex<Vec<u8>>>,
    marks: &Marks,
) -> Result<gearscope::analysis::RunResult> {
    use gearscope::viz::Sink;
    let look = gearscope::viz::Look {
        layout: a.layout.into(),
        show: a.show.clone(),
    };
    let sink = match (&a.connect, a.spawn) {
        (Some(url), _) => Sink::Connect(url.clone()),
        (None, true) => Sink::Spawn,
        (None, false) => Sink::Memory(rrd),
    };
    // A viewer that is not there is found before the work.
    gearscope::viz::check_sink(&sink)?;
    let bar = spinner(a.quiet);
    let r = gearscope::viz::record(case, &sink, &look, &|stage| {
        marks.mark(stage);
        bar.set_message(stage.to_string())
    });
    bar.finish_and_clear();
    r
}

/// The analysis without a recording (the same pipeline a recording runs).
pub(crate) fn run_headless(
    case: &Case,
    quiet: bool,
    marks: &Marks,
) -> Result<gearscope::analysis::RunResult> {
    let bar = spinner(quiet);
    let r = gearscope::analysis::run(case, &Default::default(), &|stage| {
        marks.mark(stage);
        bar.set_message(stage.to_string())
    });
    bar.finish_and_clear();
    Ok(r?)
}

#[cfg(not(feature = "viz"))]
pub(crate) fn run_recording(
    _case: &Case,
    _a: &RunArgs,
    _rrd: std::sync::Arc<std::sync::Mutex<Vec<u8>>>,
    _marks: &Marks,
) -> Result<gearscope::analysis::RunResult> {
    Err(super::no_viz("recordings"))
}
