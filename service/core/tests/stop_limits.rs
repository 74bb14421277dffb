//! Stops the robot can follow (issue: "zones that hold on a real robot",
//! items 1, 2 and 4): every plan the check verifies, densely sampled (20
//! points per millisecond) and at its 1 kHz setpoints, respects every
//! limit of the model at every instant, and ends on its path.
//!
//! Each test also measures the hole it closes, so that it fails on the
//! method as it was: plans verified for the robust torque at the
//! setpoints only (the published method) exceed the torque between the
//! setpoints and the joint acceleration and jerk limits.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use ssm_core::RobotModel;
use ssm_core::check::{CheckInputs, CheckWorkspace, check, ns_to_s};
use ssm_core::config::ServiceConfig;
use ssm_core::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use ssm_core::stop::{LimitSet, VerifyWorkspace, joint_state, torque_utilization};
use ssm_shm_types::{JointPath, StopLaw, StopPlan, TimingLaw};
use ssm_testkit::scenario::{HumanModel, Task};
use ssm_testkit::scenario::{reference_task, scenario_inputs};

/// Dense samples per millisecond.
const DENSE: usize = 20;

/// Worst ratio value ÷ limit over a dense scan of `plan`, per limit:
/// `[torque, position, speed, acceleration, jerk]`.
fn dense_worst(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    path: &JointPath,
    plan: &StopPlan,
) -> [f64; 5] {
    let l = &model.limits;
    let n = ((plan.t_s * 1000.0).ceil() as usize * DENSE).max(DENSE);
    let mut w = [0.0f64; 5];
    for k in 0..=n {
        let t = plan.t_star + plan.t_s * k as f64 / n as f64;
        let x = joint_state(path, &plan.eval(t));
        let tau = robust_torque_bounds(model, ws, &x.q, &x.qd, &x.qdd);
        for i in 0..model.dof {
            let half = 0.5 * (l.q_max[i] - l.q_min[i]);
            let centre = 0.5 * (l.q_max[i] + l.q_min[i]);
            let r = [
                tau[i].lo.abs().max(tau[i].hi.abs()) / l.tau_max[i],
                (x.q[i] - centre).abs() / half,
                x.qd[i].abs() / l.qd_max[i],
                x.qdd[i].abs() / l.qdd_max[i],
                x.qddd[i].abs() / l.jerk_max[i],
            ];
            for (a, b) in w.iter_mut().zip(r) {
                *a = a.max(b);
            }
        }
    }
    w
}

/// Worst acceleration and jerk ratios of the setpoints the 1 kHz
/// controller sends (grid through `t_ref`), by finite differences of the
/// setpoint velocities and accelerations, as a motion interface checks
/// them.
fn setpoint_differences(
    model: &RobotModel,
    path: &JointPath,
    plan: &StopPlan,
    t_ref: f64,
) -> [f64; 2] {
    let dt = 1e-3;
    let l = &model.limits;
    let k0 = ((plan.t_star - t_ref) / dt).floor() as i64;
    let k1 = ((plan.t_star + plan.t_s - t_ref) / dt).ceil() as i64 + 1;
    let at = |k: i64| {
        let t = t_ref + k as f64 * dt;
        // Before t* the controller follows the law: here the plan's start.
        joint_state(path, &plan.eval(t.max(plan.t_star)))
    };
    let mut w = [0.0f64; 2];
    for k in (k0 + 1)..=k1 {
        let (a, b) = (at(k - 1), at(k));
        for i in 0..model.dof {
            w[0] = w[0].max(((b.qd[i] - a.qd[i]) / dt).abs() / l.qdd_max[i]);
            w[1] = w[1].max(((b.qdd[i] - a.qdd[i]) / dt).abs() / l.jerk_max[i]);
        }
    }
    w
}

/// The verified plans of the check along `task` (open loop, a human close
/// enough to matter but not in the way), every `every`-th check.
fn verified_plans(
    model: &RobotModel,
    cfg: &ServiceConfig,
    task: &Task,
    every: usize,
) -> Vec<(StopPlan, f64)> {
    let human = HumanModel {
        start: [-1.0, 1.2],
        end: [1.0, 1.2],
        ..HumanModel::default()
    };
    let mut ws = CheckWorkspace::new(cfg);
    let mut out = Vec::new();
    let t0 = task.timing.start();
    let checks = ((task.timing.end() - t0) / cfg.period) as usize;
    for n in 0..checks {
        let t = t0 + 0.0017 + n as f64 * cfg.period;
        let s = scenario_inputs(task, &human, t, n as u64 + 1, 1);
        let inp = CheckInputs {
            now_ns: (t * 1e9).round() as u64,
            robot: Some(&s.robot),
            path: Some(&s.path),
            human: Some(&s.human),
        };
        let cmd = check(model, cfg, &mut ws, &inp);
        if n % every == 0 && cmd.plan_valid == 1 && ws.report.search.is_some_and(|s| s.verified) {
            out.push((cmd.plan, ns_to_s(s.robot.stamp_ns)));
        }
    }
    out
}

