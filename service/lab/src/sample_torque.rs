//! The torque one sampled parameter set needs (nominal Newton–Euler, with
//! the static Coulomb force of the sample at joints at rest).

use ssm_core::dynamics::{DynamicsWorkspace, inverse_dynamics_with};
use ssm_core::model::{ParamSample, RobotModel};
use ssm_shm_types::MAX_DOF;

/// Torque of the parameter set `p` at `(q, q̇, q̈)`.
pub fn sample_torque(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    p: &ParamSample,
    q: &[f64; MAX_DOF],
    qd: &[f64; MAX_DOF],
    qdd: &[f64; MAX_DOF],
) -> [f64; MAX_DOF] {
    let mut tau = inverse_dynamics_with(model, ws, q, qd, qdd, &p.bodies, &p.friction);
    for i in 0..model.dof {
        if qd[i] == 0.0 {
            tau[i] += p.stiction[i] * p.friction[i].coulomb;
        }
    }
    tau
}
