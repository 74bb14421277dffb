//! Category 0 from the integrator's brake data (`[brakes]`): the drives
//! are cut at the stop signal and the joint's brake acts after its delay.
//! Computed, not verified by the check: a rigid-arm model with the other
//! joints held by their own brakes.
//!
//! For joint `j` at speed `v` through pose `q` (robust over the box, the
//! payload up to its bound):
//!
//! * `M_lo ≤ M_jj ≤ M_hi`, the joint's inertia with the others held, from
//!   the robust torque for `q̈ = e_j` without gravity at rest (less the
//!   static Coulomb band, which that bound holds);
//! * `G`, the largest robust static torque on `j` (gravity over the box,
//!   with the static friction band), taken over 17 points of the travel;
//! * during the delay `d` the joint may speed up by `a_g = G / M_lo`:
//!   `v₁ = v + a_g d`, travel `v d + a_g d²/2`;
//! * then the brake decelerates it by at least `α = (τ_b − G) / M_hi`:
//!   `v₁ / α` more, over `v₁² / (2α)`; a brake below `G` cannot stop it.
//!
//! Friction, which would help, is left out of the motion.

use ssm_core::RobotModel;
use ssm_core::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use ssm_shm_types::MAX_DOF;

use super::static_load::static_load;

/// A joint's brake.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Brake {
    /// From the stop signal until the brake acts, s.
    pub delay: f64,
    /// The brake's torque, N m.
    pub torque: f64,
}

/// A category-0 stop.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Category0 {
    /// Stop time, s.
    pub t_s: f64,
    /// The joint's stopping angle, rad.
    pub angle: f64,
    /// The flange's travel (`lever · angle`), m.
    pub tool_distance: f64,
    /// `M_lo`, `M_hi`, kg m².
    pub inertia: [f64; 2],
    /// `G`, N m.
    pub load: f64,
    /// `a_g`, rad/s².
    pub free_acceleration: f64,
    /// `α`, rad/s².
    pub deceleration: f64,
}

/// Why no category-0 stop can be computed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Category0Error {
    /// The brake's torque does not exceed the static load.
    #[error(
        "the brake's {torque} N m does not exceed the static load {load:.2} N m: it cannot stop the joint"
    )]
    BrakeBelowLoad {
        /// N m.
        torque: f64,
        /// N m.
        load: f64,
    },
    /// The inertia bound is not positive (a box too wide to bound it).
    #[error("the joint's inertia is not bounded above 0 over the box ({lo} .. {hi} kg m²)")]
    Inertia {
        /// kg m².
        lo: f64,
        /// kg m².
        hi: f64,
    },
}

