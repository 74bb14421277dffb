//! The single-axis move: one joint turning at a constant speed through a
//! pose, the others held, on a straight path to the joint's range end.

use ssm_core::RobotModel;
use ssm_shm_types::{JointPath, MAX_DOF, POLY_COEFFS, PathError, TimingPoint};

/// The longest stretch of a single-axis path, rad (a continuous joint's
/// range is cut here; no stop in the table comes near it).
pub const MAX_SPAN: f64 = 2.0 * core::f64::consts::PI;

/// A single-axis move at its start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMove {
    /// The path: `q(γ) = q0 + dir·span·γ` for the moving joint, `q0` for
    /// the others, `γ ∈ [0, 1]`.
    pub path: JointPath,
    /// At `γ = 0`, moving at the speed (`γ̇ = speed / span`, `γ̈ = 0`).
    pub start: TimingPoint,
    /// The moving joint (0-based).
    pub joint: usize,
    /// +1 or −1.
    pub dir: f64,
    /// Joint speed, rad/s.
    pub speed: f64,
    /// The path's stretch in the joint, rad: to its range end, at most
    /// [`MAX_SPAN`].
    pub span: f64,
}

/// Why a single-axis move cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AxisMoveError {
    /// The joint index is not one of the model's.
    #[error("joint {joint} is not one of the model's {dof}")]
    Joint {
        /// 0-based.
        joint: usize,
        /// The model's joints.
        dof: usize,
    },
    /// Speed or direction not usable.
    #[error("speed {speed} rad/s and direction {dir}: need a finite speed > 0 and direction ±1")]
    Speed {
        /// rad/s.
        speed: f64,
        /// As given.
        dir: f64,
    },
    /// The pose is outside the joint's range, or at its end in this
    /// direction.
    #[error("joint {joint} at {q} rad has no room to move in direction {dir} (range {lo} .. {hi})")]
    NoRoom {
        /// 0-based.
        joint: usize,
        /// rad.
        q: f64,
        /// ±1.
        dir: f64,
        /// rad.
        lo: f64,
        /// rad.
        hi: f64,
    },
    /// The path does not validate.
    #[error("the single-axis path: {0}")]
    Path(#[from] PathError),
}

/// `joint` moving in direction `dir` (±1) at `speed` rad/s through `q0`,
/// the other joints held at `q0`.
pub fn axis_move(
    model: &RobotModel,
    q0: &[f64; MAX_DOF],
    joint: usize,
    dir: f64,
    speed: f64,
) -> Result<AxisMove, AxisMoveError> {
    let n = model.dof;
    if joint >= n {
        return Err(AxisMoveError::Joint { joint, dof: n });
    }
    if !(speed.is_finite() && speed > 0.0) || (dir != 1.0 && dir != -1.0) {
        return Err(AxisMoveError::Speed { speed, dir });
    }
    let (lo, hi) = (model.limits.q_min[joint], model.limits.q_max[joint]);
    let q = q0[joint];
    let room = if dir > 0.0 { hi - q } else { q - lo };
    if !(q >= lo && q <= hi && room > 1e-6) {
        return Err(AxisMoveError::NoRoom {
            joint,
            q,
            dir,
            lo,
            hi,
        });
    }
    let span = room.min(MAX_SPAN);
    let coeffs: Vec<[f64; POLY_COEFFS]> = (0..n)
        .map(|j| {
            let mut c = [0.0; POLY_COEFFS];
            c[0] = q0[j];
            if j == joint {
                c[1] = dir * span;
            }
            c
        })
        .collect();
    let path = JointPath::new(&[0.0, 1.0], &[coeffs])?;
    Ok(AxisMove {
        path,
        start: TimingPoint {
            gamma: 0.0,
            gamma_dot: speed / span,
            gamma_ddot: 0.0,
            gamma_dddot: 0.0,
        },
        joint,
        dir,
        speed,
        span,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_move_turns_one_joint_at_its_speed() {
        let m = RobotModel::panda().unwrap();
        let mv = axis_move(&m, &m.home, 1, -1.0, 0.8).unwrap();
        let s = ssm_core::stop::joint_state(&mv.path, &mv.start);
        for j in 0..m.dof {
            assert_eq!(s.q[j], m.home[j]);
            let v = if j == 1 { -0.8 } else { 0.0 };
            assert!((s.qd[j] - v).abs() < 1e-12, "{j}: {}", s.qd[j]);
            assert_eq!(s.qdd[j], 0.0);
        }
        // The path ends at the joint's range end.
        let end = mv.path.eval(1.0).q[1];
        assert!((end - m.limits.q_min[1]).abs() < 1e-12);
    }

    #[test]
    fn bad_moves_are_refused() {
        let m = RobotModel::panda().unwrap();
        assert!(matches!(
            axis_move(&m, &m.home, 7, 1.0, 1.0),
            Err(AxisMoveError::Joint { .. })
        ));
        assert!(matches!(
            axis_move(&m, &m.home, 0, 1.0, f64::NAN),
            Err(AxisMoveError::Speed { .. })
        ));
        let mut q = m.home;
        q[0] = m.limits.q_max[0];
        assert!(matches!(
            axis_move(&m, &q, 0, 1.0, 1.0),
            Err(AxisMoveError::NoRoom { .. })
        ));
        assert!(axis_move(&m, &q, 0, -1.0, 1.0).is_ok());
    }
}
