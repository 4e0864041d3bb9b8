//! The house's size rules, which a review otherwise checks by eye: no source file over 800
//! lines, and no Rust function of the program over 120 but the one docs/architecture.md names
//! ("Files and functions").

use std::path::{Path, PathBuf};

/// The most lines a source file of the program may have.
const MOST_LINES: usize = 800;

fn source_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            source_files(&path, out);
        } else if matches!(path.extension().and_then(|e| e.to_str()), Some("rs" | "py")) {
            out.push(path);
        }
    }
}

#[test]
fn no_source_file_is_over_800_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "crates/physics/src", "python/src", "python/wingbeat"] {
        source_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "the walk found the sources");
    let long: Vec<String> = files
        .iter()
        .filter_map(|path| {
            let lines = std::fs::read_to_string(path).unwrap().lines().count();
            (lines > MOST_LINES).then(|| format!("{}: {lines} lines", path.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "over {MOST_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// The most lines a Rust function of the program may have.
const MOST_FUNCTION_LINES: usize = 120;

/// The functions longer on purpose, each with its reason in docs/architecture.md.
const LONGER_ON_PURPOSE: [&str; 1] = ["gradient_blade_pass"];

/// Each Rust function of `text` with its length in lines, from its `fn` line to the line that
/// closes its body, by counting braces: not a parser, but enough to find a long function, and
/// checked below against the one length docs/architecture.md gives.
fn functions(text: &str) -> Vec<(String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(at) = words.iter().position(|w| *w == "fn") else {
            continue;
        };
        if !words[..at]
            .iter()
            .all(|w| w.starts_with("pub") || matches!(*w, "async" | "const" | "unsafe" | "extern"))
        {
            continue;
        }
        let Some(name) = words.get(at + 1) else {
            continue;
        };
        let name: String = name
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        for (end, body) in lines.iter().enumerate().skip(start) {
            if !opened && body.trim_end().ends_with(';') {
                break;
            }
            for c in body.chars() {
                match c {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth == 0 {
                found.push((name, end - start + 1));
                break;
            }
        }
    }
    found
}

#[test]
fn no_function_is_over_120_lines_but_the_one_named() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "crates/physics/src", "python/src"] {
        source_files(&root.join(dir), &mut files);
    }
    let mut long = Vec::new();
    let mut seen = 0;
    for path in files.iter().filter(|p| p.extension().unwrap() == "rs") {
        for (name, lines) in functions(&std::fs::read_to_string(path).unwrap()) {
            seen += 1;
            if lines > MOST_FUNCTION_LINES && !LONGER_ON_PURPOSE.contains(&name.as_str()) {
                long.push(format!("{}: {name}, {lines} lines", path.display()));
            }
        }
    }
    assert!(seen > 500, "the walk found the functions ({seen})");
    assert!(
        long.is_empty(),
        "over {MOST_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
    // The walk measures: the named one is found, and is as long as the docs say.
    let gradient =
        std::fs::read_to_string(root.join("crates/physics/src/model/gradient.rs")).unwrap();
    let (_, lines) = functions(&gradient)
        .into_iter()
        .find(|(name, _)| name == "gradient_blade_pass")
        .expect("the gradient pass");
    let docs = std::fs::read_to_string(root.join("docs/architecture.md")).unwrap();
    assert!(
        docs.contains(&format!("{lines} lines")),
        "docs/architecture.md gives the gradient pass's length, {lines} lines"
    );
}
