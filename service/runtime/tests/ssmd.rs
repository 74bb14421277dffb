//! The systemd unit's binary, `ssmd`, as a process: its three subcommands,
//! and `ssmd serve` alone (no peers) answering every check with a stop
//! and writing its report, the latency histogram included, as JSON only.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::path::Path;
use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

#[test]
fn ssmd_has_the_runtime_subcommands_only() {
    let out = Command::new(env!("CARGO_BIN_EXE_ssmd"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let help = String::from_utf8_lossy(&out.stdout);
    for sub in ["serve", "record", "replay"] {
        assert!(help.contains(sub), "{help}");
    }
    for offline in [
        "demo",
        "bench",
        "simulate",
        "mock-controller",
        "plot-latency",
    ] {
        assert!(!help.contains(offline), "{offline} in ssmd's help:\n{help}");
    }
}

#[test]
fn ssmd_serve_without_peers_stops_every_check_and_writes_json() {
    let dir = std::env::temp_dir().join(format!("ssmd_test_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let prefix = format!("ssmd_{}", std::process::id());
    let config = Path::new(ROOT).join("config/service.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_ssmd"))
        .args(["serve", "--checks", "40", "--prefix", &prefix, "--config"])
        .arg(&config)
        .arg("--report")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let text = std::fs::read_to_string(dir.join("service.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["checks"].as_u64(), Some(40), "{v}");
    // No robot, path or human: every command a stop, for stale input.
    assert_eq!(v["stop_commands"].as_u64(), Some(40), "{v}");
    assert_eq!(v["reasons"]["stale_input"].as_u64(), Some(40), "{v}");
    let hist = v["check_us_histogram"].as_array().unwrap();
    let counted: u64 = hist.iter().map(|b| b[1].as_u64().unwrap()).sum();
    assert_eq!(counted, 40, "{v}");
    // The daemon draws nothing.
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, ["service.json"], "{files:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
