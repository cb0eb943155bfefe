//! The library's layers import only downward, so there is no import circle: each file under
//! `src/<layer>/` may name `crate::<other>` only for layers below its own. The order is the one
//! `src/lib.rs` documents. Checked by reading every source file, so a new upward import fails
//! here.

use std::path::Path;

/// Layers, lowest first, with what each may import.
const ALLOWED: [(&str, &[&str]); 11] = [
    ("model", &[]),
    ("io", &["model"]),
    ("design", &["model", "io"]),
    ("engine", &["model", "io", "design"]),
    ("track", &["model", "io"]),
    ("truth", &["model", "io", "design", "track"]),
    ("ident", &["model", "io", "design", "engine", "track"]),
    (
        "study",
        &["model", "io", "design", "engine", "track", "truth", "ident"],
    ),
    ("sweep", &["model", "io", "design", "engine"]),
    (
        "optimize",
        &["model", "io", "design", "engine", "ident", "sweep"],
    ),
    (
        "report",
        &[
            "model", "io", "design", "truth", "engine", "track", "ident", "study", "sweep",
            "optimize",
        ],
    ),
];

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_import_goes_down_a_layer() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut bad = Vec::new();
    let mut checked = 0;
    for (layer, allowed) in ALLOWED {
        let mut fs = Vec::new();
        files(&root.join(layer), &mut fs);
        assert!(!fs.is_empty(), "layer {layer} has no files");
        for f in fs {
            let text = std::fs::read_to_string(&f).unwrap();
            for (n, line) in text.lines().enumerate() {
                let mut rest = line;
                while let Some(i) = rest.find("crate::") {
                    let after = &rest[i + 7..];
                    let name: String = after
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    checked += 1;
                    if name != layer && !allowed.contains(&name.as_str()) {
                        bad.push(format!(
                            "{}:{}: layer {layer} imports crate::{name}",
                            f.strip_prefix(&root).unwrap().display(),
                            n + 1
                        ));
                    }
                    rest = after;
                }
            }
        }
    }
    // lib.rs declares exactly the table's layers, in its `layers!(...)` list.
    let lib = std::fs::read_to_string(root.join("lib.rs")).unwrap();
    let list = lib
        .split("\nlayers!(")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .expect("lib.rs declares its layers with `layers!(...)`");
    let declared: Vec<&str> = list
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    for l in &declared {
        assert!(
            ALLOWED.iter().any(|(n, _)| n == l),
            "lib.rs declares `{l}`, which the layer table does not know"
        );
    }
    for (n, _) in ALLOWED {
        assert!(
            declared.contains(&n),
            "the layer table knows `{n}`, which lib.rs does not declare"
        );
    }
    assert!(
        checked > 100,
        "only {checked} imports seen: is the scan broken?"
    );
    assert!(
        bad.is_empty(),
        "imports against the layers:\n{}",
        bad.join("\n")
    );
}

#[test]
fn no_source_file_is_over_700_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut fs = Vec::new();
    files(&root, &mut fs);
    let long: Vec<String> = fs
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            (n > 700).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "files over 700 lines: {long:?}");
    let main = std::fs::read_to_string(root.join("main.rs")).unwrap();
    assert!(
        main.lines().count() < 300,
        "main.rs is {} lines",
        main.lines().count()
    );
}

