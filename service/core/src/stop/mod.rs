//! The path-consistent stop: joint states along a stop plan, verification
//! of a candidate stop time at every controller setpoint, and the search
//! for the minimum verified stop time. The paper's SQP baseline and the
//! robust time-optimal reference are offline tools in `ssm_lab`.

mod between;
mod bracket;
mod brake_search;
mod joint_state;
mod search;
mod state_box;
mod verify;
pub mod work;
pub use brake_search::{
    BACK_OFF, BrakeCapacity, CAPACITY_EVALUATIONS, MAX_BRAKE_VERIFICATIONS, brake_capacity,
    min_brake,
};
pub use search::{SearchConfig, SearchOutcome, StopTimeError, min_stop_time};

/// The stop of `law` with the shortest verified stop time from `start` at
/// `t_star`: [`min_brake`] or the quintic's [`min_stop_time`].
#[allow(clippy::too_many_arguments)]
pub fn shortest_stop(
    model: &crate::model::RobotModel,
    ws: &mut VerifyWorkspace,
    path: &ssm_shm_types::JointPath,
    t_star: f64,
    start: &ssm_shm_types::TimingPoint,
    t_prev: f64,
    t_ref: f64,
    vcfg: &VerifyConfig,
    cfg: &SearchConfig,
) -> SearchOutcome {
    match cfg.law {
        ssm_shm_types::StopLaw::Brake => {
            min_brake(model, ws, path, t_star, start, t_ref, vcfg, cfg)
        }
        ssm_shm_types::StopLaw::Quintic => {
            min_stop_time(model, ws, path, t_star, start, t_prev, t_ref, vcfg, cfg)
        }
    }
}

pub use between::{BetweenWorkspace, Curvature, GEOMETRY_CHUNKS, Margins, curvature};
pub use bracket::jerk_lower_bound;
pub use joint_state::{JointState, joint_state};
pub use state_box::{StateBox, path_box, path_slopes, stop_state_box, timing_box};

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
