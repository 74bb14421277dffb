//! Tests of the check on hand-made and reference inputs.

#![allow(clippy::unwrap_used, clippy::panic)] // test code

use ssm_core::check::*;
use ssm_core::config::ServiceConfig;
use ssm_core::model::RobotModel;
use ssm_shm_types::{Action, CONTRACT_VERSION, Capsule, Reason, StopPlan};
use ssm_testkit::scenario::HumanModel;
use ssm_testkit::scenario::{ScenarioInputs, reference_task, scenario_inputs};

fn far_human() -> HumanModel {
    // Walking 3 m away from the robot.
    HumanModel {
        start: [-1.0, 3.0],
        end: [1.0, 3.0],
        ..HumanModel::default()
    }
}

fn setup() -> (RobotModel, ServiceConfig, ssm_testkit::scenario::Task) {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 100.0).unwrap();
    (model, cfg, task)
}

fn run(
    model: &RobotModel,
    cfg: &ServiceConfig,
    ws: &mut CheckWorkspace,
    s: &ScenarioInputs,
    t0: f64,
) -> ssm_shm_types::SafetyCommand {
    let inp = CheckInputs {
        now_ns: (t0 * 1e9).round() as u64,
        robot: Some(&s.robot),
        path: Some(&s.path),
        human: Some(&s.human),
    };
    check(model, cfg, ws, &inp)
}

