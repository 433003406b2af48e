//! The shape of the workspace's sources, as `ARCHITECTURE.md` states it: no `src/` file
//! over 800 lines, and no circle among the modules of any crate (module `a` naming
//! `crate::b::...` or `super::...` paths that reach module `b`, and `b` reaching `a`,
//! directly or through others), and no error that is a bare `String` in library code
//! (`Result<_, String>`; the binary crate `auxlayer-cli` returns `anyhow`). Comments and
//! test modules are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_LINES: usize = 800;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file under `src` (`sim::simulator` for
/// `src/sim/simulator/mod.rs`, empty for `lib.rs`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("under src");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The code of a file without comments and without its test module.
fn code(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            // `mod tests;` declares a file of its own (skipped with it); `mod tests {`
            // runs to the end of this one.
            match lines.next() {
                Some(next) if next.contains('{') => break,
                _ => continue,
            }
        }
        let line = match line.find("//") {
            Some(k) => &line[..k],
            None => line,
        };
        out.push_str(line);
        out.push('\n');
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths named after `crate::` or `super::` in `code`: each as its segments, with a
/// brace group expanded one level (`crate::a::{b, c::d}` gives `a::b` and `a::c::d`).
fn paths(code: &str) -> Vec<(bool, Vec<String>)> {
    let mut out = Vec::new();
    for root in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(k) = code[from..].find(root) {
            let at = from + k;
            from = at + root.len();
            if at > 0 && code[..at].ends_with(|c: char| is_ident(c) || c == ':') {
                continue;
            }
            let mut segs = Vec::new();
            let mut rest = &code[from..];
            let mut supers = 0;
            while let Some(r) = rest.strip_prefix("super::") {
                supers += 1;
                rest = r;
            }
            loop {
                let n = rest.find(|c: char| !is_ident(c)).unwrap_or(rest.len());
                if n == 0 {
                    break;
                }
                segs.push(rest[..n].to_string());
                rest = &rest[n..];
                match rest.strip_prefix("::") {
                    Some(r) => rest = r,
                    None => break,
                }
            }
            let prefix: Vec<String> = std::iter::repeat_n("super".to_string(), supers)
                .chain(segs)
                .collect();
            let is_super = root == "super::";
            if let Some(group) = rest.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let item: Vec<String> = item
                        .trim()
                        .split("::")
                        .map(|s| s.trim().to_string())
                        .filter(|s| !s.is_empty() && s.chars().all(is_ident))
                        .collect();
                    if !item.is_empty() {
                        out.push((is_super, [prefix.clone(), item].concat()));
                    }
                }
            } else {
                out.push((is_super, prefix));
            }
        }
    }
    out
}

/// The module graph of one crate: for each module, the modules its paths reach.
fn graph(src: &Path) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut files = Vec::new();
    sources(src, &mut files);
    let modules: BTreeMap<Vec<String>, PathBuf> = files
        .iter()
        .map(|f| (module_of(src, f), f.clone()))
        .collect();
    let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for (m, file) in &modules {
        let text = std::fs::read_to_string(file).expect("readable");
        for (is_super, path) in paths(&code(&text)) {
            let mut target: Vec<String> = if is_super {
                // `super` of a file module is its parent; of a folder's `mod.rs`, the
                // folder's parent.
                let mut base = m.clone();
                base.pop();
                base
            } else {
                Vec::new()
            };
            for seg in path {
                if seg == "super" {
                    target.pop();
                } else {
                    target.push(seg);
                }
            }
            // The longest prefix that is a module.
            while !target.is_empty() && !modules.contains_key(&target) {
                target.pop();
            }
            if !target.is_empty() && &target != m {
                edges.entry(m.clone()).or_default().insert(target);
            }
        }
    }
    edges
}

