//! Verification of a stop plan: every limit the robot must respect, at
//! every instant of the stop, not only at the controller's setpoints.
//!
//! The controller runs on a fixed grid `t_ref + k·dt` (its state samples
//! give `t_ref`); a stop starting at `t*` with duration `T` is cut at the
//! grid times strictly inside `(t*, t* + T)` into intervals (the first
//! from `t*`, the last to the standstill at `t* + T`), each of them
//! possibly halved [`MAX_LEVEL`] times more. At every such point:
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
//! take more than [`MARGIN_SHARE`] of a limit, at most [`MAX_LEVEL`]
//! times.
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

use super::between::{BetweenWorkspace, Margins, curvature};
use super::joint_state::joint_state;
use super::work;
use crate::dynamics::{DynamicsWorkspace, Regressor, body_motion, regressor, robust_torque_bounds};
use crate::model::{NUM_BARY, RobotModel};
use ssm_shm_types::{JointPath, MAX_DOF, StopPlan, TimingPoint};

/// How often the points are halved at most (`h = dt / 2^level`).
pub const MAX_LEVEL: u32 = 3;

/// Largest share of a limit a between-point margin may take before the
/// points are refined.
pub const MARGIN_SHARE: f64 = 0.01;

/// Points per stretch of the coarse torque pass (a power of two).
const COARSE: usize = 64;

/// Most coarse blocks of a stop (a stop of `t_wc` ≤ 1 s at 1 kHz has at
/// most 16 of `COARSE` setpoint intervals, plus one per switch).
const MAX_BLOCKS: usize = 64;

/// Work list of the coarse-to-fine pass (each halving adds one entry).
const STACK: usize = 2 * (COARSE.trailing_zeros() as usize + MAX_LEVEL as usize) + 4;

/// Which limit a violation concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Joint torque.
    Torque,
    /// Joint position range.
    Position,
    /// Joint speed.
    Speed,
    /// Joint acceleration.
    Acceleration,
    /// Joint jerk.
    Jerk,
    /// Joint torque rate.
    TorqueRate,
    /// The stop would run backwards along the path.
    Reversal,
    /// The stop would end beyond the end of the path.
    PathEnd,
    /// The check's work budget of torque evaluations ran out before the
    /// plan was verified (not verified, so treated as infeasible).
    Budget,
}

impl Limit {
    /// Lower-case name, for reports.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Torque => "torque",
            Limit::Position => "position",
            Limit::Speed => "speed",
            Limit::Acceleration => "acceleration",
            Limit::Jerk => "jerk",
            Limit::TorqueRate => "torque_rate",
            Limit::Reversal => "reversal",
            Limit::PathEnd => "path_end",
            Limit::Budget => "budget",
        }
    }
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

/// The first limit found exceeded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Start of the interval (or the setpoint) where it was found, s.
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
    /// Which limits.
    pub limits: LimitSet,
    /// Also check torque-rate limits.
    pub check_torque_rate: bool,
}

/// Result of verifying one plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Every checked limit holds at every instant.
    pub feasible: bool,
    /// Per joint: largest robust torque ÷ torque limit over the intervals
    /// checked (all of them unless the check stopped early).
    pub torque_util: [f64; MAX_DOF],
    /// Per joint: the largest of the torque, acceleration and jerk
    /// utilisations (the ones a longer stop lowers), for the search.
    pub joint_util: [f64; MAX_DOF],
    /// Largest ratio over all checked limits and joints.
    pub utilization: f64,
    /// Intervals of the stop (between setpoints, from `t*`, to the end).
    pub intervals: u32,
    /// Points whose robust torque was evaluated.
    pub setpoints: u32,
    /// Work done, in sub-units of [`crate::stop::work`] (every pass).
    pub work: u32,
    /// Refinement level, the larger of the kinematic and the torque
    /// passes' (each refines by its own margins): points `dt / 2^level` apart.
    pub level: u32,
    /// The largest margin added, as a share of its limit.
    pub margin_share: f64,
    /// The first violation, if any.
    pub violation: Option<Violation>,
}

