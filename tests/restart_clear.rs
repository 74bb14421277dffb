//! Restart only into a clear zone, end to end (issue "The shortest stop the
//! robot can follow", item 6): `ssm serve` and `ssm mock-controller` over
//! real shared memory, the test process as the human tracker. A person
//! stands still at the arm from the start: the robot must not move (no
//! restart permit while the person stays: `danger_at_rest`, and 0 robot
//! states with `γ̇ > 0`). The person then walks out: the robot starts.
//! Timeouts are functional only (conditions within seconds).
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, Watch, channel, node, scratch, shipped_config, unique_prefix};
use ssm_runtime::monotonic_ns;
use ssm_shm_types::services::{self, service_name};
use ssm_shm_types::{
    CONTRACT_VERSION, Capsule, HumanState, Reason, RobotMode, RobotState, SafetyCommand,
};
use std::time::{Duration, Instant};

/// A person standing at `x` m in front of the robot (one capsule, head
/// to feet, 0.25 m wide).
fn person(x: f64, seq: u64) -> HumanState {
    let mut h = HumanState {
        version: CONTRACT_VERSION,
        count: 1,
        seq,
        stamp_ns: monotonic_ns().unwrap(),
        ..Default::default()
    };
    h.capsules[0] = Capsule {
        a: [x, 0.0, 0.0],
        b: [x, 0.0, 1.7],
        radius: 0.25,
    };
    h
}

#[test]
fn s_16_person_in_zone_no_restart_leaving_restarts() {
    let prefix = unique_prefix("ssmrestart");
    let dir = scratch(&prefix);
    let node = node("ssm_restart_test");
    let human_name = service_name(&prefix, services::HUMAN);
    let human_ch = channel::<HumanState>(&node, &human_name, 1, Duration::from_secs(5));
    let human_pub = human_ch.publisher_builder().create().unwrap();
    let mut seq = 0u64;
    let mut send = |x: f64| {
        seq += 1;
        human_pub.send_copy(person(x, seq)).unwrap();
    };
    send(0.35);
    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--config",
            shipped_config(),
            "--prefix",
            &prefix,
            "--log-every",
            "1",
        ],
        &[],
    );
    let mut controller = Proc::start(
        &dir,
        "controller",
        &[
            "mock-controller",
            "--config",
            shipped_config(),
            "--prefix",
            &prefix,
            "--seconds",
            "40",
        ],
        &[],
    );
    let mut states = Watch::<RobotState>::new(&node, &prefix, services::ROBOT_STATE, 1);
    let mut commands = Watch::<SafetyCommand>::new(&node, &prefix, services::COMMAND, 1);

    // The person stays for 4 s: the robot never moves.
    let stay = Instant::now() + Duration::from_secs(4);
    let (mut seen, mut moving, mut at_rest_refusals, mut restart_permits) = (0u64, 0u64, 0, 0);
    let mut last_cmd = 0u64;
    while Instant::now() < stay {
        send(0.35);
        if states.poll()
            && let Some(s) = states.latest
        {
            seen += 1;
            if s.gamma_dot > 1e-9 {
                moving += 1;
            }
        }
        if commands.poll()
            && let Some(c) = commands.latest
            && c.seq != last_cmd
        {
            last_cmd = c.seq;
            if c.reason == Reason::DangerAtRest as u32 {
                at_rest_refusals += 1;
            }
            if c.reason == Reason::Clear as u32 {
                restart_permits += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(
        seen > 100,
        "no robot states:\n{}\n{}",
        serve.log(),
        controller.log()
    );
    assert_eq!(
        moving,
        0,
        "the robot moved while the person stood in its zone:\n{}",
        controller.log()
    );
    assert_eq!(restart_permits, 0);
    assert!(
        at_rest_refusals > 0,
        "no danger_at_rest while the person stood at the arm:\n{}",
        serve.log()
    );
    let s = states.latest.unwrap();
    assert!(
        s.mode != RobotMode::Following as u32 || s.gamma_dot == 0.0,
        "{s:?}"
    );

    // The person walks out: the robot starts within seconds.
    let started = Instant::now() + Duration::from_secs(8);
    let mut restarted = false;
    while Instant::now() < started {
        send(6.0);
        if states.poll()
            && let Some(s) = states.latest
            && s.gamma_dot > 1e-6
        {
            restarted = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(
        restarted,
        "the robot did not start after the person left:\n{}\n{}",
        serve.log(),
        controller.log()
    );
    controller.terminate();
    serve.terminate();
}
