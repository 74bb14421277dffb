//! A closed-form lower bound on the stop time from the joint jerk limits,
//! before any dynamics is evaluated.
//!
//! At the start of a stop (`u = 0`) the stop law's jerk is
//! `γ⃛(t*) = −(12 v₀ + 6 a₀ T) / T²`, so joint `i`'s jerk there is
//! `q⃛_i = A_i − c_i (12 v₀ x² + 6 a₀ x)` with `x = 1/T`, `c_i = q′_i(γ*)`
//! and `A_i = q‴_i v₀³ + 3 q″_i v₀ a₀` (path derivatives at `γ*`). The jerk
//! limit `|q⃛_i| ≤ J_i` holds for no `x` above the largest root of
//! `g(x) = c_i (12 v₀ x² + 6 a₀ x) = A_i ± J_i` (the parabola leaves the
//! band `[A_i − J_i, A_i + J_i]` for good there): every stop shorter than
//! `1/x_max` violates the jerk limit at its very first instant. This is a
//! necessary condition only; the verification decides.
//!
//! [`kinematic_lower_bound`] goes further, still without dynamics: the
//! kinematic limits at a few fixed instants of the stop (`u = k/8`) are a
//! necessary condition too; a galloping search and bisection on it give a
//! stop time known to be infeasible, just below the kinematically
//! feasible ones (the acceleration limit binds most stops of a real arm).

use super::joint_state::joint_state;
use crate::model::RobotModel;
use ssm_shm_types::{JointPath, StopPlan, TimingPoint};

/// Instants of the stop (`u = k / SAMPLES`) the sampled condition checks.
const SAMPLES: usize = 8;

/// Whether the kinematic limits hold at the instants `u = k/8` of the stop
/// from `start` at `t*` (a necessary condition for feasibility).
fn kinematics_hold_at_samples(
    model: &RobotModel,
    path: &JointPath,
    start: &TimingPoint,
    t: f64,
) -> bool {
    let l = &model.limits;
    let plan = StopPlan::new(0.0, start.gamma, start.gamma_dot, start.gamma_ddot, t);
    (0..=SAMPLES).all(|k| {
        let x = joint_state(path, &plan.eval(t * k as f64 / SAMPLES as f64));
        (0..model.dof).all(|i| {
            x.q[i] >= l.q_min[i]
                && x.q[i] <= l.q_max[i]
                && x.qd[i].abs() <= l.qd_max[i]
                && x.qdd[i].abs() <= l.qdd_max[i]
                && x.qddd[i].abs() <= l.jerk_max[i]
        })
    })
}

