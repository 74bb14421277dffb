//! The four publish–subscribe services of the safety service, opened with
//! the "newest sample only" settings every peer must use.

use super::DaemonError;
use iceoryx2::port::ReceiveError;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS, MAX_SUBSCRIBERS, service_name};
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::fmt::Debug;

/// A publish–subscribe service of `T` on the inter-process transport.
pub type Channel<T> = PortFactory<ipc::Service, T, ()>;

/// Open (or create) `name` with the settings of every ssm channel: history
/// 1 (a late subscriber gets the newest sample), subscriber buffer 1 and
/// safe overflow (a slow reader sees only the newest sample, and never
/// blocks the writer), at most `max_publishers` publishers.
///
/// Peers (the controller library, the tests) open the channels with this
/// same function, so that their requirements match.
///
/// # Errors
///
/// [`DaemonError::ServiceName`] for an invalid name, [`DaemonError::Service`]
/// if the service exists with another payload layout or weaker settings.
pub fn open_latest<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    name: &str,
    max_publishers: usize,
) -> Result<Channel<T>, DaemonError> {
    let sn = ServiceName::new(name).map_err(|source| DaemonError::ServiceName {
        name: name.to_owned(),
        source,
    })?;
    node.service_builder(&sn)
        .publish_subscribe::<T>()
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .enable_safe_overflow(true)
        .max_publishers(max_publishers)
        .max_subscribers(MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(|source| DaemonError::Service {
            name: name.to_owned(),
            source,
        })
}

/// A subscriber of `T` on the channel `name` (see [`open_latest`]); the
/// channel's factory is kept alongside.
pub struct Input<T: Debug + ZeroCopySend + 'static> {
    _channel: Channel<T>,
    sub: Subscriber<ipc::Service, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Input<T> {
    /// Subscribe to `name`.
    ///
    /// # Errors
    ///
    /// As [`open_latest`], or [`DaemonError::Subscriber`].
    pub fn open(node: &Node<ipc::Service>, name: &str) -> Result<Self, DaemonError> {
        let channel = open_latest::<T>(node, name, MAX_INPUT_PUBLISHERS)?;
        let sub =
            channel
                .subscriber_builder()
                .create()
                .map_err(|source| DaemonError::Subscriber {
                    name: name.to_owned(),
                    source,
                })?;
        Ok(Self {
            _channel: channel,
            sub,
        })
    }

    /// Drain the subscriber into `latest` (the newest sample wins; with
    /// buffer 1 there is at most one). Returns whether a new sample came,
    ///
    /// # Errors
    ///
    /// The receive error (`latest` is kept).
    pub fn update(&self, latest: &mut Option<T>) -> Result<bool, ReceiveError> {
        let mut fresh = false;
        loop {
            match self.sub.receive() {
                Ok(Some(sample)) => {
                    *latest = Some(*sample);
                    fresh = true;
                }
                Ok(None) => return Ok(fresh),
                Err(e) => return Err(e),
            }
        }
    }
}

/// The safety service's ports: the three inputs and the command output.
pub struct Ports {
    /// Robot states from the controller.
    pub robot: Input<RobotState>,
    /// Path messages from the controller.
    pub path: Input<PathMessage>,
    /// Human samples from the tracker.
    pub human: Input<HumanState>,
    _command_channel: Channel<SafetyCommand>,
    /// Commands to the controller.
    pub command: Publisher<ipc::Service, SafetyCommand, ()>,
}

impl Ports {
    /// Open the four services under `prefix` (see
    /// [`ssm_shm_types::services::service_name`]).
    ///
    /// # Errors
    ///
    /// As [`open_latest`], [`DaemonError::Subscriber`] or
    /// [`DaemonError::Publisher`].
    pub fn open(node: &Node<ipc::Service>, prefix: &str) -> Result<Self, DaemonError> {
        let name = |base| service_name(prefix, base);
        let command_name = name(services::COMMAND);
        let command_channel = open_latest::<SafetyCommand>(node, &command_name, 1)?;
        let command = command_channel
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|source| DaemonError::Publisher {
                name: command_name,
                source,
            })?;
        Ok(Self {
            robot: Input::open(node, &name(services::ROBOT_STATE))?,
            path: Input::open(node, &name(services::PATH))?,
            human: Input::open(node, &name(services::HUMAN))?,
            _command_channel: command_channel,
            command,
        })
    }
}
