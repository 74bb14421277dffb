//! Verification of a stop plan: every limit the robot must respect, at
//! every instant of the stop, not only at the controller's setpoints.
//!
//! The controller runs on a fixed grid `t_ref + k·dt` (its state samples
//! give `t_ref`); a stop starting at `t*` with duration `T` is cut at the
//! grid times strictly inside `(t*, t* + T)` into intervals (the first
//! from `t*`, the last to the standstill at `t* + T`), each of them
//! possibly halved [`MAX_LEVEL`](points::MAX_LEVEL) times more. At every such point:
//!
//! * kinematics (limit set [`LimitSet::All`]): position range, speed,
//!   acceleration and jerk within the model's limits;
//! * torque: `max(|τ_lo,i|, |τ_hi,i|) ≤ τ_max,i` with the service's robust
//!   enclosure (every parameter set of the model's box);
//!
//! each value widened by how far it can rise between two points `h`
//! apart, `(h²/8) sup |f̈|` ([`curvature`]: sound, second order in `h`),
//! so that the limit holds at every instant in between. Holding at every
//! instant, the kinematic limits also hold for the finite differences of
//! the setpoints (mean value theorem), which is how a motion interface
//! checks them. The points are refined (`h` halved) while a margin would
//! take more than [`MARGIN_SHARE`](points::MARGIN_SHARE) of a limit, at
//! most [`MAX_LEVEL`](points::MAX_LEVEL) times.
//!
//! * Torque rate (option): between consecutive setpoints, for every
//!   parameter set of the barycentric box, `|Δτ_i| / dt ≤ τ̇_max,i`,
//!   bounded exactly over that box as `|ΔY·mid| + |ΔY|·rad` plus the
//!   viscous term `β_v,max |Δq̇_i|`. The Coulomb term is left out: its
//!   change at the final standstill is set by static friction, not by the
//!   drive.
//!
//! A plan that would reverse along its path or end beyond it is
//! infeasible outright. The kinematic pass runs first (no dynamics), the
//! torque pass after it, visiting points outward from where the previous
//! candidate peaked, so that an infeasible candidate fails fast.
//!
//! Each pass has its room: [`kinematic`], [`torque`], [`torque_rate`]; the
//! points they visit are [`points`], what they record [`report`].

mod candidate;
mod kinematic;
mod points;
mod report;
mod torque;
mod torque_rate;

pub use report::{Limit, LimitSet, Verification, Violation};

use super::between::{BetweenWorkspace, curvature};
use super::joint_state::joint_state;
use super::work;
use crate::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use crate::model::RobotModel;
use candidate::Candidate;
use kinematic::verify_kinematic_limits;
use points::{Points, refine};
use ssm_shm_types::{JointPath, MAX_DOF, StopPlan, TimingPoint};
use torque::{torque_share, verify_torque_limits};
use torque_rate::{RateMemory, verify_torque_rate};

/// What to check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyConfig {
    /// Controller period, s (1 ms at 1 kHz).
    pub dt: f64,
    /// Which limits.
    pub limits: LimitSet,
    /// Also check torque-rate limits.
    pub check_torque_rate: bool,
}

/// Buffers of the verification.
#[derive(Debug, Clone)]
pub struct VerifyWorkspace {
    /// Dynamics buffers (point evaluations).
    pub dynamics: DynamicsWorkspace,
    /// Between-setpoint bounds (geometric bounds of the last path).
    pub between: BetweenWorkspace,
    /// The torque-rate pass's memory of the previous setpoint.
    rate: RateMemory,
    /// Where in the stop (`u = (t − t*)/t_s`) the last verification found
    /// its largest torque utilisation: the next one looks there first.
    pub hot_u: f64,
    /// Work the next verification may do, in sub-units of
    /// [`crate::stop::work`] (every pass counts): beyond it it stops, not
    /// verified ([`Limit::Budget`]). Set by the search from its work
    /// budget; unlimited for a fresh workspace.
    pub budget: u32,
    /// Work the search must leave for what follows it in the check (the
    /// swept distance of the motion before the stop), in sub-units; the
    /// check sets it, 0 otherwise.
    pub reserve: u32,
}

impl Default for VerifyWorkspace {
    fn default() -> Self {
        Self {
            dynamics: DynamicsWorkspace::default(),
            between: BetweenWorkspace::default(),
            rate: RateMemory::default(),
            hot_u: f64::NAN,
            budget: u32::MAX,
            reserve: 0,
        }
    }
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
) -> [f64; MAX_DOF] {
    let s = joint_state(path, tp);
    let b = robust_torque_bounds(model, ws, &s.q, &s.qd, &s.qdd);
    core::array::from_fn(|i| {
        if i < model.dof {
            b[i].lo.abs().max(b[i].hi.abs()) / model.limits.tau_max[i]
        } else {
            0.0
        }
    })
}

