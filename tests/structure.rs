//! The module structure: which top-level module imports which, and no import
//! circle among them except the ones listed in [`ALLOWED`], each with its
//! reason.
//!
//! A top-level module is the first path segment under `src/` (`src/config/`,
//! `src/validity.rs`; `lib.rs` and `main.rs` are the crate roots, not
//! modules). Module `A` imports `B` when a file of `A` names `crate::B` (or
//! `gearscope::B`, as the binary's `cli` does): in a `use` line, a grouped
//! `use crate::{B, C}` or a path in the code. Comments (doc comments among
//! them), string and character literals and `#[cfg(test)]` items are skipped:
//! a test module may reach anywhere, and an intra-doc link is no import.
//!
//! `cargo test --test structure -- --nocapture` prints the graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Import circles that exist on purpose (or until a named change lands):
/// the modules of each circle (a strongly connected component of the import
/// graph) and why. The test fails on a circle not listed here and on a listed
/// one that is gone, so the list stays true.
const ALLOWED: &[(&[&str], &str)] = &[(
    &["fe", "stiffness"],
    "stiffness::fe_tables builds its tooth tables from `fe`, and `fe` measures the tooth as the \
         beam does: it takes the contact kinematics and the crack placement from `stiffness::pe` \
         (`ToothModel`, `ToothBeam`, `CrackGeom`) so that the two models load the same point",
)];

/// Single paths not counted as imports, while a named change is pending:
/// the module, the exact path as its files write it, and why. The test fails
/// when a listed path is no longer written there, so the list stays true.
const PENDING: &[(&str, &str, &str)] = &[];

type Graph = BTreeMap<String, BTreeMap<String, (String, usize)>>;

