//! One supervisory safety check: a pure, deterministic, allocation-free
//! function of the model, the settings and the newest inputs, shared by
//! the daemon, the simulator and the tests.
//!
//! At the check time `t0`, with the reaction time `t_r` and `t* = t0 + t_r`,
//! each robot capsule `k` (radius `r_v,k`) gets the zone radius
//! (`docs/method.md` §1)
//!
//! ```text
//! r_SZ,k = r_v,k + S_r,k + S_s,k + S_h + ξ
//! S_r,k  = ∫ v_k dt over [min(t_state, t0), t*] on the published law
//! S_s,k  = ∫ v_k dt over [t*, t* + t_s] on the verified stop plan
//! S_h    = v_h · (age + t_r + t_s),  age = t0 − the human sample's stamp
//! v_k    = max(|ȧ_e · δ_k|, |ḃ_e · δ_k|)   (capsule end speeds along δ_k)
//! ```
//!
//! with `δ_k` the unit vector from robot capsule `k` to its closest human
//! capsule and `t_s` the minimum verified stop time ([`crate::stop`]). The
//! decision: **stop** (with the verified plan) if the robot moves and some
//! human capsule `j` comes closer than `r_SZ,k + r_h,j`
//! (`d(robot_k, human_j) < r_SZ,k + r_h,j`), else **continue**; any input
//! that fails validation is a stop without a plan (the controller stops on
//! its own with `t_wc`).
//!
//! ```
//! use ssm_core::check::{check, CheckInputs, CheckWorkspace};
//! use ssm_core::{config::ServiceConfig, RobotModel};
//! use ssm_shm_types::{Action, Reason};
//!
//! let model = RobotModel::panda().unwrap();
//! let cfg = ServiceConfig::default();
//! let mut ws = CheckWorkspace::new(&cfg);
//! // No input at all: a stop, never silence.
//! let cmd = check(&model, &cfg, &mut ws, &CheckInputs { now_ns: 1_000_000, robot: None, path: None, human: None });
//! assert_eq!(cmd.action, Action::Stop as u32);
//! assert_eq!(cmd.reason, Reason::StaleInput as u32);
//! ```

mod inputs;
mod own_stop;
mod path_limits;
mod run;

pub use inputs::{
    AcceptedRobot, Check, CheckInputs, CommandedStops, Executing, History, InputError,
    STOP_PLAN_MEMORY, Source, Validated, order, validate_inputs,
};
pub use own_stop::{OWN_STOP_REFINEMENTS, OWN_STOP_SCAN};
pub use path_limits::{
    PathLimit, PathLimitKind, path_limit_violation, range_violation, speed_violation,
};
pub use run::{
    CheckReport, CheckWorkspace, JOINTS_STILL, PathLimitCache, ZoneMotion, check, min_clearance,
};

/// Nanoseconds of the monotonic clock to seconds.
#[inline]
pub fn ns_to_s(ns: u64) -> f64 {
    ns as f64 * 1e-9
}