/// Buffers of the verification.
#[derive(Debug, Clone)]
pub struct VerifyWorkspace {
    /// Dynamics buffers (point evaluations).
    pub dynamics: DynamicsWorkspace,
    /// Between-setpoint bounds (geometric bounds of the last path).
    pub between: BetweenWorkspace,
    prev_y: Regressor,
    prev_qd: [f64; MAX_DOF],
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
            prev_y: Regressor::default(),
            prev_qd: [0.0; MAX_DOF],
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

/// Points of a stop at refinement `level`: index 0 is `t*`, then each
/// interval (from `t*` to the first cut inside the stop, between cuts,
/// from the last one to the end) cut into `2^level` equal parts; the last
/// index is the end. The cuts are the controller's grid times inside the
/// stop and, for a brake, its switch times (where the jerk changes), so
/// that every interval lies within one phase of the stop law.
#[derive(Clone, Copy)]
struct Points {
    t0: f64,
    t_end: f64,
    first_grid: f64,
    dt: f64,
    m: usize,
    parts: usize,
    /// Switch times inside the stop, ascending, and their setpoint indices.
    n_sw: usize,
    sw: [f64; 2],
    sw_idx: [usize; 2],
}

impl Points {
    fn new(plan: &StopPlan, t_ref: f64, dt: f64, level: u32) -> Self {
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
        let mut p = Self {
            t0,
            t_end,
            first_grid,
            dt,
            m,
            parts: 1 << level,
            n_sw: 0,
            sw: [0.0; 2],
            sw_idx: [0; 2],
        };
        let (n, sw) = plan.switch_times();
        for &s in &sw[..n] {
            if !(s > t0 && s < t_end) {
                continue;
            }
            // Grid times before the switch.
            let grid = |i: usize| first_grid + (i - 1) as f64 * dt;
            let mut c = (((s - first_grid) / dt).ceil().max(0.0) as usize).min(m);
            while c > 0 && grid(c) >= s {
                c -= 1;
            }
            while c < m && grid(c + 1) < s {
                c += 1;
            }
            p.sw[p.n_sw] = s;
            p.sw_idx[p.n_sw] = c + p.n_sw + 1;
            p.n_sw += 1;
        }
        p
    }
    /// Intervals between setpoints (`t*`, the cuts inside, the end).
    fn intervals(&self) -> usize {
        self.m + self.n_sw + 1
    }
    /// Setpoint `k` of `0..=intervals()`.
    fn setpoint(&self, k: usize) -> f64 {
        if k == 0 {
            return self.t0;
        }
        if k >= self.intervals() {
            return self.t_end;
        }
        let mut before = 0;
        for j in 0..self.n_sw {
            if self.sw_idx[j] == k {
                return self.sw[j];
            }
            if self.sw_idx[j] < k {
                before += 1;
            }
        }
        self.first_grid + (k - 1 - before) as f64 * self.dt
    }
    /// Whether setpoint `k` is a switch or the end (where a brake's jerk
    /// jumps: both sides are checked).
    fn is_jerk_cut(&self, k: usize) -> bool {
        k >= self.intervals() || self.sw_idx[..self.n_sw].contains(&k)
    }
    fn count(&self) -> usize {
        self.intervals() * self.parts + 1
    }
    fn time(&self, k: usize) -> f64 {
        let (i, p) = (k / self.parts, k % self.parts);
        if i >= self.intervals() {
            return self.t_end;
        }
        let (a, b) = (self.setpoint(i), self.setpoint(i + 1));
        if p == 0 {
            a
        } else {
            a + (b - a) * p as f64 / self.parts as f64
        }
    }
    /// The point indices where a coarse stretch must end (`t*`, the
    /// switches, the end): a stretch across a switch has no finite margin.
    fn hard(&self) -> ([usize; 4], usize) {
        let mut h = [0; 4];
        let mut n = 1;
        for j in 0..self.n_sw {
            h[n] = self.sw_idx[j] * self.parts;
            n += 1;
        }
        h[n] = self.count() - 1;
        (h, n + 1)
    }
}

/// Record `ratio` for `joint`/`limit` at `t`; false if it violates.
#[inline]
fn note(out: &mut Verification, ratio: f64, joint: usize, limit: Limit, t: f64) -> bool {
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
        return false;
    }
    true
}

