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
//! ([`restart_law`]) from where the robot rests back to the task's rate,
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

use crate::controller::{self, ControllerCore, OwnStop};
use crate::ports::{ControllerPorts, PortError, RoundTrip};
use crate::restart_law;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::prelude::*;
use ssm_shm_types::{
    Action, CONTRACT_VERSION, JointPath, MAX_DOF, MAX_PATH_SEGMENTS, PathError, PathMessage,
    RobotState, SafetyCommand, TimingLaw, TimingPoint,
};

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

/// The path and nominal law of a task: through `waypoints` (start pose
/// first; each row the joints in use), one rest-to-rest quintic leg of
/// `leg_duration` s per pair of waypoints from `t0`, then a hold at the
/// last waypoint over which the law brakes `γ` to rest in `brake` s
/// ([`JointPath::rest_to_rest_with_hold`], [`TimingLaw::to_rest`]). The one
/// construction of the reference task (`ssm_testkit::scenario::Task::new`),
/// the driver and the mock controller. Allocates nothing.
pub fn task_path_and_law<W: AsRef<[f64]>>(
    waypoints: &[W],
    leg_duration: f64,
    t0: f64,
    brake: f64,
) -> Result<(JointPath, TimingLaw), PathError> {
    let legs = waypoints.len().saturating_sub(1) as f64;
    let t_brake = t0 + legs * leg_duration;
    let t_end = t_brake + brake;
    let timing = TimingLaw::to_rest(t0, t_brake, t_end)?;
    let hold = TimingLaw::brake_start(t0, t_brake, t_end);
    let path = JointPath::rest_to_rest_with_hold(waypoints, hold)?;
    Ok((path, timing))
}

/// The driver's settings. [`Default`] matches `config/service.toml` and
/// the mock controller; the times are s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverConfig {
    /// `t_wc`: the own stop's duration (shorter where it would reverse or
    /// leave the path). 0 (the default): the service's, from its commands.
    /// A value > 0 is what the integrator expects: the driver does not
    /// start when the service's differs ([`DriverError::WorstCase`]).
    pub t_wc: f64,
    /// The service's check period, `1 / check.rate_hz`: 0.005.
    pub check_period: f64,
    /// `t_r`, the service's `check.reaction_time`: 0.010.
    pub reaction_time: f64,
    /// Own stop this long after a command without a plan (a plan covers
    /// the robot until its `t*`): `max(4 check periods, t_r)` = 0.02.
    pub watchdog_timeout: f64,
    /// The restart law's ramp from rest back to the task's rate: 1.0.
    pub restart_ramp: f64,
    /// The laws' final brake over the hold at the last waypoint:
    /// [`BRAKE_TIME`], 0.1.
    pub brake: f64,
    /// A task's law starts this long after the service's first
    /// *continue* (or after the tick that takes a next task): 0.2.
    pub start_delay: f64,
    /// The path message is sent again this often (and on every new id):
    /// 0.1.
    pub path_period: f64,
    /// The longest lead of a restart law's ramp (a slower round trip, a
    /// stalled service, waits for the service instead): 0.25.
    pub max_restart_lead: f64,
}

impl Default for DriverConfig {
    fn default() -> Self {
        Self {
            t_wc: 0.0,
            check_period: 0.005,
            reaction_time: 0.010,
            watchdog_timeout: 0.02,
            restart_ramp: 1.0,
            brake: BRAKE_TIME,
            start_delay: 0.2,
            path_period: 0.1,
            max_restart_lead: 0.25,
        }
    }
}

