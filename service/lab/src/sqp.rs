//! The paper's stop-time search (Scalera et al. 2023, docs/method.md §4), kept
//! as a baseline: a sequential quadratic programme (SQP) capped at a few
//! iterations (10 in the paper), QP subproblems solved by clarabel. It does
//! **not** guarantee that the stop time it returns is feasible; the caller
//! checks it with [`verify_stop`](ssm_core::stop::verify_stop).
//!
//! # Problem
//!
//! ```text
//! min_T  w0·T + w1·|T − T_prev|
//! s.t.   g_{m,i}(T) = util_i(t* + u_m·T; T) − 1 ≤ 0,   u_m = m/M, m = 0..M, joints i
//!        t_min ≤ T ≤ min(t_max, T_rev),   T_rev = −4γ̇*/γ̈* if γ̈* < 0 (no path reversal)
//! ```
//!
//! `util_i` is [`ssm_core::stop::torque_utilization`] (the
//! service's robust enclosure ÷ τ_max) on the stop plan
//! `StopPlan::new(t*, γ*, γ̇*, γ̈*, T)`. The constraint points sit at fixed
//! *fractions* of the stop, so they move with `T`, as in the paper; `u_0 = 0`
//! is the start `t*` (independent of `T`), `u_M = 1` the final standstill
//! (evaluated at rest, where the static Coulomb band applies).
//! Between the points nothing is imposed: that is one reason the result
//! can be infeasible at the controller's setpoints.
//!
//! # Choices
//!
//! The named settings are the fields of [`SqpTuning`].
//!
//! * **Linearisation**: each `g_{m,i}` is linearised in `T` by a central
//!   difference with step `δ = min(fd_step, T/2)` (default `fd_step` =
//!   10 µs), i.e. `g′ ≈ (g(T+δ) − g(T−δ)) / 2δ`, the constraint points moving
//!   with `T ± δ`.
//! * **QP** at iterate `T_k`, in `x = (ΔT, e, s_1..s_C)` with
//!   `C = 7·(M+1)`:
//!   `min w0·ΔT + w1·e + μ·Σ s_j + ½·h·ΔT²` subject to
//!   `g_j + g′_j·ΔT ≤ s_j`, `s_j ≥ 0` (elastic constraints),
//!   `e ≥ ±(T_k + ΔT − T_prev)` (epigraph of the `|·|` term),
//!   `|ΔT| ≤ ρ` (trust region) and `T_k + ΔT ∈ [t_min, min(t_max, T_rev)]`.
//!   The elastic slacks (an ℓ1 exact penalty, weight
//!   `μ = penalty·(w0 + w1)`, default `1000·(w0 + w1)` per unit of
//!   utilisation) keep every QP feasible even when the linearised
//!   constraints cannot be met inside the trust region: the step then
//!   reduces the violation as much as `ρ` allows.
//!   `h = curvature·(w0 + w1)` (default `0.01·(w0 + w1)` per s²) is a small
//!   fixed positive quadratic term; it regularises the QP and bounds the
//!   step when no constraint is active (`|ΔT| = (w0 ± w1)/h`, in practice
//!   the trust region binds). The objective is linear, so at a solution a
//!   constraint (or a bound, or the kink `T = T_prev`) is active and `h`
//!   barely moves the step: near the optimum the iteration is Newton's
//!   method on the active constraint.
//! * **Trust region**: initial `ρ` = `trust_radius` (default 0.1 s). The
//!   step is taken (no merit function: a plain SQP), with one safeguard: a
//!   step that reaches the trust region or a bound on `T` and makes the
//!   largest violation `max(0, max g)` worse is rejected and retried with
//!   `ρ = |ΔT|/2` (the QP counts as an iteration). Steps inside the trust
//!   region (Newton steps on the active constraint) are always taken, so
//!   the overshoot of such a step into a slightly infeasible point is not
//!   rejected.
//!   `ρ` is doubled (up to `t_max − t_min`) when an accepted step reaches it
//!   in the same direction as the previous step, and halved when the step
//!   reverses the direction of the previous one (damps oscillation).
//! * **Start** `T_0 = T_prev` clamped to the bounds. **Stop** after
//!   `max_iterations` QPs, or when `|ΔT| < step_tolerance` (1e-5 s; that
//!   last small step is taken). A QP that fails (solver error, status
//!   other than solved / almost solved, non-finite data or step) is
//!   counted in `qp_failures` and ends the iteration.
//!   The last iterate is returned, feasible or not.
//! * `converged` means: the step fell below `step_tolerance` while not
//!   limited by the trust region, and every constraint point satisfies
//!   `util ≤ 1 + feasibility_tolerance` (a stationary point of the sampled
//!   problem, not of the elastic one).
//! * If the bounds are inconsistent (`t_min > min(t_max, T_rev)`, or not
//!   numbers), no iteration is done and the upper bound `min(t_max, T_rev)`
//!   is returned with `converged = false`: a reversing stop is not a
//!   path-consistent stop.
//!
//! Allocation: a few small vectors per call and the QP's matrices per
//! iteration (a baseline, not the service's check).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use ssm_core::dynamics::DynamicsWorkspace;
use ssm_core::model::RobotModel;
use ssm_core::stop::torque_utilization;
use ssm_shm_types::{JointPath, StopPlan};