#[test]
fn a_far_human_lets_the_robot_continue_with_a_verified_plan() {
    let (model, cfg, task) = setup();
    let mut ws = CheckWorkspace::new(&cfg);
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
    let mut vws = ssm_core::stop::VerifyWorkspace::new();
    let v = ssm_core::stop::verify_stop(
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
    let mut ws = CheckWorkspace::new(&cfg);
    let t0 = 100.9;
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    // Put a forearm capsule 0.3 m from the hand.
    let mut fr = ssm_core::kinematics::Frames::new();
    ssm_core::kinematics::forward_kinematics(&model, &s.robot.q, &mut fr);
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
    let mut ws = CheckWorkspace::new(&cfg);
    // A law that holds still: the path end reached long ago.
    let w = [
        [0.0, -0.3, 0.0, -2.0, 0.0, 1.6, 0.8],
        [0.1, -0.2, 0.0, -1.9, 0.0, 1.6, 0.8],
    ];
    let path = ssm_shm_types::JointPath::rest_to_rest(&w).unwrap();
    let timing = ssm_shm_types::TimingLaw::to_rest(0.0, 1.95, 2.05).unwrap();
    let task = ssm_testkit::scenario::Task {
        dof: 7,
        waypoints: w.iter().map(|x| ssm_shm_types::pad(x)).collect(),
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
fn s_19_every_bad_input_is_a_typed_stop() {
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
        let mut ws = CheckWorkspace::new(&cfg);
        let mut s = good;
        edit(&mut s);
        let cmd = run(&model, &cfg, &mut ws, &s, t0);
        assert_eq!(cmd.action, Action::Stop as u32, "{err:?}");
        assert_eq!(cmd.reason, reason as u32, "{err:?}");
        assert_eq!(cmd.plan_valid, 0);
        assert_eq!(ws.report.input_error, Some(err));
    }
    // Sequence going back.
    let mut ws = CheckWorkspace::new(&cfg);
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
    tracker.human.seq = 1;
    tracker.human.stamp_ns += 1;
    let cmd = run(&model, &cfg, &mut ws, &tracker, t0);
    assert_eq!(cmd.action, Action::Continue as u32, "{:?}", ws.report);
    assert_eq!(ws.sessions, 2);
    // Missing human.
    let inp = CheckInputs {
        now_ns: (t0 * 1e9) as u64,
        robot: Some(&good.robot),
        path: Some(&good.path),
        human: None,
    };
    let cmd = check(&model, &cfg, &mut ws, &inp);
    assert_eq!(
        (cmd.action, cmd.reason),
        (Action::Stop as u32, Reason::StaleInput as u32)
    );
}

#[test]
fn the_check_is_deterministic() {
    let (model, cfg, _) = setup();
    // A task whose first second passes the walking human.
    let task = reference_task(&model, 6, 100.0).unwrap();
    let runs: Vec<Vec<ssm_shm_types::SafetyCommand>> = (0..2)
        .map(|_| {
            let mut ws = CheckWorkspace::new(&cfg);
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
fn s_12_commanded_plan_is_the_shared_stop_law() {
    let (model, cfg, task) = setup();
    let mut ws = CheckWorkspace::new(&cfg);
    let t0 = 101.3;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    let start = task.timing.eval(cmd.plan.t_star);
    // The settings' law (the brake), from the law's state at t*: what the
    // controller executes is the shared law's evaluation of these fields.
    let p = cmd.plan;
    assert_eq!(p.law(), Some(cfg.search.law));
    assert_eq!(
        (p.gamma, p.gamma_dot, p.gamma_ddot),
        (start.gamma, start.gamma_dot, start.gamma_ddot)
    );
    assert_eq!(p.validate(), Ok(()));
    let rebuilt = StopPlan::brake_from_phases(
        p.t_star,
        start.gamma,
        start.gamma_dot,
        start.gamma_ddot,
        p.phase,
        p.jerk,
    );
    assert_eq!(p, rebuilt);
    assert!(!p.reverses());
}

// ---------------------------------------------------------------------------
// The robot state against what it claims (inputs.rs), the human's age and
// the robot's sample age in the zones (check.rs).

/// A robot state at `point` of `path`, stamped `t`, consistent with it:
/// `q = q(γ)`, `q̇ = q′(γ) γ̇`.
fn state_at(
    path: &ssm_shm_types::JointPath,
    point: &ssm_shm_types::TimingPoint,
    t: f64,
    mode: ssm_shm_types::RobotMode,
    seq: u64,
    path_id: u64,
) -> ssm_shm_types::RobotState {
    let stamp_ns = (t * 1e9).round() as u64;
    ssm_shm_types::RobotState::at_path_point(mode, seq, stamp_ns, path_id, path, point)
}

/// `s` with its robot state replaced by one at `point` (stamp `t`).
fn with_state(
    s: &ScenarioInputs,
    point: &ssm_shm_types::TimingPoint,
    t: f64,
    mode: ssm_shm_types::RobotMode,
) -> ScenarioInputs {
    let mut out = *s;
    out.robot = state_at(&s.path.path, point, t, mode, s.robot.seq, s.path.id);
    out
}

/// A human forearm capsule `gap` m beyond the hand along x.
fn human_near_hand(model: &RobotModel, s: &mut ScenarioInputs, gap: f64) {
    let mut fr = ssm_core::kinematics::Frames::new();
    ssm_core::kinematics::forward_kinematics(model, &s.robot.q, &mut fr);
    let hand = fr.pos[8].0;
    s.human.capsules[4] = Capsule {
        a: [hand[0] + gap, hand[1], hand[2]],
        b: [hand[0] + gap, hand[1], hand[2] + 0.2],
        radius: 0.05,
    };
}

fn at_rest(gamma: f64) -> ssm_shm_types::TimingPoint {
    ssm_shm_types::TimingPoint {
        gamma,
        ..Default::default()
    }
}

fn assert_invalid(
    cmd: &ssm_shm_types::SafetyCommand,
    ws: &CheckWorkspace,
    err: InputError,
    what: &str,
) {
    assert_eq!(
        (cmd.action, cmd.reason),
        (Action::Stop as u32, Reason::InvalidInput as u32),
        "{what}: {:?}",
        ws.report
    );
    assert_eq!(cmd.plan_valid, 0, "{what}");
    assert_eq!(ws.report.input_error, Some(err), "{what}");
}

fn assert_accepted(cmd: &ssm_shm_types::SafetyCommand, ws: &CheckWorkspace, what: &str) {
    assert!(
        ws.report.input_error.is_none(),
        "{what}: rejected {:?}",
        ws.report.input_error
    );
    assert_eq!(cmd.plan_valid, 1, "{what}");
}

/// Measured case 1: at rest on a law that holds (before its start), but
/// `q̇` = 2 rad/s on every joint, a human inside the zones: was
/// continue/robot_at_rest.
#[test]
fn s_08_at_rest_with_joint_speeds_is_invalid_input() {
    use ssm_shm_types::RobotMode::*;
    let (model, cfg, task) = setup();
    let t0 = 99.0; // the law holds γ = 0 until 100 s
    for mode in [Following, Stopped] {
        let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
        s.robot.mode = mode as u32;
        human_near_hand(&model, &mut s, 0.2);
        let mut ws = CheckWorkspace::new(&cfg);
        let honest = run(&model, &cfg, &mut ws, &s, t0);
        assert_eq!(honest.reason, Reason::RobotAtRest as u32, "{mode:?}");
        assert!(
            (honest.min_clearance + 0.07).abs() < 0.002,
            "the human is 7 cm inside the zones: {}",
            honest.min_clearance
        );
        s.robot.qd = ssm_shm_types::pad(&[2.0; 7]);
        let mut ws = CheckWorkspace::new(&cfg);
        let cmd = run(&model, &cfg, &mut ws, &s, t0);
        let check = match mode {
            Following => Check::SpeedOffPath,
            _ => Check::MovingAtRest,
        };
        assert_invalid(
            &cmd,
            &ws,
            InputError::Inconsistent(check),
            "q̇ = 2 rad/s at rest",
        );
    }
}

/// Measured case 2: at rest, `γ̇` claimed 0.05/s (with `q̇` consistent
/// with it: at the path's start `q′ = 0`); and moving, `γ̇` off the law.
#[test]
fn s_09_gamma_dot_off_the_law_is_invalid_input() {
    use ssm_shm_types::RobotMode::*;
    let (model, cfg, task) = setup();
    let t0 = 99.0;
    for mode in [Following, Stopped] {
        let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
        s.robot.mode = mode as u32;
        s.robot.gamma_dot = 0.05;
        let mut ws = CheckWorkspace::new(&cfg);
        let cmd = run(&model, &cfg, &mut ws, &s, t0);
        let check = match mode {
            Following => Check::RateOffLaw,
            _ => Check::MovingAtRest,
        };
        assert_invalid(
            &cmd,
            &ws,
            InputError::Inconsistent(check),
            "γ̇ = 0.05/s at rest",
        );
    }
    let t0 = 101.3;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let mut p = task.timing.eval(ns_to_s(s.robot.stamp_ns));
    p.gamma_dot *= 1.2;
    let bad = with_state(&s, &p, ns_to_s(s.robot.stamp_ns), Following);
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &bad, t0);
    assert_invalid(
        &cmd,
        &ws,
        InputError::Inconsistent(Check::RateOffLaw),
        "γ̇ 20 % above the law",
    );
}

/// Measured case 3: two states 1 ms apart, each consistent with its own
/// path message (a hold at one end of the path, then at the other): the
/// robot cannot have moved that far.
#[test]
fn s_08_state_jumping_along_the_path_is_invalid_input() {
    let (model, cfg, task) = setup();
    let mut ws = CheckWorkspace::new(&cfg);
    let t0 = 200.0;
    let mut a = scenario_inputs(&task, &far_human(), t0, 1, 1);
    a.path.timing = ssm_shm_types::TimingLaw::hold(t0 - 1.0, 0.0).unwrap();
    a.robot = state_at(
        &a.path.path,
        &at_rest(0.0),
        t0,
        ssm_shm_types::RobotMode::Stopped,
        1,
        1,
    );
    let cmd = run(&model, &cfg, &mut ws, &a, t0);
    assert_accepted(&cmd, &ws, "at rest at γ = 0");
    let t1 = t0 + 0.001;
    let mut b = scenario_inputs(&task, &far_human(), t1, 2, 2);
    b.path.timing = ssm_shm_types::TimingLaw::hold(t1 - 1.0, 1.0).unwrap();
    b.robot = state_at(
        &b.path.path,
        &at_rest(1.0),
        t1,
        ssm_shm_types::RobotMode::Stopped,
        2,
        2,
    );
    // Alone, the second state is fine.
    let mut fresh = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut fresh, &b, t1);
    assert_accepted(&cmd, &fresh, "at rest at γ = 1");
    let cmd = run(&model, &cfg, &mut ws, &b, t1);
    assert_invalid(
        &cmd,
        &ws,
        InputError::Inconsistent(Check::Jump),
        "γ 0 → 1 in 1 ms",
    );
    // Later, when the robot could have moved that far: accepted.
    let t2 = t0 + 3.0;
    let mut c = b;
    c.robot.seq = 3;
    c.robot.stamp_ns = (t2 * 1e9).round() as u64;
    c.human.stamp_ns = c.robot.stamp_ns;
    let cmd = run(&model, &cfg, &mut ws, &c, t2);
    assert_accepted(&cmd, &ws, "γ 0 → 1 in 3 s");
}

/// Measured case 4: mode stopped at γ = 0.007 while the law says 0.057
/// (moving there: was continue/clear; or holding there).
#[test]
fn s_16_stopped_where_the_law_is_not_is_invalid_input() {
    let (model, cfg, task) = setup();
    let t0 = 100.575;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let t_s = ns_to_s(s.robot.stamp_ns);
    let law_gamma = task.timing.eval(t_s).gamma;
    assert!((law_gamma - 0.057).abs() < 5e-4, "{law_gamma}");
    let lie = with_state(&s, &at_rest(0.007), t_s, ssm_shm_types::RobotMode::Stopped);
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &lie, t0);
    assert_invalid(
        &cmd,
        &ws,
        InputError::Inconsistent(Check::LawDoesNotHold),
        "stopped at 0.007, law moving at 0.057",
    );
    // The law holds, but at 0.057.
    let mut held = lie;
    held.path.timing = ssm_shm_types::TimingLaw::hold(t_s, law_gamma).unwrap();
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &held, t0);
    assert_invalid(
        &cmd,
        &ws,
        InputError::Inconsistent(Check::OffLaw),
        "stopped at 0.007, law holding 0.057",
    );
    // Where the hold is: accepted.
    held.path.timing = ssm_shm_types::TimingLaw::hold(t_s, 0.007).unwrap();
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &held, t0);
    assert_accepted(&cmd, &ws, "stopped on its hold");
    assert_eq!(cmd.reason, Reason::RobotAtRest as u32);
}

