//! Scenario models of the method's reference experiment (docs/method.md §6).

mod human;
mod restart;
mod trajectory;

pub use human::{HumanModel, walking_human};
pub use restart::restart_law;
pub use trajectory::{
    KinematicLimits, MAX_BACKTRACKS, MAX_LEG_DRAWS, READY_POSE, Spread, Task, TaskError,
    random_task,
};