/// Settings of the SQP stop-time search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpConfig {
    /// Weight of the stop time `T`, per s (> 0).
    pub w0: f64,
    /// Weight of the change `|T − T_prev|`, per s (> 0).
    pub w1: f64,
    /// Largest number of QP subproblems (10 in the paper).
    pub max_iterations: usize,
    /// `M`: the constraint is imposed at the `M + 1` fractions
    /// `u_m = m/M` of the stop (`m = 0..M`), i.e. at `t*` and at `M` points
    /// uniformly spaced in `(t*, t* + T]`.
    pub constraint_points: usize,
    /// Smallest stop time, s (> 0).
    pub t_min: f64,
    /// Largest stop time, s (≥ `t_min`).
    pub t_max: f64,
}

impl SqpConfig {
    /// The paper's settings (10 iterations, 10 constraint points after
    /// `t*`) with the given weights and bounds.
    pub fn new(w0: f64, w1: f64, t_min: f64, t_max: f64) -> Self {
        Self {
            w0,
            w1,
            max_iterations: 10,
            constraint_points: 10,
            t_min,
            t_max,
        }
    }
}

/// The SQP's numerical settings (module documentation, "Choices");
/// [`sqp_stop_time`] uses [`SqpTuning::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpTuning {
    /// Stop when the QP step `|ΔT|` is below this, s (default 1e-5 s).
    pub step_tolerance: f64,
    /// Largest central-difference step of the linearisation, s (default
    /// 1e-5 s).
    pub fd_step: f64,
    /// Initial trust-region radius `ρ`, s (default 0.1 s).
    pub trust_radius: f64,
    /// `μ ÷ (w0 + w1)`: weight of each elastic slack in the QP objective,
    /// per unit of utilisation, relative to the weights (default 1000).
    pub penalty: f64,
    /// `h ÷ (w0 + w1)`: the quadratic term `½·h·ΔT²` of the QP objective,
    /// per s², relative to the weights (default 0.01).
    pub curvature: f64,
    /// Constraint points count as satisfied (for `converged`) up to
    /// `util ≤ 1 + feasibility_tolerance` (default 1e-6).
    pub feasibility_tolerance: f64,
}

impl Default for SqpTuning {
    fn default() -> Self {
        Self {
            step_tolerance: 1e-5,
            fd_step: 1e-5,
            trust_radius: 0.1,
            penalty: 1e3,
            curvature: 1e-2,
            feasibility_tolerance: 1e-6,
        }
    }
}

/// Result of the SQP stop-time search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqpOutcome {
    /// The last iterate, s (not necessarily feasible).
    pub t_s: f64,
    /// QP subproblems solved or attempted.
    pub iterations: usize,
    /// The step fell below the tolerance at a point that satisfies the
    /// constraint points (see the module documentation).
    pub converged: bool,
    /// QP subproblems that failed (each ends the iteration).
    pub qp_failures: usize,
    /// Largest torque utilisation over the constraint points at `t_s`
    /// (`NaN` when no iteration could be set up).
    pub utilization: f64,
}