impl DriverConfig {
    /// Every field finite and positive (`t_wc` may be 0: the service's).
    pub fn validate(&self) -> Result<(), DriverError> {
        if !(self.t_wc == 0.0 || (self.t_wc > 0.0 && self.t_wc < 1e6)) {
            return Err(DriverError::Config {
                field: "t_wc",
                value: self.t_wc,
            });
        }
        let fields = [
            ("check_period", self.check_period),
            ("reaction_time", self.reaction_time),
            ("watchdog_timeout", self.watchdog_timeout),
            ("restart_ramp", self.restart_ramp),
            ("brake", self.brake),
            ("start_delay", self.start_delay),
            ("path_period", self.path_period),
            ("max_restart_lead", self.max_restart_lead),
        ];
        for (field, value) in fields {
            if !(value > 0.0 && value < 1e6) {
                return Err(DriverError::Config { field, value });
            }
        }
        Ok(())
    }
}

/// Why a call failed. Plain data (no allocation): the C API writes its
/// message into a fixed buffer. On any error of [`Driver::tick`] the
/// driver did not advance and published nothing.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DriverError {
    /// A setting is not finite and positive (`t_wc`: not 0 or positive).
    #[error("setting `{field}` = {value}: must be finite and > 0 (t_wc: 0 takes the service's)")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// [`Driver::tick`] before any [`Driver::set_task`].
    #[error("no task: call set_task before the first tick")]
    NoTask,
    /// A task is running: a next task is taken once the current one has
    /// finished (or while waiting for the service's first answer).
    #[error("a task is running: set the next task once the setpoint says finished")]
    Busy,
    /// A joint count of 0, above [`MAX_DOF`], or other than the task's
    /// before.
    #[error("dof {found}: must be 1..={MAX_DOF} and, after the first task, {expected}")]
    Dof {
        /// Joints given.
        found: usize,
        /// Joints of the task before (0: none).
        expected: usize,
    },
    /// Fewer than 2 or more than [`MAX_WAYPOINTS`] waypoints, or a flat
    /// array that is not a whole number of waypoints.
    #[error(
        "{values} values of {dof} joints: give 2..={MAX_WAYPOINTS} waypoints (start pose first)"
    )]
    Waypoints {
        /// Numbers given.
        values: usize,
        /// Joints per waypoint.
        dof: usize,
    },
    /// A waypoint value is NaN or infinite.
    #[error("waypoint {waypoint}, joint {joint}: not a finite number")]
    NotFinite {
        /// Index of the waypoint.
        waypoint: usize,
        /// Index of the joint.
        joint: usize,
    },
    /// The leg duration is not finite and positive.
    #[error("leg duration {0} s: must be finite and > 0")]
    LegDuration(f64),
    /// A next task does not start where the robot stands.
    #[error(
        "the next task starts at joint {joint} = {found} rad but the robot stands at {expected} \
         rad: its first waypoint must be the current setpoint (within {START_TOLERANCE} rad)"
    )]
    Discontinuous {
        /// The joint.
        joint: usize,
        /// The first waypoint's value.
        found: f64,
        /// The setpoint's.
        expected: f64,
    },
    /// The path or law could not be built (e.g. a leg too short in time).
    #[error("the task's path or law: {0}")]
    Path(PathError),
    /// `now_ns` is older than the previous tick's.
    #[error("now_ns {now_ns} is before the previous tick's {last_ns}: time never goes back")]
    ClockBack {
        /// This tick's time, ns.
        now_ns: u64,
        /// The previous tick's, ns.
        last_ns: u64,
    },
    /// `now_ns` is not `CLOCK_MONOTONIC` in ns (another clock or unit).
    #[error(
        "now_ns {now_ns} is not CLOCK_MONOTONIC in ns (it reads {monotonic_ns}): pass \
         ssm_monotonic_ns() or clock_gettime(CLOCK_MONOTONIC) as tv_sec*1e9 + tv_nsec"
    )]
    Clock {
        /// This tick's time, ns.
        now_ns: u64,
        /// `CLOCK_MONOTONIC` at the call, ns.
        monotonic_ns: u64,
    },
    /// The service's `t_wc` (in its first answer) is not the one the
    /// settings give: the controller does not start. Its own stop would
    /// not be the one the service recognises (every one would be refused,
    /// `not_on_stop_plan`).
    #[error(
        "t_wc: the controller's settings say {ours} s but the service's commands carry {service} \
         s (stop_time.worst_case): the controller does not start; set t_wc to 0 to take the \
         service's, or make them equal"
    )]
    WorstCase {
        /// The driver's setting, s.
        ours: f64,
        /// The service's, s.
        service: f64,
    },
    /// A measured joint position or speed is NaN or infinite, or the
    /// measurement has another joint count than the task.
    #[error("measured {what} of joint {joint}: not finite, or not one value per joint of the task")]
    Measurement {
        /// `"q"` or `"qd"`.
        what: &'static str,
        /// The joint (the count given for a wrong length).
        joint: usize,
    },
}

