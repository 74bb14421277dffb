//! The core is the safety path: no clocks, no I/O, no solver, no
//! offline or runtime crate. This test reads `service/core/Cargo.toml` and
//! every `.rs` file under `service/core/src` and fails on
//!
//! * a forbidden crate among the dependencies (outside
//!   `[dev-dependencies]`; `rand` may be a dev-dependency of the unit
//!   tests, the others not at all), and
//! * `std::time`, `std::fs`, `std::net` or `std::thread` in non-test code.
//!
//! Simple rule for test code: files named `tests.rs` are skipped, and so
//! is everything after a line containing `#[cfg(test)]` (test modules come
//! last in a file).
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::fs;
use std::path::{Path, PathBuf};

/// Crates the core must not depend on.
const FORBIDDEN_CRATES: &[&str] = &[
    "clarabel",
    "plotters",
    "rayon",
    "rand",
    "rand_chacha",
    "hdrhistogram",
    "clap",
    "tracing-subscriber",
    "libc",
    "sd-notify",
    "indicatif",
    "iceoryx2",
    "ssm-client",
    "ssm-lab",
    "ssm-model",
    "ssm-runtime",
    "ssm-cli",
    "ssm-testkit",
];

/// Crates allowed as dev-dependencies (the unit tests draw random states;
/// the behavioural tests take the scenario from the test kit, the robot
/// files from the model crate, and run the client's controller core on
/// the commands).
const DEV_ALLOWED: &[&str] = &[
    "rand",
    "rand_chacha",
    "ssm-testkit",
    "ssm-model",
    "ssm-client",
];

/// Modules of `std` the core must not use.
const FORBIDDEN_STD: &[&str] = &["std::time", "std::fs", "std::net", "std::thread"];

fn manifest_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// `(section, crate name)` of every dependency line of the manifest.
fn dependencies(manifest: &str) -> Vec<(String, String)> {
    let mut section = String::new();
    let mut deps = Vec::new();
    for line in manifest.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if let Some(s) = line.strip_prefix('[') {
            section = s.trim_end_matches(']').trim().to_owned();
            // `[dependencies.foo]` / `[target.'…'.dependencies.foo]`.
            if let Some((head, name)) = section.rsplit_once('.')
                && head.ends_with("dependencies")
            {
                deps.push((head.to_owned(), name.to_owned()));
            }
            continue;
        }
        if section.ends_with("dependencies")
            && let Some((name, _)) = line.split_once('=')
        {
            let name = name.trim().trim_matches('"');
            let name = name.split('.').next().unwrap_or(name);
            deps.push((section.clone(), name.to_owned()));
        }
    }
    deps
}

fn is_forbidden(section: &str, name: &str) -> bool {
    let name = name.replace('_', "-");
    let hit = FORBIDDEN_CRATES.iter().any(|c| c.replace('_', "-") == name);
    let dev = section.ends_with("dev-dependencies");
    hit && !(dev && DEV_ALLOWED.iter().any(|c| c.replace('_', "-") == name))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `(line number, line)` of the non-test code of a source file using a
/// forbidden `std` module (also as `use std::{…, fs, …}`).
fn std_uses(text: &str) -> Vec<(usize, String)> {
    let mut hits = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.contains("#[cfg(test)]") {
            break;
        }
        let code = line.split("//").next().unwrap_or("");
        let flat: String = code.chars().filter(|c| !c.is_whitespace()).collect();
        let direct = FORBIDDEN_STD.iter().any(|m| {
            let m: String = m.chars().filter(|c| !c.is_whitespace()).collect();
            flat.contains(&format!("{m}::")) || flat.contains(&format!("{m};")) || flat == m
        });
        let grouped = flat.contains("std::{")
            && ["time", "fs", "net", "thread"].iter().any(|m| {
                let inner = flat.split("std::{").nth(1).unwrap_or("");
                inner.split([',', '}', ':']).any(|p| p == *m)
            });
        if direct || grouped {
            hits.push((n + 1, line.to_owned()));
        }
    }
    hits
}

#[test]
fn the_manifest_names_no_forbidden_crate() {
    let text = fs::read_to_string(manifest_dir().join("Cargo.toml")).unwrap();
    let deps = dependencies(&text);
    assert!(
        deps.iter().any(|(_, n)| n == "ssm-shm-types"),
        "the parser found the dependencies: {deps:?}"
    );
    let bad: Vec<_> = deps.iter().filter(|(s, n)| is_forbidden(s, n)).collect();
    assert!(
        bad.is_empty(),
        "forbidden dependencies of ssm-core: {bad:?}"
    );
}

#[test]
fn the_sources_use_no_clock_file_network_or_thread() {
    let mut files = Vec::new();
    rust_files(&manifest_dir().join("src"), &mut files);
    assert!(files.len() > 20, "found the sources: {files:?}");
    let mut bad = Vec::new();
    for f in files {
        if f.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let text = fs::read_to_string(&f).unwrap();
        for (n, line) in std_uses(&text) {
            bad.push(format!("{}:{n}: {}", f.display(), line.trim()));
        }
    }
    assert!(
        bad.is_empty(),
        "std modules forbidden in ssm-core:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_checks_catch_what_they_should() {
    let manifest = "[dependencies]\nrayon = \"1\"\nssm-shm-types.workspace = true\n\
                    [dev-dependencies]\nrand.workspace = true\nclap = \"4\"\n\
                    [dependencies.iceoryx2]\nversion = \"0.10\"\n";
    let bad: Vec<_> = dependencies(manifest)
        .into_iter()
        .filter(|(s, n)| is_forbidden(s, n))
        .map(|(_, n)| n)
        .collect();
    assert_eq!(bad, ["rayon", "clap", "iceoryx2"]);
    assert_eq!(std_uses("use std::time::Instant;\n").len(), 1);
    assert_eq!(std_uses("let t = std::fs::read_to_string(p);\n").len(), 1);
    assert_eq!(std_uses("use std::{fmt, thread};\n").len(), 1);
    assert_eq!(
        std_uses("// std::fs in a comment\nuse std::fmt;\n").len(),
        0
    );
    assert_eq!(
        std_uses("#[cfg(test)]\nmod tests { use std::time::Instant; }\n").len(),
        0
    );
}
