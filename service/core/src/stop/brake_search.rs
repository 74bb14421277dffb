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
use super::state_box::path_slopes;
use super::verify::{Limit, LimitSet, VerifyConfig, VerifyWorkspace, verify_stop};
use super::work;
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

/// The robust torque evaluations of the capacity step at most (work
/// units): two chords, and under `torque` up to `TORQUE_SECANTS` (2)
/// secants each.
pub const CAPACITY_EVALUATIONS: u32 = 4 + 2 * TORQUE_SECANTS as u32;

/// Secant refinements of a torque chord that extrapolates (`torque` only).
pub const TORQUE_SECANTS: usize = 2;

/// What the bounds allow: the decelerations at the ends of the middle
/// phase, and the ramp jerk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeCapacity {
    /// Deceleration where the middle phase begins, 1/s².
    pub decel: f64,
    /// Deceleration where the middle phase ends, 1/s².
    pub decel_out: f64,
    /// Ramp jerk `J`, 1/s³.
    pub jerk: f64,
    /// The decelerations the kinematic bounds allow (∞ under `torque`).
    pub kinematic_decel: (f64, f64),
    /// The decelerations the torque chords allow (∞ if they do not bind).
    pub torque_decel: (f64, f64),
    /// Robust torque evaluations made.
    pub evaluations: u32,
}

/// The kinematic bound over one stretch of a brake: per joint the path's
/// derivatives over the stretch's `γ` as intervals `[lo, hi]` (`q′`,
/// `q″`, `q‴`), the stretch's rates `γ̇ ∈ [v_lo, v_hi]` and the start's
/// acceleration `a₀⁺ = max(a₀, 0)`. With `γ̈ ∈ [−D, a₀⁺]` and
/// `γ⃛ ∈ [−J, J]`, interval products bound `q̈ = q″γ̇² + q′γ̈` and
/// `q⃛ = q‴γ̇³ + 3q″γ̇γ̈ + q′γ⃛` with their signs (a deceleration that lowers
/// a joint's acceleration is not counted against it).
#[derive(Debug, Clone, Copy)]
struct KinBound {
    d1: [(f64, f64); MAX_DOF],
    d2: [(f64, f64); MAX_DOF],
    d3: [(f64, f64); MAX_DOF],
    qdd: [f64; MAX_DOF],
    jerk: [f64; MAX_DOF],
    v: (f64, f64),
    a_pos: f64,
    share: f64,
    dof: usize,
}