#[test]
fn the_truth_takes_only_geometry_from_the_model() {
    // `caudal truth` must not be caudal's model in disguise: from `crate::model` it may use the
    // hull's sections and the fin's planform, never the loads, the state or the stepping loop.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/truth");
    let mut fs = Vec::new();
    files(&root, &mut fs);
    let mut bad = Vec::new();
    for f in fs {
        let text = std::fs::read_to_string(&f).unwrap();
        for (n, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("//") {
                continue; // a comment may name the model it differs from
            }
            let uses_model = line.match_indices("crate::model::").any(|(i, _)| {
                let rest = &line[i + 14..];
                !(rest.starts_with("hull") || rest.starts_with("lifting_surface"))
            });
            if uses_model || line.contains(".swimmer(") {
                bad.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "the truth uses the model's physics:\n{}",
        bad.join("\n")
    );
}

/// The command line lives in the binary (`src/cli/`, `src/main.rs`): the library parses no
/// arguments, prints nothing, and returns typed errors, so none of its files names clap,
/// anyhow or indicatif, or prints.
#[test]
fn the_library_holds_no_command_line() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut fs = Vec::new();
    files(&root, &mut fs);
    let mut bad = Vec::new();
    let mut seen = 0;
    for f in fs {
        let rel = f.strip_prefix(&root).unwrap();
        if rel.starts_with("cli") || rel == Path::new("main.rs") {
            continue;
        }
        seen += 1;
        let text = std::fs::read_to_string(&f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in [
                "clap::",
                "anyhow",
                "indicatif",
                "println!",
                "eprintln!",
                "eprint!(",
            ] {
                if code.contains(word) {
                    bad.push(format!("{}:{}: {}", rel.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        seen > 50,
        "only {seen} library files seen: is the scan broken?"
    );
    assert!(
        bad.is_empty(),
        "the library names the command line:\n{}",
        bad.join("\n")
    );
}

/// The sibling modules a source file names: `super::NAME` (at the top level, `super::{a, b}`
/// groups too) and `crate::PATH::NAME` where PATH is the file's own parent module, outside its
/// `#[cfg(test)]` module.
fn siblings_named(text: &str, parent: &str, siblings: &[String]) -> Vec<String> {
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap_or(text);
    // Comments name modules without importing them.
    let code: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = code.as_str();
    let mut out = Vec::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut names = Vec::new();
    for (prefix, _) in text.match_indices("super::") {
        let after = &text[prefix + 7..];
        if let Some(group) = after.strip_prefix('{') {
            let mut depth = 0;
            let mut start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if start && (c.is_alphanumeric() || c == '_') => {
                        names.push(ident(&group[i..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            names.push(ident(after));
        }
    }
    let own = format!("crate::{parent}::");
    for (i, _) in text.match_indices(&own) {
        names.push(ident(&text[i + own.len()..]));
    }
    for n in names {
        if siblings.contains(&n) && !out.contains(&n) {
            out.push(n);
        }
    }
    out
}

/// No import circle among the files of one folder (`mod.rs` aside, which declares them): a
/// file that names a sibling never is named back by it, directly or through others.
#[test]
fn no_import_circle_among_sibling_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut dirs = vec![root.clone()];
    let mut circles = Vec::new();
    let mut edges_seen = 0;
    while let Some(dir) = dirs.pop() {
        let mut stems = Vec::new();
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p.clone());
                stems.push(p.file_name().unwrap().to_string_lossy().into_owned());
            } else if p.extension().is_some_and(|x| x == "rs") {
                let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
                if !["mod", "lib", "main"].contains(&stem.as_str()) {
                    stems.push(stem);
                }
            }
        }
        let parent = dir
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .replace('/', "::");
        if parent.is_empty() || parent == "cli" {
            continue;
        }
        let text_of = |stem: &str| -> String {
            let file = dir.join(format!("{stem}.rs"));
            let mut t = std::fs::read_to_string(&file).unwrap_or_default();
            if t.is_empty() {
                // A folder module: every file in it speaks for it.
                let mut fs = Vec::new();
                files(&dir.join(stem), &mut fs);
                for f in fs {
                    let inner: String = std::fs::read_to_string(&f)
                        .unwrap()
                        .split("#[cfg(test)]\nmod tests")
                        .next()
                        .unwrap_or_default()
                        .lines()
                        .filter(|l| !l.trim_start().starts_with("//"))
                        .map(|l| format!("{l}\n"))
                        .collect();
                    // Inside the folder, `super::` is the folder itself; only the
                    // `crate::PATH::` form names its siblings.
                    let own = format!("crate::{parent}::");
                    for (i, _) in inner.match_indices(&own) {
                        t.push_str(&inner[i..(i + own.len() + 40).min(inner.len())]);
                        t.push('\n');
                    }
                }
            }
            t
        };
        let graph: Vec<(String, Vec<String>)> = stems
            .iter()
            .map(|s| {
                let named = siblings_named(&text_of(s), &parent, &stems);
                (s.clone(), named.into_iter().filter(|n| n != s).collect())
            })
            .collect();
        edges_seen += graph.iter().map(|(_, v)| v.len()).sum::<usize>();
        // A circle: a sibling that reaches itself.
        for (start, _) in &graph {
            let mut stack: Vec<(String, Vec<String>)> = vec![(start.clone(), vec![start.clone()])];
            let mut seen = std::collections::BTreeSet::new();
            while let Some((node, path)) = stack.pop() {
                let next = &graph.iter().find(|(n, _)| *n == node).unwrap().1;
                for n in next {
                    if n == start {
                        let mut p = path.clone();
                        p.push(n.clone());
                        circles.push(format!("{parent}: {}", p.join(" -> ")));
                    } else if seen.insert(n.clone()) {
                        let mut p = path.clone();
                        p.push(n.clone());
                        stack.push((n.clone(), p));
                    }
                }
            }
        }
    }
    assert!(
        edges_seen > 20,
        "only {edges_seen} sibling imports seen: is the scan broken?"
    );
    circles.sort();
    circles.dedup();
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}
