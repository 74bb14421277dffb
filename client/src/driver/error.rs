//! Why a call of the driver failed.

use super::{MAX_WAYPOINTS, START_TOLERANCE};
use crate::ports::PortError;
use iceoryx2::node::NodeCreationFailure;
use ssm_shm_types::{MAX_DOF, PathError};

/// Why a call failed. Plain data (no allocation): the C API writes its
/// message into a fixed buffer. On any error of
/// [`Driver::tick`](super::Driver::tick) the driver did not advance and
/// published nothing.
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
    /// [`Driver::tick`](super::Driver::tick) before any
    /// [`Driver::set_task`](super::Driver::set_task).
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

/// Why [`Driver::open`](super::Driver::open) failed.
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
