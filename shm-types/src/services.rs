//! The channels: iceoryx2 service names, payload type names and the
//! channel settings every peer must agree on (`docs/contract.md`,
//! "Channels", is this module as a document).
//!
//! Every channel is an iceoryx2 publish–subscribe service keyed by its
//! name and its payload type (type name, size and alignment are checked
//! when a port opens it: a peer built against another layout gets
//! `IncompatibleTypes` instead of garbage). The service subscribes to
//! [`ROBOT_STATE`], [`PATH`] and [`HUMAN`] and publishes [`COMMAND`]; a
//! reader only ever uses the newest sample ([`HISTORY_SIZE`],
//! [`SUBSCRIBER_MAX_BUFFER_SIZE`], [`ENABLE_SAFE_OVERFLOW`]) and every
//! channel has exactly one publisher ([`MAX_PUBLISHERS`]).
//!
//! There are no event services: the safety service polls its inputs at
//! its own check rate, and peers poll the commands.
//!
//! A deployment (or a test) may put every name under a common prefix, so
//! that several instances share one machine without meeting:
//!
//! ```
//! use ssm_shm_types::services::{ROBOT_STATE, service_name};
//! assert_eq!(service_name("", ROBOT_STATE), "ssm/robot_state");
//! assert_eq!(service_name("test42", ROBOT_STATE), "test42/ssm/robot_state");
//! ```
//!
//! # Who creates a channel
//!
//! Whoever opens it first creates it, with the settings below (the Rust
//! ports do: `ssm_client::ports::open_latest`). A peer that creates a
//! channel itself must create it with these settings too; a channel
//! found with other settings is used if it meets [`required`] and
//! refused otherwise (see [`Requirement`]).

use alloc::format;
use alloc::string::String;

/// [`RobotState`](crate::RobotState): controller → service, at every
/// controller tick (1 kHz).
pub const ROBOT_STATE: &str = "ssm/robot_state";
/// [`PathMessage`](crate::PathMessage): controller → service, on every
/// change and again periodically (a service that starts later has no
/// other way to get it; the mock controller repeats it every 100 ms).
pub const PATH: &str = "ssm/path";
/// [`HumanState`](crate::HumanState): human tracker → service, at the
/// tracker's rate.
pub const HUMAN: &str = "ssm/human";
/// [`SafetyCommand`](crate::SafetyCommand): service → controller, one per
/// safety check.
pub const COMMAND: &str = "ssm/command";

/// All service names, in the order above.
pub const ALL: [&str; 4] = [ROBOT_STATE, PATH, HUMAN, COMMAND];

/// iceoryx2 payload type name of [`RobotState`](crate::RobotState)
/// (its `#[type_name]`; a unit test keeps them equal).
pub const ROBOT_STATE_TYPE: &str = "ssm::RobotState::v3";
/// iceoryx2 payload type name of [`PathMessage`](crate::PathMessage).
pub const PATH_TYPE: &str = "ssm::PathMessage::v3";
/// iceoryx2 payload type name of [`HumanState`](crate::HumanState).
pub const HUMAN_TYPE: &str = "ssm::HumanState::v3";
/// iceoryx2 payload type name of [`SafetyCommand`](crate::SafetyCommand).
pub const COMMAND_TYPE: &str = "ssm::SafetyCommand::v3";

/// Publishers per service, exactly: one controller publishes robot
/// states and paths, one tracker human samples, one safety service the
/// commands. iceoryx2 refuses a second publisher
/// (`ExceedsMaxSupportedPublishers`), which is what makes a second
/// controller, tracker or safety service impossible. Safety-relevant: a
/// channel found with more is refused.
pub const MAX_PUBLISHERS: usize = 1;

/// Publishers of an input service (= [`MAX_PUBLISHERS`]; kept for callers
/// of the earlier name).
pub const MAX_INPUT_PUBLISHERS: usize = MAX_PUBLISHERS;

