//! `gearscope publish DIR`: a course as a static site (landing page, one
//! page per lesson, the recordings, the version-matched Rerun web viewer),
//! all from the binary's own assets; `--serve` serves it on the loopback.

use std::path::{Path, PathBuf};

#[cfg(feature = "viz")]
use anyhow::Context;
use anyhow::Result;
use clap::Args;

use super::*;
#[cfg(feature = "viz")]
use gearscope::course::MeasuredLesson;
use gearscope::course::{self, Course};

#[derive(Debug, Args)]
pub struct PublishArgs {
    /// Folder to write the site into (created; files of a former course in it are replaced).
    pub dir: PathBuf,
    /// A lessons file of your own (TOML: title, intro, [[lesson]] with title, cases,
    /// also, text, show, layout, chart, [[lesson.question]] ask/answer, and
    /// optionally [lesson.grow] (base, keys, values, label, indicators, rise: a
    /// fault grown over sizes) or [lesson.measured] (file, baseline, rpm, teeth,
    /// column, simulate, seconds: a record analysed as `analyze` does; file
    /// "synthetic" or "synthetic-healthy" for the built-in records); see
    /// assets/course/course.toml). Default: the built-in course.
    #[arg(long, value_name = "FILE")]
    pub lessons: Option<PathBuf>,
    /// After writing, serve the folder on http://127.0.0.1:PORT/ until interrupted.
    #[arg(long)]
    pub serve: bool,
    /// Port for --serve.
    #[arg(long, default_value_t = 8000, requires = "serve")]
    pub port: u16,
    /// Serve the folder as it is, without writing it again.
    #[arg(long, requires = "serve")]
    pub no_write: bool,
    /// No progress bar or summary.
    #[arg(long)]
    pub quiet: bool,
}

/// The course to publish: the built-in one or the file's.
fn course_of(a: &PublishArgs) -> Result<Course> {
    let text = match &a.lessons {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| UsageError(format!("--lessons `{}`: cannot read: {e}", p.display())))?,
        None => course::BUILT_IN.to_string(),
    };
    Course::from_toml(&text).map_err(|e| UsageError(e.to_string()).into())
}

/// A measured lesson's file is copied into the site for the students to
/// download: at most this many bytes (a site a student loads stays small).
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
const MAX_COPIED_BYTES: u64 = 100 << 20;

/// What a lesson's recording is made of, checked before any work.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
enum Plan {
    /// Cases (one, or two to six compared), further cases, the layout.
    Runs(
        Vec<gearscope::config::Case>,
        Vec<gearscope::config::Case>,
        LayoutArg,
    ),
    /// A measured record's dashboard in its layout.
    Measured(super::analyze::DashboardArg),
}

#[cfg_attr(not(feature = "viz"), allow(dead_code))]
fn dashboard_of(s: Option<&str>, lesson: usize) -> Result<super::analyze::DashboardArg> {
    use super::analyze::DashboardArg as D;
    Ok(match s {
        None | Some("dashboard") => D::Dashboard,
        Some("spectra") => D::Spectra,
        Some("trend") => D::Trend,
        Some(other) => {
            return Err(UsageError(format!(
                "lessons file: lesson {lesson}: layout = \"{other}\"; allowed for a measured lesson: dashboard, spectra, trend"
            ))
            .into());
        }
    })
}

#[cfg_attr(not(feature = "viz"), allow(dead_code))]
fn layout_of(s: Option<&str>, lesson: usize) -> Result<LayoutArg> {
    Ok(match s {
        None | Some("teach") => LayoutArg::Teach,
        Some("diagnose") => LayoutArg::Diagnose,
        Some("compare") => LayoutArg::Compare,
        Some(other) => {
            return Err(UsageError(format!(
                "lessons file: lesson {lesson}: layout = \"{other}\"; allowed: teach, diagnose, compare"
            ))
            .into());
        }
    })
}

#[cfg(feature = "viz")]
pub(crate) fn cmd_publish(a: PublishArgs) -> Result<()> {
    if !a.no_write {
        write_site(&a)?;
    }
    if a.serve {
        serve(&a.dir, a.port)?;
    }
    Ok(())
}

#[cfg(not(feature = "viz"))]
pub(crate) fn cmd_publish(a: PublishArgs) -> Result<()> {
    course_of(&a)?;
    Err(super::no_viz(
        "a course (its recordings and the web viewer)",
    ))
}

