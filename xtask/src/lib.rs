//! Tidy checks for the luxel workspace: the architecture's invariants, as code.
//!
//! [`check_workspace`] runs them all; `cargo test` runs it through `xtask/tests/tidy.rs`, and
//! `cargo xtask tidy` runs it from the command line.
//!
//! - **Dependency direction.** Each luxel crate may depend only on the luxel crates listed for
//!   it in [`ALLOWED_DEPS`] (they all point toward `luxel-math`); `luxel-testkit` only as a
//!   dev-dependency.
//! - **File access.** `std::fs` and friends appear only in `luxel-io` (and in tests, benches,
//!   the dev-only testkit, and xtask).
//! - **Printing.** `println!`, `eprintln!`, `dbg!`, `stdout()`, `stderr()` appear only in the
//!   `luxel` CLI crate (and in tests, benches, testkit, and xtask).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// For each crate (by package name), the luxel crates it may depend on. A crate missing here
/// fails the check: add it with its allowed dependencies when the crate is created.
pub const ALLOWED_DEPS: &[(&str, &[&str])] = &[
    ("luxel-math", &[]),
    ("luxel-geometry", &["luxel-math"]),
    ("luxel-accel", &["luxel-math"]),
    ("luxel-scene", &["luxel-math", "luxel-geometry"]),
    (
        "luxel-trace",
        &["luxel-math", "luxel-geometry", "luxel-accel", "luxel-scene"],
    ),
    (
        "luxel-raster",
        &["luxel-math", "luxel-geometry", "luxel-scene"],
    ),
    ("luxel-anim", &["luxel-math", "luxel-geometry"]),
    ("luxel-io", &["luxel-math", "luxel-geometry", "luxel-scene"]),
    (
        "luxel",
        &[
            "luxel-math",
            "luxel-geometry",
            "luxel-accel",
            "luxel-scene",
            "luxel-trace",
            "luxel-raster",
            "luxel-anim",
            "luxel-io",
        ],
    ),
    ("luxel-testkit", &[]),
    ("xtask", &[]),
];

/// Crates allowed to use `std::fs`.
const FS_ALLOWED: &[&str] = &["luxel-io", "luxel-testkit", "xtask"];
/// Crates allowed to print.
const PRINT_ALLOWED: &[&str] = &["luxel", "luxel-testkit", "xtask"];

const FS_PATTERNS: &[&str] = &["std::fs", "File::open", "File::create", "OpenOptions::new"];
const PRINT_PATTERNS: &[&str] = &[
    "println!",
    "print!(",
    "eprintln!",
    "eprint!(",
    "dbg!(",
    "stdout()",
    "stderr()",
];

/// One broken rule, with its place.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Violation {
    /// The file (relative to the workspace root where possible).
    pub file: PathBuf,
    /// 1-based line, or 0 for a whole-file problem.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// The luxel dependencies declared in a `Cargo.toml`: `(section, name)` pairs where section is
/// `dependencies`, `dev-dependencies` or `build-dependencies` (target-specific tables count
/// as their plain section).
#[must_use]
pub fn luxel_deps(cargo_toml: &str) -> Vec<(String, String, usize)> {
    let mut out = Vec::new();
    let mut section = String::new();
    for (i, raw) in cargo_toml.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name = line.trim_matches(|c| c == '[' || c == ']').trim();
            // `[target.'cfg(..)'.dependencies]` and `[dependencies.luxel-math]` forms.
            let last = name.rsplit('.').next().unwrap_or(name);
            section = if ["dependencies", "dev-dependencies", "build-dependencies"].contains(&last)
            {
                last.to_string()
            } else if let Some(dep) = name
                .strip_prefix("dependencies.")
                .or_else(|| name.strip_prefix("dev-dependencies."))
            {
                let sec = if name.starts_with("dev-") {
                    "dev-dependencies"
                } else {
                    "dependencies"
                };
                if dep.starts_with("luxel") {
                    out.push((sec.to_string(), dep.to_string(), i + 1));
                }
                String::new()
            } else {
                String::new()
            };
            continue;
        }
        if section.is_empty() || line.starts_with('#') {
            continue;
        }
        let key = line
            .split(['=', '.'])
            .next()
            .unwrap_or("")
            .trim()
            .trim_matches('"');
        if key.starts_with("luxel") {
            out.push((section.clone(), key.to_string(), i + 1));
        }
    }
    out
}

