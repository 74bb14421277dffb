//! The four publish–subscribe services of the safety service, opened with
//! the client's [`open_latest`] and the settings of
//! [`ssm_shm_types::services`], so that service and peers can never
//! disagree on them. The service creates a channel that does not exist
//! yet; it uses one a peer created if it meets the contract's
//! requirements (exactly one publisher, safe overflow) and refuses to
//! start otherwise, with one line naming the service, the setting found
//! and the one required.

use super::{DaemonError, ServeOptions};
use iceoryx2::node::{NodeState, NodeView};
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::prelude::*;
pub use ssm_client::ports::{Channel, Input, Output, PortError, open_latest};
use ssm_shm_types::services::{self, MAX_PUBLISHERS, service_name};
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
    /// [`DaemonError::Port`] if a service cannot be opened or created, or
    /// a peer created it with settings the contract refuses
    /// ([`ssm_client::ports::PortError::Settings`]), or another service
    /// instance already publishes the commands.
    pub fn open(node: &Node<ipc::Service>, prefix: &str) -> Result<Self, DaemonError> {
        let name = |base| service_name(prefix, base);
        Ok(Self {
            command: Output::open(node, &name(services::COMMAND), MAX_PUBLISHERS)?,
            robot: Input::open(node, &name(services::ROBOT_STATE), MAX_PUBLISHERS)?,
            path: Input::open(node, &name(services::PATH), MAX_PUBLISHERS)?,
            human: Input::open(node, &name(services::HUMAN), MAX_PUBLISHERS)?,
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
        error: PublisherCreateError::ExceedsMaxSupportedPublishers,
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
