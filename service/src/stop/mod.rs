//! The path-consistent stop: joint states along a stop plan, verification
//! of a candidate stop time at every controller setpoint, the search for
//! the minimum verified stop time, the paper's SQP as a baseline, and the
//! robust time-optimal stop as the physical reference.

mod joint_state;
pub mod sqp;
mod search;
pub mod time_optimal;
mod verify;

pub use joint_state::{joint_state, JointState};

pub use verify::{torque_utilization, verify_stop, Limit, Verification, VerifyConfig, VerifyWorkspace, Violation};
