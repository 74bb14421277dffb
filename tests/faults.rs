//! Faults with real processes over real shared memory: `ssm serve`,
//! `ssm mock-controller` and `ssm mock-tracker` as separate processes,
//! the test watching robot states and commands from its own node.
//!
//! 1. The service is SIGKILLed mid-motion: the controller stops by its own
//!    command watchdog (Stopping, then at rest). A new service cleans up
//!    the dead node, reopens the services, commands again, and the robot
//!    restarts.
//! 2. The controller is SIGKILLed: the service keeps running (stale-input
//!    stops); a new controller (sequence numbers from 1 again) is picked
//!    up and followed. The tracker is SIGKILLed: stop with `stale_input`;
//!    a new tracker lets the robot go on.
//! 3. A second service on the same services is refused with a clear
//!    error naming the running one; the first one is unaffected.
//! 4. A real-time setting the OS refuses (a CPU that is not there) is a
//!    warning naming the setting, and the service commands anyway.
//!
//! The tests run one after the other (a 2-core CI machine; each runs
//! three processes with 1 kHz loops). Timeouts are functional only.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, Watch, node, read_json, scratch, shipped_config, unique_prefix};
use ssm_runtime::monotonic_ns;
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS};
use ssm_shm_types::{Action, Reason, RobotMode, RobotState, SafetyCommand};
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

static SERIAL: Mutex<()> = Mutex::new(());

fn serve(dir: &Path, tag: &str, prefix: &str, report: Option<&Path>) -> Proc {
    let mut args = vec!["serve", "--config", shipped_config(), "--prefix", prefix];
    if let Some(r) = report {
        args.extend(["--report", r.to_str().unwrap()]);
    }
    Proc::start(dir, tag, &args, &[])
}

fn tracker(dir: &Path, tag: &str, prefix: &str) -> Proc {
    // 3 m from the base: never in the way, so the robot moves unless an
    // input is missing.
    Proc::start(
        dir,
        tag,
        &[
            "mock-tracker",
            "--prefix",
            prefix,
            "--rate-hz",
            "200",
            "--distance",
            "3.0",
        ],
        &[],
    )
}

fn controller(dir: &Path, tag: &str, prefix: &str) -> Proc {
    let report = dir.join(tag);
    Proc::start(
        dir,
        tag,
        &[
            "mock-controller",
            "--config",
            shipped_config(),
            "--prefix",
            prefix,
            "--seconds",
            "120",
            "--repeat",
            "--report",
            report.to_str().unwrap(),
        ],
        &[],
    )
}

struct Watches {
    robot: Watch<RobotState>,
    command: Watch<SafetyCommand>,
}

impl Watches {
    fn new(node: &iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>, prefix: &str) -> Self {
        Self {
            robot: Watch::new(node, prefix, services::ROBOT_STATE, MAX_INPUT_PUBLISHERS),
            command: Watch::new(node, prefix, services::COMMAND, 1),
        }
    }

    /// Wait until the robot follows its path with a positive rate and the
    /// service says continue (clear).
    fn moving(&mut self, limit: Duration, why: &str, logs: &[&Proc]) {
        let ok = self
            .robot
            .until(limit, |r| {
                r.mode == RobotMode::Following as u32 && r.gamma_dot > 1e-3
            })
            .is_some()
            && self
                .command
                .until(limit, |c| {
                    c.action == Action::Continue as u32 && c.reason == Reason::Clear as u32
                })
                .is_some();
        if !ok {
            let logs: Vec<String> = logs
                .iter()
                .map(|p| format!("--- {}\n{}", p.what, p.log()))
                .collect();
            panic!(
                "{why}: robot {:?}\ncommand {:?}\n{}",
                self.robot.latest,
                self.command.latest,
                logs.join("\n")
            );
        }
    }
}

