//! One `t_wc` (issue "The shortest stop the robot can follow", item 7): a
//! controller takes the service's `t_wc` from its commands, or does not
//! start and says why. The test process plays the service on the command
//! channel (the driver's own ports, over real shared memory).
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use iceoryx2::prelude::*;
use ssm_client::controller::ControllerCore;
use ssm_client::driver::{Driver, DriverConfig, DriverError, Phase};
use ssm_client::ports::Output;
use ssm_shm_types::services::{self, service_name};
use ssm_shm_types::{Action, CONTRACT_VERSION, Reason, SafetyCommand, StopPlan, TimingLaw};
use std::sync::atomic::{AtomicU32, Ordering};

static N: AtomicU32 = AtomicU32::new(0);

fn prefix() -> String {
    format!(
        "ssm_twc_{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// A continue answering state `state_seq`, with the service's `t_wc`.
fn continue_cmd(seq: u64, state_seq: u64, t_wc: f64) -> SafetyCommand {
    SafetyCommand {
        version: CONTRACT_VERSION,
        action: Action::Continue as u32,
        reason: Reason::RobotAtRest as u32,
        plan_valid: 1,
        seq,
        stamp_ns: ssm_client::monotonic_ns(),
        state_seq,
        t_wc,
        ..Default::default()
    }
}

/// Run the driver until the service's first continue is handled: the
/// result of the tick that handles it.
fn first_answer(cfg: DriverConfig, service_t_wc: f64) -> Result<Phase, DriverError> {
    let prefix = prefix();
    let mut drv = Driver::open(&prefix, cfg).unwrap();
    drv.set_task(&[0.0, 0.0, 0.5, -0.5], 2, 1.0).unwrap();
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let out = Output::<SafetyCommand>::open(
        &node,
        &service_name(&prefix, services::COMMAND),
        services::MAX_PUBLISHERS,
    )
    .unwrap();
    // A state first (the answer must name one), then the answer.
    let sp = drv.tick(ssm_client::monotonic_ns(), None, None).unwrap();
    assert_eq!(sp.phase, Phase::Waiting);
    std::thread::sleep(std::time::Duration::from_millis(2));
    assert!(out.send(continue_cmd(1, 1, service_t_wc)));
    drv.tick(ssm_client::monotonic_ns(), None, None)
        .map(|sp| sp.phase)
}

#[test]
fn s_11_differing_t_wc_does_not_start_and_says_why() {
    let cfg = DriverConfig {
        t_wc: 0.3,
        ..DriverConfig::default()
    };
    let err = first_answer(cfg, 0.5).unwrap_err();
    assert_eq!(
        err,
        DriverError::WorstCase {
            ours: 0.3,
            service: 0.5
        }
    );
    let text = err.to_string();
    assert!(text.contains("0.3") && text.contains("0.5"), "{text}");
    assert!(text.contains("does not start"), "{text}");
}

#[test]
fn s_11_default_takes_services_t_wc_matching_starts() {
    // Default: 0, the service's.
    assert_eq!(DriverConfig::default().t_wc, 0.0);
    let phase = first_answer(DriverConfig::default(), 0.42).unwrap();
    assert_eq!(phase, Phase::Following);
    let same = DriverConfig {
        t_wc: 0.42,
        ..DriverConfig::default()
    };
    assert_eq!(first_answer(same, 0.42).unwrap(), Phase::Following);
}

/// The controller state machine's own stop uses the last command's `t_wc`
/// (the one the service recognises), not its constructor's.
#[test]
fn s_11_own_stop_is_the_last_commands_t_wc() {
    let law = TimingLaw::to_rest(0.0, 9.95, 10.05).unwrap();
    let mut core = ControllerCore::new(law, 1, 0.0, 0.5, 0.02);
    assert_eq!(core.t_wc(), 0.5);
    let mut cmd = continue_cmd(1, 1, 0.3);
    cmd.path_id = 1;
    cmd.plan = StopPlan::new(0.011, 0.001, 0.1, 0.0, 0.05);
    core.on_command(&cmd, 0.001);
    assert_eq!(core.t_wc(), 0.3);
    // Then a command without a plan (bad input): no verified plan covers
    // the robot, so when the watchdog fires (its timeout after that
    // command) the own stop is t_wc = 0.3 s long (far from the end of the
    // path, no reversal). (Silence right after the continue would engage
    // that continue's verified plan instead: controller.rs.)
    let mut no_plan = continue_cmd(2, 1, 0.3);
    no_plan.action = Action::Stop as u32;
    no_plan.plan_valid = 0;
    core.on_command(&no_plan, 0.002);
    let mut engaged = None;
    let mut t = 0.001;
    while engaged.is_none() && t < 1.0 {
        t += 0.001;
        engaged = core.tick(t).engaged;
    }
    let p = engaged.unwrap();
    assert_eq!(p.t_s, 0.3);
    // A NaN or non-positive t_wc in a command changes nothing.
    let mut core = ControllerCore::new(law, 1, 0.0, 0.5, 0.02);
    core.on_command(&continue_cmd(1, 1, f64::NAN), 0.001);
    core.on_command(&continue_cmd(2, 1, 0.0), 0.002);
    assert_eq!(core.t_wc(), 0.5);
}
