//! The shortest verified jerk-limited brake (docs/method.md §4.2): found
//! in closed form from bounds of what the path allows, then verified a
//! bounded number of times.
//!
//! 1. **Kinematic capacity.** Over the `γ` range the stop covers, the
//!    path's derivatives are enclosed (`P_n,i ≥ |q⁽ⁿ⁾_i(γ)|`, [`path_box`]).
//!    With `V` the brake's peak rate, `q̈ = q″γ̇² + q′γ̈` and
//!    `q⃛ = q‴γ̇³ + 3q″γ̇γ̈ + q′γ⃛` give, per joint, a deceleration and a jerk
//!    the brake may use:
//!
//!    ```text
//!    D ≤ (s·q̈_max − P₂V²) / P₁        J ≤ (s·q⃛_max − P₃V³ − 3P₂V·D) / P₁
//!    ```
//!
//!    (`s` = `target_utilization`, which leaves room for the verification's
//!    between-point margins). The range depends on the brake, so it is
//!    enlarged and the bounds recomputed until it covers the brake (at
//!    most [`RANGE_PASSES`] times). Among a few decelerations up to the
//!    bound, the one whose brake is shortest is kept (a harder
//!    deceleration leaves less jerk).
//! 2. **Torque capacity.** At fixed `γ` and `γ̇` the torque of every
//!    parameter set is affine in `γ̈`, and the enclosure's upper end is
//!    convex in it (its lower end concave), so its chord between `γ̈ = 0`
//!    and `γ̈ = −D` bounds it in between. The chord at the start `(γ*, γ̇*)`
//!    and at the brake's end `(γ_end, 0)` (four robust torque
//!    evaluations) gives the deceleration at which the enclosure reaches
//!    `s·τ_max` there.
//! 3. **Verification.** The brake of the smaller capacity is verified
//!    ([`verify_stop`]: every limit, every instant). On a failure the
//!    deceleration and jerk back off by the fixed schedule
//!    [`BACK_OFF`] (skipping ahead to a factor below `1/ratio` of the
//!    violated limit), at most [`MAX_BRAKE_VERIFICATIONS`] verifications.
//!    Only a verified brake is returned as verified.
//!
//! Steps 1 and 2 only choose the candidate: the verification alone
//! decides (the safety argument trusts it, not the bounds).

use super::search::{SearchConfig, SearchOutcome, StopTimeError};
use super::state_box::path_box;
use super::work;
use super::verify::{Limit, LimitSet, VerifyConfig, VerifyWorkspace, verify_stop};
use crate::dynamics::robust_torque_bounds;
use crate::model::RobotModel;
use crate::stop::joint_state;
use ssm_shm_types::{JointPath, MAX_DOF, StopPlan, TimingPoint};

/// Factors of the deceleration and jerk tried in turn.
pub const BACK_OFF: [f64; 4] = [1.0, 0.9, 0.75, 0.5];

/// Verifications per search at most (one per factor of [`BACK_OFF`]).
pub const MAX_BRAKE_VERIFICATIONS: u32 = BACK_OFF.len() as u32;

/// Passes of the kinematic bound over an enlarged `γ` range.
pub const RANGE_PASSES: usize = 3;

/// Decelerations (fractions of the kinematic bound) compared for the
/// shortest brake.
const DECEL_FRACTIONS: [f64; 6] = [1.0, 0.9, 0.8, 0.65, 0.5, 0.35];

/// The robust torque evaluations of the capacity step (work units).
pub const CAPACITY_EVALUATIONS: u32 = 4;

/// What the bounds allow: a deceleration and a jerk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeCapacity {
    /// Peak deceleration `D`, 1/s².
    pub decel: f64,
    /// Ramp jerk `J`, 1/s³.
    pub jerk: f64,
    /// The deceleration the kinematic bound allows (∞ under `torque`).
    pub kinematic_decel: f64,
    /// The deceleration the torque chords allow (∞ if they do not bind).
    pub torque_decel: f64,
}