/// Every lesson's cases, files and layout checked, and the work estimated, before any work.
#[cfg(feature = "viz")]
fn plan(c: &Course) -> Result<(Vec<Plan>, gearscope::budget::Estimate)> {
    let mut lessons = Vec::new();
    let mut e = gearscope::budget::Estimate::default();
    for (i, l) in c.lessons.iter().enumerate() {
        let context = || format!("lessons file: lesson {}", i + 1);
        let load = |names: &[String]| {
            names
                .iter()
                .map(|n| load_either(n))
                .collect::<Result<Vec<_>>>()
                .with_context(context)
        };
        if let Some(g) = &l.grow {
            let base = load_either(&g.base).with_context(context)?;
            e = e.and(gearscope::budget::run(&base).times(g.values.len() as f64, false));
        }
        let plan = match &l.measured {
            Some(m) => {
                for f in m.baseline.iter().chain([&m.file]) {
                    if MeasuredLesson::synthetic(f).is_none() && !Path::new(f).is_file() {
                        return Err(UsageError(format!(
                            "lessons file: lesson {}: measured file `{f}` is not a readable file; allowed: a file, `{}` or `{}`",
                            i + 1,
                            course::measured::SYNTHETIC,
                            course::measured::SYNTHETIC_HEALTHY
                        ))
                        .into());
                    }
                }
                if let Some(s) = &m.simulate {
                    e = e.and(gearscope::budget::run(
                        &load_either(s).with_context(context)?,
                    ));
                }
                Plan::Measured(dashboard_of(l.layout.as_deref(), i + 1)?)
            }
            None => {
                let (cases, also) = (load(&l.cases)?, load(&l.also)?);
                for k in cases.iter().chain(&also) {
                    e = e.and(gearscope::budget::run(k));
                }
                Plan::Runs(cases, also, layout_of(l.layout.as_deref(), i + 1)?)
            }
        };
        lessons.push(plan);
    }
    Ok((lessons, e))
}

#[cfg(feature = "viz")]
fn write_site(a: &PublishArgs) -> Result<()> {
    let c = course_of(a)?;
    let (lessons, e) = plan(&c)?;
    within_budget("publish", &e)?;
    let cache = gearscope::analysis::Cache::default();
    std::fs::create_dir_all(a.dir.join("recordings"))
        .and_then(|()| std::fs::create_dir_all(a.dir.join("viewer")))
        .map_err(|e| {
            UsageError(format!(
                "{}: cannot create the folder: {e}",
                a.dir.display()
            ))
        })?;
    let bar = spinner(a.quiet);
    let mut summary = Vec::new();
    let mut json = Vec::new();
    for (i, (l, plan)) in c.lessons.iter().zip(&lessons).enumerate() {
        let progress = |s: &str| bar.set_message(format!("lesson {}: {s}", i + 1));
        let (figs, extra) = match (plan, &l.measured) {
            (Plan::Measured(layout), Some(m)) => {
                progress("the measured record");
                measured_lesson(m, l, i, &a.dir, *layout)?
            }
            (Plan::Runs(cases, also, layout), _) => {
                runs_lesson(l, i, (cases, also, *layout), &a.dir, &cache, &progress)?
            }
            (Plan::Measured(_), None) => continue,
        };
        let rec = a.dir.join(course::recording_file(i));
        let mb = std::fs::metadata(&rec).map_or(0.0, |m| m.len() as f64 / 1e6);
        let html = course::lesson_html(&c, i, &figs, extra.as_deref(), mb)
            .map_err(|e| UsageError(e.to_string()))?;
        gearscope::io::write_string_atomic(&a.dir.join(course::lesson_file(i)), &html)?;
        summary.push(format!(
            "  lesson {}: {} ({mb:.1} MB recording)",
            i + 1,
            l.title
        ));
        json.push(lesson_json(l, i, &figs));
    }
    bar.finish_and_clear();
    let version = env!("CARGO_PKG_VERSION");
    let w = |name: &str, text: &str| gearscope::io::write_string_atomic(&a.dir.join(name), text);
    w("index.html", &course::landing_html(&c, version))?;
    w("style.css", course::STYLE)?;
    w(
        "course.json",
        &serde_json::to_string_pretty(&serde_json::json!({"title": c.title, "lessons": json}))?,
    )?;
    write_viewer(&a.dir.join("viewer"))?;
    if !a.quiet {
        println!("{}: {} lessons", c.title, c.lessons.len());
        for s in &summary {
            println!("{s}");
        }
        println!(
            "site: {} ({:.1} MB, of which the web viewer {:.1} MB); open {}/index.html through a web server (`gearscope publish {} --serve --no-write`)",
            a.dir.display(),
            dir_size(&a.dir) as f64 / 1e6,
            dir_size(&a.dir.join("viewer")) as f64 / 1e6,
            a.dir.display(),
            a.dir.display()
        );
    }
    Ok(())
}

