//! The source tree shows the pipeline (STYLE.md, habit 2): one folder per part, each
//! importing only the parts before it, no import circles between files, and the
//! scenario above every stage whose configuration it composes. Read from the source
//! files themselves: a `use` or a path through `crate::` or `super::` is an import of
//! the file that defines that module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's parts, lowest first: a file may import its own part and those before
/// it, never one after.
const LAYERS: [&[&str]; 12] = [
    &["units", "config"],
    &["model"],
    &["pipeline"],
    &["physics"],
    &["sensor"],
    &["flight", "record"],
    &["scenario"],
    // The rooms of the activities a user runs by name (STYLE.md, habit 11): the sensor
    // test first, the ones built on it next, the regressions over all of them.
    &["study"],
    &["identify", "rehearse", "sweep"],
    &["iterate"],
    &["regress"],
    &["output"],
];

/// The longest function body a reader should have to hold at once (lines).
const MAX_FUNCTION_LINES: usize = 120;

/// The longest file that is one concept (lines, STYLE.md habit 11); a longer file says
/// why it is one piece in its opening comment, on a line starting [`ONE_PIECE`].
const MAX_FILE_LINES: usize = 600;

/// How a long file's opening comment says why it is one piece.
const ONE_PIECE: &str = "//! One piece:";

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a library file: `src/pipeline/card.rs` → ["pipeline", "card"],
/// `src/model/mod.rs` → ["model"], `src/lib.rs` → [].
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

/// The code of a file without its comments (line comments and doc comments).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every path a file names through `crate::`, `super::` or, in a `use`, one of its
/// own child modules, as absolute module paths; nested `use a::{b, c::d}` expanded.
fn imported_paths(code: &str, module: &[String], children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let resolve = |segments: &[&str]| -> Option<Vec<String>> {
        let (mut base, rest): (Vec<String>, &[&str]) = match segments.first() {
            Some(&"crate") => (Vec::new(), &segments[1..]),
            Some(&"super") => {
                let mut base = module.to_vec();
                let mut rest = segments;
                while rest.first() == Some(&"super") {
                    base.pop();
                    rest = &rest[1..];
                }
                (base, rest)
            }
            Some(first) if children.contains(*first) => (module.to_vec(), segments),
            _ => return None,
        };
        base.extend(rest.iter().map(|s| s.to_string()));
        Some(base)
    };
    // `use` statements, with their braces expanded.
    for statement in code.split(';') {
        let statement = statement.trim();
        let Some(tree) = statement
            .strip_prefix("pub use ")
            .or_else(|| statement.strip_prefix("use "))
            .or_else(|| statement.strip_prefix("pub(crate) use "))
        else {
            continue;
        };
        let mut leaves = Vec::new();
        expand(&tree.replace(char::is_whitespace, ""), "", &mut leaves);
        for leaf in leaves {
            let segments: Vec<&str> = leaf.split("::").filter(|s| !s.is_empty()).collect();
            out.extend(resolve(&segments));
        }
    }
    // Paths written inline in the code: through `crate::`, `super::` or one of the
    // file's own child modules (`lvm::parse(..)` in `record/mod.rs` is an import of
    // `record/lvm.rs`).
    let starts: Vec<String> = ["crate", "super"]
        .into_iter()
        .map(String::from)
        .chain(children.iter().cloned())
        .map(|s| s + "::")
        .collect();
    for start in &starts {
        for (i, _) in code.match_indices(start.as_str()) {
            if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let path: String = code[i..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let segments: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            out.extend(resolve(&segments));
        }
    }
    out
}

/// Expands a use tree `a::{b, c::{d, e}}` into its leaves `a::b`, `a::c::d`, `a::c::e`.
fn expand(tree: &str, prefix: &str, out: &mut Vec<String>) {
    match tree.find('{') {
        None => out.push(format!("{prefix}{}", tree.split(" as ").next().unwrap())),
        Some(open) => {
            let head = &tree[..open];
            let inner = &tree[open + 1..tree.rfind('}').unwrap()];
            let mut depth = 0;
            let mut begin = 0;
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        expand(&inner[begin..i], &format!("{prefix}{head}"), out);
                        begin = i + 1;
                    }
                    _ => {}
                }
            }
            if begin < inner.len() {
                expand(&inner[begin..], &format!("{prefix}{head}"), out);
            }
        }
    }
}

/// The library's files, by module path, and each file's imports (files, by module path).
fn import_graph() -> BTreeMap<Vec<String>, (PathBuf, BTreeSet<Vec<String>>)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    // The binary's files (main.rs, cli/) sit on top of the library and are not in it.
    files.retain(|f| {
        let rel = f.strip_prefix(&src).unwrap();
        rel != Path::new("main.rs") && !rel.starts_with("cli")
    });
    let modules: BTreeMap<Vec<String>, PathBuf> = files
        .iter()
        .map(|f| (module_of(&src, f), f.clone()))
        .collect();
    let mut graph = BTreeMap::new();
    for (module, file) in &modules {
        let children: BTreeSet<String> = modules
            .keys()
            .filter(|m| m.len() == module.len() + 1 && m.starts_with(module))
            .map(|m| m.last().unwrap().clone())
            .collect();
        let text = code(&std::fs::read_to_string(file).unwrap());
        let mut imports = BTreeSet::new();
        for path in imported_paths(&text, module, &children) {
            // The file defining the longest module prefix of the path.
            let target = (0..=path.len())
                .rev()
                .map(|n| path[..n].to_vec())
                .find(|p| modules.contains_key(p))
                .unwrap();
            if &target != module {
                imports.insert(target);
            }
        }
        graph.insert(module.clone(), (file.clone(), imports));
    }
    graph
}

