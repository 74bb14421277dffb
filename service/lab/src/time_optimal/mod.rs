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

use core::ops::{Add, Mul, Neg, Sub};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use ssm_core::dynamics::{
    DynamicsWorkspace, ROUNDING_PAD, bary_box_bounds, body_motion, regressor, robust_torque_bounds,
};
use ssm_core::model::{NUM_BARY, NUM_BODIES, RobotModel};
use ssm_shm_types::{DOF, JointPath};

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

/// An affine function of `(a, b)` with its value at the current point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Aff {
    v: f64,
    a: f64,
    b: f64,
}

impl Add for Aff {
    type Output = Aff;
    #[inline]
    fn add(self, o: Aff) -> Aff {
        Aff {
            v: self.v + o.v,
            a: self.a + o.a,
            b: self.b + o.b,
        }
    }
}

impl Sub for Aff {
    type Output = Aff;
    #[inline]
    fn sub(self, o: Aff) -> Aff {
        Aff {
            v: self.v - o.v,
            a: self.a - o.a,
            b: self.b - o.b,
        }
    }
}

impl Neg for Aff {
    type Output = Aff;
    #[inline]
    fn neg(self) -> Aff {
        Aff {
            v: -self.v,
            a: -self.a,
            b: -self.b,
        }
    }
}

impl Mul<f64> for Aff {
    type Output = Aff;
    #[inline]
    fn mul(self, k: f64) -> Aff {
        Aff {
            v: self.v * k,
            a: self.a * k,
            b: self.b * k,
        }
    }
}

impl Aff {
    const ZERO: Aff = Aff {
        v: 0.0,
        a: 0.0,
        b: 0.0,
    };

    #[inline]
    fn constant(v: f64) -> Aff {
        Aff { v, a: 0.0, b: 0.0 }
    }

    /// The piece of `|x|` active at the current point.
    #[inline]
    fn abs(self) -> Aff {
        if self.v >= 0.0 { self } else { -self }
    }

    /// The piece of `max(x, 0)` active at the current point.
    #[inline]
    fn pos(self) -> Aff {
        if self.v >= 0.0 { self } else { Aff::ZERO }
    }

    /// The piece of `max(lo·x, hi·x)` active at the current point.
    #[inline]
    fn max_scaled(self, lo: f64, hi: f64) -> Aff {
        if lo * self.v >= hi * self.v {
            self * lo
        } else {
            self * hi
        }
    }
}

/// Upper bound of `κ √b + c` (see the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct FricBound {
    kappa: f64,
    c: f64,
    /// Tangent point `√b̄` (used when `κ > 0`).
    beta: f64,
    /// Spacing of the chord nodes in `√b` (used when `κ < 0`).
    step: f64,
}

impl FricBound {
    /// The active affine piece of the bound at `b`.
    fn eval(&self, b: f64) -> Aff {
        if self.kappa > 0.0 {
            let beta = self.beta;
            Aff {
                v: self.kappa * (b + beta * beta) / (2.0 * beta) + self.c,
                a: 0.0,
                b: self.kappa / (2.0 * beta),
            }
        } else if self.kappa < 0.0 {
            let top = self.step * CHORD_NODES as f64;
            if b >= top * top {
                return Aff::constant(self.kappa * top + self.c);
            }
            let m = ((b.max(0.0).sqrt() / self.step).floor() as usize).min(CHORD_NODES - 1);
            let (u0, u1) = (m as f64 * self.step, (m + 1) as f64 * self.step);
            let slope = 1.0 / (u0 + u1);
            let g = u0 + (b - u0 * u0) * slope;
            Aff {
                v: self.kappa * g + self.c,
                a: 0.0,
                b: self.kappa * slope,
            }
        } else {
            Aff::constant(self.c)
        }
    }

    /// Bound minus the exact term at `b ≥ 0` (≥ 0).
    fn margin(&self, b: f64) -> f64 {
        self.eval(b).v - (self.kappa * b.max(0.0).sqrt() + self.c)
    }
}

/// The torque bounds at one grid point as functions of `(a, b)`.
struct PointModel {
    /// `rows[i][j][k] = (Y0, Y_a, Y_b)`: `Y_ijk = Y0 + a Y_a + b Y_b`.
    rows: [[[[f64; 3]; NUM_BARY]; NUM_BODIES]; DOF],
    /// Per joint: friction bound of the upper side and of the negated
    /// lower side.
    fric: [[FricBound; 2]; DOF],
}

