//! A stop replayed apart from the check: its joint states every 0.5 ms
//! (and either side of the brake's switches), their torques for the
//! nominal parameters and for vertices of the uncertainty box (payload up
//! to its bound), and the kinematic peaks; a verified stop breaks none.

use super::peaks::peaks;
use crate::sample_torque::sample_torque;
use crate::sampling::sample_params;
use rand::SeedableRng;
use ssm_core::RobotModel;
use ssm_core::dynamics::DynamicsWorkspace;
use ssm_core::stop::joint_state;
use ssm_shm_types::{JointPath, StopPlan};

/// What the replay found.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReplayCheck {
    /// Largest `|τ_i| / τ_max,i` with the nominal parameters.
    pub nominal_torque_ratio: f64,
    /// Largest `|τ_i| / τ_max,i` over the box's vertex sets drawn.
    pub box_torque_ratio: f64,
    /// Vertex sets drawn.
    pub sets: usize,
    /// Largest `|q̈_i| / q̈_max,i`, `|q⃛_i| / q⃛_max,i`, and the share of the
    /// range travelled, over joints.
    pub kinematic_ratio: f64,
    /// Every ratio ≤ 1 (+1e-9).
    pub within_limits: bool,
}

/// Replay `plan` on `path` (see the module documentation) with `sets`
/// vertex parameter sets drawn from `seed`.
pub fn replay_stop(
    model: &RobotModel,
    path: &JointPath,
    plan: &StopPlan,
    sets: usize,
    seed: u64,
) -> ReplayCheck {
    let mut ws = DynamicsWorkspace::new();
    let n = ((plan.t_s / 5e-4).ceil() as usize).max(8);
    let (n_sw, sw) = plan.switch_times();
    let mut times: Vec<f64> = (0..=n)
        .map(|k| plan.t_star + plan.t_s * k as f64 / n as f64)
        .collect();
    for t in &sw[..n_sw.min(2)] {
        times.extend([t - 1e-9, t + 1e-9]);
    }
    let states: Vec<_> = times
        .iter()
        .map(|&t| joint_state(path, &plan.eval(t)))
        .collect();
    let worst = |p: &ssm_core::model::ParamSample, ws: &mut DynamicsWorkspace| {
        states
            .iter()
            .map(|s| {
                let tau = sample_torque(model, ws, p, &s.q, &s.qd, &s.qdd);
                (0..model.dof)
                    .map(|i| tau[i].abs() / model.limits.tau_max[i])
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let nominal_torque_ratio = worst(&model.nominal_parameters(), &mut ws);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut box_torque_ratio: f64 = 0.0;
    for _ in 0..sets {
        let p = sample_params(model, &mut rng, 1.0, model.payload.mass_max);
        box_torque_ratio = box_torque_ratio.max(worst(&p, &mut ws));
    }
    let pk = peaks(model, path, plan, n);
    let kinematic_ratio = (0..model.dof)
        .flat_map(|i| [pk.acceleration[i], pk.jerk[i], pk.position[i], pk.speed[i]])
        .fold(0.0, f64::max);
    let tol = 1.0 + 1e-9;
    ReplayCheck {
        nominal_torque_ratio,
        box_torque_ratio,
        sets,
        kinematic_ratio,
        within_limits: nominal_torque_ratio <= tol
            && box_torque_ratio <= tol
            && kinematic_ratio <= tol,
    }
}
