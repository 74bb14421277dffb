//! The four publish–subscribe services of the safety service, opened with
//! the client's "newest sample only" settings ([`ssm_client::ports`]), so
//! that service and peers can never disagree on them.

use super::DaemonError;
use iceoryx2::prelude::*;
pub use ssm_client::ports::{Channel, Input, Output, open_latest};
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS, service_name};
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};

/// The safety service's ports: the three inputs and the command output.
pub struct Ports {
    /// Robot states from the controller.
    pub robot: Input<RobotState>,
    /// Path messages from the controller.
    pub path: Input<PathMessage>,
    /// Human samples from the tracker.
    pub human: Input<HumanState>,
    /// Commands to the controller.
    pub command: Output<SafetyCommand>,
}

impl Ports {
    /// Open the four services under `prefix` (see
    /// [`ssm_shm_types::services::service_name`]).
    ///
    /// # Errors
    ///
    /// [`DaemonError::Port`] if a service cannot be opened with the
    /// required settings (e.g. another service instance already publishes
    /// the commands).
    pub fn open(node: &Node<ipc::Service>, prefix: &str) -> Result<Self, DaemonError> {
        let name = |base| service_name(prefix, base);
        Ok(Self {
            command: Output::open(node, &name(services::COMMAND), 1)?,
            robot: Input::open(node, &name(services::ROBOT_STATE), MAX_INPUT_PUBLISHERS)?,
            path: Input::open(node, &name(services::PATH), MAX_INPUT_PUBLISHERS)?,
            human: Input::open(node, &name(services::HUMAN), MAX_INPUT_PUBLISHERS)?,
        })
    }
}
