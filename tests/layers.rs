//! The layout ARCHITECTURE.md describes, held to the code (as rust-analyzer's tidy tests
//! hold theirs): `src/` is layers, each a folder; no module imports one of a higher layer;
//! no two modules import each other, directly or round a circle; `description` imports
//! nothing of the crate; a module with children is a folder with `mod.rs` (never a file
//! beside a folder); at most eight loose `.rs` files in `src/`; no function longer than
//! 80 lines outside tests and data tables. Test code (`tests.rs`, `#[cfg(test)]` items and
//! `test_support.rs`) may reach any layer and is not read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom up: a module may import its own layer and those below.
const LAYERS: [&str; 7] = [
    "ground",
    "description",
    "model",
    "trajectory",
    "physics",
    "analysis",
    "service",
];

/// Functions that are data, not logic: the reference platforms' literal descriptions.
const DATA_TABLES: [&str; 2] = ["src/model/presets/mod.rs", "src/model/presets/payloads.rs"];

/// The crate's root re-exports and the layer they come from.
const ROOT_ITEMS: [(&str, &str); 4] = [
    ("Error", "ground"),
    ("FieldError", "ground"),
    ("Result", "ground"),
    ("Platform", "model"),
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The library's source files that are not test code, by path under `src/`.
fn library_files() -> Vec<(String, String)> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    files
        .into_iter()
        .filter_map(|p| {
            let rel = p
                .strip_prefix(src())
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let test = rel.ends_with("tests.rs") || rel == "test_support.rs";
            let binary = rel == "main.rs" || rel.starts_with("cli/");
            (!test && !binary).then(|| (rel, without_tests(&std::fs::read_to_string(&p).unwrap())))
        })
        .collect()
}

/// The text with every `#[cfg(test)]` item left out (a `mod x { ... }` by its braces).
fn without_tests(text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim() != "#[cfg(test)]" {
            out.push_str(lines[i]);
            out.push('\n');
            i += 1;
            continue;
        }
        i += 1;
        let item = lines.get(i).copied().unwrap_or("");
        if item.trim_end().ends_with('{') {
            let mut depth = 0i64;
            while i < lines.len() {
                depth +=
                    lines[i].matches('{').count() as i64 - lines[i].matches('}').count() as i64;
                i += 1;
                if depth <= 0 {
                    break;
                }
            }
        } else {
            i += 1;
        }
    }
    out
}

/// The layer and module (`physics::state`) a file belongs to; None for `lib.rs`.
fn module_of(rel: &str) -> Option<(usize, String)> {
    let parts: Vec<&str> = rel.trim_end_matches(".rs").split('/').collect();
    let layer = LAYERS.iter().position(|l| *l == parts[0])?;
    let module = match parts.as_slice() {
        [l] | [l, "mod"] => (*l).to_string(),
        [l, m, ..] => format!("{l}::{m}"),
        [] => unreachable!(),
    };
    Some((layer, module))
}

