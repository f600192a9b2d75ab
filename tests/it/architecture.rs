//! The module graph read off the sources (native only: it reads files).
//! ARCHITECTURE.md states these as absences; this checks the ones a plain
//! reading of the paths can: the numeric core has no import circles, among
//! the crate's modules nor among `simulate`'s.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The modules a file names: each `prefix::name` followed by `::`, `;`, `,`, `}` or `(`.
fn named(text: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in text.match_indices(prefix) {
        let rest = &text[i + prefix.len()..];
        let name: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        if name.is_empty() {
            // `use crate::{a, b::c}`: each item of the group.
            if let Some(group) = rest.strip_prefix('{') {
                let group = &group[..group.find('}').unwrap_or(group.len())];
                for item in group.split(',') {
                    let n: String = item.trim().chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                    if !n.is_empty() {
                        out.insert(n);
                    }
                }
            }
            continue;
        }
        out.insert(name);
    }
    out
}

/// The first circle of the graph, if any, as the path that closes it.
fn circle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = path.iter().position(|p| p == m).unwrap();
                    let mut c = path[from..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, graph, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in graph.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, graph, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// Each module of `dir` (a file, or a folder with its files) and the
/// modules of `dir` it names through `prefix`.
fn graph(dir: &Path, prefix: &str, skip: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let mut texts: BTreeMap<String, String> = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if skip.contains(&name.as_str()) {
            continue;
        }
        let text = if path.is_dir() {
            std::fs::read_dir(&path)
                .unwrap()
                .map(|f| std::fs::read_to_string(f.unwrap().path()).unwrap_or_default())
                .collect::<Vec<_>>()
                .join("\n")
        } else if path.extension().is_some_and(|e| e == "rs") {
            std::fs::read_to_string(&path).unwrap()
        } else {
            continue;
        };
        texts.insert(name, text);
    }
    let names: BTreeSet<String> = texts.keys().cloned().collect();
    texts
        .iter()
        .map(|(n, t)| {
            let deps = named(t, prefix).into_iter().filter(|d| d != n && names.contains(d)).collect();
            (n.clone(), deps)
        })
        .collect()
}

#[test]
fn the_numeric_core_has_no_import_circles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    // The front ends (page, command line, Python) sit on top of the core: out of the graph.
    let core = graph(&src, "crate::", &["lib", "web", "cli", "cli_sweep", "python", "bench", "bin", "main", "mod"]);
    assert!(core.len() > 20, "{:?}", core.keys());
    assert_eq!(circle(&core), None, "a circle among the crate's modules");
    let simulate = graph(&src.join("simulate"), "super::", &["mod"]);
    assert!(simulate.len() > 5);
    assert_eq!(circle(&simulate), None, "a circle among simulate's modules");
}

/// The `.rs` files under `dir`, with their text, walking sub-directories.
fn sources(dir: &Path) -> Vec<(std::path::PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                out.push((path, text));
            }
        }
    }
    out
}

/// The page's code keeps the protocol's keys in one file: no `Reflect` outside
/// `web/protocol.rs`, and no JSON text (serde_json) anywhere in `web/`, so the
/// page's wasm carries no JSON parser or writer (JSON.stringify writes the
/// scenario file).
#[test]
fn the_page_speaks_only_through_its_protocol() {
    let web = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/web");
    let files = sources(&web);
    for (path, text) in &files {
        let name = path.strip_prefix(&web).unwrap().display().to_string();
        if name != "protocol.rs" {
            assert!(!text.contains("Reflect"), "{name} touches Reflect: go through protocol.rs");
        }
        assert!(!text.contains("serde_json"), "{name} uses serde_json: the page carries no JSON text");
    }
    assert!(files.len() > 12);
}