/// The package name of a `Cargo.toml`.
#[must_use]
pub fn package_name(cargo_toml: &str) -> Option<String> {
    let mut in_package = false;
    for line in cargo_toml.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_package = line == "[package]";
            continue;
        }
        if in_package {
            if let Some(rest) = line.strip_prefix("name") {
                let v = rest
                    .trim_start()
                    .strip_prefix('=')?
                    .trim()
                    .trim_matches('"');
                return Some(v.to_string());
            }
        }
    }
    None
}

/// Checks one manifest against [`ALLOWED_DEPS`].
#[must_use]
pub fn check_manifest(file: &Path, cargo_toml: &str) -> Vec<Violation> {
    let mut v = Vec::new();
    let Some(name) = package_name(cargo_toml) else {
        v.push(Violation {
            file: file.into(),
            line: 0,
            message: "no [package] name".into(),
        });
        return v;
    };
    let Some((_, allowed)) = ALLOWED_DEPS.iter().find(|(n, _)| *n == name) else {
        v.push(Violation {
            file: file.into(),
            line: 0,
            message: format!("crate '{name}' is not in xtask's ALLOWED_DEPS table: add it with the luxel crates it may use"),
        });
        return v;
    };
    for (section, dep, line) in luxel_deps(cargo_toml) {
        let ok = if dep == "luxel-testkit" {
            section == "dev-dependencies"
        } else {
            allowed.contains(&dep.as_str())
        };
        if !ok {
            let why = if dep == "luxel-testkit" {
                "luxel-testkit may only be a dev-dependency".to_string()
            } else {
                format!("'{name}' may depend only on {allowed:?} (dependencies point toward luxel-math)")
            };
            v.push(Violation {
                file: file.into(),
                line,
                message: format!("{section} on '{dep}' points the wrong way: {why}"),
            });
        }
    }
    v
}

/// Checks one Rust source file of crate `krate` for file access and printing. Code after a
/// `#[cfg(test)]` line (the test module at the end of a file) and comment lines are skipped.
#[must_use]
pub fn check_source(file: &Path, krate: &str, text: &str) -> Vec<Violation> {
    let mut v = Vec::new();
    let fs_ok = FS_ALLOWED.contains(&krate);
    let print_ok = PRINT_ALLOWED.contains(&krate);
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        if line.starts_with("#[cfg(test)]") {
            break;
        }
        if line.starts_with("//") {
            continue;
        }
        // Ignore string contents crudely: a pattern inside quotes on this line is not code.
        let code = strip_strings(line);
        if !fs_ok {
            let uses_fs = FS_PATTERNS.iter().any(|p| code.contains(p))
                || (code.contains("use std::")
                    && code.contains("fs")
                    && code.contains('{')
                    && contains_word(&code, "fs"));
            if uses_fs {
                v.push(Violation {
                    file: file.into(),
                    line: i + 1,
                    message: format!("file access in '{krate}': only luxel-io touches std::fs"),
                });
            }
        }
        if !print_ok && PRINT_PATTERNS.iter().any(|p| code.contains(p)) {
            v.push(Violation {
                file: file.into(),
                line: i + 1,
                message: format!("printing in '{krate}': only the luxel CLI prints"),
            });
        }
    }
    v
}

fn contains_word(s: &str, w: &str) -> bool {
    s.split(|c: char| !c.is_alphanumeric() && c != '_')
        .any(|t| t == w)
}

