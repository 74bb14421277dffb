//! Scenario models of the method's reference experiment (METHOD.md §6).

mod human;
mod trajectory;

pub use human::{walking_human, HumanModel};
pub use trajectory::{random_task, KinematicLimits, Task, TaskError, READY_POSE};
