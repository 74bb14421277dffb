//! `ssm robot check`, the robot-file doctor: every shipped robot file is
//! fit (exit 0); a UR5 whose shoulder cannot hold its home pose is not
//! (exit 1), with one line naming the joint, the torque and the fix.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::process::Command;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn check(file: &str) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(["robot", "check", file, "--samples", "200"])
        .current_dir(ROOT)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr),
    )
}

#[test]
fn every_shipped_robot_file_is_fit() {
    let mut n = 0;
    for e in std::fs::read_dir(format!("{ROOT}/config/robots")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let (code, text) = check(p.to_str().unwrap());
            assert_eq!(code, Some(0), "{}:\n{text}", p.display());
            assert!(text.contains("fit: no problem found"), "{text}");
            assert!(
                text.contains("gravity at home")
                    && text.contains("reference scenario: draws a task"),
                "{text}"
            );
            n += 1;
        }
    }
    assert!(n >= 6, "{n} robot files");
    // The Panda's hand hangs beyond its tip: said, with its mass.
    let (_, text) = check("config/robots/panda.toml");
    assert!(
        text.contains("beyond the tip: 0.") && text.contains("panda_hand"),
        "{text}"
    );
}

#[test]
fn a_home_the_arm_cannot_hold_is_a_problem_with_its_fix() {
    let dir = std::env::temp_dir().join(format!("ssm_robot_check_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = std::fs::read_to_string(format!("{ROOT}/config/robots/ur5/ur5_robot.urdf")).unwrap();
    // The shoulder lift joint (joint 2) limited to 10 N·m: gravity at home
    // needs about 16 N·m nominal, more robust.
    let at = urdf.find("<joint name=\"shoulder_lift_joint\"").unwrap();
    let lim = at + urdf[at..].find("effort=\"150.0\"").unwrap();
    let weak = format!(
        "{}effort=\"10.0\"{}",
        &urdf[..lim],
        &urdf[lim + "effort=\"150.0\"".len()..]
    );
    std::fs::write(dir.join("ur5.urdf"), weak).unwrap();
    let file = std::fs::read_to_string(format!("{ROOT}/config/robots/ur5.toml"))
        .unwrap()
        .replace("urdf = \"ur5/ur5_robot.urdf\"", "urdf = \"ur5.urdf\"");
    let path = dir.join("ur5.toml");
    std::fs::write(&path, file).unwrap();
    let (code, text) = check(path.to_str().unwrap());
    assert_eq!(code, Some(1), "{text}");
    let line = text
        .lines()
        .find(|l| l.contains("problem: joint 2: holding home needs"))
        .unwrap_or_else(|| panic!("no problem line for joint 2:\n{text}"));
    assert!(
        line.contains("effort 10.0 N·m") && line.contains("choose a home"),
        "{line}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
