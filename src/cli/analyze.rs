//! `gearscope analyze`: diagnostics of a measured signal (CSV, WAV, MAT),
//! with the speed refined or tracked, the stages of a train marked, and the
//! dashboard recording.

use super::*;
use gearscope::measured::{self, input, train::Stage};

#[derive(Debug, Args)]
pub(crate) struct AnalyzeArgs {
    /// The measured signal: CSV/text (one or more channels, optionally a time
    /// column first, which may jitter), WAV (integer or float, any channels)
    /// or MATLAB level-5 `.mat` (v6/v7; every numeric vector is a channel).
    pub file: PathBuf,
    /// Nominal shaft speed of the gear of interest (shaft 1); refined from
    /// the signal unless --rpm-search 0 or --tach.
    #[arg(long)]
    pub rpm: f64,
    /// Teeth of the gear of interest (mesh order on shaft 1).
    #[arg(long)]
    pub teeth: u32,
    /// Sample rate, for a file without a time column (CSV) or rate variable `fs` (MAT).
    #[arg(long)]
    pub sample_rate: Option<f64>,
    /// The channel to analyse: its header name (MAT: variable name, `name:J`
    /// for column J of a matrix) or its 1-based position among the channels
    /// (the time column not counted). Default: the first channel that is not --tach.
    #[arg(long, value_name = "NAME|N")]
    pub column: Option<String>,
    /// Tachometer channel (name or position): order tracking by angular
    /// resampling between its pulses, for a speed that varies.
    #[arg(long, value_name = "NAME|N")]
    pub tach: Option<String>,
    /// Tachometer pulses per revolution of shaft 1.
    #[arg(long, default_value_t = 1, requires = "tach")]
    pub pulses_per_rev: usize,
    /// Search the true speed within ± this many percent of --rpm (harmonic
    /// comb over the mesh lines and sidebands); 0 takes --rpm as exact.
    #[arg(long, default_value_t = 2.0, value_name = "PERCENT")]
    pub rpm_search: f64,
    /// A further stage of the train, Z1:Z2 (driving teeth on the shaft
    /// before, driven teeth on the next shaft), from shaft 1 on; repeat for
    /// each stage. Its mesh and shaft frequencies are marked.
    #[arg(long = "mesh", value_name = "Z1:Z2")]
    pub mesh: Vec<Stage>,
    /// Spectral window.
    #[arg(long, value_enum, default_value = "hann")]
    pub window: WindowArg,
    /// A healthy (baseline) recording of the same gear, same format: NA4 then
    /// runs with the baseline carried from it, and NA4* is reported; the dashboard shows it beside.
    #[arg(long, value_name = "FILE")]
    pub baseline: Option<PathBuf>,
    /// Also compute the Welch PSD (Hann, 50 % overlap) with this many samples per segment.
    #[arg(long, value_name = "SAMPLES")]
    pub welch: Option<usize>,
    /// Write the amplitude spectrum (and the Welch PSD with --welch) as CSV.
    #[arg(long, value_name = "PATH")]
    pub spectrum_csv: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the dashboard recording (raw signal, TSA, residual and difference
    /// signals, spectra with the lines marked, envelope, cepstrum,
    /// spectrogram, indicators over revolutions).
    #[arg(long, value_name = "F.rrd")]
    pub out: Option<PathBuf>,
    /// Start a viewer (`rerun` on PATH) and stream the dashboard to it.
    #[arg(long, conflicts_with_all = ["connect", "out"])]
    pub spawn: bool,
    /// Stream the dashboard to a running viewer (default: rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, num_args = 0..=1, value_name = "URL", conflicts_with = "out")]
    pub connect: Option<Option<String>>,
    /// The unit of the signal's values, for the dashboard and the printed
    /// indicators (RMS, peak, sideband index); default "signal units".
    #[arg(long, value_name = "UNIT")]
    pub unit: Option<String>,
    /// Open the dashboard on this view: its tab is selected (a part of its
    /// name, case-insensitive, e.g. "NA4", "cepstrum", "envelope").
    #[arg(long, value_name = "VIEW")]
    pub show: Option<String>,
    /// Dashboard layout stored in the recording.
    #[arg(long, value_enum, default_value_t = DashboardArg::Dashboard)]
    pub layout: DashboardArg,
    /// Model beside measurement: simulate this run file or preset (its faulty
    /// condition's acceleration, resampled to the measurement's rate) and put
    /// it in the dashboard on the same order axis.
    #[arg(long, value_name = "CONFIG|PRESET")]
    pub simulate: Option<String>,
}

/// The measured dashboard's layouts, one question each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DashboardArg {
    /// Everything at a glance: signals, spectra across the middle, indicators and notes.
    Dashboard,
    /// Is there a fault, on which shaft: the spectra large across the top.
    Spectra,
    /// How it develops: the indicators per revolution large across the top.
    Trend,
}

