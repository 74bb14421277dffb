//! The service's own verified stop of a single-axis move, and what it
//! costs: stop time, the joint's angle, the tool's travel, the binding
//! limit.

use super::axis_move::AxisMove;
use super::peaks::{Binding, peaks};
use ssm_core::RobotModel;
use ssm_core::config::CheckSettings;
use ssm_core::kinematics::{Frames, forward_kinematics};
use ssm_core::stop::{
    SearchOutcome, VerifyWorkspace, Violation, joint_state, shortest_stop, verify_stop,
};
use ssm_shm_types::JointPath;

/// Samples of a stop for its peaks and the tool's travel.
const SAMPLES: usize = 400;

/// A single-axis move's stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisStop {
    /// What the check's search returned (its `t_s`, plan, whether
    /// verified, why not).
    pub outcome: SearchOutcome,
    /// The moving joint's angle from the stop's start to standstill, rad.
    pub joint_distance: f64,
    /// The flange origin's travel along its arc over the stop, m.
    pub tool_distance: f64,
    /// The limit the stop comes closest to (sampled, see [`super::peaks`]),
    /// if verified.
    pub binding: Option<Binding>,
    /// If not verified: the first limit the returned plan (the longest
    /// stop within `t_wc`) breaks, by the check's own verification.
    pub violation: Option<Violation>,
}

/// The shortest stop the check finds for `mv` (its law, limit set and work
/// budget from `settings`; the stop starts at `t* = 0` on a controller
/// grid through 0).
pub fn axis_stop(model: &RobotModel, settings: &CheckSettings, mv: &AxisMove) -> AxisStop {
    let mut ws = VerifyWorkspace::new();
    let outcome = shortest_stop(
        model,
        &mut ws,
        &mv.path,
        0.0,
        &mv.start,
        f64::NAN,
        0.0,
        &settings.verify,
        &settings.search,
    );
    let plan = outcome.plan;
    let end = plan.eval(plan.t_star + plan.t_s);
    let joint_distance =
        (mv.path.eval(end.gamma).q[mv.joint] - mv.path.eval(plan.gamma).q[mv.joint]).abs();
    let tool_distance = tool_travel(model, &mv.path, &outcome);
    let (binding, violation) = if outcome.verified {
        (
            peaks(model, &mv.path, &plan, SAMPLES).binding(model.dof, settings.verify.limits),
            None,
        )
    } else {
        let mut ws = VerifyWorkspace::new();
        let v = verify_stop(model, &mut ws, &mv.path, &plan, 0.0, &settings.verify, true);
        (None, v.violation)
    };
    AxisStop {
        outcome,
        joint_distance,
        tool_distance,
        binding,
        violation,
    }
}

fn tool_travel(model: &RobotModel, path: &JointPath, outcome: &SearchOutcome) -> f64 {
    let plan = &outcome.plan;
    let flange = model.dof + 1;
    let mut frames = Frames::<f64>::new();
    let mut last = None;
    let mut travel = 0.0;
    for k in 0..=SAMPLES {
        let t = plan.t_star + plan.t_s * k as f64 / SAMPLES as f64;
        let q = joint_state(path, &plan.eval(t)).q;
        forward_kinematics(model, &q, &mut frames);
        let p = frames.pos[flange];
        if let Some(prev) = last {
            travel += p.sub(&prev).norm();
        }
        last = Some(p);
    }
    travel
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::super::axis_move::axis_move;
    use super::*;
    use ssm_core::config::ServiceConfig;

    /// An independent check of the stop: the joint's angle is the integral
    /// of its speed over the plan (trapezoid over fine samples), and the
    /// plan ends at rest.
    #[test]
    fn the_stop_distance_is_the_integral_of_the_speed() {
        let m = RobotModel::panda().unwrap();
        let mut cfg = ServiceConfig::default().check;
        // A 1.5 rad/s swing of the shoulder takes ~0.25 s to stop: more
        // work than the check's budget (the doctor says so); here the
        // stop itself is tested.
        cfg.search.work_budget = 1 << 20;
        let mv = axis_move(&m, &m.home, 1, 1.0, 1.5).unwrap();
        let s = axis_stop(&m, &cfg, &mv);
        assert!(s.outcome.verified, "{:?}", s.outcome.fallback);
        let p = s.outcome.plan;
        let k = 20_000;
        let mut integral = 0.0;
        let v = |t: f64| joint_state(&mv.path, &p.eval(t)).qd[1];
        for i in 0..k {
            let (a, b) = (
                p.t_star + p.t_s * i as f64 / k as f64,
                p.t_star + p.t_s * (i + 1) as f64 / k as f64,
            );
            integral += 0.5 * (v(a) + v(b)) * (b - a);
        }
        assert!(
            (integral - s.joint_distance).abs() < 1e-6,
            "{integral} vs {}",
            s.joint_distance
        );
        assert!(v(p.t_star + p.t_s).abs() < 1e-9);
        // Nothing sampled exceeds a limit of a verified stop.
        let b = s.binding.unwrap();
        assert!(b.ratio <= 1.0 + 1e-9 && b.ratio > 0.1, "{b:?}");
        // The tool moves: joint 2 of the Panda swings the whole arm.
        assert!(s.tool_distance > 0.01, "{}", s.tool_distance);
    }

    #[test]
    fn a_faster_move_stops_no_sooner_and_no_shorter() {
        let m = RobotModel::panda().unwrap();
        let mut cfg = ServiceConfig::default().check;
        cfg.search.work_budget = 1 << 20;
        let slow = axis_stop(&m, &cfg, &axis_move(&m, &m.home, 0, 1.0, 0.7).unwrap());
        let fast = axis_stop(&m, &cfg, &axis_move(&m, &m.home, 0, 1.0, 1.4).unwrap());
        assert!(slow.outcome.verified && fast.outcome.verified);
        assert!(fast.outcome.t_s >= slow.outcome.t_s - 1e-3);
        assert!(fast.joint_distance > slow.joint_distance);
    }
}