impl PointModel {
    /// Regressor pieces and friction bounds at path point `gamma`, with
    /// the tangent of the viscous bound at `b_ref`; `at_rest` for the
    /// final standstill (static Coulomb band).
    fn new(
        model: &RobotModel,
        ws: &mut DynamicsWorkspace,
        path: &JointPath,
        gamma: f64,
        v0: f64,
        b_ref: f64,
        at_rest: bool,
    ) -> Self {
        let p = path.eval(gamma);
        let zero = [0.0; DOF];
        body_motion(model, &p.q, &zero, &zero, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        let y0 = ws.regressor.y;
        body_motion(model, &p.q, &zero, &p.dq, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        let ya = ws.regressor.y;
        body_motion(model, &p.q, &p.dq, &p.ddq, &mut ws.motion);
        regressor(&ws.motion, &mut ws.regressor);
        let yb = ws.regressor.y;
        let mut rows = [[[[0.0; 3]; NUM_BARY]; NUM_BODIES]; DOF];
        for i in 0..DOF {
            for j in i..NUM_BODIES {
                for k in 0..NUM_BARY {
                    let c = y0[i][j][k];
                    rows[i][j][k] = [c, ya[i][j][k] - c, yb[i][j][k] - c];
                }
            }
        }
        let beta = b_ref.max(0.0).sqrt().max(TANGENT_FLOOR * v0);
        let step = v0 / CHORD_DIV;
        let mut fric = [[FricBound::default(); 2]; DOF];
        for i in 0..DOF {
            let f = &model.uncertainty.friction[i];
            let d = p.dq[i];
            let bound = |kappa: f64, c: f64| FricBound {
                kappa,
                c,
                beta,
                step,
            };
            if at_rest || d == 0.0 {
                let c = f.coulomb.mag();
                fric[i] = [bound(0.0, c), bound(0.0, c)];
            } else {
                let ad = d.abs();
                // Friction = s (β_v |q′| √b + β_c), s = sign(q′).
                let (hi_v, hi_c, lo_v, lo_c) = if d > 0.0 {
                    (f.viscous.hi, f.coulomb.hi, f.viscous.lo, f.coulomb.lo)
                } else {
                    (-f.viscous.lo, -f.coulomb.lo, -f.viscous.hi, -f.coulomb.hi)
                };
                fric[i] = [bound(hi_v * ad, hi_c), bound(-lo_v * ad, -lo_c)];
            }
        }
        Self { rows, fric }
    }

    /// Regressor row `(i, j)` at `(a, b)`.
    #[inline]
    fn row(&self, i: usize, j: usize, a: f64, b: f64) -> [Aff; NUM_BARY] {
        core::array::from_fn(|k| {
            let [c, ca, cb] = self.rows[i][j][k];
            Aff {
                v: c + ca * a + cb * b,
                a: ca,
                b: cb,
            }
        })
    }

    /// `[H_i+, H_i−]` per joint at `(a, b)`: the upper enclosure end and
    /// the negated lower end, with their active affine pieces.
    fn eval(&self, model: &RobotModel, enc: Enclosure, a: f64, b: f64) -> [[Aff; 2]; DOF] {
        let bb = &model.bary;
        let t = &model.tables;
        core::array::from_fn(|i| {
            let (mut hp, mut hn, mut mag) = (Aff::ZERO, Aff::ZERO, Aff::ZERO);
            for j in i..NUM_BODIES {
                let row = self.row(i, j, a, b);
                for k in 0..NUM_BARY {
                    mag = mag + row[k].abs() * bb.mag[j][k];
                }
                match enc {
                    Enclosure::BaryBox => {
                        for k in 0..NUM_BARY {
                            let m = row[k] * bb.mid[j][k];
                            let r = row[k].abs() * bb.rad[j][k];
                            hp = hp + m + r;
                            hn = hn - m + r;
                        }
                    }
                    Enclosure::Service => {
                        let (mut c, mut r) = (Aff::ZERO, Aff::ZERO);
                        for k in 0..6 {
                            c = c + row[4 + k] * t.i_mid[j][k];
                            r = r + row[4 + k].abs() * t.i_rad[j][k];
                        }
                        let (g_hi, neg_g_lo) = g_range_aff(&row, t.c_mid[j], t.c_rad[j]);
                        let (m_lo, m_hi) = (t.m_lo[j], t.m_hi[j]);
                        hp = hp + c + r + g_hi.max_scaled(m_lo, m_hi);
                        hn = hn - c + r + neg_g_lo.max_scaled(m_lo, m_hi);
                    }
                }
            }
            let pad = mag * ROUNDING_PAD + Aff::constant(f64::MIN_POSITIVE);
            [
                hp + pad + self.fric[i][0].eval(b),
                hn + pad + self.fric[i][1].eval(b),
            ]
        })
    }
}

/// `g(c₀)` of [`robust_torque_bounds`] (the centre-of-mass term at the
/// box midpoint), linear in the row.
#[inline]
fn g_center(row: &[Aff; NUM_BARY], c: [f64; 3]) -> Aff {
    let [x, y, z] = c;
    let (ym, hx, hy, hz) = (row[0], row[1], row[2], row[3]);
    let (ixx, ixy, ixz, iyy, iyz, izz) = (row[4], row[5], row[6], row[7], row[8], row[9]);
    let (ax, ay, az) = (iyy + izz, ixx + izz, ixx + iyy);
    ym + hx * x + hy * y + hz * z + ax * (x * x) + ay * (y * y) + az * (z * z)
        - ixy * (x * y)
        - ixz * (x * z)
        - iyz * (y * z)
}

/// The upper end `g_hi` and the negated lower end `−g_lo` of the
/// centred-form range of `g` over the centre-of-mass box (the same
/// formula as the service's enclosure), as active affine pieces. Both are
/// convex piecewise-linear functions of the row.
#[inline]
fn g_range_aff(row: &[Aff; NUM_BARY], c: [f64; 3], r: [f64; 3]) -> (Aff, Aff) {
    let [x, y, z] = c;
    let [rx, ry, rz] = r;
    let (hx, hy, hz) = (row[1], row[2], row[3]);
    let (ixx, ixy, ixz, iyy, iyz, izz) = (row[4], row[5], row[6], row[7], row[8], row[9]);
    let (ax, ay, az) = (iyy + izz, ixx + izz, ixx + iyy);
    let g0 = g_center(row, c);
    let grad = [
        hx + ax * (2.0 * x) - ixy * y - ixz * z,
        hy + ay * (2.0 * y) - ixy * x - iyz * z,
        hz + az * (2.0 * z) - ixz * x - iyz * y,
    ];
    let lin = grad[0].abs() * rx + grad[1].abs() * ry + grad[2].abs() * rz;
    let cross = ixy.abs() * (rx * ry) + ixz.abs() * (rx * rz) + iyz.abs() * (ry * rz);
    let q_hi = ax.pos() * (rx * rx) + ay.pos() * (ry * ry) + az.pos() * (rz * rz) + cross;
    let neg_q_lo =
        (-ax).pos() * (rx * rx) + (-ay).pos() * (ry * ry) + (-az).pos() * (rz * rz) + cross;
    (g0 + lin + q_hi, -g0 + lin + neg_q_lo)
}

/// The half-plane `ca·a + cb·b ≤ r`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HalfPlane {
    ca: f64,
    cb: f64,
    r: f64,
}

/// Worst relative violation `max_i± (H_i± − τ_lim,i)/τ_max,i` at
/// `(a, b)` and its slope in `a` (a subgradient of that convex function).
fn violation(pm: &PointModel, model: &RobotModel, enc: Enclosure, a: f64, b: f64) -> (f64, f64) {
    let h = pm.eval(model, enc, a, b);
    let mut worst = (f64::NEG_INFINITY, 0.0);
    for i in 0..DOF {
        let tau = model.limits.tau_max[i];
        let lim = tau * (1.0 - LIMIT_MARGIN);
        for s in &h[i] {
            let w = (s.v - lim) / tau;
            if w > worst.0 || w.is_nan() {
                worst = (w, s.a / tau);
            }
        }
    }
    worst
}

/// The end of the feasible `a`-interval at the level `b`: its lower end
/// for `dir = −1`, its upper end for `dir = +1`; `None` if the level is
/// infeasible within `|a| ≤ A_BOX`. Newton's method on the convex
/// piecewise-linear violation from outside the interval: every tangent
/// root stays outside (or on) the boundary, and the iteration ends on the
/// active piece, so the result is feasible to `ROOT_TOL`. `warm` is a
/// guess of the end (the neighbouring grid point's).
#[allow(clippy::too_many_arguments)]
fn boundary(
    pm: &PointModel,
    model: &RobotModel,
    enc: Enclosure,
    b: f64,
    dir: f64,
    warm: Option<f64>,
    gamma: f64,
) -> Result<Option<f64>, TimeOptimalError> {
    let f = |a: f64| violation(pm, model, enc, a, b);
    let far = dir * A_BOX;
    let mut a = match warm {
        Some(w) if w.is_finite() && w.abs() < A_BOX => w + dir * WARM_STEP * (1.0 + w.abs()),
        _ => far,
    };
    let (mut w, mut s) = f(a);
    if w <= ROOT_TOL {
        // Inside: walk outwards until outside.
        let mut step = WARM_STEP * (1.0 + a.abs());
        loop {
            let next = a + dir * step;
            if dir * next >= A_BOX {
                let (wf, sf) = f(far);
                if wf <= ROOT_TOL {
                    return Ok(Some(far));
                }
                (a, w, s) = (far, wf, sf);
                break;
            }
            let (wn, sn) = f(next);
            if wn > ROOT_TOL {
                (a, w, s) = (next, wn, sn);
                break;
            }
            a = next;
            step *= 4.0;
        }
    }
    if !(dir * s > 0.0) {
        // Outside on the wrong side (or an empty level): start from the far end.
        if a == far {
            return Ok(None);
        }
        a = far;
        (w, s) = f(a);
        if w <= ROOT_TOL {
            return Ok(Some(far));
        }
        if !(dir * s > 0.0) {
            return Ok(None);
        }
    }
    for _ in 0..MAX_NEWTON {
        a -= w / s;
        (w, s) = f(a);
        if w <= ROOT_TOL {
            return Ok(Some(a));
        }
        if !(dir * s > 0.0) {
            return Ok(None);
        }
    }
    Err(TimeOptimalError::Polygon { gamma })
}

/// Lower end of the `a`-interval of the polygon `planes` at level `b`
/// (`dir = −1`) or its upper end (`dir = +1`); `None` if empty.
fn polygon_end(planes: &[HalfPlane], b: f64, dir: f64) -> Option<f64> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for h in planes {
        let r = h.r - h.cb * b;
        if h.ca > 0.0 {
            hi = hi.min(r / h.ca);
        } else if h.ca < 0.0 {
            lo = lo.max(r / h.ca);
        } else if r < 0.0 {
            return None;
        }
    }
    (lo <= hi).then_some(if dir < 0.0 { lo } else { hi })
}

