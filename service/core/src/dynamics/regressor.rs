//! The barycentric regressor `τ = Y(q, q̇, q̈) π` (friction apart).
//!
//! Body `j` with parameters `π_j = [m, h, I_o]` (see
//! [`barycentric`](crate::model::barycentric)) exerts, in its own frame,
//! `f = m v̇ + ω̇ × h + ω × (ω × h)` and `n = I_o ω̇ + ω × (I_o ω) + h × v̇`.
//! Joint `i ≤ j` carries `τ_ij = u · n + w · f`, with `u` the axis `z_i`
//! and `w = z_i × (o_j − o_i)`, both in body `j`'s frame. By the triple
//! product rule the row of `Y` for `(i, j)` is
//! `Y_m = w · v̇`, `Y_h = w × ω̇ + (w × ω) × ω + v̇ × u`,
//! `Y_I = sym(u ⊗ ω̇) + sym((u × ω) ⊗ ω)`
//! (where `sym(a ⊗ b)` lists `aᵀ I b` per component of the symmetric `I`).

use super::motion::Motion;
use crate::model::{MAX_BODIES, NUM_BARY};
use crate::scalar::{Scalar, V3};
use ssm_shm_types::MAX_DOF;

/// `Y[i][j]`: the 10 coefficients of body `j`'s parameters in joint `i`'s
/// torque (zero for `j < i`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regressor<T = f64> {
    /// Coefficients.
    pub y: [[[T; NUM_BARY]; MAX_BODIES]; MAX_DOF],
}

impl<T: Scalar> Default for Regressor<T> {
    fn default() -> Self {
        Self {
            y: [[[T::zero(); NUM_BARY]; MAX_BODIES]; MAX_DOF],
        }
    }
}

#[inline]
fn sym_outer<T: Scalar>(a: &V3<T>, b: &V3<T>) -> [T; 6] {
    let (a, b) = (&a.0, &b.0);
    [
        a[0] * b[0],
        a[0] * b[1] + a[1] * b[0],
        a[0] * b[2] + a[2] * b[0],
        a[1] * b[1],
        a[1] * b[2] + a[2] * b[1],
        a[2] * b[2],
    ]
}

/// Fill `out` with the regressor of the motion `m`.
#[inline]
pub fn regressor<T: Scalar>(m: &Motion<T>, out: &mut Regressor<T>) {
    let nb = m.bodies.min(MAX_BODIES);
    for j in 0..nb {
        let (w, wd, a) = (&m.omega[j], &m.omega_dot[j], &m.acc[j]);
        let rj = &m.world_rot[j];
        let oj = &m.world_pos[j];
        for i in 0..nb.saturating_sub(1) {
            let row = &mut out.y[i][j];
            if j < i {
                *row = [T::zero(); NUM_BARY];
                continue;
            }
            let zi = m.world_rot[i].col(2);
            let u = rj.tr_mul_v(&zi);
            let w_arm = rj.tr_mul_v(&zi.cross(&oj.sub(&m.world_pos[i])));
            let y_h = w_arm
                .cross(wd)
                .add(&w_arm.cross(w).cross(w))
                .add(&a.cross(&u));
            let i1 = sym_outer(&u, wd);
            let i2 = sym_outer(&u.cross(w), w);
            row[0] = w_arm.dot(a);
            row[1] = y_h.0[0];
            row[2] = y_h.0[1];
            row[3] = y_h.0[2];
            for k in 0..6 {
                row[4 + k] = i1[k] + i2[k];
            }
        }
    }
}
