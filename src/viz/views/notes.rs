//! The notes: a guide in plain words (the case, then one paragraph per view
//! with this case's figures), the condition indicators, the consistency report.

use anyhow::Result;
use rerun::blueprint::{ContainerLike, TextDocumentView};

use crate::viz::Ctx;
use crate::viz::board::Board;
use crate::viz::paths;

pub fn view(_ctx: &Ctx, b: &mut Board) -> ContainerLike {
    let tab = |b: &mut Board, name: &str, key: &str| {
        b.view(
            name,
            TextDocumentView::new(name).with_origin(format!("/{}", paths::join(paths::NOTES, key))),
            Vec::new(),
        )
    };
    let children = vec![
        tab(b, "What to look at", "guide"),
        tab(b, "Indicators", "indicators"),
        tab(b, "Consistency report", "consistency"),
    ];
    b.tabs(children)
}

/// The indicators of every run in two tables: each run's faulty / healthy
/// ratio (what its fault does), and each run / A of the faulty (or healthy)
/// values.
fn side_by_side(ctx: &Ctx) -> String {
    use crate::report::sig4;
    fn cond(r: &crate::analysis::RunResult) -> &crate::analysis::Condition {
        r.faulty.as_ref().unwrap_or(&r.healthy)
    }
    let row = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    let rule = |n: usize| format!("|{}\n", "---|".repeat(n));
    let a = &ctx.runs[0];
    let mut s = String::from("# Side by side\n\nFaulty / healthy, each run:\n\n");
    let mut head = vec!["indicator".to_string()];
    head.extend(ctx.runs.iter().map(|r| r.name.clone()));
    s += &row(head);
    s += &rule(ctx.runs.len() + 1);
    for d in &crate::signal::INDICATORS {
        let mut cells = vec![d.label.to_string()];
        cells.extend(ctx.runs.iter().map(|r| match &r.result.faulty {
            Some(f) => sig4((d.get)(&f.indicators) / (d.get)(&r.result.healthy.indicators)),
            None => "–".into(),
        }));
        s += &row(cells);
    }
    s += &format!("\nEach run / {}:\n\n", a.name);
    let mut head = vec!["indicator".to_string()];
    head.extend(
        ctx.runs[1..]
            .iter()
            .map(|r| format!("{} / {}", r.name, a.name)),
    );
    s += &row(head);
    s += &rule(ctx.runs.len());
    for d in &crate::signal::INDICATORS {
        let base = (d.get)(&cond(a.result).indicators);
        let mut cells = vec![d.label.to_string()];
        cells.extend(
            ctx.runs[1..]
                .iter()
                .map(|r| sig4((d.get)(&cond(r.result).indicators) / base)),
        );
        s += &row(cells);
    }
    s += "\nEach run's own table follows.\n\n";
    s
}

/// The guide: each run's case in words, then what each view shows.
pub fn guide(ctx: &Ctx) -> String {
    use super::{gears, plane, spectra, spectrogram, stiffness, time};
    let mut g = String::new();
    if ctx.comparing() {
        const NAMES: [(&str, &str); 6] = [
            ("green", "red"),
            ("blue", "orange"),
            ("dark purple", "reddish purple"),
            ("dark blue", "sky blue"),
            ("olive", "yellow"),
            ("dark green", "bluish green"),
        ];
        let who: Vec<String> = ctx
            .runs
            .iter()
            .zip(crate::viz::RUN_KEYS)
            .map(|(r, k)| format!("{} ({})", r.name, k.to_uppercase()))
            .collect();
        let colours: Vec<String> = ctx
            .runs
            .iter()
            .zip(NAMES)
            .map(|(r, (h, f))| format!("{} healthy {h}, faulty {f}", r.name))
            .collect();
        g += &format!(
            "# Comparison: {}\n\nColours: {}. The 3D views and the plane of action show {}.\n\n",
            who.join(", "),
            colours.join("; "),
            ctx.runs[0].name
        );
    }
    for run in &ctx.runs {
        let md = crate::analysis::markdown_summary(run.case, run.result);
        // The case part of the summary (title, pair, speed, fault in words);
        // the views are explained below, once.
        let head = md.guide.split("## What to look at").next().unwrap_or("");
        if ctx.comparing() {
            g += &format!("## {}\n\n", run.name);
            g += &head.replacen("# ", "### ", 1);
        } else {
            g += head;
        }
    }
    g += "## What to look at\n\n";
    for p in [
        gears::guide(ctx),
        plane::guide(ctx),
        stiffness::guide(ctx),
        time::guide(ctx),
        spectra::guide(ctx),
        spectrogram::guide(ctx),
    ] {
        if !p.is_empty() {
            g += &format!("- {p}\n");
        }
    }
    g += "\nThe tab *Indicators* lists the condition indicators of each condition; *Consistency report* compares the paper's numbers with this model.\n";
    for run in &ctx.runs {
        let md = crate::analysis::markdown_summary(run.case, run.result);
        if let Some(rest) = md.guide.split("## Headline figures").nth(1) {
            if ctx.comparing() {
                g += &format!("\n## {}: headline figures{rest}", run.name);
            } else {
                g += &format!("\n## Headline figures{rest}");
            }
        }
    }
    g
}

pub fn log(rec: &rerun::RecordingStream, ctx: &Ctx) -> Result<()> {
    rec.log_static(
        paths::join(paths::NOTES, "guide"),
        &rerun::TextDocument::from_markdown(guide(ctx)),
    )?;
    let mut ind = String::new();
    if ctx.comparing() {
        ind += &side_by_side(ctx);
    }
    let mut cons = String::new();
    for run in &ctx.runs {
        let md = crate::analysis::markdown_summary(run.case, run.result);
        if ctx.comparing() {
            ind += &format!("## {}\n", run.name);
            cons += &format!("## {}\n\n", run.name);
        }
        ind += &md.indicators;
        cons += &run.report.to_markdown();
    }
    rec.log_static(
        paths::join(paths::NOTES, "indicators"),
        &rerun::TextDocument::from_markdown(ind),
    )?;
    rec.log_static(
        paths::join(paths::NOTES, "consistency"),
        &rerun::TextDocument::from_markdown(cons),
    )?;
    Ok(())
}