/// Verify `plan` on `path` for a controller whose grid passes through
/// `t_ref`. With `early_exit` the check stops at the first violation.
///
/// The plan's form first (`well_formed`), then the margins between
/// points and the torque points' refinement, then the passes in order:
/// kinematic limits (limit set [`LimitSet::All`]), robust torque, torque
/// rate (option).
pub fn verify_stop(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    path: &JointPath,
    plan: &StopPlan,
    t_ref: f64,
    cfg: &VerifyConfig,
    early_exit: bool,
) -> Verification {
    let mut out = Verification::new();
    let dt = cfg.dt;
    if !well_formed(&mut out, plan, t_ref, dt) {
        return out;
    }
    // The work budget: a pass that would exceed what is left is not run,
    // and the plan is then not verified.
    let budget = ws.budget;
    // Margins between points, and the refinement that keeps them small.
    // The kinematic and the torque points are refined each by their own
    // margins.
    let geometry = ws.between.missing_chunks(path, plan);
    if !out.charge(budget, geometry.saturating_mul(work::GEOMETRY), plan.t_star) {
        return out;
    }
    let curv = curvature(model, &mut ws.between, path, plan);
    let (level, margins, share) = refine(&curv, dt, |m| torque_share(model, m));
    out.level = level;
    out.margin_share = share;
    let pts = Points::new(plan, t_ref, dt, level);
    out.intervals = pts.intervals() as u32;
    let c = Candidate {
        model,
        path,
        plan,
        t_ref,
        dt,
        curv: &curv,
        budget,
        early_exit,
    };
    if cfg.limits == LimitSet::All && !verify_kinematic_limits(&c, &mut out) {
        return out;
    }
    verify_torque_limits(
        &c,
        &pts,
        &margins,
        level,
        &mut ws.dynamics,
        &mut ws.hot_u,
        &mut out,
    );
    if early_exit && !out.feasible {
        return out;
    }
    if cfg.check_torque_rate {
        verify_torque_rate(&c, &pts, &mut ws.dynamics, &mut ws.rate, &mut out);
    }
    out
}

/// The plan's form: finite, of a positive duration below 1000 s (else not
/// verified, utilisation infinite), not reversing along its path and not
/// ending beyond it (else infeasible outright). False if not well formed.
fn well_formed(out: &mut Verification, plan: &StopPlan, t_ref: f64, dt: f64) -> bool {
    let valid = dt > 0.0
        && plan.t_s > 0.0
        && plan.t_star.is_finite()
        && plan.gamma.is_finite()
        && plan.gamma_dot.is_finite()
        && plan.gamma_ddot.is_finite()
        && t_ref.is_finite()
        && plan.t_s < 1e3;
    if !valid {
        out.feasible = false;
        out.utilization = f64::INFINITY;
        return false;
    }
    if plan.reverses() {
        out.note(f64::INFINITY, 0, Limit::Reversal, plan.t_star);
        return false;
    }
    let end = plan.eval(plan.t_star + plan.t_s).gamma;
    if !(end <= 1.0) {
        out.note(f64::INFINITY, 0, Limit::PathEnd, plan.t_star);
        return false;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_to_fine_order_visits_every_point_once() {
        let model = RobotModel::panda().unwrap();
        let (path, law) = crate::stop::test_leg();
        let mut ws = VerifyWorkspace::new();
        let cfg = VerifyConfig {
            dt: 0.001,
            limits: LimitSet::Torque,
            check_torque_rate: false,
        };
        for (t_star, t_s, t_ref) in [
            (0.9, 0.3, 0.0),
            (0.9003, 0.0517, 0.0001),
            (1.2, 0.002, 0.0),
            (0.5, 0.0005, 0.0),
        ] {
            let s = law.eval(t_star);
            let plan = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t_s);
            let seq = verify_stop(&model, &mut ws, &path, &plan, t_ref, &cfg, false);
            let ord = verify_stop(&model, &mut ws, &path, &plan, t_ref, &cfg, true);
            // Expected count: t*, the grid times strictly inside, the end.
            let inside = (1..100_000)
                .map(|k| t_ref + k as f64 * 0.001)
                .filter(|t| *t > t_star && *t < t_star + t_s)
                .count();
            assert_eq!(seq.intervals as usize, inside + 1, "{t_star} {t_s}");
            assert!(seq.setpoints >= 2 && seq.setpoints <= (seq.intervals << seq.level) + 1);
            if seq.feasible {
                assert_eq!(ord.setpoints, seq.setpoints);
                assert_eq!(ord.torque_util, seq.torque_util);
            } else {
                assert!(!ord.feasible && ord.setpoints <= seq.setpoints);
            }
        }
    }
}