/// The state where the stop begins.
#[derive(Clone, Copy)]
struct Start {
    t_star: f64,
    gamma: f64,
    gamma_dot: f64,
    gamma_ddot: f64,
}

/// `g_{m,i}(T) = util_i − 1` at the `points + 1` fractions of the stop,
/// written to `out[m·DOF + i]`.
fn constraints(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    s: Start,
    big_t: f64,
    points: usize,
    out: &mut [f64],
) {
    let plan = StopPlan::new(s.t_star, s.gamma, s.gamma_dot, s.gamma_ddot, big_t);
    for (m, g) in out.chunks_exact_mut(model.dof).enumerate() {
        let u = if points == 0 {
            0.0
        } else {
            m as f64 / points as f64
        };
        // The end is evaluated at rest (`t = ∞`): `t* + T − t*` can round
        // below `T` and give a state with a tiny rate instead.
        let t = if m == points {
            f64::INFINITY
        } else {
            s.t_star + u * big_t
        };
        let util = torque_utilization(model, ws, path, &plan.eval(t));
        for i in 0..model.dof {
            g[i] = util[i] - 1.0;
        }
    }
}

fn max_of(v: &[f64]) -> f64 {
    v.iter().fold(
        f64::NEG_INFINITY,
        |a, &b| if b > a || b.is_nan() { b } else { a },
    )
}

/// One QP of the iteration: the step `ΔT`, or `None` if the solver failed.
#[allow(clippy::too_many_arguments)]
fn qp_step(
    cfg: &SqpConfig,
    tune: &SqpTuning,
    g: &[f64],
    dg: &[f64],
    big_t: f64,
    t_prev: f64,
    rho: f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let c = g.len();
    let n = 2 + c; // ΔT, e, s_1..s_C
    // Rows (A x ≤ b, nonnegative cone on b − A x):
    // 0..C       g′_j ΔT − s_j ≤ −g_j
    // C..2C      −s_j ≤ 0
    // 2C         ΔT − e ≤ T_prev − T
    // 2C+1      −ΔT − e ≤ T − T_prev
    // 2C+2       ΔT ≤ min(ρ, hi − T)
    // 2C+3      −ΔT ≤ min(ρ, T − lo)
    let m = 2 * c + 4;
    let (r_ep, r_up) = (2 * c, 2 * c + 2);
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(2 * c + 4 + 2 * c + 2);
    let mut nzval = Vec::with_capacity(rowval.capacity());
    // Column ΔT.
    colptr.push(0);
    for (j, &d) in dg.iter().enumerate() {
        if d != 0.0 {
            rowval.push(j);
            nzval.push(d);
        }
    }
    rowval.extend_from_slice(&[r_ep, r_ep + 1, r_up, r_up + 1]);
    nzval.extend_from_slice(&[1.0, -1.0, 1.0, -1.0]);
    // Column e.
    colptr.push(rowval.len());
    rowval.extend_from_slice(&[r_ep, r_ep + 1]);
    nzval.extend_from_slice(&[-1.0, -1.0]);
    // Columns s_j.
    for j in 0..c {
        colptr.push(rowval.len());
        rowval.extend_from_slice(&[j, c + j]);
        nzval.extend_from_slice(&[-1.0, -1.0]);
    }
    colptr.push(rowval.len());
    let a = CscMatrix::new(m, n, colptr, rowval, nzval);
    let mut b = Vec::with_capacity(m);
    b.extend(g.iter().map(|&v| -v));
    b.extend(std::iter::repeat_n(0.0, c));
    b.extend_from_slice(&[
        t_prev - big_t,
        big_t - t_prev,
        rho.min(hi - big_t),
        rho.min(big_t - lo),
    ]);
    let mut q = vec![tune.penalty * (cfg.w0 + cfg.w1); n];
    q[0] = cfg.w0;
    q[1] = cfg.w1;
    let mut p_col = vec![1; n + 1];
    p_col[0] = 0;
    let p = CscMatrix::new(
        n,
        n,
        p_col,
        vec![0],
        vec![tune.curvature * (cfg.w0 + cfg.w1)],
    );
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .ok()?;
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        _ => return None,
    }
    let d = *solver.solution.x.first()?;
    d.is_finite().then_some(d)
}

