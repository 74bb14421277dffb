//! The minimum verified stop time (docs/method.md §4): our search.
//!
//! Objective `w0·T + w1·|T − T_prev|` over the stop times whose quintic
//! stop passes [`verify_stop`] at every controller setpoint. For
//! `w1 ≥ w0` the objective does not decrease below `T_prev`, so a
//! feasible `T_prev` is optimal; otherwise the optimum is the smallest
//! feasible `T`. The search is a safeguarded secant on a model of the
//! torque utilisation per joint, `ρ_i(T) ≈ A_i + B_i / T` (gravity and
//! friction do not depend on `T`; the braking torque scales with the
//! deceleration, `∝ 1/T`): `A_i` starts as the static utilisation at the
//! start point and is refitted from the two latest verifications; the
//! next candidate is where the model reaches `target`, kept strictly
//! inside the bracket `(largest infeasible, smallest feasible)` (else
//! bisection), on a grid of `resolution`. It stops when the bracket is one
//! resolution wide or after `max_verifications`.
//!
//! Only a verified `T` is ever returned as verified; if none is found the
//! configured worst case `t_wc` is returned with the reason.

use super::bracket::{jerk_lower_bound, kinematic_lower_bound};
use super::verify::{
    Limit, LimitSet, VerifyConfig, VerifyWorkspace, torque_utilization, verify_stop,
};
use super::work;
use crate::model::RobotModel;
use ssm_shm_types::{JointPath, MAX_DOF, StopLaw, StopPlan, TimingPoint};

/// Search settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchConfig {
    /// Weight of the stop time.
    pub w0: f64,
    /// Weight of the change from the previous stop time.
    pub w1: f64,
    /// Shortest stop time considered, s.
    pub t_min: f64,
    /// Worst-case stop time, the fallback, s.
    pub t_wc: f64,
    /// Verifications allowed per search.
    pub max_verifications: u32,
    /// Work allowed per search, in robust torque evaluations (the work
    /// budget that bounds a check's time; the other passes of a
    /// verification count by their cost, [`crate::stop::work`]): when it
    /// runs out, the best plan verified so far is the answer, else none
    /// ([`StopTimeError::Budget`]).
    pub work_budget: u32,
    /// Grid of candidate stop times, s (at least).
    pub resolution: f64,
    /// Grid relative to the previous stop time: the grid step is
    /// `max(resolution, relative_resolution · T_prev)`.
    pub relative_resolution: f64,
    /// Utilisation the predictor aims at (just below 1); for the brake,
    /// the share of each limit its closed-form capacity uses.
    pub target: f64,
    /// The stop law.
    pub law: StopLaw,
}

/// Why no verified stop time was returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopTimeError {
    /// No candidate up to the upper bound verified within the budget of
    /// verifications.
    NoneVerified,
    /// The worst-case stop time itself was checked and is not feasible.
    WorstCaseInfeasible,
    /// Every stop would reverse along the path (the robot decelerates to
    /// rest by itself).
    ReversalBound,
    /// The robot is at the end of the path.
    PathEnd,
    /// The work budget (`work_budget`) ran out before any candidate
    /// verified.
    Budget,
}

/// Result of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOutcome {
    /// The stop time to command, s.
    pub t_s: f64,
    /// The plan: verified if [`Self::verified`], else the longest quintic
    /// that neither reverses nor leaves the path (with `t_wc`).
    pub plan: StopPlan,
    /// `t_s` passed verification.
    pub verified: bool,
    /// Why the fallback was used.
    pub fallback: Option<StopTimeError>,
    /// Verifications run.
    pub verifications: u32,
    /// Robust torque evaluations made in all.
    pub setpoints: u32,
    /// Work done in all (every pass), in sub-units of
    /// [`crate::stop::work`].
    pub work: u32,
    /// Utilisation of the returned plan (if verified).
    pub utilization: f64,
    /// The closed-form lower bound from the jerk limits, s (0 if none or
    /// not checked).
    pub jerk_bound: f64,
}

#[derive(Clone, Copy)]
struct Obs {
    t: f64,
    rho: [f64; MAX_DOF],
}

fn predict(obs: &[Option<Obs>; 2], a_static: &[f64; MAX_DOF], target: f64) -> f64 {
    let mut t_hat: f64 = 0.0;
    let Some(a) = obs[0] else {
        return f64::NAN;
    };
    for i in 0..MAX_DOF {
        let (mut aa, mut bb) = (a_static[i], (a.rho[i] - a_static[i]).max(0.0) * a.t);
        if let Some(b) = obs[1] {
            let dx = 1.0 / a.t - 1.0 / b.t;
            if dx.abs() > 1e-12 {
                let slope = (a.rho[i] - b.rho[i]) / dx;
                if slope > 0.0 {
                    bb = slope;
                    aa = a.rho[i] - slope / a.t;
                }
            }
        }
        if bb <= 0.0 {
            continue;
        }
        let ti = if target > aa {
            bb / (target - aa)
        } else {
            f64::INFINITY
        };
        t_hat = t_hat.max(ti);
    }
    t_hat
}