/// Per joint, the kinematic bound's terms over a `γ` range: the
/// deceleration it allows, and `J(D) = (c − e·max(D, a₀⁺))/p`.
#[derive(Debug, Clone, Copy)]
struct KinBound {
    decel: f64,
    c: [f64; MAX_DOF],
    e: [f64; MAX_DOF],
    p: [f64; MAX_DOF],
    a_pos: f64,
    dof: usize,
}

impl KinBound {
    fn jerk(&self, d: f64) -> f64 {
        let mut j = f64::INFINITY;
        for i in 0..self.dof {
            if self.p[i] > 0.0 {
                j = j.min((self.c[i] - self.e[i] * d.max(self.a_pos)) / self.p[i]);
            }
        }
        j
    }
}

#[allow(clippy::too_many_arguments)]
fn kin_bound(
    model: &RobotModel,
    path: &JointPath,
    g_lo: f64,
    g_hi: f64,
    v_peak: f64,
    a_start: f64,
    share: f64,
) -> KinBound {
    let pb = path_box(path, g_lo, g_hi);
    let l = &model.limits;
    let mut out = KinBound {
        decel: f64::INFINITY,
        c: [0.0; MAX_DOF],
        e: [0.0; MAX_DOF],
        p: [0.0; MAX_DOF],
        a_pos: a_start.max(0.0),
        dof: model.dof,
    };
    let v = v_peak;
    for i in 0..model.dof {
        let (p1, p2, p3) = (pb[1][i].mag(), pb[2][i].mag(), pb[3][i].mag());
        if p1 > 0.0 {
            out.decel = out.decel.min((share * l.qdd_max[i] - p2 * v * v) / p1);
        }
        out.c[i] = share * l.jerk_max[i] - p3 * v * v * v;
        out.e[i] = 3.0 * p2 * v;
        out.p[i] = p1;
    }
    out
}

/// The brake from `start` at `t_star` with deceleration `d` and jerk `j`.
fn brake(t_star: f64, start: &TimingPoint, d: f64, j: f64) -> Option<StopPlan> {
    StopPlan::brake(
        t_star,
        start.gamma,
        start.gamma_dot.max(0.0),
        start.gamma_ddot,
        d,
        j,
    )
}

/// The brake's peak rate for jerk `j`: `v₀ + a₀⁺²/(2J)`.
fn peak_rate(start: &TimingPoint, j: f64) -> f64 {
    let a = start.gamma_ddot.max(0.0);
    start.gamma_dot.max(0.0) + a * a / (2.0 * j)
}

