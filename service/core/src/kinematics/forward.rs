//! Forward kinematics over the joint placements: frame `i` is its fixed
//! placement in frame `i − 1`, turned by `qᵢ` about its own z axis.

use crate::model::{JointPlacement, MAX_FRAMES, RobotModel};
use crate::scalar::{M3, Real, V3};
use ssm_shm_types::MAX_DOF;

/// World poses of the base (index 0), the joint frames (`1..=dof`) and
/// the flange (`dof + 1`); identity beyond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames<T> {
    /// Orientation: columns are the frame's axes in the base frame.
    pub rot: [M3<T>; MAX_FRAMES + 1],
    /// Origin in the base frame.
    pub pos: [V3<T>; MAX_FRAMES + 1],
    /// Joints of the model that filled them (`dof + 2` poses in use).
    pub dof: usize,
}

impl<T: Real> Frames<T> {
    /// Identity poses (a buffer to fill).
    pub fn new() -> Self {
        Self {
            rot: [M3::identity(); MAX_FRAMES + 1],
            pos: [V3::zero(); MAX_FRAMES + 1],
            dof: 0,
        }
    }

    /// A point given in frame `frame`, in the base frame.
    #[inline]
    pub fn point(&self, frame: usize, p: &[f64; 3]) -> V3<T> {
        let r = &self.rot[frame];
        let local = V3::<T>::from_f64(*p);
        self.pos[frame].add(&r.mul_v(&local))
    }
}

impl<T: Real> Default for Frames<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Transform of frame `i` in frame `i − 1` for joint value `q`:
/// `(rot, pos) · RotZ(q)`, i.e. rotation `rot · RotZ(q)`, origin `pos`.
#[inline]
pub fn local_transform<T: Real>(j: &JointPlacement, q: T) -> (M3<T>, V3<T>) {
    let (st, ct) = q.sin_cos();
    let r = &j.rot.0;
    // Columns: rot·(ct, st, 0), rot·(−st, ct, 0), rot·(0, 0, 1).
    let row = |k: usize| {
        [
            ct * r[k][0] + st * r[k][1],
            ct * r[k][1] - st * r[k][0],
            T::from_f64(r[k][2]),
        ]
    };
    (M3([row(0), row(1), row(2)]), V3::from_f64(j.pos))
}

/// Poses of all frames at joint position `q`, written into `out`.
pub fn forward_kinematics<T: Real>(model: &RobotModel, q: &[T; MAX_DOF], out: &mut Frames<T>) {
    out.rot[0] = M3::identity();
    out.pos[0] = V3::zero();
    let n = model.dof;
    out.dof = n;
    for i in 0..=n {
        let qi = if i < n { q[i] } else { T::zero() };
        let (r, p) = local_transform(&model.joints[i], qi);
        out.pos[i + 1] = out.pos[i].add(&out.rot[i].mul_v(&p));
        out.rot[i + 1] = out.rot[i].mul_m(&r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &V3<f64>, b: [f64; 3]) -> bool {
        (0..3).all(|k| (a.0[k] - b[k]).abs() < 1e-12)
    }

    /// Hand-derived frame origins of the Panda at q = 0 (all joint z axes
    /// in a vertical plane; see the derivation in dynamics::tests).
    #[test]
    fn s_27_panda_frame_origins_match_hand_derivation() {
        let model = RobotModel::panda().unwrap();
        let mut sut = Frames::new();
        forward_kinematics(&model, &[0.0; MAX_DOF], &mut sut);
        assert!(close(&sut.pos[1], [0.0, 0.0, 0.333]));
        assert!(close(&sut.pos[3], [0.0, 0.0, 0.649]));
        assert!(close(&sut.pos[4], [0.0825, 0.0, 0.649]));
        assert!(close(&sut.pos[5], [0.0, 0.0, 1.033]));
        assert!(close(&sut.pos[7], [0.088, 0.0, 1.033]));
        assert!(close(&sut.pos[8], [0.088, 0.0, 0.926]));
        // Flange z axis points down at q = 0.
        assert!(close(&sut.rot[8].col(2), [0.0, 0.0, -1.0]));
    }

    #[test]
    fn rotations_stay_orthonormal() {
        let model = RobotModel::panda().unwrap();
        let mut sut = Frames::new();
        forward_kinematics(
            &model,
            &[0.3, -0.7, 1.1, -2.0, 0.4, 1.9, -0.8, 0.0],
            &mut sut,
        );
        for r in &sut.rot {
            let rtr = r.transpose().mul_m(r);
            for i in 0..3 {
                for j in 0..3 {
                    let e = if i == j { 1.0 } else { 0.0 };
                    assert!((rtr.0[i][j] - e).abs() < 1e-12);
                }
            }
        }
    }
}
