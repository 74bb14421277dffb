//! Verification of a stop plan: the robust torque enclosure (and,
//! optionally, joint jerk and torque rate) at every setpoint the
//! controller will execute during the stop, plus its start and its end.
//!
//! The controller runs on a fixed grid `t_ref + k·dt` (its state samples
//! give `t_ref`); the setpoints of a stop starting at `t*` with duration
//! `T` are the grid times in `(t*, t* + T)`, to which the start `t*` and the
//! end `t* + T` (at rest, where the static Coulomb band applies) are added.
//!
//! * Torque: `max(|τ_lo,i|, |τ_hi,i|) ≤ τ_max,i` with the service's robust
//!   enclosure ([`robust_torque_bounds`]).
//! * Jerk (option): `|q⃛_i| ≤ jerk_max,i` from the analytic stop law.
//! * Torque rate (option): between consecutive setpoints, for every
//!   parameter set of the barycentric box, `|Δτ_i| / dt ≤ τ̇_max,i`,
//!   bounded exactly over that box as `|ΔY·mid| + |ΔY|·rad` plus the
//!   viscous term `β_v,max |Δq̇_i|`. The Coulomb term is left out: its
//!   change at the final standstill is set by static friction, not by the
//!   drive.

use super::joint_state::joint_state;
use crate::dynamics::{
    DynamicsWorkspace, Regressor, body_motion, regressor, robust_bounds_from_regressor,
};
use crate::model::{NUM_BARY, NUM_BODIES, RobotModel};
use ssm_shm_types::{DOF, JointPath, StopPlan, TimingPoint};

/// Which limit a violation concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Joint torque.
    Torque,
    /// Joint jerk.
    Jerk,
    /// Joint torque rate.
    TorqueRate,
}

/// The first limit found exceeded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Time of the setpoint, s.
    pub t: f64,
    /// Joint (0-based).
    pub joint: usize,
    /// Which limit.
    pub limit: Limit,
    /// Value ÷ limit (> 1).
    pub ratio: f64,
}

/// What to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyConfig {
    /// Controller period, s (1 ms at 1 kHz).
    pub dt: f64,
    /// Also check joint jerk limits.
    pub check_jerk: bool,
    /// Also check torque-rate limits.
    pub check_torque_rate: bool,
}

/// Result of verifying one plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Every checked limit holds at every setpoint.
    pub feasible: bool,
    /// Per joint: largest robust torque ÷ torque limit over the setpoints
    /// checked (all of them unless the check stopped early).
    pub torque_util: [f64; DOF],
    /// Largest ratio over all checked limits and joints.
    pub utilization: f64,
    /// Setpoints checked.
    pub setpoints: u32,
    /// The first violation, if any.
    pub violation: Option<Violation>,
}

/// Buffers of the verification.
#[derive(Debug, Clone, Default)]
pub struct VerifyWorkspace {
    /// Dynamics buffers.
    pub dynamics: DynamicsWorkspace,
    prev_y: Regressor,
    prev_qd: [f64; DOF],
}

impl VerifyWorkspace {
    /// Fresh buffers.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Robust torque ÷ torque limit per joint at one point of a stop, and the
/// joint state there.
#[inline]
pub fn torque_utilization(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    tp: &TimingPoint,
) -> [f64; DOF] {
    let s = joint_state(path, tp);
    body_motion(model, &s.q, &s.qd, &s.qdd, &mut ws.motion);
    regressor(&ws.motion, &mut ws.regressor);
    let b = robust_bounds_from_regressor(model, &ws.regressor, &s.qd);
    core::array::from_fn(|i| b[i].lo.abs().max(b[i].hi.abs()) / model.limits.tau_max[i])
}

fn rate_bound(model: &RobotModel, y: &Regressor, prev: &Regressor, dqd: &[f64; DOF]) -> [f64; DOF] {
    let bb = &model.bary;
    core::array::from_fn(|i| {
        let (mut c, mut r) = (0.0, 0.0);
        for j in i..NUM_BODIES {
            for k in 0..NUM_BARY {
                let d = y.y[i][j][k] - prev.y[i][j][k];
                c += d * bb.mid[j][k];
                r += d.abs() * bb.rad[j][k];
            }
        }
        c.abs() + r + model.uncertainty.friction[i].viscous.mag() * dqd[i].abs()
    })
}

/// Verify `plan` on `path` for a controller whose grid passes through
/// `t_ref`. With `early_exit` the check stops at the first violation.
pub fn verify_stop(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    path: &JointPath,
    plan: &StopPlan,
    t_ref: f64,
    cfg: &VerifyConfig,
    early_exit: bool,
) -> Verification {
    let mut out = Verification {
        feasible: true,
        torque_util: [0.0; DOF],
        utilization: 0.0,
        setpoints: 0,
        violation: None,
    };
    let (t0, t_end) = (plan.t_star, plan.t_star + plan.t_s);
    let dt = cfg.dt;
    if !(dt > 0.0) || !(plan.t_s > 0.0) || !t0.is_finite() || !t_ref.is_finite() {
        out.feasible = false;
        out.utilization = f64::INFINITY;
        return out;
    }
    // First grid index strictly after t*.
    let mut k = ((t0 - t_ref) / dt).floor() as i64 + 1;
    let mut t = t0;
    let mut first = true;
    loop {
        let tp = plan.eval(t);
        let s = joint_state(path, &tp);
        let dws = &mut ws.dynamics;
        body_motion(model, &s.q, &s.qd, &s.qdd, &mut dws.motion);
        regressor(&dws.motion, &mut dws.regressor);
        let b = robust_bounds_from_regressor(model, &dws.regressor, &s.qd);
        out.setpoints += 1;
        let note = |ratio: f64, joint: usize, limit: Limit, out: &mut Verification| {
            out.utilization = out.utilization.max(ratio);
            if !(ratio <= 1.0) {
                out.feasible = false;
                if out.violation.is_none() {
                    out.violation = Some(Violation {
                        t,
                        joint,
                        limit,
                        ratio,
                    });
                }
            }
        };
        for i in 0..DOF {
            let u = b[i].lo.abs().max(b[i].hi.abs()) / model.limits.tau_max[i];
            out.torque_util[i] = out.torque_util[i].max(u);
            note(u, i, Limit::Torque, &mut out);
            if cfg.check_jerk {
                note(
                    s.qddd[i].abs() / model.limits.jerk_max[i],
                    i,
                    Limit::Jerk,
                    &mut out,
                );
            }
        }
        if cfg.check_torque_rate {
            if !first {
                let dqd: [f64; DOF] = core::array::from_fn(|i| s.qd[i] - ws.prev_qd[i]);
                let r = rate_bound(model, &dws.regressor, &ws.prev_y, &dqd);
                for i in 0..DOF {
                    note(
                        r[i] / dt / model.limits.tau_rate_max[i],
                        i,
                        Limit::TorqueRate,
                        &mut out,
                    );
                }
            }
            ws.prev_y = dws.regressor;
            ws.prev_qd = s.qd;
        }
        first = false;
        if early_exit && !out.feasible {
            return out;
        }
        if t >= t_end {
            break;
        }
        let next = t_ref + k as f64 * dt;
        k += 1;
        t = if next < t_end { next } else { t_end };
    }
    out
}
