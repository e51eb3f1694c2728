//! The layering of ARCHITECTURE.md, checked on the source: each top-level module of the
//! library imports only the modules below it, so there is no import circle and the physics
//! knows nothing of scenes, stages or the store. Also the file-size and error-type rules.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What each module may use (`crate::X` paths, comments excluded), lowest layer first.
const ALLOWED: &[(&str, &[&str])] = &[
    ("rng", &[]),
    ("physics", &["rng"]),
    ("scene", &["physics"]),
    ("analysis", &["physics"]),
    ("store", &[]),
    ("artifact", &["physics", "scene", "analysis", "store"]),
    (
        "stages",
        &["rng", "physics", "scene", "analysis", "store", "artifact"],
    ),
    (
        "output",
        &[
            "physics", "scene", "analysis", "store", "artifact", "stages",
        ],
    ),
    (
        "study",
        &[
            "physics", "scene", "analysis", "store", "artifact", "stages", "output",
        ],
    ),
];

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

/// The source without `//` comments (doc comments cite other modules freely).
fn code_of(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

fn library_files() -> Vec<(String, PathBuf)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .into_iter()
        .filter_map(|p| {
            let rel = p.strip_prefix(&src).unwrap().to_path_buf();
            let first = rel.components().next()?.as_os_str().to_str()?.to_string();
            let module = first.trim_end_matches(".rs").to_string();
            (module != "cli" && module != "main" && module != "lib").then_some((module, p))
        })
        .collect()
}

#[test]
fn modules_import_only_the_layers_below_them() {
    let allowed: BTreeMap<&str, &[&str]> = ALLOWED.iter().copied().collect();
    let mut wrong = Vec::new();
    for (module, path) in library_files() {
        let Some(ok) = allowed.get(module.as_str()) else {
            wrong.push(format!(
                "{}: module `{module}` is not in ALLOWED",
                path.display()
            ));
            continue;
        };
        let code = code_of(&std::fs::read_to_string(&path).unwrap());
        for (i, _) in code.match_indices("crate::") {
            let used: String = code[i + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if used != module && !ok.contains(&used.as_str()) {
                wrong.push(format!(
                    "{}: `{module}` uses `crate::{used}`",
                    path.display()
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "layering broken:\n{}", wrong.join("\n"));
}

#[test]
fn no_library_file_is_over_800_lines_and_no_error_is_a_string() {
    let mut wrong = Vec::new();
    for (_, path) in library_files() {
        let text = std::fs::read_to_string(&path).unwrap();
        let lines = text.lines().count();
        if lines > 800 {
            wrong.push(format!("{}: {lines} lines", path.display()));
        }
        let code = code_of(&text);
        let flat: String = code.split_whitespace().collect::<Vec<_>>().join(" ");
        for (i, _) in flat.match_indices("Result<") {
            // The error type: what follows the last top-level comma of the Result's arguments.
            let mut depth = 0;
            let mut last_comma = None;
            let mut end = None;
            for (k, c) in flat[i + 7..].char_indices() {
                match c {
                    '<' | '(' | '[' => depth += 1,
                    '>' | ')' | ']' if depth == 0 => {
                        end = Some(k);
                        break;
                    }
                    '>' | ')' | ']' => depth -= 1,
                    ',' if depth == 0 => last_comma = Some(k),
                    _ => {}
                }
            }
            if let (Some(c), Some(e)) = (last_comma, end)
                && flat[i + 7..][c + 1..e].trim() == "String"
            {
                wrong.push(format!("{}: `Result<_, String>`", path.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
