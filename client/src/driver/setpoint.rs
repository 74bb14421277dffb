//! What a tick returns ([`Setpoint`], [`Phase`], [`CommandSummary`]) and
//! the counters since open ([`DriverStats`]).

use crate::controller::{self, OwnStop};
use ssm_shm_types::MAX_DOF;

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

impl DriverStats {
    /// The counters at open: all zero, no task time, no round trip.
    pub(super) fn at_open() -> Self {
        Self {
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
        }
    }
}