/// The paper's SQP search for the stop time from the state
/// `(t*, γ*, γ̇*, γ̈*)` on `path`, warm-started at `t_prev` (see the module
/// documentation), with the default [`SqpTuning`]. Returns the last
/// iterate, feasible or not.
#[allow(clippy::too_many_arguments)]
pub fn sqp_stop_time(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    t_star: f64,
    gamma: f64,
    gamma_dot: f64,
    gamma_ddot: f64,
    t_prev: f64,
    cfg: &SqpConfig,
) -> SqpOutcome {
    sqp_stop_time_with(
        model,
        ws,
        path,
        t_star,
        gamma,
        gamma_dot,
        gamma_ddot,
        t_prev,
        cfg,
        &SqpTuning::default(),
    )
}

/// [`sqp_stop_time`] with explicit numerical settings.
#[allow(clippy::too_many_arguments)]
pub fn sqp_stop_time_with(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    t_star: f64,
    gamma: f64,
    gamma_dot: f64,
    gamma_ddot: f64,
    t_prev: f64,
    cfg: &SqpConfig,
    tune: &SqpTuning,
) -> SqpOutcome {
    let start = Start {
        t_star,
        gamma,
        gamma_dot,
        gamma_ddot,
    };
    let lo = cfg.t_min;
    let hi = cfg
        .t_max
        .min(StopPlan::max_no_reversal_time(gamma_dot, gamma_ddot));
    let mut out = SqpOutcome {
        t_s: hi,
        iterations: 0,
        converged: false,
        qp_failures: 0,
        utilization: f64::NAN,
    };
    if !(lo > 0.0 && lo <= hi && hi.is_finite()) {
        return out;
    }
    let points = cfg.constraint_points;
    let c = model.dof * (points + 1);
    let (mut g, mut g_plus, mut g_minus, mut dg) =
        (vec![0.0; c], vec![0.0; c], vec![0.0; c], vec![0.0; c]);
    let mut big_t = t_prev.max(lo).min(hi);
    let rho_max = (hi - lo).max(tune.trust_radius);
    let mut rho = tune.trust_radius;
    let mut last_step = 0.0_f64;
    constraints(model, ws, path, start, big_t, points, &mut g);
    let mut slopes_fresh = false;
    for _ in 0..cfg.max_iterations {
        if !slopes_fresh {
            let delta = tune.fd_step.min(0.5 * big_t);
            constraints(model, ws, path, start, big_t + delta, points, &mut g_plus);
            constraints(model, ws, path, start, big_t - delta, points, &mut g_minus);
            for j in 0..c {
                dg[j] = (g_plus[j] - g_minus[j]) / (2.0 * delta);
            }
            slopes_fresh = true;
        }
        out.iterations += 1;
        let finite = g.iter().chain(dg.iter()).all(|v| v.is_finite());
        let step = if finite {
            qp_step(cfg, tune, &g, &dg, big_t, t_prev, rho, lo, hi)
        } else {
            None
        };
        let Some(d) = step else {
            out.qp_failures += 1;
            break;
        };
        let small = d.abs() < tune.step_tolerance;
        let limited = d.abs() >= 0.99 * rho;
        let trial = (big_t + d).max(lo).min(hi);
        // The trial point's constraints, into the (now free) buffer g_plus.
        constraints(model, ws, path, start, trial, points, &mut g_plus);
        let (viol, viol_trial) = (max_of(&g).max(0.0), max_of(&g_plus).max(0.0));
        // The step reaches the trust region or a bound (1 % slack: the QP
        // is solved to interior-point accuracy).
        let (d_lo, d_hi) = ((lo - big_t).max(-rho), (hi - big_t).min(rho));
        let cut = (d_lo < 0.0 && d <= 0.99 * d_lo) || (d_hi > 0.0 && d >= 0.99 * d_hi);
        if cut && (viol_trial > viol || viol_trial.is_nan()) {
            // A step cut by the trust region or a bound made the violation
            // worse: the linear model is not to be trusted that far; retry
            // shorter.
            rho = 0.5 * d.abs();
            continue;
        }
        if limited && d * last_step > 0.0 {
            rho = (2.0 * rho).min(rho_max);
        } else if d * last_step < 0.0 {
            rho *= 0.5;
        }
        last_step = d;
        big_t = trial;
        core::mem::swap(&mut g, &mut g_plus);
        slopes_fresh = false;
        if small {
            out.converged = !limited && max_of(&g) <= tune.feasibility_tolerance;
            break;
        }
    }
    out.t_s = big_t;
    out.utilization = max_of(&g) + 1.0;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ssm_core::stop::{VerifyConfig, VerifyWorkspace, verify_stop};
    use ssm_shm_types::TimingLaw;

    /// Two waypoints: joint 1 sweeps 2.2 rad in 2 s, so at t = 0.9 s the
    /// arm moves fast and the stop is torque limited (joint 2, ≈ 0.15 s).
    const W: [[f64; 7]; 2] = [
        [-1.1, -0.2, 0.0, -1.0, 0.0, 1.2, 0.0],
        [1.1, 0.6, 0.5, -1.6, 0.5, 2.0, 0.8],
    ];
    const T_STAR: f64 = 0.9;

    fn setup() -> (RobotModel, JointPath, Start) {
        let model = RobotModel::panda().expect("model");
        let path = JointPath::rest_to_rest(&W).expect("path");
        let law = TimingLaw::to_rest(0.0, 1.95, 2.05).expect("law");
        let s = law.eval(T_STAR);
        let start = Start {
            t_star: T_STAR,
            gamma: s.gamma,
            gamma_dot: s.gamma_dot,
            gamma_ddot: s.gamma_ddot,
        };
        (model, path, start)
    }

    fn run(
        model: &RobotModel,
        path: &JointPath,
        s: Start,
        t_prev: f64,
        cfg: &SqpConfig,
    ) -> SqpOutcome {
        let mut ws = DynamicsWorkspace::new();
        sqp_stop_time(
            model,
            &mut ws,
            path,
            s.t_star,
            s.gamma,
            s.gamma_dot,
            s.gamma_ddot,
            t_prev,
            cfg,
        )
    }

    /// Largest utilisation over the constraint points, recomputed directly
    /// from the plan (not through `constraints`).
    fn util_at(model: &RobotModel, path: &JointPath, s: Start, big_t: f64, points: usize) -> f64 {
        let mut ws = DynamicsWorkspace::new();
        let plan = StopPlan::new(s.t_star, s.gamma, s.gamma_dot, s.gamma_ddot, big_t);
        let mut worst = 0.0_f64;
        for m in 0..=points {
            let tp = if m == points {
                plan.eval(s.t_star + 10.0 * big_t + 1.0)
            } else {
                plan.eval(s.t_star + big_t * m as f64 / points as f64)
            };
            if m == points {
                assert_eq!(tp.gamma_dot, 0.0);
            }
            let u = torque_utilization(model, &mut ws, path, &tp);
            worst = u.iter().fold(worst, |a, &b| a.max(b));
        }
        worst
    }

    /// Smallest `T` on a 0.5 ms grid from `t_min` whose constraint points
    /// all satisfy `util ≤ 1`.
    fn brute_force(model: &RobotModel, path: &JointPath, s: Start, cfg: &SqpConfig) -> f64 {
        let mut k = 0;
        loop {
            let t = cfg.t_min + 5e-4 * k as f64;
            assert!(t <= cfg.t_max, "no feasible T on the grid");
            if util_at(model, path, s, t, cfg.constraint_points) <= 1.0 {
                return t;
            }
            k += 1;
        }
    }

    #[test]
    fn decreases_a_generous_previous_stop_time_to_a_feasible_one() {
        let (model, path, s) = setup();
        let cfg = SqpConfig::new(1.0, 0.1, 1e-3, 2.0);
        let out = run(&model, &path, s, 0.5, &cfg);
        assert!(out.converged, "{out:?}");
        assert_eq!(out.qp_failures, 0);
        assert!(out.iterations <= cfg.max_iterations);
        assert!(out.t_s < 0.25, "{out:?}");
        let u = util_at(&model, &path, s, out.t_s, cfg.constraint_points);
        assert!(u <= 1.0 + 1e-6, "util {u} at {out:?}");
        assert!((u - out.utilization).abs() < 1e-12);
        // Active: a little shorter violates.
        assert!(util_at(&model, &path, s, out.t_s - 1e-3, cfg.constraint_points) > 1.0);
    }

    #[test]
    fn stays_at_a_feasible_previous_time_when_change_costs_more() {
        let (model, path, s) = setup();
        let cfg = SqpConfig::new(1.0, 2.0, 1e-3, 2.0);
        for t_prev in [0.3, 0.5, 1.2] {
            assert!(util_at(&model, &path, s, t_prev, cfg.constraint_points) < 1.0);
            let out = run(&model, &path, s, t_prev, &cfg);
            assert!(out.converged, "{out:?}");
            // Up to the QP's accuracy (interior point, 1e-8 tolerances).
            assert!((out.t_s - t_prev).abs() < 1e-6, "t_prev {t_prev}: {out:?}");
            assert_eq!(out.iterations, 1);
        }
    }

    #[test]
    fn respects_no_reversal_and_time_bounds() {
        let (model, path, s) = setup();
        let base = SqpConfig::new(1.0, 0.1, 1e-3, 2.0);
        // Decelerating start: the no-reversal bound −4γ̇/γ̈ is below the
        // previous time (and, for the strongest deceleration, below the
        // torque-limited optimum of the cruising state).
        for a0 in [-2.0, -5.0, -20.0] {
            let st = Start {
                gamma_ddot: a0,
                ..s
            };
            let t_rev = -4.0 * st.gamma_dot / a0;
            let out = run(&model, &path, st, 1.5, &base);
            assert!(
                out.t_s <= t_rev && out.t_s >= base.t_min,
                "a0 {a0}: {out:?}"
            );
            assert!(!StopPlan::new(0.0, 0.0, st.gamma_dot, a0, out.t_s).reverses());
        }
        // Lower bound above the optimum: the result sits on it.
        let cfg = SqpConfig {
            t_min: 0.25,
            ..base
        };
        let out = run(&model, &path, s, 0.5, &cfg);
        assert!(out.converged && (out.t_s - 0.25).abs() < 1e-9, "{out:?}");
        // Upper bound below the optimum: the result sits on it, infeasible.
        let cfg = SqpConfig {
            t_max: 0.12,
            ..base
        };
        let out = run(&model, &path, s, 0.5, &cfg);
        assert!(out.t_s <= 0.12 && out.t_s >= 0.12 - 1e-9, "{out:?}");
        assert!(!out.converged && out.utilization > 1.0, "{out:?}");
        // Inconsistent bounds: no iteration, the no-reversal bound.
        let st = Start {
            gamma_ddot: -5.0,
            ..s
        };
        let cfg = SqpConfig { t_min: 0.5, ..base };
        let out = run(&model, &path, st, 1.0, &cfg);
        assert_eq!(out.iterations, 0);
        assert!(!out.converged && (out.t_s - 0.4).abs() < 1e-12, "{out:?}");
    }

    #[test]
    fn lands_next_to_a_brute_force_scan_when_converged() {
        let (model, path, s) = setup();
        for points in [4, 10, 20] {
            let cfg = SqpConfig {
                constraint_points: points,
                ..SqpConfig::new(1.0, 0.1, 1e-3, 2.0)
            };
            let t_scan = brute_force(&model, &path, s, &cfg);
            // From above, and from an infeasible start below: these must
            // converge within the 10 iterations. From far above (1 s, 2 s)
            // the cap may stop it first; when it reports convergence, it
            // must be at the scan's answer too.
            for (t_prev, must) in [
                (0.5, true),
                (0.2, true),
                (0.08, true),
                (1.0, false),
                (2.0, false),
            ] {
                let out = run(&model, &path, s, t_prev, &cfg);
                assert!(
                    out.converged || !must,
                    "M {points} t_prev {t_prev}: {out:?}"
                );
                assert!(
                    !out.converged || (out.t_s - t_scan).abs() < 3e-3,
                    "M {points} t_prev {t_prev}: scan {t_scan} sqp {out:?}"
                );
                assert!(out.t_s >= cfg.t_min && out.t_s <= cfg.t_max);
            }
        }
    }

    #[test]
    fn bad_inputs_do_not_panic() {
        let (model, path, s) = setup();
        let base = SqpConfig::new(1.0, 0.1, 1e-3, 2.0);
        let nan = f64::NAN;
        let _ = run(&model, &path, s, nan, &base);
        let _ = run(
            &model,
            &path,
            Start {
                gamma_dot: nan,
                ..s
            },
            0.5,
            &base,
        );
        let _ = run(
            &model,
            &path,
            Start {
                gamma_ddot: nan,
                ..s
            },
            0.5,
            &base,
        );
        let out = run(
            &model,
            &path,
            s,
            0.5,
            &SqpConfig {
                t_min: 1.0,
                t_max: 0.5,
                ..base
            },
        );
        assert_eq!(out.iterations, 0);
        let out = run(&model, &path, s, 0.5, &SqpConfig { t_min: 0.0, ..base });
        assert_eq!(out.iterations, 0);
        let out = run(
            &model,
            &path,
            s,
            0.5,
            &SqpConfig {
                max_iterations: 0,
                ..base
            },
        );
        assert!(out.t_s == 0.5 && out.iterations == 0 && out.utilization < 1.0);
        let out = run(
            &model,
            &path,
            s,
            0.5,
            &SqpConfig {
                constraint_points: 0,
                ..base
            },
        );
        assert!(out.t_s >= base.t_min);
    }

    /// The SQP's result checked at every 1 kHz setpoint (prints the numbers;
    /// run with `--nocapture`).
    #[test]
    fn result_checked_by_the_verifier() {
        let (model, path, s) = setup();
        let cfg = SqpConfig::new(1.0, 0.1, 1e-3, 2.0);
        let out = run(&model, &path, s, 0.5, &cfg);
        let plan = StopPlan::new(s.t_star, s.gamma, s.gamma_dot, s.gamma_ddot, out.t_s);
        let vcfg = VerifyConfig {
            dt: 0.001,
            limits: ssm_core::stop::LimitSet::Torque,
            check_torque_rate: false,
        };
        let v = verify_stop(
            &model,
            &mut VerifyWorkspace::new(),
            &path,
            &plan,
            0.0,
            &vcfg,
            false,
        );
        // Count the violating setpoints: the grid times in (t*, t* + T), and
        // the two ends, as the verifier checks them.
        let mut ws = DynamicsWorkspace::new();
        let end = s.t_star + out.t_s;
        let mut times = vec![s.t_star];
        let mut k = (s.t_star / 0.001).floor() as i64 + 1;
        while (k as f64) * 0.001 < end {
            times.push(k as f64 * 0.001);
            k += 1;
        }
        times.push(end);
        let violating = times
            .iter()
            .filter(|&&t| {
                let u = torque_utilization(&model, &mut ws, &path, &plan.eval(t));
                u.iter().any(|&x| x > 1.0 || x.is_nan())
            })
            .count();
        println!(
            "SQP: T = {:.6} s, iterations {}, converged {}, constraint-point util {:.6}; \
             verifier: feasible {}, utilization {:.6}, setpoints {}, violating {violating}, first {:?}",
            out.t_s,
            out.iterations,
            out.converged,
            out.utilization,
            v.feasible,
            v.utilization,
            v.setpoints,
            v.violation
        );
        assert_eq!(v.intervals as usize, times.len() - 1);
        // Verified over every instant implies feasible at every setpoint.
        assert!(!v.feasible || violating == 0);
    }
}
