//! A lower bound on the time of any path-consistent stop from a state:
//! the physical reference the brake is measured against (`ssm bench`,
//! `lower_bound_ratio`).
//!
//! # The relaxation
//!
//! A stop from `(γ*, γ̇* = v₀)` that never runs faster than `v₀` and ends
//! within `t_up` stays in `R = [γ*, γ* + v₀ t_up]`. At every instant its
//! rate falls at most as fast as the largest deceleration any point of
//! `R` allows at that rate:
//!
//! ```text
//! dγ̇/dt ≥ −A(γ̇),   A(v) = max_{γ ∈ R} −a_min(γ, v²)
//! ⇒  T ≥ ∫₀^{v₀} dv / A(v)
//! ```
//!
//! `a_min(γ, b)` is the smallest path acceleration `γ̈` at `(γ, γ̇² = b)`
//! within the limit set's limits, with jerk relaxed (the deceleration may
//! jump):
//!
//! * the robust torque of every parameter set of the box (the service's
//!   enclosure, exact: its lower end by Newton's method on the convex
//!   piecewise-linear violation, [`boundary`]; the friction at `√b`
//!   exactly);
//! * limit set `all` also: the joint accelerations
//!   `|q″_i b + q′_i γ̈| ≤ q̈_max,i`, and the joint speeds
//!   `|q′_i| √b ≤ q̇_max,i` (a point where `√b` is too fast is not on any
//!   stop at that rate and takes no part in the maximum).
//!
//! Jerk, position and the torque rate are left out (relaxed): a lower
//! bound for every stop law, the brake and the quintic included.
//!
//! # Discretisation
//!
//! `A` is evaluated at [`LEVELS`] + 1 rates `v_l = v₀ l / LEVELS` on
//! [`POINTS`] + 1 points of `R`, and the integral is
//! `Σ_l (v_{l+1} − v_l) / max(A(v_l), A(v_{l+1}))`. Both the maximum over
//! the sampled `γ` and the larger end of each rate interval are the
//! optimistic choice where `A` is monotone between the samples; the bound
//! holds to within that sampling (it is no interval enclosure). The tests
//! check it against the time-optimal cone programme under the torque
//! limits (never above it) and against every verified brake (never above
//! it).

use super::*;
use ssm_core::stop::LimitSet;
use ssm_shm_types::TimingPoint;

/// Rate levels of the integral.
pub const LEVELS: usize = 16;

/// Points of `R` (plus one) over which `A` is maximised.
pub const POINTS: usize = 16;

/// The bound and what it is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopLowerBound {
    /// The lower bound on the stop time, s.
    pub t_s: f64,
    /// The largest deceleration over `R` at the start rate `v₀`, 1/s².
    pub decel_at_start: f64,
    /// The largest deceleration over `R` at rest (`γ̇ = 0`), 1/s².
    pub decel_at_rest: f64,
    /// The length of `R` in `γ`.
    pub reach: f64,
}

/// The lower bound on the stop time from `start` on `path`, for stops
/// that take at most `t_up` s (e.g. a verified stop's `t_s`), under
/// `limits` (see the module documentation).
pub fn stop_time_lower_bound(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    start: &TimingPoint,
    t_up: f64,
    limits: LimitSet,
) -> Result<StopLowerBound, TimeOptimalError> {
    let v0 = start.gamma_dot;
    if !(v0 > 0.0 && v0.is_finite() && t_up > 0.0 && t_up.is_finite()) {
        return Err(TimeOptimalError::BadInput("γ̇* > 0 and t_up > 0, finite"));
    }
    if !(start.gamma >= 0.0 && start.gamma < 1.0) {
        return Err(TimeOptimalError::BadInput("γ* in [0, 1)"));
    }
    let reach = (v0 * t_up).min(1.0 - start.gamma);
    // A(v_l): the largest deceleration over the points of R.
    let mut decel = [0.0_f64; LEVELS + 1];
    for m in 0..=POINTS {
        let gamma = start.gamma + reach * m as f64 / POINTS as f64;
        let mut at = Capacity::new(model, ws, path, gamma, v0, limits);
        for (lv, d) in decel.iter_mut().enumerate() {
            let v = v0 * lv as f64 / LEVELS as f64;
            if let Some(a) = at.lowest(model, v, lv == 0)? {
                *d = d.max(-a);
            }
        }
    }
    let mut t = 0.0;
    for lv in 0..LEVELS {
        let a = decel[lv].max(decel[lv + 1]);
        if !(a > 0.0) {
            return Err(TimeOptimalError::StartInfeasible {
                gamma: start.gamma,
                gamma_dot: v0 * (lv + 1) as f64 / LEVELS as f64,
            });
        }
        t += (v0 / LEVELS as f64) / a;
    }
    Ok(StopLowerBound {
        t_s: t,
        decel_at_start: decel[LEVELS],
        decel_at_rest: decel[0],
        reach,
    })
}