/// Why [`Driver::open`] failed.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// A setting is out of range.
    #[error("{0}")]
    Config(DriverError),
    /// The iceoryx2 node could not be created.
    #[error("iceoryx2 node: {0}")]
    Node(NodeCreationFailure),
    /// A port could not be opened.
    #[error("{0}")]
    Port(#[from] PortError),
}

/// What the driver is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Phase {
    /// Following the task's law (also before it starts, holding its
    /// start, and after its end, resting there). Wire mode 0.
    Following = 0,
    /// Executing a stop (commanded, or its own). Wire mode 1.
    Stopping = 1,
    /// At rest after a stop. Wire mode 2.
    Stopped = 2,
    /// Following a restart law. Wire mode 0.
    Restarting = 3,
    /// Standing at the task's start until the service first answers.
    /// Wire mode 0.
    Waiting = 4,
}

impl From<controller::Phase> for Phase {
    fn from(p: controller::Phase) -> Self {
        match p {
            controller::Phase::Following => Phase::Following,
            controller::Phase::Stopping => Phase::Stopping,
            controller::Phase::Stopped => Phase::Stopped,
            controller::Phase::Restarting => Phase::Restarting,
        }
    }
}

/// The newest command handled, in short.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandSummary {
    /// Its `seq`.
    pub seq: u64,
    /// `Action` (wire value: 0 continue, 1 stop).
    pub action: u32,
    /// `Reason` (wire value).
    pub reason: u32,
}

/// What to execute at this tick, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Joints in use (of the arrays' entries; zero beyond).
    pub dof: usize,
    /// Joint positions `q(γ)`, rad.
    pub q: [f64; MAX_DOF],
    /// Joint speeds `q′(γ) γ̇`, rad/s.
    pub qd: [f64; MAX_DOF],
    /// Joint accelerations `q′(γ) γ̈ + q″(γ) γ̇²`, rad/s².
    pub qdd: [f64; MAX_DOF],
    /// Path coordinate γ.
    pub gamma: f64,
    /// γ̇, 1/s.
    pub gamma_dot: f64,
    /// γ̈, 1/s².
    pub gamma_ddot: f64,
    /// Phase after this tick.
    pub phase: Phase,
    /// A stop (commanded or own) engaged at this tick.
    pub stop_engaged: bool,
    /// The current task is done (γ reached 1); stays true until a next
    /// task is taken.
    pub finished: bool,
    /// Id of the path message the published state refers to.
    pub path_id: u64,
    /// Own stops (watchdog and without a usable plan) since open.
    pub own_stops: u32,
    /// Why the last own stop of the current task was taken.
    pub last_own_stop: Option<OwnStop>,
    /// The newest command handled.
    pub last_command: Option<CommandSummary>,
}

