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

/// Which limits a stop is verified against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitSet {
    /// Joint position range, speed, acceleration and jerk, and the robust
    /// torque: a stop the robot's motion interface accepts (the default).
    All,
    /// The robust torque only: the method as published.
    Torque,
}

impl LimitSet {
    /// From its name (`"all"`, `"torque"`).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "all" => Some(LimitSet::All),
            "torque" => Some(LimitSet::Torque),
            _ => None,
        }
    }

    /// The name in the settings file and reports.
    pub fn name(self) -> &'static str {
        match self {
            LimitSet::All => "all",
            LimitSet::Torque => "torque",
        }
    }
}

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
    /// Where in the stop (`u = (t − t*)/t_s`) the last verification found
    /// its largest torque utilisation: the next one looks there first.
    pub hot_u: f64,
}

impl VerifyWorkspace {
    /// Fresh buffers.
    pub fn new() -> Self {
        Self {
            hot_u: f64::NAN,
            ..Self::default()
        }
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

/// Points of a stop: index 0 is `t*`, `1..=m` the grid times strictly
/// inside the stop, `m + 1` its end.
#[derive(Clone, Copy)]
struct Points {
    t0: f64,
    t_end: f64,
    first_grid: f64,
    dt: f64,
    m: usize,
}

impl Points {
    fn new(plan: &StopPlan, t_ref: f64, dt: f64) -> Self {
        let (t0, t_end) = (plan.t_star, plan.t_star + plan.t_s);
        let k0 = ((t0 - t_ref) / dt).floor() + 1.0;
        let first_grid = t_ref + k0 * dt;
        let span = t_end - first_grid;
        let m = if span > 0.0 {
            (span / dt).ceil() as usize
        } else {
            0
        };
        // Grid times are first_grid + (k − 1)·dt for k in 1..=m, all < t_end.
        let m = if m > 0 && first_grid + (m - 1) as f64 * dt >= t_end {
            m - 1
        } else {
            m
        };
        Self {
            t0,
            t_end,
            first_grid,
            dt,
            m,
        }
    }
    fn count(&self) -> usize {
        self.m + 2
    }
    fn time(&self, k: usize) -> f64 {
        if k == 0 {
            self.t0
        } else if k > self.m {
            self.t_end
        } else {
            self.first_grid + (k - 1) as f64 * self.dt
        }
    }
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
    let dt = cfg.dt;
    let valid = dt > 0.0
        && plan.t_s > 0.0
        && plan.t_star.is_finite()
        && t_ref.is_finite()
        && plan.t_s < 1e3;
    if !valid {
        out.feasible = false;
        out.utilization = f64::INFINITY;
        return out;
    }
    let pts = Points::new(plan, t_ref, dt);
    let n = pts.count();
    // Visit order. Sequential for the torque-rate check (it needs
    // consecutive points) or without early exit. Otherwise outward from
    // the point nearest `hot_u` (where the neighbouring candidate peaked),
    // so that a barely infeasible candidate fails within a few points.
    let ordered = early_exit && !cfg.check_torque_rate;
    let hot = if ordered && ws.hot_u.is_finite() {
        ((ws.hot_u.clamp(0.0, 1.0) * (n - 1) as f64).round() as usize).min(n - 1)
    } else {
        0
    };
    let order = |m: usize| -> usize {
        // m-th index of the sequence hot, hot+1, hot−1, hot+2, …, clipped to 0..n.
        if !ordered {
            return m;
        }
        let below = hot;
        let above = n - 1 - hot;
        let both = 2 * below.min(above);
        if m == 0 {
            hot
        } else if m <= both {
            let r = m.div_ceil(2);
            if m % 2 == 1 { hot + r } else { hot - r }
        } else if above > below {
            hot + (m - below)
        } else {
            hot - (m - above)
        }
    };
    let mut prev_t = f64::NAN;
    let (mut best, mut best_u) = (f64::NEG_INFINITY, f64::NAN);
    for m in 0..n {
        let t = pts.time(order(m));
        let tp = plan.eval(t);
        let s = joint_state(path, &tp);
        let dws = &mut ws.dynamics;
        body_motion(model, &s.q, &s.qd, &s.qdd, &mut dws.motion);
        regressor(&dws.motion, &mut dws.regressor);
        let b = robust_bounds_from_regressor(model, &dws.regressor, &s.qd);
        out.setpoints += 1;
        let note = |ratio: f64, joint: usize, limit: Limit, out: &mut Verification| {
            out.utilization = out.utilization.max(ratio);
            if ratio.is_nan() || ratio > 1.0 {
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
            if u > best {
                best = u;
                best_u = (t - plan.t_star) / plan.t_s;
            }
            note(u, i, Limit::Torque, &mut out);
            if cfg.limits == LimitSet::All {
                note(
                    s.qddd[i].abs() / model.limits.jerk_max[i],
                    i,
                    Limit::Jerk,
                    &mut out,
                );
            }
        }
        if cfg.check_torque_rate {
            if prev_t.is_finite() {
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
            prev_t = t;
        }
        if early_exit && !out.feasible {
            break;
        }
    }
    ws.hot_u = best_u;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ssm_shm_types::TimingLaw;

    #[test]
    fn coarse_to_fine_order_visits_every_point_once() {
        let model = RobotModel::panda().unwrap();
        let w = [
            [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
            [0.8, 0.2, -0.5, -1.2, 0.4, 2.0, -0.3],
        ];
        let path = JointPath::rest_to_rest(&w).unwrap();
        let law = TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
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
            assert_eq!(seq.setpoints as usize, inside + 2, "{t_star} {t_s}");
            if seq.feasible {
                assert_eq!(ord.setpoints, seq.setpoints);
                assert_eq!(ord.torque_util, seq.torque_util);
            } else {
                assert!(!ord.feasible && ord.setpoints <= seq.setpoints);
            }
        }
    }
}
