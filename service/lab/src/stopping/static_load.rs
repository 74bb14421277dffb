//! The torque a pose asks of each joint at rest, robust over the box: the
//! largest magnitude of the robust enclosure at `q̇ = q̈ = 0` (gravity over
//! every parameter set, the payload up to its bound, the static friction
//! band).

use ssm_core::RobotModel;
use ssm_core::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use ssm_shm_types::MAX_DOF;

/// Per joint, the largest `|τ|` of the robust enclosure at rest at `q`, N m.
pub fn static_load(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
) -> [f64; MAX_DOF] {
    let zero = [0.0; MAX_DOF];
    let b = robust_torque_bounds(model, ws, q, &zero, &zero);
    core::array::from_fn(|i| b[i].lo.abs().max(b[i].hi.abs()))
}