/// `[lo, hi] × [a, b]` (`a ≤ b`).
#[inline]
fn product(x: (f64, f64), a: f64, b: f64) -> (f64, f64) {
    let c = [x.0 * a, x.0 * b, x.1 * a, x.1 * b];
    (
        c.iter().copied().fold(f64::INFINITY, f64::min),
        c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

impl KinBound {
    /// The largest deceleration the joint accelerations allow on the
    /// stretch (∞ where no joint moves along the path).
    fn decel(&self) -> f64 {
        let mut d = f64::INFINITY;
        let (v_lo, v_hi) = self.v;
        for i in 0..self.dof {
            let l = self.qdd[i];
            let (c_lo, c_hi) = product(self.d2[i], v_lo * v_lo, v_hi * v_hi);
            let (q1lo, q1hi) = self.d1[i];
            // Upper end: c_hi + max(a₀⁺ q′_hi, −D q′_lo) ≤ the room.
            if q1lo < 0.0
                && let Some(room) = room(l, c_hi, self.share)
            {
                d = d.min(room / -q1lo);
            }
            // Lower end: c_lo + min(a₀⁺ q′_lo, −D q′_hi) ≥ −(the room).
            if q1hi > 0.0
                && let Some(room) = room(l, -c_lo, self.share)
            {
                d = d.min(room / q1hi);
            }
        }
        d.max(0.0)
    }

    /// The largest ramp jerk on the stretch with the deceleration `d`.
    fn jerk(&self, d: f64) -> f64 {
        let mut j = f64::INFINITY;
        let (v_lo, v_hi) = self.v;
        for i in 0..self.dof {
            let t1 = product(self.d3[i], v_lo * v_lo * v_lo, v_hi * v_hi * v_hi);
            let t2 = product(self.d2[i], -d, self.a_pos);
            let (t2lo, t2hi) = product(t2, 3.0 * v_lo, 3.0 * v_hi);
            let m = (t1.1 + t2hi).max(-(t1.0 + t2lo)).max(0.0);
            let p = self.d1[i].0.abs().max(self.d1[i].1.abs());
            if p > 0.0
                && let Some(room) = room(self.jerk[i], m, self.share)
            {
                j = j.min(room / p);
            }
        }
        j
    }
}

/// The room the brake may take of `limit` where the rest of the motion
/// already takes `used`: the share `s` of the limit, or, where `used`
/// takes more than that, the share `s` of what is left. `None` where the
/// bound of `used` already reaches the limit: the interval bound is too
/// loose there to say anything (the law itself may run at the limit,
/// as the reference task's legs may), and the verification decides.
#[inline]
fn room(limit: f64, used: f64, share: f64) -> Option<f64> {
    if !(used < limit) {
        return None;
    }
    Some(shared_limit(limit, used, share) - used)
}

/// The level the brake may reach of `limit` where the rest of the motion
/// already takes `used`: `s·limit`, or `used + s·(limit − used)` where
/// that is higher (the kinematic [`room`] and the torque chords' limits).
#[inline]
fn shared_limit(limit: f64, used: f64, share: f64) -> f64 {
    (share * limit).max(used + share * (limit - used))
}

/// The bound over `γ ∈ [g_lo, g_hi]` at rates `[v_lo, v_hi]`.
#[allow(clippy::too_many_arguments)]
fn kin_bound(
    model: &RobotModel,
    path: &JointPath,
    g_lo: f64,
    g_hi: f64,
    v_lo: f64,
    v_hi: f64,
    a_start: f64,
    share: f64,
) -> KinBound {
    let pb = path_slopes(path, g_lo, g_hi);
    let l = &model.limits;
    let iv = |m: crate::scalar::MidRad| (m.lo(), m.hi());
    KinBound {
        d1: core::array::from_fn(|i| iv(pb[0][i])),
        d2: core::array::from_fn(|i| iv(pb[1][i])),
        d3: core::array::from_fn(|i| iv(pb[2][i])),
        qdd: l.qdd_max,
        jerk: l.jerk_max,
        share,
        v: (v_lo.max(0.0), v_hi.max(0.0)),
        a_pos: a_start.max(0.0),
        dof: model.dof,
    }
}

/// Stretches of a candidate brake (equal in time) its kinematic bound is
/// taken over.
pub const STRETCHES: usize = 6;

/// A candidate: the decelerations at the ends of the middle phase and the
/// ramp jerk.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shape {
    d_in: f64,
    d_out: f64,
    jerk: f64,
}

impl Shape {
    fn scaled(&self, f: f64) -> Self {
        Self {
            d_in: self.d_in * f,
            d_out: self.d_out * f,
            jerk: self.jerk * f,
        }
    }

    fn plan(&self, t_star: f64, start: &TimingPoint) -> Option<StopPlan> {
        StopPlan::sloped_brake(
            t_star,
            start.gamma,
            start.gamma_dot.max(0.0),
            start.gamma_ddot,
            self.d_in,
            self.d_out,
            self.jerk,
        )
    }
}

/// The decelerations `(d_in, d_out)` and the jerk the kinematic bounds
/// allow along the candidate `shape` from `start`, each stretch at its own
/// `γ` and rates: the deceleration at the start of the middle phase as
/// large as the stretches that touch it allow, then the one at its end as
/// large as the line between them stays within every stretch's bound.
fn kin_along(
    model: &RobotModel,
    path: &JointPath,
    start: &TimingPoint,
    shape: &Shape,
    share: f64,
    d_cap: f64,
) -> Shape {
    let Some(plan) = shape.plan(0.0, start) else {
        return shape.scaled(0.0);
    };
    let n = STRETCHES;
    let (h0, h1) = (plan.phase[0], plan.phase[0] + plan.phase[1]);
    // Where in the middle phase a time lies (0 before it, 1 after it).
    let frac = |t: f64| {
        if h1 > h0 {
            ((t - h0) / (h1 - h0)).clamp(0.0, 1.0)
        } else if t <= h0 {
            0.0
        } else {
            1.0
        }
    };
    let peak = peak_rate(start, shape.jerk);
    let mut caps = [(0.0, 0.0, 0.0); STRETCHES];
    let mut jerk = f64::INFINITY;
    let mut a = plan.eval(0.0);
    for k in 1..=n {
        let (ta, tb) = (
            plan.t_s * (k - 1) as f64 / n as f64,
            plan.t_s * k as f64 / n as f64,
        );
        let b = plan.eval(tb);
        // γ̇ is monotone on a stretch except where γ̈ crosses 0 (at the
        // peak of a brake that starts accelerating).
        let v_hi = if k == 1 {
            a.gamma_dot.max(peak)
        } else {
            a.gamma_dot.max(b.gamma_dot)
        };
        let kb = kin_bound(
            model,
            path,
            a.gamma,
            b.gamma,
            a.gamma_dot.min(b.gamma_dot),
            v_hi,
            start.gamma_ddot,
            share,
        );
        // (A stretch where no joint moves bounds nothing: the cap.)
        caps[k - 1] = (kb.decel().min(d_cap), frac(ta), frac(tb));
        jerk = jerk.min(kb.jerk(shape.d_in.max(shape.d_out)));
        a = b;
    }
    let (d_in, d_out) = fit_line(&caps);
    Shape {
        d_in: d_in.max(0.0),
        d_out: d_out.max(0.0),
        jerk,
    }
}

/// The line `d_in (1 − s) + d_out s` (the deceleration over the middle
/// phase, `s` from 0 to 1) with the largest `d_in + d_out` (the mean
/// deceleration: what shortens the brake) that stays within every
/// stretch's bound `c` at both its ends `s_a`, `s_b`: a linear programme
/// in two unknowns, solved at the vertices of its constraints.
fn fit_line(caps: &[(f64, f64, f64)]) -> (f64, f64) {
    // Constraints a·x + b·y ≤ c, with x, y ≥ 0.
    let mut rows = [(0.0, 0.0, 0.0); 2 * STRETCHES + 2];
    let mut n = 0;
    for &(c, sa, sb) in caps {
        for s in [sa, sb] {
            if n < rows.len() - 2 {
                rows[n] = (1.0 - s, s, c);
                n += 1;
            }
        }
    }
    rows[n] = (-1.0, 0.0, 0.0);
    rows[n + 1] = (0.0, -1.0, 0.0);
    let rows = &rows[..n + 2];
    let feasible = |x: f64, y: f64| {
        rows.iter()
            .all(|(a, b, c)| a * x + b * y <= c + 1e-12 * (1.0 + c.abs()))
    };
    let mut best = (0.0, 0.0);
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            let (a1, b1, c1) = rows[i];
            let (a2, b2, c2) = rows[j];
            let det = a1 * b2 - a2 * b1;
            if det.abs() < 1e-12 {
                continue;
            }
            let x = (c1 * b2 - c2 * b1) / det;
            let y = (a1 * c2 - a2 * c1) / det;
            if x.is_finite() && y.is_finite() && feasible(x, y) && x + y > best.0 + best.1 {
                best = (x, y);
            }
        }
    }
    best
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
    let ramp = |j: f64, d: f64| {
        let floor = d / (2.0 * vcfg.dt);
        if all { j } else { j.max(floor) }.min(j_cap)
    };
    let capped = |s: Shape| Shape {
        d_in: s.d_in.min(d_cap),
        d_out: s.d_out.min(d_cap),
        jerk: ramp(s.jerk, s.d_in.max(s.d_out).min(d_cap)),
    };
    // 1. Kinematics: from the bound at the start point, the brake of that
    //    capacity; then the bound along that brake's own stretches (its
    //    γ and rates), refitted until the brake satisfies its own bound.
    let kb0 = kin_bound(
        model,
        path,
        start.gamma,
        start.gamma,
        v0,
        v0,
        start.gamma_ddot,
        share,
    );
    let d0 = kb0.decel().min(d_cap);
    let mut shape = capped(Shape {
        d_in: d0,
        d_out: d0,
        jerk: kb0.jerk(d0),
    });
    // Refit until the brake is within the bound along itself; the last
    // fit is then the brake's own bound (never exceeded).
    for pass in 0..RANGE_PASSES {
        let fit = capped(kin_along(model, path, start, &shape, share, d_cap));
        let within = fit.d_in >= shape.d_in * (1.0 - 1e-9)
            && fit.d_out >= shape.d_out * (1.0 - 1e-9)
            && fit.jerk >= shape.jerk * (1.0 - 1e-9);
        let close = |a: f64, b: f64| (a - b).abs() <= 2e-3 * b;
        if within || pass + 1 == RANGE_PASSES {
            shape = Shape {
                d_in: shape.d_in.min(fit.d_in),
                d_out: shape.d_out.min(fit.d_out),
                jerk: shape.jerk.min(fit.jerk),
            };
            break;
        }
        let converged = close(fit.d_in, shape.d_in) && close(fit.d_out, shape.d_out);
        shape = fit;
        if converged {
            // Within rounding of a fixed point: its own bound, shaved.
            shape = shape.scaled(1.0 - 2e-3);
            break;
        }
    }
    if !(shape.jerk > 0.0) {
        // No jerk left at these decelerations: gentler ones.
        shape = capped(Shape {
            jerk: shape.d_in.max(shape.d_out) / vcfg.dt,
            ..shape.scaled(0.5)
        });
        shape.jerk = shape
            .jerk
            .min(capped(kin_along(model, path, start, &shape, share, d_cap)).jerk);
    }
    let kinematic = (shape.d_in, shape.d_out);
    // 2. Torque chords over [−d, 0]: at the start for d_in, and where the
    //    ramp out begins for d_out (d is the kinematic choice; under
    //    `torque` the scale the chord extrapolates from: the verification
    //    decides).
    let plan = shape.plan(0.0, start);
    let out_state = plan.map_or(*start, |p| p.eval(p.phase[0] + p.phase[1]));
    let tau = &model.limits.tau_max;
    let mut torque = [f64::INFINITY; 2];
    let mut evaluations = 0;
    for (slot, (g, rate, d)) in [
        (start.gamma, v0, shape.d_in),
        (
            out_state.gamma.min(1.0),
            out_state.gamma_dot.max(0.0),
            shape.d_out,
        ),
    ]
    .into_iter()
    .enumerate()
    {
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
        let b0 = at(0.0, ws);
        evaluations += 1;
        // The limits: within the share s of the headroom the state leaves
        // at γ̈ = 0, hi0 + s (τ_max − hi0) (s τ_max for a state in the
        // middle of its band; a state close to its limit keeps a share of
        // what is left), and lo likewise.
        let mut lims = [(0.0, 0.0); MAX_DOF];
        for i in 0..model.dof {
            let (h0, l0, t) = (b0[i].hi, b0[i].lo, tau[i]);
            if !(h0 <= t && l0 >= -t) {
                torque[slot] = 0.0;
            }
            lims[i] = (shared_limit(t, h0, share), shared_limit(t, -l0, share));
        }
        if torque[slot] == 0.0 {
            continue;
        }
        // The deceleration at which the chord through (−x, bx) and
        // (−y, by) reaches the limits (∞ where it does not rise).
        let chord = |x: f64,
                     bx: &[crate::scalar::Interval; MAX_DOF],
                     y: f64,
                     by: &[crate::scalar::Interval; MAX_DOF]| {
            let mut dd = f64::INFINITY;
            for i in 0..model.dof {
                let (hx, hy, lx, ly) = (bx[i].hi, by[i].hi, bx[i].lo, by[i].lo);
                let (hi_lim, lo_lim) = lims[i];
                if hy > hx {
                    dd = dd.min(x + (y - x) * (hi_lim - hx) / (hy - hx));
                }
                if ly < lx {
                    dd = dd.min(x + (y - x) * (lx + lo_lim) / (lx - ly));
                }
            }
            dd
        };
        let b1 = at(-d, ws);
        evaluations += 1;
        let mut found = chord(0.0, &b0, d, &b1);
        // Beyond the chord's far end it extrapolates (the upper end of
        // the enclosure is convex in γ̈: the chord's root from beyond is
        // optimistic). Under `torque`, where it sets the deceleration,
        // the secant through the far end and the estimate refines it
        // (from the near side a secant root is conservative).
        let (mut x, mut bx) = (d, b1);
        for _ in 0..TORQUE_SECANTS {
            if all || !(found > x * 1.05 && found.is_finite()) {
                break;
            }
            let by = at(-found, ws);
            evaluations += 1;
            let next = chord(x, &bx, found, &by);
            (x, bx) = (found, by);
            found = next;
        }
        torque[slot] = torque[slot].min(found);
    }
    // Under `all` the chords only lower the kinematic choice; under
    // `torque` they set the decelerations (up to the cap).
    let (d_in, d_out) = if all {
        (shape.d_in.min(torque[0]), shape.d_out.min(torque[1]))
    } else {
        (torque[0].min(d_cap), torque[1].min(d_cap))
    };
    let lowered = Shape {
        d_in: d_in.max(0.0),
        d_out: d_out.max(0.0),
        jerk: shape.jerk,
    };
    // Less deceleration leaves more jerk: the kinematic jerk stays within
    // the bound (under `torque` the ramps follow the new scale).
    let jerk = if all {
        shape.jerk
    } else {
        ramp(shape.jerk, lowered.d_in.max(lowered.d_out))
    };
    BrakeCapacity {
        evaluations,
        decel: lowered.d_in,
        decel_out: lowered.d_out,
        jerk,
        kinematic_decel: if all {
            kinematic
        } else {
            (f64::INFINITY, f64::INFINITY)
        },
        torque_decel: (torque[0], torque[1]),
    }
}