/// Sequence numbers start at 1: 0 means "no state" in a command.
#[test]
fn s_18_sequence_number_zero_is_rejected() {
    let (model, cfg, task) = setup();
    let t0 = 100.9;
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    s.robot.seq = 0;
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_invalid(&cmd, &ws, InputError::ZeroSeq(Source::Robot), "robot seq 0");
    assert_eq!(cmd.state_seq, 0);
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    s.human.seq = 0;
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_invalid(&cmd, &ws, InputError::ZeroSeq(Source::Human), "human seq 0");
}

/// A rejected check computed no clearance: NaN, not "no human seen".
#[test]
fn s_01_count_zero_is_clear_rejected_claims_none() {
    let (model, cfg, task) = setup();
    let t0 = 100.9;
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    s.robot.q[0] = f64::NAN;
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(cmd.action, Action::Stop as u32);
    assert!(cmd.min_clearance.is_nan(), "{}", cmd.min_clearance);
    // No capsule in the sample: nothing to be near, f64::MAX.
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    s.human.count = 0;
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(cmd.action, Action::Continue as u32);
    assert_eq!(cmd.min_clearance, f64::MAX);
}

/// S_h covers the human's motion since the sample: a 300 ms old sample
/// gives radii v_h · 0.3 s larger than a fresh one with the same capsules.
#[test]
fn s_03_human_age_grows_zones_by_distance_walked() {
    let (model, cfg, task) = setup();
    assert!(cfg.max_human_age >= 0.3);
    let t0 = 100.9;
    let fresh = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let mut old = fresh;
    old.human.stamp_ns -= 300_000_000;
    let mut ws = CheckWorkspace::new(&cfg);
    let a = run(&model, &cfg, &mut ws, &fresh, t0);
    let mut ws = CheckWorkspace::new(&cfg);
    let b = run(&model, &cfg, &mut ws, &old, t0);
    assert_eq!(a.plan, b.plan);
    for k in 0..4 {
        let grown = b.radii[k] - a.radii[k];
        assert!(
            (grown - 1.6 * 0.3).abs() < 1e-12,
            "zone {k} grew by {grown}"
        );
    }
}