/// The minimum verified stop time for a stop starting at `t_star` in the
/// timing state `start`, on `path`, for a controller grid through `t_ref`.
#[allow(clippy::too_many_arguments)]
pub fn min_stop_time(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    path: &JointPath,
    t_star: f64,
    start: &TimingPoint,
    t_prev: f64,
    t_ref: f64,
    vcfg: &VerifyConfig,
    cfg: &SearchConfig,
) -> SearchOutcome {
    let (v0, a0) = (start.gamma_dot, start.gamma_ddot);
    let plan = |t: f64| StopPlan::new(t_star, start.gamma, v0, a0, t);
    let res = cfg
        .resolution
        .max(cfg.relative_resolution * t_prev)
        .max(1e-6);
    // The longest stop that neither reverses nor leaves the path (the
    // fallback, and what the controller does on its own with t_wc).
    let t_rev = StopPlan::max_no_reversal_time(v0, a0);
    let t_path = StopPlan::max_time_on_path(start.gamma, v0, a0);
    let t_up = cfg.t_wc.min(t_rev).min(t_path);
    let mut out = SearchOutcome {
        t_s: t_up,
        plan: plan(t_up),
        verified: false,
        fallback: Some(StopTimeError::NoneVerified),
        verifications: 0,
        setpoints: 1,
        work: work::TORQUE,
        utilization: f64::NAN,
        jerk_bound: 0.0,
    };
    if !(t_up > 0.0) {
        out.t_s = cfg.t_min;
        out.plan = plan(cfg.t_min);
        out.fallback = Some(if t_rev <= t_path {
            StopTimeError::ReversalBound
        } else {
            StopTimeError::PathEnd
        });
        return out;
    }
    // Near the end of the path (or a reversal) the bound may be below
    // t_min: then the stops up to it are the candidates.
    let t_min = cfg.t_min.min(t_up);
    let grid = |t: f64| ((t / res).ceil() * res).clamp(t_min, t_up);
    let rest = TimingPoint {
        gamma: start.gamma,
        ..Default::default()
    };
    let a_static = torque_utilization(model, &mut ws.dynamics, path, &rest);
    let mut obs: [Option<Obs>; 2] = [None, None];
    let (mut lo, mut hi): (Option<f64>, Option<f64>) = (None, None);
    let mut hi_util = f64::NAN;
    let mut t = grid(t_prev);
    // Closed form, no dynamics: every stop below the jerk bound breaks a
    // jerk limit at its first instant, so the largest grid time below it
    // is known infeasible.
    if vcfg.limits == LimitSet::All {
        let t_jerk = jerk_lower_bound(model, path, start);
        out.jerk_bound = t_jerk;
        if t_jerk > t_min {
            if t_jerk >= t_up {
                // Even the longest stop breaks a jerk limit at once.
                out.fallback = Some(StopTimeError::WorstCaseInfeasible);
                return out;
            }
            let below = ((t_jerk / res).ceil() - 1.0) * res;
            if below >= t_min {
                lo = Some(below);
            }
            t = t.max(grid(t_jerk));
        }
        // Sampled kinematics (still no dynamics): the largest stop time
        // known to break a limit at one of nine instants.
        let from = lo.map_or(t_min, |l| l + res);
        if let Some(bad) = kinematic_lower_bound(model, path, start, from, t_up, res) {
            if bad >= t_up - 0.5 * res {
                out.fallback = Some(StopTimeError::WorstCaseInfeasible);
                return out;
            }
            lo = Some(lo.map_or(bad, |l: f64| l.max(bad)));
            t = t.max(grid(bad + res));
        }
    }
    let mut prev_t = t;
    // Bracket widths after the last two verifications.
    let mut widths = [f64::INFINITY; 2];
    if cfg.w1 >= cfg.w0 {
        // Below T_prev the objective does not decrease: search upwards only.
        lo = Some(lo.map_or(t - res, |l: f64| l.max(t - res)));
        if t_prev > t_up {
            t = t_up;
        }
    }
    while out.verifications < cfg.max_verifications {
        // What is left, less the reserve and the candidate's own swept
        // distance (computed if it is the answer).
        ws.budget = work::from_units(cfg.work_budget)
            .saturating_sub(out.work)
            .saturating_sub(ws.reserve)
            .saturating_sub(work::swept(t, vcfg.dt));
        let v = verify_stop(model, ws, path, &plan(t), t_ref, vcfg, true);
        ws.budget = u32::MAX;
        out.verifications += 1;
        out.setpoints += v.setpoints;
        out.work += v.work;
        if v.violation.is_some_and(|x| x.limit == Limit::Budget) {
            // Out of work: the best verified so far, or the fallback.
            out.fallback = Some(StopTimeError::Budget);
            break;
        }
        if v.feasible {
            if hi.is_none_or(|h| t < h) {
                hi = Some(t);
                hi_util = v.utilization;
            }
            if cfg.w1 >= cfg.w0 || t <= t_min {
                break;
            }
        } else {
            if t >= t_up {
                out.fallback = Some(StopTimeError::WorstCaseInfeasible);
                break;
            }
            lo = Some(lo.map_or(t, |l: f64| l.max(t)));
        }
        obs = [
            Some(Obs {
                t,
                rho: v.joint_util,
            }),
            obs[0],
        ];
        if let (Some(l), Some(h)) = (lo, hi)
            && h - l <= res * 1.0001
        {
            break;
        }
        let lower = lo.unwrap_or(t_min - res);
        let upper = hi.unwrap_or(t_up + res);
        widths = [
            match (lo, hi) {
                (Some(l), Some(h)) => h - l,
                _ => f64::INFINITY,
            },
            widths[0],
        ];
        // The optimum moves little between checks: probe one step next to
        // the first candidate (T_prev); then follow the predictor, but
        // outside a bracket take at least twice the last step (galloping),
        // and inside one stay strictly within it (else bisect).
        let step = (t - prev_t).abs();
        let mut next = if out.verifications == 1 {
            if v.feasible { t - res } else { t + res }
        } else {
            // Secant only over well-separated points (the utilisation is
            // not smooth on the scale of the grid).
            let use_two = obs[1].is_some_and(|b| (b.t - t).abs() >= 8.0 * res);
            let o = if use_two { obs } else { [obs[0], None] };
            grid(predict(&o, &a_static, cfg.target))
        };
        match (lo, hi) {
            // Inside a bracket: bisect when the bracket did not halve over
            // the last two verifications (the model creeps).
            (Some(l), Some(h)) if widths[1].is_finite() && h - l > 0.5 * widths[1] => {
                next = grid(0.5 * (l + h));
            }
            (Some(_), Some(_)) => {}
            (_, None) if out.verifications > 1 => next = next.max(grid(t + 2.0 * step)),
            (None, Some(_)) if out.verifications > 1 => next = next.min(grid(t - 2.0 * step)),
            _ => {}
        }
        if !(next > lower + 0.5 * res && next < upper - 0.5 * res) {
            next = match (lo, hi) {
                (Some(l), Some(h)) => grid(0.5 * (l + h)),
                (_, None) => grid((1.5 * t).max(lower + res)),
                (None, Some(h)) => grid((0.7 * t).min(h - res)),
            };
        }
        prev_t = t;
        if (next - t).abs() < 0.5 * res || next <= lower || next >= upper {
            break;
        }
        t = next;
    }
    if let Some(h) = hi {
        out.t_s = h;
        out.plan = plan(h);
        out.verified = true;
        out.fallback = None;
        out.utilization = hi_util;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ssm_shm_types::TimingLaw;

    fn setup() -> (RobotModel, JointPath, TimingLaw) {
        let (path, law) = crate::stop::test_leg();
        (RobotModel::panda().unwrap(), path, law)
    }

    const VCFG: VerifyConfig = VerifyConfig {
        dt: 0.001,
        limits: crate::stop::LimitSet::Torque,
        check_torque_rate: false,
    };
    const SCFG: SearchConfig = SearchConfig {
        w0: 1.0,
        w1: 0.5,
        t_min: 0.002,
        t_wc: 0.5,
        max_verifications: 12,
        work_budget: 100_000,
        resolution: 0.0005,
        relative_resolution: 0.0,
        target: 0.98,
        law: StopLaw::Quintic,
    };

    /// Brute force: the smallest grid T that verifies.
    fn brute_force(model: &RobotModel, path: &JointPath, t_star: f64, s: &TimingPoint) -> f64 {
        let mut ws = VerifyWorkspace::new();
        let mut t = SCFG.t_min;
        while t < SCFG.t_wc {
            let p = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t);
            if verify_stop(model, &mut ws, path, &p, 0.0, &VCFG, true).feasible {
                return t;
            }
            t += SCFG.resolution;
        }
        f64::NAN
    }

    #[test]
    fn finds_the_brute_force_minimum_within_one_step_and_verifies_it() {
        let (model, path, law) = setup();
        let mut ws = VerifyWorkspace::new();
        for t_star in [0.3, 0.7, 0.9, 1.2, 1.6] {
            let s = law.eval(t_star);
            let reference = brute_force(&model, &path, t_star, &s);
            for t_prev in [0.5, 0.05, reference] {
                let sut = min_stop_time(
                    &model, &mut ws, &path, t_star, &s, t_prev, 0.0, &VCFG, &SCFG,
                );
                assert!(sut.verified, "t* {t_star}: {sut:?}");
                assert!(
                    (sut.t_s - reference).abs() <= SCFG.resolution * 1.01 + 1e-12,
                    "t* {t_star} prev {t_prev}: {} vs brute force {reference}",
                    sut.t_s
                );
                let p = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, sut.t_s);
                assert!(verify_stop(&model, &mut ws, &path, &p, 0.0, &VCFG, false).feasible);
                assert!(sut.verifications <= SCFG.max_verifications);
            }
        }
    }

    /// The work budget bounds the evaluations of a search exactly; what it
    /// returns as verified verifies with no budget; with too little work
    /// for any candidate it falls back with its reason.
    #[test]
    fn the_work_budget_bounds_the_evaluations_and_keeps_only_verified_plans() {
        let (model, path, law) = setup();
        let mut ws = VerifyWorkspace::new();
        let (mut verified, mut out_of_work) = (0, 0);
        for t_star in [0.3, 0.7, 0.9, 1.2, 1.6] {
            let s = law.eval(t_star);
            let full = min_stop_time(&model, &mut ws, &path, t_star, &s, 0.05, 0.0, &VCFG, &SCFG);
            let full_units = full.work.div_ceil(work::SCALE);
            for budget in [2, 4, 8, 16, 40, full_units] {
                let cfg = SearchConfig {
                    work_budget: budget,
                    ..SCFG
                };
                let sut = min_stop_time(&model, &mut ws, &path, t_star, &s, 0.05, 0.0, &VCFG, &cfg);
                assert!(
                    sut.work <= work::from_units(budget),
                    "{} > {budget}",
                    sut.work
                );
                assert_eq!(ws.budget, u32::MAX, "the budget is the search's only");
                if sut.verified {
                    verified += 1;
                    let p = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, sut.t_s);
                    let mut fresh = VerifyWorkspace::new();
                    assert!(verify_stop(&model, &mut fresh, &path, &p, 0.0, &VCFG, false).feasible);
                    // Less work never finds a shorter verified stop.
                    assert!(sut.t_s >= full.t_s - 1e-12);
                } else {
                    out_of_work += 1;
                    assert_eq!(sut.fallback, Some(StopTimeError::Budget));
                    assert_eq!(sut.t_s, SCFG.t_wc);
                }
                if budget == full_units {
                    assert_eq!((sut.t_s, sut.verified), (full.t_s, full.verified));
                }
            }
        }
        assert!(verified > 0 && out_of_work > 0, "{verified} {out_of_work}");
    }

    #[test]
    fn with_a_heavy_change_penalty_a_feasible_previous_time_is_kept() {
        let (model, path, law) = setup();
        let mut ws = VerifyWorkspace::new();
        let s = law.eval(0.9);
        let cfg = SearchConfig { w1: 2.0, ..SCFG };
        let sut = min_stop_time(&model, &mut ws, &path, 0.9, &s, 0.3, 0.0, &VCFG, &cfg);
        assert!(sut.verified && (sut.t_s - 0.3).abs() < 1e-12 && sut.verifications == 1);
    }

    #[test]
    fn an_impossible_budget_falls_back_to_the_worst_case_with_a_reason() {
        let (model, path, law) = setup();
        let mut ws = VerifyWorkspace::new();
        let s = law.eval(0.9);
        // Worst case far too short to be feasible.
        let cfg = SearchConfig {
            t_wc: 0.004,
            ..SCFG
        };
        let sut = min_stop_time(&model, &mut ws, &path, 0.9, &s, 0.004, 0.0, &VCFG, &cfg);
        assert!(!sut.verified);
        assert_eq!(sut.t_s, 0.004);
        assert_eq!(sut.fallback, Some(StopTimeError::WorstCaseInfeasible));
    }

    #[test]
    fn jerk_limits_make_stops_longer() {
        let (model, path, law) = setup();
        let mut ws = VerifyWorkspace::new();
        let s = law.eval(0.9);
        let torque_only = min_stop_time(&model, &mut ws, &path, 0.9, &s, 0.5, 0.0, &VCFG, &SCFG);
        let jcfg = VerifyConfig {
            limits: crate::stop::LimitSet::All,
            check_torque_rate: true,
            ..VCFG
        };
        let with_jerk = min_stop_time(&model, &mut ws, &path, 0.9, &s, 0.5, 0.0, &jcfg, &SCFG);
        assert!(torque_only.verified && with_jerk.verified);
        assert!(
            with_jerk.t_s > torque_only.t_s,
            "{} vs {}",
            with_jerk.t_s,
            torque_only.t_s
        );
    }
}