/// The shortest verified brake from `start` at `t_star` on `path`, for a
/// controller grid through `t_ref` (see the module documentation). The
/// search's `max_verifications` caps [`MAX_BRAKE_VERIFICATIONS`] further;
/// its `work_budget` bounds the work (the capacity step's included).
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
        setpoints: 0,
        work: 0,
        utilization: f64::NAN,
        jerk_bound: 0.0,
    };
    if !(start.gamma_dot >= 0.0) || cfg.work_budget < 2 * CAPACITY_EVALUATIONS {
        out.fallback = Some(StopTimeError::Budget);
        return out;
    }
    if !(start.gamma_dot > 0.0 || start.gamma_ddot > 0.0) {
        // At rest at t*: the standstill there (the quintic of t_min from
        // rest covers nothing), verified like any plan.
        let rest = StopPlan::new(t_star, start.gamma, 0.0, 0.0, cfg.t_min);
        ws.budget = work::from_units(cfg.work_budget)
            .saturating_sub(out.work)
            .saturating_sub(ws.reserve);
        let v = verify_stop(model, ws, path, &rest, t_ref, vcfg, true);
        ws.budget = u32::MAX;
        out.verifications = 1;
        out.setpoints += v.setpoints;
        out.work += v.work;
        if v.feasible {
            out.t_s = rest.t_s;
            out.plan = rest;
            out.verified = true;
            out.fallback = None;
            out.utilization = v.utilization;
        }
        return out;
    }
    let cap = brake_capacity(model, ws, path, start, vcfg, cfg);
    out.setpoints = cap.evaluations;
    out.work = cap.evaluations * work::TORQUE;
    let shape = Shape {
        d_in: cap.decel,
        d_out: cap.decel_out,
        jerk: cap.jerk,
    };
    if !(shape.d_in > 0.0 && shape.d_out > 0.0 && shape.jerk > 0.0) {
        out.fallback = Some(StopTimeError::WorstCaseInfeasible);
        return out;
    }
    let max_v = cfg.max_verifications.min(MAX_BRAKE_VERIFICATIONS);
    let mut k = 0;
    while k < BACK_OFF.len() && out.verifications < max_v {
        let f = BACK_OFF[k];
        let Some(mut plan) = shape.scaled(f).plan(t_star, start) else {
            break;
        };
        // No brake longer than the worst case t_wc (the own stop's time):
        // a stop that slow is no answer (none verified).
        if plan.t_s > cfg.t_wc {
            k += 1;
            continue;
        }
        // A brake that would run past the end of the path brakes harder:
        // the smallest multiple of its decelerations and jerk that ends on
        // it (the verification decides whether the robot can).
        if plan.gamma + plan.distance() > 1.0 {
            match brake_to_end(t_star, start, &shape.scaled(f)) {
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
/// factor `≥ 1` on its decelerations and jerk (bisection on the closed
/// form).
fn brake_to_end(t_star: f64, start: &TimingPoint, shape: &Shape) -> Option<StopPlan> {
    let ends = |f: f64| {
        shape
            .scaled(f)
            .plan(t_star, start)
            .filter(|p| p.gamma + p.distance() <= 1.0)
    };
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
