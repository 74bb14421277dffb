//! Any serial arm from its URDF (`config/robots/*.toml`): the kinematics,
//! the mass matrix and the torques of every shipped robot against
//! Pinocchio, an independent implementation (`tests/vectors/*.json`, made
//! by `tests/vectors/gen_pinocchio.py` from the same vendored URDFs), the
//! robust enclosure sound on sampled and extremal parameter sets, the
//! Panda from its URDF against the Panda from its DH table, and the errors
//! of bad robot files (field, or URDF element and line).
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use rand::SeedableRng;
use serde::Deserialize;
use ssm_core::dynamics::{DynamicsWorkspace, inverse_dynamics_with, mass_matrix};
use ssm_core::kinematics::{Frames, forward_kinematics};
use ssm_core::model::{Friction, RobotModel};
use ssm_lab::random_state;
use ssm_model::files::load_model;
use ssm_model::robot_file::{RobotFile, RobotFileError, build};
use ssm_shm_types::{MAX_DOF, pad};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// The shipped robots (file stem of `config/robots/*.toml` and of
/// `tests/vectors/*_pinocchio.json`) and their joint counts.
const ROBOTS: [(&str, usize); 6] = [
    ("ur5", 6),
    ("ur10", 6),
    ("panda", 7),
    ("kinova", 6),
    ("xarm7", 7),
    ("z1", 6),
];

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    tip_translation: [f64; 3],
    tip_rotation: [[f64; 3]; 3],
    mass_matrix: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Vectors {
    joint_names: Vec<String>,
    samples: Vec<Sample>,
}

fn robot(name: &str) -> RobotModel {
    load_model(format!("{ROOT}/config/robots/{name}.toml"))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn vectors(name: &str) -> Vectors {
    let text = std::fs::read_to_string(format!("{ROOT}/tests/vectors/{name}_pinocchio.json"))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    serde_json::from_str(&text).unwrap()
}

fn no_friction() -> [Friction<f64>; MAX_DOF] {
    [Friction {
        viscous: 0.0,
        coulomb: 0.0,
    }; MAX_DOF]
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1.0)
}

#[test]
fn s_27_shipped_robots_match_pinocchio() {
    for (name, dof) in ROBOTS {
        let model = robot(name);
        let v = vectors(name);
        assert_eq!(model.dof, dof, "{name}");
        assert_eq!(model.joint_names, v.joint_names, "{name}");
        let mut ws = DynamicsWorkspace::new();
        let mut frames = Frames::new();
        let (mut worst_tau, mut worst_m, mut worst_x) = (0.0f64, 0.0f64, 0.0f64);
        for s in &v.samples {
            let (q, qd, qdd) = (pad(&s.q), pad(&s.v), pad(&s.a));
            // Pinocchio's RNEA has no friction: the nominal bodies alone.
            let tau = inverse_dynamics_with(
                &model,
                &mut ws,
                &q,
                &qd,
                &qdd,
                &model.nominal_bodies(),
                &no_friction(),
            );
            let scale = s.tau.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..dof {
                worst_tau = worst_tau.max(rel(tau[i], s.tau[i], scale));
            }
            assert!(tau[dof..].iter().all(|t| *t == 0.0), "{name}: padding");
            let m = mass_matrix(&model, &model.nominal_bodies(), &q);
            let mscale = s
                .mass_matrix
                .iter()
                .flatten()
                .fold(0.0f64, |a, x| a.max(x.abs()));
            for i in 0..dof {
                for k in 0..dof {
                    worst_m = worst_m.max(rel(m[i][k], s.mass_matrix[i][k], mscale));
                }
            }
            forward_kinematics(&model, &q, &mut frames);
            let tip = dof + 1;
            for r in 0..3 {
                worst_x = worst_x.max((frames.pos[tip].0[r] - s.tip_translation[r]).abs());
                for c in 0..3 {
                    worst_x = worst_x.max((frames.rot[tip].0[r][c] - s.tip_rotation[r][c]).abs());
                }
            }
        }
        eprintln!(
            "{name}: worst torque {worst_tau:.1e}, mass matrix {worst_m:.1e}, tip {worst_x:.1e}"
        );
        assert!(
            worst_tau <= 1e-9,
            "{name}: torques off by {worst_tau:e} (relative)"
        );
        assert!(worst_m <= 1e-9, "{name}: mass matrix off by {worst_m:e}");
        assert!(worst_x <= 1e-9, "{name}: tip pose off by {worst_x:e}");
    }
}

