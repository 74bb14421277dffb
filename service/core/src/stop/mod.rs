//! The path-consistent stop: joint states along a stop plan, verification
//! of a candidate stop time at every controller setpoint, and the search
//! for the minimum verified stop time. The paper's SQP baseline and the
//! robust time-optimal reference are offline tools in `ssm_lab`.

mod between;
mod bracket;
mod joint_state;
mod search;
mod state_box;
mod verify;
pub use search::{SearchConfig, SearchOutcome, StopTimeError, min_stop_time};

pub use between::{BetweenWorkspace, Curvature, GEOMETRY_CHUNKS, Margins, curvature};
pub use bracket::jerk_lower_bound;
pub use joint_state::{JointState, joint_state};
pub use state_box::{StateBox, path_box, stop_state_box, timing_box};

pub use verify::{
    Limit, LimitSet, Verification, VerifyConfig, VerifyWorkspace, Violation, torque_utilization,
    verify_stop,
};

/// The test leg of the stop and zone tests: one rest-to-rest quintic from
/// a bent Panda pose, timed over 2 s, then at rest by 2.05 s.
#[cfg(test)]
pub(crate) fn test_leg() -> (ssm_shm_types::JointPath, ssm_shm_types::TimingLaw) {
    let w = [
        [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
        [0.8, 0.2, -0.5, -1.2, 0.4, 2.0, -0.3],
    ];
    (
        ssm_shm_types::JointPath::rest_to_rest(&w).unwrap(),
        ssm_shm_types::TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap(),
    )
}