/// The smallest path acceleration the limits allow at one point of the
/// path, for any rate (see the module documentation).
struct Capacity {
    pm: PointModel,
    exact: [[FricBound; 2]; MAX_DOF],
    p: ssm_shm_types::PathPoint,
    gamma: f64,
    limits: LimitSet,
}

impl Capacity {
    fn new(
        model: &RobotModel,
        ws: &mut DynamicsWorkspace,
        path: &JointPath,
        gamma: f64,
        v0: f64,
        limits: LimitSet,
    ) -> Self {
        let pm = PointModel::new(model, ws, path, gamma, v0, v0 * v0, false);
        let exact = pm.fric;
        Self {
            pm,
            exact,
            p: path.eval(gamma),
            gamma,
            limits,
        }
    }

    /// `a_min(γ, v²)`; `None` where no stop passes at rate `v` (a joint
    /// too fast, or no acceleration within the limits).
    fn lowest(
        &mut self,
        model: &RobotModel,
        v: f64,
        at_rest: bool,
    ) -> Result<Option<f64>, TimeOptimalError> {
        let l = &model.limits;
        let p = &self.p;
        let b = v * v;
        // Joint speeds: this point is on no stop at rate v.
        if self.limits == LimitSet::All && (0..model.dof).any(|i| p.dq[i].abs() * v > l.qd_max[i]) {
            return Ok(None);
        }
        // The friction at √b exactly (no tangent, no chord).
        for i in 0..model.dof {
            for s in 0..2 {
                let f = self.exact[i][s];
                let c = if at_rest {
                    // At rest: the static band.
                    model.uncertainty.friction[i].coulomb.mag()
                } else {
                    f.kappa * v + f.c
                };
                self.pm.fric[i][s] = FricBound { kappa: 0.0, c, ..f };
            }
        }
        let Some(mut a_lo) = boundary(
            &self.pm,
            model,
            Enclosure::Service,
            b,
            -1.0,
            None,
            self.gamma,
        )?
        else {
            return Ok(None);
        };
        if self.limits == LimitSet::All {
            let mut a_hi = f64::INFINITY;
            for i in 0..model.dof {
                let (q1, q2, lim) = (p.dq[i], p.ddq[i], l.qdd_max[i]);
                if q1 == 0.0 {
                    if (q2 * b).abs() > lim {
                        return Ok(None);
                    }
                    continue;
                }
                let (x, y) = ((-lim - q2 * b) / q1, (lim - q2 * b) / q1);
                a_lo = a_lo.max(x.min(y));
                a_hi = a_hi.min(x.max(y));
            }
            if a_lo > a_hi {
                return Ok(None);
            }
        }
        Ok(Some(a_lo))
    }
}

