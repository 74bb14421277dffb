//! No continue without a stop verified in this check, zones of what the
//! robot does, restart only into a clear zone (issue "The shortest stop
//! the robot can follow", items 4–6 and 8): each test fails on the check
//! of contract version 2, which answered `continue` /
//! `verification_fallback` with an unverified plan, described a stopping
//! robot by its law, and let a robot at rest restart into a person.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use ssm_client::restart_law;
use ssm_core::check::{
    CheckInputs, CheckWorkspace, InputError, PathLimitKind, ZoneMotion, check, ns_to_s,
};
use ssm_core::config::ServiceConfig;
use ssm_core::model::RobotModel;
use ssm_core::stop::{VerifyWorkspace, verify_stop};
use ssm_core::zones::{KinematicsWorkspace, closest_human, swept_distance};
use ssm_shm_types::{
    Action, CONTRACT_VERSION, Capsule, FLAG_EARLIER_PLAN, FLAG_FALLBACK, HumanState, JointPath,
    MAX_SSL, PathMessage, Reason, RobotMode, RobotState, SafetyCommand, StopLaw, TimingLaw,
    own_stop_plan, stop_point,
};
use ssm_testkit::scenario::{HumanModel, ScenarioInputs, reference_task, scenario_inputs};

fn far_human() -> HumanModel {
    HumanModel {
        start: [-1.0, 3.0],
        end: [1.0, 3.0],
        ..HumanModel::default()
    }
}

fn run(
    model: &RobotModel,
    cfg: &ServiceConfig,
    ws: &mut CheckWorkspace,
    s: &ScenarioInputs,
    t0: f64,
) -> SafetyCommand {
    let inp = CheckInputs {
        now_ns: (t0 * 1e9).round() as u64,
        robot: Some(&s.robot),
        path: Some(&s.path),
        human: Some(&s.human),
    };
    check(model, cfg, ws, &inp)
}

/// One standing person (a capsule from the floor up) at `(x, y)`.
fn standing(x: f64, y: f64, seq: u64, t: f64) -> HumanState {
    let mut h = HumanState {
        version: CONTRACT_VERSION,
        count: 1,
        seq,
        stamp_ns: (t * 1e9).round() as u64,
        ..Default::default()
    };
    h.capsules[0] = Capsule {
        a: [x, y, 0.0],
        b: [x, y, 1.7],
        radius: 0.25,
    };
    h
}

/// The example of the issue: a path from home whose joint 4 runs 0.1 rad
/// past `q_min` was accepted, and every answer near the limit was
/// `continue` with a 0.5 s plan that ends beyond it. Now the path message
/// is refused when it is published, naming the joint and `γ`.
#[test]
fn s_10_path_past_joint_limit_refused_when_published() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let home = model.home;
    let mut far = home;
    far[3] = model.limits.q_min[3] - 0.1;
    let n = model.dof;
    let path = JointPath::rest_to_rest_with_hold(&[&home[..n], &far[..n]], 0.95).unwrap();
    let law = TimingLaw::to_rest(100.0, 101.9, 102.0).unwrap();
    let t = 100.5;
    let msg = PathMessage {
        version: CONTRACT_VERSION,
        reserved: 0,
        id: 1,
        stamp_ns: (t * 1e9) as u64,
        path,
        timing: law,
    };
    let robot = RobotState::at_path_point(
        RobotMode::Following,
        1,
        (t * 1e9) as u64,
        1,
        &path,
        &law.eval(t),
    );
    let human = standing(0.0, 4.0, 1, t);
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = check(
        &model,
        &cfg,
        &mut ws,
        &CheckInputs {
            now_ns: (t * 1e9) as u64,
            robot: Some(&robot),
            path: Some(&msg),
            human: Some(&human),
        },
    );
    assert_eq!(cmd.action, Action::Stop as u32);
    assert_eq!(cmd.reason, Reason::InvalidInput as u32);
    assert_eq!(cmd.plan_valid, 0);
    let Some(InputError::BeyondLimit(e)) = ws.report.input_error else {
        panic!("{:?}", ws.report.input_error);
    };
    assert_eq!((e.joint, e.kind), (3, PathLimitKind::Range));
    assert!(e.gamma() > 0.5 && e.gamma() <= 0.95, "{e}");
    assert_eq!(e.limit(), model.limits.q_min[3]);
    let text = InputError::BeyondLimit(e).to_string();
    assert!(
        text.contains("joint 4") && text.contains("gamma ="),
        "{text}"
    );
    // Nothing was accepted: the history is unchanged.
    assert_eq!(ws.last_robot_seq, None);
}

