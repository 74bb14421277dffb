//! The whole controller side of the contract behind one call per tick: a
//! [`Driver`] opens the ports under a prefix and, at every 1 kHz tick,
//! reads the newest command, steps the [`ControllerCore`] state machine
//! (follow the task's law, execute a commanded stop exactly from its
//! `t*`, rest, restart, stop on its own with `t_wc` when no command
//! arrives by the last plan's `t*`), publishes the path message (on a new
//! id, and again every [`DriverConfig::path_period`]) and then the robot
//! state, and returns the setpoint `(q, q̇, q̈)` to execute. It is the
//! loop of `ssm mock-controller` without the robot model, and what the C
//! API ([`crate::ffi`], `include/ssm_client.h`) wraps.
//!
//! After [`Driver::open`] nothing allocates, blocks or panics:
//! [`Driver::set_task`], [`Driver::tick`] and [`Driver::stats`] work on
//! fixed-size data and copy samples in and out of shared memory
//! (`tests/ffi_alloc.rs` counts the allocations).
//!
//! **Start-up** (contract §9): the robot stands at `γ = 0` of the first
//! task on path id 0 with a law that holds it, states every tick and the
//! path every 100 ms, until the service answers one of those states with
//! *continue* (`0 < state_seq ≤` the last `seq` sent); the task's law then
//! starts [`DriverConfig::start_delay`] later under id 1. A next task, set
//! once [`Setpoint::finished`], gets a new id and starts the same delay
//! after the next tick; it must start where the robot stands.
//!
//! **Restart**: at rest the driver publishes the restart law
//! ([`restart_law`](crate::restart_law)) from where the robot rests back to the task's rate,
//! with the ramp [`DriverConfig::restart_ramp`] (the mock controller picks
//! the shortest robustly feasible ramp with its robot model; the driver
//! has none and takes the integrator's), starting a lead ahead:
//! `max(0.5 t_r, 2 rtt_p99 + check period)`, at most
//! [`DriverConfig::max_restart_lead`]. The service verifies the law like
//! every other (a ramp the arm cannot follow is refused by its checks),
//! and the robot restarts only on a *continue* for that law's id.
//!
//! ```
//! use ssm_client::driver::{Driver, DriverConfig, Phase};
//! // No service needs to run: the ports are created if absent.
//! let prefix = format!("doc_driver_{}", std::process::id());
//! let mut drv = Driver::open(&prefix, DriverConfig::default()).unwrap();
//! // Two joints, from (0, 0) to (0.5, -0.5) and back, 1 s per leg.
//! drv.set_task(&[0.0, 0.0, 0.5, -0.5, 0.0, 0.0], 2, 1.0).unwrap();
//! let sp = drv.tick(ssm_client::monotonic_ns(), None, None).unwrap();
//! // The service has not answered yet: stand at the start.
//! assert_eq!(sp.phase, Phase::Waiting);
//! assert_eq!((sp.q[0], sp.qd[0], sp.gamma), (0.0, 0.0, 0.0));
//! ```
//!
//! **Where the steps live** (one file each, beside this one): the
//! settings `config.rs`, the errors `error.rs`, the task `task.rs`, the
//! tick as its sequence of steps and its input checks `tick.rs`, then
//! step 1 the command intake `command.rs`, step 2 the start-up
//! `startup.rs` or the running state machine `machine.rs` (with the
//! restart law `restart.rs`; stop plans and the watchdog are
//! [`ControllerCore`]'s), steps 3 and 4 the path, the state and the
//! setpoint `publish.rs`, what a tick returns `setpoint.rs`, and what the
//! steps hand on to each other `step.rs`.

mod command;
mod config;
mod error;
mod machine;
mod publish;
mod restart;
mod setpoint;
mod startup;
mod step;
mod task;
mod tick;

pub use config::DriverConfig;
pub use error::{DriverError, OpenError};
pub use setpoint::{CommandSummary, DriverStats, Phase, Setpoint};
pub use task::task_path_and_law;

use crate::controller::ControllerCore;
use crate::ports::{ControllerPorts, RoundTrip};
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::prelude::*;
use ssm_shm_types::{MAX_PATH_SEGMENTS, SafetyCommand, TimingLaw};
use task::TaskSpec;

/// How long the nominal law brakes `γ` to rest over the hold at the last
/// waypoint, s (the arm already stands at its last waypoint there).
pub const BRAKE_TIME: f64 = 0.1;

