//! The safety service's runtime: what runs beside the robot. The thin
//! real-time daemon around the pure [`check`](ssm_core::check::check) of `ssm_core` ([`serve`]),
//! the flight recorder and its bit-for-bit replay ([`recording`]), and
//! their command line ([`cli`]; the binary `ssmd`, which the systemd unit
//! runs). It stands on `ssm_shm_types`, `ssm_core`, `ssm_model` and the
//! client's ports only: no optimiser, no plotting, no random numbers, no
//! lab (checked by `.ci/runtime-tree`). Pictures are drawn offline by
//! the `ssm` command (`ssm plot-latency`, `ssm replay --report`).
//!
//! One thread, one loop, on `CLOCK_MONOTONIC`:
//!
//! 1. sleep until the next tick of a fixed grid (`clock_nanosleep` with
//!    an absolute deadline: µs resolution, no drift, correct at 1 kHz;
//!    iceoryx2 0.10 WaitSet intervals round to whole ms;
//!    the thread's timer slack is set to 1 ns, else the kernel may add
//!    up to 50 µs to every wake-up);
//! 2. drain the three input subscribers, keeping the newest sample of
//!    each (buffer 1 and safe overflow: there is at most one), and the
//!    robot's once more if its state names neither of the two paths kept;
//! 3. run [`check`](ssm_core::check::check) with `now_ns` = the clock read right after the inputs
//!    (so every sample used was stamped at or before it);
//! 4. publish exactly one [`SafetyCommand`](ssm_shm_types::SafetyCommand), also when inputs are missing
//!    (a stop, never silence);
//! 5. record compute time, robot-state age and start lateness in
//!    preallocated HDR histograms, count deadline misses and reasons.
//!
//! Nothing is allocated in the loop except by iceoryx2 itself and by the
//! periodic summary line (once per [`ServeOptions::log_every`]).
//!
//! Shutdown: iceoryx2's signal handler (installed by the node; mode
//! `HandleTerminationRequests`) records SIGINT/SIGTERM; the loop asks
//! `node.wait(Duration::ZERO)` after every check and when a sleep was
//! interrupted, so it stops within one period, writes the report and
//! drops its ports (no stale shared memory left behind).
//!
//! A dead peer's (or an earlier daemon's) resources are removed at start
//! (`Node::try_cleanup_dead_nodes`, on top of iceoryx2's default cleanup
//! on node creation), so a restart after `kill -9` works.

#![deny(missing_docs)]

pub mod cli;
pub mod clock;
mod error;
pub mod notify;
pub mod ports;
mod realtime;
pub mod recording;
mod serve;
mod stats;

pub use clock::{Wake, monotonic_ns, set_timer_slack_ns, sleep_until};
pub use error::DaemonError;
pub use notify::{Notifier, WatchdogGate};
pub use ports::{Input, Output, Ports, open_latest};
pub use realtime::{RealtimeStatus, apply_realtime};
pub use stats::{
    BUCKETS_PER_DECADE, Latency, Percentiles, ServeReport, Stats, resident_kib, write_report,
};

pub use serve::serve;

use ssm_core::config::ServiceConfig;
use ssm_core::model::RobotModel;
use std::path::PathBuf;
use std::time::Duration;

/// Default node name of the daemon ([`ssm_shm_types::services::SERVICE_NODE_NAME`]).
pub const NODE_NAME: &str = ssm_shm_types::services::SERVICE_NODE_NAME;

/// What [`serve`] runs.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Validated settings (rate: [`CheckSettings::period`](ssm_core::config::CheckSettings::period)).
    pub config: ServiceConfig,
    /// The robot model.
    pub model: RobotModel,
    /// Prefix of every service name (empty: the plain names of
    /// [`ssm_shm_types::services`]).
    pub prefix: String,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Where to write `service.json` at exit (the report and its latency histogram).
    pub report_dir: Option<PathBuf>,
    /// Stop after this many checks (tests); `None`: until SIGINT/SIGTERM.
    pub max_checks: Option<u64>,
    /// Interval of the one-line summary log.
    pub log_every: Duration,
}

impl ServeOptions {
    /// Run `model` with `config` on the plain service names, no report,
    /// until a signal, a summary every 10 s.
    pub fn new(config: ServiceConfig, model: RobotModel) -> Self {
        Self {
            config,
            model,
            prefix: String::new(),
            node_name: NODE_NAME.to_owned(),
            report_dir: None,
            max_checks: None,
            log_every: Duration::from_secs(10),
        }
    }
}