#[test]
fn s_13_service_killed_mid_motion_controller_stops() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let prefix = unique_prefix("fault_svc");
    let dir = scratch(&prefix);
    let node = node("ssm_faults_svc");
    let mut svc = serve(&dir, "serve1", &prefix, None);
    let _trk = tracker(&dir, "tracker", &prefix);
    let mut ctl = controller(&dir, "controller", &prefix);
    let mut w = Watches::new(&node, &prefix);
    w.moving(Duration::from_secs(30), "never moving", &[&svc, &ctl]);

    // SIGKILL: no goodbye, no cleanup, no more commands.
    let killed_pid = svc.pid();
    // The stamp is taken before the kill: every state published after it
    // is stamped later (a state stamped earlier, e.g. a stop the service
    // commanded just before, counts as 0 below, never as an underflow).
    let killed = monotonic_ns().unwrap();
    svc.kill9();
    assert_eq!(
        common::dead_nodes_of(killed_pid),
        1,
        "the killed service's node should show as dead until cleaned up"
    );
    let stopping = w.robot.until(Duration::from_secs(2), |r| {
        r.mode != RobotMode::Following as u32
    });
    let stopping = stopping.unwrap_or_else(|| panic!("kept following:\n{}", ctl.log()));
    assert_eq!(stopping.mode, RobotMode::Stopping as u32);
    // Within its watchdog (4 check periods = 20 ms) plus scheduling slack.
    assert!(stopping.stamp_ns.saturating_sub(killed) < 500_000_000);
    // The own stop takes at most t_wc = 0.5 s; then at rest.
    let rest = w.robot.until(Duration::from_secs(3), |r| {
        r.mode == RobotMode::Stopped as u32
    });
    assert!(rest.is_some(), "not at rest:\n{}", ctl.log());
    assert!(
        w.command
            .until(Duration::from_millis(300), |_| true)
            .is_none(),
        "commands from a dead service?"
    );

    // A new service: cleans up the dead node's ports, reopens, commands.
    let report = dir.join("report2");
    let mut svc2 = serve(&dir, "serve2", &prefix, Some(&report));
    let first = w
        .command
        .until(Duration::from_secs(20), |c| c.stamp_ns > killed);
    let first =
        first.unwrap_or_else(|| panic!("no commands from the new service:\n{}", svc2.log()));
    assert!(first.seq < 1000, "a fresh service counts from 1: {first:?}");
    // The killed service's node is gone (cleaned up), not left as dead.
    let dead = common::dead_nodes_of(killed_pid);
    assert_eq!(dead, 0, "dead node of pid {killed_pid} left behind");
    // The robot restarts on continue.
    w.moving(Duration::from_secs(20), "no restart", &[&svc2, &ctl]);
    assert!(svc2.terminate().success(), "{}", svc2.log());
    let rep = read_json(&report.join("service.json"));
    assert!(rep["checks"].as_u64().unwrap() > 0);
    ctl.signal(libc::SIGTERM);
    assert!(ctl.wait_exit(Duration::from_secs(10)).is_some());
    let c = read_json(&dir.join("controller").join("controller.json"));
    assert!(c["watchdog_stops"].as_u64().unwrap() >= 1, "{c}");
}

#[test]
fn s_18_restarted_peers_are_new_sessions() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let prefix = unique_prefix("fault_peer");
    let dir = scratch(&prefix);
    let node = node("ssm_faults_peer");
    let report = dir.join("report");
    let mut svc = serve(&dir, "serve", &prefix, Some(&report));
    let mut trk = tracker(&dir, "tracker1", &prefix);
    let mut ctl = controller(&dir, "controller1", &prefix);
    let mut w = Watches::new(&node, &prefix);
    w.moving(Duration::from_secs(30), "never moving", &[&svc, &ctl]);

    // The controller dies: the service runs on, stopping for stale input.
    ctl.kill9();
    let stale = w.command.until(Duration::from_secs(2), |c| {
        c.action == Action::Stop as u32 && c.reason == Reason::StaleInput as u32
    });
    assert!(stale.is_some(), "{:?}\n{}", w.command.latest, svc.log());
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        svc.alive(),
        "the service died with its controller:\n{}",
        svc.log()
    );
    let before = w.command.latest.unwrap();
    assert!(
        w.command
            .until(Duration::from_secs(1), |c| c.seq > before.seq)
            .is_some()
    );

    // It comes back (sequence numbers from 1 again): picked up.
    let back = monotonic_ns().unwrap();
    let ctl2 = controller(&dir, "controller2", &prefix);
    // Judged on samples stamped after it came back: the subscribers may
    // still hold the killed controller's last (moving) states.
    let state = w.robot.until(Duration::from_secs(30), |r| {
        r.stamp_ns > back && r.mode == RobotMode::Following as u32 && r.gamma_dot > 1e-3
    });
    let state = state.unwrap_or_else(|| panic!("new controller not moving:\n{}", ctl2.log()));
    let answered = w.command.until(Duration::from_secs(30), |c| {
        c.stamp_ns > state.stamp_ns
            && c.action == Action::Continue as u32
            && c.reason == Reason::Clear as u32
    });
    assert!(
        answered.is_some(),
        "new controller not followed:\n{}",
        svc.log()
    );

    // The tracker dies: stop, with the reason (a robot already on a stop
    // is answered `robot_stopping` until the human sample is stale).
    trk.kill9();
    let stop = w.command.until(Duration::from_secs(2), |c| {
        c.action == Action::Stop as u32 && c.reason == Reason::StaleInput as u32
    });
    let stop =
        stop.unwrap_or_else(|| panic!("no stale_input stop without a tracker:\n{}", svc.log()));
    assert_eq!(stop.plan_valid, 0, "{stop:?}");
    assert!(
        w.robot
            .until(Duration::from_secs(3), |r| r.mode
                != RobotMode::Following as u32)
            .is_some()
    );
    // A new tracker (sequence numbers from 1 again): the robot goes on.
    let _trk2 = tracker(&dir, "tracker2", &prefix);
    w.moving(
        Duration::from_secs(30),
        "no restart with a new tracker",
        &[&svc, &ctl2],
    );

    assert!(svc.terminate().success(), "{}", svc.log());
    let rep = read_json(&report.join("service.json"));
    assert!(rep["sessions"].as_u64().unwrap() >= 2, "{rep}");
    assert!(rep["reasons"]["stale_input"].as_u64().unwrap() > 0, "{rep}");
}

