//! The distance a robot capsule sweeps towards the human while the robot
//! follows a timing law on its path: `∫ v_k dt` with
//! `v_k = max(|ȧ_e · δ_k|, |ḃ_e · δ_k|)` (docs/method.md §1), integrated on the
//! controller grid with the larger of the two end speeds of each step
//! (an upper sum for speeds monotone within a step).

use crate::kinematics::{
    Frames, SslState, Twists, forward_kinematics, frame_velocities, ssl_states,
};
use crate::model::RobotModel;
use crate::scalar::V3;
use crate::stop::joint_state;
use ssm_shm_types::{JointPath, MAX_SSL, TimingPoint};

/// Kinematics buffers.
#[derive(Debug, Clone, Default)]
pub struct KinematicsWorkspace {
    /// Frame poses.
    pub frames: Frames<f64>,
    /// Frame velocities.
    pub twists: Twists,
    /// Capsule states.
    pub ssl: [SslState; MAX_SSL],
}

fn speeds(
    model: &RobotModel,
    ws: &mut KinematicsWorkspace,
    path: &JointPath,
    tp: &TimingPoint,
    delta: &[V3<f64>; MAX_SSL],
) -> [f64; MAX_SSL] {
    let s = joint_state(path, tp);
    forward_kinematics(model, &s.q, &mut ws.frames);
    frame_velocities(&ws.frames, &s.qd, &mut ws.twists);
    ssl_states(model, &ws.frames, &ws.twists, &mut ws.ssl);
    core::array::from_fn(|k| {
        let st = &ws.ssl[k];
        st.a_ext_vel
            .dot(&delta[k])
            .abs()
            .max(st.b_ext_vel.dot(&delta[k]).abs())
    })
}

/// Adds to `out[k]` the distance capsule `k` sweeps along `δ_k` between
/// `t_from` and `t_to` while `law(t)` gives the timing state, on a grid of
/// step `dt`.
#[allow(clippy::too_many_arguments)]
pub fn swept_distance<F: Fn(f64) -> TimingPoint>(
    model: &RobotModel,
    ws: &mut KinematicsWorkspace,
    path: &JointPath,
    law: F,
    t_from: f64,
    t_to: f64,
    dt: f64,
    delta: &[V3<f64>; MAX_SSL],
    out: &mut [f64; MAX_SSL],
) {
    if !(t_to > t_from) || !(dt > 0.0) {
        return;
    }
    let mut t = t_from;
    let mut v = speeds(model, ws, path, &law(t), delta);
    while t < t_to {
        let next = (t + dt).min(t_to);
        let v_next = speeds(model, ws, path, &law(next), delta);
        for k in 0..model.ssl.len() {
            out[k] += (next - t) * v[k].max(v_next[k]);
        }
        t = next;
        v = v_next;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ssm_shm_types::StopPlan;

    /// Along a straight-ish motion the swept distance towards a fixed
    /// direction matches the change of the extreme point's coordinate
    /// (independent: positions by forward kinematics, no velocities).
    #[test]
    fn swept_distance_bounds_the_displacement_of_the_extreme_points() {
        let model = RobotModel::panda().unwrap();
        let (path, law) = crate::stop::test_leg();
        let s = law.eval(0.9);
        let plan = StopPlan::new(0.9, s.gamma, s.gamma_dot, s.gamma_ddot, 0.2);
        let mut delta = [V3([0.6, 0.8, 0.0]); MAX_SSL];
        delta[..3].copy_from_slice(&[
            V3([1.0, 0.0, 0.0]),
            V3([0.0, 1.0, 0.0]),
            V3([0.0, 0.0, 1.0]),
        ]);
        let mut ws = KinematicsWorkspace::default();
        let mut sut = [0.0; MAX_SSL];
        swept_distance(
            &model,
            &mut ws,
            &path,
            |t| plan.eval(t),
            0.9,
            1.1,
            0.001,
            &delta,
            &mut sut,
        );
        // Displacement of each extreme point along δ (positions only).
        let pos = |t: f64, ws: &mut KinematicsWorkspace| {
            let st = joint_state(&path, &plan.eval(t));
            forward_kinematics(&model, &st.q, &mut ws.frames);
            crate::kinematics::ssl_extreme_points(&model, &ws.frames)
        };
        let (p0, p1) = (pos(0.9, &mut ws), pos(1.1, &mut ws));
        for k in 0..model.ssl.len() {
            let da = p1[k].0.sub(&p0[k].0).dot(&delta[k]).abs();
            let db = p1[k].1.sub(&p0[k].1).dot(&delta[k]).abs();
            assert!(
                sut[k] + 1e-9 >= da.max(db) * 0.999,
                "capsule {k}: {} < {}",
                sut[k],
                da.max(db)
            );
            assert!(sut[k] > 0.0);
        }
    }
}
