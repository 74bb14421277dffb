//! The robust time-optimal path-consistent stop: the physical reference.
//!
//! The service stops along the joint path `q(γ)` with the quintic timing
//! law of docs/method.md §2. As a reference, this module computes the minimum
//! stop time with a **free** timing law along the same path and under the
//! same robust torque limits: from `γ*` with rate `γ̇* = v₀ > 0`, come to
//! rest (`γ̇ = 0`) anywhere further along the path (free end point, no
//! reversal) so that, at every checked point, every parameter set of the
//! uncertainty box needs at most `τ_max` in magnitude. No jerk limit, and
//! the start acceleration `γ̈*` is free (the timing law may jump in `γ̈`):
//! it is a lower bound for every stop law, the quintic included.
//!
//! # Problem (Verscheure et al. 2009, in `b = γ̇²`, `a = γ̈`)
//!
//! For a stop distance `D`, split into `N = grid_points − 1` equal
//! intervals, `γ_k = γ* + k D/N`, `Δ = D/N`: unknowns `b_k` at the grid
//! points, `a_k` constant on interval `k` (so `b` is linear in `γ` there),
//! and
//!
//! ```text
//! min  T = Σ_k 2Δ d_k
//! s.t. b_0 = v₀²,  b_N = 0,  b_{k+1} − b_k = 2 a_k Δ,  b_k ≥ 0 (no reversal)
//!      c_k² ≤ b_k                      (c_k ≤ √b_k: a second-order cone)
//!      d_k (c_k + c_{k+1}) ≥ 1          (rotated cone: d_k ≥ 1/(√b_k + √b_{k+1}))
//!      (a_k, b_k) ∈ F(γ_k),  (a_k, b_{k+1}) ∈ F(γ_{k+1})
//! ```
//!
//! `2Δ/(√b_k + √b_{k+1})` is the exact time of an interval of constant
//! `γ̈`; the torque is imposed at both ends of every interval, i.e. at
//! every grid point with both one-sided accelerations. The programme is
//! solved by clarabel in scaled unknowns (`b/v₀²`, `2Δa/v₀²`, `c/v₀`, `v₀d`,
//! the fixed ends substituted, tolerances 1e-9).
//!
//! # The feasible set `F(γ)` at a grid point
//!
//! At fixed `γ` the regressor is affine in `(a, b)`:
//! `Y = Y0 + a (Y(q,0,q′) − Y0) + b (Y(q,q′,q″) − Y0)`, `Y0 = Y(q,0,0)`.
//! Both enclosures of the crate are convex piecewise-linear functions of
//! the regressor row, hence of `(a, b)`; [`TimeOptimalConfig::enclosure`]
//! chooses one:
//!
//! * [`Enclosure::Service`] (default): the service's own enclosure
//!   ([`robust_torque_bounds`]), encoded *exactly*: per body
//!   `Y_I·I_mid ± Σ|Y_I|·I_rad + max(m_lo g, m_hi g)` with `g` the
//!   centred-form bound of the centre-of-mass term (sums of `|·|` and
//!   `max(·, 0)` of affine forms, composed with a nondecreasing convex
//!   map as `m ≥ 0`). The reference then sees exactly what the service
//!   verifies (`verify_stop`).
//! * [`Enclosure::BaryBox`]: `±Σ Y·mid + Σ |Y|·rad` ([`bary_box_bounds`]).
//!   The service's enclosure is tighter than the barycentric box, so this
//!   reference is conservative with respect to the service (here its
//!   `t_s` is about 0.6 % longer).
//!
//! Both include the enclosures' rounding pad (`1e-12 · Σ|Y||π|`); the limit
//! used is `τ_max (1 − 1e-6)`, a margin that absorbs the solver's
//! tolerance.
//!
//! `F(γ) = {(a, b): H_i±(a, b) ≤ τ_max,i ∀ i}` is then a convex polygon with
//! many short edges. The programme uses an **inner** polygon: exact
//! boundary points of `F` on a few levels of `b` — for the lower end of
//! the `a`-interval (the braking limit) at `b = 0`, `(2v₀)²` and
//! `b̄ + {0, ±0.03, ±0.1, ±0.3} v₀²` around a reference profile `b̄`, for
//! the upper end at `0`, `b̄`, `v₀²`, `(2v₀)²` — each found by Newton's
//! method on the convex piecewise-linear worst violation, which from
//! outside the interval never overshoots and ends on the active piece
//! (exact to 1e-12). Their convex hull lies in `F` by convexity, so its
//! edges (about 10 per point) are sound linear constraints; it loses the
//! slivers between the levels (conservative), reported as
//! [`TimeOptimalStop::polygon_gap`]: the final re-solve puts the levels at
//! the optimum's own `b_k`, and the gap there is below 1e-6. Speeds above
//! `2 v₀` are not considered (a restriction, never binding for a stop).
//! At the start and the final standstill `b` is fixed and the `a`-interval
//! is exact.
//!
//! # Friction (joint `i`, moving forward, `q̇_i = q′_i √b`)
//!
//! Coulomb `[β_c] sign(q′_i)` is exact (the static band `[−β_c, β_c]` at
//! the final standstill, as in the enclosures). The viscous term
//! `[β_v] q′_i √b` adds `κ √b` to one side of the torque bound with `κ > 0`
//! (concave in `b`, not convex as a constraint) and to the other with
//! `κ < 0` (convex). Both are bounded from above, soundly:
//!
//! * `κ > 0`: the tangent `√b ≤ (b + β²)/(2β)` at `β = max(√b̄, 0.1 v₀)`,
//!   with the reference profile `b̄`: first the constant-deceleration
//!   profile `v₀² (1 − k/N)`, then, at the best distance, the optimum
//!   itself (one more solve, kept if better);
//! * `κ < 0`: `√b ≥ g(b)`, the piecewise-linear interpolant of `√b` at
//!   `√b = m v₀/8`, `m = 0..16`, constant above `(2 v₀)²` (concave and below
//!   `√b`), so `κ g(b)` is convex piecewise linear.
//!
//! So the friction is conservative, never optimistic; the margin it costs
//! at the optimum is [`TimeOptimalStop::friction_margin`] (≈ 4e-3 N m on the
//! test path, against limits of 12–87 N m).
//!
//! # Free end: the search over `D`
//!
//! For a fixed `D` the programme is convex; `T(D)` is `+∞` below the
//! shortest stopping distance `D_min` and is taken unimodal above it.
//!
//! 1. `D_min` by bisection to `tolerance · D` on `(0, D_max]`,
//!    `D_max = min(max_distance, 1 − γ*)`, bracketed from `4 ×` the
//!    distance of braking at the start's limit. Feasibility is decided
//!    without the cone solver, by forward reachability of `b` on the
//!    polygons (an interval per grid point; each step a two-variable LP in
//!    `(b_k, b_{k+1})` solved by clipping), exact for these constraints.
//! 2. The programme is solved just above `D_min`, and at `1.02` and
//!    `1.25 ×` that distance. If `T` grows (the usual case: braking at the
//!    limit all the way is optimal), the optimum is at `D_min`.
//! 3. Otherwise (braking later pays, e.g. where the path allows harder
//!    braking further on) golden-section search on `[D_min, 4 D_min]`,
//!    widened while the best distance lies in its top 10 %.
//!
//! The best verified solve is returned; a non-unimodal `T(D)` could hide a
//! better distance (never a worse result than the stops found). Typically
//! 4 cone solves and ~14 reachability checks per call.
//!
//! # Verification and discretisation
//!
//! Every solution is integrated from its accelerations (`b_k ≥ 0`, rest at
//! the end exactly) and checked at every grid point, with both one-sided
//! accelerations, with the chosen enclosure itself ([`bary_box_bounds`] /
//! [`robust_torque_bounds`], exact `√b`); one above a limit is rejected.
//! Between the grid points (constant `γ̈`, `b` linear) the torque is not
//! imposed, which makes the discrete optimum potentially optimistic as a
//! continuous stop; the piecewise-constant `γ̈` makes it conservative. On
//! the test path (`N = 50`) the enclosure between grid points stays below
//! the limit (utilisation 0.999994 at 8 samples per interval) and `t_s`
//! falls by 0.08 % from `N = 25` to `N = 50` and by 0.06 % from 50 to 100:
//! the coarse grid errs on the conservative side, by < 0.1 %.
//!
//! Cost: about 0.1 s per call in release on the test path (`N = 50`).
//! A reporting tool, it allocates freely.