/// A check whose search runs out of work answers `stop`: with the most
/// recent plan an earlier check verified (its `t*` still ahead), else with
/// the longest plan, flagged. Never `continue`.
#[test]
fn a_search_out_of_work_answers_stop_with_a_verified_plan() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 100.0).unwrap();
    let mut ws = CheckWorkspace::new(&cfg);
    let t0 = 100.9;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let first = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(
        (first.action, first.reason, first.flags),
        (Action::Continue as u32, Reason::Clear as u32, 0)
    );
    // The next check with no work to spend.
    let mut starved = cfg.clone();
    starved.search.work_budget = 16;
    let t1 = t0 + cfg.period;
    let s1 = scenario_inputs(&task, &far_human(), t1, 2, 1);
    let cmd = run(&model, &starved, &mut ws, &s1, t1);
    let search = ws.report.search.unwrap();
    assert!(!search.verified, "{search:?}");
    assert_eq!(cmd.action, Action::Stop as u32, "{cmd:?}");
    assert_eq!(cmd.reason, Reason::NoVerifiedStop as u32);
    assert_eq!(cmd.flags, FLAG_EARLIER_PLAN);
    assert_eq!(cmd.plan, first.plan, "the earlier verified plan");
    assert!(cmd.plan.t_star > ns_to_s(cmd.stamp_ns) + cfg.controller_dt);
    // It verifies (at the earlier state's grid, the same 1 kHz grid).
    let mut vws = VerifyWorkspace::new();
    let v = verify_stop(
        &model,
        &mut vws,
        &s1.path.path,
        &cmd.plan,
        ns_to_s(s1.robot.stamp_ns),
        &cfg.verify,
        false,
    );
    assert!(v.feasible);
    // A fresh service with no work: the longest plan, flagged as unverified.
    let mut fresh = CheckWorkspace::new(&starved);
    let cmd = run(&model, &starved, &mut fresh, &s1, t1);
    assert_eq!(cmd.action, Action::Stop as u32);
    assert_eq!(cmd.reason, Reason::NoVerifiedStop as u32);
    assert_eq!(cmd.flags, FLAG_FALLBACK);
    assert_eq!(cmd.plan.law(), Some(StopLaw::Quintic));
    assert_eq!(cmd.plan_valid, 1);
    // Its zones are the plan sent: the longest, so the largest radii.
    assert!(cmd.radii[0] > first.radii[0]);
}

/// While the robot executes its own stop, the zones describe that stop
/// (the example: the zone covered 0.0235 of γ while the robot
/// still travelled 0.109).
#[test]
fn s_14_zones_of_an_own_stop_are_that_stop() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 100.0).unwrap();
    let law = task.timing;
    // Own stop engaged at 102.3 s; the state 20 ms into it.
    let t_e = 102.3;
    let own = own_stop_plan(&law, t_e, cfg.search.t_wc);
    let t = t_e + 0.02;
    let human = standing(1.5, 1.5, 1, t);
    let robot = RobotState::at_path_point(
        RobotMode::Stopping,
        1,
        (t * 1e9).round() as u64,
        1,
        &task.path,
        &stop_point(&own, t),
    );
    let msg = PathMessage {
        version: CONTRACT_VERSION,
        reserved: 0,
        id: 1,
        stamp_ns: (t * 1e9) as u64,
        path: task.path,
        timing: law,
    };
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = check(
        &model,
        &cfg,
        &mut ws,
        &CheckInputs {
            now_ns: (t * 1e9).round() as u64,
            robot: Some(&robot),
            path: Some(&msg),
            human: Some(&human),
        },
    );
    assert_eq!(ws.report.input_error, None);
    assert_eq!(ws.report.motion, ZoneMotion::Stopping);
    assert_eq!(cmd.action, Action::Stop as u32);
    assert!(
        cmd.reason == Reason::RobotStopping as u32 || cmd.reason == Reason::Danger as u32,
        "{cmd:?}"
    );
    // The plan is the one the robot executes, flagged: never verified.
    assert!((cmd.plan.t_star - own.t_star).abs() < 1e-3, "{cmd:?}");
    assert_eq!(cmd.plan.law(), Some(StopLaw::Quintic));
    assert_eq!(cmd.flags, FLAG_FALLBACK);
    // The swept distance is that stop's, from the state on, computed here
    // independently.
    let mut kin = KinematicsWorkspace::default();
    let mut frames = ssm_core::kinematics::Frames::<f64>::new();
    ssm_core::kinematics::forward_kinematics(&model, &robot.q, &mut frames);
    let ends = ssm_core::kinematics::ssl_end_points(&model, &frames);
    let mut delta = [ssm_core::scalar::V3::<f64>::zero(); MAX_SSL];
    for k in 0..model.ssl.len() {
        delta[k] = closest_human(&ends[k].0, &ends[k].1, &human.capsules[..1])
            .unwrap()
            .delta;
    }
    let mut want = [0.0; MAX_SSL];
    let p = cmd.plan;
    swept_distance(
        &model,
        &mut kin,
        &task.path,
        |x| stop_point(&p, x),
        t,
        p.t_star + p.t_s,
        cfg.controller_dt,
        &delta,
        &mut want,
    );
    for k in 0..model.ssl.len() {
        assert!(
            (ws.report.swept[k] - want[k]).abs() < 1e-12,
            "capsule {k}: {} vs {}",
            ws.report.swept[k],
            want[k]
        );
    }
    // What the law would have predicted from t* on is far shorter: the
    // own stop runs on for most of t_wc.
    let left = own.t_star + own.t_s - t;
    assert!(left > 0.4, "{left}");
}