/// The capacity the bounds allow for a brake from `start` on `path`
/// (steps 1 and 2 of the module documentation); costs
/// [`CAPACITY_EVALUATIONS`] robust torque evaluations, plus the path
/// enclosures.
pub fn brake_capacity(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    path: &JointPath,
    start: &TimingPoint,
    vcfg: &VerifyConfig,
    cfg: &SearchConfig,
) -> BrakeCapacity {
    let v0 = start.gamma_dot.max(0.0);
    let share = cfg.target;
    let all = vcfg.limits == LimitSet::All;
    // Caps that keep the closed form finite where the path barely moves
    // the joints (q′ ≈ 0, a hold segment): a stop of at least about the
    // shortest one considered, t_min.
    let d_cap = (2.0 * v0 / cfg.t_min).max(1e-9);
    let j_cap = 4.0 * d_cap / cfg.t_min;
    // Under `torque` the jerk is not verified; the ramps still take the
    // arm's jerk bound where it gives one, and never less than two
    // controller periods.
    let ramp = |kb: &KinBound, d: f64| {
        let j = kb.jerk(d);
        let floor = d / (2.0 * vcfg.dt);
        if all { j } else { j.max(floor) }.min(j_cap)
    };
    // 1. Kinematics, over a range enlarged until it covers the brake.
    let (mut d, mut j) = (d_cap, j_cap);
    let mut reach = 0.0_f64;
    let mut kb = kin_bound(model, path, start.gamma, start.gamma, v0, start.gamma_ddot, share);
    for _ in 0..RANGE_PASSES {
        kb = kin_bound(
            model,
            path,
            start.gamma,
            start.gamma + reach,
            peak_rate(start, j),
            start.gamma_ddot,
            share,
        );
        let top = kb.decel.min(d_cap);
        let mut best_t = f64::INFINITY;
        for f in DECEL_FRACTIONS {
            let (dd, jj) = (top * f, ramp(&kb, top * f));
            if !(dd > 0.0 && jj > 0.0) {
                continue;
            }
            if let Some(p) = brake(0.0, start, dd, jj)
                && p.t_s < best_t
            {
                (best_t, d, j) = (p.t_s, dd, jj);
            }
        }
        let covered = brake(0.0, start, d, j).map_or(0.0, |p| p.distance());
        if covered <= reach * (1.0 + 1e-9) {
            break;
        }
        // Enlarge with room, so that the next pass usually covers it.
        reach = covered * 1.25;
    }
    let kinematic_decel = if all { d } else { f64::INFINITY };
    // 2. Torque chords at the start and at the end of the brake, over
    //    [−d, 0]: d is the kinematic choice (and under `torque` the scale
    //    the chord extrapolates from; the verification decides).
    let end = start.gamma + brake(0.0, start, d, j).map_or(0.0, |p| p.distance());
    let tau = &model.limits.tau_max;
    let mut torque_decel = f64::INFINITY;
    for (g, rate) in [(start.gamma, v0), (end.min(1.0), 0.0)] {
        let at = |a: f64, ws: &mut VerifyWorkspace| {
            let s = joint_state(
                path,
                &TimingPoint {
                    gamma: g,
                    gamma_dot: rate,
                    gamma_ddot: a,
                    gamma_dddot: 0.0,
                },
            );
            robust_torque_bounds(model, &mut ws.dynamics, &s.q, &s.qd, &s.qdd)
        };
        let (b0, b1) = (at(0.0, ws), at(-d, ws));
        for i in 0..model.dof {
            let lim = share * tau[i];
            // hi(−D) ≈ hi0 + (hi1 − hi0)·D/d ≤ lim, lo(−D) ≥ −lim.
            let (h0, h1, l0, l1) = (b0[i].hi, b1[i].hi, b0[i].lo, b1[i].lo);
            if !(h0 <= lim && l0 >= -lim) {
                torque_decel = 0.0;
                continue;
            }
            if h1 > h0 {
                torque_decel = torque_decel.min(d * (lim - h0) / (h1 - h0));
            }
            if l1 < l0 {
                torque_decel = torque_decel.min(d * (l0 + lim) / (l0 - l1));
            }
        }
    }
    // Under `all` the chord only lowers the kinematic choice; under
    // `torque` it sets the deceleration (up to the cap).
    let decel = if all {
        d.min(torque_decel)
    } else {
        torque_decel.min(d_cap)
    };
    let jerk = if decel < d || !all { ramp(&kb, decel).max(if all { j } else { 0.0 }) } else { j };
    BrakeCapacity {
        decel: decel.max(0.0),
        jerk,
        kinematic_decel,
        torque_decel,
    }
}