/// S_r covers the robot's motion since its sample (its geometry is from
/// the stamp): the swept distance is integrated from the stamp.
#[test]
fn s_07_swept_distance_starts_at_robot_stamp() {
    let (model, cfg, task) = setup();
    let t0 = 100.9;
    let mut s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    // A state 4 ms old (max_robot_age 5 ms), on the law at its stamp.
    let t_state = t0 - 0.004;
    let p = task.timing.eval(t_state);
    s = with_state(&s, &p, t_state, ssm_shm_types::RobotMode::Following);
    let mut ws = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut ws, &s, t0);
    assert_accepted(&cmd, &ws, "4 ms old state");
    // Independently: δ from the sample's geometry, the law from the stamp
    // to t*, then the plan.
    let mut kin = ssm_core::zones::KinematicsWorkspace::default();
    ssm_core::kinematics::forward_kinematics(&model, &s.robot.q, &mut kin.frames);
    let ends = ssm_core::kinematics::ssl_end_points(&model, &kin.frames);
    let humans = &s.human.capsules[..s.human.count as usize];
    let delta: [ssm_core::scalar::V3<f64>; ssm_shm_types::MAX_SSL] = core::array::from_fn(|k| {
        if k < model.ssl.len() {
            ssm_core::zones::closest_human(&ends[k].0, &ends[k].1, humans)
                .unwrap()
                .delta
        } else {
            ssm_core::scalar::V3::zero()
        }
    });
    let mut sweep = |from: f64| {
        let mut out = [0.0; ssm_shm_types::MAX_SSL];
        let plan = cmd.plan;
        let t_star = plan.t_star;
        let (law, dt) = (&task.timing, cfg.controller_dt);
        ssm_core::zones::swept_distance(
            &model,
            &mut kin,
            &task.path,
            |t| law.eval(t),
            from,
            t_star,
            dt,
            &delta,
            &mut out,
        );
        ssm_core::zones::swept_distance(
            &model,
            &mut kin,
            &task.path,
            |t| plan.eval(t),
            t_star,
            t_star + plan.t_s,
            dt,
            &delta,
            &mut out,
        );
        out
    };
    let (from_stamp, from_now) = (sweep(ns_to_s(s.robot.stamp_ns)), sweep(t0));
    for k in 0..4 {
        assert!(
            (ws.report.swept[k] - from_stamp[k]).abs() < 1e-12,
            "zone {k}: {} vs {}",
            ws.report.swept[k],
            from_stamp[k]
        );
        assert!(from_stamp[k] >= from_now[k]);
    }
    assert!((0..4).any(|k| from_stamp[k] > from_now[k] + 1e-4));
}