/// Every module of the crate a text names as `crate::...`, with its layer.
fn imports(text: &str) -> BTreeSet<(usize, String)> {
    let mut out = BTreeSet::new();
    for (at, _) in text.match_indices("crate::") {
        let path: String = text[at + 7..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        let parts: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
        let Some(first) = parts.first() else { continue };
        if let Some((_, layer)) = ROOT_ITEMS.iter().find(|(n, _)| n == first) {
            let l = LAYERS.iter().position(|x| x == layer).unwrap();
            out.insert((l, layer.to_string()));
            continue;
        }
        let Some(l) = LAYERS.iter().position(|x| x == first) else {
            continue;
        };
        let module = match parts.get(1) {
            Some(m) if m.chars().next().is_some_and(|c| c.is_lowercase()) => {
                format!("{first}::{m}")
            }
            _ => first.to_string(),
        };
        out.insert((l, module));
    }
    out
}

#[test]
fn no_module_imports_a_higher_layer() {
    let mut wrong = Vec::new();
    for (rel, text) in library_files() {
        let Some((layer, _)) = module_of(&rel) else {
            continue;
        };
        for (l, m) in imports(&text) {
            if l > layer {
                wrong.push(format!(
                    "src/{rel} ({}) imports {m} ({})",
                    LAYERS[layer], LAYERS[l]
                ));
            }
            if LAYERS[layer] == "description" {
                wrong.push(format!(
                    "src/{rel}: description imports {m}; it imports nothing"
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports running up the layers:\n{}",
        wrong.join("\n")
    );
}

/// A circle of imports between modules (each module: a layer's child, or a whole layer's
/// own files), found by depth-first search.
fn circle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = path.iter().position(|p| p == m).unwrap();
                    let mut c = path[from..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, g, state, path) {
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
        if state.get(n.as_str()).copied().unwrap_or(0) == 0
            && let Some(c) = visit(n, graph, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_circle_of_imports() {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (rel, text) in library_files() {
        let Some((_, module)) = module_of(&rel) else {
            continue;
        };
        for (_, m) in imports(&text) {
            // A module's own children, and a layer's root files, are one module.
            let own = m == module || m.starts_with(&format!("{module}::"));
            let root = !m.contains("::") && module.starts_with(&format!("{m}::"));
            if !own && !root {
                graph.entry(module.clone()).or_default().insert(m);
            }
        }
    }
    assert_eq!(circle(&graph), None, "a circle of imports");
}

#[test]
fn modules_are_folders_with_mod_rs_and_src_has_few_loose_files() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let beside: Vec<String> = files
        .iter()
        .filter(|f| f.with_extension("").is_dir())
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        beside.is_empty(),
        "a file beside a folder of the same name: {beside:?}"
    );
    let loose: Vec<_> = std::fs::read_dir(src())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "rs"))
        .collect();
    assert!(
        loose.len() <= 8,
        "{} loose files in src/: {loose:?}",
        loose.len()
    );
    for layer in LAYERS {
        assert!(src().join(layer).is_dir(), "the layer {layer} is a folder");
    }
}

/// Function lengths: from the line of `fn` to its closing brace, by brace depth.
fn long_functions(rel: &str, text: &str, max: usize) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i].trim_start();
        let is_fn = (l.starts_with("fn ") || l.contains(" fn ") || l.starts_with("pub fn "))
            && !l.starts_with("//")
            && !l.trim_end().ends_with(';');
        if !is_fn {
            i += 1;
            continue;
        }
        let (start, mut depth, mut opened) = (i, 0i64, false);
        while i < lines.len() {
            depth += lines[i].matches('{').count() as i64 - lines[i].matches('}').count() as i64;
            opened |= lines[i].contains('{');
            i += 1;
            if opened && depth <= 0 {
                break;
            }
        }
        if i - start > max {
            out.push(format!("src/{rel}:{}: {} lines", start + 1, i - start));
        }
    }
    out
}

#[test]
fn no_function_is_longer_than_80_lines() {
    let mut long = Vec::new();
    for (rel, text) in library_files() {
        if DATA_TABLES.contains(&format!("src/{rel}").as_str()) {
            continue;
        }
        long.extend(long_functions(&rel, &text, 80));
    }
    assert!(
        long.is_empty(),
        "functions over 80 lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn the_checks_themselves_see_what_they_look_for() {
    // A test of the tests: each rule flags what it should.
    let up = imports("use crate::service::requests::CallContext;\nuse crate::ground::error;");
    assert!(
        up.contains(&(6, "service::requests".into())) && up.contains(&(0, "ground::error".into()))
    );
    let stripped =
        without_tests("a\n#[cfg(test)]\nmod tests {\n  b\n}\nc\n#[cfg(test)]\nuse x;\nd");
    assert_eq!(stripped, "a\nc\nd\n");
    let g = BTreeMap::from([
        ("a".to_string(), BTreeSet::from(["b".to_string()])),
        ("b".to_string(), BTreeSet::from(["a".to_string()])),
    ]);
    assert!(circle(&g).is_some());
    let body = format!("fn f() {{\n{}}}\n", "x;\n".repeat(90));
    assert_eq!(long_functions("x.rs", &body, 80).len(), 1);
    assert_eq!(
        module_of("physics/state/binding.rs"),
        Some((4, "physics::state".into()))
    );
}
