//! Recursive Newton–Euler, backward pass written once over the parameter
//! scalar: `f64` gives the nominal inverse dynamics, [`Interval`] the
//! published interval RNEA (IA-RNEA) over the parameter box.
//!
//! Per body, in Craig's form with the parameters `(m, c, I_c)` of the
//! model file:
//! `v̇_c = ω̇ × c + ω × (ω × c) + v̇`, `F = m v̇_c`,
//! `N = I_c ω̇ + ω × (I_c ω)`,
//! `fᵢ = R fᵢ₊₁ + F`, `nᵢ = N + R nᵢ₊₁ + c × F + p × (R fᵢ₊₁)`,
//! `τᵢ = nᵢ · ẑ` (+ friction).
//! Over intervals, the products `m · v̇_c` and `c × F` multiply quantities
//! that depend on the same parameters: the dependency effect that makes
//! this enclosure wider than [`robust_torque_bounds`](super::robust_torque_bounds).

use super::friction::{friction_torque, friction_torque_box};
use super::motion::{Motion, body_motion};
use super::workspace::DynamicsWorkspace;
use crate::model::{Friction, LinkInertia, MAX_BODIES, RobotModel};
use crate::scalar::{Interval, Scalar, V3, sym_mul};
use ssm_shm_types::MAX_DOF;

/// Rigid-body joint torques (no friction) for the motion `m` and body
/// parameters `bodies` (links, then the flange/payload body).
pub fn rnea_backward<S: Scalar>(m: &Motion, bodies: &[LinkInertia<S>; MAX_BODIES]) -> [S; MAX_DOF] {
    let mut tau = [S::zero(); MAX_DOF];
    let mut f_child = V3::<S>::zero();
    let mut n_child = V3::<S>::zero();
    let nb = m.bodies.clamp(1, MAX_BODIES);
    for i in (0..nb).rev() {
        let b = &bodies[i];
        let (w, wd, a) = (&m.omega[i], &m.omega_dot[i], &m.acc[i]);
        let vc = wd
            .cross_s(&b.com)
            .add(&w.cross_s(&w.cross_s(&b.com)))
            .add(&V3::from_f64(a.0));
        let big_f = vc.scale(b.mass);
        let iw = sym_mul(&b.inertia, w);
        let big_n = sym_mul(&b.inertia, wd).add(&w.cross_s(&iw));
        let (mut f, mut n) = (big_f, big_n.add(&b.com.cross(&big_f)));
        if i + 1 < nb {
            let (r, p) = (&m.rot[i + 1], &m.pos[i + 1]);
            let rf = r.mul_s(&f_child);
            f = f.add(&rf);
            n = n.add(&r.mul_s(&n_child)).add(&p.cross_s(&rf));
        }
        if i + 1 < nb {
            tau[i] = n.0[2];
        }
        f_child = f;
        n_child = n;
    }
    tau
}

/// Nominal inverse dynamics with the model's nominal parameters, no
/// payload, friction included (`sign(0) = 0`).
pub fn inverse_dynamics(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
) -> [f64; MAX_DOF] {
    inverse_dynamics_with(
        model,
        ws,
        q,
        qd,
        qdd,
        &model.nominal_bodies(),
        &model.friction,
    )
}

/// Inverse dynamics for an explicit parameter set (bodies: links, then the
/// payload body in the flange frame; friction per joint).
pub fn inverse_dynamics_with(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
    bodies: &[LinkInertia<f64>; MAX_BODIES],
    friction: &[Friction<f64>; MAX_DOF],
) -> [f64; MAX_DOF] {
    body_motion(model, q, qd, qdd, &mut ws.motion);
    let mut tau = rnea_backward(&ws.motion, bodies);
    for i in 0..model.dof {
        tau[i] += friction_torque(&friction[i], qd[i]);
    }
    tau
}

/// The published interval RNEA over the model's parameter box and payload
/// bound: the paper's baseline enclosure.
pub fn interval_rnea(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
) -> [Interval; MAX_DOF] {
    body_motion(model, q, qd, qdd, &mut ws.motion);
    let mut tau = rnea_backward(&ws.motion, &model.box_bodies());
    for i in 0..model.dof {
        tau[i] = tau[i] + friction_torque_box(&model.uncertainty.friction[i], qd[i]);
    }
    tau
}
