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

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use ssm_client::scenario::HumanModel;
use ssm_service::RobotModel;
use ssm_service::daemon::{monotonic_ns, open_latest};
use ssm_service::scenario::{reference_task, scenario_inputs};
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS, service_name};
use ssm_shm_types::{Action, HumanState, PathMessage, Reason, RobotState, SafetyCommand};
use std::fmt::Debug;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// The child process, terminated on drop (also when an assert fails).
struct Daemon {
    child: Child,
    report: PathBuf,
    log: PathBuf,
}

impl Daemon {
    fn start(prefix: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("ssm_serve_loopback_{prefix}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("serve.log");
        let report = dir.join("report");
        let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/service.toml");
        let child = Command::new(env!("CARGO_BIN_EXE_ssm"))
            .args(["serve", "--config", config, "--prefix", prefix])
            .args(["--cycles", "6000", "--log-every", "1", "--report"])
            .arg(&report)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap();
        Self { child, report, log }
    }

    /// SIGTERM, then wait (up to 10 s) for a clean exit.
    #[allow(unsafe_code)]
    fn terminate(&mut self) -> std::process::ExitStatus {
        let pid = libc::pid_t::try_from(self.child.id()).unwrap();
        // SAFETY: sending a signal to our own child process.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGTERM) }, 0);
        let until = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(Instant::now() < until, "ssm serve ignored SIGTERM");
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Open a channel, retrying while the daemon creates the same service.
fn channel<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    name: &str,
    max_publishers: usize,
) -> ssm_service::daemon::ports::Channel<T> {
    let until = Instant::now() + Duration::from_secs(5);
    loop {
        match open_latest::<T>(node, name, max_publishers) {
            Ok(c) => return c,
            Err(e) if Instant::now() < until => {
                eprintln!("retrying {name}: {e}");
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
}

fn publisher<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    prefix: &str,
    base: &str,
) -> (
    ssm_service::daemon::ports::Channel<T>,
    Publisher<ipc::Service, T, ()>,
) {
    let c = channel::<T>(node, &service_name(prefix, base), MAX_INPUT_PUBLISHERS);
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
    let prefix = format!(
        "ssmtest_{}_{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    );
    let mut daemon = Daemon::start(&prefix);
    let node = NodeBuilder::new()
        .name(&NodeName::new("ssm_serve_loopback").unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let cmd_channel = channel::<SafetyCommand>(&node, &service_name(&prefix, services::COMMAND), 1);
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
                let reason = Reason::ALL[c.reason as usize];
                assert!(
                    matches!(
                        reason,
                        Reason::Clear
                            | Reason::Danger
                            | Reason::RobotAtRest
                            | Reason::VerificationFallback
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
    let text = std::fs::read_to_string(daemon.report.join("service.json"))
        .unwrap_or_else(|e| panic!("no service.json ({e}):\n{}", daemon.log()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["cycles"].as_u64().unwrap() >= 20, "{v}");
    assert!(v["reasons"]["stale_input"].as_u64().unwrap() >= 20, "{v}");
    assert!(v["reasons"]["invalid_input"].as_u64().unwrap() >= 1, "{v}");
    for k in ["cycle_us", "input_age_us", "jitter_us"] {
        for p in ["p50", "p99", "p999", "max"] {
            assert!(v[k][p].is_number(), "{k}.{p}: {v}");
        }
    }
    assert!(daemon.report.join("service_latency.png").exists());
    if let Some(dir) = daemon.report.parent() {
        let _ = std::fs::remove_dir_all(dir);
    }
}