/// Stopping: a state on a stop plan this service commanded is accepted,
/// also when later stop commands followed (the controller executes the
/// first one it receives); one on no plan is not.
#[test]
fn s_09_stopping_state_on_commanded_plan_or_own_stop() {
    use ssm_shm_types::RobotMode::*;
    let (model, cfg, task) = setup();
    let mut ws = CheckWorkspace::new(&cfg);
    let mut plans = Vec::new();
    // Three checks with a human at the hand: three stop commands.
    for n in 0..3u64 {
        let t0 = 101.0 + n as f64 * 0.005;
        let mut s = scenario_inputs(&task, &far_human(), t0, n + 1, 1);
        human_near_hand(&model, &mut s, 0.3);
        let cmd = run(&model, &cfg, &mut ws, &s, t0);
        assert_eq!(cmd.reason, Reason::Danger as u32);
        plans.push(cmd.plan);
    }
    let first = plans[0];
    // The robot executes the first plan; stopping states keep coming and
    // the service keeps commanding stops (more such commands than it
    // remembers: those answering stopping states are not remembered).
    let n = STOP_PLAN_MEMORY as u64 + 8;
    let mut seq = 10;
    for k in 0..n {
        let t = first.t_star + first.t_s * k as f64 / n as f64;
        let s0 = scenario_inputs(&task, &far_human(), t, seq, 1);
        let mut s = with_state(&s0, &first.eval(t), t, Stopping);
        s.robot.seq = seq;
        human_near_hand(&model, &mut s, 0.3);
        seq += 1;
        let cmd = run(&model, &cfg, &mut ws, &s, t);
        assert_accepted(&cmd, &ws, "on the first commanded plan");
    }
    // On no plan: a stopping state ahead of where any stop can be (γ
    // beyond the law at its stamp; 1 s later, not a jump).
    let t = first.t_star + 1.0;
    let s0 = scenario_inputs(&task, &far_human(), t, seq, 1);
    let mut ahead = task.timing.eval(t);
    ahead.gamma += 0.01;
    let s = with_state(&s0, &ahead, t, Stopping);
    let cmd = run(&model, &cfg, &mut ws, &s, t);
    assert_invalid(
        &cmd,
        &ws,
        InputError::Inconsistent(Check::NotOnStopPlan),
        "stopping ahead of the law",
    );
    // The first plan's state on a service that never commanded it (and
    // not on the controller's own t_wc stop): rejected.
    let t = first.t_star + 0.05;
    let s0 = scenario_inputs(&task, &far_human(), t, 1, 1);
    let s = with_state(&s0, &first.eval(t), t, Stopping);
    let mut fresh = CheckWorkspace::new(&cfg);
    let cmd = run(&model, &cfg, &mut fresh, &s, t);
    assert_invalid(
        &cmd,
        &fresh,
        InputError::Inconsistent(Check::NotOnStopPlan),
        "a plan never commanded",
    );
}

/// Stopping on the controller's own stop (watchdog, a stop without a
/// plan, a late plan): from the law's state at some tick t_e within t_wc
/// before the stamp, t_wc long (or shorter at the path's end).
#[test]
fn a_stopping_state_on_the_controller_s_own_stop_is_accepted() {
    use ssm_client::controller::ControllerCore;
    use ssm_shm_types::RobotMode::*;
    let (model, cfg, task) = setup();
    let t_wc = cfg.search.t_wc;
    for (t_e, t) in [
        (101.0, 101.0),
        (101.0, 101.001),
        (101.0, 101.2),
        (101.0, 101.0 + t_wc - 0.001),
        (103.9, 104.3),   // engaged just before a waypoint
        (110.05, 110.06), // during the final brake: a shorter stop
        // At the law's start, where γ̇ jumps from 0 to the path rate: a
        // stop from rest, and one from the rate (the fuzzer's finding: the
        // engagement time is at the jump of the γ residual).
        (100.0, 100.005),
        (100.0f64.next_up(), 100.005),
    ] {
        let plan = ControllerCore::own_stop_plan(&task.timing, t_e, t_wc);
        let p = ControllerCore::stop_point(&plan, t);
        let s0 = scenario_inputs(&task, &far_human(), t, 1, 1);
        let s = with_state(&s0, &p, t, Stopping);
        let mut ws = CheckWorkspace::new(&cfg);
        let cmd = run(&model, &cfg, &mut ws, &s, t);
        assert_accepted(&cmd, &ws, &format!("own stop at {t_e}, state at {t}"));
        // The same γ with a rate the stop does not have.
        let mut off = s;
        off.robot.gamma_dot = p.gamma_dot * 0.5 + 0.01;
        let q1 = task.path.eval(off.robot.gamma).dq;
        off.robot.qd = core::array::from_fn(|i| q1[i] * off.robot.gamma_dot);
        let mut ws = CheckWorkspace::new(&cfg);
        let cmd = run(&model, &cfg, &mut ws, &off, t);
        assert_invalid(
            &cmd,
            &ws,
            InputError::Inconsistent(Check::NotOnStopPlan),
            &format!("own stop at {t_e}, rate off"),
        );
    }
}