/// Counters since open.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverStats {
    /// Successful ticks.
    pub ticks: u64,
    /// Robot states sent.
    pub states_published: u64,
    /// Path messages sent.
    pub paths_published: u64,
    /// Commands handled (distinct `seq`).
    pub commands: u64,
    /// Sends that failed (the service then sees stale input and stops).
    pub publish_failures: u64,
    /// Command reads that failed.
    pub receive_errors: u64,
    /// Stops engaged (commanded and own).
    pub stops: u32,
    /// Own stops because no command arrived by the deadline.
    pub watchdog_stops: u32,
    /// Own stops on a stop command without a usable plan.
    pub unplanned_stops: u32,
    /// Tasks finished.
    pub tasks_finished: u32,
    /// The last finished task's time, from its law's start, s (NaN: none).
    pub last_task_time_s: f64,
    /// Round trips measured (state sent → command answering it received).
    pub round_trips: u64,
    /// Their p50, p99, p99.9 and max, µs (NaN: none).
    pub round_trip_us: [f64; 4],
}

/// A task as given: waypoints padded to [`MAX_DOF`].
#[derive(Debug, Clone, Copy)]
struct TaskSpec {
    n: usize,
    dof: usize,
    waypoints: [[f64; MAX_DOF]; MAX_WAYPOINTS],
    leg_duration: f64,
    path: JointPath,
    rate: f64,
}

impl TaskSpec {
    fn rows(&self) -> [&[f64]; MAX_WAYPOINTS] {
        core::array::from_fn(|k| &self.waypoints[k][..self.dof])
    }

