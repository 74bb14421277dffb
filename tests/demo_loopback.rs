//! End to end over real processes and real shared memory: the demo, a
//! killed service, a silent tracker. Functional timeouts only.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, Watch, read_json, scratch, shipped_config, unique_prefix};
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS};
use ssm_shm_types::{RobotMode, RobotState};
use std::time::Duration;

/// One scenario at a time: each runs three real-time processes, and the
/// CI machine has two cores.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A unique service-name prefix and a fresh folder for it.
fn unique(name: &str) -> (String, std::path::PathBuf) {
    let prefix = unique_prefix(name);
    let dir = scratch(&prefix);
    (prefix, dir)
}

#[test]
fn the_demo_stops_for_the_human_resumes_and_finishes_the_task() {
    let _one = serial();
    let (_, dir) = unique("demo");
    let d = dir.to_str().unwrap();
    let mut demo = Proc::start(
        &dir,
        "demo",
        &["demo", "--report", d, "--config", shipped_config()],
        &[],
    );
    let status = demo.wait_exit(Duration::from_secs(150)).expect("demo ends");
    assert!(status.success());
    let ctl = read_json(&dir.join("controller.json"));
    let svc = read_json(&dir.join("service.json"));
    assert_eq!(ctl["finished"], true, "{ctl}");
    // The walking human made the service command stops, the controller
    // executed them and resumed (it finished).
    assert!(svc["reasons"]["danger"].as_u64().unwrap() > 0, "{svc}");
    assert!(ctl["stops_executed"].as_u64().unwrap() > 0, "{ctl}");
    assert!(svc["checks"].as_u64().unwrap() > 1000);
    // Every state the controller sent, in every phase (following,
    // stopping, at rest, restarting), is what it claims.
    assert_eq!(svc["reasons"]["invalid_input"], 0, "{svc}");
    assert!(dir.join("service_latency.png").exists());
}

/// The same demo on an arm of another joint count, from its URDF (the
/// UR5 robot file): three processes over shared memory with 6-joint
/// messages; the human makes it stop and every state is accepted.
#[test]
fn the_demo_runs_on_a_urdf_arm_of_six_joints() {
    let _one = serial();
    let (_, dir) = unique("demo-ur5");
    let d = dir.to_str().unwrap();
    let ur5 = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robots/ur5.toml");
    let mut demo = Proc::start(
        &dir,
        "demo",
        &[
            "demo",
            "--report",
            d,
            "--config",
            shipped_config(),
            "--model",
            ur5,
            "--seconds",
            "8",
        ],
        &[],
    );
    let status = demo.wait_exit(Duration::from_secs(150)).expect("demo ends");
    assert!(status.success());
    let ctl = read_json(&dir.join("controller.json"));
    let svc = read_json(&dir.join("service.json"));
    assert!(svc["checks"].as_u64().unwrap() > 800, "{svc}");
    assert!(svc["reasons"]["danger"].as_u64().unwrap() > 0, "{svc}");
    assert!(ctl["stops_executed"].as_u64().unwrap() > 0, "{ctl}");
    assert_eq!(svc["reasons"]["invalid_input"], 0, "{svc}");
    assert_eq!(svc["reasons"]["unknown_path"], 0, "{svc}");
}

#[test]
fn s_13_killed_service_controller_stops_on_its_own() {
    let _one = serial();
    let (prefix, dir) = unique("kill");
    let d = dir.to_str().unwrap();
    let config = shipped_config();
    let mut svc = Proc::start(
        &dir,
        "serve",
        &["serve", "--prefix", &prefix, "--config", config],
        &[],
    );
    let _trk = Proc::start(
        &dir,
        "tracker",
        // The human walks 3 m away: the robot moves when the service dies
        // (near, it may stand in a stop, and a robot at rest needs no
        // watchdog stop).
        &[
            "mock-tracker",
            "--prefix",
            &prefix,
            "--seconds",
            "20",
            "--distance",
            "3.0",
        ],
        &[],
    );
    let mut ctl = Proc::start(
        &dir,
        "controller",
        &[
            "mock-controller",
            "--prefix",
            &prefix,
            "--config",
            config,
            "--seconds",
            "6",
            "--report",
            d,
        ],
        &[],
    );
    // Kill the service once the robot follows its path (a robot at rest
    // needs no watchdog stop).
    let node = common::node("ssm_demo_loopback_watch");
    let mut robot: Watch<RobotState> =
        Watch::new(&node, &prefix, services::ROBOT_STATE, MAX_INPUT_PUBLISHERS);
    let moving = robot.until(Duration::from_secs(30), |r| {
        r.mode == RobotMode::Following as u32 && r.gamma_dot > 1e-3
    });
    assert!(moving.is_some(), "never moving:\n{}", ctl.log());
    svc.kill9();
    let status = ctl
        .wait_exit(Duration::from_secs(30))
        .expect("controller ends");
    assert!(status.success());
    let rep = read_json(&dir.join("controller.json"));
    assert!(rep["watchdog_stops"].as_u64().unwrap() >= 1, "{rep}");
    assert_eq!(rep["finished"], false);
}

#[test]
fn s_02_silent_tracker_means_stale_input_stops() {
    let _one = serial();
    let (prefix, dir) = unique("silent");
    let d = dir.to_str().unwrap();
    let config = shipped_config();
    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve", "--prefix", &prefix, "--config", config, "--report", d,
        ],
        &[],
    );
    let mut ctl = Proc::start(
        &dir,
        "controller",
        &[
            "mock-controller",
            "--prefix",
            &prefix,
            "--config",
            config,
            "--seconds",
            "2",
        ],
        &[],
    );
    let _ = ctl
        .wait_exit(Duration::from_secs(30))
        .expect("controller ends");
    serve.signal(libc::SIGTERM);
    let _ = serve
        .wait_exit(Duration::from_secs(10))
        .expect("service stops on SIGTERM");
    let svc = read_json(&dir.join("service.json"));
    assert!(
        svc["reasons"]["stale_input"].as_u64().unwrap() > 100,
        "{svc}"
    );
    assert_eq!(svc["reasons"]["clear"], 0);
    assert_eq!(svc["reasons"]["danger"], 0);
}
