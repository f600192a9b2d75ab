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

/// The two threads' code meets only in the protocol: `web/worker/` never
/// names `page`, touches a document (`Document`, `document()`); `web/page/`
/// never names the worker's modules, nor runs or designs (`simulate`,
/// `design`); `protocol.rs` imports neither side. No file outside `src/web/`
/// names `web_sys`.
///
/// Not yet absent, and listed so that no new one comes in: the page's
/// pole-zero map finds its roots on the main thread (`pzmap.rs` calls
/// `tf::parse`), and the page formats numbers with `tf::fmt_num` and keeps
/// its plots' views with `plot`'s view helpers (issue 21).
#[test]
fn the_two_threads_meet_only_in_the_protocol() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let worker = sources(&root.join("web/worker"));
    assert!(worker.len() >= 3);
    for (path, text) in &worker {
        let name = path.display();
        assert!(!text.contains("Document") && !text.contains("document()"), "{name} touches a document");
        assert!(!text.contains("page::") && !text.contains("mod page"), "{name} imports the page's code");
    }
    let page = sources(&root.join("web/page"));
    assert!(page.len() >= 9);
    let allowed: &[(&str, &str)] = &[("pzmap.rs", "crate::tf"), ("clock.rs", "crate::tf"), ("frame.rs", "crate::plot"), ("mod.rs", "crate::plot"), ("sweep.rs", "crate::plot")];
    for (path, text) in &page {
        let file = path.file_name().unwrap().to_string_lossy().to_string();
        for bad in ["crate::simulate", "crate::design", "worker::", "crate::tf", "crate::plot"] {
            if allowed.contains(&(file.as_str(), bad)) {
                continue;
            }
            assert!(!text.contains(bad), "page/{file} names {bad}: the page's thread neither runs nor draws");
        }
    }
    let protocol = std::fs::read_to_string(root.join("web/protocol.rs")).unwrap();
    for side in ["page::", "worker::", "use super::"] {
        assert!(!protocol.contains(side), "protocol.rs imports {side}: it belongs to neither side");
    }
    let outside: Vec<_> = sources(&root).into_iter().filter(|(p, _)| !p.starts_with(root.join("web"))).collect();
    assert!(outside.len() > 30, "{} files read", outside.len());
    for (path, text) in &outside {
        // lib.rs declares the web module behind its cfg, and names no DOM type.
        assert!(!text.contains("web_sys"), "{} names web_sys outside src/web", path.display());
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