mod affine;
mod clip;
mod hull;
mod lower_bound;
mod programme;
mod search;

use affine::*;
use clip::*;
use hull::*;
pub use lower_bound::{
    FARTHER, LEVELS, POINTS, StopLowerBound, deceleration_capacity, max_deceleration_stop,
    phase_plane_stop, stop_time_lower_bound,
};
use programme::*;
pub use search::time_optimal_stop;
use search::*;

use core::ops::{Add, Mul, Neg, Sub};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use ssm_core::dynamics::{
    DynamicsWorkspace, ROUNDING_PAD, bary_box_bounds, body_motion, regressor, robust_torque_bounds,
};
use ssm_core::model::{MAX_BODIES, NUM_BARY, RobotModel};
use ssm_shm_types::{JointPath, MAX_DOF};

/// Which torque enclosure the reference keeps within the limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Enclosure {
    /// The service's enclosure ([`robust_torque_bounds`]), encoded exactly.
    #[default]
    Service,
    /// The barycentric box ([`bary_box_bounds`]): wider, so conservative
    /// with respect to the service's enclosure.
    BaryBox,
}

/// Settings of [`time_optimal_stop`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeOptimalConfig {
    /// Grid points along the stop distance, both ends included (≥ 3).
    pub grid_points: usize,
    /// Largest stop distance searched, in `γ` (also capped at the path
    /// end `1 − γ*`). A few times the quintic stop's distance is plenty;
    /// the search starts near the shortest braking distance anyway.
    pub max_distance: f64,
    /// Relative resolution of the stop distance: the bisection for the
    /// shortest feasible distance (and any golden-section search) stops
    /// at a bracket of `tolerance · D` (in `(0, 1)`).
    pub tolerance: f64,
    /// The torque enclosure kept within the limits.
    pub enclosure: Enclosure,
}