/// `src` with comments, string and character literals blanked (newlines
/// kept, so line numbers stay).
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let n = c.len();
    let mut out = String::with_capacity(src.len());
    let blank = |out: &mut String, s: &[char]| {
        for &ch in s {
            out.push(if ch == '\n' { '\n' } else { ' ' });
        }
    };
    let ident = |i: usize| i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
    let mut i = 0;
    while i < n {
        if c[i] == '/' && i + 1 < n && c[i + 1] == '/' {
            let mut j = i;
            while j < n && c[j] != '\n' {
                j += 1;
            }
            blank(&mut out, &c[i..j]);
            i = j;
        } else if c[i] == '/' && i + 1 < n && c[i + 1] == '*' {
            let (mut j, mut depth) = (i, 0usize);
            while j < n {
                if c[j] == '/' && j + 1 < n && c[j + 1] == '*' {
                    depth += 1;
                    j += 2;
                } else if c[j] == '*' && j + 1 < n && c[j + 1] == '/' {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, &c[i..j.min(n)]);
            i = j;
        } else if !ident(i) && (c[i] == 'r' || (c[i] == 'b' && i + 1 < n && c[i + 1] == 'r')) && {
            let mut j = i + if c[i] == 'b' { 2 } else { 1 };
            while j < n && c[j] == '#' {
                j += 1;
            }
            j < n && c[j] == '"'
        } {
            // Raw string r#"..."#: ends at a quote followed by as many hashes.
            let mut j = i + if c[i] == 'b' { 2 } else { 1 };
            let mut hashes = 0;
            while c[j] == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            while j < n && !(c[j] == '"' && (1..=hashes).all(|k| c.get(j + k) == Some(&'#'))) {
                j += 1;
            }
            j = (j + 1 + hashes).min(n);
            blank(&mut out, &c[i..j]);
            i = j;
        } else if c[i] == '"' {
            let mut j = i + 1;
            while j < n && c[j] != '"' {
                j += if c[j] == '\\' { 2 } else { 1 };
            }
            j = (j + 1).min(n);
            blank(&mut out, &c[i..j]);
            i = j;
        } else if c[i] == '\'' {
            // A character literal ('x', '\n', '\u{7b}'), or a lifetime ('a).
            let end = if i + 1 < n && c[i + 1] == '\\' {
                (i + 2..n).find(|&j| c[j] == '\'')
            } else if i + 2 < n && c[i + 2] == '\'' {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    blank(&mut out, &c[i..=e]);
                    i = e + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// `code` (stripped) without its `#[cfg(test)]` items: the attribute and the
/// item after it, up to its `;` or its closing brace (newlines kept).
fn drop_cfg_test(code: &str) -> String {
    const ATTR: &str = "#[cfg(test)]";
    let mut c: Vec<char> = code.chars().collect();
    let attr: Vec<char> = ATTR.chars().collect();
    let mut i = 0;
    while i + attr.len() <= c.len() {
        if c[i..i + attr.len()] != attr[..] {
            i += 1;
            continue;
        }
        let mut j = i + attr.len();
        let mut depth = 0i32;
        while j < c.len() {
            match c[j] {
                '(' | '[' => depth += 1,
                ')' | ']' => depth -= 1,
                ';' if depth == 0 => break,
                '{' if depth == 0 => {
                    let mut braces = 0;
                    while j < c.len() {
                        match c[j] {
                            '{' => braces += 1,
                            '}' => {
                                braces -= 1;
                                if braces == 0 {
                                    break;
                                }
                            }
                            _ => {}
                        }
                        j += 1;
                    }
                    break;
                }
                _ => {}
            }
            j += 1;
        }
        let end = (j + 1).min(c.len());
        for ch in &mut c[i..end] {
            if *ch != '\n' {
                *ch = ' ';
            }
        }
        i = j;
    }
    c.into_iter().collect()
}

/// The first segments after every `crate::` / `gearscope::` in `code`, with
/// their line (1-based): `crate::a::b` gives `a`, `crate::{a::b, c}` gives
/// `a` and `c`.
fn named(code: &str) -> Vec<(String, usize)> {
    let c: Vec<char> = code.chars().collect();
    let word = |mut j: usize| {
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        let s = j;
        while j < c.len() && (c[j].is_alphanumeric() || c[j] == '_') {
            j += 1;
        }
        (c[s..j].iter().collect::<String>(), j)
    };
    let line = |j: usize| 1 + c[..j].iter().filter(|&&ch| ch == '\n').count();
    let mut found = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if !(c[i].is_alphanumeric() || c[i] == '_') {
            i += 1;
            continue;
        }
        let prev_ident =
            i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_' || c[i - 1] == '$');
        let (w, mut j) = word(i);
        if w.is_empty() {
            i += 1;
            continue;
        }
        if prev_ident || (w != "crate" && w != "gearscope") {
            i = j;
            continue;
        }
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        if !(j + 1 < c.len() && c[j] == ':' && c[j + 1] == ':') {
            i = j;
            continue;
        }
        j += 2;
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        if j < c.len() && c[j] == '{' {
            // A group: the first word of each top-level entry.
            let (mut depth, mut start) = (0, true);
            while j < c.len() {
                match c[j] {
                    '{' => {
                        depth += 1;
                        start = true;
                    }
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    ',' if depth == 1 => start = true,
                    ch if depth == 1 && start && !ch.is_whitespace() => {
                        let (w, k) = word(j);
                        if !w.is_empty() {
                            found.push((w, line(j)));
                            j = k;
                            start = false;
                            continue;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
            i = j;
        } else {
            let (w, k) = word(j);
            if !w.is_empty() {
                found.push((w, line(j)));
            }
            i = k.max(j + 1);
        }
    }
    found
}

/// The top-level module of a file below `src` (`None` for the crate roots).
fn top_module(rel: &Path) -> Option<String> {
    let first = rel.components().next()?.as_os_str().to_str()?;
    if rel.components().count() == 1 {
        if first == "lib.rs" || first == "main.rs" {
            return None;
        }
        return first.strip_suffix(".rs").map(str::to_string);
    }
    Some(first.to_string())
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("read src")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The import graph of `files` (path below `src`, text): for each module the
/// modules it names, each with the first place that names it; the paths of
/// `pending` (module, path) are not counted, and how often each was seen is
/// the second result.
fn graph(files: &[(PathBuf, String)], pending: &[(&str, &str)]) -> (Graph, Vec<usize>) {
    let modules: BTreeSet<String> = files.iter().filter_map(|(p, _)| top_module(p)).collect();
    let mut g: Graph = modules
        .iter()
        .map(|m| (m.clone(), BTreeMap::new()))
        .collect();
    let mut seen = vec![0; pending.len()];
    for (rel, text) in files {
        let Some(from) = top_module(rel) else {
            continue;
        };
        let mut code = drop_cfg_test(&strip(text));
        for (k, (module, path)) in pending.iter().enumerate() {
            if *module == from {
                seen[k] += code.matches(path).count();
                code = code.replace(path, &" ".repeat(path.len()));
            }
        }
        for (to, line) in named(&code) {
            if to != from && modules.contains(&to) {
                g.get_mut(&from)
                    .expect("module")
                    .entry(to)
                    .or_insert_with(|| (rel.display().to_string(), line));
            }
        }
    }
    (g, seen)
}

/// The import circles: strongly connected components of more than one
/// module (Tarjan 1972), each sorted, in sorted order.
fn circles(g: &Graph) -> Vec<Vec<String>> {
    struct State<'a> {
        g: &'a Graph,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        let k = s.index.len();
        s.index.insert(v, k);
        s.low.insert(v, k);
        s.stack.push(v);
        s.on_stack.insert(v);
        for w in s.g[v].keys() {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).expect("low");
                *lv = (*lv).min(lw);
            } else if s.on_stack.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).expect("low");
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out.sort();
    s.out
}

/// The edges inside a circle, with where each is first named.
fn describe(g: &Graph, circle: &[String]) -> String {
    let mut s = String::new();
    for a in circle {
        for (b, (file, line)) in &g[a] {
            if circle.contains(b) {
                s += &format!("    {a} -> {b}  (src/{file}:{line})\n");
            }
        }
    }
    s
}

#[test]
fn no_import_circle_but_the_listed_ones() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    let files: Vec<(PathBuf, String)> = paths
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(&src).expect("below src").to_path_buf();
            (rel, std::fs::read_to_string(p).expect("read"))
        })
        .collect();
    let pending: Vec<(&str, &str)> = PENDING.iter().map(|&(m, p, _)| (m, p)).collect();
    let (g, seen) = graph(&files, &pending);
    assert!(g.len() >= 10, "too few modules found: {:?}", g.keys());
    println!("module -> modules it imports");
    for (m, to) in &g {
        let to: Vec<&str> = to.keys().map(String::as_str).collect();
        println!("  {m:<10} -> {}", to.join(", "));
    }
    let found = circles(&g);
    println!("import circles:");
    for c in &found {
        println!("  {}:\n{}", c.join(" <-> "), describe(&g, c));
    }
    let allowed: Vec<Vec<String>> = {
        let mut a: Vec<Vec<String>> = ALLOWED
            .iter()
            .map(|(m, _)| {
                let mut m: Vec<String> = m.iter().map(|s| s.to_string()).collect();
                m.sort();
                m
            })
            .collect();
        a.sort();
        a
    };
    let new: Vec<&Vec<String>> = found.iter().filter(|c| !allowed.contains(c)).collect();
    let gone: Vec<&Vec<String>> = allowed.iter().filter(|c| !found.contains(c)).collect();
    let mut msg = String::new();
    for ((module, path, _), n) in PENDING.iter().zip(&seen) {
        println!("not counted (PENDING): {module} -> {path}, written {n} times");
        if *n == 0 {
            msg += &format!(
                "PENDING lists {path} in {module}, which is not written there now: remove it\n"
            );
        }
    }
    for c in &new {
        msg += &format!(
            "an import circle not in ALLOWED: {}\n{}",
            c.join(" <-> "),
            describe(&g, c)
        );
    }
    for c in &gone {
        msg += &format!(
            "ALLOWED lists {}, which is no circle now: remove it\n",
            c.join(" <-> ")
        );
    }
    assert!(msg.is_empty(), "{msg}");
}

/// The reader and the circle search on made-up files: a circle through a
/// grouped `use`, comments, strings and a test module that must not count.
#[test]
fn the_reader_finds_a_circle_and_skips_comments_strings_and_tests() {
    let files = vec![
        (
            PathBuf::from("a/mod.rs"),
            "//! [`crate::c`] in a doc comment\nuse crate::{b::X, lib_fn};\nfn f() -> char { '{' }\n"
                .to_string(),
        ),
        (
            PathBuf::from("b.rs"),
            "pub struct X;\nfn g<'a>(s: &'a str) { let _ = \"crate::c\"; let _ = r#\"crate::c\"#; }\n\
             pub fn h() { crate::a::f(); }\n#[cfg(test)]\nmod tests { use crate::c::Y; }\n"
                .to_string(),
        ),
        (
            PathBuf::from("c.rs"),
            "/* crate::a */ pub struct Y; #[cfg(test)] fn t() { crate::b::h(); }\n".to_string(),
        ),
        (PathBuf::from("lib.rs"), "pub mod a; use crate::c::Y;\n".to_string()),
    ];
    let (g, seen) = graph(&files, &[("b", "crate::a::f"), ("c", "crate::a::g")]);
    assert_eq!(seen, [1, 0]);
    assert!(g["b"].is_empty(), "a pending path is not counted");
    let (g, _) = graph(&files, &[]);
    let edges = |m: &str| g[m].keys().cloned().collect::<Vec<_>>();
    assert_eq!(edges("a"), ["b"]);
    assert_eq!(edges("b"), ["a"]);
    assert!(edges("c").is_empty());
    assert_eq!(g["b"]["a"], ("b.rs".to_string(), 3));
    assert_eq!(circles(&g), vec![vec!["a".to_string(), "b".to_string()]]);
}
