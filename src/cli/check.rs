//! `gearscope check`: the derived geometry and every inconsistency in the given data.

use super::*;

#[derive(Debug, Args)]
pub(crate) struct CheckArgs {
    #[command(flatten)]
    pub report: Report,
    /// Treat warnings as errors (exit code 2).
    #[arg(long)]
    pub strict: bool,
}

pub(crate) fn cmd_check(a: CheckArgs) -> Result<()> {
    let case = load(&a.report.source)?;
    let report = gearscope::report::consistency(&case);
    if a.report.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    if a.strict && report.warnings() > 0 {
        return Err(UsageError(format!(
            "--strict: {} warning(s) in the consistency report",
            report.warnings()
        ))
        .into());
    }
    Ok(())
}