impl Default for TimeOptimalConfig {
    fn default() -> Self {
        Self {
            grid_points: 51,
            max_distance: 0.25,
            tolerance: 1e-3,
            enclosure: Enclosure::Service,
        }
    }
}

/// The optimal stop and its profile on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeOptimalStop {
    /// Minimum stop time found, s.
    pub t_s: f64,
    /// Its stop distance along the path, in `γ`.
    pub distance: f64,
    /// Cone programmes solved.
    pub solves: usize,
    /// Grid points `γ_k`, `k = 0..N`.
    pub gamma: Vec<f64>,
    /// `γ̇²` at the grid points (`v₀²` first, 0 last), 1/s².
    pub rate_sq: Vec<f64>,
    /// `γ̈` on each interval `[γ_k, γ_{k+1}]` (length `N`), 1/s².
    pub accel: Vec<f64>,
    /// Time at the grid points from the start of the stop, s (last = `t_s`).
    pub time: Vec<f64>,
    /// Largest enclosure torque ÷ limit over the grid points (both
    /// one-sided accelerations), with the configured enclosure.
    pub utilization: f64,
    /// Largest conservative margin the friction linearisation costs at
    /// the optimum, N m.
    pub friction_margin: f64,
    /// Largest relative gap between the inner polygons' `γ̈`-interval and
    /// the exact one at the optimum's grid points (conservatism of the
    /// polygons, ≥ 0).
    pub polygon_gap: f64,
    /// Probes whose solution failed the verification (solver inaccuracy).
    pub rejected: usize,
}