/// The script the site's viewer page runs first: it answers the viewer's
/// question for the system's colour scheme (`matchMedia("(prefers-color-scheme:
/// dark)")`, which the viewer's eframe shell asks at start and listens to)
/// with "dark", whatever the student's system says, so the recordings, whose
/// self-drawn labels are white, open in the dark theme they are drawn for.
/// The viewer's own theme menu still switches it.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
const DARK_SCRIPT: &str = "<script>(function(){const mm=window.matchMedia.bind(window);window.matchMedia=function(q){if(/prefers-color-scheme/.test(q)){return {matches:/dark/.test(q),media:q,onchange:null,addListener(){},removeListener(){},addEventListener(){},removeEventListener(){},dispatchEvent(){return false;}};}return mm(q);};})();</script>";

/// The web viewer's `index.html` with [`DARK_SCRIPT`] first in its head.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
fn dark_viewer_index(index: &[u8]) -> Result<String> {
    let html = std::str::from_utf8(index)
        .map_err(|e| anyhow::anyhow!("the built-in web viewer's index.html is not UTF-8: {e}"))?;
    let at = html
        .find("<head>")
        .map(|i| i + "<head>".len())
        .ok_or_else(|| anyhow::anyhow!("the built-in web viewer's index.html has no <head>"))?;
    Ok(format!("{}{DARK_SCRIPT}{}", &html[..at], &html[at..]))
}

