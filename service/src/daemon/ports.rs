//! The four publish–subscribe services of the safety service, opened with
//! the client's "newest sample only" settings ([`ssm_client::ports`]), so
//! that service and peers can never disagree on them.

use super::{DaemonError, ServeOptions};
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::prelude::*;
pub use ssm_client::ports::{Channel, Input, Output, PortError, open_latest};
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

/// Turn "the command service has its one publisher already" into
/// [`DaemonError::AlreadyRunning`], naming the live process(es) of the
/// same node name; any other error is passed on.
pub(super) fn explain(
    node: &Node<ipc::Service>,
    opts: &ServeOptions,
    e: DaemonError,
) -> DaemonError {
    let DaemonError::Port(PortError::Publisher {
        name,
        source: PublisherCreateError::ExceedsMaxSupportedPublishers,
    }) = &e
    else {
        return e;
    };
    let mut pids = Vec::new();
    let me = std::process::id();
    let _ = Node::<ipc::Service>::list(node.config(), |state| {
        if let NodeState::Alive(view) = &state
            && let Some(d) = view.details()
            && d.name().as_str() == opts.node_name
        {
            let pid = d.process_id().value();
            if u32::try_from(pid).ok() != Some(me) {
                pids.push(pid);
            }
        }
        CallbackProgression::Continue
    });
    DaemonError::AlreadyRunning {
        service: name.clone(),
        pids: if pids.is_empty() {
            "unknown pid".to_owned()
        } else {
            format!(
                "pid {}",
                pids.iter()
                    .map(|p| p.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        },
    }
}