/// Worst kinematic ratio at one point, margins included:
/// `(ratio, joint, limit)`, and per joint the larger of the acceleration
/// and jerk ratios (for the search).
fn kinematic_ratio(
    model: &RobotModel,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
    qddd: &[f64; MAX_DOF],
    m: &Margins,
) -> (f64, usize, Limit, [f64; MAX_DOF]) {
    let l = &model.limits;
    let mut worst = (f64::NEG_INFINITY, 0, Limit::Position);
    let mut scaling = [0.0; MAX_DOF];
    for i in 0..model.dof {
        let half = 0.5 * (l.q_max[i] - l.q_min[i]);
        let centre = 0.5 * (l.q_max[i] + l.q_min[i]);
        let ratios = [
            (
                ((q[i] - centre).abs() + m.position[i]) / half,
                Limit::Position,
            ),
            ((qd[i].abs() + m.speed[i]) / l.qd_max[i], Limit::Speed),
            (
                (qdd[i].abs() + m.acceleration[i]) / l.qdd_max[i],
                Limit::Acceleration,
            ),
            ((qddd[i].abs() + m.jerk[i]) / l.jerk_max[i], Limit::Jerk),
        ];
        for (r, lim) in ratios {
            if r.is_nan() || r > worst.0 {
                worst = (r, i, lim);
            }
        }
        scaling[i] = ratios[2].0.max(ratios[3].0);
    }
    (worst.0, worst.1, worst.2, scaling)
}

/// The largest torque margin as a share of its limit.
fn torque_share(model: &RobotModel, m: &Margins) -> f64 {
    let l = &model.limits;
    (0..model.dof).fold(0.0_f64, |s, i| s.max(m.torque[i] / l.tau_max[i]))
}

/// The largest kinematic margin as a share of its limit.
fn kinematic_share(model: &RobotModel, m: &Margins) -> f64 {
    let l = &model.limits;
    (0..model.dof).fold(0.0_f64, |s, i| {
        let half = 0.5 * (l.q_max[i] - l.q_min[i]);
        s.max(m.position[i] / half)
            .max(m.speed[i] / l.qd_max[i])
            .max(m.acceleration[i] / l.qdd_max[i])
            .max(m.jerk[i] / l.jerk_max[i])
    })
}