/// Largest number of subscribers a created service admits (the service,
/// the controller, and tools watching). Not required of a channel found
/// (a subscriber that finds no room fails on its own, with
/// `ExceedsMaxSupportedSubscribers`).
pub const MAX_SUBSCRIBERS: usize = 8;

/// Samples a created service keeps for a subscriber that connects late
/// (iceoryx2 delivers them when the publisher next sends or calls
/// `update_connections`). Not required of a channel found: every reader
/// takes the newest sample of each live send, and the path is repeated
/// periodically ([`PATH`]).
pub const HISTORY_SIZE: usize = 1;

/// Largest subscriber buffer a created service admits, in samples (and
/// at most [`MAX_BUFFER_BYTES`] a subscriber: see
/// [`subscriber_max_buffer_size`]). The service and the peers ask for a
/// buffer of [`SUBSCRIBER_BUFFER_SIZE`] (1) and drain it to the newest
/// sample at every read; the flight recorder (`ssm record`) asks for the
/// channel's maximum, so that it loses no sample while its thread is
/// descheduled (256 robot states: 256 ms at 1 kHz). Not required of a
/// channel found (a channel created with 1 is used as it is; a recorder on
/// it may lose samples and says so).
pub const SUBSCRIBER_MAX_BUFFER_SIZE: usize = 256;

/// Most bytes of one subscriber's buffer on a created service. The
/// publisher's data segment holds `max_subscribers · (buffer + borrowed) +
/// history + loaned` samples, and the service maps (and, with
/// `lock_memory`, locks) the segments of the channels it reads: 256 path
/// messages of 7224 B would be 15 MB for the path alone.
pub const MAX_BUFFER_BYTES: usize = 256 * 1024;

/// The largest subscriber buffer a created service of a payload of
/// `payload_size` bytes admits: [`SUBSCRIBER_MAX_BUFFER_SIZE`] samples,
/// but no more than [`MAX_BUFFER_BYTES`]; at least 1. `RobotState`,
/// `HumanState` and `SafetyCommand`: 256; `PathMessage`: 36 (3.6 s of the
/// path re-published every 100 ms).
pub const fn subscriber_max_buffer_size(payload_size: usize) -> usize {
    let by_bytes = MAX_BUFFER_BYTES / if payload_size == 0 { 1 } else { payload_size };
    let n = if by_bytes < SUBSCRIBER_MAX_BUFFER_SIZE {
        by_bytes
    } else {
        SUBSCRIBER_MAX_BUFFER_SIZE
    };
    if n == 0 { 1 } else { n }
}

/// Buffer the flight recorder asks for on a channel of `RobotState`
/// (the 1 kHz one; on every channel it asks for
/// [`subscriber_max_buffer_size`] of the payload, at most what the
/// channel admits): every sample is kept until it reads it.
pub const RECORDER_BUFFER_SIZE: usize = SUBSCRIBER_MAX_BUFFER_SIZE;

/// Buffer each ssm subscriber asks for (`subscriber_builder().buffer_size`):
/// with [`ENABLE_SAFE_OVERFLOW`] the newest sample replaces the one not
/// yet read.
pub const SUBSCRIBER_BUFFER_SIZE: usize = 1;

/// Safe overflow: a full subscriber buffer drops its oldest sample for the
/// new one, and a publisher never blocks or loses its newest sample.
/// Safety-relevant: without it the 1 kHz controller would block on (or
/// its newest states be dropped for) a reader that reads at 200 Hz; a
/// channel found without it is refused.
pub const ENABLE_SAFE_OVERFLOW: bool = true;

/// Samples a subscriber may hold at once in a created service (iceoryx2's
/// default; the ssm ports copy a sample out and release it at once). Not
/// required of a channel found (at least 1 in any iceoryx2 service).
pub const SUBSCRIBER_MAX_BORROWED_SAMPLES: usize = 2;

