//! Torque enclosure exact over the box of barycentric parameters.
//!
//! With the regressor, `τ_i = Σ_jk Y_ijk π_jk + friction_i` is linear in
//! the parameters, so over the box `π_jk ∈ [mid ± rad]` its exact range is
//! `Σ Y mid ± Σ |Y| rad`. The box on `π` is the sound image of the box on
//! `(m, c, I_c)` ([`BaryBox`](crate::model::BaryBox)); friction is exact
//! per joint. The sums are formed in `f64` and then widened by
//! [`ROUNDING_PAD`] `· Σ|Y||π|`, a bound on the rounding error of forming
//! `Y` and the sums (at most a few hundred units in the last place, i.e.
//! below 1e-13 relative) with a wide margin.

use super::friction::friction_torque_box;
use super::motion::body_motion;
use super::regressor::{Regressor, regressor};
use super::workspace::DynamicsWorkspace;
use crate::model::{NUM_BARY, RobotModel};
use crate::scalar::Interval;
use ssm_shm_types::MAX_DOF;

/// Relative widening of the enclosure for floating-point rounding.
pub const ROUNDING_PAD: f64 = 1e-12;

/// Enclosure over the barycentric box from an already computed regressor.
pub fn bary_box_bounds_from_regressor(
    model: &RobotModel,
    y: &Regressor,
    qd: &[f64; MAX_DOF],
) -> [Interval; MAX_DOF] {
    let bb = &model.bary;
    let n = model.dof;
    core::array::from_fn(|i| {
        if i >= n {
            return Interval::point(0.0);
        }
        let (mut c, mut r, mut mag) = (0.0, 0.0, 0.0);
        for j in i..=n {
            let row = &y.y[i][j];
            for k in 0..NUM_BARY {
                c += row[k] * bb.mid[j][k];
                r += row[k].abs() * bb.rad[j][k];
                mag += row[k].abs() * bb.mag[j][k];
            }
        }
        let pad = ROUNDING_PAD * mag + f64::MIN_POSITIVE;
        let rigid = Interval {
            lo: c - r - pad,
            hi: c + r + pad,
        };
        rigid + friction_torque_box(&model.uncertainty.friction[i], qd[i])
    })
}

/// Torque enclosure at `(q, q̇, q̈)` over the barycentric box of the
/// model's parameter box and payload bound. Sound, exact over that box;
/// wider than [`robust_torque_bounds`](super::robust_torque_bounds) because
/// the box on `π` forgets that `m`, `m c` and `I_o` share `m` and `c`.
pub fn bary_box_bounds(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
) -> [Interval; MAX_DOF] {
    body_motion(model, q, qd, qdd, &mut ws.motion);
    regressor(&ws.motion, &mut ws.regressor);
    bary_box_bounds_from_regressor(model, &ws.regressor, qd)
}
