//! Safety zones (docs/method.md §1): segment distances between robot and human
//! capsules, the distance each robot capsule sweeps towards the human
//! during the reaction and the stop, and the zone radii.

mod distance;
mod swept;

pub use distance::{Closest, closest_human, segment_distance};
pub use swept::{KinematicsWorkspace, swept_distance};
