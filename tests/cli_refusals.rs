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

/// A two-joint arm whose second link's only collision geometry is a
/// sphere: its fitted capsule has both ends at the centre, which the
/// loader refuses.
const SPHERE_ARM: &str = r#"<robot name="sphere_arm">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.1 0.1 0.3"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit effort="50" lower="-3" upper="3" velocity="2"/></joint>
  <link name="l2">
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit effort="30" lower="-2" upper="2" velocity="2"/></joint>
</robot>
"#;

#[test]
fn fit_capsules_write_validates_the_whole_file_and_writes_all_or_nothing() {
    let dir = std::env::temp_dir().join(format!("ssm_fit_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("arm.urdf"), SPHERE_ARM).unwrap();
    let ur10 = std::fs::read_to_string(format!("{ROOT}/config/robots/ur10.toml")).unwrap();
    let file: String = ur10
        .lines()
        .map(|l| match l.split(" = ").next() {
            Some("urdf") => "urdf = \"arm.urdf\"".to_owned(),
            Some("base_link") => "base_link = \"base\"".to_owned(),
            Some("tip_link") => "tip_link = \"l2\"".to_owned(),
            Some("home") => "home = [0.0, 0.3]".to_owned(),
            _ => l.to_owned(),
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    let path = dir.join("arm.toml");
    std::fs::write(&path, &file).unwrap();
    let (code, err) = ssm(&["fit-capsules", "--write", path.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("unchanged"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        file,
        "the file was touched"
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left.len(), 2, "a temporary file was left behind: {left:?}");
    // Printed (no --write), the section is shown for editing by hand.
    let (code, err) = ssm(&["fit-capsules", path.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
