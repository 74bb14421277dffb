//! Re-evaluation of a recorded run with parameter sets drawn in the box:
//! the torque each would have needed at every sample (docs/method.md §6,
//! robustness).

use super::closed_loop::Sample;
use crate::sample_torque::sample_torque;
use crate::sampling::sample_params;
use rand::Rng;
use ssm_core::dynamics::DynamicsWorkspace;
use ssm_core::model::RobotModel;

/// Result of the re-evaluation of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueEvaluation {
    /// Largest `|τ_i| / τ_max,i` over joints, samples and parameter sets.
    pub max_torque_ratio: f64,
    /// Some parameter set exceeds some joint's limit at some sample.
    pub violating: bool,
}

/// Draw `sets` parameter sets (uniform in the box, payload in
/// `[0, payload_max]`) and evaluate every sample with each.
pub fn evaluate_torques<R: Rng + ?Sized>(
    model: &RobotModel,
    samples: &[Sample],
    sets: usize,
    payload_max: f64,
    rng: &mut R,
) -> TorqueEvaluation {
    let mut ws = DynamicsWorkspace::new();
    let mut worst: f64 = 0.0;
    for _ in 0..sets {
        let p = sample_params(model, rng, 0.0, payload_max);
        for s in samples {
            let tau = sample_torque(model, &mut ws, &p, &s.q, &s.qd, &s.qdd);
            for i in 0..model.dof {
                worst = worst.max(tau[i].abs() / model.limits.tau_max[i]);
            }
        }
    }
    TorqueEvaluation {
        max_torque_ratio: worst,
        violating: worst > 1.0,
    }
}
