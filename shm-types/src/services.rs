//! Names of the iceoryx2 services that carry the messages.
//!
//! Every channel is a publish–subscribe service keyed by its name and its
//! payload type (type name, size and alignment are checked when a port
//! opens it: a peer built against another layout gets `IncompatibleTypes`
//! instead of garbage). The service subscribes to [`ROBOT_STATE`],
//! [`PATH`] and [`HUMAN`] and publishes [`COMMAND`]; all four keep only the
//! newest sample (history 1, subscriber buffer 1, safe overflow).
//!
//! A deployment (or a test) may put every name under a common prefix, so
//! that several instances share one machine without meeting:
//!
//! ```
//! use ssm_shm_types::services::{ROBOT_STATE, service_name};
//! assert_eq!(service_name("", ROBOT_STATE), "ssm/robot_state");
//! assert_eq!(service_name("test42", ROBOT_STATE), "test42/ssm/robot_state");
//! ```

use alloc::format;
use alloc::string::String;

/// [`RobotState`](crate::RobotState): controller → service, 1 kHz.
pub const ROBOT_STATE: &str = "ssm/robot_state";
/// [`PathMessage`](crate::PathMessage): controller → service, on change.
pub const PATH: &str = "ssm/path";
/// [`HumanState`](crate::HumanState): human tracker → service.
pub const HUMAN: &str = "ssm/human";
/// [`SafetyCommand`](crate::SafetyCommand): service → controller, one per check.
pub const COMMAND: &str = "ssm/command";

/// All service names, in the order above.
pub const ALL: [&str; 4] = [ROBOT_STATE, PATH, HUMAN, COMMAND];

/// Largest number of publishers of an input service (one controller, or
/// one tracker; a second one is refused).
pub const MAX_INPUT_PUBLISHERS: usize = 1;

/// Largest number of subscribers of any service (the service, the
/// controller, and tools watching).
pub const MAX_SUBSCRIBERS: usize = 8;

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
}