/// The robust enclosure of every shipped robot (and the two others)
/// holds every torque of parameter sets sampled in its box (half of them
/// vertices) and of the extremal sets of each joint, at random states: the
/// tightness report counts the misses.
#[test]
fn s_24_robust_enclosure_sound_for_shipped_robots() {
    for (name, _) in ROBOTS {
        let model = robot(name);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let r = ssm_lab::tightness_report(&model, &mut rng, 300, 8);
        assert_eq!(r.misses, 0, "{name}: torques outside an enclosure");
        assert_eq!(r.robust.len(), model.dof);
        assert!(
            r.robust.iter().all(|s| s.min >= 1.0),
            "{name}: narrower than the inner estimate"
        );
    }
}

/// The Panda from its URDF and the Panda from its DH table with the same
/// inertials (`config/panda-gaz2019.toml`, Gaz et al.'s identified
/// parameters, which the URDF carries): the same flange positions and the
/// same torques.
#[test]
fn s_27_panda_from_urdf_is_panda_from_dh_table() {
    let urdf = robot("panda");
    let dh = load_model(format!("{ROOT}/config/panda-gaz2019.toml")).unwrap();
    assert_eq!((urdf.dof, dh.dof), (7, 7));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut ws = DynamicsWorkspace::new();
    let (mut fu, mut fd) = (Frames::new(), Frames::new());
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let (q, qd, qdd) = random_state(&dh, &mut rng);
        forward_kinematics(&urdf, &q, &mut fu);
        forward_kinematics(&dh, &q, &mut fd);
        for k in 1..=8 {
            for r in 0..3 {
                worst.0 = worst.0.max((fu.pos[k].0[r] - fd.pos[k].0[r]).abs());
            }
        }
        let a = inverse_dynamics_with(
            &urdf,
            &mut ws,
            &q,
            &qd,
            &qdd,
            &urdf.nominal_bodies(),
            &no_friction(),
        );
        let b = inverse_dynamics_with(
            &dh,
            &mut ws,
            &q,
            &qd,
            &qdd,
            &dh.nominal_bodies(),
            &no_friction(),
        );
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..7 {
            worst.1 = worst.1.max(rel(a[i], b[i], scale));
        }
    }
    assert!(worst.0 < 1e-9, "frame origins differ by {} m", worst.0);
    assert!(worst.1 < 1e-6, "torques differ by {:e} (relative)", worst.1);
}

fn ur5_file() -> (RobotFile, String) {
    let text = std::fs::read_to_string(format!("{ROOT}/config/robots/ur5.toml")).unwrap();
    let urdf = std::fs::read_to_string(format!("{ROOT}/config/robots/ur5/ur5_robot.urdf")).unwrap();
    (toml::from_str(&text).unwrap(), urdf)
}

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