/// The code of a source file without its comments (line comments and doc
/// comments; the crate writes no block comments).
fn code(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Whether `code` names module `name` in a path: `name::`, `{name` / `, name`
/// inside a `use` group, or `name as`.
fn names_module(code: &str, name: &str) -> bool {
    let bytes = code.as_bytes();
    let mut from = 0;
    while let Some(i) = code[from..].find(name) {
        let at = from + i;
        from = at + name.len();
        let before = code[..at].chars().next_back().unwrap_or(' ');
        if before.is_alphanumeric() || before == '_' || before == '.' || before == '"' || before == '\'' {
            continue;
        }
        let rest = code[at + name.len()..].trim_start();
        let after_char = bytes.get(at + name.len()).copied().unwrap_or(b' ') as char;
        if after_char.is_alphanumeric() || after_char == '_' {
            continue;
        }
        // Inside a `use` statement's braces: the statement so far starts with `use`.
        let statement = code[..at].rsplit([';', '}']).next().unwrap_or("").trim_start();
        let in_use = statement.starts_with("use ") || statement.contains(" use ");
        let in_group = in_use && matches!(code[..at].trim_end().chars().next_back(), Some('{') | Some(','));
        if rest.starts_with("::") || rest.starts_with("as ") || in_group {
            return true;
        }
    }
    false
}

/// The two threads' code meets only in the protocol: `web/worker/` never
/// names the page's module or touches a document (`Document`, `document()`);
/// `web/page/` never names `simulate`, `design` or the worker's module;
/// neither reaches past its own directory except to `crate::web::protocol`;
/// `protocol.rs` imports neither side. No file outside `src/web/` names
/// `web_sys`.
/// `web/page/` names neither `tf` nor `plot` either: the pole-zero maps' roots
/// come from the worker (`BlockRoots`), and the plots' names and views the
/// page keeps are `figure`'s, a leaf without the drawing code.
#[test]
fn the_two_threads_meet_only_in_the_protocol() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let web = root.join("web");
    let worker = sources(&web.join("worker"));
    assert!(worker.len() >= 3);
    for (path, text) in &worker {
        let (name, code) = (path.display(), code(text));
        assert!(!code.contains("Document") && !code.contains("document()"), "{name} touches a document");
        assert!(!names_module(&code, "page"), "{name} names the page's module");
    }
    let page = sources(&web.join("page"));
    assert!(page.len() >= 9);
    for (path, text) in &page {
        let file = path.strip_prefix(web.join("page")).unwrap().display().to_string();
        let code = code(text);
        for module in ["simulate", "design", "worker", "worker_message", "tf", "plot", "roots"] {
            assert!(!names_module(&code, module), "page/{file} names {module}: the page's thread neither runs nor draws");
        }
    }
    for (path, text) in worker.iter().chain(&page) {
        let code = code(text);
        assert!(!code.contains("super::super"), "{} reaches past its directory: go through crate::web::protocol", path.display());
        for (i, _) in code.match_indices("crate::web::") {
            let rest = &code[i + "crate::web::".len()..];
            assert!(rest.starts_with("protocol"), "{} names crate::web::{}", path.display(), &rest[..rest.len().min(20)]);
        }
    }
    let protocol = code(&std::fs::read_to_string(web.join("protocol.rs")).unwrap());
    for side in ["page", "worker"] {
        assert!(!names_module(&protocol, side), "protocol.rs names {side}: it belongs to neither side");
    }
    assert!(!protocol.contains("super::"), "protocol.rs imports from web/");
    let outside: Vec<_> = sources(&root).into_iter().filter(|(p, _)| !p.starts_with(&web)).collect();
    assert!(outside.len() > 30, "{} files read", outside.len());
    for (path, text) in &outside {
        // lib.rs declares the web module behind its cfg, and names no DOM type.
        assert!(!text.contains("web_sys"), "{} names web_sys outside src/web", path.display());
    }
}

/// `names_module` finds the ways a path names a module, and not a word.
#[test]
fn a_module_named_in_a_path_is_found() {
    for yes in ["use crate::plot::View;", "crate::plot::WHOLE", "use crate::{simulate, design};", "use super::super::worker as w;", "plot::ALL.to_vec()", "use crate::{tf};"] {
        let m = ["plot", "simulate", "design", "worker", "tf"].into_iter().find(|m| names_module(yes, m));
        assert!(m.is_some(), "{yes}");
    }
    for no in ["let plots = 1;", "the page's canvases", "self.worker_count", "\"plot::x\"", "replot::go", "Some(Slot { worker, held: None })"] {
        for m in ["plot", "page", "worker"] {
            assert!(!names_module(no, m), "{no} names {m}");
        }
    }
}

/// Numbers are read by `decimal::parse_f64` only: a `parse::<f64>()` anywhere
/// else would bring core's float parser (13.6 KB gzipped) back into the page.
#[test]
fn numbers_are_read_in_one_place() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut stack = vec![root];
    let mut files = 0;
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") && !path.ends_with("decimal.rs") {
                files += 1;
                let text = std::fs::read_to_string(&path).unwrap();
                for bad in ["parse::<f64>", "f64::from_str"] {
                    assert!(!text.contains(bad), "{} reads a number with {bad}", path.display());
                }
            }
        }
    }
    assert!(files > 30, "{files} files read");
}
