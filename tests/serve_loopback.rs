//! `ssm serve` end to end over real shared memory: the test process plays
//! controller and human tracker (publishing robot state, path and human
//! samples of the reference scenario, stamped on `CLOCK_MONOTONIC` now)
//! and reads the service's commands.
//!
//! Checked: without inputs the service still publishes, stops with
//! `stale_input`; with valid inputs each command answers a published
//! robot state with a verified plan; a NaN in the state gives
//! `invalid_input`; SIGTERM ends it cleanly with a parseable report.
//! Timeouts are functional only (conditions within seconds), no latency.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, channel, node, read_json, scratch, shipped_config, unique_prefix};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use ssm_core::RobotModel;
use ssm_runtime::monotonic_ns;
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS, service_name};
use ssm_shm_types::{Action, HumanState, PathMessage, Reason, RobotState, SafetyCommand};
use ssm_testkit::scenario::HumanModel;
use ssm_testkit::scenario::{reference_task, scenario_inputs};
use std::fmt::Debug;
use std::time::{Duration, Instant};

/// How long to retry opening a channel the daemon is creating.
const SETUP: Duration = Duration::from_secs(5);

fn publisher<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    prefix: &str,
    base: &str,
) -> (
    ssm_runtime::ports::Channel<T>,
    Publisher<ipc::Service, T, ()>,
) {
    let name = service_name(prefix, base);
    let c = channel::<T>(node, &name, MAX_INPUT_PUBLISHERS, SETUP);
    let p = c.publisher_builder().create().unwrap();
    (c, p)
}

/// Receive commands until `ok` holds for one (Some(it)), or 5 s pass.
fn wait_for(
    sub: &Subscriber<ipc::Service, SafetyCommand, ()>,
    mut between: impl FnMut(),
    mut ok: impl FnMut(&SafetyCommand) -> bool,
) -> Option<SafetyCommand> {
    let until = Instant::now() + Duration::from_secs(5);
    while Instant::now() < until {
        between();
        while let Some(s) = sub.receive().unwrap() {
            if ok(&s) {
                return Some(*s);
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

#[test]
fn serve_answers_over_shared_memory() {
    let prefix = unique_prefix("ssmtest");
    let dir = scratch(&prefix);
    let report = dir.join("report");
    let mut daemon = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--config",
            shipped_config(),
            "--prefix",
            &prefix,
            "--checks",
            "6000",
            "--log-every",
            "1",
            "--report",
            report.to_str().unwrap(),
        ],
        &[],
    );
    let node = node("ssm_serve_loopback");
    let name = service_name(&prefix, services::COMMAND);
    let cmd_channel = channel::<SafetyCommand>(&node, &name, 1, SETUP);
    let commands = cmd_channel.subscriber_builder().create().unwrap();

    // (a) No input: a stop for stale input at every check, never silence.
    let mut seqs = Vec::new();
    let got = wait_for(
        &commands,
        || {},
        |c| {
            assert_eq!(c.action, Action::Stop as u32, "{c:?}");
            assert_eq!(c.reason, Reason::StaleInput as u32, "{c:?}");
            assert_eq!(c.plan_valid, 0, "{c:?}");
            seqs.push(c.seq);
            seqs.len() >= 20
        },
    );
    assert!(
        got.is_some(),
        "no commands without input:\n{}",
        daemon.log()
    );
    assert!(seqs.windows(2).all(|w| w[0] < w[1]), "{seqs:?}");

    // (b) Valid inputs, the scenario shifted to now: answered with a plan.
    let model = RobotModel::panda().unwrap();
    let human = HumanModel::default();
    let now_s = || monotonic_ns().unwrap() as f64 * 1e-9;
    let task = reference_task(&model, 3, now_s() - 0.5).unwrap();
    let (_rc, robot_pub) = publisher::<RobotState>(&node, &prefix, services::ROBOT_STATE);
    let (_pc, path_pub) = publisher::<PathMessage>(&node, &prefix, services::PATH);
    let (_hc, human_pub) = publisher::<HumanState>(&node, &prefix, services::HUMAN);
    let mut seq = 0u64;
    let mut nan = false;
    let mut publish = |nan: bool| {
        seq += 1;
        let mut s = scenario_inputs(&task, &human, now_s(), seq, 1);
        if nan {
            s.robot.q[3] = f64::NAN;
        }
        if seq % 50 == 1 {
            path_pub.send_copy(s.path).unwrap();
        }
        human_pub.send_copy(s.human).unwrap();
        robot_pub.send_copy(s.robot).unwrap();
        seq
    };
    let last_sent = std::cell::Cell::new(0);
    let mut answered = 0;
    let tenth = wait_for(
        &commands,
        || last_sent.set(publish(nan)),
        |c| {
            let valid = c.state_seq >= 1
                && c.plan_valid == 1
                && c.reason != Reason::StaleInput as u32
                && c.reason != Reason::InvalidInput as u32;
            if valid {
                // It answers a state this process has published.
                assert!(c.state_seq <= last_sent.get(), "{c:?}");
                assert!(c.plan.t_s > 0.0 && c.plan.t_s <= 0.5, "{c:?}");
                assert_eq!(c.path_id, 1, "{c:?}");
                let reason = Reason::from_u32(c.reason).unwrap();
                assert!(
                    matches!(
                        reason,
                        Reason::Clear
                            | Reason::Danger
                            | Reason::RobotAtRest
                            | Reason::NoVerifiedStop
                            | Reason::RobotStopping
                            | Reason::DangerAtRest
                    ),
                    "{c:?}"
                );
                answered += 1;
            }
            answered >= 10
        },
    );
    assert!(tenth.is_some(), "{answered} valid plans:\n{}", daemon.log());

    // (c) A NaN in the state: invalid input, stop.
    nan = true;
    let bad = wait_for(
        &commands,
        || last_sent.set(publish(nan)),
        |c| c.reason == Reason::InvalidInput as u32,
    );
    let c = bad.unwrap_or_else(|| panic!("NaN not rejected:\n{}", daemon.log()));
    assert_eq!(c.action, Action::Stop as u32, "{c:?}");

    // SIGTERM: clean exit and a report.
    let status = daemon.terminate();
    assert!(status.success(), "{status:?}\n{}", daemon.log());
    let v = read_json(&report.join("service.json"));
    assert!(v["checks"].as_u64().unwrap() >= 20, "{v}");
    assert!(v["reasons"]["stale_input"].as_u64().unwrap() >= 20, "{v}");
    assert!(v["reasons"]["invalid_input"].as_u64().unwrap() >= 1, "{v}");
    for k in ["check_us", "input_age_us", "jitter_us"] {
        for p in ["p50", "p99", "p999", "max"] {
            assert!(v[k][p].is_number(), "{k}.{p}: {v}");
        }
    }
    // The daemon draws no picture: its histogram is in the JSON (counts
    // summing to the checks), and `ssm plot-latency` draws it offline.
    assert!(!report.join("service_latency.png").exists());
    let hist = v["check_us_histogram"].as_array().expect("a histogram");
    let counted: u64 = hist.iter().map(|b| b[1].as_u64().unwrap()).sum();
    assert_eq!(counted, v["checks"].as_u64().unwrap(), "{v}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("plot-latency")
        .arg(&report)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    assert!(report.join("service_latency.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
