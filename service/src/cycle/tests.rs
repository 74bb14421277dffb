//! Tests of the check on hand-made and reference inputs.

use super::*;
use crate::config::ServiceConfig;
use crate::model::RobotModel;
use crate::scenario::{ScenarioInputs, reference_task, scenario_inputs};
use ssm_client::scenario::HumanModel;
use ssm_shm_types::{Action, CONTRACT_VERSION, Capsule, Reason, StopPlan};

fn far_human() -> HumanModel {
    // Walking 3 m away from the robot.
    HumanModel {
        start: [-1.0, 3.0],
        end: [1.0, 3.0],
        ..HumanModel::default()
    }
}

fn setup() -> (RobotModel, ServiceConfig, ssm_client::scenario::Task) {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 100.0).unwrap();
    (model, cfg, task)
}

fn run(
    model: &RobotModel,
    cfg: &ServiceConfig,
    ws: &mut CycleWorkspace,
    s: &ScenarioInputs,
    t0: f64,
) -> ssm_shm_types::SafetyCommand {
    let inp = CycleInputs {
        now_ns: (t0 * 1e9).round() as u64,
        robot: Some(&s.robot),
        path: Some(&s.path),
        human: Some(&s.human),
    };
    cycle(model, cfg, ws, &inp)
}

#[test]
fn a_far_human_lets_the_robot_continue_with_a_verified_plan() {
    let (model, cfg, task) = setup();
    let mut ws = CycleWorkspace::new(&cfg);
    let t0 = 100.9;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(cmd.action, Action::Continue as u32);
    assert_eq!(cmd.reason, Reason::Clear as u32, "{:?}", ws.report);
    assert_eq!(cmd.plan_valid, 1);
    assert_eq!(cmd.flags, 0);
    assert!((cmd.plan.t_star - (t0 + cfg.reaction_time)).abs() < 1e-9);
    assert!(cmd.plan.t_s < cfg.search.t_wc && cmd.plan.t_s >= cfg.search.t_min);
    let search = ws.report.search.unwrap();
    assert!(search.verified);
    // Radii: r_v + swept + v_h (t_r + t_s) + ξ, each term positive.
    for k in 0..4 {
        let floor = model.ssl[k].radius
            + cfg.human_speed * (cfg.reaction_time + cmd.plan.t_s)
            + cfg.perception_error;
        assert!(cmd.radii[k] >= floor && (cmd.radii[k] - floor - ws.report.swept[k]).abs() < 1e-12);
    }
    assert!(cmd.min_clearance > 0.0 && cmd.min_clearance < 3.0);
    // The plan verifies independently.
    let mut vws = crate::stop::VerifyWorkspace::new();
    let v = crate::stop::verify_stop(
        &model,
        &mut vws,
        &s.path.path,
        &cmd.plan,
        ns_to_s(s.robot.stamp_ns),
        &cfg.verify,
        false,
    );
    assert!(v.feasible);
}

#[test]
fn a_human_at_the_hand_makes_the_robot_stop_with_the_verified_plan() {
    let (model, cfg, task) = setup();
    let mut ws = CycleWorkspace::new(&cfg);
    let t0 = 100.9;
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    // Put a forearm capsule 0.3 m from the hand.
    let mut fr = crate::kinematics::Frames::new();
    crate::kinematics::forward_kinematics(&model, &s.robot.q, &mut fr);
    let hand = fr.pos[8].0;
    s.human.capsules[4] = Capsule {
        a: [hand[0] + 0.3, hand[1], hand[2]],
        b: [hand[0] + 0.3, hand[1], hand[2] + 0.2],
        radius: 0.05,
    };
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(cmd.action, Action::Stop as u32);
    assert_eq!(cmd.reason, Reason::Danger as u32);
    assert_eq!(cmd.plan_valid, 1);
    assert!(cmd.min_clearance < 0.0);
}