    fn law(&self, t0: f64, brake: f64) -> Result<TimingLaw, PathError> {
        let rows = self.rows();
        task_path_and_law(&rows[..self.n], self.leg_duration, t0, brake).map(|(_, law)| law)
    }
}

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
            stats: DriverStats {
                ticks: 0,
                states_published: 0,
                paths_published: 0,
                commands: 0,
                publish_failures: 0,
                receive_errors: 0,
                stops: 0,
                watchdog_stops: 0,
                unplanned_stops: 0,
                tasks_finished: 0,
                last_task_time_s: f64::NAN,
                round_trips: 0,
                round_trip_us: [f64::NAN; 4],
            },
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

    /// Set the task: `waypoints` row by row (`dof` values each, start pose
    /// first, 2..=[`MAX_WAYPOINTS`] rows), `leg_duration` s per leg. The
    /// first task may start anywhere (the service checks the robot is
    /// there); a next one is taken once the current one has finished (or
    /// while still waiting for the service's first answer), must have the
    /// same joints and start at the setpoint the robot stands at, and
    /// starts [`DriverConfig::start_delay`] after the next tick.
    pub fn set_task(
        &mut self,
        waypoints: &[f64],
        dof: usize,
        leg_duration: f64,
    ) -> Result<(), DriverError> {
        let expected = self.task.map_or(0, |t| t.dof);
        if dof == 0 || dof > MAX_DOF || (expected != 0 && dof != expected) {
            return Err(DriverError::Dof {
                found: dof,
                expected,
            });
        }
        let n = waypoints.len() / dof;
        if !waypoints.len().is_multiple_of(dof) || !(2..=MAX_WAYPOINTS).contains(&n) {
            return Err(DriverError::Waypoints {
                values: waypoints.len(),
                dof,
            });
        }
        if let Some(i) = waypoints.iter().position(|x| !x.is_finite()) {
            return Err(DriverError::NotFinite {
                waypoint: i / dof,
                joint: i % dof,
            });
        }
        if !(leg_duration > 0.0 && leg_duration < 1e6) {
            return Err(DriverError::LegDuration(leg_duration));
        }
        if matches!(self.stage, Stage::Running(_)) && !self.finished {
            return Err(DriverError::Busy);
        }
        if let Some(sp) = &self.last_setpoint {
            for j in 0..dof {
                if !((waypoints[j] - sp.q[j]).abs() <= START_TOLERANCE) {
                    return Err(DriverError::Discontinuous {
                        joint: j,
                        found: waypoints[j],
                        expected: sp.q[j],
                    });
                }
            }
        }
        let mut spec = TaskSpec {
            n,
            dof,
            waypoints: [[0.0; MAX_DOF]; MAX_WAYPOINTS],
            leg_duration,
            path: JointPath::default(),
            rate: 0.0,
        };
        for (k, row) in waypoints.chunks_exact(dof).enumerate() {
            spec.waypoints[k][..dof].copy_from_slice(row);
        }
        let rows = spec.rows();
        let (path, law) = task_path_and_law(&rows[..n], leg_duration, 0.0, self.cfg.brake)
            .map_err(DriverError::Path)?;
        spec.path = path;
        // The nominal rate over the legs (what a restart returns to).
        spec.rate = law.eval(0.5 * (law.start() + law.breaks[1])).gamma_dot;
        self.next = Some(spec);
        Ok(())
    }

    /// One controller tick at `now_ns` (`CLOCK_MONOTONIC`, ns; never
    /// earlier than the previous tick's), with the measured joint
    /// positions and speeds if the robot has them (one per joint of the
    /// task; `None`: the setpoint's, as a simulated robot). Reads the
    /// newest command, steps the state machine, publishes the path (on a
    /// new id and every [`DriverConfig::path_period`]) and the robot
    /// state, and returns the setpoint to execute.
    ///
    /// On an error nothing advanced and nothing was published: command
    /// the robot's own safe stop.
    pub fn tick(
        &mut self,
        now_ns: u64,
        measured_q: Option<&[f64]>,
        measured_qd: Option<&[f64]>,
    ) -> Result<Setpoint, DriverError> {
        if let Some(last_ns) = self.last_now_ns
            && now_ns < last_ns
        {
            return Err(DriverError::ClockBack { now_ns, last_ns });
        }
        // An unreadable clock reads 0: every stamp is then "not this clock".
        let mono = crate::clock::monotonic_ns().unwrap_or(0);
        if now_ns > mono.saturating_add(MAX_CLOCK_AHEAD_NS)
            || now_ns.saturating_add(MAX_CLOCK_BEHIND_NS) < mono
        {
            return Err(DriverError::Clock {
                now_ns,
                monotonic_ns: mono,
            });
        }
        let dof = self.dof();
        if dof == 0 {
            return Err(DriverError::NoTask);
        }
        for (what, m) in [("q", measured_q), ("qd", measured_qd)] {
            if let Some(m) = m {
                if m.len() != dof {
                    return Err(DriverError::Measurement {
                        what,
                        joint: m.len(),
                    });
                }
                if let Some(joint) = m.iter().position(|x| !x.is_finite()) {
                    return Err(DriverError::Measurement { what, joint });
                }
            }
        }
        let t = now_ns as f64 * 1e-9;
        self.take_next_task(t)?;
        self.last_now_ns = Some(now_ns);
        let Some(task) = self.task else {
            return Err(DriverError::NoTask);
        };

        // 1. The newest command.
        match self.ports.command.update(&mut self.latest) {
            Ok(_) => {}
            Err(_) => self.stats.receive_errors += 1,
        }
        let fresh = self
            .latest
            .filter(|c| self.last_cmd.is_none_or(|l| l.seq != c.seq));

        if let Some(cmd) = fresh {
            self.rtt.answered(cmd.state_seq, now_ns);
        }

        // 2. The state machine.
        let mut handled = false;
        if let Stage::Waiting { law, id } = self.stage {
            let answered = fresh.is_some_and(|c| {
                c.action == Action::Continue as u32
                    && c.state_seq > 0
                    && c.state_seq <= self.seq
                    && c.stamp_ns >= self.first_state_ns
            });
            if !answered {
                let point = law.eval(t);
                return Ok(self.publish(
                    now_ns,
                    &task,
                    law,
                    id,
                    point,
                    Phase::Waiting,
                    false,
                    fresh,
                    measured_q,
                    measured_qd,
                ));
            }
            // The service answers: one t_wc (its own), then the task's law
            // starts soon, under the next id.
            let service = fresh.map_or(f64::NAN, |c| c.t_wc);
            if !(service.is_finite() && service > 0.0)
                || (self.cfg.t_wc > 0.0 && (service - self.cfg.t_wc).abs() > 1e-12)
            {
                return Err(DriverError::WorstCase {
                    ours: self.cfg.t_wc,
                    service,
                });
            }
            self.t_wc = service;
            let start = t + self.cfg.start_delay;
            let nominal = task.law(start, self.cfg.brake).map_err(DriverError::Path)?;
            self.stage = Stage::Running(ControllerCore::new(
                nominal,
                id + 1,
                t,
                service,
                self.cfg.watchdog_timeout,
            ));
            self.law_start = start;
            handled = true;
        }
        let Stage::Running(core) = &mut self.stage else {
            return Err(DriverError::NoTask);
        };
        if let Some(cmd) = fresh
            && !handled
        {
            core.on_command(&cmd, t);
        }
        let mut stop_engaged = false;
        let tk = core.tick(t);
        if tk.engaged.is_some() {
            self.stats.stops += 1;
            stop_engaged = true;
        }
        if tk.finished && !self.finished {
            self.finished = true;
            self.stats.tasks_finished += 1;
            self.stats.last_task_time_s = t - self.law_start;
        }
        // At rest: the restart law, the mock controller's rule. It must
        // replace the hold law in the tick the robot comes to rest (a hold
        // sent and replaced within a check period may name states the
        // service never saw the path of), is re-timed when its ramp is a
        // check period away (a continue must answer it while it still
        // holds), and is tried again every check period should it fail.
        if core.phase() == controller::Phase::Stopped && core.rest_gamma() < 1.0 - 1e-12 {
            let came_to_rest = tk.phase == controller::Phase::Stopping;
            let due = came_to_rest
                || (core.holding() && t - self.last_restart_try >= self.cfg.check_period)
                || (!core.holding()
                    && core.published().0.eval(t + self.cfg.check_period).gamma_dot > 0.0);
            if due {
                self.last_restart_try = t;
                let ([_, p99_us, _, _], answered) = self.rtt.summary_us();
                let round_trip = if answered > 0 { 2e-6 * p99_us } else { 0.0 };
                let lead = (0.5 * self.cfg.reaction_time)
                    .max(round_trip + self.cfg.check_period)
                    .min(self.cfg.max_restart_lead);
                if let Ok(l) = restart_law(
                    t + lead,
                    core.rest_gamma(),
                    task.rate,
                    self.cfg.restart_ramp,
                    self.cfg.brake,
                ) {
                    core.publish(l);
                }
            }
        }
        let (law, id) = core.published();
        let law = *law;
        self.next_id = self.next_id.max(id + 1);
        Ok(self.publish(
            now_ns,
            &task,
            law,
            id,
            tk.point,
            tk.phase.into(),
            stop_engaged,
            fresh,
            measured_q,
            measured_qd,
        ))
    }

    /// Take a task set since the last tick: the first one (or one set
    /// while waiting) stands at its start on a new hold law; a next one
    /// after a finished task starts its law `start_delay` from now.
    fn take_next_task(&mut self, t: f64) -> Result<(), DriverError> {
        let Some(next) = self.next else {
            return Ok(());
        };
        match &self.stage {
            Stage::Idle | Stage::Waiting { .. } => {
                let law = TimingLaw::hold(t, 0.0).map_err(DriverError::Path)?;
                let id = self.next_id;
                self.next_id += 1;
                self.stage = Stage::Waiting { law, id };
            }
            Stage::Running(core) => {
                let start = t + self.cfg.start_delay;
                let law = next.law(start, self.cfg.brake).map_err(DriverError::Path)?;
                let id = self.next_id.max(core.published().1 + 1);
                self.own_stops_done.0 += core.watchdog_stops;
                self.own_stops_done.1 += core.unplanned_stops;
                self.stage = Stage::Running(ControllerCore::new(
                    law,
                    id,
                    t,
                    core.t_wc(),
                    self.cfg.watchdog_timeout,
                ));
                self.next_id = id + 1;
                self.law_start = start;
                self.finished = false;
            }
        }
        self.task = Some(next);
        self.next = None;
        Ok(())
    }

    /// Steps 3 and 4 of the tick: the path message (new id, or due again),
    /// then the robot state; the setpoint.
    #[allow(clippy::too_many_arguments)]
    fn publish(
        &mut self,
        now_ns: u64,
        task: &TaskSpec,
        law: TimingLaw,
        id: u64,
        point: TimingPoint,
        phase: Phase,
        stop_engaged: bool,
        fresh: Option<SafetyCommand>,
        measured_q: Option<&[f64]>,
        measured_qd: Option<&[f64]>,
    ) -> Setpoint {
        if let Some(cmd) = fresh {
            self.stats.commands += 1;
            self.last_cmd = Some(CommandSummary {
                seq: cmd.seq,
                action: cmd.action,
                reason: cmd.reason,
            });
        }
        let path_ns = (self.cfg.path_period * 1e9) as u64;
        if self.published_id != Some(id) || now_ns.saturating_sub(self.last_path_ns) >= path_ns {
            let msg = PathMessage {
                version: CONTRACT_VERSION,
                reserved: 0,
                id,
                stamp_ns: now_ns,
                path: task.path,
                timing: law,
            };
            if self.ports.path.send(msg) {
                self.published_id = Some(id);
                self.last_path_ns = now_ns;
                self.stats.paths_published += 1;
            } else {
                self.stats.publish_failures += 1;
            }
        }
        // A state names only a path the service can have.
        if self.published_id == Some(id) {
            self.seq += 1;
            let mode = match phase {
                Phase::Stopping => ssm_shm_types::RobotMode::Stopping,
                Phase::Stopped => ssm_shm_types::RobotMode::Stopped,
                _ => ssm_shm_types::RobotMode::Following,
            };
            let mut st = RobotState::at_path_point(mode, self.seq, now_ns, id, &task.path, &point);
            if let Some(q) = measured_q {
                st.q[..q.len()].copy_from_slice(q);
            }
            if let Some(qd) = measured_qd {
                st.qd[..qd.len()].copy_from_slice(qd);
            }
            if self.ports.state.send(st) {
                self.rtt.sent(self.seq, now_ns);
                self.stats.states_published += 1;
                if self.first_state_ns == 0 {
                    self.first_state_ns = now_ns;
                }
            } else {
                self.stats.publish_failures += 1;
            }
        }
        let p = task.path.eval(point.gamma);
        let (v, a) = (point.gamma_dot, point.gamma_ddot);
        let (last_own_stop, (wd, up)) = match &self.stage {
            Stage::Running(core) => (
                core.last_own_stop,
                (core.watchdog_stops, core.unplanned_stops),
            ),
            _ => (None, (0, 0)),
        };
        self.stats.watchdog_stops = self.own_stops_done.0 + wd;
        self.stats.unplanned_stops = self.own_stops_done.1 + up;
        self.stats.ticks += 1;
        let sp = Setpoint {
            dof: task.dof,
            q: p.q,
            qd: core::array::from_fn(|i| p.dq[i] * v),
            qdd: core::array::from_fn(|i| p.dq[i] * a + p.ddq[i] * v * v),
            gamma: point.gamma,
            gamma_dot: v,
            gamma_ddot: a,
            phase,
            stop_engaged,
            finished: self.finished,
            path_id: id,
            own_stops: self.stats.watchdog_stops + self.stats.unplanned_stops,
            last_own_stop,
            last_command: self.last_cmd,
        };
        self.last_setpoint = Some(sp);
        sp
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
