//! Who creates the channels (docs/contract.md, "Channels"): whoever opens
//! a channel first creates it. A peer (say a Python controller on
//! iceoryx2's own bindings) may do so before `ssm serve` starts, with
//! settings of its own:
//!
//! 1. iceoryx2's defaults (two publishers, history 0, buffer 2): refused,
//!    one error line naming the service, the setting found and the one
//!    required, exit code 2, nothing left behind;
//! 2. one publisher and safe overflow but otherwise iceoryx2's defaults
//!    (history 0, buffer 2): used as they are; the service commands, its
//!    subscriber buffer is 1 and it answers the newest state;
//! 3. in process: safe overflow off, another payload type, and the
//!    settings of a channel the ports create.
//!
//! Timeouts are functional only.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, node, scratch, shipped_config, unique_prefix};
use iceoryx2::prelude::*;
use ssm_client::ports::{PortError, open_latest, settings_of};
use ssm_runtime::monotonic_ns;
use ssm_shm_types::services::{self, MAX_PUBLISHERS, service_name};
use ssm_shm_types::{CONTRACT_VERSION, RobotState, SafetyCommand};
use std::time::{Duration, Instant};

fn serve(dir: &std::path::Path, prefix: &str, cycles: &str) -> Proc {
    Proc::start(
        dir,
        "serve",
        &[
            "serve",
            "--config",
            shipped_config(),
            "--prefix",
            prefix,
            "--checks",
            cycles,
        ],
        &[],
    )
}

fn exists(name: &str) -> bool {
    ipc::Service::does_exist(
        &ServiceName::new(name).unwrap(),
        iceoryx2::config::Config::global_config(),
        MessagingPattern::PublishSubscribe,
    )
    .unwrap()
}