/// Each consistency check at its tolerance: 1 % inside is accepted, 1 %
/// outside is rejected, naming the check.
#[test]
fn s_08_consistency_tolerances_inside_ok_outside_not() {
    use ssm_shm_types::RobotMode::*;
    let (model, cfg, task) = setup();
    let moving_t = 101.3; // cruising
    let rest_t = 99.0; // before the law's start: it holds γ = 0
    type Case = (Check, f64, ScenarioInputs, Option<ScenarioInputs>);
    let cases = |f: f64| -> Vec<Case> {
        let mut out: Vec<Case> = Vec::new();
        let base = scenario_inputs(&task, &far_human(), moving_t, 2, 1);
        let t_s = ns_to_s(base.robot.stamp_ns);
        let e = task.timing.eval(t_s);
        // γ off the law.
        let mut p = e;
        p.gamma += f * (cfg.gamma_tolerance + e.gamma_dot * cfg.timing_tolerance);
        out.push((
            Check::OffLaw,
            moving_t,
            with_state(&base, &p, t_s, Following),
            None,
        ));
        // γ̇ off the law (q̇ consistent with it).
        let mut p = e;
        p.gamma_dot += f * (cfg.rate_tolerance + e.gamma_ddot.abs() * cfg.timing_tolerance);
        out.push((
            Check::RateOffLaw,
            moving_t,
            with_state(&base, &p, t_s, Following),
            None,
        ));
        // q̇ off the path speed.
        let mut s = base;
        s.robot.qd[3] += f * cfg.speed_tolerance;
        out.push((Check::SpeedOffPath, moving_t, s, None));
        // Stopping ahead of the law (no stop gets there; at t_e = t_s the
        // own stop is the law).
        let mut p = e;
        p.gamma += f * (cfg.gamma_tolerance + e.gamma_dot * cfg.timing_tolerance);
        out.push((
            Check::NotOnStopPlan,
            moving_t,
            with_state(&base, &p, t_s, Stopping),
            None,
        ));
        // At rest: γ̇ and one joint speed.
        let rest = scenario_inputs(&task, &far_human(), rest_t, 2, 1);
        let r_s = ns_to_s(rest.robot.stamp_ns);
        let mut s = with_state(&rest, &at_rest(0.0), r_s, Stopped);
        s.robot.gamma_dot = f * cfg.rate_tolerance;
        out.push((Check::MovingAtRest, rest_t, s, None));
        let mut s = with_state(&rest, &at_rest(0.0), r_s, Stopped);
        s.robot.qd[5] = -f * cfg.speed_tolerance;
        out.push((Check::MovingAtRest, rest_t, s, None));
        // A law creeping at f · rate_tolerance.
        let mut s = with_state(&rest, &at_rest(0.0), r_s, Stopped);
        let v = f * cfg.rate_tolerance;
        s.path.timing = ssm_shm_types::TimingLaw::new(
            &[r_s - 1.0, r_s + 1.0, r_s + 2.0],
            &[
                [0.0, v, 0.0, 0.0, 0.0, 0.0],
                [2.0 * v, v, 0.0, -v, 0.5 * v, 0.0],
            ],
        )
        .unwrap();
        s.robot = state_at(
            &s.path.path,
            &at_rest(s.path.timing.eval(r_s).gamma),
            r_s,
            Stopped,
            2,
            1,
        );
        out.push((Check::LawDoesNotHold, rest_t, s, None));
        // A joint moved q̇_max · 1 ms + jump_tolerance since the last
        // accepted state, 1 ms earlier (at rest, off the path by less
        // than path_tolerance).
        let prev = with_state(
            &scenario_inputs(&task, &far_human(), rest_t - 0.001, 1, 1),
            &at_rest(0.0),
            r_s - 0.001,
            Stopped,
        );
        let mut s = with_state(&rest, &at_rest(0.0), r_s, Stopped);
        s.robot.q[1] += f * (model.limits.qd_max[1] * 0.001 + cfg.jump_tolerance);
        out.push((Check::Jump, rest_t, s, Some(prev)));
        out
    };
    for (f, inside) in [(0.99, true), (1.01, false)] {
        for (check, t0, s, prev) in cases(f) {
            let mut ws = CheckWorkspace::new(&cfg);
            if let Some(p) = prev {
                let t = ns_to_s(p.robot.stamp_ns);
                let cmd = run(&model, &cfg, &mut ws, &p, t);
                assert_accepted(&cmd, &ws, "the state before");
            }
            let cmd = run(&model, &cfg, &mut ws, &s, t0);
            let what = format!("{check:?} at {f} of its tolerance");
            if inside {
                assert_accepted(&cmd, &ws, &what);
            } else {
                assert_invalid(&cmd, &ws, InputError::Inconsistent(check), &what);
            }
        }
    }
}

