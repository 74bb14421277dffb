//! The stop plan under verification, and what every pass of it reads.

use crate::model::RobotModel;
use crate::stop::between::Curvature;
use ssm_shm_types::{JointPath, StopPlan};

/// A stop plan on its path, with the settings and bounds its passes share.
#[derive(Clone, Copy)]
pub(super) struct Candidate<'a> {
    /// The robot.
    pub model: &'a RobotModel,
    /// The path the stop runs along.
    pub path: &'a JointPath,
    /// The plan.
    pub plan: &'a StopPlan,
    /// A time the controller's grid passes through, s.
    pub t_ref: f64,
    /// Controller period, s.
    pub dt: f64,
    /// Bounds on the second derivatives along the stop (the margins
    /// between points).
    pub curv: &'a Curvature,
    /// Work the verification may do, in sub-units of [`crate::stop::work`].
    pub budget: u32,
    /// Stop at the first violation.
    pub early_exit: bool,
}
