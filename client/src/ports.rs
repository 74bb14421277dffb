//! The shared-memory side of the contract for a controller integrator:
//! open the channels with the settings every peer must use, publish the
//! robot state and path, read the newest command, and measure the round
//! trip state published → command answering it received.
//!
//! Every channel is iceoryx2 publish–subscribe with history 1, subscriber
//! buffer 1 and safe overflow: a reader only ever sees the newest sample
//! and never blocks its writer.

use hdrhistogram::Histogram;
use iceoryx2::port::ReceiveError;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::service_name::ServiceNameError;
use ssm_shm_types::services::{self, MAX_INPUT_PUBLISHERS, MAX_SUBSCRIBERS, service_name};
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::fmt::Debug;

/// A publish–subscribe service of `T` on the inter-process transport.
pub type Channel<T> = PortFactory<ipc::Service, T, ()>;

/// Why a port could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// A service name (prefix + base) is not a valid iceoryx2 service name.
    #[error("service name `{name}`: {source}")]
    ServiceName {
        /// The name.
        name: String,
        /// Why.
        source: ServiceNameError,
    },
    /// The service could not be opened or created (e.g. a peer built with
    /// another message layout: `IncompatibleTypes`).
    #[error("service `{name}`: {source:?}")]
    Service {
        /// The name.
        name: String,
        /// Why.
        source: PublishSubscribeOpenOrCreateError,
    },
    /// A publisher could not be created (e.g. another one exists).
    #[error("publisher on `{name}`: {source}")]
    Publisher {
        /// The name.
        name: String,
        /// Why.
        source: PublisherCreateError,
    },
    /// A subscriber could not be created.
    #[error("subscriber on `{name}`: {source}")]
    Subscriber {
        /// The name.
        name: String,
        /// Why.
        source: SubscriberCreateError,
    },
    /// The round-trip histogram could not be built.
    #[error("histogram: {0}")]
    Histogram(String),
}

/// Open (or create) `name` with the settings of every ssm channel.
pub fn open_latest<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    name: &str,
    max_publishers: usize,
) -> Result<Channel<T>, PortError> {
    let sn = ServiceName::new(name).map_err(|source| PortError::ServiceName {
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
        .map_err(|source| PortError::Service {
            name: name.to_owned(),
            source,
        })
}

/// A subscriber that keeps only the newest sample.
pub struct Input<T: Debug + ZeroCopySend + 'static> {
    _channel: Channel<T>,
    sub: Subscriber<ipc::Service, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Input<T> {
    /// Subscribe to `name`.
    pub fn open(
        node: &Node<ipc::Service>,
        name: &str,
        max_publishers: usize,
    ) -> Result<Self, PortError> {
        let channel = open_latest::<T>(node, name, max_publishers)?;
        let sub =
            channel
                .subscriber_builder()
                .create()
                .map_err(|source| PortError::Subscriber {
                    name: name.to_owned(),
                    source,
                })?;
        Ok(Self {
            _channel: channel,
            sub,
        })
    }

    /// Drain into `latest` (the newest wins); whether a new sample came.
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

/// A publisher (copying send).
pub struct Output<T: Debug + ZeroCopySend + 'static> {
    _channel: Channel<T>,
    publisher: Publisher<ipc::Service, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Output<T> {
    /// Publish on `name`.
    pub fn open(
        node: &Node<ipc::Service>,
        name: &str,
        max_publishers: usize,
    ) -> Result<Self, PortError> {
        let channel = open_latest::<T>(node, name, max_publishers)?;
        let publisher = channel
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(|source| PortError::Publisher {
                name: name.to_owned(),
                source,
            })?;
        Ok(Self {
            _channel: channel,
            publisher,
        })
    }

    /// Send a copy of `v`; whether it was sent.
    pub fn send(&self, v: T) -> bool {
        self.publisher.send_copy(v).is_ok()
    }
}

/// Round trip: state published → command answering that state received.
pub struct RoundTrip {
    sent: Vec<(u64, u64)>,
    hist: Histogram<u64>,
}

impl RoundTrip {
    /// Remembers the send times of the last 4096 states.
    pub fn new() -> Result<Self, PortError> {
        let hist = Histogram::new_with_bounds(1, 60_000_000_000, 3)
            .map_err(|e| PortError::Histogram(e.to_string()))?;
        Ok(Self {
            sent: vec![(0, 0); 4096],
            hist,
        })
    }

    /// State `seq` was published at `ns`.
    pub fn sent(&mut self, seq: u64, ns: u64) {
        let n = self.sent.len() as u64;
        self.sent[(seq % n) as usize] = (seq, ns);
    }

    /// A command answering state `seq` was received at `ns`.
    pub fn answered(&mut self, seq: u64, ns: u64) {
        let n = self.sent.len() as u64;
        let (s, t) = self.sent[(seq % n) as usize];
        if s == seq && t > 0 && ns >= t {
            let _ = self.hist.record((ns - t).max(1));
        }
    }

    /// `(p50, p99, p99.9, max)` in µs (NaN when empty), and the count.
    pub fn summary_us(&self) -> ([f64; 4], u64) {
        if self.hist.is_empty() {
            return ([f64::NAN; 4], 0);
        }
        let us = |v: u64| v as f64 / 1000.0;
        let h = &self.hist;
        (
            [
                us(h.value_at_quantile(0.5)),
                us(h.value_at_quantile(0.99)),
                us(h.value_at_quantile(0.999)),
                us(h.max()),
            ],
            h.len(),
        )
    }
}

/// The controller's ports: state and path out, commands in.
pub struct ControllerPorts {
    /// Robot states to the service.
    pub state: Output<RobotState>,
    /// Path messages to the service.
    pub path: Output<PathMessage>,
    /// Commands from the service.
    pub command: Input<SafetyCommand>,
}

impl ControllerPorts {
    /// Open under `prefix` (see [`service_name`]).
    pub fn open(node: &Node<ipc::Service>, prefix: &str) -> Result<Self, PortError> {
        let name = |b| service_name(prefix, b);
        Ok(Self {
            state: Output::open(node, &name(services::ROBOT_STATE), MAX_INPUT_PUBLISHERS)?,
            path: Output::open(node, &name(services::PATH), MAX_INPUT_PUBLISHERS)?,
            command: Input::open(node, &name(services::COMMAND), 1)?,
        })
    }
}

/// The tracker's port.
pub struct TrackerPorts {
    /// Human samples to the service.
    pub human: Output<HumanState>,
}

impl TrackerPorts {
    /// Open under `prefix`.
    pub fn open(node: &Node<ipc::Service>, prefix: &str) -> Result<Self, PortError> {
        Ok(Self {
            human: Output::open(
                node,
                &service_name(prefix, services::HUMAN),
                MAX_INPUT_PUBLISHERS,
            )?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_pairs_answers_with_their_states_only() {
        let mut sut = RoundTrip::new().unwrap();
        sut.sent(10, 1_000_000);
        sut.sent(11, 2_000_000);
        sut.answered(10, 1_050_000); // 50 µs
        sut.answered(12, 3_000_000); // never sent: ignored
        sut.sent(10 + 4096, 9_000_000); // overwrites slot of 10
        sut.answered(10, 9_500_000); // stale seq: ignored
        let (p, n) = sut.summary_us();
        assert_eq!(n, 1);
        assert!((p[0] - 50.0).abs() < 0.1, "{p:?}");
    }
}