/// The inner polygon of `F(γ)` at one grid point.
#[derive(Debug, Clone, Default)]
struct PointSet {
    /// Its half-planes.
    planes: Vec<HalfPlane>,
    /// Boundary points `(b, a)` of the lower and the upper end of the
    /// `a`-interval, by increasing `b` (warm start of the next point).
    chains: [Vec<(f64, f64)>; 2],
}

/// Linear interpolation of a chain `(b, a)` at `b` (clamped at its ends).
fn interpolate(chain: &[(f64, f64)], b: f64) -> Option<f64> {
    let first = chain.first()?;
    if b <= first.0 {
        return Some(first.1);
    }
    for w in chain.windows(2) {
        let ((b0, a0), (b1, a1)) = (w[0], w[1]);
        if b <= b1 {
            return Some(if b1 > b0 {
                a0 + (a1 - a0) * (b - b0) / (b1 - b0)
            } else {
                a1
            });
        }
    }
    chain.last().map(|p| p.1)
}

/// Convex hull (counter-clockwise, no repeated or collinear points) of
/// points `(a, b)`: Andrew's monotone chain.
fn hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    pts.dedup_by(|p, q| {
        (p.0 - q.0).abs() <= 1e-12 * (1.0 + q.0.abs())
            && (p.1 - q.1).abs() <= 1e-12 * (1.0 + q.1.abs())
    });
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), p: (f64, f64), q: (f64, f64)| {
        (p.0 - o.0) * (q.1 - o.1) - (p.1 - o.1) * (q.0 - o.0)
    };
    let chain = |it: &mut dyn Iterator<Item = (f64, f64)>| {
        let mut c: Vec<(f64, f64)> = Vec::new();
        for p in it {
            while c.len() >= 2 && cross(c[c.len() - 2], c[c.len() - 1], p) <= 0.0 {
                c.pop();
            }
            c.push(p);
        }
        c.pop();
        c
    };
    let mut out = chain(&mut pts.iter().copied());
    out.extend(chain(&mut pts.iter().rev().copied()));
    out
}

/// The inner polygon of the feasible set `F(γ)` at one grid point: the
/// convex hull of exact boundary points at the levels `levels[0]` (lower
/// end of the `a`-interval) and `levels[1]` (upper end), as half-planes;
/// `None` if it is empty. With `fixed_b` only that level is used and the
/// result is the exact interval. `warm`: the neighbouring point's set.
#[allow(clippy::too_many_arguments)]
fn point_set(
    pm: &PointModel,
    model: &RobotModel,
    enc: Enclosure,
    levels: &[Vec<f64>; 2],
    fixed_b: Option<f64>,
    warm: Option<&PointSet>,
    gamma: f64,
) -> Result<Option<PointSet>, TimeOptimalError> {
    let mut set = PointSet::default();
    if let Some(b) = fixed_b {
        let guess = |side: usize| warm.and_then(|w| interpolate(&w.chains[side], b));
        let lo = boundary(pm, model, enc, b, -1.0, guess(0), gamma)?;
        let hi = boundary(pm, model, enc, b, 1.0, guess(1), gamma)?;
        let (Some(lo), Some(hi)) = (lo, hi) else {
            return Ok(None);
        };
        set.planes = vec![
            HalfPlane {
                ca: -1.0,
                cb: 0.0,
                r: -lo,
            },
            HalfPlane {
                ca: 1.0,
                cb: 0.0,
                r: hi,
            },
        ];
        set.chains = [vec![(b, lo)], vec![(b, hi)]];
        return Ok(Some(set));
    }
    let mut pts = Vec::new();
    for (side, dir) in [(0, -1.0), (1, 1.0)] {
        for &b in &levels[side] {
            let guess = warm.and_then(|w| interpolate(&w.chains[side], b));
            if let Some(a) = boundary(pm, model, enc, b, dir, guess, gamma)? {
                set.chains[side].push((b, a));
                pts.push((a, b));
            }
        }
    }
    let h = hull(pts);
    if h.len() < 3 {
        return Ok(None);
    }
    for k in 0..h.len() {
        let (p, q) = (h[k], h[(k + 1) % h.len()]);
        // Outward normal of the counter-clockwise edge p → q.
        let (ca, cb) = (q.1 - p.1, p.0 - q.0);
        set.planes.push(HalfPlane {
            ca,
            cb,
            r: ca * p.0 + cb * p.1,
        });
    }
    Ok(Some(set))
}

/// Levels of the boundary points at a grid point with reference `b_ref`:
/// dense around the reference for the lower end of the `a`-interval (the
/// braking limit), sparse for the upper end.
fn levels(b_ref: f64, v2: f64, b_top: f64) -> [Vec<f64>; 2] {
    let clean = |mut v: Vec<f64>| {
        for x in v.iter_mut() {
            *x = x.clamp(0.0, b_top);
        }
        v.sort_by(f64::total_cmp);
        v.dedup_by(|p, q| (*p - *q).abs() <= 1e-9 * v2);
        v
    };
    let mut lower = vec![0.0, b_top];
    lower.extend(LEVEL_OFFSETS.iter().map(|o| b_ref + o * v2));
    [clean(lower), clean(vec![0.0, b_ref, v2, b_top])]
}