#[cfg(feature = "viz")]
impl From<DashboardArg> for gearscope::viz::MeasuredLayout {
    fn from(l: DashboardArg) -> Self {
        match l {
            DashboardArg::Dashboard => gearscope::viz::MeasuredLayout::Dashboard,
            DashboardArg::Spectra => gearscope::viz::MeasuredLayout::Spectra,
            DashboardArg::Trend => gearscope::viz::MeasuredLayout::Trend,
        }
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub(crate) enum WindowArg {
    Rectangular,
    Hann,
    FlatTop,
}

/// A measured file read and its channel picked: (samples, tachometer, rate, notes).
pub(crate) struct Signal {
    pub x: Vec<f64>,
    pub name: String,
    pub tach: Option<(Vec<f64>, String)>,
    pub fs: f64,
    pub notes: Vec<String>,
}

/// Read a measured file within the memory budget and pick its channels.
/// With `--baseline` the budget covers both recordings: the estimate sums
/// both files and each reader gets half of the limits.
pub(crate) fn read_signal(path: &Path, a: &AnalyzeArgs) -> Result<Signal> {
    let bad = |m: String| UsageError(format!("{}: {m}", path.display()));
    std::fs::metadata(path).map_err(|e| bad(e.to_string()))?;
    let files: Vec<&Path> = std::iter::once(a.file.as_path())
        .chain(a.baseline.as_deref())
        .collect();
    // Regular files are estimated from their size; a device, FIFO or pipe
    // (size unknown) is read up to the bytes the budget allows below.
    let mut e = gearscope::budget::Estimate::default();
    for f in &files {
        if let Some(size) = gearscope::io::regular_size(f) {
            e = e.and(gearscope::budget::analyze(
                size as f64,
                gearscope::budget::file_bytes_per_sample(f),
            ));
        }
    }
    within_budget(&format!("analyze {}", path.display()), &e)?;
    // The reader also refuses more values than the memory budget holds at
    // the analysis' measured peak per sample (the estimate above guesses the
    // samples from the file size; a file packed tighter is caught here).
    let (budget, _) = BUDGET.get().copied().unwrap_or_default();
    let share = budget.memory_bytes / files.len() as f64;
    let opts = input::ReadOptions {
        sample_rate: a.sample_rate,
        max_values: (share / gearscope::budget::ANALYZE_BYTES_PER_SAMPLE) as usize,
        max_bytes: gearscope::budget::analyze_max_bytes(
            share,
            gearscope::budget::file_bytes_per_sample(path),
        ),
    };
    let rec = input::read(path, &opts).map_err(|e| bad(e.to_string()))?;
    let pick = |s: &str, what| {
        rec.channel(&input::Selector::parse(s), what)
            .map_err(|e| bad(e.to_string()))
    };
    let tach = match &a.tach {
        Some(t) => Some(pick(t, "--tach")?),
        None => None,
    };
    let chan = match &a.column {
        Some(c) => pick(c, "--column")?,
        None => rec
            .channels
            .iter()
            .find(|c| tach.is_none_or(|t| t.name != c.name))
            .ok_or_else(|| bad("no channel besides the tachometer".into()))?,
    };
    Ok(Signal {
        x: chan.samples.clone(),
        name: chan.name.clone(),
        tach: tach.map(|t| (t.samples.clone(), t.name.clone())),
        fs: rec.sample_rate_hz,
        notes: rec.notes.clone(),
    })
}

fn window_of(w: WindowArg) -> gearscope::signal::Window {
    match w {
        WindowArg::Rectangular => gearscope::signal::Window::Rectangular,
        WindowArg::Hann => gearscope::signal::Window::Hann,
        WindowArg::FlatTop => gearscope::signal::Window::FlatTop,
    }
}

/// Analyse one read signal with the command's options.
fn analyze_signal(path: &Path, s: &Signal, a: &AnalyzeArgs) -> Result<measured::Measured> {
    let speed = match &s.tach {
        Some((t, name)) => measured::SpeedMode::Tach(t, name, a.pulses_per_rev),
        None if a.rpm_search > 0.0 => measured::SpeedMode::Refine(a.rpm_search / 100.0),
        None => measured::SpeedMode::Nominal,
    };
    let opts = measured::Options {
        teeth: a.teeth as usize,
        rpm: a.rpm,
        stages: a.mesh.clone(),
        window: window_of(a.window),
        speed,
    };
    measured::analyze(&s.x, s.fs, &opts)
        .map_err(|e| UsageError(format!("{}: {e}", path.display())).into())
}

pub(crate) fn cmd_analyze(a: AnalyzeArgs) -> Result<()> {
    analyze_and_write(&a, true).map(|_| ())
}

/// What `analyze` found: the record's analysis, its baseline's, NA4* against the baseline.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
pub(crate) struct Analysed {
    pub measured: measured::Measured,
    pub baseline: Option<measured::Measured>,
    pub na4_star: Option<f64>,
}

/// `analyze` with its outputs (the spectrum CSV, the dashboard) written;
/// `print`: the terminal report (or `--json`) too.
pub(crate) fn analyze_and_write(a: &AnalyzeArgs, print: bool) -> Result<Analysed> {
    for p in a.spectrum_csv.iter().chain(&a.out) {
        gearscope::io::check_writable_target(p)?;
    }
    let sig = read_signal(&a.file, a)?;
    // The baseline is read (and refused, if it must be) before any analysis.
    let base_sig = match &a.baseline {
        Some(b) => Some((b, read_signal(b, a)?)),
        None => None,
    };
    // The speed comb's work, from the samples read (with a tachometer there is none).
    if a.tach.is_none() {
        let mut e = gearscope::budget::Estimate::default();
        for s in std::iter::once(&sig).chain(base_sig.as_ref().map(|(_, s)| s)) {
            e = e.and(gearscope::budget::speed_comb(
                s.x.len() as f64,
                s.fs,
                a.rpm,
                a.teeth,
                &a.mesh,
                a.rpm_search / 100.0,
            ));
        }
        within_budget(&format!("analyze {} (speed comb)", a.file.display()), &e)?;
    }
    if let Some(n) = a.welch
        && !(16..=sig.x.len()).contains(&n)
    {
        bail!(UsageError(format!(
            "--welch = {n}: allowed range is [16, {}] samples (the signal length)",
            sig.x.len()
        )));
    }
    let m = analyze_signal(&a.file, &sig, a)?;
    let d = &m.diagnosis;
    let psd = a
        .welch
        .map(|n| gearscope::signal::welch_psd(&sig.x, sig.fs, n));
    // The healthy baseline, analysed the same way.
    let base = match base_sig {
        Some((b, s)) => Some(analyze_signal(b, &s, a)?),
        None => None,
    };
    // NA4 with the running baseline from a healthy recording, then this one.
    let na4 = base.as_ref().map(|base| {
        let trend = measured::na4_carried(base, &m);
        let mut healthy = gearscope::signal::Na4Baseline::default();
        for r in &base.diagnosis.residual_moments {
            healthy.push(*r);
        }
        let star = d
            .residual_moments
            .last()
            .map_or(f64::NAN, |r| healthy.na4_star(*r));
        (trend, star, base.diagnosis.revolutions)
    });
    // The spectrum CSV and the dashboard are one set: renamed together
    // after the last is complete (all or nothing).
    let mut set = gearscope::io::OutputSet::default();
    if let Some(p) = &a.spectrum_csv {
        set.write(p, |w| {
            use std::io::Write;
            writeln!(w, "freq_hz,amplitude")?;
            for (f, v) in d.spectrum.freq_hz.iter().zip(&d.spectrum.amplitude) {
                writeln!(w, "{f:.6},{v:.6e}")?;
            }
            if let Some(psd) = &psd {
                writeln!(w, "\nfreq_hz,welch_psd_per_hz")?;
                for (f, v) in psd.freq_hz.iter().zip(&psd.amplitude) {
                    writeln!(w, "{f:.6},{v:.6e}")?;
                }
            }
            Ok(())
        })?;
    }
    let fr = d.rotation_frequency_hz;
    if print && a.json {
        let v = serde_json::json!({
            "channel": sig.name,
            "sample_rate_hz": sig.fs,
            "notes": sig.notes,
            "speed": m.speed,
            "train": {
                "shaft_hz": m.train.shaft_orders.iter().map(|o| o * fr).collect::<Vec<_>>(),
                "mesh_hz": m.train.mesh_orders.iter().map(|o| o * fr).collect::<Vec<_>>(),
            },
            "diagnosis": d,
            "welch_psd": psd.as_ref().map(|p| serde_json::json!({"resolution_hz": p.resolution_hz, "freq_hz": p.freq_hz, "psd_per_hz": p.amplitude})),
            "na4_running_baseline": na4.as_ref().map(|n| n.0.clone()),
            "na4_star": na4.as_ref().map(|n| n.1),
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else if print {
        print_text(&sig, &m, na4.as_ref(), psd.as_ref(), &unit_of(a));
    }
    let sink = match (&a.connect, a.spawn, &a.out) {
        (Some(url), _, _) => Some(Sink::Connect(url.clone())),
        (None, true, _) => Some(Sink::Spawn),
        (None, false, Some(p)) => Some(Sink::File(p.clone())),
        _ => None,
    };
    // A viewer that is not there is found before the simulation and the dashboard.
    #[cfg(feature = "viz")]
    if let Some(Sink::Connect(u)) = &sink {
        gearscope::viz::check_sink(&gearscope::viz::Sink::Connect(u.clone()))?;
    }
    let sim = match &a.simulate {
        Some(what) => Some(simulate(what, a, &sig)?),
        None => None,
    };
    let rrd = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    if let Some(sink) = sink {
        dashboard(a, &sig, &m, base.as_ref(), sim.as_ref(), &sink, rrd.clone())?;
        if let Sink::File(p) = &sink {
            let bytes = std::mem::take(&mut *rrd.lock().unwrap_or_else(|e| e.into_inner()));
            set.write_bytes(p, &bytes)?;
        }
    } else if a.simulate.is_some() && !a.json && print {
        println!(
            "(--simulate: the model is shown beside the measurement in the dashboard; add --out F.rrd)"
        );
    }
    set.commit()?;
    let na4_star = na4.as_ref().map(|n| n.1);
    Ok(Analysed {
        measured: m,
        baseline: base,
        na4_star,
    })
}

/// Where a dashboard goes.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
pub(crate) enum Sink {
    File(PathBuf),
    Spawn,
    Connect(Option<String>),
}

/// The simulated faulty acceleration of `what` at the measurement's rate, analysed like the measurement.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
pub(crate) struct Simulated {
    pub label: String,
    /// The model's acceleration at the measurement's rate (m/s²).
    pub raw: Vec<f64>,
    pub measured: measured::Measured,
}

fn simulate(what: &str, a: &AnalyzeArgs, sig: &Signal) -> Result<Simulated> {
    let case = load_either(what)?;
    within_budget("analyze --simulate", &gearscope::budget::run(&case))?;
    let r = gearscope::analysis::run(&case, &Default::default(), &|_| {})?;
    let cond = r.faulty.as_ref().unwrap_or(&r.healthy);
    let resp = &cond.response;
    let fs_sim = resp.sample_rate_hz();
    let x = &resp.acceleration_m_s2;
    // Linear interpolation onto the measurement's rate (the model's step is
    // finer than any measurement's: 128–256 steps per mesh period).
    let n = ((x.len() - 1) as f64 * sig.fs / fs_sim).floor() as usize + 1;
    let y: Vec<f64> = (0..n)
        .map(|i| {
            let p = i as f64 * fs_sim / sig.fs;
            let k = (p.floor() as usize).min(x.len() - 2);
            let w = p - k as f64;
            x[k] * (1.0 - w) + x[k + 1] * w
        })
        .collect();
    let rpm = case.operating.pinion_speed_rad_s * 60.0 / (2.0 * std::f64::consts::PI);
    let teeth = case.pair.gears[0].teeth as usize;
    if teeth != a.teeth as usize {
        eprintln!(
            "warning: --simulate {what}: the model's pinion has {teeth} teeth, --teeth is {}; the order axes still match shaft 1",
            a.teeth
        );
    }
    let opts = measured::Options {
        teeth,
        rpm,
        stages: Vec::new(),
        window: window_of(a.window),
        speed: measured::SpeedMode::Nominal,
    };
    let sim = measured::analyze(&y, sig.fs, &opts)
        .map_err(|e| UsageError(format!("--simulate {what}: {e}")))?;
    Ok(Simulated {
        label: format!("model {what} (faulty, {rpm:.0} rpm)"),
        raw: y,
        measured: sim,
    })
}

fn dashboard(
    a: &AnalyzeArgs,
    sig: &Signal,
    m: &measured::Measured,
    base: Option<&measured::Measured>,
    sim: Option<&Simulated>,
    sink: &Sink,
    rrd: std::sync::Arc<std::sync::Mutex<Vec<u8>>>,
) -> Result<()> {
    #[cfg(not(feature = "viz"))]
    {
        let _ = (a, sig, m, base, sim, sink, rrd);
        Err(super::no_viz("the dashboard"))
    }
    #[cfg(feature = "viz")]
    {
        use gearscope::viz::{MeasuredTrace, Sink as VSink};
        let sink = match sink {
            // Encoded in memory: the caller writes it with the other outputs.
            Sink::File(_) => VSink::Memory(rrd),
            Sink::Spawn => VSink::Spawn,
            Sink::Connect(u) => VSink::Connect(u.clone()),
        };
        let unit = unit_of(a);
        let mut traces = vec![MeasuredTrace {
            key: "measured".into(),
            label: format!("{} ({})", file_name(&a.file), sig.name),
            unit: unit.clone(),
            raw: &sig.x,
            raw_rate_hz: sig.fs,
            m,
        }];
        let xb;
        if let (Some(b), Some(bp)) = (base, &a.baseline) {
            xb = read_signal(bp, a)?;
            traces.insert(
                0,
                MeasuredTrace {
                    key: "baseline".into(),
                    label: format!("{} (baseline)", file_name(bp)),
                    unit: unit.clone(),
                    raw: &xb.x,
                    raw_rate_hz: xb.fs,
                    m: b,
                },
            );
        }
        if let Some(s) = sim {
            traces.push(MeasuredTrace {
                key: "model".into(),
                label: s.label.clone(),
                unit: "m/s²".into(),
                raw: &s.raw,
                raw_rate_hz: sig.fs,
                m: &s.measured,
            });
        }
        gearscope::viz::record_measured(
            &traces,
            a.teeth as usize,
            a.show.as_deref(),
            a.layout.into(),
            &sink,
        )
    }
}

/// A file's name without its folders (what a title shows).
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
fn file_name(p: &std::path::Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The unit of the measured values: `--unit`, else "signal units".
fn unit_of(a: &AnalyzeArgs) -> String {
    a.unit.clone().unwrap_or_else(|| "signal units".into())
}

fn print_text(
    sig: &Signal,
    m: &measured::Measured,
    na4: Option<&(Vec<f64>, f64, usize)>,
    psd: Option<&gearscope::signal::Spectrum>,
    unit: &str,
) {
    use gearscope::report::sig4;
    let d = &m.diagnosis;
    for n in &sig.notes {
        println!("note: {n}");
    }
    let s = &m.speed;
    match &s.refinement {
        Some(r) => println!(
            "speed: {:.3} rpm refined from the signal (nominal {:.3} rpm, {:+.3} %; harmonic comb within ±{:.1} %, last fixed by order {}){}",
            s.rpm,
            s.nominal_rpm,
            100.0 * r.deviation,
            100.0 * r.search,
            r.line_order,
            if r.at_edge {
                "; at the edge of the search: widen --rpm-search or check --rpm"
            } else {
                ""
            }
        ),
        None if s.source == "tachometer" => {
            let (lo, hi) = s
                .per_revolution_rpm
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, r)| {
                    (a.min(*r), b.max(*r))
                });
            println!(
                "speed: tachometer, mean {:.3} rpm (per revolution {lo:.3} to {hi:.3} rpm; nominal {:.3}); resampled at constant angle",
                s.rpm, s.nominal_rpm
            )
        }
        None => println!("speed: {:.3} rpm as given (--rpm-search 0)", s.rpm),
    }
    println!(
        "channel `{}`: {} revolutions × {} samples (resampled at {:.2} Hz); mesh frequency {:.2} Hz, rotation {:.3} Hz, resolution {:.3} Hz",
        sig.name,
        d.revolutions,
        d.samples_per_revolution,
        d.sample_rate_hz,
        d.mesh_frequency_hz,
        d.rotation_frequency_hz,
        d.spectrum.resolution_hz
    );
    let fr = d.rotation_frequency_hz;
    if !m.train.mesh_orders.is_empty() {
        for (k, o) in m.train.mesh_orders.iter().enumerate() {
            println!(
                "stage {}: mesh {:.2} Hz (order {:.4}); shaft {} at {:.3} Hz, shaft {} at {:.3} Hz",
                k + 1,
                o * fr,
                o,
                k + 1,
                m.train.shaft_orders[k] * fr,
                k + 2,
                m.train.shaft_orders[k + 1] * fr
            );
        }
    }
    let ratios: Vec<String> = d
        .sidebands
        .sideband_ratio
        .iter()
        .map(|v| sig4(*v))
        .collect();
    println!(
        "measured sideband spacing {:.3} Hz; sideband/carrier ratio around harmonics 1-3: {}",
        d.sidebands.measured_spacing_hz,
        ratios.join(", ")
    );
    println!(
        "{:>9} {:>6} {:>12} {:>12} {:>12}",
        "harmonic", "order", "expected Hz", "found Hz", "amplitude"
    );
    for l in &d.sidebands.lines {
        println!(
            "{:>9} {:>6} {:>12.2} {:>12.2} {:>12}",
            l.harmonic,
            l.order,
            l.expected_hz,
            l.found_hz,
            sig4(l.amplitude)
        );
    }
    let line: Vec<String> = gearscope::signal::INDICATORS
        .iter()
        .map(|k| {
            let v = sig4((k.get)(&d.indicators));
            if k.unit.is_empty() {
                format!("{} {v}", k.label)
            } else {
                format!("{} {v} {unit}", k.label)
            }
        })
        .collect();
    println!("{}", line.join("  "));
    let r: Vec<String> = d
        .rahmonics
        .iter()
        .map(|(q, v)| format!("{:.2} ms: {}", q * 1e3, sig4(*v)))
        .collect();
    println!("cepstrum at the rahmonics k/f_r: {}", r.join(", "));
    if let Some((trend, star, revs)) = na4 {
        println!(
            "NA4 with the running baseline ({revs} baseline revolutions, then these): last {:.3}, max {:.3}; NA4* (baseline only) {star:.3}",
            trend.last().copied().unwrap_or(f64::NAN),
            trend.iter().copied().fold(f64::NAN, f64::max)
        );
    }
    if let Some(p) = psd {
        let var: f64 = p.amplitude.iter().sum::<f64>() * p.resolution_hz;
        println!(
            "Welch PSD: {} bins at {:.3} Hz; integral {} (the signal variance, Parseval)",
            p.amplitude.len(),
            p.resolution_hz,
            sig4(var)
        );
    }
}
