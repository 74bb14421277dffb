//! Frame velocities (angular velocity and origin velocity, base frame).

use super::forward::Frames;
use crate::model::MAX_FRAMES;
use crate::scalar::V3;
use ssm_shm_types::MAX_DOF;

/// Angular velocity of each frame and linear velocity of its origin, both
/// in the base frame; index as in [`Frames`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Twists {
    /// Angular velocity, rad/s.
    pub omega: [V3<f64>; MAX_FRAMES + 1],
    /// Velocity of the frame origin, m/s.
    pub vel: [V3<f64>; MAX_FRAMES + 1],
}

impl Default for Twists {
    fn default() -> Self {
        Self {
            omega: [V3::zero(); MAX_FRAMES + 1],
            vel: [V3::zero(); MAX_FRAMES + 1],
        }
    }
}

/// Velocities of all frames for joint speeds `qd` at the poses `frames`.
/// Joint `i` (1-based) turns about the z axis of frame `i`.
pub fn frame_velocities(frames: &Frames<f64>, qd: &[f64; MAX_DOF], out: &mut Twists) {
    out.omega[0] = V3::zero();
    out.vel[0] = V3::zero();
    let n = frames.dof;
    for i in 1..=n + 1 {
        let d = frames.pos[i].sub(&frames.pos[i - 1]);
        out.vel[i] = out.vel[i - 1].add(&out.omega[i - 1].cross(&d));
        let w = if i <= n {
            frames.rot[i].col(2).scale(qd[i - 1])
        } else {
            V3::zero()
        };
        out.omega[i] = out.omega[i - 1].add(&w);
    }
}

/// Velocity of a point `p` (base coordinates) fixed to frame `frame`.
#[inline]
pub fn point_velocity(frames: &Frames<f64>, tw: &Twists, frame: usize, p: &V3<f64>) -> V3<f64> {
    let r = p.sub(&frames.pos[frame]);
    tw.vel[frame].add(&tw.omega[frame].cross(&r))
}