/// A circle through `start`, if one exists, among modules that are not ancestors of
/// one another (a folder's `mod.rs` declaring its children is not a circle).
fn circle(
    edges: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
    start: &Vec<String>,
) -> Option<Vec<Vec<String>>> {
    let related = |a: &Vec<String>, b: &Vec<String>| a.starts_with(b) || b.starts_with(a);
    let mut stack = vec![(start.clone(), vec![start.clone()])];
    let mut seen = BTreeSet::new();
    while let Some((m, trail)) = stack.pop() {
        for next in edges.get(&m).into_iter().flatten() {
            if related(&m, next) {
                continue;
            }
            if next == start {
                return Some([trail.clone(), vec![next.clone()]].concat());
            }
            if seen.insert(next.clone()) {
                stack.push((next.clone(), [trail.clone(), vec![next.clone()]].concat()));
            }
        }
    }
    None
}

fn crates() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(workspace().join("crates"))
        .expect("crates/")
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    out.sort();
    out
}

#[test]
fn no_source_file_is_over_800_lines() {
    let mut long = Vec::new();
    for src in crates() {
        let mut files = Vec::new();
        sources(&src, &mut files);
        for f in files {
            let n = std::fs::read_to_string(&f)
                .expect("readable")
                .lines()
                .count();
            if n > MAX_LINES {
                long.push(format!("{} ({n} lines)", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "over {MAX_LINES} lines: {long:#?}");
}

#[test]
fn no_crate_has_a_module_circle() {
    let mut found = Vec::new();
    for src in crates() {
        let edges = graph(&src);
        let mut reported = BTreeSet::new();
        for m in edges.keys() {
            if let Some(c) = circle(&edges, m) {
                let key: BTreeSet<_> = c.iter().cloned().collect();
                if reported.insert(key) {
                    let names: Vec<String> = c.iter().map(|m| m.join("::")).collect();
                    found.push(format!("{}: {}", src.display(), names.join(" -> ")));
                }
            }
        }
    }
    assert!(found.is_empty(), "module circles: {found:#?}");
}

/// The lines of `code` that return a bare `String` as an error.
fn string_errors(code: &str) -> Vec<String> {
    code.lines()
        .filter(|l| {
            l.find("Result<")
                .is_some_and(|k| l[k..].contains(", String>"))
        })
        .map(|l| l.trim().to_string())
        .collect()
}

#[test]
fn no_library_error_is_a_bare_string() {
    assert_eq!(
        string_errors("fn f() -> std::result::Result<(), String> {\n    Ok(())\n}\n").len(),
        1
    );
    assert!(string_errors("fn g() -> Result<Vec<String>, Error> {").is_empty());
    let mut found = Vec::new();
    for src in crates()
        .into_iter()
        .filter(|s| !s.ends_with("auxlayer-cli/src"))
    {
        let mut files = Vec::new();
        sources(&src, &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).expect("readable");
            for l in string_errors(&code(&text)) {
                found.push(format!("{}: {l}", f.display()));
            }
        }
    }
    assert!(found.is_empty(), "errors that are bare strings: {found:#?}");
}

/// The checker itself finds a circle and the paths of a brace group.
#[test]
fn the_checker_sees_paths_and_circles() {
    let p = paths("use crate::a::{b, c::D};\nfn f() { super::super::e::g(); }\n");
    assert!(p.contains(&(false, vec!["a".into(), "b".into()])));
    assert!(p.contains(&(false, vec!["a".into(), "c".into(), "D".into()])));
    assert!(p.contains(&(true, vec!["super".into(), "e".into(), "g".into()])));
    let v = |s: &str| vec![s.to_string()];
    let mut edges = BTreeMap::new();
    edges.insert(v("a"), BTreeSet::from([v("b")]));
    edges.insert(v("b"), BTreeSet::from([v("c")]));
    edges.insert(v("c"), BTreeSet::from([v("a")]));
    assert_eq!(circle(&edges, &v("a")).map(|c| c.len()), Some(4));
    edges.insert(v("c"), BTreeSet::new());
    assert_eq!(circle(&edges, &v("a")), None);
}