/// A restart law at rest: its zones (the law up to where a stop engages,
/// then that stop) must be clear. A person standing at the arm gets
/// `danger_at_rest` and a stop at rest; one far away gets the permit.
#[test]
fn s_17_person_in_zone_at_rest_gets_no_restart_permit() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 100.0).unwrap();
    let t = 103.0;
    let gamma0 = task.timing.eval(101.7).gamma;
    // At rest at γ₀, the restart law's ramp 6 ms ahead.
    let law = restart_law(t + 0.006, gamma0, task.rate(), 0.5, task.brake).unwrap();
    let msg = PathMessage {
        version: CONTRACT_VERSION,
        reserved: 0,
        id: 4,
        stamp_ns: (t * 1e9) as u64,
        path: task.path,
        timing: law,
    };
    let robot = RobotState::at_path_point(
        RobotMode::Stopped,
        1,
        (t * 1e9).round() as u64,
        4,
        &task.path,
        &law.eval(t),
    );
    let answer = |human: &HumanState| {
        let mut ws = CheckWorkspace::new(&cfg);
        let cmd = check(
            &model,
            &cfg,
            &mut ws,
            &CheckInputs {
                now_ns: (t * 1e9).round() as u64,
                robot: Some(&robot),
                path: Some(&msg),
                human: Some(human),
            },
        );
        assert_eq!(ws.report.input_error, None);
        (cmd, ws.report)
    };
    // The tool at rest: a person standing right at it.
    let mut frames = ssm_core::kinematics::Frames::<f64>::new();
    ssm_core::kinematics::forward_kinematics(&model, &robot.q, &mut frames);
    let tool = ssm_core::kinematics::ssl_end_points(&model, &frames)[model.ssl.len() - 1].1;
    let [x, y, _] = tool.0;
    let (inside, report) = answer(&standing(x, y, 1, t));
    assert_eq!(report.motion, ZoneMotion::Restart);
    assert!(inside.min_clearance < 0.0, "{inside:?}");
    assert_eq!(inside.action, Action::Stop as u32, "{inside:?}");
    assert_eq!(inside.reason, Reason::DangerAtRest as u32);
    // The stop keeps the robot where it is: the ramp begins before t*, so
    // the verified stop of the restart from there (a committed controller
    // would barely move).
    assert_eq!(inside.flags, 0);
    assert!((inside.plan.t_star - (t + cfg.reaction_time)).abs() < 1e-9);
    assert!(inside.plan.gamma - gamma0 < 1e-6 && inside.plan.distance() < 1e-6);
    let (far, report) = answer(&standing(0.0, 4.0, 1, t));
    assert_eq!(report.motion, ZoneMotion::Restart);
    assert_eq!(
        (far.action, far.reason),
        (Action::Continue as u32, Reason::RobotAtRest as u32),
        "{far:?}"
    );
    // The permit carries the verified stop of the motion it permits: from
    // the law at this check's t* (the ramp begins before it).
    assert!(report.search.is_some_and(|s| s.verified));
    assert!(
        (far.plan.t_star - (t + cfg.reaction_time)).abs() < 1e-9,
        "{far:?}"
    );
    assert!(far.plan.gamma_dot > 0.0);
    // A ramp that begins later: from one check period after it begins.
    let later = restart_law(t + 0.1, gamma0, task.rate(), 0.5, task.brake).unwrap();
    let mut ws = CheckWorkspace::new(&cfg);
    let msg2 = PathMessage {
        timing: later,
        ..msg
    };
    let cmd = check(
        &model,
        &cfg,
        &mut ws,
        &CheckInputs {
            now_ns: (t * 1e9).round() as u64,
            robot: Some(&robot),
            path: Some(&msg2),
            human: Some(&standing(0.0, 4.0, 1, t)),
        },
    );
    assert_eq!(ws.report.motion, ZoneMotion::Restart);
    assert_eq!(cmd.action, Action::Continue as u32);
    assert!(
        (cmd.plan.t_star - (t + 0.1 + cfg.period)).abs() < 1e-9,
        "{cmd:?}"
    );
    // And refused with the person at the tool: the standstill at t*.
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = check(
        &model,
        &cfg,
        &mut ws,
        &CheckInputs {
            now_ns: (t * 1e9).round() as u64,
            robot: Some(&robot),
            path: Some(&msg2),
            human: Some(&standing(x, y, 1, t)),
        },
    );
    assert_eq!(cmd.reason, Reason::DangerAtRest as u32, "{cmd:?}");
    assert_eq!((cmd.plan.gamma_dot, cmd.plan.gamma), (0.0, gamma0));
    assert!((cmd.plan.t_star - (t + cfg.reaction_time)).abs() < 1e-9);
    // The same at rest with nobody seen: the permit.
    let mut nobody = standing(0.0, 4.0, 1, t);
    nobody.count = 0;
    assert_eq!(answer(&nobody).0.action, Action::Continue as u32);
}
