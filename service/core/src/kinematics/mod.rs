//! Forward kinematics over any [`Real`](crate::scalar::Real) scalar, frame
//! velocities, and the robot capsules' end and extreme points.
//!
//! Convention: every pose is of a frame in the base frame (frame 0);
//! `rot[i]` has the axes of frame `i` as columns, `pos[i]` is its origin.
//! Index 0 is the base, 1..=7 the joint frames, 8 the flange.

mod forward;
mod ssl;
mod velocity;

pub use forward::{Frames, forward_kinematics, local_transform};
pub use ssl::{SslState, ssl_end_points, ssl_extreme_points, ssl_states};
pub use velocity::{Twists, frame_velocities, point_velocity};