/// The cone programme at one distance, in scaled variables
/// `β_k = b_k / v₀²`, `α_k = 2Δ a_k / v₀²`, `c̃_k = c_k / v₀`, `d̃_k = v₀ d_k`
/// with `β_0 = c̃_0 = 1`, `β_N = c̃_N = 0` substituted: the unknowns are
/// `β_1..β_{N−1}`, `c̃_1..c̃_{N−1}`, `α_0..α_{N−1}`, `d̃_0..d̃_{N−1}`, and
/// `T = (2Δ / v₀) Σ d̃_k`. The accelerations are unknowns of their own (not
/// differences of `β`) so that the solver's tolerance applies to them
/// directly. Returns `a_0..a_{N−1}`, or `None` if infeasible or the solver
/// did not reach a solution.
fn solve_programme(
    n: usize,
    delta: f64,
    v0: f64,
    sets: &[Vec<HalfPlane>],
) -> Result<Option<Vec<f64>>, TimeOptimalError> {
    let v2 = v0 * v0;
    // Columns: β_k, c̃_k (interior k only), α_k, d̃_k.
    let ib = |k: usize| (k > 0 && k < n).then(|| k - 1);
    let ic = |k: usize| (k > 0 && k < n).then(|| n - 1 + k - 1);
    let ia = |k: usize| 2 * (n - 1) + k;
    let id = |k: usize| 2 * (n - 1) + n + k;
    let fixed = |k: usize| if k == 0 { 1.0 } else { 0.0 };
    let nvar = 2 * (n - 1) + 2 * n;
    let (mut ri, mut cj, mut val, mut rhs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0usize;
    // Adds `coef · x` to row `r`: a column, or for a fixed end (`col =
    // None`) the constant `coef · fixed` moved to the right-hand side.
    let mut term =
        |r: usize, col: Option<usize>, fixed: f64, coef: f64, rhs: &mut Vec<f64>| match col {
            Some(c) => {
                ri.push(r);
                cj.push(c);
                val.push(coef);
            }
            None => rhs[r] -= coef * fixed,
        };
    // β_{k+1} − β_k − α_k = 0.
    for k in 0..n {
        rhs.push(0.0);
        term(row, ib(k + 1), fixed(k + 1), 1.0, &mut rhs);
        term(row, ib(k), fixed(k), -1.0, &mut rhs);
        term(row, Some(ia(k)), 0.0, -1.0, &mut rhs);
        row += 1;
    }
    let n_zero = row;
    // Torque: (a_{j−1}, b_j) and (a_j, b_j) in F(γ_j).
    let ka = v2 / (2.0 * delta);
    for (j, set) in sets.iter().enumerate() {
        for h in set {
            for k in one_sided(j, n) {
                let (ca, cb) = (h.ca * ka, h.cb * v2);
                let scale = ca.abs().max(cb.abs());
                if !(scale > 0.0) {
                    continue;
                }
                rhs.push(h.r / scale);
                term(row, Some(ia(k)), 0.0, ca / scale, &mut rhs);
                term(row, ib(j), fixed(j), cb / scale, &mut rhs);
                row += 1;
            }
        }
    }
    let n_nonneg = row - n_zero;
    // c̃_k² ≤ β_k: (1 + β, β − 1, 2c̃) in the second-order cone.
    for k in 1..n {
        rhs.extend_from_slice(&[1.0, -1.0, 0.0]);
        term(row, ib(k), 0.0, -1.0, &mut rhs);
        term(row + 1, ib(k), 0.0, -1.0, &mut rhs);
        term(row + 2, ic(k), 0.0, -2.0, &mut rhs);
        row += 3;
    }
    // d̃_k (c̃_k + c̃_{k+1}) ≥ 1: (x + d̃, x − d̃, 2), x = c̃_k + c̃_{k+1}.
    for k in 0..n {
        rhs.extend_from_slice(&[0.0, 0.0, 2.0]);
        for r in [row, row + 1] {
            term(r, ic(k), fixed(k), -1.0, &mut rhs);
            term(r, ic(k + 1), fixed(k + 1), -1.0, &mut rhs);
        }
        term(row, Some(id(k)), 0.0, -1.0, &mut rhs);
        term(row + 1, Some(id(k)), 0.0, 1.0, &mut rhs);
        row += 3;
    }
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(n_zero), NonnegativeConeT(n_nonneg)];
    cones.extend(std::iter::repeat_n(SecondOrderConeT(3), 2 * n - 1));
    let a = CscMatrix::new_from_triplets(row, nvar, ri, cj, val);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    for k in 0..n {
        q[id(k)] = 1.0;
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .direct_solve_method("qdldl".to_string())
        .tol_feas(SOLVER_TOL)
        .tol_gap_abs(SOLVER_TOL)
        .tol_gap_rel(SOLVER_TOL)
        .build()
        .map_err(|e| TimeOptimalError::Solver(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &rhs, &cones, settings)
        .map_err(|e| TimeOptimalError::Solver(e.to_string()))?;
    solver.solve();
    Ok(match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let x = &solver.solution.x;
            (0..n)
                .map(|k| x.get(ia(k)).map(|al| al * ka))
                .collect::<Option<Vec<f64>>>()
        }
        _ => None,
    })
}

/// One verified candidate stop.
#[derive(Debug, Clone)]
struct Candidate {
    d: f64,
    t: f64,
    gamma: Vec<f64>,
    b: Vec<f64>,
    a: Vec<f64>,
    time: Vec<f64>,
    util: f64,
    margin: f64,
    /// Reference profile of the viscous tangent and the levels.
    b_ref: Vec<f64>,
    /// The polygons used.
    planes: Vec<Vec<HalfPlane>>,
}

/// Fixed data of one call.
struct Problem<'a> {
    model: &'a RobotModel,
    path: &'a JointPath,
    gamma0: f64,
    v0: f64,
    n: usize,
    enc: Enclosure,
    b_top: f64,
    start: PointSet,
    start_fric: [[FricBound; 2]; DOF],
}

#[derive(Debug, Default)]
struct Counters {
    solves: usize,
    rejected: usize,
}

/// Largest enclosure torque ÷ limit at `(γ, b)` for the accelerations `acc`.
fn utilization(p: &Problem, ws: &mut DynamicsWorkspace, gamma: f64, b: f64, acc: &[f64]) -> f64 {
    let pp = p.path.eval(gamma);
    let sb = b.max(0.0).sqrt();
    let qd: [f64; DOF] = core::array::from_fn(|i| pp.dq[i] * sb);
    let mut u: f64 = 0.0;
    for &a in acc {
        let qdd: [f64; DOF] = core::array::from_fn(|i| pp.ddq[i] * b + pp.dq[i] * a);
        let band = match p.enc {
            Enclosure::Service => robust_torque_bounds(p.model, ws, &pp.q, &qd, &qdd),
            Enclosure::BaryBox => bary_box_bounds(p.model, ws, &pp.q, &qd, &qdd),
        };
        for i in 0..DOF {
            let m = band[i].lo.abs().max(band[i].hi.abs()) / p.model.limits.tau_max[i];
            u = if m.is_nan() { f64::INFINITY } else { u.max(m) };
        }
    }
    u
}

/// The accelerations acting at grid point `j` of `n`: `a_{j−1}` and `a_j`.
fn one_sided(j: usize, n: usize) -> impl Iterator<Item = usize> {
    [j.checked_sub(1), (j < n).then_some(j)]
        .into_iter()
        .flatten()
}

/// The grid and the inner polygons at one distance.
struct Grid {
    d: f64,
    gamma: Vec<f64>,
    /// Reference profile of the viscous tangent and of the polygon levels.
    refs: Vec<f64>,
    planes: Vec<Vec<HalfPlane>>,
    frics: Vec<[[FricBound; 2]; DOF]>,
}