#[test]
fn bad_robot_files_name_the_field_or_the_urdf_element_and_its_line() {
    let (file, urdf) = ur5_file();
    let line_of = |pat: &str| urdf.lines().position(|l| l.contains(pat)).unwrap() + 1;
    // A missing link.
    let mut f = file.clone();
    f.tip_link = "no_such_link".into();
    let e = build(&f, &urdf, "ur5.urdf").unwrap_err();
    assert!(
        e.to_string().contains("tip_link") && e.to_string().contains("no_such_link"),
        "{e}"
    );
    // A non-positive mass.
    let bad = urdf.replacen("<mass value=\"8.393\"/>", "<mass value=\"-1.0\"/>", 1);
    assert_ne!(bad, urdf, "test edit not found");
    let (element, line, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "link \"upper_arm_link\"");
    assert_eq!(line, line_of("<link name=\"upper_arm_link\">"));
    assert!(message.contains("mass"), "{message}");
    // A non-physical inertia (triangle inequality).
    let bad = urdf.replacen("<inertia ixx=\"0.22689067591\"", "<inertia ixx=\"5.0\"", 1);
    assert_ne!(bad, urdf, "test edit not found");
    let (element, _, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "link \"upper_arm_link\"");
    assert!(message.contains("triangle"), "{message}");
    // A joint without limits.
    let bad = urdf.replacen(
        "<limit effort=\"150.0\" lower=\"-3.14159265359\" upper=\"3.14159265359\" velocity=\"3.15\"/>",
        "<limit effort=\"150.0\" lower=\"0\" upper=\"0\" velocity=\"3.15\"/>",
        1,
    );
    assert_ne!(bad, urdf, "test edit not found");
    let (element, line, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "joint \"elbow_joint\"");
    assert_eq!(line, line_of("<joint name=\"elbow_joint\""));
    assert!(message.contains("position limits"), "{message}");
    // A chain that branches: a moving joint off a link of the chain.
    let bad = urdf.replacen(
        "</robot>",
        "<link name=\"extra\"><inertial><mass value=\"1\"/><origin xyz=\"0 0 0\"/>\
         <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\
         <joint name=\"extra_joint\" type=\"revolute\"><parent link=\"forearm_link\"/>\
         <child link=\"extra\"/><axis xyz=\"0 0 1\"/>\
         <limit effort=\"1\" lower=\"-1\" upper=\"1\" velocity=\"1\"/></joint></robot>",
        1,
    );
    let (element, _, message) = element_error(build(&file, &bad, "ur5.urdf").unwrap_err());
    assert_eq!(element, "joint \"extra_joint\"");
    assert!(message.contains("branches"), "{message}");
    // A DOF above the maximum: nine joints in a row.
    let mut long = String::from("<robot name=\"long\"><link name=\"l0\"/>");
    for k in 1..=9 {
        long += &format!(
            "<link name=\"l{k}\"><inertial><mass value=\"1\"/><origin xyz=\"0 0 0.1\"/>\
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\
             <joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{k}\"/>\
             <origin xyz=\"0 0 0.2\"/><axis xyz=\"0 1 0\"/>\
             <limit effort=\"10\" lower=\"-1\" upper=\"1\" velocity=\"1\"/></joint>",
            k - 1
        );
    }
    long += "</robot>";
    let mut f = file.clone();
    f.base_link = "l0".into();
    f.tip_link = "l9".into();
    f.home = vec![0.0; 9];
    f.ssl.clear();
    let e = build(&f, &long, "long.urdf").unwrap_err();
    assert!(e.to_string().contains("between 1 and 8"), "{e}");
    // The same arm cut at eight joints loads (the limit is 8, not less).
    f.tip_link = "l8".into();
    f.home = vec![0.0; 8];
    let eight = build(&f, &long, "long.urdf").unwrap();
    assert_eq!(eight.dof, 8);
    // A per-joint list of the wrong length names its field.
    let mut f = file.clone();
    f.limits.jerk_max = ssm_model::robot_file::PerJoint::Each(vec![1000.0; 5]);
    let e = build(&f, &urdf, "ur5.urdf").unwrap_err();
    assert!(e.to_string().contains("limits.jerk_max"), "{e}");
}

