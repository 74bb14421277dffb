//! The forward pass of Newton–Euler: motion of every body in its own frame.
//!
//! For body `i` with local transform `(R, p)` to its parent (Craig):
//! `ωᵢ = Rᵀωᵢ₋₁ + q̇ᵢ ẑ`,
//! `ω̇ᵢ = Rᵀω̇ᵢ₋₁ + (Rᵀωᵢ₋₁) × q̇ᵢ ẑ + q̈ᵢ ẑ`,
//! `v̇ᵢ = Rᵀ(ω̇ᵢ₋₁ × p + ωᵢ₋₁ × (ωᵢ₋₁ × p) + v̇ᵢ₋₁)`, with `v̇₀ = −g`
//! (gravity enters as an upward acceleration of the base). The flange body
//! is fixed to the last link. Kinematic quantities are exact reals (`f64`), or
//! balls of them ([`MidRad`](crate::scalar::MidRad)) for a joint state
//! over a time interval: one generic code path.

use crate::kinematics::local_transform;
use crate::model::{MAX_BODIES, RobotModel};
use crate::scalar::{M3, Real, V3};
use ssm_shm_types::MAX_DOF;

/// Motion of every body (links 1..=7, then the flange body), own frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<T = f64> {
    /// Rotation of body `i` in its parent's frame.
    pub rot: [M3<T>; MAX_BODIES],
    /// Origin of body `i` in its parent's frame.
    pub pos: [V3<T>; MAX_BODIES],
    /// Angular velocity.
    pub omega: [V3<T>; MAX_BODIES],
    /// Angular acceleration.
    pub omega_dot: [V3<T>; MAX_BODIES],
    /// Linear acceleration of the origin, gravity included.
    pub acc: [V3<T>; MAX_BODIES],
    /// Orientation of body `i` in the base frame.
    pub world_rot: [M3<T>; MAX_BODIES],
    /// Origin of body `i` in the base frame.
    pub world_pos: [V3<T>; MAX_BODIES],
    /// Bodies in use: the model's links and the payload (`dof + 1`).
    pub bodies: usize,
}

impl<T: Real> Default for Motion<T> {
    fn default() -> Self {
        Self {
            rot: [M3::identity(); MAX_BODIES],
            pos: [V3::zero(); MAX_BODIES],
            omega: [V3::zero(); MAX_BODIES],
            omega_dot: [V3::zero(); MAX_BODIES],
            acc: [V3::zero(); MAX_BODIES],
            world_rot: [M3::identity(); MAX_BODIES],
            world_pos: [V3::zero(); MAX_BODIES],
            bodies: 0,
        }
    }
}

/// Forward pass for the state `(q, q̇, q̈)`, written into `out`.
#[inline]
pub fn body_motion<T: Real>(
    model: &RobotModel,
    q: &[T; MAX_DOF],
    qd: &[T; MAX_DOF],
    qdd: &[T; MAX_DOF],
    out: &mut Motion<T>,
) {
    body_motion_with_gravity(model, model.gravity, q, qd, qdd, out);
}

/// [`body_motion`] under the gravity `g` (base frame, m/s²) instead of
/// the model's: with `g = 0` the regressor is the inertial part only,
/// linear in `q̈` and quadratic in `q̇`.
#[inline]
pub fn body_motion_with_gravity<T: Real>(
    model: &RobotModel,
    g: [f64; 3],
    q: &[T; MAX_DOF],
    qd: &[T; MAX_DOF],
    qdd: &[T; MAX_DOF],
    out: &mut Motion<T>,
) {
    let mut w_prev = V3::<T>::zero();
    let mut wd_prev = V3::<T>::zero();
    let mut a_prev = V3::from_f64([-g[0], -g[1], -g[2]]);
    let mut rw_prev = M3::<T>::identity();
    let mut pw_prev = V3::<T>::zero();
    let n = model.dof;
    out.bodies = n + 1;
    for i in 0..=n {
        let (qi, qdi, qddi) = if i < n {
            (q[i], qd[i], qdd[i])
        } else {
            (T::zero(), T::zero(), T::zero())
        };
        let (r, p) = local_transform(&model.joints[i], qi);
        let w_in = r.tr_mul_v(&w_prev);
        let w = V3([w_in.0[0], w_in.0[1], w_in.0[2] + qdi]);
        let wd_in = r.tr_mul_v(&wd_prev);
        // (Rᵀω) × (q̇ ẑ) = q̇ (w_in.y, −w_in.x, 0)
        let wd = V3([
            wd_in.0[0] + w_in.0[1] * qdi,
            wd_in.0[1] - w_in.0[0] * qdi,
            wd_in.0[2] + qddi,
        ]);
        let a_parent = wd_prev
            .cross(&p)
            .add(&w_prev.cross(&w_prev.cross(&p)))
            .add(&a_prev);
        let a = r.tr_mul_v(&a_parent);
        let rw = rw_prev.mul_m(&r);
        let pw = pw_prev.add(&rw_prev.mul_v(&p));

        out.rot[i] = r;
        out.pos[i] = p;
        out.omega[i] = w;
        out.omega_dot[i] = wd;
        out.acc[i] = a;
        out.world_rot[i] = rw;
        out.world_pos[i] = pw;
        w_prev = w;
        wd_prev = wd;
        a_prev = a;
        rw_prev = rw;
        pw_prev = pw;
    }
}
