//! Wrong invocations are refused before any work, in words: a flag out of
//! range names the flag and the value, a file that is no recording says
//! so, and an error's cause is said once.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// Run `ssm args` from the repository root: (exit code, stderr).
fn ssm(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(args)
        .current_dir(ROOT)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn flags_out_of_range_are_refused_before_any_work() {
    let out = std::env::temp_dir().join(format!("ssm_refusals_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    for (args, flag, value) in [
        (vec!["demo", "--seconds=-1"], "--seconds", "-1"),
        (vec!["demo", "--seconds", "0"], "--seconds", "0"),
        (vec!["bench", "--checks", "0"], "--checks", "0"),
        (
            vec![
                "simulate",
                "--experiment",
                "robustness",
                "--sims",
                "0",
                "--out",
                o,
            ],
            "--sims",
            "0",
        ),
    ] {
        let (code, err) = ssm(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(
            err.contains(flag) && err.contains(&format!("'{value}'")),
            "{args:?}: {err}"
        );
        // Not passed on to a child (no `mock-controller` usage error).
        assert!(!err.contains("mock-controller"), "{args:?}: {err}");
    }
    assert!(!out.exists(), "simulate --sims 0 wrote {}", out.display());
}

#[test]
fn a_file_that_is_no_recording_is_named_as_such() {
    let (code, err) = ssm(&["replay", "README.md"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("README.md is not an MCAP file"), "{err}");
    assert!(!err.contains("settings"), "{err}");
}

#[test]
fn an_error_s_cause_is_said_once() {
    let (code, err) = ssm(&["tightness", "--model", "nope.urdf"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("cannot read nope.urdf"), "{err}");
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}