/// The fitted capsules of the UR5 hold every vertex of its collision
/// meshes (checked with parry's capsule, an independent point query), the
/// section they print loads, and a mesh the fitter cannot read (COLLADA,
/// the Kinova's) is named with its link.
#[test]
fn s_26_fitted_capsules_cover_the_collision_meshes() {
    use parry3d_f64::math::Vector;
    use parry3d_f64::query::PointQuery;
    use ssm_lab::fit_capsules::{fit_capsule, fit_robot_file, stl_vertices, to_toml};
    let caps = fit_robot_file(format!("{ROOT}/config/robots/ur5.toml")).unwrap();
    assert_eq!(caps.len(), 6);
    // Each body's link carries one mesh, in its own frame (no collision
    // origin in these URDFs).
    let ur5 = [
        ("shoulder_link", "ur5/meshes/collision/shoulder"),
        ("upper_arm_link", "ur5/meshes/collision/upperarm"),
        ("forearm_link", "ur5/meshes/collision/forearm"),
        ("wrist_1_link", "ur5/meshes/collision/wrist1"),
        ("wrist_2_link", "ur5/meshes/collision/wrist2"),
        ("wrist_3_link", "ur5/meshes/collision/wrist3"),
    ];
    let panda_caps = fit_robot_file(format!("{ROOT}/config/robots/panda.toml")).unwrap();
    assert_eq!(panda_caps.len(), 7);
    let panda: Vec<(String, String)> = (1..=7)
        .map(|k| {
            (
                format!("panda_link{k}"),
                format!("panda/meshes/collision/link{k}"),
            )
        })
        .collect();
    let cases = caps
        .iter()
        .zip(ur5.map(|(l, m)| (l.to_owned(), m.to_owned())))
        .chain(panda_caps.iter().zip(panda));
    for (c, (link, mesh)) in cases {
        assert_eq!(c.link, link);
        let v = stl_vertices(std::path::Path::new(&format!(
            "{ROOT}/config/robots/{mesh}.stl"
        )))
        .unwrap();
        let shape = parry3d_f64::shape::Capsule::new(
            Vector::new(c.a[0], c.a[1], c.a[2]),
            Vector::new(c.b[0], c.b[1], c.b[2]),
            c.radius,
        );
        let worst = v
            .iter()
            .map(|p| shape.distance_to_local_point(Vector::new(p[0], p[1], p[2]), true))
            .fold(0.0f64, f64::max);
        assert!(worst == 0.0, "{link}: a vertex {worst} m outside");
        // Not a gross over-fit: the radius is within 2 cm of the largest
        // distance of a vertex from the capsule's axis segment.
        let seg = parry3d_f64::shape::Segment::new(shape.segment.a, shape.segment.b);
        let reach = v
            .iter()
            .map(|p| seg.distance_to_local_point(Vector::new(p[0], p[1], p[2]), true))
            .fold(0.0f64, f64::max);
        assert!(
            c.radius - reach < 0.02,
            "{link}: radius {} for reach {reach}",
            c.radius
        );
    }
    // The printed section is a robot file's: it loads, with six capsules.
    let (mut file, urdf) = ur5_file();
    let section: toml::Table = toml::from_str(&to_toml(&caps)).unwrap();
    file.ssl = section["ssl"].clone().try_into().unwrap();
    let model = build(&file, &urdf, "ur5.urdf").unwrap();
    assert_eq!(model.ssl.len(), 6);
    // Random balls: always covered.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    use rand::RngExt;
    for _ in 0..200 {
        let n = rng.random_range(1..40);
        let balls: Vec<([f64; 3], f64)> = (0..n)
            .map(|_| {
                (
                    [
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-0.2..0.2),
                        rng.random_range(-0.1..0.1),
                    ],
                    rng.random_range(0.0..0.05),
                )
            })
            .collect();
        let (a, b, r) = fit_capsule(&balls).unwrap();
        let seg = parry3d_f64::shape::Segment::new(
            Vector::new(a[0], a[1], a[2]),
            Vector::new(b[0], b[1], b[2]),
        );
        for (p, rp) in &balls {
            let d = seg.distance_to_local_point(Vector::new(p[0], p[1], p[2]), true);
            assert!(
                d + rp <= r + 1e-12,
                "ball {p:?} {rp} outside ({d} + {rp} > {r})"
            );
        }
    }
    // The Kinova's meshes are COLLADA: the error names the link.
    let e = fit_robot_file(format!("{ROOT}/config/robots/kinova.toml")).unwrap_err();
    assert!(
        e.to_string().contains("link \"") && e.to_string().contains("only STL"),
        "{e}"
    );
}