#[test]
fn s_20_channel_with_iceoryx2_defaults_is_refused() {
    let prefix = unique_prefix("chan_defaults");
    let dir = scratch(&prefix);
    let peer = node("ssm_channels_peer");
    let name = service_name(&prefix, services::ROBOT_STATE);
    // What a peer gets from `service_builder(name).publish_subscribe(T).create()`.
    let defaults = peer
        .service_builder(&ServiceName::new(&name).unwrap())
        .publish_subscribe::<RobotState>()
        .create()
        .unwrap();
    assert_eq!(defaults.static_config().max_publishers(), 2);

    let mut daemon = serve(&dir, &prefix, "200");
    let status = daemon.wait_exit(Duration::from_secs(20));
    let status = status.unwrap_or_else(|| panic!("serve runs on:\n{}", daemon.log()));
    let log = daemon.log();
    assert_eq!(status.code(), Some(2), "{log}");
    let errors: Vec<&str> = log
        .lines()
        .filter(|l| l.to_lowercase().contains("error"))
        .collect();
    assert_eq!(errors.len(), 1, "one error line:\n{log}");
    let line = errors[0];
    eprintln!("refused as it should be: {line}");
    for part in [
        format!("service `{name}`"),
        "max_publishers = 2".to_owned(),
        "requires max_publishers = 1".to_owned(),
        "docs/contract.md".to_owned(),
        "start `ssm serve` first".to_owned(),
    ] {
        assert!(line.contains(&part), "`{part}` missing: {line}");
    }
    // The service's own channels went with it; the peer's is untouched.
    for base in [services::COMMAND, services::PATH, services::HUMAN] {
        assert!(!exists(&service_name(&prefix, base)), "{base} left behind");
    }
    assert!(exists(&name));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_channel_a_peer_created_with_one_publisher_and_safe_overflow_is_used() {
    let prefix = unique_prefix("chan_peer");
    let dir = scratch(&prefix);
    let peer = node("ssm_channels_controller");
    // The controller creates its channels first: one publisher and safe
    // overflow as the contract requires, the rest iceoryx2's defaults
    // (history 0, subscriber buffer up to 2).
    let sn = |base: &str| ServiceName::new(&service_name(&prefix, base)).unwrap();
    let robot_sn = sn(services::ROBOT_STATE);
    let robot = peer
        .service_builder(&robot_sn)
        .publish_subscribe::<RobotState>()
        .max_publishers(1)
        .enable_safe_overflow(true)
        .create()
        .unwrap();
    let cmd_sn = sn(services::COMMAND);
    let command = peer
        .service_builder(&cmd_sn)
        .publish_subscribe::<SafetyCommand>()
        .max_publishers(1)
        .enable_safe_overflow(true)
        .create()
        .unwrap();
    assert_eq!(robot.static_config().history_size(), 0);
    assert_eq!(robot.static_config().subscriber_max_buffer_size(), 2);
    let states = robot.publisher_builder().create().unwrap();
    let commands = command.subscriber_builder().create().unwrap();

    let mut daemon = serve(&dir, &prefix, "100000");
    let next = |after_ns: u64| {
        let until = Instant::now() + Duration::from_secs(20);
        while Instant::now() < until {
            while let Some(c) = commands.receive().unwrap() {
                if c.stamp_ns > after_ns {
                    return Some(*c);
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        None
    };
    let first = next(0);
    assert!(first.is_some(), "no command:\n{}", daemon.log());

    // The service's subscriber asked for a buffer of one.
    let mut buffers = Vec::new();
    robot.dynamic_config().list_subscribers(|s| {
        buffers.push(s.buffer_size);
        CallbackProgression::Continue
    });
    assert_eq!(buffers, [1], "{}", daemon.log());

    // A burst of states between two checks: the next check answers the
    // newest one.
    for seq in 1..=5 {
        states
            .send_copy(RobotState {
                version: CONTRACT_VERSION,
                seq,
                stamp_ns: monotonic_ns().unwrap(),
                ..Default::default()
            })
            .unwrap();
    }
    let sent = monotonic_ns().unwrap();
    let answer = next(sent).unwrap_or_else(|| panic!("no command:\n{}", daemon.log()));
    assert_eq!(answer.state_seq, 5, "{answer:?}");
    assert!(daemon.alive(), "{}", daemon.log());
    assert!(daemon.terminate().success(), "{}", daemon.log());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn s_20_ports_create_contract_refuse_what_it_forbids() {
    let prefix = unique_prefix("chan_ports");
    let node = node("ssm_channels_ports");

    // Created by the ports: the contract's settings.
    let name = service_name(&prefix, services::PATH);
    let created = open_latest::<ssm_shm_types::PathMessage>(&node, &name, MAX_PUBLISHERS).unwrap();
    let path_size = core::mem::size_of::<ssm_shm_types::PathMessage>();
    assert_eq!(settings_of(&created), services::create_settings(path_size));
    assert_eq!(settings_of(&created).subscriber_max_buffer_size, 36);

    // Safe overflow off: refused, named.
    let name = service_name(&prefix, services::COMMAND);
    let _blocking = node
        .service_builder(&ServiceName::new(&name).unwrap())
        .publish_subscribe::<SafetyCommand>()
        .max_publishers(1)
        .enable_safe_overflow(false)
        .create()
        .unwrap();
    let e = open_latest::<SafetyCommand>(&node, &name, MAX_PUBLISHERS).unwrap_err();
    assert!(
        matches!(&e, PortError::Settings { requirement, .. }
            if requirement.setting == "enable_safe_overflow"),
        "{e}"
    );
    let text = e.to_string();
    assert!(
        text.contains(&name)
            && text.contains("enable_safe_overflow = false")
            && !text.contains('\n'),
        "{text}"
    );

    // Another payload type: refused, both types named.
    let name = service_name(&prefix, services::HUMAN);
    let _other = node
        .service_builder(&ServiceName::new(&name).unwrap())
        .publish_subscribe::<u64>()
        .max_publishers(1)
        .create()
        .unwrap();
    let e = open_latest::<ssm_shm_types::HumanState>(&node, &name, MAX_PUBLISHERS).unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, PortError::Payload { .. }), "{text}");
    assert!(
        text.contains("`u64` (8 B, alignment 8)")
            && text.contains(&format!("`{}` (920 B, alignment 8)", services::HUMAN_TYPE)),
        "{text}"
    );
}