/// The refinement level at which `share` of the margins is within
/// [`MARGIN_SHARE`] (at most [`MAX_LEVEL`]), its margins and share.
fn refine(
    curv: &super::between::Curvature,
    dt: f64,
    share: impl Fn(&Margins) -> f64,
) -> (u32, Margins, f64) {
    let mut level = 0;
    let mut margins = curv.margins(dt);
    while level < MAX_LEVEL && share(&margins) > MARGIN_SHARE {
        level += 1;
        margins = curv.margins(dt / f64::from(1u32 << level));
    }
    let s = share(&margins);
    (level, margins, s)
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
        torque_util: [0.0; MAX_DOF],
        joint_util: [0.0; MAX_DOF],
        utilization: 0.0,
        intervals: 0,
        setpoints: 0,
        work: 0,
        level: 0,
        margin_share: 0.0,
        violation: None,
    };
    let dt = cfg.dt;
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
        return out;
    }
    if plan.reverses() {
        note(&mut out, f64::INFINITY, 0, Limit::Reversal, plan.t_star);
        return out;
    }
    let end = plan.eval(plan.t_star + plan.t_s).gamma;
    if !(end <= 1.0) {
        note(&mut out, f64::INFINITY, 0, Limit::PathEnd, plan.t_star);
        return out;
    }
    // The work budget: a pass that would exceed what is left is not run,
    // and the plan is then not verified.
    let budget = ws.budget;
    let charge = |out: &mut Verification, w: u32, t: f64| -> bool {
        if out.work.saturating_add(w) <= budget {
            out.work += w;
            return true;
        }
        out.feasible = false;
        if out.violation.is_none() {
            out.violation = Some(Violation {
                t,
                joint: 0,
                limit: Limit::Budget,
                ratio: f64::INFINITY,
            });
        }
        false
    };
    // Margins between points, and the refinement that keeps them small.
    // The kinematic and the torque points are refined each by their own
    // margins.
    let geometry = ws.between.missing_chunks(path, plan);
    if !charge(
        &mut out,
        geometry.saturating_mul(work::GEOMETRY),
        plan.t_star,
    ) {
        return out;
    }
    let curv = curvature(model, &mut ws.between, path, plan);
    let (level, margins, share) = refine(&curv, dt, |m| torque_share(model, m));
    out.level = level;
    out.margin_share = share;
    let pts = Points::new(plan, t_ref, dt, level);
    let n = pts.count();
    out.intervals = pts.intervals() as u32;

    // 1. Kinematics at every point (cheap, no dynamics).
    if cfg.limits == LimitSet::All {
        let (k_level, k_margins, k_share) = refine(&curv, dt, |m| kinematic_share(model, m));
        out.level = out.level.max(k_level);
        out.margin_share = out.margin_share.max(k_share);
        let k_pts = Points::new(plan, t_ref, dt, k_level);
        let cuts = (k_pts.n_sw + 1) as u32;
        if !charge(
            &mut out,
            (k_pts.count() as u32 + cuts).saturating_mul(work::KINEMATIC),
            plan.t_star,
        ) {
            return out;
        }
        for k in 0..k_pts.count() {
            let t = k_pts.time(k);
            let tp = plan.eval(t);
            let s = joint_state(path, &tp);
            let (r, joint, lim, scaling) =
                kinematic_ratio(model, &s.q, &s.qd, &s.qdd, &s.qddd, &k_margins);
            for i in 0..model.dof {
                out.joint_util[i] = out.joint_util[i].max(scaling[i]);
            }
            if !note(&mut out, r, joint, lim, t) && early_exit {
                return out;
            }
            // Where the jerk jumps (a brake's switches and its end), the
            // interval before ends on the other side: check that one too.
            if k % k_pts.parts == 0 && k > 0 && k_pts.is_jerk_cut(k / k_pts.parts) {
                let (left, right) = plan.jerk_sides(t);
                if left != right {
                    // γ̇ and γ̈ are continuous there (at the end both 0).
                    let sb = joint_state(
                        path,
                        &TimingPoint {
                            gamma_dddot: left,
                            ..tp
                        },
                    );
                    let (r, joint, lim, _) =
                        kinematic_ratio(model, &sb.q, &sb.qd, &sb.qdd, &sb.qddd, &k_margins);
                    if !note(&mut out, r, joint, lim, t) && early_exit {
                        return out;
                    }
                }
            }
        }
    }

    // 2. Robust torque, coarse to fine: a stretch between two evaluated
    //    points passes if the larger of their enclosures plus the margin
    //    for its length stays within the limit; else it is halved, down to
    //    neighbouring points (whose margin was sized above). Stretches are
    //    visited from where the previous candidate peaked, so that an
    //    infeasible candidate fails fast.
    let tau_max = &model.limits.tau_max;
    let out_of_budget =
        |out: &mut Verification, more: u32, t: f64| !charge(out, more * work::TORQUE, t);
    let mut eval = |k: usize, out: &mut Verification| -> [f64; MAX_DOF] {
        let t = pts.time(k);
        let s = joint_state(path, &plan.eval(t));
        let b = robust_torque_bounds(model, &mut ws.dynamics, &s.q, &s.qd, &s.qdd);
        out.setpoints += 1;
        core::array::from_fn(|i| b[i].lo.abs().max(b[i].hi.abs()))
    };
    let margin_for = |a: usize, b: usize| -> [f64; MAX_DOF] {
        let (ta, tb) = (pts.time(a), pts.time(b));
        let mut m = if b - a <= 1 {
            margins.torque
        } else {
            curv.margins_over(plan, ta, tb, tb - ta).torque
        };
        let sw = curv.switch(path, plan.eval(ta).gamma, plan.eval(tb).gamma);
        for i in 0..model.dof {
            m[i] += sw[i];
        }
        m
    };
    // Blocks of COARSE setpoint intervals whatever the refinement level,
    // each within one phase of the law (they end at the switches).
    let block = (COARSE << level)
        .max((n - 1).div_ceil(MAX_BLOCKS - 4))
        .min(n - 1)
        .max(1);
    let (hard, n_hard) = pts.hard();
    let mut bounds = [(0usize, 0usize); MAX_BLOCKS];
    let mut blocks = 0;
    for h in 0..n_hard - 1 {
        let (a, b) = (hard[h], hard[h + 1]);
        let mut i = a;
        while i < b && blocks < MAX_BLOCKS {
            // (Never full: at most MAX_BLOCKS − 4 blocks plus one per hard end.)
            let j = (i + block).min(b);
            bounds[blocks] = (i, j);
            blocks += 1;
            i = j;
        }
    }
    if blocks == 0 {
        bounds[0] = (0, n - 1);
        blocks = 1;
    }
    let hot = if early_exit && ws.hot_u.is_finite() {
        ((ws.hot_u.clamp(0.0, 1.0) * blocks as f64) as usize).min(blocks - 1)
    } else {
        0
    };
    let (mut best, mut best_u) = (f64::NEG_INFINITY, f64::NAN);
    let mut stack = [(0usize, 0usize, [0.0f64; MAX_DOF], [0.0f64; MAX_DOF]); STACK];
    // The last block's end points and their values.
    let mut last: [Option<(usize, [f64; MAX_DOF])>; 2] = [None, None];
    'blocks: for m in 0..blocks {
        // Blocks in the order hot, hot + 1, …, then hot − 1, … down to 0.
        let bi = if m < blocks - hot {
            hot + m
        } else {
            blocks - 1 - m
        };
        let (i0, i1) = bounds[bi];
        // Neighbouring blocks share their end point: evaluated once.
        let fresh = |k: usize| {
            last.iter()
                .flatten()
                .find(|(j, _)| *j == k)
                .map(|(_, v)| *v)
        };
        let need = u32::from(fresh(i0).is_none()) + u32::from(fresh(i1).is_none());
        if out_of_budget(&mut out, need, pts.time(i0)) {
            break 'blocks;
        }
        let v0 = match fresh(i0) {
            Some(v) => v,
            None => eval(i0, &mut out),
        };
        let v1 = match fresh(i1) {
            Some(v) => v,
            None => eval(i1, &mut out),
        };
        last = [Some((i0, v0)), Some((i1, v1))];
        let mut top = 1;
        stack[0] = (i0, i1, v0, v1);
        while top > 0 {
            top -= 1;
            let (a, b, va, vb) = stack[top];
            let m_t = margin_for(a, b);
            let mut worst = (f64::NEG_INFINITY, 0);
            let mut u = [0.0; MAX_DOF];
            for i in 0..model.dof {
                u[i] = (va[i].max(vb[i]) + m_t[i]) / tau_max[i];
                if u[i].is_nan() || u[i] > worst.0 {
                    worst = (u[i], i);
                }
            }
            if !(worst.0 <= 1.0) && b - a > 1 && top + 2 <= STACK {
                let mid = (a + b) / 2;
                if out_of_budget(&mut out, 1, pts.time(mid)) {
                    break 'blocks;
                }
                let vm = eval(mid, &mut out);
                stack[top] = (mid, b, vm, vb);
                stack[top + 1] = (a, mid, va, vm);
                top += 2;
                continue;
            }
            for i in 0..model.dof {
                out.torque_util[i] = out.torque_util[i].max(u[i]);
                out.joint_util[i] = out.joint_util[i].max(u[i]);
            }
            if worst.0 > best {
                best = worst.0;
                best_u = pts.time(a).midpoint(pts.time(b)) - plan.t_star;
                best_u /= plan.t_s;
            }
            if !note(&mut out, worst.0, worst.1, Limit::Torque, pts.time(a)) && early_exit {
                break 'blocks;
            }
        }
    }
    ws.hot_u = best_u;
    if early_exit && !out.feasible {
        return out;
    }

    // 3. Torque rate between consecutive setpoints (option).
    if cfg.check_torque_rate
        && charge(
            &mut out,
            (pts.intervals() as u32 + 1).saturating_mul(work::RATE),
            plan.t_star,
        )
    {
        for k in 0..=pts.intervals() {
            let t = pts.setpoint(k);
            let s = joint_state(path, &plan.eval(t));
            let dws = &mut ws.dynamics;
            body_motion(model, &s.q, &s.qd, &s.qdd, &mut dws.motion);
            regressor(&dws.motion, &mut dws.regressor);
            if k > 0 {
                let dqd: [f64; MAX_DOF] = core::array::from_fn(|i| s.qd[i] - ws.prev_qd[i]);
                let r = rate_bound(model, &dws.regressor, &ws.prev_y, &dqd);
                for i in 0..model.dof {
                    let ok = note(
                        &mut out,
                        r[i] / dt / model.limits.tau_rate_max[i],
                        i,
                        Limit::TorqueRate,
                        t,
                    );
                    if !ok && early_exit {
                        return out;
                    }
                }
            }
            ws.prev_y = dws.regressor;
            ws.prev_qd = s.qd;
        }
    }
    out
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
