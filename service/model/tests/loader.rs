//! What the robot-file loader refuses, accepts and says, on edits of the
//! shipped UR5 and Panda URDFs: each refusal names the element and its
//! line; what it leaves out (a branch off the base, the links beyond the
//! tip and their mass) it reports.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use ssm_model::robot_file::{RobotFile, RobotFileError, build, load_notes};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn robot(name: &str, urdf: &str) -> (RobotFile, String) {
    let text = std::fs::read_to_string(format!("{ROOT}/config/robots/{name}.toml")).unwrap();
    let urdf = std::fs::read_to_string(format!("{ROOT}/config/robots/{urdf}")).unwrap();
    (toml::from_str(&text).unwrap(), urdf)
}

fn ur5() -> (RobotFile, String) {
    robot("ur5", "ur5/ur5_robot.urdf")
}

/// The element, its line and the message of an element error.
fn element_error(e: RobotFileError) -> (String, usize, String) {
    match e {
        RobotFileError::Element {
            element,
            line,
            message,
            ..
        } => (element, line, message),
        other => panic!("expected an error naming a URDF element, got: {other}"),
    }
}

fn line_of(text: &str, pat: &str) -> usize {
    text.lines().position(|l| l.contains(pat)).unwrap() + 1
}

const EXTRA_LINK: &str = "<link name=\"extra\"><inertial><mass value=\"1\"/><origin xyz=\"0 0 0\"/>\
    <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>";

#[test]
fn a_duplicate_link_name_is_refused_naming_the_link() {
    let (file, urdf) = ur5();
    let bad = urdf.replacen(
        "</robot>",
        "<link name=\"forearm_link\"><inertial><mass value=\"1\"/><origin xyz=\"0 0 0\"/>\
         <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link></robot>",
        1,
    );
    let (element, line, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "link \"forearm_link\"");
    assert_eq!(line, line_of(&bad, "<link name=\"forearm_link\""));
    assert!(message.contains("defined twice"), "{message}");
}

#[test]
fn a_link_with_two_parent_joints_is_refused_naming_both() {
    let (file, urdf) = ur5();
    let bad = urdf.replacen(
        "</robot>",
        "<joint name=\"second_parent\" type=\"fixed\"><parent link=\"base_link\"/>\
         <child link=\"forearm_link\"/></joint></robot>",
        1,
    );
    let (element, _, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "link \"forearm_link\"");
    assert!(
        message.contains("two joints") && message.contains("second_parent"),
        "{message}"
    );
}

#[test]
fn a_mimic_joint_on_the_chain_is_refused() {
    let (file, urdf) = ur5();
    let at = line_of(&urdf, "<joint name=\"wrist_1_joint\"");
    let lines: Vec<&str> = urdf.lines().collect();
    let close = (at..lines.len())
        .find(|&i| lines[i].contains("</joint>"))
        .unwrap();
    let mut edited: Vec<String> = lines.iter().map(|l| (*l).to_owned()).collect();
    edited.insert(
        close,
        "    <mimic joint=\"elbow_joint\" multiplier=\"1\"/>".into(),
    );
    let bad = edited.join("\n");
    let (element, line, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "joint \"wrist_1_joint\"");
    assert_eq!(line, at);
    assert!(
        message.contains("mimics joint \"elbow_joint\""),
        "{message}"
    );
}

#[test]
fn a_moving_branch_off_the_base_is_ignored_and_said() {
    let (file, urdf) = ur5();
    let good = build(&file, &urdf, "ur5.urdf").unwrap();
    let with_head = urdf.replacen(
        "</robot>",
        &format!(
            "{EXTRA_LINK}<joint name=\"head_pan\" type=\"revolute\"><parent link=\"base_link\"/>\
             <child link=\"extra\"/><axis xyz=\"0 0 1\"/>\
             <limit effort=\"1\" lower=\"-1\" upper=\"1\" velocity=\"1\"/></joint></robot>"
        ),
        1,
    );
    let model = build(&file, &with_head, "ur5.urdf").unwrap();
    assert_eq!(model.dof, good.dof);
    assert_eq!(
        model.nominal_bodies(),
        good.nominal_bodies(),
        "the arm is unchanged"
    );
    let notes = load_notes(&file, &with_head, "ur5.urdf").unwrap();
    assert_eq!(notes.ignored_joints, ["head_pan"]);
    // Off a moving link it still branches the chain: refused.
    let off_arm = with_head.replace(
        "<joint name=\"head_pan\" type=\"revolute\"><parent link=\"base_link\"/>",
        "<joint name=\"head_pan\" type=\"revolute\"><parent link=\"forearm_link\"/>",
    );
    let (element, _, message) = element_error(build(&file, &off_arm, "ur5.urdf").unwrap_err());
    assert_eq!(element, "joint \"head_pan\"");
    assert!(message.contains("branches"), "{message}");
}

