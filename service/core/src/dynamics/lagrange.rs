//! An independent formulation of the dynamics, to check Newton–Euler:
//! Lagrange's equations `τ = M(q) q̈ + c(q, q̇) + g(q) + f(q̇)` with
//!
//! * `M = Σ_j m_j J_vjᵀ J_vj + J_ωjᵀ R_j I_cj R_jᵀ J_ωj` from the geometric
//!   Jacobians of each body's centre of mass,
//! * `c = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q` (the Christoffel form), and
//! * `g = ∂V/∂q`, `V = −Σ_j m_j gᵀ p_cj`,
//!
//! where the derivatives of `M` and `V` come from dual numbers (exact to
//! rounding, no finite differences). Costs 8 evaluations of `M`: a test
//! and reporting tool, not for the check.

use super::friction::friction_torque;
use crate::kinematics::{Frames, forward_kinematics};
use crate::model::{Friction, LinkInertia, MAX_BODIES, RobotModel};
use crate::scalar::{Dual, Real, V3};
use ssm_shm_types::MAX_DOF;

/// The terms of Lagrange's equations at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LagrangeTerms {
    /// Mass matrix `M(q)`.
    pub mass: [[f64; MAX_DOF]; MAX_DOF],
    /// Coriolis and centrifugal torques `c(q, q̇)`.
    pub coriolis: [f64; MAX_DOF],
    /// Gravity torques `g(q)`.
    pub gravity: [f64; MAX_DOF],
}

fn sym_apply<T: Real>(i: &[f64; 6], v: &V3<T>) -> V3<T> {
    let x = &v.0;
    V3([
        x[0] * i[0] + x[1] * i[1] + x[2] * i[2],
        x[0] * i[1] + x[1] * i[3] + x[2] * i[4],
        x[0] * i[2] + x[1] * i[4] + x[2] * i[5],
    ])
}

/// Mass matrix and potential energy at `q`, over any real scalar.
fn mass_and_potential<T: Real>(
    model: &RobotModel,
    bodies: &[LinkInertia<f64>; MAX_BODIES],
    q: &[T; MAX_DOF],
) -> ([[T; MAX_DOF]; MAX_DOF], T) {
    let mut fr = Frames::<T>::new();
    forward_kinematics(model, q, &mut fr);
    let mut m = [[T::zero(); MAX_DOF]; MAX_DOF];
    let mut v = T::zero();
    let g = V3::<T>::from_f64(model.gravity);
    let n = model.dof;
    for (j, b) in bodies.iter().enumerate().take(n + 1) {
        if b.mass == 0.0 && b.inertia.iter().all(|x| *x == 0.0) {
            continue;
        }
        let frame = j + 1;
        let rot = fr.rot[frame];
        let pc = fr.point(frame, &b.com.0);
        v = v - g.dot(&pc) * b.mass;
        let njoints = (j + 1).min(n);
        let mut jv = [V3::<T>::zero(); MAX_DOF];
        let mut jw_local = [V3::<T>::zero(); MAX_DOF];
        for k in 0..njoints {
            let z = fr.rot[k + 1].col(2);
            jv[k] = z.cross(&pc.sub(&fr.pos[k + 1]));
            jw_local[k] = rot.tr_mul_v(&z);
        }
        for k in 0..njoints {
            let iw = sym_apply(&b.inertia, &jw_local[k]);
            for l in 0..njoints {
                m[k][l] = m[k][l] + jv[k].dot(&jv[l]) * b.mass + jw_local[l].dot(&iw);
            }
        }
    }
    (m, v)
}

/// Mass matrix `M(q)` of the given bodies.
pub fn mass_matrix(
    model: &RobotModel,
    bodies: &[LinkInertia<f64>; MAX_BODIES],
    q: &[f64; MAX_DOF],
) -> [[f64; MAX_DOF]; MAX_DOF] {
    mass_and_potential(model, bodies, q).0
}

/// `M`, `c` and `g` at `(q, q̇)` by Lagrange's equations.
pub fn lagrange_terms(
    model: &RobotModel,
    bodies: &[LinkInertia<f64>; MAX_BODIES],
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
) -> LagrangeTerms {
    let seeded = |dir: &[f64; MAX_DOF]| -> [Dual; MAX_DOF] {
        core::array::from_fn(|i| Dual::new(q[i], dir[i]))
    };
    // Ṁ along q̇.
    let (m_dot, _) = mass_and_potential(model, bodies, &seeded(qd));
    let mass: [[f64; MAX_DOF]; MAX_DOF] =
        core::array::from_fn(|k| core::array::from_fn(|l| m_dot[k][l].re));
    let n = model.dof;
    let mut coriolis = [0.0; MAX_DOF];
    for k in 0..n {
        coriolis[k] = (0..n).map(|l| m_dot[k][l].eps * qd[l]).sum();
    }
    let mut gravity = [0.0; MAX_DOF];
    for k in 0..n {
        let mut e = [0.0; MAX_DOF];
        e[k] = 1.0;
        let (dm, v) = mass_and_potential(model, bodies, &seeded(&e));
        let mut quad = 0.0;
        for a in 0..n {
            for b in 0..n {
                quad += qd[a] * dm[a][b].eps * qd[b];
            }
        }
        coriolis[k] -= 0.5 * quad;
        gravity[k] = v.eps;
    }
    LagrangeTerms {
        mass,
        coriolis,
        gravity,
    }
}

/// Inverse dynamics by Lagrange's equations (friction included,
/// `sign(0) = 0`): the independent check of
/// [`inverse_dynamics_with`](super::inverse_dynamics_with).
pub fn lagrange_inverse_dynamics(
    model: &RobotModel,
    bodies: &[LinkInertia<f64>; MAX_BODIES],
    friction: &[Friction<f64>; MAX_DOF],
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
) -> [f64; MAX_DOF] {
    let t = lagrange_terms(model, bodies, q, qd);
    let n = model.dof;
    core::array::from_fn(|i| {
        if i >= n {
            return 0.0;
        }
        let mq: f64 = (0..n).map(|k| t.mass[i][k] * qdd[k]).sum();
        mq + t.coriolis[i] + t.gravity[i] + friction_torque(&friction[i], qd[i])
    })
}
