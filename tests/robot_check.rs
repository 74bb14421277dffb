//! `ssm robot check`, the robot-file doctor: every shipped robot file is
//! fit (exit 0); a UR5 whose shoulder cannot hold its home pose is not
//! (exit 1), with one line naming the joint, the torque and the fix.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::process::Command;

mod common;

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
                    && text.contains("fastest verified stop from home")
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

/// Where example-robot-data's URDFs are: `SSM_EXAMPLE_ROBOT_DATA` (its
/// `share/example-robot-data/robots` folder; `.ci/test` installs the PyPI
/// package into a venv and sets it), else the `python3` on PATH's
/// site-packages.
fn example_robot_data() -> Option<std::path::PathBuf> {
    let dir = match std::env::var_os("SSM_EXAMPLE_ROBOT_DATA") {
        Some(d) => std::path::PathBuf::from(d),
        None => {
            let out = Command::new("python3")
                .args([
                    "-c",
                    "import sysconfig; print(sysconfig.get_paths()['purelib'])",
                ])
                .output()
                .ok()?;
            std::path::PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
                .join("cmeel.prefix/share/example-robot-data/robots")
        }
    };
    dir.is_dir().then_some(dir)
}

/// Three arms this repository does not ship, written for the test from
/// example-robot-data's URDFs: a robot file as an integrator writes it
/// from `docs/robots.md` (chain, home, the two limits a URDF lacks), no
/// capsules (one per body from the joint origins).
const ARMS: [(&str, &str, &str, &str, &str, usize, &str); 3] = [
    (
        "ur3",
        "ur_description/urdf/ur3_robot.urdf",
        "base_link",
        "tool0",
        "[0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]",
        6,
        "",
    ),
    // A 5-joint hobby arm; its gripper's moving jaw lies beyond the tip.
    (
        "so100",
        "so_arm_description/urdf/so100.urdf",
        "base",
        "gripper",
        "[0.0, 1.6, -1.6, 0.0, 0.0]",
        5,
        "",
    ),
    // A humanoid's 7-joint arm on its torso: the chain starts at the
    // torso link (the head and the other arm branch off it), the torso
    // is the body the arm must stay out of, the floor 1 m below.
    (
        "talos_left_arm",
        "talos_data/robots/talos_reduced.urdf",
        "torso_2_link",
        "arm_left_7_link",
        "[0.0, 0.4, 0.0, -0.6, 0.0, 0.0, 0.0]",
        7,
        "[mount]\nkind = \"body\"\nfloor_height = 1.0\nbody = { a = [0.0, 0.0, -0.1], b = [0.0, 0.0, 0.35], radius = 0.12 }\n",
    ),
];

#[test]
fn three_arms_from_example_robot_data() {
    let Some(robots) = example_robot_data() else {
        common::missing_tool(
            "example-robot-data is not installed (pip install example-robot-data, or set \
             SSM_EXAMPLE_ROBOT_DATA to its share/example-robot-data/robots folder)",
        );
        return;
    };
    let dir = std::env::temp_dir().join(format!("ssm_robot_check_erd_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, urdf, base, tip, home, dof, mount) in ARMS {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(
            &file,
            format!(
                "name = \"{name} (example-robot-data, written for the test)\"\n\
                 urdf = \"{}\"\nbase_link = \"{base}\"\ntip_link = \"{tip}\"\nhome = {home}\n\n\
                 [limits]\nqdd_max = 10.0\njerk_max = 500.0\n\n\
                 [uncertainty]\nmass = 0.05\ncom = 0.025\ninertia = 0.05\nviscous = 0.10\ncoulomb = 0.10\n\
                 floor = {{ com = 0.002, inertia = 1e-5, coulomb = 0.05 }}\n\n\
                 [payload]\nmass_max = 0.5\ncom_min = [-0.02, -0.02, 0.0]\ncom_max = [0.02, 0.02, 0.05]\n\n{mount}",
                robots.join(urdf).display()
            ),
        )
        .unwrap();
        let (code, text) = check(file.to_str().unwrap());
        println!("== ssm robot check {name}.toml (exit {code:?})\n{text}");
        // It loads (0 fit or 1 not fit, never 2), and says every part.
        assert!(matches!(code, Some(0 | 1)), "{name}: exit {code:?}\n{text}");
        for part in [
            format!("joints {dof},"),
            "gravity at home".to_string(),
            "fastest verified stop from home".to_string(),
        ] {
            assert!(text.contains(&part), "{name}: no {part:?}\n{text}");
        }
        assert!(
            text.contains("reference scenario: draws a task")
                || text.contains("problem: the reference scenario draws no task"),
            "{name}\n{text}"
        );
        // The verdict matches the exit code, and every problem has its line.
        if code == Some(0) {
            assert!(text.contains("fit: no problem found"), "{text}");
        } else {
            assert!(
                text.contains("not fit:") && text.contains("  problem: "),
                "{text}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