/// Samples an ssm publisher loans at once (a port setting, not one of the
/// service).
pub const PUBLISHER_MAX_LOANED_SAMPLES: usize = 1;

/// Largest number of nodes a created service admits (iceoryx2's default,
/// stated so that a local iceoryx2 config cannot change it). Not required
/// of a channel found (a node that finds no room fails on its own,
/// `ExceedsMaxNumberOfNodes`).
pub const MAX_NODES: usize = 20;

/// iceoryx2 node name of the safety service (`ssm serve`). Node names
/// identify processes in `iox2 node list` and in the "already running"
/// error; they do not select services, and a peer may choose its own
/// (at most 128 characters), e.g. `ssm_controller` or `ssm_tracker`.
pub const SERVICE_NODE_NAME: &str = "ssm_service";

/// The settings of a publish–subscribe service that this contract fixes
/// (iceoryx2's `StaticConfig` of the service, as far as it matters here).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelSettings {
    /// Most publishers.
    pub max_publishers: usize,
    /// Most subscribers.
    pub max_subscribers: usize,
    /// History kept for late subscribers.
    pub history_size: usize,
    /// Largest subscriber buffer.
    pub subscriber_max_buffer_size: usize,
    /// Samples a subscriber may hold at once.
    pub subscriber_max_borrowed_samples: usize,
    /// Safe overflow.
    pub safe_overflow: bool,
    /// Most nodes.
    pub max_nodes: usize,
}

/// The settings every ssm channel is created with.
pub const CREATE: ChannelSettings = ChannelSettings {
    max_publishers: MAX_PUBLISHERS,
    max_subscribers: MAX_SUBSCRIBERS,
    history_size: HISTORY_SIZE,
    subscriber_max_buffer_size: SUBSCRIBER_MAX_BUFFER_SIZE,
    subscriber_max_borrowed_samples: SUBSCRIBER_MAX_BORROWED_SAMPLES,
    safe_overflow: ENABLE_SAFE_OVERFLOW,
    max_nodes: MAX_NODES,
};

/// The settings of a channel of a payload of `payload_size` bytes as the
/// ssm ports create it: [`CREATE`], with the subscriber buffer
/// [`subscriber_max_buffer_size`] of that payload.
pub const fn create_settings(payload_size: usize) -> ChannelSettings {
    ChannelSettings {
        subscriber_max_buffer_size: subscriber_max_buffer_size(payload_size),
        ..CREATE
    }
}

/// The value of a channel setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Value {
    /// A count.
    Count(usize),
    /// A switch.
    Flag(bool),
}

impl core::fmt::Display for Value {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Value::Count(n) => write!(f, "{n}"),
            Value::Flag(b) => write!(f, "{b}"),
        }
    }
}

/// A setting of a channel found that this contract cannot accept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Requirement {
    /// The iceoryx2 setting (its service-builder method).
    pub setting: &'static str,
    /// What the channel has.
    pub found: Value,
    /// What the contract requires.
    pub required: Value,
    /// Why it matters.
    pub why: &'static str,
}

/// Whether a channel found (created by a peer) can be used: `Ok`, or the
/// first setting that cannot be accepted. Only the safety-relevant
/// settings are required: [`MAX_PUBLISHERS`] exactly (iceoryx2 itself
/// would accept any service with at least as many) and
/// [`ENABLE_SAFE_OVERFLOW`]. The others only size a created service.
pub fn required(found: &ChannelSettings) -> Result<(), Requirement> {
    if found.max_publishers != MAX_PUBLISHERS {
        return Err(Requirement {
            setting: "max_publishers",
            found: Value::Count(found.max_publishers),
            required: Value::Count(MAX_PUBLISHERS),
            why: "exactly one controller, tracker or safety service may publish on an ssm channel",
        });
    }
    if found.safe_overflow != ENABLE_SAFE_OVERFLOW {
        return Err(Requirement {
            setting: "enable_safe_overflow",
            found: Value::Flag(found.safe_overflow),
            required: Value::Flag(ENABLE_SAFE_OVERFLOW),
            why: "a full buffer must drop its oldest sample, else a publisher blocks or loses its newest one",
        });
    }
    Ok(())
}