/// The daemon logs the error's Display: it names the check in words.
#[test]
fn an_inconsistent_state_s_error_names_its_check() {
    let words = |c: Check| match c {
        Check::OffLaw => "off law",
        Check::RateOffLaw => "rate off law",
        Check::NotOnStopPlan => "not on a stop plan",
        Check::LawDoesNotHold => "law does not hold",
        Check::MovingAtRest => "moving at rest",
        Check::SpeedOffPath => "speed off path",
        Check::Jump => "jump",
    };
    for c in Check::ALL {
        let e = InputError::Inconsistent(c);
        let text = e.to_string();
        assert!(text.contains(words(c)), "{text}");
        assert!(text.starts_with("robot state inconsistent: "), "{text}");
        assert_eq!(e.reason(), Reason::InvalidInput);
    }
    assert!(
        InputError::ZeroSeq(Source::Human)
            .to_string()
            .contains("sequence number 0")
    );
}

/// Every state on an own stop the controller can take is recognised: on
/// the nominal law and on restart laws (ramp, cruise, brake, the quintic
/// near the end), engaged at any time, sampled all along the stop.
#[test]
fn every_own_stop_state_is_recognised() {
    use ssm_client::controller::ControllerCore;
    use ssm_shm_types::RobotMode::*;
    use ssm_testkit::scenario::restart_law;
    let (model, cfg, task) = setup();
    let t_wc = cfg.search.t_wc;
    let mut laws = vec![(task.timing, 99.5, 110.2)];
    for (t0, g0, ramp) in [
        (200.0, 0.3, 0.25),
        (250.0, 0.6, 0.5),
        (270.0, 0.8, 2.5),
        (300.0, 0.97, 0.25),
        (400.0, 0.999, 0.25),
    ] {
        let law = restart_law(t0, g0, task.rate(), ramp, task.brake).unwrap();
        laws.push((law, t0 - 0.1, (t0 + ramp + 0.6).min(law.end() + 0.1)));
        if law.end() > t0 + ramp + 0.6 {
            laws.push((law, law.end() - 0.7, law.end() + 0.1));
        }
    }
    let mut checked = 0;
    for (law, from, to) in laws {
        let mut s = scenario_inputs(&task, &far_human(), 100.0, 1, 1);
        s.path.timing = law;
        let mut t_e = from;
        while t_e < to {
            let plan = ControllerCore::own_stop_plan(&law, t_e, t_wc);
            let taus = (0..=25)
                .map(|k| plan.t_s.max(1e-3) * k as f64 / 25.0)
                .chain([1e-4, 1e-3, 2e-3, 5e-3]);
            for tau in taus {
                let t = t_e + tau;
                // Ticks are whole ns.
                let t = (t * 1e9).round() * 1e-9;
                let p = ControllerCore::stop_point(&plan, t);
                let mut r = state_at(&s.path.path, &p, t, Stopping, 1, 1);
                r.stamp_ns = (t * 1e9).round() as u64;
                let mut h = s.human;
                h.stamp_ns = r.stamp_ns;
                let inp = CheckInputs {
                    now_ns: r.stamp_ns,
                    robot: Some(&r),
                    path: Some(&s.path),
                    human: Some(&h),
                };
                let stops = CommandedStops::new();
                let history = History {
                    robot: None,
                    human: None,
                    stops: &stops,
                };
                let v = validate_inputs(&model, &cfg, &inp, &history);
                assert!(
                    v.is_ok(),
                    "own stop at {t_e} (plan {plan:?}), state at {t}: {:?}",
                    v.err()
                );
                checked += 1;
            }
            t_e += 0.0071;
        }
    }
    assert!(checked > 50_000, "{checked}");
}

/// Two engagement times closer than a scan step put `γ` at the same
/// place (the residual turns at the end of a restart ramp): the state on
/// either one is still recognised (the search refines sampled extrema).
#[test]
fn an_own_stop_next_to_a_turn_of_the_residual_is_recognised() {
    use ssm_client::controller::ControllerCore;
    use ssm_shm_types::RobotMode::*;
    use ssm_testkit::scenario::restart_law;
    let (model, cfg, task) = setup();
    // No timing tolerance: the γ residual's other root, 40 ms earlier on
    // the ramp, is then no match (its γ̇ is 2.6e-4/s off).
    let mut cfg = cfg;
    cfg.check.timing_tolerance = 0.0;
    let t_wc = cfg.search.t_wc;
    let law = restart_law(200.0, 0.3, task.rate(), 0.25, task.brake).unwrap();
    let at = |t_e: f64, t_s: f64| {
        ControllerCore::stop_point(&ControllerCore::own_stop_plan(&law, t_e, t_wc), t_s)
    };
    let step = t_wc / OWN_STOP_SCAN as f64;
    let mut found = false;
    for n in 0..400 {
        let t_s = ((200.3114 + n as f64 * 1e-5) * 1e9).round() * 1e-9;
        // The residual's turn near the ramp's end (t_e ≈ 200.25 s).
        let (t_m, _) = (0..4000)
            .map(|k| 200.24 + k as f64 * 5e-6)
            .map(|t| (t, at(t, t_s).gamma))
            .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        let t_e = t_m - 3e-4;
        let target = at(t_e, t_s).gamma;
        // Its twin: the other side of the turn.
        let Some(twin) = (0..2000)
            .map(|k| t_m + k as f64 * 1e-6)
            .find(|t| at(*t, t_s).gamma >= target)
        else {
            continue;
        };
        // No scan sample between the two.
        let k = ((t_e - (t_s - t_wc)) / step).floor();
        if twin >= t_s - t_wc + (k + 1.0) * step {
            continue;
        }
        found = true;
        let s0 = scenario_inputs(&task, &far_human(), t_s, 1, 1);
        let mut s = with_state(&s0, &at(t_e, t_s), t_s, Stopping);
        s.path.timing = law;
        let mut ws = CheckWorkspace::new(&cfg);
        let cmd = run(&model, &cfg, &mut ws, &s, t_s);
        assert_accepted(
            &cmd,
            &ws,
            &format!("own stop at {t_e}, twin {twin}, state at {t_s}"),
        );
        break;
    }
    assert!(found, "no case with both roots within one scan step");
}

