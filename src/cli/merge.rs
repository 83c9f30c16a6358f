//! `gearscope merge`: the shards of a sweep joined into one table.

use super::*;

#[derive(Debug, Args)]
pub(crate) struct MergeArgs {
    /// Shard tables (JSON Lines) to join.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output prefix: writes PREFIX.csv and PREFIX.jsonl.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
}

pub(crate) fn cmd_merge(a: MergeArgs) -> Result<()> {
    // The tables are read whole: their size on disk bounds the memory.
    let bytes: u64 = a
        .shards
        .iter()
        .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
        .sum();
    within_budget("merge", &gearscope::budget::tables(bytes as f64))?;
    let mut axes: Option<Vec<String>> = None;
    let mut rows = Vec::new();
    // A shard that is not a regular file (`/dev/zero`, a FIFO) has no size to
    // estimate from: every shard is read within what the memory budget leaves
    // (the rows take about as much again as their text).
    let (budget, _) = BUDGET.get().copied().unwrap_or_default();
    let mut left = (budget.memory_bytes / 2.0) as u64;
    for f in &a.shards {
        let text = gearscope::io::read_text_bounded(
            f,
            left,
            "what the memory budget leaves for the shards; raise it with --max-memory-gb",
        )
        .map_err(|e| UsageError(e.to_string()))?;
        left = left.saturating_sub(text.len() as u64);
        let (ax, r) = gearscope::sweep::read_jsonl(&text)
            .map_err(|e| UsageError(format!("{}: {e}", f.display())))?;
        match &axes {
            Some(x) if *x != ax => bail!(UsageError(format!(
                "{}: axes {ax:?} differ from {x:?}",
                f.display()
            ))),
            _ => axes = Some(ax),
        }
        rows.extend(r);
    }
    rows.sort_by_key(|r| r.index);
    let before = rows.len();
    rows.dedup_by_key(|r| r.index);
    if rows.len() != before {
        bail!(UsageError(format!(
            "{} points appear in more than one shard",
            before - rows.len()
        )));
    }
    let axes = axes.unwrap_or_default();
    write_tables(&a.out, &axes, &rows)?;
    eprintln!(
        "merged {} points from {} shards into {}.csv and .jsonl",
        rows.len(),
        a.shards.len(),
        a.out.display()
    );
    Ok(())
}
