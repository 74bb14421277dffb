//! The torque-rate pass (an option): between consecutive setpoints, for
//! every parameter set of the barycentric box, `|Δτ_i| / dt ≤ τ̇_max,i`,
//! bounded exactly over that box as `|ΔY·mid| + |ΔY|·rad` plus the viscous
//! term `β_v,max |Δq̇_i|`.

use super::candidate::Candidate;
use super::points::Points;
use super::report::{Limit, Verification};
use crate::dynamics::{DynamicsWorkspace, Regressor, body_motion, regressor};
use crate::model::{NUM_BARY, RobotModel};
use crate::stop::joint_state::joint_state;
use crate::stop::work;
use ssm_shm_types::MAX_DOF;

/// What the pass keeps from one setpoint to the next.
#[derive(Debug, Clone, Default)]
pub(super) struct RateMemory {
    /// The regressor at the previous setpoint.
    prev_y: Regressor,
    /// The joint speeds there.
    prev_qd: [f64; MAX_DOF],
}

/// Verify the torque-rate limits of `c` between the setpoints `pts` (if
/// the budget allows the pass).
pub(super) fn verify_torque_rate(
    c: &Candidate<'_>,
    pts: &Points,
    dws: &mut DynamicsWorkspace,
    mem: &mut RateMemory,
    out: &mut Verification,
) {
    let (model, path, plan) = (c.model, c.path, c.plan);
    if !out.charge(
        c.budget,
        (pts.intervals() as u32 + 1).saturating_mul(work::RATE),
        plan.t_star,
    ) {
        return;
    }
    for k in 0..=pts.intervals() {
        let t = pts.setpoint(k);
        let s = joint_state(path, &plan.eval(t));
        body_motion(model, &s.q, &s.qd, &s.qdd, &mut dws.motion);
        regressor(&dws.motion, &mut dws.regressor);
        if k > 0 {
            let dqd: [f64; MAX_DOF] = core::array::from_fn(|i| s.qd[i] - mem.prev_qd[i]);
            let r = rate_bound(model, &dws.regressor, &mem.prev_y, &dqd);
            for i in 0..model.dof {
                let ok = out.note(
                    r[i] / c.dt / model.limits.tau_rate_max[i],
                    i,
                    Limit::TorqueRate,
                    t,
                );
                if !ok && c.early_exit {
                    return;
                }
            }
        }
        mem.prev_y = dws.regressor;
        mem.prev_qd = s.qd;
    }
}

/// Per joint: the bound on `|Δτ_i|` between the setpoints of regressors
/// `prev` and `y` (speed change `dqd`), over the whole box.
fn rate_bound(
    model: &RobotModel,
    y: &Regressor,
    prev: &Regressor,
    dqd: &[f64; MAX_DOF],
) -> [f64; MAX_DOF] {
    let bb = &model.bary;
    core::array::from_fn(|i| {
        if i >= model.dof {
            return 0.0;
        }
        let (mut c, mut r) = (0.0, 0.0);
        for j in i..=model.dof {
            for k in 0..NUM_BARY {
                let d = y.y[i][j][k] - prev.y[i][j][k];
                c += d * bb.mid[j][k];
                r += d.abs() * bb.rad[j][k];
            }
        }
        c.abs() + r + model.uncertainty.friction[i].viscous.mag() * dqd[i].abs()
    })
}