/// The stop that brakes as hard as the limits allow at every point
/// (jerk relaxed), integrated in `γ` with `steps` steps per `v₀²/(2 a)`
/// of its first deceleration: a feasible stop of that relaxation, so no
/// shorter than the time-optimal one (within the integration). Its time,
/// s, and distance, in `γ`.
pub fn max_deceleration_stop(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    start: &TimingPoint,
    limits: LimitSet,
    steps: usize,
) -> Result<(f64, f64), TimeOptimalError> {
    let v0 = start.gamma_dot;
    if !(v0 > 0.0 && v0.is_finite() && steps > 0) {
        return Err(TimeOptimalError::BadInput("γ̇* > 0, finite; steps > 0"));
    }
    let first = Capacity::new(model, ws, path, start.gamma, v0, limits)
        .lowest(model, v0, false)?
        .filter(|a| *a < 0.0)
        .ok_or(TimeOptimalError::StartInfeasible {
            gamma: start.gamma,
            gamma_dot: v0,
        })?;
    let h = v0 * v0 / (-2.0 * first) / steps as f64;
    let (mut g, mut b, mut t) = (start.gamma, v0 * v0, 0.0);
    for _ in 0..100 * steps {
        if g + h > 1.0 {
            return Err(TimeOptimalError::Infeasible {
                max_distance: 1.0 - start.gamma,
            });
        }
        let v = b.sqrt();
        let a = Capacity::new(model, ws, path, g, v0, limits)
            .lowest(model, v, false)?
            .ok_or(TimeOptimalError::StartInfeasible {
                gamma: g,
                gamma_dot: v,
            })?;
        if !(a < 0.0) {
            return Err(TimeOptimalError::StartInfeasible {
                gamma: g,
                gamma_dot: v,
            });
        }
        let next = b + 2.0 * a * h;
        if next <= 0.0 {
            // The rest of the way at this deceleration: v / |a|.
            return Ok((t + v / -a, (g - start.gamma) - b / (2.0 * a)));
        }
        t += 2.0 * h / (v + next.sqrt());
        g += h;
        b = next;
    }
    Err(TimeOptimalError::Infeasible {
        max_distance: g - start.gamma,
    })
}

/// The time-optimal path-consistent stop under the limit set's limits
/// with jerk relaxed, on the phase plane (TOPP-RA style): among the stops
/// that never run faster than `γ̇*`, the one that reaches rest soonest.
///
/// For an end point `γ_e`, the fastest stop ending there follows
/// `min(v₀², β_e(γ))`, `β_e` the braking curve that reaches rest at `γ_e`
/// with the largest deceleration the limits allow at every point
/// (integrated backwards from `γ_e`). The shortest end point is that of
/// the stop that brakes as hard as possible from the start
/// ([`max_deceleration_stop`]); where braking later pays (the limits
/// allow harder braking further on), a farther end point is faster. The
/// search tries the shortest end point and [`FARTHER`] farther ones, each
/// curve with `steps` steps. Its time, s.
pub fn phase_plane_stop(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    start: &TimingPoint,
    limits: LimitSet,
    steps: usize,
) -> Result<f64, TimeOptimalError> {
    let (t_md, d_md) = max_deceleration_stop(model, ws, path, start, limits, steps)?;
    let v0 = start.gamma_dot;
    let mut best = t_md;
    for f in FARTHER {
        let d = d_md * f;
        if start.gamma + d > 1.0 {
            break;
        }
        let h = d / steps as f64;
        // Backwards from rest at γ* + d.
        let (mut b, mut t) = (0.0_f64, 0.0_f64);
        let mut reached = false;
        for k in (0..steps).rev() {
            let g = start.gamma + h * k as f64;
            let v = b.sqrt();
            let Some(a) =
                Capacity::new(model, ws, path, g, v0, limits).lowest(model, v, b == 0.0)?
            else {
                break;
            };
            if !(a < 0.0) {
                break;
            }
            let prev = b - 2.0 * a * h;
            if prev >= v0 * v0 {
                // The curve meets the start rate within this step: coast
                // at v₀ up to there (from γ*), then brake.
                let over = (v0 * v0 - b) / (-2.0 * a);
                t += 2.0 * over / (v + v0);
                let coast = g + h - over - start.gamma;
                t += coast.max(0.0) / v0;
                reached = true;
                break;
            }
            t += 2.0 * h / (v + prev.sqrt());
            b = prev;
        }
        if reached && t < best {
            best = t;
        }
    }
    Ok(best)
}

/// The farther end points [`phase_plane_stop`] tries, as multiples of the
/// shortest stopping distance.
pub const FARTHER: [f64; 4] = [1.05, 1.15, 1.3, 1.6];

/// The largest deceleration (1/s², ≥ 0) the limit set's limits allow at
/// `γ` at the rate `v` (jerk relaxed); `None` where no stop passes there
/// at that rate.
pub fn deceleration_capacity(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    gamma: f64,
    v: f64,
    limits: LimitSet,
) -> Result<Option<f64>, TimeOptimalError> {
    Ok(Capacity::new(model, ws, path, gamma, v.max(1e-9), limits)
        .lowest(model, v, v == 0.0)?
        .map(|a| (-a).max(0.0)))
}
