//! The reference scenario as inputs of the check (open loop): a random
//! Panda task (start pose, five waypoints, 2 s rest-to-rest quintic legs,
//! each leg also robustly torque-feasible at the payload bound) and the
//! walking human, sampled into the messages the service receives.

use crate::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use crate::model::RobotModel;
use rand::SeedableRng;
use ssm_client::scenario::{
    HumanModel, KinematicLimits, READY_POSE, Task, TaskError, random_task, walking_human,
};
use ssm_shm_types::{
    CONTRACT_VERSION, DOF, HumanState, PathMessage, RobotMode, RobotState, TimingPoint,
};

/// The kinematic limits of a model.
pub fn kinematic_limits(model: &RobotModel) -> KinematicLimits {
    let l = &model.limits;
    KinematicLimits {
        q_min: l.q_min,
        q_max: l.q_max,
        qd_max: l.qd_max,
        qdd_max: l.qdd_max,
        jerk_max: l.jerk_max,
    }
}

/// Whether the rest-to-rest quintic leg `from → to` of duration `t` keeps
/// the robust torque (the model's box and payload bound) within the limits
/// at 41 points.
pub fn leg_torque_feasible(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    from: &[f64; DOF],
    to: &[f64; DOF],
    t: f64,
) -> bool {
    (0..=40).all(|n| {
        let s = n as f64 / 40.0;
        let (p, v, a) = (
            10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
            (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / t,
            (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (t * t),
        );
        let q = core::array::from_fn(|i| from[i] + (to[i] - from[i]) * p);
        let qd = core::array::from_fn(|i| (to[i] - from[i]) * v);
        let qdd = core::array::from_fn(|i| (to[i] - from[i]) * a);
        let b = robust_torque_bounds(model, ws, &q, &qd, &qdd);
        (0..DOF).all(|i| b[i].lo.abs().max(b[i].hi.abs()) <= model.limits.tau_max[i])
    })
}

/// The reference task for `seed`, starting at `t0` s.
pub fn reference_task(model: &RobotModel, seed: u64, t0: f64) -> Result<Task, TaskError> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut ws = DynamicsWorkspace::new();
    let lim = kinematic_limits(model);
    random_task(&mut rng, &lim, &READY_POSE, 5, 2.0, 1.0, t0, |a, b| {
        leg_torque_feasible(model, &mut ws, a, b, 2.0)
    })
}

/// Messages at a check time, open loop (the robot follows its nominal law).
#[derive(Debug, Clone, Copy)]
pub struct ScenarioInputs {
    /// Robot state, sampled on the 1 kHz grid just before the check.
    pub robot: RobotState,
    /// The path message.
    pub path: PathMessage,
    /// The human sample.
    pub human: HumanState,
}

/// Build the messages of `task` and `human` for a check at `t0` s (robot
/// sample at the last 1 kHz tick at or before `t0`, human sample at `t0`).
pub fn scenario_inputs(
    task: &Task,
    human: &HumanModel,
    t0: f64,
    seq: u64,
    path_id: u64,
) -> ScenarioInputs {
    let t_state = (t0 * 1000.0).floor() / 1000.0;
    let tp: TimingPoint = task.timing.eval(t_state);
    let p = task.path.eval(tp.gamma);
    let robot = RobotState {
        version: CONTRACT_VERSION,
        mode: RobotMode::Following as u32,
        seq,
        stamp_ns: (t_state * 1e9).round() as u64,
        path_id,
        q: p.q,
        qd: core::array::from_fn(|i| p.dq[i] * tp.gamma_dot),
        gamma: tp.gamma,
        gamma_dot: tp.gamma_dot,
        gamma_ddot: tp.gamma_ddot,
    };
    let path = PathMessage {
        version: CONTRACT_VERSION,
        reserved: 0,
        id: path_id,
        stamp_ns: (task.timing.start() * 1e9) as u64,
        path: task.path,
        timing: task.timing,
    };
    let caps = walking_human(human, t0);
    let mut hs = HumanState {
        version: CONTRACT_VERSION,
        count: caps.len() as u32,
        seq,
        stamp_ns: (t0 * 1e9).round() as u64,
        ..Default::default()
    };
    hs.capsules[..caps.len()].copy_from_slice(&caps);
    ScenarioInputs {
        robot,
        path,
        human: hs,
    }
}