/// Why no reference stop could be computed.
#[derive(Debug, thiserror::Error)]
pub enum TimeOptimalError {
    /// An argument is out of range (non-finite, `γ̇* ≤ 0`, `γ* ∉ [0, 1)`,
    /// fewer than 3 grid points, non-positive distance or tolerance).
    #[error("invalid input: {0}")]
    BadInput(&'static str),
    /// At the start state no path acceleration keeps the enclosure within
    /// the limits: no stop (of any kind) is feasible from there.
    #[error(
        "the start state (γ = {gamma}, γ̇ = {gamma_dot}) exceeds the torque limits for every path acceleration"
    )]
    StartInfeasible {
        /// `γ*`.
        gamma: f64,
        /// `γ̇*`, 1/s.
        gamma_dot: f64,
    },
    /// No stop distance up to the limit gave a feasible, verified stop.
    #[error("no torque-feasible stop found within a path distance of {max_distance}")]
    Infeasible {
        /// The distance limit searched, in `γ`.
        max_distance: f64,
    },
    /// The convex solver rejected the problem data (its message).
    #[error("convex solver setup failed: {0}")]
    Solver(String),
    /// The search for a boundary point of the feasible `(γ̈, γ̇²)` set at a
    /// grid point did not converge (Newton step limit reached).
    #[error("feasible-set construction did not converge at γ = {gamma}")]
    Polygon {
        /// The grid point, `γ`.
        gamma: f64,
    },
}

/// Relative tightening of the torque limit inside the programme.
const LIMIT_MARGIN: f64 = 1e-6;
/// A boundary point is accepted when its violation is at most this
/// (relative to `τ_max`, against the tightened limit).
const ROOT_TOL: f64 = 1e-12;
/// Verification threshold of a candidate (utilisation above 1).
const VERIFY_TOL: f64 = 0.0;
/// Half-width of the search range in `a = γ̈`, 1/s².
const A_BOX: f64 = 1e6;
/// Cap on `γ̇ / v₀` (the top level of the polygons).
const SPEED_CAP: f64 = 2.0;
/// Chord nodes of the `√b` lower bound: `√b = m v₀ / CHORD_DIV`, `m ≤ CHORD_NODES`.
const CHORD_NODES: usize = 16;
const CHORD_DIV: f64 = 8.0;
/// Floor of the tangent point of the `√b` upper bound, relative to `v₀`.
const TANGENT_FLOOR: f64 = 0.1;
/// Levels of the lower boundary around the reference `b̄`, in units of `v₀²`
/// (plus `0` and the top `(SPEED_CAP v₀)²`).
const LEVEL_OFFSETS: [f64; 7] = [-0.3, -0.1, -0.03, 0.0, 0.03, 0.1, 0.3];
/// Relative offset of a warm start from the neighbouring boundary point.
const WARM_STEP: f64 = 1e-3;
/// Newton steps per boundary point before giving up.
const MAX_NEWTON: usize = 200;
/// Feasibility and gap tolerances of the cone solver.
const SOLVER_TOL: f64 = 1e-9;
/// Golden-section iterations cap.
const MAX_GOLDEN: usize = 200;
/// Cone solves tried just above the shortest feasible distance.
const SOLVE_TRIES: usize = 5;
/// Relative distance increments at which `T` is checked to grow beyond
/// the shortest feasible distance.
const SLOPE_CHECKS: [f64; 2] = [0.02, 0.25];
/// First bracket of the distance: this many times the distance of braking
/// at the start's limit throughout; widened by this factor while the best
/// distance lies in its top 10 %.
const BRACKET: f64 = 4.0;

#[cfg(test)]
mod tests;
