//! Scenario models of the method's reference experiment (docs/method.md §6):
//! random joint trajectories, the walking human, and the reference
//! scenario sampled into the messages the service receives.
//!
//! ```
//! use ssm_testkit::scenario::{walking_human, HumanModel};
//! let h = HumanModel::default();
//! let caps = walking_human(&h, 2.5);
//! assert_eq!(caps.len(), 6);
//! ```

mod human;
mod reference;
mod rules;
mod trajectory;

pub use human::{FloorFrame, HumanModel, walking_human};
pub use reference::{
    BASE_COLUMN_RADIUS, CLEARANCE_POINTS, REFERENCE_SPREAD, ScenarioInputs, kinematic_limits,
    leg_clear, leg_refusal, leg_torque_excess, pose_clear, pose_refusal, reference_task,
    reference_task_with, scenario_inputs,
};
pub use rules::{Refusals, Rule, up};
/// The restart law (in the client: a controller at rest publishes it).
pub use ssm_client::restart_law;
pub use trajectory::{
    BRAKE_TIME, KinematicLimits, MAX_BACKTRACKS, MAX_LEG_DRAWS, READY_POSE, Spread, Task,
    TaskError, joint_range_acceptance, max_leg_step, random_task,
};
