//! The repository stands alone: no tracked document or data file (`*.md`, `*.toml`, `*.ssd`)
//! names a place outside it, so a user who clones it finds everything it refers to. Refused: the
//! design folder beside the repository (a `..`-path naming `shared`), a relative Markdown link
//! that resolves above the repository root, and an absolute path into a machine's own folders
//! (`/work/`, `/home/`, `/root/`, `/Users/`, `/mnt/`, `/media/`, a Windows drive). Test fixtures
//! (`tests/data/`, `tests/fmus/`) and this file are excepted.

use std::path::{Component, Path, PathBuf};
use std::process::Command;

/// Files outside this task's area that are known to break the rule and are being cleaned on
/// their own branches; each must be removed from this list once its fix is merged.
const EXPECTED_TO_BE_FIXED: &[&str] = &[];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

fn tracked(root: &Path) -> Vec<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(root)
        .args(["ls-files", "-z", "--", "*.md", "*.toml", "*.ssd"])
        .output()
        .expect("git runs");
    assert!(out.status.success(), "git ls-files failed");
    String::from_utf8(out.stdout)
        .expect("UTF-8 paths")
        .split('\0')
        .filter(|p| !p.is_empty())
        .map(str::to_string)
        .collect()
}

fn excepted(path: &str) -> bool {
    path.contains("tests/data/") || path.starts_with("tests/fmus/") || path.contains("/fixtures/")
}

/// `a/b/../c` -> `a/c`; `None` if it climbs above the start.
fn normalize(p: &Path) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    Some(out)
}

/// The problems of one file's text, as "line N: why".
fn problems(path: &str, text: &str) -> Vec<String> {
    const MACHINE_ROOTS: &[&str] = &["/work/", "/home/", "/root/", "/Users/", "/mnt/", "/media/"];
    let dir = Path::new(path).parent().unwrap_or(Path::new(""));
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if line.contains("../shared") {
            found.push(format!(
                "line {n}: names ../shared (outside the repository)"
            ));
        }
        for r in MACHINE_ROOTS {
            // An absolute path starts the token: after a space, quote, bracket, backtick or
            // the line start (so `a/work/` inside a relative path is not one).
            for (at, _) in line.match_indices(r) {
                let before = line[..at].chars().next_back();
                if before.is_none_or(|c| " \t\"'`([<=:".contains(c)) {
                    found.push(format!("line {n}: absolute path {:?}", &line[at..]));
                }
            }
        }
        let b = line.as_bytes();
        for w in 0..b.len().saturating_sub(2) {
            let starts = w == 0 || !b[w - 1].is_ascii_alphanumeric();
            if starts && b[w].is_ascii_uppercase() && b[w + 1] == b':' && b[w + 2] == b'\\' {
                found.push(format!("line {n}: Windows absolute path"));
            }
        }
        if path.ends_with(".md") {
            // Markdown links: ](target) with a relative target must stay inside the repository.
            for (at, _) in line.match_indices("](") {
                let rest = &line[at + 2..];
                let target = rest.split([')', ' ', '#']).next().unwrap_or("");
                if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                if normalize(&dir.join(target)).is_none() {
                    found.push(format!("line {n}: link {target:?} leaves the repository"));
                }
            }
        }
    }
    found
}

#[test]
fn no_tracked_document_or_data_file_names_a_place_outside_the_repository() {
    let root = root();
    let files = tracked(&root);
    assert!(
        files.iter().any(|f| f == "README.md"),
        "git ls-files found the documents"
    );
    let mut bad = Vec::new();
    for f in &files {
        if excepted(f) {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(root.join(f)) else {
            continue; // deleted in the work tree but still tracked
        };
        let p = problems(f, &text);
        if !p.is_empty() && !EXPECTED_TO_BE_FIXED.contains(&f.as_str()) {
            bad.push(format!("{f}: {}", p.join("; ")));
        }
    }
    assert!(
        bad.is_empty(),
        "files naming places outside the repository:\n{}",
        bad.join("\n")
    );
}

/// The checker itself: each kind of reference is caught, harmless look-alikes are not.
#[test]
fn the_checker_catches_each_kind_and_spares_look_alikes() {
    let catches = [
        ("README.md", "see [design](../shared/DESIGN.md)"),
        ("a/b.toml", "# Source: /work/shared/spec/train4.md"),
        ("docs/x.md", "[up](../../outside.md)"),
        ("x.toml", "path = \"/home/user/data.toml\""),
        ("x.md", "at C:\\Users\\me\\fmu"),
    ];
    for (path, text) in catches {
        assert!(!problems(path, text).is_empty(), "{path}: {text}");
    }
    let spares = [
        (
            "docs/x.md",
            "[arch](../ARCHITECTURE.md) and [data](data.md#vehicles)",
        ),
        (
            "x.md",
            "a shared library; file:///tmp/x; https://example.org/a/../b",
        ),
        (
            "x.toml",
            "profile = \"fmu-wagons/profiles/a.prw\" # rel/work/x is relative",
        ),
    ];
    for (path, text) in spares {
        assert_eq!(problems(path, text), Vec::<String>::new(), "{path}: {text}");
    }
}