fn strip_strings(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut in_str = false;
    let mut prev = '\0';
    for c in line.chars() {
        if c == '"' && prev != '\\' {
            in_str = !in_str;
            prev = c;
            continue;
        }
        if !in_str {
            out.push(c);
        }
        prev = c;
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// Runs every check over the workspace at `root`.
///
/// # Errors
/// A manifest that cannot be read.
pub fn check_workspace(root: &Path) -> std::io::Result<Vec<Violation>> {
    let mut violations = Vec::new();
    let mut crate_dirs: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.join("Cargo.toml").is_file())
        .collect();
    crate_dirs.push(root.join("xtask"));
    crate_dirs.sort();
    for dir in crate_dirs {
        let manifest_path = dir.join("Cargo.toml");
        let manifest = std::fs::read_to_string(&manifest_path)?;
        let rel = |p: &Path| p.strip_prefix(root).unwrap_or(p).to_path_buf();
        violations.extend(check_manifest(&rel(&manifest_path), &manifest));
        let krate = package_name(&manifest).unwrap_or_default();
        // Only library and binary sources: tests/, benches/ and examples/ are exempt.
        let mut files = Vec::new();
        rust_files(&dir.join("src"), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f)?;
            violations.extend(check_source(&rel(&f), &krate, &text));
        }
    }
    Ok(violations)
}

/// Formats violations one per line as `file:line: message`.
#[must_use]
pub fn report(violations: &[Violation]) -> String {
    let mut s = String::new();
    for v in violations {
        let _ = writeln!(s, "{}:{}: {}", v.file.display(), v.line, v.message);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const GEOMETRY: &str = "[package]\nname = \"luxel-geometry\"\n\n[dependencies]\nluxel-math.workspace = true\n\n[dev-dependencies]\nluxel-testkit.workspace = true\n";

    #[test]
    fn allowed_dependencies_pass() {
        assert!(check_manifest(Path::new("g/Cargo.toml"), GEOMETRY).is_empty());
    }

    #[test]
    fn wrong_way_dependency_fails() {
        let bad = GEOMETRY.replace("luxel-math.workspace", "luxel-io.workspace");
        let v = check_manifest(Path::new("g/Cargo.toml"), &bad);
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].line, 5);
        assert!(
            v[0].message.contains("'luxel-io' points the wrong way"),
            "{}",
            v[0].message
        );
        let math_on_geometry = "[package]\nname = \"luxel-math\"\n[dependencies]\nluxel-geometry = { path = \"../geometry\" }\n";
        assert_eq!(check_manifest(Path::new("m"), math_on_geometry).len(), 1);
        let testkit_normal =
            "[package]\nname = \"luxel-io\"\n[dependencies]\nluxel-testkit = { path = \"x\" }\n";
        assert_eq!(check_manifest(Path::new("i"), testkit_normal).len(), 1);
        let target = "[package]\nname = \"luxel-math\"\n[target.'cfg(unix)'.dependencies]\nluxel-io = \"1\"\n";
        assert_eq!(check_manifest(Path::new("m"), target).len(), 1);
        let unknown = "[package]\nname = \"luxel-new\"\n";
        assert_eq!(check_manifest(Path::new("n"), unknown).len(), 1);
    }

    #[test]
    fn fs_and_printing_are_caught_outside_their_crates() {
        let src = "use std::fs;\nfn f() { println!(\"x\"); }\n// println! in a comment\nlet s = \"std::fs\";\n#[cfg(test)]\nmod tests { fn g() { std::fs::read(\"x\"); } }\n";
        let v = check_source(Path::new("a.rs"), "luxel-geometry", src);
        assert_eq!(v.iter().map(|v| v.line).collect::<Vec<_>>(), vec![1, 2]);
        assert!(check_source(Path::new("a.rs"), "luxel-io", "use std::fs;\n").is_empty());
        assert_eq!(
            check_source(Path::new("a.rs"), "luxel-io", "eprintln!(\"x\");\n").len(),
            1
        );
        assert!(check_source(Path::new("a.rs"), "luxel", "eprintln!(\"x\");\n").is_empty());
        assert_eq!(
            check_source(
                Path::new("a.rs"),
                "luxel",
                "let f = std::fs::File::open(p);\n"
            )
            .len(),
            1
        );
        assert_eq!(
            check_source(Path::new("a.rs"), "luxel-math", "use std::{fs, io};\n").len(),
            1
        );
        assert_eq!(
            check_source(
                Path::new("a.rs"),
                "luxel-math",
                "let o = std::io::stdout();\n"
            )
            .len(),
            1
        );
    }
}