/// Most waypoints of a task (start pose included): one path segment per
/// leg plus the hold at the end, within [`MAX_PATH_SEGMENTS`].
pub const MAX_WAYPOINTS: usize = MAX_PATH_SEGMENTS;

/// How far (rad) the first waypoint of a next task may lie from the
/// setpoint the robot stands at.
pub const START_TOLERANCE: f64 = 1e-6;

/// How far ahead of `CLOCK_MONOTONIC` a tick's `now_ns` may lie (the
/// service's `inputs.max_future`), ns.
pub const MAX_CLOCK_AHEAD_NS: u64 = 1_000_000;

/// How far behind `CLOCK_MONOTONIC` a tick's `now_ns` may lie, ns: a
/// stamp older than this is another clock or unit, not a late tick.
pub const MAX_CLOCK_BEHIND_NS: u64 = 1_000_000_000;

// Boxing the state machine would allocate; the driver is one fixed block.
#[allow(clippy::large_enum_variant)]
enum Stage {
    /// No task yet.
    Idle,
    /// Standing at the start of `task` on the hold law `law` (id `id`).
    Waiting { law: TimingLaw, id: u64 },
    /// The state machine runs the task.
    Running(ControllerCore),
}

/// A controller's connection to the safety service with the contract's
/// state machine; see the [module docs](self).
pub struct Driver {
    cfg: DriverConfig,
    ports: ControllerPorts,
    // Dropped after the ports.
    _node: Node<ipc::Service>,
    rtt: RoundTrip,
    stage: Stage,
    task: Option<TaskSpec>,
    next: Option<TaskSpec>,
    next_id: u64,
    latest: Option<SafetyCommand>,
    last_cmd: Option<CommandSummary>,
    seq: u64,
    first_state_ns: u64,
    published_id: Option<u64>,
    last_path_ns: u64,
    last_now_ns: Option<u64>,
    last_restart_try: f64,
    law_start: f64,
    last_setpoint: Option<Setpoint>,
    finished: bool,
    /// The service's `t_wc` (from its first answer; NaN before).
    t_wc: f64,
    own_stops_done: (u32, u32),
    stats: DriverStats,
}

impl Driver {
    /// Open the controller's ports under `prefix` (the `--prefix` of
    /// `ssm serve`; created if absent) on an iceoryx2 node of its own
    /// (`ssm_controller`, signal handling off: the process's signals stay
    /// the integrator's). Allocates; everything after does not.
    ///
    /// The handle uses iceoryx2's single-threaded ports: call every method
    /// on the thread that opened it.
    pub fn open(prefix: &str, cfg: DriverConfig) -> Result<Self, OpenError> {
        cfg.validate().map_err(OpenError::Config)?;
        // As the ssm binary: iceoryx2's errors only (not its warning that
        // it runs on its default config), unless IOX2_LOG_LEVEL asks.
        iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
        let node = NodeBuilder::new()
            .name(
                &NodeName::new("ssm_controller")
                    .map_err(|_| OpenError::Node(NodeCreationFailure::InternalError))?,
            )
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(OpenError::Node)?;
        let ports = ControllerPorts::open(&node, prefix)?;
        let rtt = RoundTrip::new()?;
        Ok(Self {
            cfg,
            ports,
            _node: node,
            rtt,
            stage: Stage::Idle,
            task: None,
            next: None,
            next_id: 0,
            latest: None,
            last_cmd: None,
            seq: 0,
            first_state_ns: 0,
            published_id: None,
            last_path_ns: 0,
            last_now_ns: None,
            last_restart_try: f64::NEG_INFINITY,
            law_start: f64::NAN,
            last_setpoint: None,
            finished: false,
            t_wc: f64::NAN,
            own_stops_done: (0, 0),
            stats: DriverStats::at_open(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &DriverConfig {
        &self.cfg
    }

    /// The `t_wc` of the own stop: the service's, from its first answer
    /// (NaN before).
    pub fn t_wc(&self) -> f64 {
        match &self.stage {
            Stage::Running(core) => core.t_wc(),
            _ => self.t_wc,
        }
    }

    /// Joints of the task (0 before the first).
    pub fn dof(&self) -> usize {
        self.next.or(self.task).map_or(0, |t| t.dof)
    }

    /// Counters since open, with the round-trip percentiles.
    pub fn stats(&self) -> DriverStats {
        let (us, n) = self.rtt.summary_us();
        DriverStats {
            round_trips: n,
            round_trip_us: us,
            ..self.stats
        }
    }
}
