//! Inverse dynamics: nominal and interval recursive Newton–Euler (one
//! generic code path), the barycentric regressor and the exact-over-box
//! torque enclosure the service uses, and an independent Lagrangian
//! formulation to check them against.
//!
//! ```
//! use ssm_core::dynamics::{inverse_dynamics, robust_torque_bounds, DynamicsWorkspace};
//! use ssm_core::model::RobotModel;
//!
//! let model = RobotModel::panda().unwrap();
//! let mut ws = DynamicsWorkspace::new();
//! // Joint-space arrays hold MAX_DOF entries; the model uses `dof` of them.
//! let q = ssm_shm_types::pad(&[0.1; 7]);
//! let (qd, qdd) = (ssm_shm_types::pad(&[0.2; 7]), ssm_shm_types::pad(&[0.3; 7]));
//! let tau = inverse_dynamics(&model, &mut ws, &q, &qd, &qdd);
//! let band = robust_torque_bounds(&model, &mut ws, &q, &qd, &qdd);
//! for i in 0..model.dof {
//!     assert!(band[i].contains(tau[i]));
//! }
//! ```

mod bary_box_bounds;
mod friction;
mod lagrange;
mod motion;
mod regressor;
mod rnea;
mod robust_bounds;
mod workspace;

pub use bary_box_bounds::{ROUNDING_PAD, bary_box_bounds, bary_box_bounds_from_regressor};
pub use friction::{friction_torque, friction_torque_box};
pub use lagrange::{LagrangeTerms, lagrange_inverse_dynamics, lagrange_terms, mass_matrix};
pub use motion::{Motion, body_motion, body_motion_with_gravity};
pub use regressor::{Regressor, regressor};
pub use rnea::{interval_rnea, inverse_dynamics, inverse_dynamics_with, rnea_backward};
pub use robust_bounds::{g_range, robust_bounds_from_regressor, robust_torque_bounds};
pub use workspace::DynamicsWorkspace;
