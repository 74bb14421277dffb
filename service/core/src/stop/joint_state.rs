//! Joint state from a path point and a timing point (chain rule):
//! `q̇ = q′ γ̇`, `q̈ = q″ γ̇² + q′ γ̈`, `q⃛ = q‴ γ̇³ + 3 q″ γ̇ γ̈ + q′ γ⃛`.

use ssm_shm_types::{JointPath, MAX_DOF, TimingPoint};

/// Joint position and its first three time derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointState {
    /// Position, rad.
    pub q: [f64; MAX_DOF],
    /// Velocity, rad/s.
    pub qd: [f64; MAX_DOF],
    /// Acceleration, rad/s².
    pub qdd: [f64; MAX_DOF],
    /// Jerk, rad/s³.
    pub qddd: [f64; MAX_DOF],
}

/// The joint state on `path` at the timing point `tp`.
#[inline]
pub fn joint_state(path: &JointPath, tp: &TimingPoint) -> JointState {
    let p = path.eval(tp.gamma);
    let (v, a, j) = (tp.gamma_dot, tp.gamma_ddot, tp.gamma_dddot);
    let mut s = JointState {
        q: p.q,
        ..Default::default()
    };
    for i in 0..MAX_DOF {
        s.qd[i] = p.dq[i] * v;
        s.qdd[i] = p.ddq[i] * v * v + p.dq[i] * a;
        s.qddd[i] = p.dddq[i] * v * v * v + 3.0 * p.ddq[i] * v * a + p.dq[i] * j;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use ssm_shm_types::StopPlan;

    #[test]
    fn chain_rule_matches_finite_differences_along_a_stop() {
        let (path, law) = crate::stop::test_leg();
        let s0 = law.eval(0.7);
        let plan = StopPlan::new(0.7, s0.gamma, s0.gamma_dot, s0.gamma_ddot, 0.3);
        let h = 1e-6;
        let at = |t: f64| joint_state(&path, &plan.eval(t));
        for t in [0.75, 0.8, 0.9] {
            let (a, b, c) = (at(t - h), at(t), at(t + h));
            for i in 0..MAX_DOF {
                assert!(((c.q[i] - a.q[i]) / (2.0 * h) - b.qd[i]).abs() < 1e-6);
                assert!(((c.qd[i] - a.qd[i]) / (2.0 * h) - b.qdd[i]).abs() < 1e-5);
                assert!(((c.qdd[i] - a.qdd[i]) / (2.0 * h) - b.qddd[i]).abs() < 1e-3);
            }
        }
    }
}
