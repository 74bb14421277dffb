//! One supervisory safety check: a pure, deterministic, allocation-free
//! function of the model, the settings and the newest inputs, shared by
//! the daemon, the simulator and the tests.
//!
//! ```
//! use ssm_core::cycle::{cycle, CycleInputs, CycleWorkspace};
//! use ssm_core::{config::ServiceConfig, RobotModel};
//! use ssm_shm_types::{Action, Reason};
//!
//! let model = RobotModel::panda().unwrap();
//! let cfg = ServiceConfig::default();
//! let mut ws = CycleWorkspace::new(&cfg);
//! // No input at all: a stop, never silence.
//! let cmd = cycle(&model, &cfg, &mut ws, &CycleInputs { now_ns: 1_000_000, robot: None, path: None, human: None });
//! assert_eq!(cmd.action, Action::Stop as u32);
//! assert_eq!(cmd.reason, Reason::StaleInput as u32);
//! ```

mod check;
mod inputs;

pub use check::{CycleReport, CycleWorkspace, cycle};
pub use inputs::{
    AcceptedRobot, Check, CommandedStops, CycleInputs, History, InputError, OWN_STOP_REFINEMENTS,
    OWN_STOP_SCAN, STOP_PLAN_MEMORY, Source, Validated, order, validate_inputs,
};

/// Nanoseconds of the monotonic clock to seconds.
#[inline]
pub fn ns_to_s(ns: u64) -> f64 {
    ns as f64 * 1e-9
}