/// Hostile edits of the UR5's URDF and robot file never panic the loader:
/// each is loaded or refused with a message, and a refused URDF value is
/// reported with an element and a line of the URDF (or a field).
#[test]
fn hostile_edits_of_a_urdf_and_a_robot_file_never_panic() {
    use proptest::prelude::*;
    let (file, urdf) = ur5_file();
    let robot_text = std::fs::read_to_string(format!("{ROOT}/config/robots/ur5.toml")).unwrap();
    // Every number in an attribute of the URDF: its byte range.
    let mut numbers = Vec::new();
    let bytes = urdf.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if (c == b'-' || c.is_ascii_digit())
            && i > 0
            && (bytes[i - 1] == b'"' || bytes[i - 1] == b' ')
        {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_digit() || b".-eE+".contains(&bytes[i])) {
                i += 1;
            }
            numbers.push((start, i));
        } else {
            i += 1;
        }
    }
    assert!(numbers.len() > 100);
    let values = [
        "nan", "inf", "-1", "0", "1e300", "-1e-300", "", "x", "3.0 4.0",
    ];
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config {
        cases: 400,
        failure_persistence: None,
        ..Default::default()
    });
    let (loaded, refused) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(
            &(
                0..numbers.len(),
                0..values.len(),
                0..robot_text.lines().count(),
            ),
            |(n, v, line)| {
                let (a, b) = numbers[n];
                let edited = format!("{}{}{}", &urdf[..a], values[v], &urdf[b..]);
                match build(&file, &edited, "ur5.urdf") {
                    Ok(m) => {
                        prop_assert!(m.dof == 6);
                        loaded.set(loaded.get() + 1);
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        prop_assert!(!msg.is_empty());
                        if let RobotFileError::Element { line, .. } = &e {
                            prop_assert!(*line > 0, "no line in: {}", msg);
                        }
                        refused.set(refused.get() + 1);
                    }
                }
                // A robot file with one line removed: parsed or refused.
                let cut: String = robot_text
                    .lines()
                    .enumerate()
                    .filter(|(k, _)| *k != line)
                    .map(|(_, l)| format!("{l}\n"))
                    .collect();
                if let Ok(f) = toml::from_str::<RobotFile>(&cut) {
                    let _ = build(&f, &urdf, "ur5.urdf");
                }
                Ok(())
            },
        )
        .unwrap();
    let (loaded, refused) = (loaded.get(), refused.get());
    eprintln!("hostile URDF edits: {loaded} loaded, {refused} refused");
    assert!(refused > 0 && loaded > 0);
}

/// Every shipped robot gets the reference task (the demo's and the
/// simulator's) from its home pose: waypoints within its limits, legs
/// within its speed limits; the slow Kinova by the reachable draw.
#[test]
fn every_shipped_robot_gets_a_reference_task() {
    use ssm_testkit::scenario::{joint_range_acceptance, kinematic_limits, reference_task};
    for (name, dof) in ROBOTS {
        let model = robot(name);
        let lim = kinematic_limits(&model);
        let acceptance = joint_range_acceptance(&lim, 0.05, 2.0);
        for seed in 1..=3 {
            let task = reference_task(&model, seed, 0.0).unwrap_or_else(|e| {
                panic!("{name} seed {seed}: {e:?} (acceptance {acceptance:e})")
            });
            assert_eq!(task.dof, dof);
            assert_eq!(task.path.dof as usize, dof);
            assert_eq!(task.waypoints[0], model.home, "{name}: starts at home");
            for w in task.waypoints.windows(2) {
                for i in 0..dof {
                    assert!(w[1][i] >= lim.q_min[i] && w[1][i] <= lim.q_max[i]);
                    assert!(1.875 * (w[1][i] - w[0][i]).abs() / 2.0 <= lim.qd_max[i] + 1e-12);
                }
            }
        }
        eprintln!("{name}: joint-range acceptance {acceptance:.2e}");
    }
}
