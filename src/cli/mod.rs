//! Commands. Every command takes a run file or `--preset NAME` (default: `seed`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};

use gearscope::config::{Case, ConfigError};
use gearscope::gear::{fault::FaultMap, mass};
use gearscope::io::OutputError;

mod analyze;
mod check;
mod compare;
mod contact;
mod geometry;
mod merge;
mod publish;
mod response;
mod run;
mod runup;
mod stiffness;
mod sweep;
mod table;

use analyze::*;
use check::*;
use compare::*;
use contact::*;
use geometry::*;
use merge::*;
use publish::*;
use response::*;
use run::*;
use runup::*;
use stiffness::*;
use sweep::*;

/// Helical gear pair with a broken pinion tooth: geometry, mesh stiffness,
/// dynamics and spectra, saved as a Rerun recording.
#[derive(Debug, Parser)]
#[command(name = "gearscope", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Memory budget, GB: a command whose work estimate needs more is refused
    /// before it starts, naming the keys that drive the size.
    #[arg(long, global = true, value_name = "GB", allow_hyphen_values = true,
          default_value_t = gearscope::budget::DEFAULT_MEMORY_GB)]
    pub max_memory_gb: f64,
    /// Time budget, minutes (a sweep's is per shard), checked the same way.
    #[arg(long, global = true, value_name = "MIN", allow_hyphen_values = true,
          default_value_t = gearscope::budget::DEFAULT_MINUTES)]
    pub max_minutes: f64,
    /// Print the work estimate (items, memory, time per part) before the work.
    #[arg(long, global = true)]
    pub estimate: bool,
}

/// What parsing the arguments gives besides a command line to run.
#[derive(Debug)]
pub enum ArgsOutcome {
    /// Help or version text to print (exit code 0).
    Print(String),
    /// A bad argument, in one line (exit code 2).
    Refused(String),
}

/// Parse the command line; a bad argument becomes one line (clap's first
/// line: what is wrong and with which flag, with the hint to `--help`), not
/// clap's several lines of usage.
pub fn parse_args<I, T>(args: I) -> std::result::Result<Cli, ArgsOutcome>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    use clap::error::ErrorKind;
    <Cli as Parser>::try_parse_from(args).map_err(|e| match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            ArgsOutcome::Print(e.render().to_string())
        }
        _ => ArgsOutcome::Refused(one_line(&e.render().to_string())),
    })
}

/// Clap's message before its usage block, joined into one line, with the
/// hint to `--help`.
pub fn one_line(message: &str) -> String {
    let parts: Vec<&str> = message
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    let text = if parts.is_empty() {
        "error: bad arguments".to_string()
    } else {
        parts.join(" ")
    };
    printable(&format!("{text} (see --help)"))
}

/// `text` with control characters (a newline or carriage return inside an
/// argument the message quotes) escaped, so it prints as one line.
pub fn printable(text: &str) -> String {
    text.chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect()
}

/// The one line `main` prints for a failed command: the error chain joined by ": ".
pub fn error_line(e: &anyhow::Error) -> String {
    printable(&format!("error: {e:#}"))
}

/// The exit code and words of a termination signal (128 + its number).
#[cfg(unix)]
pub fn signal_exit(sig: i32) -> (u8, &'static str) {
    match sig {
        libc::SIGTERM => (143, "terminated (SIGTERM)"),
        libc::SIGHUP => (129, "hung up (SIGHUP)"),
        _ => (130, "interrupted (SIGINT)"),
    }
}

/// What an interrupted command left, in words: the outputs it was writing
/// removed, or none being written, and those complete before.
pub fn stopped_text(s: gearscope::io::Stopped) -> String {
    let n = |k: usize| {
        if k == 1 {
            "1 output".to_string()
        } else {
            format!("{k} outputs")
        }
    };
    match (s.removed, s.completed) {
        (0, 0) => "stopped before any output was written".into(),
        (0, c) => format!(
            "no output was being written; the {} written before are complete",
            n(c)
        ),
        (r, 0) => format!(
            "the {} being written were removed; no output was written",
            n(r)
        ),
        (r, c) => format!(
            "the {} being written were removed; the {} written before are complete",
            n(r),
            n(c)
        ),
    }
}