/// Grid and polygons at distance `d`; `b_ref` is the reference profile
/// (`None`: constant deceleration, `v₀² (1 − k/N)`). `None` if some
/// polygon is empty.
fn grid(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    d: f64,
    b_ref: Option<&[f64]>,
) -> Result<Option<Grid>, TimeOptimalError> {
    let n = p.n;
    let delta = d / n as f64;
    let v2 = p.v0 * p.v0;
    let gamma: Vec<f64> = (0..=n)
        .map(|j| {
            if j == n {
                p.gamma0 + d
            } else {
                p.gamma0 + delta * j as f64
            }
        })
        .collect();
    let refs: Vec<f64> = (0..=n)
        .map(|j| {
            b_ref
                .and_then(|r| r.get(j).copied())
                .unwrap_or(v2 * (1.0 - j as f64 / n as f64))
        })
        .collect();
    let mut sets: Vec<PointSet> = Vec::with_capacity(n + 1);
    let mut frics = Vec::with_capacity(n + 1);
    sets.push(p.start.clone());
    frics.push(p.start_fric);
    for j in 1..=n {
        let at_rest = j == n;
        let pm = PointModel::new(p.model, ws, p.path, gamma[j], p.v0, refs[j], at_rest);
        let lv = levels(refs[j], v2, p.b_top);
        let fixed = at_rest.then_some(0.0);
        match point_set(&pm, p.model, p.enc, &lv, fixed, sets.last(), gamma[j])? {
            Some(s) => sets.push(s),
            None => return Ok(None),
        }
        frics.push(pm.fric);
    }
    Ok(Some(Grid {
        d,
        gamma,
        refs,
        planes: sets.into_iter().map(|s| s.planes).collect(),
        frics,
    }))
}

