//! The torque enclosure the service uses: exact over the box of the
//! parameters as the model file gives them, `(m, c, I_c)` per body, up to
//! a second-order remainder in the centre-of-mass radius.
//!
//! Body `j` contributes `τ_ij = Y_I · I_c + m · g_ij(c)` to joint `i`,
//! with `g(c) = Y_m + Y_h · c + Y_I · S(c)` and
//! `S(c) = |c|² 1 − c cᵀ` (from `π = [m, m c, I_c + m S(c)]`, see
//! [`regressor`](super::regressor)). The bodies' parameters are
//! independent, so the range of the sum is the sum of the ranges; within a
//! body `I_c`, `m` and `c` are independent and `m ≥ 0`, so the range is
//! `range(Y_I · I_c) + [m] × range(g)`, both exact, except that the range
//! of the quadratic `g` over the `c` box is enclosed by its centred form
//! `g(c₀) ± Σ|∂g/∂c_k| r_k + q([−r, r])` with `q` the quadratic part
//! evaluated by interval arithmetic: an overestimate of order `r²`.
//! Friction is exact per joint. The result is padded for rounding as in
//! [`bary_box_bounds`](super::bary_box_bounds).

use super::bary_box_bounds::ROUNDING_PAD;
use super::friction::friction_torque_box;
use super::motion::body_motion;
use super::regressor::{Regressor, regressor};
use super::workspace::DynamicsWorkspace;
use crate::model::{BoxTables, NUM_BARY, RobotModel};
use crate::scalar::Interval;
use ssm_shm_types::MAX_DOF;

/// The range `[lo, hi]` of `g(c)` over the centre-of-mass box of body `j`,
/// for the regressor row `row`, and the gradient of `g` at the midpoint.
#[inline]
pub fn g_range(row: &[f64; NUM_BARY], t: &BoxTables, j: usize) -> (f64, f64, f64, [f64; 3]) {
    let [x, y, z] = t.c_mid[j];
    let [rx, ry, rz] = t.c_rad[j];
    let (ym, hx, hy, hz) = (row[0], row[1], row[2], row[3]);
    let (ixx, ixy, ixz, iyy, iyz, izz) = (row[4], row[5], row[6], row[7], row[8], row[9]);
    let (ax, ay, az) = (iyy + izz, ixx + izz, ixx + iyy);
    let g0 = ym + hx * x + hy * y + hz * z + ax * x * x + ay * y * y + az * z * z
        - ixy * x * y
        - ixz * x * z
        - iyz * y * z;
    let grad = [
        hx + 2.0 * ax * x - ixy * y - ixz * z,
        hy + 2.0 * ay * y - ixy * x - iyz * z,
        hz + 2.0 * az * z - ixz * x - iyz * y,
    ];
    let lin = grad[0].abs() * rx + grad[1].abs() * ry + grad[2].abs() * rz;
    // Quadratic part q(δ) = ax δx² + ay δy² + az δz² − ixy δxδy − ixz δxδz − iyz δyδz.
    let sq = |a: f64, r: f64| {
        if a >= 0.0 {
            (0.0, a * r * r)
        } else {
            (a * r * r, 0.0)
        }
    };
    let (qx, qy, qz) = (sq(ax, rx), sq(ay, ry), sq(az, rz));
    let cross = ixy.abs() * rx * ry + ixz.abs() * rx * rz + iyz.abs() * ry * rz;
    let q_lo = qx.0 + qy.0 + qz.0 - cross;
    let q_hi = qx.1 + qy.1 + qz.1 + cross;
    (g0 - lin + q_lo, g0 + lin + q_hi, g0, grad)
}

/// Enclosure from an already computed regressor.
pub fn robust_bounds_from_regressor(
    model: &RobotModel,
    y: &Regressor,
    qd: &[f64; MAX_DOF],
) -> [Interval; MAX_DOF] {
    let t = &model.tables;
    let bb = &model.bary;
    let n = model.dof;
    core::array::from_fn(|i| {
        if i >= n {
            return Interval::point(0.0);
        }
        let (mut lo, mut hi, mut mag) = (0.0, 0.0, 0.0);
        for j in i..=n {
            let row = &y.y[i][j];
            let (mut c, mut r) = (0.0, 0.0);
            for k in 0..6 {
                c += row[4 + k] * t.i_mid[j][k];
                r += row[4 + k].abs() * t.i_rad[j][k];
            }
            let (g_lo, g_hi, _, _) = g_range(row, t, j);
            let (m_lo, m_hi) = (t.m_lo[j], t.m_hi[j]);
            lo += c - r + (m_lo * g_lo).min(m_hi * g_lo);
            hi += c + r + (m_lo * g_hi).max(m_hi * g_hi);
            for k in 0..NUM_BARY {
                mag += row[k].abs() * bb.mag[j][k];
            }
        }
        let pad = ROUNDING_PAD * mag + f64::MIN_POSITIVE;
        Interval {
            lo: lo - pad,
            hi: hi + pad,
        } + friction_torque_box(&model.uncertainty.friction[i], qd[i])
    })
}

/// Robust torque enclosure at `(q, q̇, q̈)` over the model's parameter box
/// and payload bound: every torque any parameter set of the box can need
/// lies inside. The enclosure the service uses.
pub fn robust_torque_bounds(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
) -> [Interval; MAX_DOF] {
    body_motion(model, q, qd, qdd, &mut ws.motion);
    regressor(&ws.motion, &mut ws.regressor);
    robust_bounds_from_regressor(model, &ws.regressor, qd)
}