#[test]
fn s_23_verified_plans_respect_every_model_limit() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    assert_eq!(cfg.verify.limits, LimitSet::All);
    let mut ws = DynamicsWorkspace::new();
    let mut plans = 0;
    let mut worst = [0.0f64; 7];
    for seed in [3, 8] {
        let task = reference_task(&model, seed, 20.0).unwrap();
        for (plan, t_ref) in verified_plans(&model, &cfg, &task, 7) {
            let d = dense_worst(&model, &mut ws, &task.path, &plan);
            let f = setpoint_differences(&model, &task.path, &plan, t_ref);
            for (k, v) in d.iter().chain(f.iter()).enumerate() {
                worst[k] = worst[k].max(*v);
            }
            let end = plan.eval(plan.t_star + plan.t_s).gamma;
            assert!(end <= 1.0, "plan ends beyond the path: {plan:?}");
            plans += 1;
        }
    }
    eprintln!(
        "{plans} verified plans, worst value / limit: torque {:.4}, position {:.4}, speed {:.4}, \
         acceleration {:.4}, jerk {:.4}; setpoint differences: acceleration {:.4}, jerk {:.4}",
        worst[0], worst[1], worst[2], worst[3], worst[4], worst[5], worst[6]
    );
    assert!(plans > 50, "{plans}");
    for (k, w) in worst.iter().enumerate() {
        assert!(*w <= 1.0, "limit {k} exceeded: {w}");
    }
}

#[test]
fn s_28_torque_only_admits_stops_robot_cannot_follow() {
    // The limit set "torque": the robust torque only, as published. Its
    // stops are sound for the torque at every instant, but break the
    // joint acceleration and jerk limits (the robot's motion interface
    // would reject them).
    let model = RobotModel::panda().unwrap();
    let mut cfg = ServiceConfig::default();
    cfg.verify.limits = LimitSet::Torque;
    let task = reference_task(&model, 3, 20.0).unwrap();
    let mut ws = DynamicsWorkspace::new();
    let (mut torque, mut kinematic) = (0.0f64, 0.0f64);
    let plans = verified_plans(&model, &cfg, &task, 7);
    for (plan, _) in &plans {
        let d = dense_worst(&model, &mut ws, &task.path, plan);
        torque = torque.max(d[0]);
        kinematic = kinematic.max(d[3]).max(d[4]);
    }
    eprintln!(
        "limit set torque: {} plans, worst torque {torque:.4}, worst acceleration/jerk {kinematic:.2}",
        plans.len()
    );
    assert!(torque <= 1.0, "the torque holds at every instant: {torque}");
    assert!(
        kinematic > 1.5,
        "the kinematic limits are not verified: {kinematic}"
    );
}

#[test]
fn checking_the_torque_at_the_setpoints_only_lets_it_exceed_between_them() {
    // The hole of the method as it was: the smallest stop whose robust
    // torque holds at t*, the 1 kHz setpoints inside and the end exceeds
    // the limit between the setpoints.
    let model = RobotModel::panda().unwrap();
    let w = [
        [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
        [0.8, 0.2, -0.5, -1.2, 0.4, 2.0, -0.3],
    ];
    let path = JointPath::rest_to_rest(&w).unwrap();
    let law = TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
    let mut vws = VerifyWorkspace::new();
    let mut dws = DynamicsWorkspace::new();
    let (mut short, mut exceeding, mut worst) = (0, 0, 0.0f64);
    for k in 0..150 {
        let t_star = 0.1 + k as f64 * 0.0117;
        let s = law.eval(t_star);
        // Smallest T on a 0.5 ms grid passing the setpoint-only check.
        let mut t_s = 0.002;
        let plan = loop {
            let p = StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t_s);
            let mut times = vec![t_star];
            let mut g = (t_star / 1e-3).floor() + 1.0;
            while g * 1e-3 < t_star + t_s {
                times.push(g * 1e-3);
                g += 1.0;
            }
            times.push(t_star + t_s);
            let ok = times.iter().all(|&t| {
                torque_utilization(&model, &mut vws.dynamics, &path, &p.eval(t))
                    .iter()
                    .all(|u| *u <= 1.0)
            });
            if ok {
                break p;
            }
            t_s += 0.0005;
        };
        if plan.t_s <= 0.02 {
            short += 1;
            let d = dense_worst(&model, &mut dws, &path, &plan);
            if d[0] > 1.0 {
                exceeding += 1;
                worst = worst.max(d[0]);
            }
        }
    }
    eprintln!(
        "setpoint-only check: {exceeding} of {short} short plans exceed between setpoints, worst {worst:.3}"
    );
    assert!(short > 20 && exceeding > 0, "{exceeding} of {short}");
}

