//! The shared-memory side of the contract for a controller integrator:
//! open the channels with the settings every peer must use, publish the
//! robot state and path, read the newest command, and measure the round
//! trip state published → command answering it received.
//!
//! Every channel is iceoryx2 publish–subscribe with the settings of
//! [`ssm_shm_types::services`] (history 1, subscriber buffer 1, safe
//! overflow, one publisher): a reader only ever sees the newest sample
//! and never blocks its writer.
//!
//! Who creates a channel does not matter: [`open_latest`] opens it if it
//! exists, else creates it with the contract's settings
//! ([`services::create_settings`]). A channel a peer created with other
//! settings is used if it meets
//! [`services::required`] (exactly one publisher, safe overflow), and
//! refused with one line naming the service, the setting found and the
//! one required otherwise ([`PortError::Settings`]).

use hdrhistogram::Histogram;
use iceoryx2::port::ReceiveError;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError,
};
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::service_name::ServiceNameError;
use iceoryx2::service::static_config::message_type_details::{TypeDetail, TypeVariant};
use ssm_shm_types::services::{
    self, ChannelSettings, MAX_PUBLISHERS, PUBLISHER_MAX_LOANED_SAMPLES, Requirement,
    SUBSCRIBER_BUFFER_SIZE, service_name,
};
use ssm_shm_types::{HumanState, PathMessage, RobotState, SafetyCommand};
use std::fmt::Debug;
use std::time::{Duration, Instant};

/// A publish–subscribe service of `T` on the inter-process transport.
pub type Channel<T> = PortFactory<ipc::Service, T, ()>;

/// How long [`open_latest`] retries while another process creates or
/// removes the same service.
const IN_FLUX: Duration = Duration::from_secs(2);

/// Why a port could not be opened. Each message is one line naming the
/// service (the inner iceoryx2 error is part of the message, not a
/// separate source, so that `{:#}` prints it once).
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// A service name (prefix + base) is not a valid iceoryx2 service name.
    #[error("service name `{name}`: {error}")]
    ServiceName {
        /// The name.
        name: String,
        /// Why.
        error: ServiceNameError,
    },
    /// The service exists with a setting this contract cannot accept
    /// ([`services::required`]); typically a peer created it first with
    /// iceoryx2's defaults.
    #[error(
        "service `{name}` exists with {} = {} but the ssm contract requires {} = {} ({}): \
         a peer created it with other settings (iceoryx2's defaults?); make the peer create \
         it with the settings of docs/contract.md (\"Channels\"), or start `ssm serve` \
         first, which creates every channel, then restart the peer",
        requirement.setting, requirement.found, requirement.setting, requirement.required,
        requirement.why
    )]
    Settings {
        /// The name.
        name: String,
        /// The setting refused.
        requirement: Requirement,
    },
    /// The service exists with another payload type (type name, size or
    /// alignment): a peer built against another layout or contract
    /// version.
    #[error(
        "service `{name}` carries {found} but the ssm contract requires `{required}` \
         ({size} B, alignment {align}): rebuild the peer against docs/contract.md"
    )]
    Payload {
        /// The name.
        name: String,
        /// What the service carries (type name, size, alignment), if it
        /// could be read.
        found: String,
        /// The required iceoryx2 type name.
        required: String,
        /// Its size in bytes.
        size: usize,
        /// Its alignment in bytes.
        align: usize,
    },
    /// The service could not be opened.
    #[error("service `{name}`: cannot open it: {error}")]
    Open {
        /// The name.
        name: String,
        /// Why.
        error: PublishSubscribeOpenError,
    },
    /// The service could not be created.
    #[error("service `{name}`: cannot create it: {error}")]
    Create {
        /// The name.
        name: String,
        /// Why.
        error: PublishSubscribeCreateError,
    },
    /// Another process kept creating and removing the service.
    #[error(
        "service `{name}`: another process keeps creating and removing it; \
         gave up after {IN_FLUX:?}"
    )]
    InFlux {
        /// The name.
        name: String,
    },
    /// A publisher could not be created (e.g. another one exists).
    #[error("publisher on `{name}`: {error}")]
    Publisher {
        /// The name.
        name: String,
        /// Why.
        error: PublisherCreateError,
    },
    /// A subscriber could not be created.
    #[error("subscriber on `{name}`: {error}")]
    Subscriber {
        /// The name.
        name: String,
        /// Why.
        error: SubscriberCreateError,
    },
    /// The round-trip histogram could not be built.
    #[error("histogram: {0}")]
    Histogram(String),
}

/// The contract settings of a service as iceoryx2 reports them.
pub fn settings_of<T: Debug + ZeroCopySend>(channel: &Channel<T>) -> ChannelSettings {
    let c = channel.static_config();
    ChannelSettings {
        max_publishers: c.max_publishers(),
        max_subscribers: c.max_subscribers(),
        history_size: c.history_size(),
        subscriber_max_buffer_size: c.subscriber_max_buffer_size(),
        subscriber_max_borrowed_samples: c.subscriber_max_borrowed_samples(),
        safe_overflow: c.has_safe_overflow(),
        max_nodes: c.max_nodes(),
    }
}

/// The payload type of an existing service `sn`, as text (for an error).
fn payload_found(node: &Node<ipc::Service>, sn: &ServiceName) -> String {
    match ipc::Service::details(sn, node.config(), MessagingPattern::PublishSubscribe) {
        Ok(Some(d)) => {
            let p = &d
                .static_details
                .publish_subscribe()
                .message_type_details()
                .payload;
            format!(
                "`{}` ({} B, alignment {})",
                p.type_name(),
                p.size(),
                p.alignment()
            )
        }
        _ => "another payload type".to_owned(),
    }
}