/// The largest stop time on the grid `res` in `[t_lo, t_hi)` found to
/// break a kinematic limit at one of the instants `u = k/8` (so infeasible),
/// searched upwards from `t_lo` by doubling and then bisection; `None` if
/// `t_lo` itself passes. Costs no dynamics: about 9·7 joint states per step.
pub fn kinematic_lower_bound(
    model: &RobotModel,
    path: &JointPath,
    start: &TimingPoint,
    t_lo: f64,
    t_hi: f64,
    res: f64,
) -> Option<f64> {
    let grid = |t: f64| (t / res).ceil() * res;
    let mut bad = grid(t_lo).max(t_lo);
    if bad >= t_hi || kinematics_hold_at_samples(model, path, start, bad) {
        return None;
    }
    // Gallop: double the distance above t_lo until a stop passes.
    let mut step = res;
    let good = loop {
        let t = grid(bad + step);
        if t >= t_hi {
            break t_hi;
        }
        if kinematics_hold_at_samples(model, path, start, t) {
            break t;
        }
        bad = t;
        step *= 2.0;
    };
    // Bisect (bad fails, good passes or is the upper end).
    let mut good = good;
    while good - bad > 1.5 * res {
        let mid = grid(0.5 * (bad + good));
        if mid <= bad || mid >= good {
            break;
        }
        if kinematics_hold_at_samples(model, path, start, mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Some(bad)
}

/// The largest `x ≥ 0` with `p x² + q x = r` (`None` if there is none).
fn largest_root(p: f64, q: f64, r: f64) -> Option<f64> {
    if p == 0.0 {
        if q == 0.0 {
            return None;
        }
        let x = r / q;
        return (x >= 0.0).then_some(x);
    }
    let disc = q * q + 4.0 * p * r;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let (x1, x2) = ((-q - s) / (2.0 * p), (-q + s) / (2.0 * p));
    let x = x1.max(x2);
    (x >= 0.0).then_some(x)
}

/// Every stop from `start` on `path` shorter than the returned time breaks
/// a jerk limit at its first instant (0 when the bound says nothing).
pub fn jerk_lower_bound(model: &RobotModel, path: &JointPath, start: &TimingPoint) -> f64 {
    let (v0, a0) = (start.gamma_dot, start.gamma_ddot);
    if !(v0 > 0.0) {
        return 0.0;
    }
    let p = path.eval(start.gamma);
    let mut t_lo: f64 = 0.0;
    for i in 0..model.dof {
        let c = p.dq[i];
        let a = p.dddq[i] * v0 * v0 * v0 + 3.0 * p.ddq[i] * v0 * a0;
        let j = model.limits.jerk_max[i];
        // g(x) = 12 c v₀ x² + 6 c a₀ x; opening up: g ≤ A + J bounds x;
        // opening down: g ≥ A − J does.
        let (pp, qq) = (12.0 * c * v0, 6.0 * c * a0);
        let x_max = if pp > 0.0 {
            largest_root(pp, qq, a + j)
        } else if pp < 0.0 {
            largest_root(pp, qq, a - j)
        } else {
            None
        };
        if let Some(x) = x_max
            && x > 0.0
        {
            // Shave for rounding: the bound must never exclude a feasible T.
            t_lo = t_lo.max((1.0 - 1e-9) / x);
        }
    }
    t_lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stop::joint_state;
    use ssm_shm_types::StopPlan;

    #[test]
    fn shorter_stops_break_the_jerk_limit_at_once_and_the_bound_is_sharp() {
        let model = RobotModel::panda().unwrap();
        let (path, law) = crate::stop::test_leg();
        for t_star in [0.2, 0.5, 0.9, 1.3, 1.7] {
            let s = law.eval(t_star);
            let t_lo = jerk_lower_bound(&model, &path, &s);
            assert!(t_lo > 0.0, "{t_star}");
            let jerk_ratio = |t: f64| {
                let p = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t);
                let x = joint_state(&path, &p.eval(t_star));
                (0..model.dof)
                    .map(|i| x.qddd[i].abs() / model.limits.jerk_max[i])
                    .fold(0.0, f64::max)
            };
            // Below the bound the first instant breaks a limit; at it one
            // joint's jerk is at its limit (the bound is sharp).
            for f in [0.5, 0.9, 0.99] {
                assert!(jerk_ratio(f * t_lo) > 1.0, "{t_star}: {f}");
            }
            assert!(
                (jerk_ratio(t_lo) - 1.0).abs() < 1e-6,
                "{}",
                jerk_ratio(t_lo)
            );
        }
        let rest = TimingPoint {
            gamma: 0.3,
            ..Default::default()
        };
        assert_eq!(jerk_lower_bound(&model, &path, &rest), 0.0);
    }

    #[test]
    fn the_sampled_kinematic_bound_is_infeasible_and_one_step_below_a_pass() {
        let model = RobotModel::panda().unwrap();
        let (path, law) = crate::stop::test_leg();
        let res = 0.0005;
        for t_star in [0.3, 0.9, 1.4] {
            let s = law.eval(t_star);
            let bad = kinematic_lower_bound(&model, &path, &s, 0.002, 0.5, res).unwrap();
            assert!(!kinematics_hold_at_samples(&model, &path, &s, bad));
            assert!(
                kinematics_hold_at_samples(&model, &path, &s, bad + res),
                "{t_star}"
            );
            // The full verification agrees that the bound is infeasible.
            let plan = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, bad);
            let cfg = crate::stop::VerifyConfig {
                dt: 1e-3,
                limits: crate::stop::LimitSet::All,
                check_torque_rate: false,
            };
            let mut ws = crate::stop::VerifyWorkspace::new();
            assert!(
                !crate::stop::verify_stop(&model, &mut ws, &path, &plan, 0.0, &cfg, true).feasible
            );
        }
        // A stop that already passes at t_lo gives no bound.
        let slow = TimingPoint {
            gamma: 0.5,
            gamma_dot: 1e-4,
            ..Default::default()
        };
        assert_eq!(
            kinematic_lower_bound(&model, &path, &slow, 0.002, 0.5, res),
            None
        );
    }
}