/// The shipped robot files and the DH model (every arm the product runs).
const SHIPPED: [&str; 7] = [
    "config/panda.toml",
    "config/robots/panda.toml",
    "config/robots/ur5.toml",
    "config/robots/ur10.toml",
    "config/robots/kinova.toml",
    "config/robots/xarm7.toml",
    "config/robots/z1.toml",
];

/// Property: on every shipped arm, every jerk-limited brake the search
/// verifies from a random state of a random task (the reference scenario's
/// draw, a random seed and instant, the law accelerating, cruising or
/// braking), densely sampled (20 points per millisecond) and at its 1 kHz
/// setpoints, respects every limit of the model at every instant and ends
/// on its path at rest.
#[test]
fn s_23_verified_brakes_respect_limits_on_every_arm() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestCaseError, TestRng, TestRunner};
    let cfg = ServiceConfig::default();
    assert_eq!(cfg.search.law, StopLaw::Brake);
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let cases = std::env::var("SSM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(24u32);
    for file in SHIPPED {
        let model = ssm_model::files::load_model(format!("{root}/{file}")).unwrap();
        let mut runner = TestRunner::new_with_rng(
            Config {
                cases,
                failure_persistence: None,
                ..Config::default()
            },
            TestRng::deterministic_rng(proptest::test_runner::RngAlgorithm::ChaCha),
        );
        let verified = std::cell::Cell::new(0u32);
        let result = runner.run(
            &(0u64..10_000, 0.0f64..10.0, 0.0f64..1e-3),
            |(seed, at, off)| {
                let Ok(task) = reference_task(&model, seed, 100.0) else {
                    return Ok(());
                };
                let t_star = task.timing.start() + at;
                let start = task.timing.eval(t_star);
                if !(start.gamma_dot > 0.0) {
                    return Ok(());
                }
                let mut vws = VerifyWorkspace::new();
                // The grid of the controller through a stamp off the check.
                let t_ref = t_star - cfg.reaction_time - off;
                let out = ssm_core::stop::min_brake(
                    &model,
                    &mut vws,
                    &task.path,
                    t_star,
                    &start,
                    t_ref,
                    &cfg.verify,
                    &cfg.search,
                );
                if !out.verified {
                    return Ok(());
                }
                verified.set(verified.get() + 1);
                let plan = out.plan;
                prop_assert_eq!(plan.law(), Some(StopLaw::Brake));
                prop_assert!(plan.validate().is_ok() && !plan.reverses());
                prop_assert!(out.verifications <= 4, "{}", out.verifications);
                let mut ws = DynamicsWorkspace::new();
                let d = dense_worst(&model, &mut ws, &task.path, &plan);
                let f = setpoint_differences(&model, &task.path, &plan, t_ref);
                for (k, v) in d.iter().chain(f.iter()).enumerate() {
                    if !(*v <= 1.0) {
                        return Err(TestCaseError::fail(format!(
                            "{file}: limit {k} at {v} (torque, position, speed, acceleration, \
                         jerk, setpoint acceleration, setpoint jerk) on {plan:?}"
                        )));
                    }
                }
                let end = plan.eval(plan.t_star + plan.t_s);
                prop_assert!(end.gamma <= 1.0 && end.gamma_dot == 0.0);
                Ok(())
            },
        );
        eprintln!(
            "{file}: {} of {cases} cases with a verified brake",
            verified.get()
        );
        if let Err(e) = result {
            panic!("{e}");
        }
        assert!(verified.get() > 0, "{file}: no verified brake to test");
    }
}