/// Open `name` if it exists, else create it with the contract's settings
/// ([`services::create_settings`] of its payload); either way the channel
/// has the settings [`services::required`] asks for, and `max_publishers`
/// (the contract:
/// [`MAX_PUBLISHERS`]) exactly.
///
/// The payload type (type name, size, alignment) is checked by iceoryx2;
/// the other settings here, so that a channel a peer created with
/// iceoryx2's defaults but a compatible history, buffer or subscriber
/// count is used as it is, and one that would admit a second publisher
/// or block its publisher is refused in one line.
///
/// # Errors
///
/// [`PortError::Settings`] and [`PortError::Payload`] for a channel found
/// that cannot be used; [`PortError::Open`], [`PortError::Create`] and
/// [`PortError::InFlux`] when iceoryx2 fails.
pub fn open_latest<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    name: &str,
    max_publishers: usize,
) -> Result<Channel<T>, PortError> {
    let sn = ServiceName::new(name).map_err(|error| PortError::ServiceName {
        name: name.to_owned(),
        error,
    })?;
    let until = Instant::now() + IN_FLUX;
    loop {
        // No setting is asked of a service found (iceoryx2 would take an
        // opener's settings as minimums only); they are checked below.
        match node.service_builder(&sn).publish_subscribe::<T>().open() {
            Ok(channel) => {
                let found = settings_of(&channel);
                let exact = if max_publishers == MAX_PUBLISHERS {
                    services::required(&found)
                } else if found.max_publishers != max_publishers {
                    // Not an ssm channel: exactly what the caller asked.
                    Err(Requirement {
                        setting: "max_publishers",
                        found: services::Value::Count(found.max_publishers),
                        required: services::Value::Count(max_publishers),
                        why: "the publishers this port was opened for",
                    })
                } else {
                    services::required(&ChannelSettings {
                        max_publishers: MAX_PUBLISHERS,
                        ..found
                    })
                };
                return match exact {
                    Ok(()) => Ok(channel),
                    Err(requirement) => Err(PortError::Settings {
                        name: name.to_owned(),
                        requirement,
                    }),
                };
            }
            Err(PublishSubscribeOpenError::DoesNotExist) => {}
            Err(
                PublishSubscribeOpenError::HangsInCreation
                | PublishSubscribeOpenError::IsMarkedForDestruction,
            ) => {
                if Instant::now() >= until {
                    return Err(PortError::InFlux {
                        name: name.to_owned(),
                    });
                }
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
            Err(PublishSubscribeOpenError::IncompatibleTypes) => {
                let required = TypeDetail::new::<T>(TypeVariant::FixedSize);
                return Err(PortError::Payload {
                    name: name.to_owned(),
                    found: payload_found(node, &sn),
                    required: required.type_name().to_string(),
                    size: required.size(),
                    align: required.alignment(),
                });
            }
            Err(error) => {
                return Err(PortError::Open {
                    name: name.to_owned(),
                    error,
                });
            }
        }
        let c = services::create_settings(core::mem::size_of::<T>());
        match node
            .service_builder(&sn)
            .publish_subscribe::<T>()
            .max_publishers(max_publishers)
            .max_subscribers(c.max_subscribers)
            .history_size(c.history_size)
            .subscriber_max_buffer_size(c.subscriber_max_buffer_size)
            .subscriber_max_borrowed_samples(c.subscriber_max_borrowed_samples)
            .enable_safe_overflow(c.safe_overflow)
            .max_nodes(c.max_nodes)
            .create()
        {
            Ok(channel) => return Ok(channel),
            // Created by a peer in between: open it (next round).
            Err(
                PublishSubscribeCreateError::AlreadyExists
                | PublishSubscribeCreateError::IsBeingCreatedByAnotherInstance,
            ) if Instant::now() < until => std::thread::sleep(Duration::from_millis(1)),
            Err(
                PublishSubscribeCreateError::AlreadyExists
                | PublishSubscribeCreateError::IsBeingCreatedByAnotherInstance,
            ) => {
                return Err(PortError::InFlux {
                    name: name.to_owned(),
                });
            }
            Err(error) => {
                return Err(PortError::Create {
                    name: name.to_owned(),
                    error,
                });
            }
        }
    }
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
        // A buffer of one whatever the service admits (a peer may have
        // created it with a larger one); `update` drains it anyway.
        let sub = channel
            .subscriber_builder()
            .buffer_size(SUBSCRIBER_BUFFER_SIZE)
            .create()
            .map_err(|error| PortError::Subscriber {
                name: name.to_owned(),
                error,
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
            .max_loaned_samples(PUBLISHER_MAX_LOANED_SAMPLES)
            .create()
            .map_err(|error| PortError::Publisher {
                name: name.to_owned(),
                error,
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
            state: Output::open(node, &name(services::ROBOT_STATE), MAX_PUBLISHERS)?,
            path: Output::open(node, &name(services::PATH), MAX_PUBLISHERS)?,
            command: Input::open(node, &name(services::COMMAND), MAX_PUBLISHERS)?,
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
            human: Output::open(node, &service_name(prefix, services::HUMAN), MAX_PUBLISHERS)?,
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
