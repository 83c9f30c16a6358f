//! The course's pages as HTML: escaping, paragraphs, the style, the landing
//! page, each lesson's page with its questions behind a click, the
//! downloads page and the script that hands the viewer the recording's
//! absolute URL.

use std::fmt::Write as _;

use super::*;
/// `s` with `&`, `<`, `>` and `"` escaped for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Paragraphs (blank-line separated) as HTML, `*words*` in italics.
fn paragraphs(text: &str) -> String {
    text.split("\n\n")
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            let e = escape(&p.split_whitespace().collect::<Vec<_>>().join(" "));
            let mut out = String::new();
            for (i, part) in e.split('*').enumerate() {
                if i % 2 == 1 {
                    let _ = write!(out, "<em>{part}</em>");
                } else {
                    out.push_str(part);
                }
            }
            format!("<p>{out}</p>\n")
        })
        .collect()
}

/// The style sheet of every page: dark, as the viewer's dark theme, and
/// laid out for a laptop (1280 × 800): one readable column.
pub const STYLE: &str = "body{background:#101214;color:#e6e6e6;font:17px/1.5 system-ui,sans-serif;margin:0}
main{max-width:920px;margin:0 auto;padding:24px}
a{color:#6cb4ff}h1,h2{font-weight:600}
.open{display:inline-block;background:#2a6df4;color:#fff;padding:10px 18px;border-radius:6px;text-decoration:none;margin:8px 0}
details{background:#1b1e22;border-radius:6px;padding:8px 14px;margin:8px 0}
summary{cursor:pointer}svg{background:#16191c;border-radius:6px;max-width:100%;height:auto}
table{border-collapse:collapse}td,th{padding:4px 12px;border-bottom:1px solid #333;text-align:left}
nav{display:flex;justify-content:space-between;margin-top:24px}.note{color:#aaa;font-size:15px}
.lessons{list-style:none;padding-left:0}.lessons li{margin:6px 0}
pre{background:#1b1e22;border-radius:6px;padding:8px 14px;overflow-x:auto;white-space:pre-wrap;font-size:14px}";

/// The script that points each "open in the viewer" link at the viewer with
/// the recording's absolute URL (the viewer reads a bare relative name as a
/// host), WebGL rendering (its WebGPU path fails in software rendering) and
/// the page's folder wherever it was moved.
const OPEN_SCRIPT: &str = "<script>for(const a of document.querySelectorAll('a[data-rrd]')){const u=new URL(a.dataset.rrd,location.href).href;a.href='viewer/index.html?url='+encodeURIComponent(u)+'&renderer=webgl';}</script>";

fn page(title: &str, body: &str) -> String {
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width,initial-scale=1\"><title>{}</title><link rel=\"stylesheet\" href=\"style.css\"></head><body><main>\n{body}</main>{OPEN_SCRIPT}</body></html>\n",
        escape(title)
    )
}

/// The landing page: the course's title, introduction and its lessons.
pub fn landing_html(course: &Course, version: &str) -> String {
    let mut b = format!(
        "<h1>{}</h1>\n{}<ul class=\"lessons\">\n",
        escape(&course.title),
        paragraphs(&course.intro)
    );
    for (i, l) in course.lessons.iter().enumerate() {
        let _ = writeln!(
            b,
            "<li><a href=\"{}\">{}</a></li>",
            lesson_file(i),
            escape(&l.title)
        );
    }
    let _ = write!(
        b,
        "</ul>\n<p class=\"note\">Made by gearscope {} with the Rerun web viewer of the same version, served from this folder (no internet needed). Every number on these pages is computed by gearscope's own run of the lesson's case.</p>\n",
        escape(version)
    );
    page(&course.title, &b)
}

/// The file name of lesson `i` (from 0).
pub fn lesson_file(i: usize) -> String {
    format!("lesson-{}.html", i + 1)
}

/// The recording of lesson `i` (from 0), relative to the site.
pub fn recording_file(i: usize) -> String {
    format!("recordings/lesson-{}.rrd", i + 1)
}

/// The files a page offers for download (site-relative links and what they
/// are) and the command that repeats the lesson's computation on them.
pub fn downloads_html(files: &[(&str, &str)], command: &str, what: &str) -> String {
    let links: Vec<String> = files
        .iter()
        .map(|(href, label)| format!("<a href=\"{}\">{}</a>", escape(href), escape(label)))
        .collect();
    format!(
        "<p class=\"note\">Download {} and repeat the {} yourself (from the download folder):</p>\n<pre>{}</pre>\n",
        links.join(" and "),
        escape(what),
        escape(command)
    )
}

/// A lesson's page: its filled text, its picture, the link that opens its
/// recording in the viewer, its questions with the answers behind a click.
pub fn lesson_html(
    course: &Course,
    i: usize,
    figs: &CaseFigures,
    chart: Option<&str>,
    recording_mb: f64,
) -> Result<String, CourseError> {
    let l = &course.lessons[i];
    let n = course.lessons.len();
    let mut b = format!(
        "<p><a href=\"index.html\">{}</a> · lesson {} of {n}</p>\n<h1>{}</h1>\n",
        escape(&course.title),
        i + 1,
        escape(&l.title)
    );
    b += &paragraphs(&fill(&l.text, i + 1, figs)?);
    if let Some(svg) = chart {
        b += svg;
        b += "\n";
    }
    let _ = writeln!(
        b,
        "<p><a class=\"open\" data-rrd=\"{rec}\" href=\"{rec}\">Open the recording in the viewer</a> <span class=\"note\">({recording_mb:.1} MB; the viewer loads in a few seconds on a laptop, about a minute in software rendering; drag the time line to animate)</span></p>",
        rec = recording_file(i)
    );
    if !l.questions.is_empty() {
        b += "<h2>Questions</h2>\n";
        for (k, q) in l.questions.iter().enumerate() {
            let _ = writeln!(
                b,
                "<details><summary>{}. {}</summary><p>{}</p></details>",
                k + 1,
                escape(&fill(&q.ask, i + 1, figs)?),
                escape(&fill(&q.answer, i + 1, figs)?)
            );
        }
    }
    b += "<nav>";
    b += &if i > 0 {
        format!("<a href=\"{}\">← previous</a>", lesson_file(i - 1))
    } else {
        "<a href=\"index.html\">← the course</a>".to_string()
    };
    b += &if i + 1 < n {
        format!("<a href=\"{}\">next →</a>", lesson_file(i + 1))
    } else {
        "<a href=\"index.html\">the course →</a>".to_string()
    };
    b += "</nav>\n";
    Ok(page(&l.title, &b))
}