/// A lesson of runs: its recording (one case, or two to six compared), its
/// further cases, its growing fault; returns the figures and the page's
/// picture (with the growth's sweep file to download).
#[cfg(feature = "viz")]
fn runs_lesson(
    l: &course::Lesson,
    i: usize,
    (cases, also, layout): (
        &[gearscope::config::Case],
        &[gearscope::config::Case],
        LayoutArg,
    ),
    dir: &Path,
    cache: &gearscope::analysis::Cache,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<(course::CaseFigures, Option<String>)> {
    use gearscope::viz::{Look, Sink};
    let look = Look {
        layout: layout.into(),
        show: l.show.clone(),
    };
    let sink = Sink::File(dir.join(course::recording_file(i)));
    let mut results = if cases.len() == 1 {
        vec![gearscope::viz::record(&cases[0], &sink, &look, progress)?]
    } else {
        let refs: Vec<&gearscope::config::Case> = cases.iter().collect();
        gearscope::viz::record_compare(&refs, &l.cases, &sink, &look, progress)?
    };
    for k in also {
        results.push(gearscope::analysis::run(k, &Default::default(), progress)?);
    }
    let names: Vec<&String> = l.cases.iter().chain(&l.also).collect();
    let mut figs: course::CaseFigures = names
        .iter()
        .zip(cases.iter().chain(also))
        .zip(&results)
        .map(|((n, k), r)| ((*n).clone(), course::figures(k, r)))
        .collect();
    let runs: Vec<(String, &gearscope::analysis::RunResult)> = names
        .iter()
        .map(|n| (*n).clone())
        .zip(results.iter())
        .collect();
    let mut chart = l.chart.map(|ch| course::chart_svg(ch, &runs));
    if let Some(g) = &l.grow {
        let run = course::grow::run(g, Path::new("."), cache, progress)
            .map_err(|e| UsageError(e.to_string()))?;
        figs.push(("grow".into(), run.figures()));
        let sweep = format!("recordings/lesson-{}-sweep.toml", i + 1);
        gearscope::io::write_string_atomic(&dir.join(&sweep), &g.sweep_toml())?;
        if l.chart == Some(course::Chart::Grow) {
            chart = Some(run.chart_svg());
        }
        chart
            .get_or_insert_default()
            .push_str(&course::downloads_html(
                &[(sweep.as_str(), "the sweep of the sizes")],
                &format!(
                    "gearscope sweep {} --out-dir results/",
                    sweep.trim_start_matches("recordings/")
                ),
                "sweep",
            ));
    }
    Ok((figs, chart))
}

/// The version-matched web viewer from the binary's own assets, its page
/// opening dark ([`dark_viewer_index`]).
#[cfg(feature = "viz")]
fn write_viewer(dir: &Path) -> Result<()> {
    let viewer = re_web_viewer_server::WebViewerData::load(None)
        .map_err(|e| anyhow::anyhow!("the built-in web viewer: {e}"))?;
    let index = dark_viewer_index(viewer.index_html())?;
    for (name, bytes) in [
        ("index.html", index.as_bytes()),
        ("re_viewer.js", viewer.viewer_js()),
        ("re_viewer_bg.wasm", viewer.viewer_wasm()),
        ("sw.js", viewer.sw_js()),
        ("favicon.ico", viewer.favicon()),
        ("apple-touch-icon.png", viewer.apple_touch_icon()),
        ("signed-in.html", viewer.signed_in_html()),
        ("signed-out.html", viewer.signed_out_html()),
    ] {
        gearscope::io::write_bytes_atomic(&dir.join(name), bytes)?;
    }
    Ok(())
}

/// A lesson's entry in `course.json`: its page, recording and figures.
#[cfg(feature = "viz")]
fn lesson_json(l: &course::Lesson, i: usize, figs: &course::CaseFigures) -> serde_json::Value {
    serde_json::json!({
        "title": l.title,
        "page": course::lesson_file(i),
        "recording": course::recording_file(i),
        "figures": figs.iter().map(|(n, m)| (n.clone(), serde_json::to_value(m).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
    })
}

/// A measured lesson: its record and baseline written into the site
/// (`recordings/lesson-N-measured.csv`, `…-baseline.csv`; a teacher's file
/// keeps its extension), analysed as `gearscope analyze` does with the
/// dashboard as the lesson's recording. Returns the figures (`measured`)
/// and the page's downloads with the command that repeats the analysis.
#[cfg(feature = "viz")]
fn measured_lesson(
    m: &MeasuredLesson,
    l: &course::Lesson,
    i: usize,
    dir: &Path,
    layout: super::analyze::DashboardArg,
) -> Result<(course::CaseFigures, Option<String>)> {
    let place = |what: &str, name: &str| -> Result<String> {
        let ext = match MeasuredLesson::synthetic(name) {
            Some(_) => "csv".to_string(),
            None => Path::new(name)
                .extension()
                .map_or_else(|| "csv".to_string(), |e| e.to_string_lossy().into_owned()),
        };
        let rel = format!("recordings/lesson-{}-{what}.{ext}", i + 1);
        match MeasuredLesson::synthetic(name) {
            Some(healthy) => gearscope::io::write_string_atomic(
                &dir.join(&rel),
                &gearscope::measured::synthetic::csv(healthy, m.seconds.unwrap_or(2.0)),
            )?,
            None => {
                let bytes = gearscope::io::read_bounded(
                    Path::new(name),
                    MAX_COPIED_BYTES,
                    "the largest measured file a course copies for its students",
                )
                .map_err(|e| UsageError(format!("lessons file: lesson {}: {e}", i + 1)))?;
                gearscope::io::write_bytes_atomic(&dir.join(&rel), &bytes)?;
            }
        }
        Ok(rel)
    };
    let file = place("measured", &m.file)?;
    let baseline = match &m.baseline {
        Some(b) => Some(place("baseline", b)?),
        None => None,
    };
    let args = super::analyze::AnalyzeArgs {
        file: dir.join(&file),
        rpm: m.rpm,
        teeth: m.teeth,
        sample_rate: None,
        column: m.column.clone(),
        tach: None,
        pulses_per_rev: 1,
        rpm_search: 2.0,
        mesh: Vec::new(),
        window: super::analyze::WindowArg::Hann,
        baseline: baseline.as_ref().map(|b| dir.join(b)),
        welch: None,
        spectrum_csv: None,
        json: false,
        out: Some(dir.join(course::recording_file(i))),
        spawn: false,
        connect: None,
        unit: None,
        show: l.show.clone(),
        layout,
        simulate: m.simulate.clone(),
    };
    let r = super::analyze::analyze_and_write(&args, false)?;
    let figs = vec![(
        "measured".to_string(),
        course::measured::figures(&r.measured, r.baseline.as_ref(), r.na4_star),
    )];
    let short = |p: &str| p.trim_start_matches("recordings/").to_string();
    let mut cmd = format!(
        "gearscope analyze {} --rpm {} --teeth {}",
        short(&file),
        m.rpm,
        m.teeth
    );
    if let Some(c) = &m.column {
        cmd += &format!(" --column {c}");
    }
    if let Some(b) = &baseline {
        cmd += &format!(" --baseline {}", short(b));
    }
    if let Some(s) = &m.simulate {
        cmd += &format!(" --simulate {s}");
    }
    cmd += " --out dash.rrd";
    let mut files = vec![(file.as_str(), "the record")];
    if let Some(b) = &baseline {
        files.push((b.as_str(), "its healthy baseline"));
    }
    Ok((figs, Some(course::downloads_html(&files, &cmd, "analysis"))))
}

/// Bytes of the files under `dir`.
#[cfg(feature = "viz")]
fn dir_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| match e.file_type() {
                    Ok(t) if t.is_dir() => dir_size(&e.path()),
                    Ok(_) => e.metadata().map_or(0, |m| m.len()),
                    Err(_) => 0,
                })
                .sum()
        })
        .unwrap_or(0)
}