/// SIGINT, SIGTERM (Slurm's `scancel` and time limit) and SIGHUP (a closed
/// terminal): every temporary output being written is removed and the
/// program exits with 128 + the signal's number (130, 143, 129), saying
/// which outputs were removed and which are complete. Once the command has
/// its result (`gearscope::io::finish`, called by `main`), a signal is
/// ignored: the outputs are complete and the command's status stands. The signals
/// are blocked here, in the main thread before any other thread starts (so
/// every thread inherits the mask; a spawned process gets a clear mask from
/// the standard library), and one thread takes them with `sigwait`, where it
/// may lock and remove files (a signal handler could not).
#[cfg(unix)]
pub fn handle_termination_signals() {
    // SAFETY: plain libc calls on a local, zero-initialised signal set.
    let set = unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, s);
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        set
    };
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            loop {
                let mut sig = 0;
                // SAFETY: `set` is a valid signal set, `sig` a valid out pointer.
                if unsafe { libc::sigwait(&set, &mut sig) } != 0 {
                    continue;
                }
                // After the command's result: ignored (its outputs are
                // complete and its status stands).
                let Some(stopped) = gearscope::io::interrupt() else {
                    gearscope::io::test_hook_handled();
                    continue;
                };
                let (code, words) = signal_exit(sig);
                eprintln!("{words}: {}", stopped_text(stopped));
                std::process::exit(i32::from(code));
            }
        });
    if spawned.is_err() {
        // No thread: take the default dispositions back rather than ignore the signals.
        // SAFETY: unblocking the signals blocked above.
        unsafe {
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        }
    }
}

/// Stdout shielded from a reader that goes away (`gearscope run ... | head`).
#[cfg(unix)]
pub struct StdoutShield {
    done: std::sync::mpsc::Receiver<bool>,
}

