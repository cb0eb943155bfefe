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