/// Clip a convex polygon (or segment, or point) `(x, y)` by
/// `cx·x + cy·y ≤ r`.
fn clip(poly: &[(f64, f64)], cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    let out_of = |p: &(f64, f64)| cx * p.0 + cy * p.1 - r;
    let n = poly.len();
    if n == 1 {
        return if out_of(&poly[0]) <= 0.0 {
            poly.to_vec()
        } else {
            Vec::new()
        };
    }
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(n + 2);
    for k in 0..n {
        let (p, q) = (poly[k], poly[(k + 1) % n]);
        let (sp, sq) = (out_of(&p), out_of(&q));
        if sp <= 0.0 {
            out.push(p);
        }
        if (sp <= 0.0) != (sq <= 0.0) {
            let t = sp / (sp - sq);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    out.dedup();
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

/// Whether the fixed-end programme at this grid is feasible: forward
/// reachability of `b` (an interval per grid point, each step a
/// two-variable linear programme in `(b_k, b_{k+1})` solved by clipping),
/// exact for the polygon constraints. Much cheaper than a cone solve.
fn reachable(g: &Grid, n: usize, v2: f64, b_top: f64) -> bool {
    let k2 = n as f64 / (2.0 * g.d); // 1 / 2Δ
    let (mut lo, mut hi) = (v2, v2);
    for k in 0..n {
        let mut poly = if hi > lo {
            vec![(lo, 0.0), (hi, 0.0), (hi, b_top), (lo, b_top)]
        } else {
            vec![(lo, 0.0), (lo, b_top)]
        };
        // a = (y − x)/2Δ with x = b_k, y = b_{k+1}.
        for h in &g.planes[k] {
            poly = clip(&poly, h.cb - h.ca * k2, h.ca * k2, h.r);
        }
        for h in &g.planes[k + 1] {
            poly = clip(&poly, -h.ca * k2, h.cb + h.ca * k2, h.r);
        }
        if poly.is_empty() {
            return false;
        }
        lo = poly
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        hi = poly.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    }
    lo <= 1e-12 * v2
}

/// Solve the cone programme on `g` and verify the result.
fn solve_grid(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    g: Grid,
    cnt: &mut Counters,
) -> Result<Option<Candidate>, TimeOptimalError> {
    let n = p.n;
    let d = g.d;
    let delta = d / n as f64;
    let v2 = p.v0 * p.v0;
    cnt.solves += 1;
    let Some(acc) = solve_programme(n, delta, p.v0, &g.planes)? else {
        return Ok(None);
    };
    // Integrate the accelerations; the end is at rest exactly.
    let mut b = Vec::with_capacity(n + 1);
    b.push(v2);
    for k in 0..n {
        let next = if k + 1 == n {
            0.0
        } else {
            (b[k] + 2.0 * delta * acc[k]).max(0.0)
        };
        b.push(next);
    }
    let a: Vec<f64> = (0..n).map(|k| (b[k + 1] - b[k]) / (2.0 * delta)).collect();
    let mut time = Vec::with_capacity(n + 1);
    time.push(0.0);
    let mut t = 0.0;
    for k in 0..n {
        let s = b[k].sqrt() + b[k + 1].sqrt();
        if !(s > 0.0) {
            return Ok(None);
        }
        t += 2.0 * delta / s;
        time.push(t);
    }
    let mut util: f64 = 0.0;
    let mut margin: f64 = 0.0;
    for j in 0..=n {
        let acc: Vec<f64> = one_sided(j, n).map(|k| a[k]).collect();
        util = util.max(utilization(p, ws, g.gamma[j], b[j], &acc));
        for f in g.frics[j].iter().flatten() {
            margin = margin.max(f.margin(b[j]));
        }
    }
    if !(util <= 1.0 + VERIFY_TOL) || !t.is_finite() {
        cnt.rejected += 1;
        return Ok(None);
    }
    Ok(Some(Candidate {
        d,
        t,
        gamma: g.gamma,
        b,
        a,
        time,
        util,
        margin,
        b_ref: g.refs,
        planes: g.planes,
    }))
}

/// Build, check and solve at distance `d`.
fn probe(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    d: f64,
    b_ref: Option<&[f64]>,
    cnt: &mut Counters,
) -> Result<Option<Candidate>, TimeOptimalError> {
    match grid(p, ws, d, b_ref)? {
        Some(g) if reachable(&g, p.n, p.v0 * p.v0, p.b_top) => solve_grid(p, ws, g, cnt),
        _ => Ok(None),
    }
}

/// Relative conservatism of the inner polygons at the candidate: at each
/// interior grid point, the gap between the polygon's `a`-interval at
/// `b_k` and the exact one, relative to the exact end (both ends).
fn polygon_gap(
    p: &Problem,
    ws: &mut DynamicsWorkspace,
    c: &Candidate,
) -> Result<f64, TimeOptimalError> {
    let mut gap: f64 = 0.0;
    for j in 1..p.n {
        let pm = PointModel::new(p.model, ws, p.path, c.gamma[j], p.v0, c.b_ref[j], false);
        for dir in [-1.0, 1.0] {
            let chord = polygon_end(&c.planes[j], c.b[j], dir);
            let exact = boundary(&pm, p.model, p.enc, c.b[j], dir, chord, c.gamma[j])?;
            if let (Some(chord), Some(exact)) = (chord, exact) {
                gap = gap.max(dir * (exact - chord) / exact.abs().max(f64::MIN_POSITIVE));
            }
        }
    }
    Ok(gap)
}

/// Golden-section search for the minimum of `f` on `(lo, hi]` down to a
/// bracket of `tol · hi`, where `f = +∞` (an infeasible distance) counts
/// as larger than any finite value: with `f` infinite below some distance
/// and unimodal above it, the bracket keeps the minimiser.
fn golden<E>(
    mut lo: f64,
    mut hi: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> Result<f64, E>,
) -> Result<(), E> {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - r * (hi - lo), lo + r * (hi - lo));
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    let mut it = 0;
    while hi - lo > tol * hi && it < MAX_GOLDEN {
        it += 1;
        if f1 < f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - r * (hi - lo);
            f1 = f(x1)?;
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + r * (hi - lo);
            f2 = f(x2)?;
        }
    }
    Ok(())
}

/// The robust time-optimal path-consistent stop from `(γ*, γ̇*) =
/// (gamma, gamma_dot)` on `path` (see the module documentation).
pub fn time_optimal_stop(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    gamma: f64,
    gamma_dot: f64,
    cfg: &TimeOptimalConfig,
) -> Result<TimeOptimalStop, TimeOptimalError> {
    use TimeOptimalError::BadInput;
    if !(gamma.is_finite() && (0.0..1.0).contains(&gamma)) {
        return Err(BadInput("γ* must be in [0, 1)"));
    }
    if !(gamma_dot.is_finite() && gamma_dot > 0.0) {
        return Err(BadInput("γ̇* must be finite and positive"));
    }
    if cfg.grid_points < 3 {
        return Err(BadInput("at least 3 grid points are needed"));
    }
    if !(cfg.max_distance > 0.0) {
        return Err(BadInput("max_distance must be positive"));
    }
    if !(cfg.tolerance > 0.0 && cfg.tolerance < 1.0) {
        return Err(BadInput("tolerance must be in (0, 1)"));
    }
    let v0 = gamma_dot;
    let v2 = v0 * v0;
    let b_top = SPEED_CAP * SPEED_CAP * v2;
    let d_max = cfg.max_distance.min(1.0 - gamma);
    let pm = PointModel::new(model, ws, path, gamma, v0, v2, false);
    let lv = levels(v2, v2, b_top);
    let start = point_set(&pm, model, cfg.enclosure, &lv, Some(v2), None, gamma)?
        .ok_or(TimeOptimalError::StartInfeasible { gamma, gamma_dot })?;
    // The shortest distance braking at the start's limit all the way.
    let a_start = start.chains[0].first().map_or(0.0, |c| c.1);
    let d_guess = if a_start < 0.0 {
        v2 / (2.0 * -a_start)
    } else {
        d_max
    };
    let p = Problem {
        model,
        path,
        gamma0: gamma,
        v0,
        n: cfg.grid_points - 1,
        enc: cfg.enclosure,
        b_top,
        start,
        start_fric: pm.fric,
    };
    let mut cnt = Counters::default();
    let tol = cfg.tolerance;
    let feasible = |d: f64, ws: &mut DynamicsWorkspace| -> Result<bool, TimeOptimalError> {
        Ok(grid(&p, ws, d, None)?.is_some_and(|g| reachable(&g, p.n, v2, b_top)))
    };
    // 1. The shortest feasible distance D_min: bracket, then bisection.
    let (mut lo, mut hi) = (0.0, (BRACKET * d_guess).min(d_max));
    while !feasible(hi, ws)? {
        if hi >= d_max {
            return Err(TimeOptimalError::Infeasible {
                max_distance: d_max,
            });
        }
        lo = hi;
        hi = (BRACKET * hi).min(d_max);
    }
    while hi - lo > tol * hi {
        let mid = 0.5 * (lo + hi);
        if feasible(mid, ws)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    // 2. The time just above D_min (a few tries if a solve fails verification).
    let mut first: Option<Candidate> = None;
    let mut d_f = hi;
    for _ in 0..SOLVE_TRIES {
        if d_f > d_max {
            break;
        }
        first = probe(&p, ws, d_f, None, &mut cnt)?;
        if first.is_some() {
            break;
        }
        d_f *= 1.0 + 4.0 * tol;
    }
    let mut best = first.ok_or(TimeOptimalError::Infeasible {
        max_distance: d_max,
    })?;
    // 3. If T grows beyond D_min (checked at two distances), the optimum is
    //    at D_min (T is taken unimodal); otherwise golden-section search.
    let mut interior = false;
    let mut t_prev = best.t;
    for f in SLOPE_CHECKS {
        let d = best.d * (1.0 + f);
        if d > d_max {
            break;
        }
        if let Some(c) = probe(&p, ws, d, None, &mut cnt)? {
            interior |= c.t < t_prev;
            t_prev = c.t;
            if c.t < best.t {
                best = c;
            }
        }
    }
    if interior {
        let (mut lo, mut hi) = (d_f, (BRACKET * d_f).min(d_max));
        loop {
            golden(lo, hi, tol, |d| {
                Ok::<f64, TimeOptimalError>(match probe(&p, ws, d, None, &mut cnt)? {
                    Some(c) => {
                        let t = c.t;
                        if t < best.t {
                            best = c;
                        }
                        t
                    }
                    None => f64::INFINITY,
                })
            })?;
            // Widen the bracket if the optimum may lie beyond it.
            if hi >= d_max || best.d < 0.9 * hi {
                break;
            }
            lo = 0.5 * best.d;
            hi = (BRACKET * hi).min(d_max);
        }
    }
    // Re-solve at the best distance with the tangent and the levels at the optimum.
    if let Some(c) = probe(&p, ws, best.d, Some(&best.b), &mut cnt)?
        && c.t < best.t
    {
        best = c;
    }
    let gap = polygon_gap(&p, ws, &best)?;
    Ok(TimeOptimalStop {
        t_s: best.t,
        distance: best.d,
        solves: cnt.solves,
        gamma: best.gamma,
        rate_sq: best.b,
        accel: best.a,
        time: best.time,
        utilization: best.util,
        friction_margin: best.margin,
        polygon_gap: gap,
        rejected: cnt.rejected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ssm_core::stop::{VerifyConfig, VerifyWorkspace, verify_stop};
    use ssm_shm_types::{StopPlan, TimingLaw, TimingPoint};

    fn setup() -> (RobotModel, JointPath, TimingPoint) {
        let w0 = [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8];
        let w1 = [0.8, 0.2, -0.5, -1.2, 0.4, 2.0, -0.3];
        let model = RobotModel::panda().unwrap();
        let path = JointPath::rest_to_rest(&[w0, w1]).unwrap();
        let law = TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
        (model, path, law.eval(0.9))
    }

    fn quintic_feasible(model: &RobotModel, path: &JointPath, s: &TimingPoint, t: f64) -> bool {
        let plan = StopPlan::new(0.9, s.gamma, s.gamma_dot, s.gamma_ddot, t);
        let cfg = VerifyConfig {
            dt: 0.001,
            limits: ssm_core::stop::LimitSet::Torque,
            check_torque_rate: false,
        };
        verify_stop(
            model,
            &mut VerifyWorkspace::new(),
            path,
            &plan,
            0.0,
            &cfg,
            false,
        )
        .feasible
    }

    /// Smallest quintic stop time feasible at 1 kHz: 10 ms scan, then 1 ms.
    fn quintic_min_time(model: &RobotModel, path: &JointPath, s: &TimingPoint) -> f64 {
        let mut t = 0.01;
        while !quintic_feasible(model, path, s, t) {
            t += 0.01;
            assert!(t < 3.0, "no feasible quintic");
        }
        let mut u = (t - 0.01).max(0.001);
        while !quintic_feasible(model, path, s, u) {
            u += 0.001;
        }
        u
    }

    /// Largest enclosure utilisation strictly between the grid points of
    /// the profile (constant `γ̈` per interval, `b` linear in `γ`).
    fn between_grid_utilization(
        model: &RobotModel,
        ws: &mut DynamicsWorkspace,
        path: &JointPath,
        r: &TimeOptimalStop,
        enc: Enclosure,
        samples: usize,
    ) -> f64 {
        let mut u: f64 = 0.0;
        for k in 0..r.accel.len() {
            for m in 1..samples {
                let f = m as f64 / samples as f64;
                let g = r.gamma[k] + f * (r.gamma[k + 1] - r.gamma[k]);
                let b = r.rate_sq[k] + f * (r.rate_sq[k + 1] - r.rate_sq[k]);
                let pp = path.eval(g);
                let qd: [f64; DOF] = core::array::from_fn(|i| pp.dq[i] * b.sqrt());
                let qdd: [f64; DOF] =
                    core::array::from_fn(|i| pp.ddq[i] * b + pp.dq[i] * r.accel[k]);
                let band = match enc {
                    Enclosure::BaryBox => bary_box_bounds(model, ws, &pp.q, &qd, &qdd),
                    Enclosure::Service => robust_torque_bounds(model, ws, &pp.q, &qd, &qdd),
                };
                for i in 0..DOF {
                    u = u.max(band[i].lo.abs().max(band[i].hi.abs()) / model.limits.tau_max[i]);
                }
            }
        }
        u
    }

    fn config(enc: Enclosure, max_distance: f64) -> TimeOptimalConfig {
        TimeOptimalConfig {
            enclosure: enc,
            max_distance,
            ..TimeOptimalConfig::default()
        }
    }

    #[test]
    fn optimum_is_below_the_quintic_and_not_absurd() {
        let (model, path, s) = setup();
        let t_q = quintic_min_time(&model, &path, &s);
        let d_q = StopPlan::new(0.0, s.gamma, s.gamma_dot, s.gamma_ddot, t_q).distance();
        let mut ws = DynamicsWorkspace::new();
        for enc in [Enclosure::Service, Enclosure::BaryBox] {
            let cfg = config(enc, 3.0 * d_q);
            let calls = 5;
            let start = std::time::Instant::now();
            let mut r = None;
            for _ in 0..calls {
                r = Some(
                    time_optimal_stop(&model, &mut ws, &path, s.gamma, s.gamma_dot, &cfg).unwrap(),
                );
            }
            let per_call = start.elapsed().as_secs_f64() / calls as f64;
            let r = r.unwrap();
            let between = between_grid_utilization(&model, &mut ws, &path, &r, enc, 8);
            println!(
                "{enc:?}: quintic T = {t_q:.4} s (distance {d_q:.5}), optimal t_s = {:.5} s \
                 (distance {:.5}, ratio {:.3}), {} solves, {} rejected, util {:.9} \
                 (between grid points {:.6}), friction margin {:.2e} N m, polygon gap {:.1e}, \
                 {:.1} ms per call",
                r.t_s,
                r.distance,
                r.t_s / t_q,
                r.solves,
                r.rejected,
                r.utilization,
                between,
                r.friction_margin,
                r.polygon_gap,
                per_call * 1e3
            );
            assert!(between < 1.01, "torque between grid points: {between}");
            assert!(r.t_s < t_q, "{} !< {t_q}", r.t_s);
            assert!(r.t_s > 0.2 * t_q, "{} absurdly small vs {t_q}", r.t_s);
            assert!(r.distance > 0.0 && r.distance < 3.0 * d_q);
        }
    }

    #[test]
    fn optimal_profile_is_feasible_at_the_grid_points() {
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        for enc in [Enclosure::BaryBox, Enclosure::Service] {
            let r = time_optimal_stop(
                &model,
                &mut ws,
                &path,
                s.gamma,
                s.gamma_dot,
                &config(enc, 0.2),
            )
            .unwrap();
            let n = r.gamma.len() - 1;
            assert_eq!(r.rate_sq.len(), n + 1);
            assert_eq!(r.accel.len(), n);
            assert!((r.rate_sq[0] - s.gamma_dot * s.gamma_dot).abs() < 1e-12);
            assert_eq!(r.rate_sq[n], 0.0);
            assert!((r.gamma[n] - r.gamma[0] - r.distance).abs() < 1e-12);
            assert!((r.time[n] - r.t_s).abs() < 1e-12);
            // Integrate the profile back: b_{k+1} = b_k + 2 a_k Δ, t from b.
            let mut b = r.rate_sq[0];
            let mut t = 0.0;
            let mut worst: f64 = 0.0;
            for k in 0..=n {
                assert!((b - r.rate_sq[k]).abs() < 1e-9 * (1.0 + b), "b at {k}");
                assert!((t - r.time[k]).abs() < 1e-9, "t at {k}");
                let pp = path.eval(r.gamma[k]);
                let v = b.max(0.0).sqrt();
                let qd: [f64; DOF] = core::array::from_fn(|i| pp.dq[i] * v);
                for acc in [k.checked_sub(1), (k < n).then_some(k)]
                    .into_iter()
                    .flatten()
                {
                    let a = r.accel[acc];
                    let qdd: [f64; DOF] = core::array::from_fn(|i| pp.ddq[i] * b + pp.dq[i] * a);
                    let band = match enc {
                        Enclosure::BaryBox => bary_box_bounds(&model, &mut ws, &pp.q, &qd, &qdd),
                        Enclosure::Service => {
                            robust_torque_bounds(&model, &mut ws, &pp.q, &qd, &qdd)
                        }
                    };
                    for i in 0..DOF {
                        let u = band[i].lo.abs().max(band[i].hi.abs()) / model.limits.tau_max[i];
                        worst = worst.max(u);
                        assert!(u <= 1.0 + 1e-6, "{enc:?}: joint {i} at grid point {k}: {u}");
                    }
                }
                if k < n {
                    let dg = r.gamma[k + 1] - r.gamma[k];
                    let b1 = (b + 2.0 * r.accel[k] * dg).max(0.0);
                    t += 2.0 * dg / (b.max(0.0).sqrt() + b1.sqrt());
                    b = b1;
                }
            }
            // The optimum saturates some limit (else it could stop faster).
            assert!(worst > 0.999, "{enc:?}: no limit active ({worst})");
        }
    }

    #[test]
    fn faster_start_needs_a_longer_stop() {
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        let mut prev = 0.0;
        for v in [0.2, 0.35, 0.5, 0.65] {
            let r = time_optimal_stop(
                &model,
                &mut ws,
                &path,
                s.gamma,
                v,
                &config(Enclosure::Service, 0.25),
            )
            .unwrap();
            println!("v0 = {v}: t_s = {:.4} s, distance {:.5}", r.t_s, r.distance);
            assert!(r.t_s > prev, "t_s({v}) = {} not above {prev}", r.t_s);
            prev = r.t_s;
        }
    }

    #[test]
    fn grid_refinement_changes_little() {
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        let mut ts = Vec::new();
        for n in [26, 51, 101] {
            let cfg = TimeOptimalConfig {
                grid_points: n,
                ..config(Enclosure::Service, 0.2)
            };
            let r = time_optimal_stop(&model, &mut ws, &path, s.gamma, s.gamma_dot, &cfg).unwrap();
            println!("grid {n}: t_s = {:.5} s, distance {:.5}", r.t_s, r.distance);
            ts.push(r.t_s);
        }
        for t in &ts {
            assert!((t / ts[2] - 1.0).abs() < 0.01, "{ts:?}");
        }
    }

    #[test]
    fn bad_inputs_are_rejected() {
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        let cfg = TimeOptimalConfig::default();
        let run = |g: f64, v: f64, c: &TimeOptimalConfig, ws: &mut DynamicsWorkspace| {
            time_optimal_stop(&model, ws, &path, g, v, c)
        };
        assert!(matches!(
            run(s.gamma, 0.0, &cfg, &mut ws),
            Err(TimeOptimalError::BadInput(_))
        ));
        assert!(matches!(
            run(s.gamma, f64::NAN, &cfg, &mut ws),
            Err(TimeOptimalError::BadInput(_))
        ));
        assert!(matches!(
            run(1.0, 0.5, &cfg, &mut ws),
            Err(TimeOptimalError::BadInput(_))
        ));
        let few = TimeOptimalConfig {
            grid_points: 2,
            ..cfg
        };
        assert!(matches!(
            run(s.gamma, 0.5, &few, &mut ws),
            Err(TimeOptimalError::BadInput(_))
        ));
        let neg = TimeOptimalConfig {
            max_distance: -1.0,
            ..cfg
        };
        assert!(matches!(
            run(s.gamma, 0.5, &neg, &mut ws),
            Err(TimeOptimalError::BadInput(_))
        ));
    }

    #[test]
    fn too_short_a_distance_is_infeasible() {
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        let cfg = config(Enclosure::Service, 1e-4);
        let r = time_optimal_stop(&model, &mut ws, &path, s.gamma, s.gamma_dot, &cfg);
        assert!(
            matches!(r, Err(TimeOptimalError::Infeasible { .. })),
            "{r:?}"
        );
    }

    #[test]
    fn golden_section_finds_an_interior_minimum_past_an_infeasible_prefix() {
        // +∞ below 0.3 (too short to stop), then unimodal with its minimum at 0.55.
        let f = |d: f64| {
            if d < 0.3 {
                f64::INFINITY
            } else {
                (d - 0.55).powi(2) + 1.0
            }
        };
        let mut probes = Vec::new();
        golden(0.0, 1.0, 1e-4, |d| {
            probes.push(d);
            Ok::<f64, ()>(f(d))
        })
        .unwrap();
        let best = probes
            .iter()
            .copied()
            .fold(0.0, |b, d| if f(d) < f(b) { d } else { b });
        assert!((best - 0.55).abs() < 1e-3, "{best}");
        // Minimum at the feasibility boundary: converges onto it.
        let g = |d: f64| if d < 0.3 { f64::INFINITY } else { d };
        let mut probes = Vec::new();
        golden(0.0, 1.0, 1e-4, |d| {
            probes.push(d);
            Ok::<f64, ()>(g(d))
        })
        .unwrap();
        let best = probes
            .iter()
            .copied()
            .fold(1.0, |b, d| if g(d) < g(b) { d } else { b });
        assert!((0.3..0.3 + 1e-3).contains(&best), "{best}");
    }

    #[test]
    fn reachability_agrees_with_the_cone_programme() {
        // Just below the shortest feasible distance the programme is
        // infeasible, just above it is solved.
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        let r = time_optimal_stop(
            &model,
            &mut ws,
            &path,
            s.gamma,
            s.gamma_dot,
            &config(Enclosure::Service, 0.05),
        )
        .unwrap();
        let v2 = s.gamma_dot * s.gamma_dot;
        let pm = PointModel::new(&model, &mut ws, &path, s.gamma, s.gamma_dot, v2, false);
        let lv = levels(v2, v2, 4.0 * v2);
        let start = point_set(
            &pm,
            &model,
            Enclosure::Service,
            &lv,
            Some(v2),
            None,
            s.gamma,
        )
        .unwrap()
        .unwrap();
        let p = Problem {
            model: &model,
            path: &path,
            gamma0: s.gamma,
            v0: s.gamma_dot,
            n: 50,
            enc: Enclosure::Service,
            b_top: 4.0 * v2,
            start,
            start_fric: pm.fric,
        };
        let mut cnt = Counters::default();
        for (f, expect) in [(0.98, false), (1.02, true)] {
            let g = grid(&p, &mut ws, r.distance * f, None).unwrap().unwrap();
            assert_eq!(
                reachable(&g, 50, v2, 4.0 * v2),
                expect,
                "reachability at {f}"
            );
            let solved = solve_grid(&p, &mut ws, g, &mut cnt).unwrap();
            assert_eq!(solved.is_some(), expect, "cone programme at {f}");
        }
    }

    #[test]
    fn polygon_is_inside_the_feasible_set_and_touches_its_boundary() {
        // Every vertex of the inner polygon is feasible and on the
        // boundary (just outside it in `a`, the enclosure exceeds the
        // limit); points inside the polygon are feasible.
        let (model, path, s) = setup();
        let mut ws = DynamicsWorkspace::new();
        let v2 = s.gamma_dot * s.gamma_dot;
        let b_top = 4.0 * v2;
        let worst = |pm: &PointModel, enc: Enclosure, a: f64, b: f64| {
            let h = pm.eval(&model, enc, a, b);
            (0..DOF)
                .map(|i| h[i][0].v.max(h[i][1].v) / model.limits.tau_max[i])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        for enc in [Enclosure::Service, Enclosure::BaryBox] {
            let pm = PointModel::new(&model, &mut ws, &path, s.gamma, s.gamma_dot, v2, false);
            let lv = levels(0.6 * v2, v2, b_top);
            let set = point_set(&pm, &model, enc, &lv, None, None, s.gamma)
                .unwrap()
                .unwrap();
            assert!(
                set.planes.len() >= 4,
                "{enc:?}: {} planes",
                set.planes.len()
            );
            for (side, dir) in [(0, -1.0), (1, 1.0)] {
                for &(b, a) in &set.chains[side] {
                    let w = worst(&pm, enc, a, b);
                    assert!(
                        w <= 1.0 && w > 1.0 - 2.0 * LIMIT_MARGIN,
                        "{enc:?}: boundary point ({a}, {b}): {w}"
                    );
                    let out = a + dir * 1e-4 * (1.0 + a.abs());
                    assert!(
                        worst(&pm, enc, out, b) > 1.0,
                        "{enc:?}: not tight at ({a}, {b})"
                    );
                }
            }
            for b in [0.0, 0.3 * v2, v2, 2.0 * v2, 3.9 * v2] {
                let lo = polygon_end(&set.planes, b, -1.0).unwrap();
                let hi = polygon_end(&set.planes, b, 1.0).unwrap();
                assert!(lo < hi);
                for u in [0.0, 1e-9, 0.5, 1.0 - 1e-9, 1.0] {
                    let a = lo + u * (hi - lo);
                    assert!(
                        worst(&pm, enc, a, b) <= 1.0 + 1e-12,
                        "{enc:?}: ({a}, {b}) infeasible"
                    );
                }
            }
        }
    }
}