/// `base` under `prefix` (`"{prefix}/{base}"`); `base` itself when the
/// prefix is empty. Slashes at the ends of the prefix are ignored.
pub fn service_name(prefix: &str, base: &str) -> String {
    let prefix = prefix.trim_matches('/');
    if prefix.is_empty() {
        String::from(base)
    } else {
        format!("{prefix}/{base}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{HumanState, PathMessage, RobotState, SafetyCommand};
    use iceoryx2::prelude::ZeroCopySend;

    #[test]
    fn subscriber_buffers_hold_256_samples_or_256_kib_whichever_is_less() {
        use core::mem::size_of;
        for n in [
            size_of::<RobotState>(),
            size_of::<HumanState>(),
            size_of::<SafetyCommand>(),
        ] {
            assert_eq!(
                subscriber_max_buffer_size(n),
                SUBSCRIBER_MAX_BUFFER_SIZE,
                "{n} B"
            );
        }
        let path = subscriber_max_buffer_size(size_of::<PathMessage>());
        assert_eq!(path, 36);
        assert!(path * size_of::<PathMessage>() <= MAX_BUFFER_BYTES);
        assert_eq!(subscriber_max_buffer_size(0), SUBSCRIBER_MAX_BUFFER_SIZE);
        assert_eq!(subscriber_max_buffer_size(usize::MAX), 1);
    }

    #[test]
    fn prefixes_are_joined_once() {
        assert_eq!(service_name("/p/", COMMAND), "p/ssm/command");
        assert_eq!(service_name("a/b", HUMAN), "a/b/ssm/human");
        assert_eq!(service_name("//", PATH), PATH);
        let names = ALL.map(|n| service_name("x", n));
        for (i, a) in names.iter().enumerate() {
            assert!(names[i + 1..].iter().all(|b| a != b));
        }
    }

    /// The documented type names are the ones iceoryx2 checks.
    #[test]
    #[allow(unsafe_code)]
    fn type_names_are_the_iceoryx2_type_names() {
        // SAFETY: `type_name` only returns a string; the layouts it vouches
        // for are asserted in lib.rs.
        let names = unsafe {
            [
                <RobotState as ZeroCopySend>::type_name(),
                <PathMessage as ZeroCopySend>::type_name(),
                <HumanState as ZeroCopySend>::type_name(),
                <SafetyCommand as ZeroCopySend>::type_name(),
            ]
        };
        assert_eq!(
            names,
            [ROBOT_STATE_TYPE, PATH_TYPE, HUMAN_TYPE, COMMAND_TYPE]
        );
    }

    #[test]
    fn a_channel_is_required_to_have_one_publisher_and_safe_overflow_only() {
        assert_eq!(required(&CREATE), Ok(()));
        // iceoryx2's defaults: 2 publishers, history 0, buffer 2.
        let defaults = ChannelSettings {
            max_publishers: 2,
            max_subscribers: 8,
            history_size: 0,
            subscriber_max_buffer_size: 2,
            subscriber_max_borrowed_samples: 2,
            safe_overflow: true,
            max_nodes: 20,
        };
        let e = required(&defaults).unwrap_err();
        assert_eq!(
            (e.setting, e.found, e.required),
            ("max_publishers", Value::Count(2), Value::Count(1))
        );
        let lenient = ChannelSettings {
            max_publishers: 1,
            ..defaults
        };
        assert_eq!(required(&lenient), Ok(()));
        let blocking = ChannelSettings {
            safe_overflow: false,
            ..lenient
        };
        assert_eq!(
            required(&blocking).unwrap_err().setting,
            "enable_safe_overflow"
        );
        assert_eq!(format!("{}", Value::Flag(false)), "false");
    }
}
