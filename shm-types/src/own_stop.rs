//! The controller's own stop and the state a stop plan puts the robot in:
//! pure functions the controller executes (`ssm_client`'s
//! `ControllerCore`) and the service expects of a stopping robot (input
//! validation in `ssm_core::check`), so both sides compute them
//! identically.

use crate::{StopPlan, TimingLaw, TimingPoint};

/// The stop a controller takes on its own at `t` on `law`: from the
/// law's state at `t`, `t_wc` long, or shorter where that would reverse
/// or run past the end of the path ([`StopPlan::longest_time`]). The
/// service recognises a robot state on such a stop (contract:
/// `docs/contract.md`).
pub fn own_stop_plan(law: &TimingLaw, t: f64, t_wc: f64) -> StopPlan {
    let s = law.eval(t);
    let t_s = StopPlan::longest_time(s.gamma, s.gamma_dot, s.gamma_ddot, t_wc);
    StopPlan::new(t, s.gamma, s.gamma_dot, s.gamma_ddot, t_s)
}

/// The timing state a stop `plan` puts the robot in at `t`: the plan's,
/// except that a stop reaching the end of the path rests there (`γ = 1`,
/// at rest). What the controller executes while stopping, and what the
/// service expects of a stopping robot.
pub fn stop_point(plan: &StopPlan, t: f64) -> TimingPoint {
    match plan.eval(t) {
        p if p.gamma >= 1.0 => TimingPoint {
            gamma: 1.0,
            ..Default::default()
        },
        p => p,
    }
}