fn layer(module: &[String]) -> Option<usize> {
    let top = module.first()?;
    LAYERS
        .iter()
        .position(|names| names.contains(&top.as_str()))
}

#[test]
fn every_part_imports_only_the_parts_before_it() {
    let graph = import_graph();
    let mut wrong = Vec::new();
    for (module, (file, imports)) in &graph {
        let Some(own) = layer(module) else { continue };
        for target in imports {
            if let Some(theirs) = layer(target)
                && theirs > own
            {
                wrong.push(format!("{} imports {}", file.display(), target.join("::")));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the pipeline's order:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn every_library_file_belongs_to_a_part() {
    let graph = import_graph();
    let orphans: Vec<_> = graph
        .keys()
        .filter(|m| !m.is_empty() && layer(m).is_none())
        .map(|m| m.join("::"))
        .collect();
    assert!(
        orphans.is_empty(),
        "files outside the parts of LAYERS: {orphans:?}"
    );
}

#[test]
fn no_import_circles_between_files() {
    let graph = import_graph();
    // Depth-first search for a back edge; report the circle.
    fn visit(
        node: &Vec<String>,
        graph: &BTreeMap<Vec<String>, (PathBuf, BTreeSet<Vec<String>>)>,
        stack: &mut Vec<Vec<String>>,
        done: &mut BTreeSet<Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        if let Some(i) = stack.iter().position(|n| n == node) {
            return Some(stack[i..].to_vec());
        }
        if done.contains(node) {
            return None;
        }
        stack.push(node.clone());
        for next in &graph[node].1 {
            if let Some(circle) = visit(next, graph, stack, done) {
                return Some(circle);
            }
        }
        stack.pop();
        done.insert(node.clone());
        None
    }
    let mut done = BTreeSet::new();
    for node in graph.keys() {
        if let Some(circle) = visit(node, &graph, &mut Vec::new(), &mut done) {
            let names: Vec<String> = circle
                .iter()
                .map(|m| graph[m].0.display().to_string())
                .collect();
            panic!("import circle: {} → back to the first", names.join(" → "));
        }
    }
}

#[test]
fn the_checks_see_real_imports() {
    // The graph is not empty by accident: the physics twin imports the model, the
    // scenario every stage's configuration.
    let graph = import_graph();
    let imports = |m: &[&str]| &graph[&m.iter().map(|s| s.to_string()).collect::<Vec<_>>()].1;
    assert!(imports(&["physics"]).contains(&vec!["model".to_string()]));
    for stage in [
        vec!["pipeline", "profile"],
        vec!["pipeline", "card"],
        vec!["physics"],
        vec!["sensor", "imu"],
        vec!["flight", "cueing"],
    ] {
        let stage: Vec<String> = stage.iter().map(|s| s.to_string()).collect();
        assert!(imports(&["scenario"]).contains(&stage), "{stage:?}");
    }
}

#[test]
fn no_function_is_longer_than_a_reader_can_hold() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut long = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let t = line.trim_start();
            let is_fn = ["fn ", "pub fn ", "pub(crate) fn ", "pub(super) fn "]
                .iter()
                .any(|p| t.starts_with(p));
            if !is_fn {
                continue;
            }
            let indent = line.len() - t.len();
            // The body ends at the first `}` at the signature's indentation.
            let end = lines[i..]
                .iter()
                .position(|l| l.len() > indent && l.trim_start() == "}" && l.len() - 1 == indent)
                .map_or(0, |n| n + 1);
            if end > MAX_FUNCTION_LINES {
                long.push(format!("{}:{} {} lines", file.display(), i + 1, end));
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
}

#[test]
fn no_file_is_longer_than_one_concept() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut long = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let lines = text.lines().count();
        let says_why = text
            .lines()
            .take_while(|l| l.starts_with("//!"))
            .any(|l| l.starts_with(ONE_PIECE));
        if lines > MAX_FILE_LINES && !says_why {
            long.push(format!("{}: {lines} lines", file.display()));
        }
    }
    assert!(
        long.is_empty(),
        "files over {MAX_FILE_LINES} lines whose opening comment does not say why they are one piece (`{ONE_PIECE}`):\n{}",
        long.join("\n")
    );
}

#[test]
fn every_activity_has_its_room() {
    // The rooms of STYLE.md habit 11, each a folder whose `mod.rs` opens by saying what
    // it does.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for room in ["study", "identify", "rehearse", "sweep", "regress"] {
        let text = std::fs::read_to_string(src.join(room).join("mod.rs"))
            .unwrap_or_else(|e| panic!("src/{room}/mod.rs: {e}"));
        assert!(
            text.starts_with("//! "),
            "src/{room}/mod.rs opens without saying what the room does"
        );
    }
}