/// The content type of a site file by its extension (the viewer's wasm must
/// be `application/wasm` for the browser to compile it streaming).
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("css") => "text/css",
        Some("js") => "text/javascript",
        Some("wasm") => "application/wasm",
        Some("json") => "application/json",
        Some("png") => "image/png",
        Some("svg") => "image/svg+xml",
        Some("ico") => "image/x-icon",
        _ => "application/octet-stream",
    }
}

/// The file under `root` that the request path `url` names, or `None` for
/// a path that leaves the folder (`..`) or names no file.
#[cfg_attr(not(feature = "viz"), allow(dead_code))]
fn file_for(root: &Path, url: &str) -> Option<PathBuf> {
    let path = url.split(['?', '#']).next().unwrap_or("/");
    let mut p = root.to_path_buf();
    for part in path.split('/').filter(|s| !s.is_empty()) {
        if part == ".." || part.contains('\\') {
            return None;
        }
        p.push(part);
    }
    if p.is_dir() {
        p.push("index.html");
    }
    p.is_file().then_some(p)
}

/// Serve `dir` on 127.0.0.1:`port` until interrupted.
#[cfg(feature = "viz")]
fn serve(dir: &Path, port: u16) -> Result<()> {
    if !dir.join("index.html").is_file() {
        return Err(UsageError(format!(
            "{}: no site to serve (no index.html); run `gearscope publish {}` first",
            dir.display(),
            dir.display()
        ))
        .into());
    }
    let server = tiny_http::Server::http(("127.0.0.1", port)).map_err(|e| {
        UsageError(format!(
            "--port {port}: cannot listen on 127.0.0.1:{port}: {e}"
        ))
    })?;
    eprintln!(
        "serving {} on http://127.0.0.1:{port}/ (Ctrl-C stops)",
        dir.display()
    );
    for req in server.incoming_requests() {
        let resp = match file_for(dir, req.url())
            .and_then(|p| std::fs::File::open(&p).ok().map(|f| (p, f)))
        {
            Some((p, f)) => {
                let ct = tiny_http::Header::from_bytes(
                    &b"Content-Type"[..],
                    content_type(&p).as_bytes(),
                )
                .map_err(|()| anyhow::anyhow!("content type header"))?;
                req.respond(tiny_http::Response::from_file(f).with_header(ct))
            }
            None => {
                req.respond(tiny_http::Response::from_string("not found").with_status_code(404))
            }
        };
        if let Err(e) = resp {
            super::warn(&format!("a response failed: {e}"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_viewer_page_runs_the_dark_theme_script_before_anything_else() {
        let page = dark_viewer_index(b"<!doctype html><html><head><title>x</title><script src=\"re_viewer.js\"></script></head></html>").unwrap();
        let dark = page.find("prefers-color-scheme").unwrap();
        assert!(dark < page.find("re_viewer.js").unwrap());
        assert!(page.starts_with("<!doctype html><html><head><script>"));
        assert!(dark_viewer_index(b"<html><body></body></html>").is_err());
    }

    #[test]
    fn requests_stay_inside_the_site() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("index.html"), "x").unwrap();
        std::fs::create_dir(d.path().join("viewer")).unwrap();
        std::fs::write(d.path().join("viewer/index.html"), "v").unwrap();
        assert_eq!(file_for(d.path(), "/"), Some(d.path().join("index.html")));
        assert_eq!(
            file_for(d.path(), "/viewer/?url=x"),
            Some(d.path().join("viewer/index.html"))
        );
        assert_eq!(file_for(d.path(), "/../etc/passwd"), None);
        assert_eq!(file_for(d.path(), "/missing.html"), None);
        assert_eq!(
            content_type(Path::new("a/re_viewer_bg.wasm")),
            "application/wasm"
        );
    }
}
