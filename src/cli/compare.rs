//! `gearscope compare`: two runs in one recording.

use super::*;

#[derive(Debug, Args)]
pub(crate) struct CompareArgs {
    /// First run: a TOML file or a preset name.
    pub a: String,
    /// Second run: a TOML file or a preset name.
    pub b: String,
    /// Output recording.
    #[arg(long, default_value = "compare.rrd")]
    pub out: PathBuf,
    /// Dashboard layout stored in the recording.
    #[arg(long, value_enum, default_value = "compare")]
    pub layout: LayoutArg,
    /// Open the recording on this view: its tab is selected (a part of its
    /// name, case-insensitive, e.g. "whole record", "spectrogram", "cepstrum").
    #[arg(long, value_name = "VIEW")]
    pub show: Option<String>,
    /// Start a viewer and stream to it instead of writing a file.
    #[arg(long)]
    pub spawn: bool,
    /// Print nothing but errors: no progress or tables (for scripts).
    #[arg(long)]
    pub quiet: bool,
}

/// The legend name of a run given as `arg`: the preset name, or the file's stem.
#[cfg(feature = "viz")]
fn run_name(arg: &str) -> String {
    std::path::Path::new(arg)
        .file_stem()
        .map_or_else(|| arg.to_string(), |s| s.to_string_lossy().into_owned())
}

#[cfg(feature = "viz")]
pub(crate) fn cmd_compare(a: CompareArgs) -> Result<()> {
    let (ca, cb) = (load_either(&a.a)?, load_either(&a.b)?);
    let e = gearscope::budget::run(&ca).and(gearscope::budget::run(&cb));
    within_budget("compare", &e)?;
    let sink = if a.spawn {
        gearscope::viz::Sink::Spawn
    } else {
        gearscope::io::check_writable_target(&a.out)?;
        gearscope::viz::Sink::File(a.out.clone())
    };
    let look = gearscope::viz::Look {
        layout: a.layout.into(),
        show: a.show.clone(),
    };
    let bar = spinner(a.quiet);
    let names = [run_name(&a.a), run_name(&a.b)];
    let names = if names[0] == names[1] {
        [format!("A {}", names[0]), format!("B {}", names[1])]
    } else {
        names
    };
    let (ra, rb) =
        gearscope::viz::record_compare([&ca, &cb], [&names[0], &names[1]], &sink, &look, &|s| {
            bar.set_message(s.to_string())
        })?;
    bar.finish_and_clear();
    if !a.quiet {
        for ((name, c, r), legend) in [("A", &ca, &ra), ("B", &cb, &rb)].into_iter().zip(&names) {
            println!(
                "{name} ({legend}): {}\n{}",
                c.title,
                gearscope::analysis::headline_table(c, r)
            );
        }
        // Each run's warnings, as `run` prints them, named by run.
        for ((name, r), legend) in [("A", &ra), ("B", &rb)].into_iter().zip(&names) {
            for w in &r.warnings {
                eprintln!("warning: {name} ({legend}): {w}");
            }
        }
        if !a.spawn {
            eprintln!("wrote {}", a.out.display());
        }
    }
    Ok(())
}

#[cfg(not(feature = "viz"))]
pub(crate) fn cmd_compare(a: CompareArgs) -> Result<()> {
    // Still validate both inputs, so a bad file is reported as such.
    load_either(&a.a)?;
    load_either(&a.b)?;
    Err(super::no_viz("recordings"))
}
