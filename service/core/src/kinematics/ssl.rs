//! Robot capsules: segment ends, the extreme points of their spherical
//! heads, and the velocities of those extreme points.
//!
//! For a capsule with ends `a`, `b` and radius `r`, the unit axis is
//! `u = (b − a)/|b − a|` and the extreme points are `a_e = a − r u`,
//! `b_e = b + r u` (docs/method.md §1). Their velocities follow from
//! `u̇ = (1 − u uᵀ)(ḃ − ȧ)/|b − a|`.

use super::forward::Frames;
use super::velocity::{Twists, point_velocity};
use crate::model::RobotModel;
use crate::scalar::{Real, V3};
use ssm_shm_types::MAX_SSL;

/// Kinematic state of one capsule, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SslState {
    /// Segment end a.
    pub a: V3<f64>,
    /// Segment end b.
    pub b: V3<f64>,
    /// Extreme point beyond a.
    pub a_ext: V3<f64>,
    /// Extreme point beyond b.
    pub b_ext: V3<f64>,
    /// Velocity of `a_ext`.
    pub a_ext_vel: V3<f64>,
    /// Velocity of `b_ext`.
    pub b_ext_vel: V3<f64>,
    /// Radius r_v.
    pub radius: f64,
}

impl Default for SslState {
    fn default() -> Self {
        Self {
            a: V3::zero(),
            b: V3::zero(),
            a_ext: V3::zero(),
            b_ext: V3::zero(),
            a_ext_vel: V3::zero(),
            b_ext_vel: V3::zero(),
            radius: 0.0,
        }
    }
}

/// Segment ends of every capsule (the model's `ssl.len()`; zero beyond).
pub fn ssl_end_points<T: Real>(
    model: &RobotModel,
    frames: &Frames<T>,
) -> [(V3<T>, V3<T>); MAX_SSL] {
    core::array::from_fn(|k| match model.ssl.get(k) {
        Some(s) => (
            frames.point(s.a.frame, &s.a.point),
            frames.point(s.b.frame, &s.b.point),
        ),
        None => (V3::zero(), V3::zero()),
    })
}

/// Extreme points of every capsule (generic, so that a dual-number
/// evaluation gives their velocities exactly).
///
/// Degenerate capsules (ends closer than 1 µm) have both extreme points
/// at their centre: their sphere is then handled by the radius alone.
pub fn ssl_extreme_points<T: Real>(
    model: &RobotModel,
    frames: &Frames<T>,
) -> [(V3<T>, V3<T>); MAX_SSL] {
    let ends = ssl_end_points(model, frames);
    core::array::from_fn(|k| {
        let (a, b) = ends[k];
        let d = b.sub(&a);
        let len = d.dot(&d).sqrt();
        let Some(s) = model.ssl.get(k) else {
            return (a, b);
        };
        if len.re() < 1e-6 {
            return (a, b);
        }
        let u = d.scale(T::from_f64(s.radius).div(len));
        (a.sub(&u), b.add(&u))
    })
}

/// Full kinematic state of every capsule for the poses `frames` and the
/// frame velocities `tw`.
pub fn ssl_states(
    model: &RobotModel,
    frames: &Frames<f64>,
    tw: &Twists,
    out: &mut [SslState; MAX_SSL],
) {
    for (k, s) in model.ssl.iter().enumerate() {
        let a = frames.point(s.a.frame, &s.a.point);
        let b = frames.point(s.b.frame, &s.b.point);
        let va = point_velocity(frames, tw, s.a.frame, &a);
        let vb = point_velocity(frames, tw, s.b.frame, &b);
        let d = b.sub(&a);
        let len = d.norm();
        let st = &mut out[k];
        st.a = a;
        st.b = b;
        st.radius = s.radius;
        if len < 1e-6 {
            st.a_ext = a;
            st.b_ext = b;
            st.a_ext_vel = va;
            st.b_ext_vel = vb;
            continue;
        }
        let u = d.scale(1.0 / len);
        let dv = vb.sub(&va);
        // u̇ = (dv − u (u·dv)) / len
        let udot = dv.sub(&u.scale(u.dot(&dv))).scale(1.0 / len);
        st.a_ext = a.sub(&u.scale(s.radius));
        st.b_ext = b.add(&u.scale(s.radius));
        st.a_ext_vel = va.sub(&udot.scale(s.radius));
        st.b_ext_vel = vb.add(&udot.scale(s.radius));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{forward_kinematics, frame_velocities};
    use crate::scalar::Dual;
    use ssm_shm_types::MAX_DOF;

    /// The analytic extreme-point velocities equal the exact derivative of
    /// the extreme-point positions (dual numbers seeded with q̇).
    #[test]
    fn extreme_point_velocities_match_dual_number_derivatives() {
        let model = RobotModel::panda().unwrap();
        let q = ssm_shm_types::pad(&[0.4, -0.3, 0.8, -1.7, -0.6, 1.4, 0.9]);
        let qd = ssm_shm_types::pad(&[0.9, -1.2, 0.7, 1.5, -2.0, 1.1, 2.3]);
        let mut f = Frames::new();
        forward_kinematics(&model, &q, &mut f);
        let mut tw = Twists::default();
        frame_velocities(&f, &qd, &mut tw);
        let mut sut = [SslState::default(); MAX_SSL];
        ssl_states(&model, &f, &tw, &mut sut);

        let qdual: [Dual; MAX_DOF] = core::array::from_fn(|i| Dual::new(q[i], qd[i]));
        let mut fd = Frames::new();
        forward_kinematics(&model, &qdual, &mut fd);
        let ext = ssl_extreme_points(&model, &fd);
        for k in 0..model.ssl.len() {
            for c in 0..3 {
                assert!((ext[k].0.0[c].re - sut[k].a_ext.0[c]).abs() < 1e-12);
                assert!((ext[k].0.0[c].eps - sut[k].a_ext_vel.0[c]).abs() < 1e-12);
                assert!((ext[k].1.0[c].eps - sut[k].b_ext_vel.0[c]).abs() < 1e-12);
            }
            // The extreme points lie r beyond the ends.
            let da = sut[k].a_ext.sub(&sut[k].a).norm();
            assert!((da - model.ssl[k].radius).abs() < 1e-12);
        }
    }
}