/// When stdout is a pipe, the program prints into a pipe of its own that
/// one thread copies to the real stdout: a reader that closes early
/// (`| head -1`, `| true`) makes that thread drop the rest instead of the
/// program dying of SIGPIPE (exit 141) before its file outputs are written.
/// SIGPIPE is ignored then (the copy gets `EPIPE`); spawned processes get
/// the default back from the standard library. A terminal or a file as
/// stdout is left as it is (SIGPIPE at its default, as before).
#[cfg(unix)]
pub fn shield_stdout() -> Option<StdoutShield> {
    use std::io::{Read, Write};
    use std::os::fd::FromRawFd;
    // SAFETY: plain descriptor calls; every descriptor created here is
    // owned by exactly one `File` below or closed on the error paths.
    unsafe {
        let mut st: libc::stat = std::mem::zeroed();
        if libc::fstat(1, &mut st) != 0 || st.st_mode & libc::S_IFMT != libc::S_IFIFO {
            return None;
        }
        let real = libc::fcntl(1, libc::F_DUPFD_CLOEXEC, 3);
        if real < 0 {
            return None;
        }
        let mut fds = [0i32; 2];
        if libc::pipe(fds.as_mut_ptr()) != 0 {
            libc::close(real);
            return None;
        }
        if libc::dup2(fds[1], 1) < 0 {
            libc::close(real);
            libc::close(fds[0]);
            libc::close(fds[1]);
            return None;
        }
        libc::close(fds[1]);
        libc::fcntl(fds[0], libc::F_SETFD, libc::FD_CLOEXEC);
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
        let mut from = std::fs::File::from_raw_fd(fds[0]);
        let mut to = std::fs::File::from_raw_fd(real);
        let (tx, done) = std::sync::mpsc::channel();
        let spawned = std::thread::Builder::new()
            .name("stdout".into())
            .spawn(move || {
                let mut buf = vec![0u8; 1 << 16];
                let mut cut = false;
                loop {
                    match from.read(&mut buf) {
                        Ok(0) => break,
                        Ok(n) => {
                            if !cut && to.write_all(&buf[..n]).is_err() {
                                cut = true;
                            }
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(_) => break,
                    }
                }
                let _ = tx.send(cut);
            });
        if spawned.is_err() {
            return None;
        }
        Some(StdoutShield { done })
    }
}

#[cfg(unix)]
impl StdoutShield {
    /// Flush what was printed through to the real stdout (waiting at most
    /// 2 s: a spawned viewer may hold the pipe open); a line on stderr if the
    /// reader had gone and the printed text was cut (the files are complete).
    pub fn finish(self) {
        use std::io::Write;
        let _ = std::io::stdout().flush();
        // SAFETY: pointing descriptor 1 at /dev/null closes the pipe's
        // write end, so the copying thread reads its end and stops.
        unsafe {
            let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
            if null >= 0 {
                libc::dup2(null, 1);
                libc::close(null);
            }
        }
        if let Ok(true) = self.done.recv_timeout(std::time::Duration::from_secs(2)) {
            eprintln!(
                "note: stdout was closed early: the printed text was cut (file outputs are complete)"
            );
        }
    }
}

/// The budget and the `--estimate` flag of this invocation.
static BUDGET: std::sync::OnceLock<(gearscope::budget::Budget, bool)> = std::sync::OnceLock::new();

/// Write the output `path` (if given) with `write`, then say so unless `quiet`.
fn write_and_tell(
    path: Option<&PathBuf>,
    quiet: bool,
    write: impl FnOnce(&PathBuf) -> Result<()>,
) -> Result<()> {
    if let Some(p) = path {
        write(p)?;
        if !quiet {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// Refuse `e` beyond the budget (exit code 2); print it with `--estimate`.
fn within_budget(command: &str, e: &gearscope::budget::Estimate) -> Result<()> {
    let (budget, show) = BUDGET.get().copied().unwrap_or_default();
    if show {
        eprintln!("work estimate of {command}:\n{}", e.table());
    }
    e.check(command, &budget)?;
    Ok(())
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compute healthy and faulty runs and save them as a Rerun recording (default command).
    Run(RunArgs),
    /// Print the derived geometry and every inconsistency in the given data.
    Check(CheckArgs),
    /// Build the 3D meshes; report mass properties and interference; write STL files.
    Geometry(GeometryArgs),
    /// Time-varying mesh stiffness, healthy and faulty, beside ISO 6336.
    Stiffness(StiffnessArgs),
    /// Static loaded tooth contact (gaps outside the path, load sharing):
    /// loaded transmission error, loaded contact ratio, the largest load share
    /// of one pair and the extended contact reached, for one or several torques.
    Contact(ContactArgs),
    /// The frequency response by continuation: for each speed the settled response started from
    /// the previous speed's final state, swept up and down (RMS and peak DTE, dynamic factor,
    /// contact loss, jumps and hysteresis), for one or several torques in parallel.
    Response(ResponseArgs),
    /// A speed ramp during the record (run-up or coast-down) from the static state at the first
    /// speed, with a simulated tachometer; the order tracking of the record (the mesh orders'
    /// share of the averaged signal, with and without the tachometer); the record as CSV.
    Runup(RunUpArgs),
    /// Two runs in one recording, overlaid (A's gears in 3D). Each is a run file or a preset name.
    Compare(CompareArgs),
    /// Run a parameter sweep in parallel; write one table (CSV and JSON Lines) and a recording.
    Sweep(SweepArgs),
    /// Join the JSON Lines tables of sweep shards into one table.
    Merge(MergeArgs),
    /// Write a course as a static site: lessons computed from runs, their recordings and the
    /// version-matched web viewer (no internet needed); --serve serves it on the loopback.
    Publish(PublishArgs),
    /// Diagnose a measured signal (CSV, WAV, MAT): speed refined or tracked, spectra, sidebands, envelope, cepstrum, indicators; the dashboard.
    Analyze(AnalyzeArgs),
    /// List the built-in presets.
    Presets,
    /// Print a preset as a starting run file.
    Config {
        /// Preset to print.
        #[arg(long, default_value = "seed")]
        preset: String,
    },
}

/// Where the run description comes from.
#[derive(Debug, Args, Clone, Default)]
pub struct Source {
    /// Run file (TOML). Default: the `seed` preset.
    pub config: Option<PathBuf>,
    /// Built-in preset (see `gearscope presets`).
    #[arg(long, conflicts_with = "config")]
    pub preset: Option<String>,
}

/// What the report commands (`check`, `stiffness`, `contact`, `geometry`)
/// read, and how they print their figures.
#[derive(Debug, Args, Clone, Default)]
pub struct Report {
    #[command(flatten)]
    pub source: Source,
    /// Print the figures as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, Default, clap::ValueEnum)]
pub enum LayoutArg {
    /// 3D gears and plane of action first.
    #[default]
    Teach,
    /// Responses and spectra first.
    Diagnose,
    /// Each response full width: the conditions (and runs) overlaid, each
    /// on its own range, the fault's own effect and the difference in tabs
    /// (the default of `compare`).
    Compare,
}

#[cfg(feature = "viz")]
impl From<LayoutArg> for gearscope::viz::Layout {
    fn from(l: LayoutArg) -> Self {
        match l {
            LayoutArg::Teach => gearscope::viz::Layout::Teach,
            LayoutArg::Diagnose => gearscope::viz::Layout::Diagnose,
            LayoutArg::Compare => gearscope::viz::Layout::Compare,
        }
    }
}

/// An error the user caused (bad argument, output folder missing): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// 2 for bad input, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        #[cfg(feature = "viz")]
        if cause.is::<gearscope::viz::UnknownView>() || cause.is::<gearscope::viz::NoViewer>() {
            return 2;
        }
        if cause.is::<ConfigError>()
            || cause.is::<UsageError>()
            || cause.is::<gearscope::budget::BudgetError>()
        {
            return 2;
        }
        // A run the inputs make impossible (too stiff, too large) is bad input too.
        if let Some(d) = cause.downcast_ref::<gearscope::dynamics::DynamicsError>()
            && matches!(
                d,
                gearscope::dynamics::DynamicsError::StepTooCoarse { .. }
                    | gearscope::dynamics::DynamicsError::TooStiff { .. }
                    | gearscope::dynamics::DynamicsError::TooManySamples { .. }
            )
        {
            return 2;
        }
        if let Some(o) = cause.downcast_ref::<OutputError>() {
            return match o {
                OutputError::NoFolder { .. }
                | OutputError::NotAFile { .. }
                | OutputError::NameTooLong { .. } => 2,
                // The user's output location: missing, not writable, full.
                OutputError::Io { source, .. } => match source.kind() {
                    std::io::ErrorKind::PermissionDenied
                    | std::io::ErrorKind::NotFound
                    | std::io::ErrorKind::ReadOnlyFilesystem
                    | std::io::ErrorKind::StorageFull
                    | std::io::ErrorKind::QuotaExceeded => 2,
                    _ => 1,
                },
            };
        }
    }
    1
}

/// The refusal of a build without the `viz` feature to write `what` (exit code 2).
#[cfg_attr(feature = "viz", allow(dead_code))]
pub(crate) fn no_viz(what: &str) -> anyhow::Error {
    UsageError(format!(
        "this gearscope was built without the `viz` feature; rebuild with default features to write {what}"
    ))
    .into()
}

/// A run or sweep file's text, bounded ([`gearscope::io::MAX_TEXT_INPUT_BYTES`]:
/// `/dev/zero` or a FIFO is refused at the limit, not read until memory runs out).
pub(crate) fn read_text_input(path: &Path, what: &str) -> Result<String> {
    gearscope::io::read_text_bounded(
        path,
        gearscope::io::MAX_TEXT_INPUT_BYTES,
        &format!("the largest {what} read"),
    )
    .map_err(|e| UsageError(e.to_string()).into())
}

pub fn load(source: &Source) -> Result<Case> {
    match (&source.config, &source.preset) {
        (Some(path), _) => {
            let text = read_text_input(path, "run file")?;
            Ok(Case::from_toml(&text).with_context(|| format!("{}", path.display()))?)
        }
        (None, Some(name)) => Ok(Case::from_preset(name)?),
        (None, None) => Ok(Case::from_preset("seed")?),
    }
}

/// The most `--mesh` stages of `analyze`.
pub const MAX_STAGES: usize = 32;

/// The numbers of a parsed command line, checked before any work: budgets,
/// shards, torques, speeds, tooth counts (one line each, exit code 2).
#[rustfmt::skip] // a table: one check a line
pub fn check_numbers(cli: &Cli) -> Result<()> {
    // (flag, value, allowed, the allowed range as the message writes it)
    let (mem, min) = (cli.max_memory_gb, cli.max_minutes);
    let mut checks: Vec<(&str, f64, bool, &str)> = vec![
        ("--max-memory-gb", mem, mem > 0.0 && mem <= 1e6, "(0, 1000000]"),
        ("--max-minutes", min, min > 0.0 && min <= 1e8, "(0, 100000000]"),
    ];
    match &cli.command {
        Some(Command::Sweep(a)) => {
            if let Some(s) = &a.shard {
                parse_shard(s)?;
            }
        }
        Some(Command::Contact(a)) => {
            for &t in &a.torque_nm {
                checks.push(("--torque-nm", t, t > 0.0 && t <= 1e6, "(0, 1e6] N·m"));
            }
        }
        Some(Command::Response(a)) => {
            for &t in &a.torque_nm {
                checks.push(("--torque-nm", t, t > 0.0 && t <= 1e6, "(0, 1e6] N·m"));
            }
            let n = a.torque_nm.len() as f64;
            checks.push(("--torque-nm (count)", n, n <= 64.0, "at most 64 torques"));
        }
        Some(Command::Runup(a)) => {
            if let Some(t) = a.torque_nm {
                checks.push(("--torque-nm", t, t > 0.0 && t <= 1e6, "(0, 1e6] N·m"));
            }
            let (s, h, n) = (a.seconds, a.hold_s, f64::from(a.tach_ppr));
            checks.extend([
                ("--seconds", s, s > 0.0 && s <= 600.0, "(0, 600] s"),
                ("--hold-s", h, (0.0..=60.0).contains(&h), "[0, 60] s"),
                ("--tach-ppr", n, (1.0..=1024.0).contains(&n), "1 to 1024"),
            ]);
        }
        Some(Command::Analyze(a)) => {
            let (rpm, teeth, search, pulses) = (a.rpm, a.teeth, a.rpm_search, a.pulses_per_rev);
            checks.extend([
                ("--rpm", rpm, rpm > 0.0 && rpm <= 1e5, "(0, 100000] rpm"),
                ("--teeth", f64::from(teeth), (2..=1000).contains(&teeth), "[2, 1000]"),
                ("--rpm-search", search, (0.0..=20.0).contains(&search), "[0, 20] percent"),
                ("--pulses-per-rev", pulses as f64, (1..=10_000).contains(&pulses), "[1, 10000]"),
                // Each stage adds its lines to the speed comb and the marks: a
                // train of more is no gearbox (40 000 stages ran for minutes).
                ("--mesh (stages)", a.mesh.len() as f64, a.mesh.len() <= MAX_STAGES, "[0, 32] stages"),
            ]);
            if let Some(fs) = a.sample_rate {
                checks.push(("--sample-rate", fs, fs > 0.0 && fs <= 1e9, "(0, 1e9] Hz"));
            }
        }
        _ => {}
    }
    match checks.iter().find(|(_, v, ok, _)| !(v.is_finite() && *ok)) {
        Some((flag, v, _, range)) => bail!(UsageError(format!("{flag} = {v}: allowed range is {range}"))),
        None => Ok(()),
    }
}

pub fn run(cli: Cli) -> Result<()> {
    check_numbers(&cli)?;
    let budget = gearscope::budget::Budget {
        memory_bytes: cli.max_memory_gb * 1e9,
        seconds: cli.max_minutes * 60.0,
    };
    let _ = BUDGET.set((budget, cli.estimate));
    match cli.command.unwrap_or(Command::Run(RunArgs {
        out: PathBuf::from("gearscope.rrd"),
        ..Default::default()
    })) {
        Command::Run(a) => cmd_run(a),
        Command::Check(a) => cmd_check(a),
        Command::Geometry(a) => cmd_geometry(a),
        Command::Stiffness(a) => cmd_stiffness(a),
        Command::Contact(a) => cmd_contact(a),
        Command::Response(a) => cmd_response(a),
        Command::Runup(a) => cmd_runup(a),
        Command::Analyze(a) => cmd_analyze(a),
        Command::Compare(a) => cmd_compare(a),
        Command::Sweep(a) => cmd_sweep(a),
        Command::Merge(a) => cmd_merge(a),
        Command::Publish(a) => cmd_publish(a),
        Command::Presets => {
            for (name, desc, _) in gearscope::presets::PRESETS {
                println!("{name:<15} {desc}");
            }
            Ok(())
        }
        Command::Config { preset } => {
            let text = gearscope::presets::get(&preset).ok_or_else(|| {
                ConfigError::UnknownPreset(preset.clone(), gearscope::presets::names().join(", "))
            })?;
            print!("{text}");
            Ok(())
        }
    }
}

/// A folder argument: created (with its parents) when it does not exist, as
/// users expect of an output folder; a path that is a file is refused.
fn ensure_folder(flag: &str, dir: &Path) -> Result<()> {
    if dir.is_dir() {
        return Ok(());
    }
    if dir.exists() {
        bail!(UsageError(format!(
            "{flag}: `{}` is a file, not a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        UsageError(format!(
            "{flag}: cannot create folder `{}`: {e}",
            dir.display()
        ))
    })?;
    Ok(())
}

/// One warning line on stderr, written with one call: stderr is unbuffered
/// and `eprintln!` writes its pieces separately, so with stdout and stderr on
/// one pipe (`2>&1 | tee`) the tables could land inside the line.
pub(crate) fn warn(message: &str) {
    use std::io::Write;
    let line = format!("warning: {message}\n");
    let _ = std::io::stderr().write_all(line.as_bytes());
}

/// A spinner on stderr naming the current stage (hidden with `--quiet` or
/// when stderr is not a terminal).
fn spinner(quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new_spinner();
    b.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    b.enable_steady_tick(std::time::Duration::from_millis(120));
    b
}

/// A run file if `what` is an existing path, else a preset name.
fn load_either(what: &str) -> Result<Case> {
    let path = Path::new(what);
    if path.is_file() {
        load(&Source {
            config: Some(path.to_path_buf()),
            preset: None,
        })
    } else if gearscope::presets::get(what).is_some() {
        Ok(Case::from_preset(what)?)
    } else {
        Err(UsageError(format!(
            "`{what}` is neither a file nor a preset (presets: {})",
            gearscope::presets::names().join(", ")
        ))
        .into())
    }
}