/// S-5: the zones grow with the human speed the settings assume: `v_h`
/// 0.4 m/s higher gives radii exactly `0.4 · (t_r + t_s)` larger, the
/// plan unchanged (the stop does not depend on the human).
#[test]
fn s_05_zones_grow_with_human_speed() {
    let (model, cfg, task) = setup();
    let t0 = 100.9;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let mut ws = CheckWorkspace::new(&cfg);
    let a = run(&model, &cfg, &mut ws, &s, t0);
    let mut faster = cfg.clone();
    faster.human_speed += 0.4;
    let mut ws = CheckWorkspace::new(&faster);
    let b = run(&model, &faster, &mut ws, &s, t0);
    assert_eq!(a.plan, b.plan);
    assert_eq!(a.num_radii as usize, model.ssl.len());
    let expected = 0.4 * (cfg.reaction_time + a.plan.t_s);
    for k in 0..model.ssl.len() {
        let grown = b.radii[k] - a.radii[k];
        assert!(
            (grown - expected).abs() < 1e-12,
            "zone {k} grew by {grown}, not {expected}"
        );
    }
    assert!(b.min_clearance < a.min_clearance);
}

/// S-6: the perception error `ξ` adds to every radius: 5 cm more gives
/// radii exactly 5 cm larger and the clearance 5 cm smaller.
#[test]
fn s_06_perception_error_adds_to_every_radius() {
    let (model, cfg, task) = setup();
    let t0 = 100.9;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let mut ws = CheckWorkspace::new(&cfg);
    let a = run(&model, &cfg, &mut ws, &s, t0);
    let mut blurred = cfg.clone();
    blurred.perception_error += 0.05;
    let mut ws = CheckWorkspace::new(&blurred);
    let b = run(&model, &blurred, &mut ws, &s, t0);
    assert_eq!(a.plan, b.plan);
    for k in 0..model.ssl.len() {
        let grown = b.radii[k] - a.radii[k];
        assert!((grown - 0.05).abs() < 1e-12, "zone {k} grew by {grown}");
    }
    assert!((a.min_clearance - b.min_clearance - 0.05).abs() < 1e-9);
}

/// S-13: on silence after a continue the controller executes that
/// continue's verified plan from its `t*` (contract §9); the service
/// remembers continue plans as it does stop plans, so a robot on one is
/// recognised as on a commanded, verified stop (not `invalid_input`, not
/// flagged as a fallback), and its zones are the rest of that stop.
#[test]
fn s_13_a_robot_on_the_last_continues_plan_is_recognised() {
    use ssm_shm_types::RobotMode::Stopping;
    let (model, cfg, task) = setup();
    let mut ws = CheckWorkspace::new(&cfg);
    let t0 = 100.9;
    let s = scenario_inputs(&task, &far_human(), t0, 1, 1);
    let cont = run(&model, &cfg, &mut ws, &s, t0);
    assert_eq!(cont.action, Action::Continue as u32);
    let plan = cont.plan;
    // No command reached the controller; at t* it engaged that plan.
    let t = plan.t_star + 0.4 * plan.t_s;
    let s0 = scenario_inputs(&task, &far_human(), t, 2, 1);
    let st = with_state(&s0, &plan.eval(t), t, Stopping);
    let cmd = run(&model, &cfg, &mut ws, &st, t);
    assert_accepted(&cmd, &ws, "on the last continue's plan");
    assert_eq!(cmd.reason, Reason::RobotStopping as u32, "{:?}", ws.report);
    assert_eq!(cmd.plan, plan, "the zones are that stop's");
    assert_eq!(
        cmd.flags & ssm_shm_types::FLAG_FALLBACK,
        0,
        "verified, not a fallback"
    );
}
