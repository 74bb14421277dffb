//! The offline simulator: the reference experiments of the method
//! (docs/method.md §6) in closed loop around the very same [`check`] the
//! daemon runs.
//!
//! [`check`]: ssm_core::check::check

mod closed_loop;
mod evaluate;
pub mod experiments;

pub use closed_loop::{
    Phase, PhaseTimes, RAMP_CANDIDATES, RAMP_KINEMATIC_SHARE, RESTART_LEAD, Sample, SimOptions,
    SimResult, choose_restart, restart_for, simulate,
};
pub use evaluate::{TorqueEvaluation, evaluate_torques};

#[cfg(test)]
mod tests;