#[test]
fn a_robot_at_rest_is_compliant_even_with_a_human_close() {
    let (model, cfg, _) = setup();
    let mut ws = CycleWorkspace::new(&cfg);
    // A law that holds still: the path end reached long ago.
    let w = [
        [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
        [0.1, -0.2, 0.0, -1.9, 0.0, 1.6, 0.8],
    ];
    let path = ssm_shm_types::JointPath::rest_to_rest(&w).unwrap();
    let timing = ssm_shm_types::TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
    let task = ssm_client::scenario::Task {
        waypoints: w.to_vec(),
        path,
        timing,
        leg_duration: 2.0,
        brake: 0.1,
    };
    let t0 = 50.0;
    let mut s = scenario_inputs(&task, &HumanModel::default(), t0, 1, 1);
    s.human.capsules[1] = Capsule {
        a: [0.3, 0.0, 0.3],
        b: [0.3, 0.0, 0.9],
        radius: 0.2,
    };
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(cmd.action, Action::Continue as u32);
    assert_eq!(cmd.reason, Reason::RobotAtRest as u32);
}

#[test]
fn every_bad_input_is_a_typed_stop() {
    let (model, cfg, task) = setup();
    let t0 = 100.9;
    let good = scenario_inputs(&task, &far_human(), t0, 10, 1);
    type Edit = fn(&mut ScenarioInputs);
    let cases: [(Edit, Reason, InputError); 9] = [
        (
            |s| s.robot.q[2] = f64::NAN,
            Reason::InvalidInput,
            InputError::NotFinite(Source::Robot),
        ),
        (
            |s| s.robot.stamp_ns -= 50_000_000,
            Reason::StaleInput,
            InputError::Stale(Source::Robot),
        ),
        (
            |s| s.robot.stamp_ns += 50_000_000,
            Reason::InvalidInput,
            InputError::FromFuture(Source::Robot),
        ),
        (
            |s| s.robot.version = CONTRACT_VERSION + 1,
            Reason::WrongVersion,
            InputError::WrongVersion(Source::Robot),
        ),
        (
            |s| s.robot.path_id = 99,
            Reason::UnknownPath,
            InputError::UnknownPath,
        ),
        (
            |s| s.robot.qd[0] = 10.0,
            Reason::InvalidInput,
            InputError::OutOfRange(Source::Robot),
        ),
        (
            |s| s.human.count = 17,
            Reason::InvalidInput,
            InputError::OutOfRange(Source::Human),
        ),
        (
            |s| s.path.path.n_segments = 0,
            Reason::InvalidInput,
            InputError::BadPath(ssm_shm_types::PathError::SegmentCount { found: 0, max: 16 }),
        ),
        (
            |s| s.robot.q[0] += 0.2,
            Reason::InvalidInput,
            InputError::OffPath,
        ),
    ];
    for (edit, reason, err) in cases {
        let mut ws = CycleWorkspace::new(&cfg);
        let mut s = good;
        edit(&mut s);
        let cmd = run(&model, &cfg, &mut ws, &s, t0);
        assert_eq!(cmd.action, Action::Stop as u32, "{err:?}");
        assert_eq!(cmd.reason, reason as u32, "{err:?}");
        assert_eq!(cmd.plan_valid, 0);
        assert_eq!(ws.report.input_error, Some(err));
    }
    // Sequence going back.
    let mut ws = CycleWorkspace::new(&cfg);
    assert_eq!(
        run(&model, &cfg, &mut ws, &good, t0).action,
        Action::Continue as u32
    );
    let mut older = good;
    older.robot.seq -= 1;
    let cmd = run(&model, &cfg, &mut ws, &older, t0);
    assert_eq!(cmd.reason, Reason::OutOfOrder as u32);
    // A restarted controller counts from 1 again with a newer stamp: a new
    // session, accepted; its replayed old sample is still out of order.
    let mut restarted = good;
    restarted.robot.seq = 1;
    restarted.robot.stamp_ns += 1;
    let cmd = run(&model, &cfg, &mut ws, &restarted, t0);
    assert_eq!(cmd.action, Action::Continue as u32, "{:?}", ws.report);
    assert_eq!(ws.sessions, 1);
    let mut next = restarted;
    next.robot.seq = 2;
    next.robot.stamp_ns += 1;
    let cmd = run(&model, &cfg, &mut ws, &next, t0);
    assert_eq!(cmd.action, Action::Continue as u32, "seq 1 -> 2 is forward");
    // The old session's sample (higher seq, older stamp): out of order.
    let cmd = run(&model, &cfg, &mut ws, &good, t0);
    assert_eq!(
        cmd.reason,
        Reason::OutOfOrder as u32,
        "older stamp: a straggler"
    );
    let mut replay = next;
    replay.robot.seq = 1;
    let cmd = run(&model, &cfg, &mut ws, &replay, t0);
    assert_eq!(
        cmd.reason,
        Reason::OutOfOrder as u32,
        "lower seq, same stamp: a replay"
    );
    // The same for a restarted tracker.
    let mut tracker = next;
    tracker.human.seq = 0;
    tracker.human.stamp_ns += 1;
    let cmd = run(&model, &cfg, &mut ws, &tracker, t0);
    assert_eq!(cmd.action, Action::Continue as u32, "{:?}", ws.report);
    assert_eq!(ws.sessions, 2);
    // Missing human.
    let inp = CycleInputs {
        now_ns: (t0 * 1e9) as u64,
        robot: Some(&good.robot),
        path: Some(&good.path),
        human: None,
    };
    let cmd = cycle(&model, &cfg, &mut ws, &inp);
    assert_eq!(
        (cmd.action, cmd.reason),
        (Action::Stop as u32, Reason::StaleInput as u32)
    );
}

#[test]
fn the_check_is_deterministic() {
    let (model, cfg, task) = setup();
    let runs: Vec<Vec<ssm_shm_types::SafetyCommand>> = (0..2)
        .map(|_| {
            let mut ws = CycleWorkspace::new(&cfg);
            (0..200)
                .map(|n| {
                    let t0 = 100.0 + n as f64 * 0.005;
                    let s = scenario_inputs(&task, &HumanModel::default(), t0, n + 1, 1);
                    run(&model, &cfg, &mut ws, &s, t0)
                })
                .collect()
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
    // The reference human at 0.5 m does trigger stops at some checks.
    assert!(runs[0].iter().any(|c| c.reason == Reason::Danger as u32));
    assert!(runs[0].iter().any(|c| c.reason == Reason::Clear as u32));
}

#[test]
fn a_stop_plan_commanded_is_the_shared_stop_law_from_the_predicted_state() {
    let (model, cfg, task) = setup();
    let mut ws = CycleWorkspace::new(&cfg);
    let t0 = 101.3;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    let start = task.timing.eval(cmd.plan.t_star);
    let expected = StopPlan::new(
        cmd.plan.t_star,
        start.gamma,
        start.gamma_dot,
        start.gamma_ddot,
        cmd.plan.t_s,
    );
    assert_eq!(cmd.plan, expected);
    assert!(!cmd.plan.reverses());
}
