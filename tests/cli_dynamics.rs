//! End to end: `ssm dynamics` as a separate process, JSON lines in and out.
#![allow(clippy::panic, clippy::unwrap_used)] // test code: a failed expectation is a panic

use std::io::Write;
use std::process::{Command, Stdio};

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/panda.toml");

fn run(args: &[&str], stdin: &str) -> (i32, String, String) {
    run_model(MODEL, args, stdin)
}

/// `ssm dynamics --model model ARGS` with `stdin`: exit code, stdout, stderr.
fn run_model(model: &str, args: &[&str], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(["dynamics", "--model", model, "--input", "-"])
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("ssm starts");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write");
    let out = child.wait_with_output().expect("ssm ends");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn field(v: &serde_json::Value, name: &str) -> Vec<f64> {
    v[name]
        .as_array()
        .unwrap_or_else(|| panic!("{name} missing in {v}"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

const MOVING: &str = r#"{"q":[0.1,-0.4,0.2,-2.0,0.3,1.6,0.5],"qd":[0.5,-0.3,0.2,0.8,-1.0,0.6,1.2],"qdd":[1.0,-2.0,3.0,-1.0,2.0,-3.0,4.0]}"#;
const AT_REST: &str =
    r#"{"q":[0.0,0.0,0.0,-1.5,0.0,1.5,0.0],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]}"#;

#[test]
fn each_input_line_gives_one_record_with_nested_enclosures() {
    let (code, out, err) = run(&[], &format!("{MOVING}\n{AT_REST}\n"));
    assert_eq!(code, 0, "{err}");
    let lines: Vec<_> = out.lines().collect();
    assert_eq!(lines.len(), 2);
    for line in lines {
        let v: serde_json::Value = serde_json::from_str(line).expect("json");
        let (tau, lo, hi) = (field(&v, "tau"), field(&v, "tau_lo"), field(&v, "tau_hi"));
        let (nlo, nhi) = (field(&v, "naive_lo"), field(&v, "naive_hi"));
        for i in 0..7 {
            assert!(lo[i] < hi[i] && nlo[i] < nhi[i]);
            // The nominal torque without payload is a member of the box.
            assert!(lo[i] <= tau[i] && tau[i] <= hi[i], "joint {i}");
            assert!(nlo[i] <= tau[i] && tau[i] <= nhi[i], "joint {i}");
        }
    }
}

#[test]
fn at_rest_the_band_holds_the_whole_coulomb_interval() {
    let (code, out, err) = run(&["--payload-max", "0"], &format!("{AT_REST}\n"));
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    let (tau, lo, hi) = (field(&v, "tau"), field(&v, "tau_lo"), field(&v, "tau_hi"));
    // Joint 2: β_c = 3.1571 N m ± 10 % → the band reaches at least ±3.47 N m
    // around the gravity torque, and the nominal tau has sign(0) = 0.
    assert!(
        hi[1] - tau[1] >= 3.1571 * 1.1 - 1e-9,
        "{} {}",
        hi[1],
        tau[1]
    );
    assert!(tau[1] - lo[1] >= 3.1571 * 1.1 - 1e-9);
}

#[test]
fn s_25_larger_payload_bound_widens_the_band() {
    let (_, small, _) = run(&["--payload-max", "0"], &format!("{MOVING}\n"));
    let (_, large, _) = run(&["--payload-max", "1.5"], &format!("{MOVING}\n"));
    let s: serde_json::Value = serde_json::from_str(small.trim()).expect("json");
    let l: serde_json::Value = serde_json::from_str(large.trim()).expect("json");
    let w = |v: &serde_json::Value, i: usize| field(v, "tau_hi")[i] - field(v, "tau_lo")[i];
    for i in 0..7 {
        assert!(w(&l, i) > w(&s, i), "joint {i}");
    }
    assert_eq!(
        field(&s, "tau"),
        field(&l, "tau"),
        "nominal tau carries no payload"
    );
}

#[test]
fn a_malformed_line_is_an_error_naming_its_number() {
    let bad = r#"{"q":[0,0,0],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]}"#;
    let (code, out, err) = run(&[], &format!("{MOVING}\n{bad}\n{MOVING}\n"));
    assert_ne!(code, 0);
    assert!(err.contains("line 2"), "{err}");
    assert_eq!(
        out.lines().count(),
        1,
        "the good first line was answered, nothing after"
    );
    let (code, _, err) = run(&[], &format!("{MOVING}\n\n"));
    assert_ne!(code, 0);
    assert!(err.contains("line 2") && err.contains("empty"), "{err}");
    let (code, _, err) = run(&[], "not json\n");
    assert_ne!(code, 0);
    assert!(err.contains("line 1"), "{err}");
}

#[test]
fn non_finite_torques_are_an_error_and_states_out_of_range_a_warning() {
    // 1e300 rad/s overflows the torques: an error naming the line, no
    // `null` record.
    let huge = r#"{"q":[0,-0.5,0,-2,0,1.5,0.8],"qd":[1e300,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]}"#;
    let (code, out, err) = run(&[], &format!("{MOVING}\n{huge}\n"));
    assert_ne!(code, 0);
    assert!(
        err.contains("line 2") && err.contains("not finite"),
        "{err}"
    );
    assert_eq!(out.lines().count(), 1, "{out}");
    assert!(!out.contains("null"), "{out}");
    // q beyond joint 1's range (±2.8973 rad): answered, with a warning.
    let beyond = r#"{"q":[5,-0.5,0,-2,0,1.5,0.8],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]}"#;
    let (code, out, err) = run(&[], &format!("{beyond}\n"));
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().count(), 1);
    assert!(
        err.contains("beyond the joint range") && err.contains("joint=1"),
        "{err}"
    );
}

#[test]
fn a_bad_model_file_is_reported_with_its_field() {
    let dir = std::env::temp_dir().join(format!("ssm-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let path = dir.join("bad.toml");
    let text = std::fs::read_to_string(MODEL).expect("model").replacen(
        "mass = 0.646926",
        "mass = -1.0",
        1,
    );
    std::fs::write(&path, text).expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "dynamics",
            "--model",
            path.to_str().expect("utf8"),
            "--input",
            "-",
        ])
        .stdin(Stdio::null())
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert!(err.contains("joints[1].link.mass"), "{err}");
}

/// `ssm dynamics` on a robot file of 6 joints (the UR5 from its URDF):
/// arrays of 6, the torques Pinocchio computes (its URDF has no friction),
/// and a line of 7 numbers is refused with the model's joint count.
#[test]
fn a_urdf_arm_reads_and_writes_arrays_of_its_dof() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let vectors: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{root}/tests/vectors/ur5_pinocchio.json")).unwrap(),
    )
    .unwrap();
    let s = &vectors["samples"][0];
    let line = serde_json::json!({"q": s["q"], "qd": s["v"], "qdd": s["a"]}).to_string();
    let ur5 = format!("{root}/config/robots/ur5.toml");
    let run_ur5 = |stdin: &str| run_model(&ur5, &[], stdin);
    let (code, out, err) = run_ur5(&format!("{line}\n"));
    assert_eq!(code, 0, "{err}");
    let rec: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let tau = field(&rec, "tau");
    let want: Vec<f64> = s["tau"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(tau.len(), 6);
    for (a, b) in tau.iter().zip(&want) {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
            "{tau:?} vs {want:?}"
        );
    }
    let (lo, hi) = (field(&rec, "tau_lo"), field(&rec, "tau_hi"));
    assert!((0..6).all(|i| lo[i] <= tau[i] && tau[i] <= hi[i]));
    let (code, _, err) = run_ur5(&format!("{MOVING}\n"));
    assert_ne!(code, 0);
    assert!(err.contains("line 1") && err.contains("6 joints"), "{err}");
}
