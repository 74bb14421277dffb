//! What a stop plan asks of each limit, read off the plan by sampling it
//! densely (apart from the verification, which bounds every instant): the
//! largest ratio of each limit and the one closest to it, the binding one.

use ssm_core::RobotModel;
use ssm_core::dynamics::DynamicsWorkspace;
use ssm_core::stop::{Limit, LimitSet, joint_state, torque_utilization};
use ssm_shm_types::{JointPath, MAX_DOF, StopPlan};

/// The limit a stop comes closest to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Binding {
    /// Joint (0-based).
    pub joint: usize,
    /// Which limit.
    pub limit: Limit,
    /// Largest value ÷ limit over the samples.
    pub ratio: f64,
}

/// Per joint, the largest value ÷ limit over the samples of a stop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Peaks {
    /// `|q̇| / q̇_max`.
    pub speed: [f64; MAX_DOF],
    /// `|q̈| / q̈_max`.
    pub acceleration: [f64; MAX_DOF],
    /// `|q⃛| / q⃛_max` (at a switch of the brake, both sides).
    pub jerk: [f64; MAX_DOF],
    /// Robust `|τ| / τ_max` (every parameter set of the model's box).
    pub torque: [f64; MAX_DOF],
    /// How far into its range end the joint goes: `0` at its start,
    /// `1` at the end of its range in the direction it moves.
    pub position: [f64; MAX_DOF],
    /// Samples taken.
    pub samples: usize,
}

impl Peaks {
    /// The limit closest to binding among those of `limits` that a stop
    /// can bind (acceleration, jerk, torque, position: a stop lowers the
    /// speed); torque only under [`LimitSet::Torque`].
    pub fn binding(&self, dof: usize, limits: LimitSet) -> Option<Binding> {
        let mut best: Option<Binding> = None;
        let mut take = |joint: usize, limit: Limit, ratio: f64| {
            if ratio.is_finite() && best.is_none_or(|b| ratio > b.ratio) {
                best = Some(Binding {
                    joint,
                    limit,
                    ratio,
                });
            }
        };
        for j in 0..dof {
            take(j, Limit::Torque, self.torque[j]);
            if limits == LimitSet::All {
                take(j, Limit::Acceleration, self.acceleration[j]);
                take(j, Limit::Jerk, self.jerk[j]);
                take(j, Limit::Position, self.position[j]);
            }
        }
        best
    }
}

/// `plan` on `path` sampled at `samples + 1` evenly spaced instants from
/// its start to its standstill, and just either side of the brake's
/// switches (for the jerk).
pub fn peaks(model: &RobotModel, path: &JointPath, plan: &StopPlan, samples: usize) -> Peaks {
    let n = model.dof;
    let l = &model.limits;
    let mut ws = DynamicsWorkspace::new();
    let mut out = Peaks::default();
    let q0 = joint_state(path, &plan.eval(plan.t_star)).q;
    let samples = samples.max(1);
    let (n_sw, sw) = plan.switch_times();
    let eps = 1e-9;
    let mut times: Vec<f64> = (0..=samples)
        .map(|k| plan.t_star + plan.t_s * k as f64 / samples as f64)
        .collect();
    for t in &sw[..n_sw.min(2)] {
        times.push(t - eps);
        times.push(t + eps);
    }
    times.push(plan.t_star + plan.t_s - eps);
    for t in times {
        let tp = plan.eval(t);
        let s = joint_state(path, &tp);
        let u = torque_utilization(model, &mut ws, path, &tp);
        for j in 0..n {
            out.speed[j] = out.speed[j].max(s.qd[j].abs() / l.qd_max[j]);
            out.acceleration[j] = out.acceleration[j].max(s.qdd[j].abs() / l.qdd_max[j]);
            out.jerk[j] = out.jerk[j].max(s.qddd[j].abs() / l.jerk_max[j]);
            out.torque[j] = out.torque[j].max(u[j]);
            let moved = s.q[j] - q0[j];
            let room = if moved >= 0.0 {
                l.q_max[j] - q0[j]
            } else {
                q0[j] - l.q_min[j]
            };
            if moved != 0.0 {
                out.position[j] = out.position[j].max(moved.abs() / room.max(f64::MIN_POSITIVE));
            }
        }
        out.samples += 1;
    }
    out
}
