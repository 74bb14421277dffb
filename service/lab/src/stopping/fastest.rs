//! The largest speed of a single-axis move at which the check finds a
//! verified stop.

use super::axis_move::{AxisMoveError, axis_move};
use super::axis_stop::{AxisStop, axis_stop};
use ssm_core::RobotModel;
use ssm_core::config::CheckSettings;
use ssm_shm_types::MAX_DOF;

/// Bisection steps below the speed limit (resolution `q̇_max / 2¹⁰`).
const STEPS: usize = 10;

/// The fastest speed found, and the stop there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastestSpeed {
    /// rad/s; 0 if no verified stop was found at the lowest speed tried.
    pub speed: f64,
    /// `speed` is the joint's speed limit (no faster move is allowed).
    pub at_limit: bool,
    /// The verified stop at `speed` (None if 0).
    pub stop: Option<AxisStop>,
    /// The unverified search just above `speed` (None if at the limit).
    pub above: Option<AxisStop>,
}

/// The largest speed, up to the joint's limit, at which the check finds a
/// verified stop for `joint` moving in direction `dir` through `q0`: the
/// speed limit if it verifies there, else found by bisection (the search
/// fails above it and verifies at it; between two tried speeds a
/// non-monotone search could verify again, which this does not look for).
pub fn fastest_verified_speed(
    model: &RobotModel,
    settings: &CheckSettings,
    q0: &[f64; MAX_DOF],
    joint: usize,
    dir: f64,
) -> Result<FastestSpeed, AxisMoveError> {
    let top = model.limits.qd_max.get(joint).copied().unwrap_or(f64::NAN);
    let at = |v: f64| -> Result<AxisStop, AxisMoveError> {
        Ok(axis_stop(
            model,
            settings,
            &axis_move(model, q0, joint, dir, v)?,
        ))
    };
    let s = at(top)?;
    if s.outcome.verified {
        return Ok(FastestSpeed {
            speed: top,
            at_limit: true,
            stop: Some(s),
            above: None,
        });
    }
    let (mut lo, mut hi) = (0.0, top);
    let (mut best, mut above) = (None, s);
    for _ in 0..STEPS {
        let mid = 0.5 * (lo + hi);
        let s = at(mid)?;
        if s.outcome.verified {
            lo = mid;
            best = Some(s);
        } else {
            hi = mid;
            above = s;
        }
    }
    Ok(FastestSpeed {
        speed: if best.is_some() { lo } else { 0.0 },
        at_limit: false,
        stop: best,
        above: Some(above),
    })
}