/// The category-0 stop of joint `j` at `speed` (rad/s, toward its upper
/// end) through `pose`, the flange `lever` m from the joint's axis.
pub fn category0(
    model: &RobotModel,
    pose: &[f64; MAX_DOF],
    j: usize,
    speed: f64,
    lever: f64,
    brake: Brake,
) -> Result<Category0, Category0Error> {
    let mut ws = DynamicsWorkspace::new();
    let zero = [0.0; MAX_DOF];
    let mut unit = [0.0; MAX_DOF];
    unit[j] = 1.0;
    let mut weightless = model.clone();
    weightless.gravity = [0.0; 3];
    let b = robust_torque_bounds(&weightless, &mut ws, pose, &zero, &unit);
    let c = model.uncertainty.friction[j].coulomb.mag();
    let (m_lo, m_hi) = (b[j].lo + c, b[j].hi - c);
    if !(m_lo > 0.0 && m_hi >= m_lo) {
        return Err(Category0Error::Inertia { lo: m_lo, hi: m_hi });
    }
    let stop = |g: f64| -> Result<Category0, Category0Error> {
        if !(brake.torque > g) {
            return Err(Category0Error::BrakeBelowLoad {
                torque: brake.torque,
                load: g,
            });
        }
        let a_g = g / m_lo;
        let alpha = (brake.torque - g) / m_hi;
        let d = brake.delay;
        let v1 = speed + a_g * d;
        let angle = speed * d + 0.5 * a_g * d * d + v1 * v1 / (2.0 * alpha);
        Ok(Category0 {
            t_s: d + v1 / alpha,
            angle,
            tool_distance: lever * angle,
            inertia: [m_lo, m_hi],
            load: g,
            free_acceleration: a_g,
            deceleration: alpha,
        })
    };
    // The load at the pose, then over the travel that load gives (half as
    // much again), and the stop with the largest.
    let first = stop(static_load(model, &mut ws, pose)[j])?;
    let reach = 1.5 * first.angle;
    let g = (0..=16)
        .map(|k| {
            let mut q = *pose;
            q[j] = (pose[j] + reach * k as f64 / 16.0).min(model.limits.q_max[j]);
            static_load(model, &mut ws, &q)[j]
        })
        .fold(first.load, f64::max);
    stop(g)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn the_stop_follows_its_equations_and_grows_with_speed_and_delay() {
        let m = RobotModel::panda().unwrap();
        let b = Brake {
            delay: 0.05,
            torque: 80.0,
        };
        let s = category0(&m, &m.home, 0, 1.0, 0.5, b).unwrap();
        // Joint 1 of the Panda turns about the vertical: no gravity load
        // but the static friction band.
        assert!(s.load < 5.0, "{}", s.load);
        let v1 = 1.0 + s.free_acceleration * 0.05;
        assert!((s.t_s - (0.05 + v1 / s.deceleration)).abs() < 1e-12);
        assert!((s.tool_distance - 0.5 * s.angle).abs() < 1e-12);
        assert!(s.inertia[0] > 0.0 && s.inertia[1] >= s.inertia[0]);
        // Independent: the nominal mass-matrix diagonal (the nominal
        // torque for q̈ = e_1 without gravity, friction 0 at rest) lies in
        // the bound, and so do sampled parameter sets'.
        let mut w = m.clone();
        w.gravity = [0.0; 3];
        let mut ws = DynamicsWorkspace::new();
        let (zero, mut unit) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        unit[0] = 1.0;
        let m11 = ssm_core::dynamics::inverse_dynamics(&w, &mut ws, &m.home, &zero, &unit)[0];
        assert!(
            s.inertia[0] <= m11 && m11 <= s.inertia[1],
            "{m11} {:?}",
            s.inertia
        );
        let mut rng = rand::SeedableRng::seed_from_u64(3);
        for _ in 0..64 {
            let p = crate::sampling::sample_params(
                &w,
                &mut rng as &mut rand_chacha::ChaCha8Rng,
                0.5,
                w.payload.mass_max,
            );
            let mut p0 = p;
            p0.friction = [ssm_core::model::Friction {
                viscous: 0.0,
                coulomb: 0.0,
            }; MAX_DOF];
            let t = crate::sample_torque::sample_torque(&w, &mut ws, &p0, &m.home, &zero, &unit)[0];
            assert!(
                s.inertia[0] <= t + 1e-12 && t <= s.inertia[1] + 1e-12,
                "{t} {:?}",
                s.inertia
            );
        }
        let faster = category0(&m, &m.home, 0, 2.0, 0.5, b).unwrap();
        let later = category0(&m, &m.home, 0, 1.0, 0.5, Brake { delay: 0.1, ..b }).unwrap();
        assert!(faster.t_s > s.t_s && faster.angle > s.angle);
        assert!(later.t_s > s.t_s && later.angle > s.angle);
        // A brake below the load cannot stop the shoulder.
        let weak = Brake {
            delay: 0.05,
            torque: 1.0,
        };
        assert!(matches!(
            category0(&m, &m.home, 1, 1.0, 0.5, weak),
            Err(Category0Error::BrakeBelowLoad { .. })
        ));
    }
}