#[test]
fn s_20_second_service_on_same_services_is_refused() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let prefix = unique_prefix("fault_twice");
    let dir = scratch(&prefix);
    let node = node("ssm_faults_twice");
    let mut first = serve(&dir, "serve1", &prefix, None);
    let mut w = Watch::<SafetyCommand>::new(&node, &prefix, services::COMMAND, 1);
    assert!(
        w.until(Duration::from_secs(20), |_| true).is_some(),
        "{}",
        first.log()
    );
    let mut second = serve(&dir, "serve2", &prefix, None);
    let status = second.wait_exit(Duration::from_secs(20));
    let status = status.unwrap_or_else(|| panic!("second instance runs:\n{}", second.log()));
    assert!(!status.success());
    let log = second.log();
    assert!(
        log.contains("another ssm service is already running")
            && log.contains(&first.pid().to_string())
            && log.contains(&format!("{prefix}/ssm/command")),
        "{log}"
    );
    // The first one is unaffected.
    assert!(first.alive());
    let seq = w.latest.unwrap().seq;
    assert!(w.until(Duration::from_secs(2), |c| c.seq > seq).is_some());
    assert!(first.terminate().success());
}

#[test]
fn s_29_refused_realtime_settings_warn_service_runs() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let prefix = unique_prefix("fault_rt");
    let dir = scratch(&prefix);
    // The shipped settings with a CPU that is not there (and the model by
    // absolute path, the copy lives elsewhere).
    let shipped = std::fs::read_to_string(shipped_config()).unwrap();
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/panda.toml");
    let text = shipped
        .replacen("model = \"panda.toml\"", &format!("model = \"{model}\""), 1)
        .replacen("cpu_affinity = []", "cpu_affinity = [1023]", 1)
        // Memory locking may be refused too on a machine without
        // privilege; only the affinity is under test here.
        .replacen("lock_memory = true", "lock_memory = false", 1);
    assert_ne!(text, shipped);
    let config = dir.join("service.toml");
    std::fs::write(&config, text).unwrap();
    let node = node("ssm_faults_rt");
    let report = dir.join("report");
    let mut svc = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--config",
            config.to_str().unwrap(),
            "--prefix",
            &prefix,
            "--report",
            report.to_str().unwrap(),
        ],
        &[],
    );
    let mut w = Watch::<SafetyCommand>::new(&node, &prefix, services::COMMAND, 1);
    assert!(
        w.until(Duration::from_secs(20), |_| true).is_some(),
        "{}",
        svc.log()
    );
    let log = svc.log();
    assert!(
        log.contains("realtime.cpu_affinity") && log.contains("the service runs on"),
        "{log}"
    );
    assert!(svc.terminate().success());
    let rep = read_json(&report.join("service.json"));
    let warnings = rep["realtime"]["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{rep}");
}
