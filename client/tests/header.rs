//! The committed C header is what cbindgen makes of `src/ffi.rs` and
//! `src/driver/config.rs` today, and it compiles as C and as C++.
//!
//! After changing the C API, regenerate it:
//! `SSM_BLESS=1 cargo test -p ssm-client --test header`.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::path::{Path, PathBuf};
use std::process::Command;

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn committed() -> PathBuf {
    crate_dir().join("include/ssm_client.h")
}

/// The header as cbindgen generates it from `src/ffi.rs` and
/// `src/driver/config.rs` (every exported item lives in one of them: the
/// functions, and the settings struct the C API shares with the driver;
/// parsing named files needs no `cargo metadata`).
fn generate() -> String {
    let dir = crate_dir();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/ffi.rs"))
        .with_src(dir.join("src/driver/config.rs"))
        .generate()
        .unwrap();
    let mut out = Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).unwrap()
}

#[test]
fn the_committed_header_is_the_generated_one() {
    let fresh = generate();
    let path = committed();
    if std::env::var_os("SSM_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &fresh).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let old = std::fs::read_to_string(&path).unwrap_or_default();
    if old != fresh {
        let line = old
            .lines()
            .zip(fresh.lines())
            .position(|(a, b)| a != b)
            .map_or(old.lines().count().min(fresh.lines().count()), |i| i);
        panic!(
            "client/include/ssm_client.h is out of date with src/ffi.rs and src/driver/config.rs (first \
             difference at line {}:\n  committed: {:?}\n  generated: {:?}).\nRegenerate it with\n  \
             SSM_BLESS=1 cargo test -p ssm-client --test header\nand commit it.",
            line + 1,
            old.lines().nth(line).unwrap_or("<end>"),
            fresh.lines().nth(line).unwrap_or("<end>"),
        );
    }
}

/// A tool this test needs is missing: under CI (`CI` set) that is a
/// failure, since `.ci/run` installs what the tests need; elsewhere the
/// test says so and skips.
fn missing_tool(why: &str) {
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false");
    assert!(
        !ci,
        "{why}; CI is set, so this test fails instead of skipping (install the tool)"
    );
    eprintln!("skipped: {why}");
}

fn have(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn syntax_check(tool: &str, args: &[&str], header: &Path) {
    let out = Command::new(tool).args(args).arg(header).output().unwrap();
    assert!(
        out.status.success(),
        "{tool} {args:?} {}:\n{}",
        header.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_header_compiles_as_c_and_as_cpp() {
    let h = committed();
    for (tool, lang) in [("gcc", "c"), ("g++", "c++")] {
        if !have(tool) {
            missing_tool(&format!("{lang}: no {tool} on this machine"));
            continue;
        }
        let std = if lang == "c" {
            "-std=c99"
        } else {
            "-std=c++17"
        };
        syntax_check(
            tool,
            &[
                "-fsyntax-only",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                std,
                "-x",
                lang,
            ],
            &h,
        );
    }
}