/// The shortest verified brake from `start` at `t_star` on `path`, for a
/// controller grid through `t_ref` (see the module documentation). The
/// search's `max_verifications` caps [`MAX_BRAKE_VERIFICATIONS`] further;
/// its `work_budget` bounds the robust torque evaluations (the capacity
/// step's included).
#[allow(clippy::too_many_arguments)]
pub fn min_brake(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    path: &JointPath,
    t_star: f64,
    start: &TimingPoint,
    t_ref: f64,
    vcfg: &VerifyConfig,
    cfg: &SearchConfig,
) -> SearchOutcome {
    let longest = StopPlan::longest_time(start.gamma, start.gamma_dot, start.gamma_ddot, cfg.t_wc);
    let fallback = StopPlan::new(
        t_star,
        start.gamma,
        start.gamma_dot,
        start.gamma_ddot,
        longest,
    );
    let mut out = SearchOutcome {
        t_s: fallback.t_s,
        plan: fallback,
        verified: false,
        fallback: Some(StopTimeError::NoneVerified),
        verifications: 0,
        setpoints: CAPACITY_EVALUATIONS,
        work: CAPACITY_EVALUATIONS * work::TORQUE,
        utilization: f64::NAN,
        jerk_bound: 0.0,
    };
    if !(start.gamma_dot >= 0.0) || cfg.work_budget < 2 * CAPACITY_EVALUATIONS {
        out.fallback = Some(StopTimeError::Budget);
        return out;
    }
    let cap = brake_capacity(model, ws, path, start, vcfg, cfg);
    if !(cap.decel > 0.0 && cap.jerk > 0.0) {
        out.fallback = Some(StopTimeError::WorstCaseInfeasible);
        return out;
    }
    let max_v = cfg.max_verifications.min(MAX_BRAKE_VERIFICATIONS);
    let mut k = 0;
    while k < BACK_OFF.len() && out.verifications < max_v {
        let f = BACK_OFF[k];
        let Some(mut plan) = brake(t_star, start, cap.decel * f, cap.jerk * f) else {
            break;
        };
        // A brake that would run past the end of the path brakes harder:
        // the smallest multiple of D and J that ends on it (the verification
        // decides whether the robot can).
        if plan.gamma + plan.distance() > 1.0 {
            match brake_to_end(t_star, start, cap.decel * f, cap.jerk * f) {
                Some(p) => plan = p,
                None => {
                    out.fallback = Some(StopTimeError::PathEnd);
                    break;
                }
            }
        }
        // What is left, less the reserve and the candidate's own swept
        // distance (computed if it is the answer).
        ws.budget = work::from_units(cfg.work_budget)
            .saturating_sub(out.work)
            .saturating_sub(ws.reserve)
            .saturating_sub(work::swept(plan.t_s, vcfg.dt));
        let v = verify_stop(model, ws, path, &plan, t_ref, vcfg, true);
        ws.budget = u32::MAX;
        out.verifications += 1;
        out.setpoints += v.setpoints;
        out.work += v.work;
        if v.feasible {
            out.t_s = plan.t_s;
            out.plan = plan;
            out.verified = true;
            out.fallback = None;
            out.utilization = v.utilization;
            return out;
        }
        let Some(viol) = v.violation else { break };
        if viol.limit == Limit::Budget {
            out.fallback = Some(StopTimeError::Budget);
            break;
        }
        // Back off: the next factor, or further where the violation says
        // the limit is exceeded by more (deceleration-bound limits only).
        let scaled = matches!(
            viol.limit,
            Limit::Torque | Limit::Acceleration | Limit::Jerk | Limit::TorqueRate
        );
        let want = if scaled && viol.ratio.is_finite() && viol.ratio > 1.0 {
            f / viol.ratio
        } else {
            0.0
        };
        k += 1;
        while k + 1 < BACK_OFF.len() && BACK_OFF[k] > want && want > 0.0 && BACK_OFF[k + 1] >= want
        {
            k += 1;
        }
    }
    out
}

/// The brake that ends on the path (`γ ≤ 1`) with the smallest common
/// factor `≥ 1` on `decel` and `jerk` (bisection on the closed form).
fn brake_to_end(t_star: f64, start: &TimingPoint, decel: f64, jerk: f64) -> Option<StopPlan> {
    let ends = |f: f64| brake(t_star, start, decel * f, jerk * f).filter(|p| p.gamma + p.distance() <= 1.0);
    let (mut lo, mut hi) = (1.0_f64, 2.0_f64);
    let mut found = None;
    for _ in 0..40 {
        if let Some(p) = ends(hi) {
            found = Some(p);
            break;
        }
        lo = hi;
        hi *= 4.0;
    }
    let mut best = found?;
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        match ends(mid) {
            Some(p) => {
                best = p;
                hi = mid;
            }
            None => lo = mid,
        }
    }
    Some(best)
}
