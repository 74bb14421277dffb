//! A parameter set of the uncertainty box (drawn by `ssm_lab::sampling`,
//! or the nominal one of [`RobotModel::nominal_parameters`]).
//!
//! [`RobotModel::nominal_parameters`]: super::RobotModel::nominal_parameters

use super::types::{Friction, LinkInertia, MAX_BODIES};
use ssm_shm_types::MAX_DOF;

/// One parameter set: bodies (links, then the payload body in the flange
/// frame) and friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSample {
    /// Links 1..=7, then the payload point mass.
    pub bodies: [LinkInertia<f64>; MAX_BODIES],
    /// Friction per joint.
    pub friction: [Friction<f64>; MAX_DOF],
    /// At rest (`q̇ = 0`) the Coulomb force may take any value in
    /// `[−β_c, β_c]`: this is the fraction in `[−1, 1]` it takes.
    pub stiction: [f64; MAX_DOF],
}