#[test]
fn the_mass_beyond_the_tip_is_reported() {
    // The Panda's hand and fingers hang beyond panda_link8: not the arm's.
    let (file, urdf) = robot("panda", "panda/panda.urdf");
    let notes = load_notes(&file, &urdf, "panda.urdf").unwrap();
    for l in ["panda_hand", "panda_leftfinger", "panda_rightfinger"] {
        assert!(notes.beyond_tip.iter().any(|b| b == l), "{notes:?}");
    }
    // Their mass, summed here from each link's own <link> block.
    let mass_of = |name: &str| -> f64 {
        let start = urdf.find(&format!("<link name=\"{name}\"")).unwrap();
        let rest = &urdf[start..];
        let block = &rest[..rest.find("</link>").map_or(rest.len(), |e| e)];
        let block = if rest.starts_with(&format!("<link name=\"{name}\"/>")) {
            ""
        } else {
            block
        };
        block.find("<mass value=\"").map_or(0.0, |i| {
            block[i + 13..].split('"').next().unwrap().parse().unwrap()
        })
    };
    let expected: f64 = notes.beyond_tip.iter().map(|l| mass_of(l)).sum();
    assert!(expected > 0.5, "the hand weighs something: {expected}");
    assert!(
        (notes.mass_beyond_tip - expected).abs() < 1e-12,
        "{notes:?} vs {expected}"
    );
    // The UR5's tool0 has nothing beyond it.
    let (file, urdf) = ur5();
    let notes = load_notes(&file, &urdf, "ur5.urdf").unwrap();
    assert_eq!(notes.mass_beyond_tip, 0.0, "{notes:?}");
}

#[test]
fn a_negative_mass_is_reported_as_given() {
    let (file, urdf) = ur5();
    let bad = urdf.replacen("<mass value=\"8.393\"/>", "<mass value=\"-1\"/>", 1);
    assert_ne!(bad, urdf, "test edit not found");
    let (element, line, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "link \"upper_arm_link\"");
    assert_eq!(line, line_of(&bad, "<link name=\"upper_arm_link\">"));
    assert!(
        message.contains("-1") && !message.contains("mass 0"),
        "{message}"
    );
}

/// The URDF's own errors, which urdf-rs reports in serde's words ("custom:
/// missing field velocity", "No elements found"), name the element and
/// its line.
#[test]
fn urdf_format_errors_name_the_element_and_its_line() {
    let (file, urdf) = ur5();
    let at = |pat: &str| line_of(&urdf, pat);
    let cases = [
        (
            urdf.replacen("<mass value=\"8.393\"/>", "<mass value=\"8.393kg\"/>", 1),
            "link \"upper_arm_link\"",
            at("<mass value=\"8.393\"/>"),
            "no unit",
        ),
        (
            urdf.replacen(
                "name=\"elbow_joint\" type=\"revolute\"",
                "name=\"elbow_joint\" type=\"revolut\"",
                1,
            ),
            "joint \"elbow_joint\"",
            at("<joint name=\"elbow_joint\""),
            "type=\"revolut\"",
        ),
        (
            urdf.replacen(" velocity=\"3.15\"/>", "/>", 1),
            "joint \"shoulder_pan_joint\"",
            at("velocity=\"3.15\"/>"),
            "without velocity=",
        ),
    ];
    for (bad, element, line, words) in cases {
        assert_ne!(bad, urdf, "test edit not found: {words}");
        let (e, l, m) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
        assert_eq!((e.as_str(), l), (element, line), "{m}");
        assert!(m.contains(words), "{m}");
    }
    // Not XML at all.
    let e = build(&file, "this is no URDF", "ur5.urdf").unwrap_err();
    assert!(e.to_string().contains("no <robot> element"), "{e}");
}
