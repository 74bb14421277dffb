//! The oracle of the input fuzzing (`fuzz_properties.rs`,
//! `fuzz_regressions.rs`): the fixture (model, settings, valid input sets),
//! the checks common to every case, the byte readers of the messages, the
//! strategies of hostile fields, and the documented rules of the inputs
//! written again, independent of `validate_inputs`.
//!
//! The rules for a robot state against what it claims (docs/contract.md
//! §10, `[inputs]` settings) are written here again: continuity with the
//! last accepted state, `q` on the path, `γ`/`γ̇` at the point the mode
//! expects (following: the law at the stamp; stopping: a stop plan the
//! service commanded for the path, or the controller's own `t_wc` stop
//! engaged within `t_wc` before the stamp, found here by a scan, regula
//! falsi and ternary searches; stopped: at rest on a law that holds), `q̇`
//! the path speed, sequence numbers from 1. Where the oracle's own numbers
//! come within a hair of a tolerance it accepts either verdict.

// Each test crate (fuzz_properties, fuzz_regressions) uses a part.
#![allow(dead_code, unused_imports, clippy::unwrap_used, clippy::panic)] // test code

pub use crate::fuzz::{count, run_property};
pub use proptest::prelude::*;
pub use proptest::test_runner::TestCaseError;
pub use ssm_client::controller::ControllerCore;
pub use ssm_core::RobotModel;
pub use ssm_core::check::{
    Check, CheckInputs, CheckReport, CheckWorkspace, CommandedStops, InputError, check, ns_to_s,
    path_limit_violation, validate_inputs,
};
pub use ssm_core::config::ServiceConfig;
pub use ssm_shm_types::{
    Action, CONTRACT_VERSION, Capsule, GAMMA_ROUNDING, HumanState, JointPath, MAX_DOF,
    MAX_HUMAN_CAPSULES, MAX_PATH_SEGMENTS, MAX_TIMING_SEGMENTS, POLY_COEFFS, PathMessage, Reason,
    RobotMode, RobotState, SafetyCommand, StopPlan, TimingLaw, TimingPoint,
};
pub use ssm_testkit::scenario::{HumanModel, Task};
pub use ssm_testkit::scenario::{ScenarioInputs, reference_task, scenario_inputs};
pub use std::sync::LazyLock;

/// Joints of the fixture's arm (the Panda): entries beyond are padding.
pub const DOF: usize = 7;

// ---------------------------------------------------------------------------
// Configuration

// ---------------------------------------------------------------------------
// Fixture: model, settings and valid input sets (baselines)

pub const PATH_ID: u64 = 7;
pub const ROBOT_SEQ: u64 = 1_000;
pub const HUMAN_SEQ: u64 = 500;

/// A valid input set and the command it gets from a fresh workspace that
/// remembers `stops` (the plans its service had commanded).
#[derive(Debug, Clone, Copy)]
pub struct Baseline {
    pub now_ns: u64,
    pub inputs: ScenarioInputs,
    pub stops: CommandedStops,
    pub cmd: SafetyCommand,
}

pub struct Fixture {
    pub model: RobotModel,
    pub cfg: ServiceConfig,
    pub tasks: Vec<Task>,
    pub baselines: Vec<Baseline>,
}

/// Walking 3 m away from the robot: no danger.
pub fn far_human() -> HumanModel {
    HumanModel {
        start: [-1.0, 3.0],
        end: [1.0, 3.0],
        ..HumanModel::default()
    }
}

/// `γ` from 0 to 1 between `t0` and `t0 + 2 ramp + cruise`: a C² law of
/// three segments (smooth ramp up from rest, constant rate, ramp down to
/// rest), so that the continuity checks of the law have interior breaks.
pub fn three_segment_law(t0: f64, ramp: f64, cruise: f64) -> TimingLaw {
    let v = 1.0 / (ramp + cruise);
    let t = ramp;
    let up = [0.0, 0.0, 0.0, v / (t * t), -v / (2.0 * t * t * t), 0.0];
    let g1 = v * t / 2.0;
    let mid = [g1, v, 0.0, 0.0, 0.0, 0.0];
    let g2 = g1 + v * cruise;
    let down = [g2, v, 0.0, -v / (t * t), v / (2.0 * t * t * t), 0.0];
    TimingLaw::new(
        &[t0, t0 + t, t0 + t + cruise, t0 + 2.0 * t + cruise],
        &[up, mid, down],
    )
    .unwrap()
}

/// How a baseline's robot state is made.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// On the task's law at the stamp, reported in this mode.
    Law(RobotMode),
    /// Stopping on the controller's own `t_wc` stop engaged at this time.
    OwnStop(f64),
    /// Stopping on a plan its service commanded: from the law's state at
    /// this `t*`, this long.
    Commanded(f64, f64),
}

/// The robot state at `point` of `path`, consistent with it.
pub fn state_on(
    r: &RobotState,
    path: &JointPath,
    point: &TimingPoint,
    mode: RobotMode,
) -> RobotState {
    let on = path.eval(point.gamma);
    RobotState {
        mode: mode as u32,
        q: on.q,
        qd: core::array::from_fn(|i| on.dq[i] * point.gamma_dot),
        gamma: point.gamma,
        gamma_dot: point.gamma_dot,
        gamma_ddot: point.gamma_ddot,
        ..*r
    }
}

pub fn baseline_inputs(
    task: &Task,
    t0: f64,
    kind: Kind,
    t_wc: f64,
) -> (ScenarioInputs, CommandedStops) {
    let mut s = scenario_inputs(task, &far_human(), t0, ROBOT_SEQ, PATH_ID);
    s.human.seq = HUMAN_SEQ;
    let mut stops = CommandedStops::new();
    let t_s = ns_to_s(s.robot.stamp_ns);
    let law = &task.timing;
    match kind {
        Kind::Law(mode) => s.robot.mode = mode as u32,
        Kind::OwnStop(t_e) => {
            let plan = ControllerCore::own_stop_plan(law, t_e, t_wc);
            let p = ControllerCore::stop_point(&plan, t_s);
            s.robot = state_on(&s.robot, &task.path, &p, RobotMode::Stopping);
        }
        Kind::Commanded(t_star, t_stop) => {
            let at = |t: f64, t_stop: f64| {
                let e = law.eval(t);
                StopPlan::new(t, e.gamma, e.gamma_dot, e.gamma_ddot, t_stop)
            };
            let plan = at(t_star, t_stop);
            // Commanded before it: one for another path; after it, later
            // plans (the controller executes the first it receives).
            stops.record(PATH_ID + 1, at(t_star - 0.01, t_stop));
            stops.record(PATH_ID, plan);
            stops.record(PATH_ID, at(t_star + 0.005, 0.8 * t_stop));
            stops.record(PATH_ID, at(t_star + 0.010, 0.7 * t_stop));
            let p = ControllerCore::stop_point(&plan, t_s);
            s.robot = state_on(&s.robot, &task.path, &p, RobotMode::Stopping);
        }
    }
    (s, stops)
}

pub fn run_fresh(
    model: &RobotModel,
    cfg: &ServiceConfig,
    s: &ScenarioInputs,
    now_ns: u64,
    stops: &CommandedStops,
) -> SafetyCommand {
    let mut ws = CheckWorkspace::new(cfg);
    ws.stops = *stops;
    check(model, cfg, &mut ws, &inputs_of(s, now_ns))
}

pub fn inputs_of(s: &ScenarioInputs, now_ns: u64) -> CheckInputs<'_> {
    CheckInputs {
        now_ns,
        robot: Some(&s.robot),
        path: Some(&s.path),
        human: Some(&s.human),
    }
}

pub fn s_to_ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

pub static FIXTURE: LazyLock<Fixture> = LazyLock::new(|| {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    // Task 0: the reference task (linear law, 5 legs of 2 s from t = 100 s).
    let linear = reference_task(&model, 7, 100.0).unwrap();
    // Task 1: the same path on a three-segment law over the same 10 s.
    let smooth = Task {
        dof: linear.dof,
        waypoints: linear.waypoints.clone(),
        path: linear.path,
        timing: three_segment_law(100.0, 0.4, 9.2),
        leg_duration: linear.leg_duration,
        brake: linear.brake,
    };
    let tasks = vec![linear, smooth];
    use Kind::*;
    use RobotMode::*;
    let points: [(usize, f64, Kind); 15] = [
        (0, 100.9, Law(Following)),
        (0, 102.35, Law(Following)),
        (0, 104.0, Law(Following)), // at a waypoint
        (0, 106.77, Law(Following)),
        (0, 109.6, Law(Following)),
        (0, 99.0, Law(Following)), // before the start: at rest
        (0, 111.0, Law(Stopped)),  // after the end: at rest
        (0, 99.0, Law(Stopped)),   // before the start: at rest
        (0, 103.1, OwnStop(103.0)),
        (0, 105.12, Commanded(105.0, 0.3)),
        (1, 100.2, Law(Following)), // ramp up
        (1, 105.03, Law(Following)),
        (1, 109.9, Law(Following)),  // ramp down
        (1, 109.95, OwnStop(109.8)), // own stop on the ramp down
        // Engaged as the ramp up ends (its acceleration falling): a later
        // stop can end short of an earlier one.
        (1, 100.45, OwnStop(100.33)),
    ];
    let baselines = points
        .iter()
        .map(|&(task, t0, kind)| {
            let (inputs, stops) = baseline_inputs(&tasks[task], t0, kind, cfg.search.t_wc);
            let now_ns = s_to_ns(t0);
            let cmd = run_fresh(&model, &cfg, &inputs, now_ns, &stops);
            // The unmutated baselines must pass: else the properties
            // below would test nothing. A stopping robot is answered with
            // the stop it executes (contract v3), the others continue.
            let want = match kind {
                OwnStop(_) | Commanded(..) => (Action::Stop, Reason::RobotStopping),
                Law(_) => (Action::Continue, Reason::Clear),
            };
            assert_eq!(
                cmd.action, want.0 as u32,
                "baseline task {task} t0 {t0}: {cmd:?}"
            );
            assert!(
                cmd.reason == want.1 as u32 || cmd.reason == Reason::RobotAtRest as u32,
                "baseline task {task} t0 {t0}: {cmd:?}"
            );
            Baseline {
                now_ns,
                inputs,
                stops,
                cmd,
            }
        })
        .collect();
    Fixture {
        model,
        cfg,
        tasks,
        baselines,
    }
});

// ---------------------------------------------------------------------------
// Checks common to every case

pub fn reason_name(r: u32) -> &'static str {
    Reason::ALL
        .iter()
        .find(|x| **x as u32 == r)
        .map_or("unknown reason", |x| x.name())
}

pub fn is_input_reason(r: u32) -> bool {
    [
        Reason::StaleInput,
        Reason::InvalidInput,
        Reason::OutOfOrder,
        Reason::WrongVersion,
        Reason::UnknownPath,
    ]
    .iter()
    .any(|x| *x as u32 == r)
}

/// Necessary conditions for accepting an input set, written from the
/// message documentation and the settings (independent of
/// `validate_inputs`): `Err` names the first one violated.
pub fn acceptable(
    fx: &Fixture,
    inp: &CheckInputs<'_>,
    before: &CheckWorkspace,
) -> Result<(), String> {
    let (cfg, l) = (&fx.cfg, &fx.model.limits);
    let (Some(r), Some(p), Some(h)) = (inp.robot, inp.path, inp.human) else {
        return Err("a message is missing".into());
    };
    let now = ns_to_s(inp.now_ns);
    let age_ok = |stamp: u64, max_age: f64| {
        let t = ns_to_s(stamp);
        t <= now + cfg.max_future && now - t <= max_age
    };
    if r.version != CONTRACT_VERSION
        || p.version != CONTRACT_VERSION
        || h.version != CONTRACT_VERSION
    {
        return Err("contract version".into());
    }
    if RobotMode::from_u32(r.mode).is_none() {
        return Err(format!("robot mode {}", r.mode));
    }
    if r.path_id != p.id {
        return Err("path id".into());
    }
    let rates = [r.gamma, r.gamma_dot, r.gamma_ddot];
    if r.q
        .iter()
        .chain(&r.qd)
        .chain(&rates)
        .any(|x| !x.is_finite())
    {
        return Err("robot state not finite".into());
    }
    if r.dof as usize != fx.model.dof || p.path.dof as usize != fx.model.dof {
        return Err(format!("dof {} / path dof {}", r.dof, p.path.dof));
    }
    if r.q[DOF..].iter().chain(&r.qd[DOF..]).any(|x| *x != 0.0) {
        return Err("robot joints beyond its dof not zero".into());
    }
    for i in 0..DOF {
        let tol = cfg.limit_tolerance;
        if !(r.q[i] >= l.q_min[i] - tol && r.q[i] <= l.q_max[i] + tol) {
            return Err(format!("q[{i}] = {} beyond its limits", r.q[i]));
        }
        if !(r.qd[i].abs() <= l.qd_max[i] + tol) {
            return Err(format!("qd[{i}] = {} beyond its limit", r.qd[i]));
        }
    }
    if !(r.gamma >= -GAMMA_ROUNDING
        && r.gamma <= 1.0 + GAMMA_ROUNDING
        && r.gamma_dot >= -cfg.rate_tolerance)
    {
        return Err("gamma or gamma_dot out of range".into());
    }
    // Sequence numbers start at 1.
    if r.seq == 0 || h.seq == 0 {
        return Err("sequence number 0".into());
    }
    // Ordering: a stamp older than the last accepted one is a reordering;
    // a sequence number below the last accepted one is a reordering or a
    // replay unless the stamp is newer (a publisher restarted: a new
    // session).
    let back = |last: Option<u64>, last_stamp: u64, seq: u64, stamp: u64| {
        last.is_some()
            && (stamp < last_stamp || (last.is_some_and(|l| seq < l) && stamp <= last_stamp))
    };
    if back(
        before.last_robot_seq,
        before.last_robot_stamp,
        r.seq,
        r.stamp_ns,
    ) || back(
        before.last_human_seq,
        before.last_human_stamp,
        h.seq,
        h.stamp_ns,
    ) {
        return Err("stamp or sequence number went back".into());
    }
    if !age_ok(r.stamp_ns, cfg.max_robot_age) || !age_ok(h.stamp_ns, cfg.max_human_age) {
        return Err("stale or future stamp".into());
    }
    if let Err(e) = p.path.validate() {
        return Err(format!("path: {e}"));
    }
    if let Err(e) = p.timing.validate() {
        return Err(format!("timing law: {e}"));
    }
    let n = p.path.n_segments as usize;
    if !(1..=MAX_PATH_SEGMENTS).contains(&n) || p.path.breaks[0] != 0.0 || p.path.breaks[n] != 1.0 {
        return Err("path breaks".into());
    }
    let on = p.path.eval(r.gamma);
    if (0..DOF).any(|i| !((on.q[i] - r.q[i]).abs() <= cfg.path_tolerance)) {
        return Err("robot off its path".into());
    }
    // The robot state is what it claims (oracle's numbers: only a clear
    // "no" counts here).
    let last = before
        .last_robot_seq
        .map(|_| (before.last_robot_stamp, before.last_robot_q));
    if continuous(fx, r, last) == Tri::No {
        return Err("joints jumped since the last accepted state".into());
    }
    if expectation(cfg, r, p, &before.stops) == Tri::No {
        return Err(format!(
            "gamma, gamma_dot (or qd at rest) not what mode {} expects",
            r.mode
        ));
    }
    if speed_on_path(cfg, r, &p.path) == Tri::No {
        return Err("qd is not the path speed".into());
    }
    if h.count as usize > MAX_HUMAN_CAPSULES {
        return Err(format!("human count {}", h.count));
    }
    for (k, c) in h.capsules[..h.count as usize].iter().enumerate() {
        let coords_ok =
            c.a.iter()
                .chain(&c.b)
                .all(|x| x.is_finite() && x.abs() <= cfg.max_coordinate);
        if !(coords_ok && (0.0..=cfg.max_human_radius).contains(&c.radius)) {
            return Err(format!("human capsule {k}"));
        }
    }
    Ok(())
}

/// Run one check on `inp` with `ws` and verify what holds for every input:
/// the command is consistent with an independent call of `validate_inputs`
/// (stop with the error's reason, or a command of the check proper), the
/// workspace keeps its sequence numbers on a rejection, an accepted input
/// set meets [`acceptable`], and an accepted command holds finite numbers.
pub fn run_checked(
    fx: &Fixture,
    ws: &mut CheckWorkspace,
    inp: &CheckInputs<'_>,
) -> Result<(SafetyCommand, CheckReport), TestCaseError> {
    let before = ws.clone();
    // The check refuses, besides, a path message whose motion leaves the
    // joint range or speed limits (contract §10, rule 10b).
    let validated = validate_inputs(&fx.model, &fx.cfg, inp, &ws.history()).and_then(|v| {
        match path_limit_violation(&fx.model, &v.path.path, &v.path.timing) {
            Some(e) => Err(InputError::BeyondLimit(e)),
            None => Ok(v),
        }
    });
    let cmd = check(&fx.model, &fx.cfg, ws, inp);
    let report = ws.report;
    let outcome = match &validated {
        // Variants with fields by name only: `BadPath(SegmentCount)`.
        Err(e) => match format!("{e:?}").split_once(" {") {
            Some((head, _)) => format!("{head})"),
            None => format!("{e:?}"),
        },
        Ok(_) => format!("accepted: {}", reason_name(cmd.reason)),
    };
    count(outcome);
    prop_assert_eq!(cmd.version, CONTRACT_VERSION);
    prop_assert_eq!(cmd.seq, before.command_seq + 1);
    prop_assert_eq!(cmd.stamp_ns, inp.now_ns);
    prop_assert_eq!(cmd.state_seq, inp.robot.map_or(0, |r| r.seq));
    prop_assert_eq!(cmd.human_seq, inp.human.map_or(0, |h| h.seq));
    prop_assert!(cmd.action == Action::Continue as u32 || cmd.action == Action::Stop as u32);
    match validated {
        Err(e) => {
            prop_assert_eq!(
                cmd.action,
                Action::Stop as u32,
                "rejected ({:?}) but {:?}",
                e,
                cmd
            );
            prop_assert_eq!(cmd.reason, e.reason() as u32, "{:?}", e);
            prop_assert!(is_input_reason(cmd.reason));
            prop_assert_eq!(cmd.plan_valid, 0);
            prop_assert_eq!(report.input_error, Some(e));
            prop_assert_eq!(ws.last_robot_stamp, before.last_robot_stamp);
            prop_assert_eq!(ws.last_human_stamp, before.last_human_stamp);
            prop_assert_eq!(ws.last_robot_seq, before.last_robot_seq);
            prop_assert_eq!(ws.last_human_seq, before.last_human_seq);
            prop_assert_eq!(ws.last_robot_q, before.last_robot_q);
            prop_assert_eq!(ws.stops, before.stops);
            // Nothing computed: no clearance claimed (not "no human").
            prop_assert!(cmd.min_clearance.is_nan(), "{:?}", cmd);
            prop_assert_eq!(ws.sessions, before.sessions);
            prop_assert_eq!(ws.t_prev.to_bits(), before.t_prev.to_bits());
            // The error is typed and says which input.
            prop_assert!(!e.to_string().is_empty());
        }
        Ok(v) => {
            if let Err(why) = acceptable(fx, inp, &before) {
                return Err(TestCaseError::fail(format!(
                    "validate_inputs accepted an input set that breaks a documented rule: {why}"
                )));
            }
            prop_assert!(report.input_error.is_none());
            prop_assert_eq!(ws.last_robot_seq, Some(v.robot.seq));
            prop_assert_eq!(ws.last_human_seq, Some(v.human.seq));
            prop_assert_eq!(ws.last_robot_q, v.robot.q);
            prop_assert_eq!(cmd.path_id, v.path.id);
            prop_assert_eq!(cmd.plan_valid, 1);
            let r = cmd.reason;
            let ok_reason = [
                Reason::Clear,
                Reason::Danger,
                Reason::RobotAtRest,
                Reason::NoVerifiedStop,
                Reason::DangerAtRest,
                Reason::RobotStopping,
            ]
            .iter()
            .any(|x| *x as u32 == r);
            prop_assert!(ok_reason, "reason {} after accepted inputs", r);
            // Continue only clear (a stop verified in this check) or at rest.
            prop_assert_eq!(
                cmd.action == Action::Continue as u32,
                r == Reason::Clear as u32 || r == Reason::RobotAtRest as u32,
                "{:?}",
                cmd
            );
            if r == Reason::Clear as u32 {
                prop_assert_eq!(cmd.flags, 0, "a continue's plan is verified: {:?}", cmd);
            }
            check_accepted_numbers(fx, &cmd)?;
        }
    }
    Ok((cmd, report))
}

/// An accepted command carries finite numbers: a NaN radius or clearance
/// would silently compare as "no danger".
pub fn check_accepted_numbers(fx: &Fixture, cmd: &SafetyCommand) -> Result<(), TestCaseError> {
    let p = &cmd.plan;
    let plan = [p.t_star, p.gamma, p.gamma_dot, p.gamma_ddot, p.t_s];
    prop_assert!(
        plan.iter().all(|x| x.is_finite()),
        "plan not finite: {:?}",
        cmd
    );
    prop_assert!(
        p.t_s > 0.0 && p.t_s <= fx.cfg.search.t_wc,
        "stop time {} outside (0, t_wc]",
        p.t_s
    );
    prop_assert_eq!(cmd.num_radii as usize, fx.model.ssl.len());
    prop_assert!(cmd.radii[fx.model.ssl.len()..].iter().all(|r| *r == 0.0));
    for (k, r) in cmd.radii.iter().enumerate().take(fx.model.ssl.len()) {
        prop_assert!(
            r.is_finite() && *r >= fx.model.ssl[k].radius,
            "radius {} = {} not finite or below the capsule radius: {:?}",
            k,
            r,
            cmd
        );
    }
    prop_assert!(!cmd.min_clearance.is_nan(), "{:?}", cmd);
    Ok(())
}

// ---------------------------------------------------------------------------
// (a) raw bytes read as messages

/// Reads the fields of a `#[repr(C)]` message in declaration order from
/// bytes (native endianness): with no implicit padding this is exactly the
/// message whose memory holds these bytes, without `unsafe`.
pub struct Reader<'a> {
    pub bytes: &'a [u8],
    pub at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }
    pub fn take<const N: usize>(&mut self) -> [u8; N] {
        let b = self.bytes[self.at..self.at + N].try_into().unwrap();
        self.at += N;
        b
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_ne_bytes(self.take())
    }
    pub fn u64(&mut self) -> u64 {
        u64::from_ne_bytes(self.take())
    }
    pub fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    pub fn f64s<const N: usize>(&mut self) -> [f64; N] {
        core::array::from_fn(|_| self.f64())
    }
}

/// Writes fields in declaration order (the inverse of [`Reader`]).
#[derive(Default)]
pub struct Writer(Vec<u8>);

impl Writer {
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_ne_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_ne_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.u64(x.to_bits());
        }
    }
}

pub fn robot_from_bytes(b: &[u8]) -> RobotState {
    let mut r = Reader::new(b);
    let sut = RobotState {
        version: r.u32(),
        mode: r.u32(),
        dof: r.u32(),
        reserved: r.u32(),
        seq: r.u64(),
        stamp_ns: r.u64(),
        path_id: r.u64(),
        q: r.f64s(),
        qd: r.f64s(),
        gamma: r.f64(),
        gamma_dot: r.f64(),
        gamma_ddot: r.f64(),
    };
    assert_eq!(r.at, size_of::<RobotState>(), "RobotState has padding");
    sut
}

pub fn robot_to_bytes(m: &RobotState) -> Vec<u8> {
    let mut w = Writer::default();
    w.u32(m.version);
    w.u32(m.mode);
    w.u32(m.dof);
    w.u32(m.reserved);
    w.u64(m.seq);
    w.u64(m.stamp_ns);
    w.u64(m.path_id);
    w.f64s(&m.q);
    w.f64s(&m.qd);
    w.f64s(&[m.gamma, m.gamma_dot, m.gamma_ddot]);
    w.0
}

pub fn path_from_bytes(b: &[u8]) -> PathMessage {
    let mut r = Reader::new(b);
    let sut = PathMessage {
        version: r.u32(),
        reserved: r.u32(),
        id: r.u64(),
        stamp_ns: r.u64(),
        path: JointPath {
            n_segments: r.u32(),
            dof: r.u32(),
            breaks: r.f64s(),
            coeffs: core::array::from_fn(|_| core::array::from_fn(|_| r.f64s())),
        },
        timing: TimingLaw {
            n_segments: r.u32(),
            reserved: r.u32(),
            breaks: r.f64s(),
            coeffs: core::array::from_fn(|_| r.f64s()),
        },
    };
    assert_eq!(r.at, size_of::<PathMessage>(), "PathMessage has padding");
    sut
}

pub fn path_to_bytes(m: &PathMessage) -> Vec<u8> {
    let mut w = Writer::default();
    w.u32(m.version);
    w.u32(m.reserved);
    w.u64(m.id);
    w.u64(m.stamp_ns);
    w.u32(m.path.n_segments);
    w.u32(m.path.dof);
    w.f64s(&m.path.breaks);
    for seg in &m.path.coeffs {
        for joint in seg {
            w.f64s(joint);
        }
    }
    w.u32(m.timing.n_segments);
    w.u32(m.timing.reserved);
    w.f64s(&m.timing.breaks);
    for seg in &m.timing.coeffs {
        w.f64s(seg);
    }
    w.0
}

pub fn human_from_bytes(b: &[u8]) -> HumanState {
    let mut r = Reader::new(b);
    let sut = HumanState {
        version: r.u32(),
        count: r.u32(),
        seq: r.u64(),
        stamp_ns: r.u64(),
        capsules: core::array::from_fn(|_| Capsule {
            a: r.f64s(),
            b: r.f64s(),
            radius: r.f64(),
        }),
    };
    assert_eq!(r.at, size_of::<HumanState>(), "HumanState has padding");
    sut
}

pub fn human_to_bytes(m: &HumanState) -> Vec<u8> {
    let mut w = Writer::default();
    w.u32(m.version);
    w.u32(m.count);
    w.u64(m.seq);
    w.u64(m.stamp_ns);
    for c in &m.capsules {
        w.f64s(&c.a);
        w.f64s(&c.b);
        w.f64s(&[c.radius]);
    }
    w.0
}

/// Which messages are random bytes.
#[derive(Debug, Clone, Copy)]
pub enum RawTarget {
    Robot,
    Path,
    Human,
    All,
}

/// A raw-bytes case: random bytes for some messages (the others from a
/// valid baseline), optionally with the header fields pinned to valid
/// values so that the checks behind them are reached.
#[derive(Debug, Clone)]
pub struct RawCase {
    pub baseline: usize,
    pub target: RawTarget,
    pub pin_headers: bool,
    pub now_offset_ns: i64,
    pub robot: Vec<u8>,
    pub path: Vec<u8>,
    pub human: Vec<u8>,
}

pub fn bytes(n: usize) -> impl Strategy<Value = Vec<u8>> {
    // u64 words: 8x fewer value trees than bytes.
    proptest::collection::vec(any::<u64>(), n.div_ceil(8)).prop_map(move |w| {
        let mut b: Vec<u8> = w.iter().flat_map(|x| x.to_ne_bytes()).collect();
        b.truncate(n);
        b
    })
}

pub fn raw_case() -> impl Strategy<Value = RawCase> {
    (
        0..FIXTURE.baselines.len(),
        prop_oneof![
            Just(RawTarget::Robot),
            Just(RawTarget::Path),
            Just(RawTarget::Human),
            Just(RawTarget::All)
        ],
        any::<bool>(),
        prop_oneof![3 => Just(0i64), 1 => any::<i64>(), 1 => -100_000_000i64..100_000_000],
        bytes(size_of::<RobotState>()),
        bytes(size_of::<PathMessage>()),
        bytes(size_of::<HumanState>()),
    )
        .prop_map(
            |(baseline, target, pin_headers, now_offset_ns, robot, path, human)| RawCase {
                baseline,
                target,
                pin_headers,
                now_offset_ns,
                robot,
                path,
                human,
            },
        )
}

pub fn check_raw(case: &RawCase) -> Result<(), TestCaseError> {
    let fx = &*FIXTURE;
    let b = &fx.baselines[case.baseline];
    let mut s = b.inputs;
    let (r, p, h) = match case.target {
        RawTarget::Robot => (true, false, false),
        RawTarget::Path => (false, true, false),
        RawTarget::Human => (false, false, true),
        RawTarget::All => (true, true, true),
    };
    if r {
        s.robot = robot_from_bytes(&case.robot);
    }
    if p {
        s.path = path_from_bytes(&case.path);
    }
    if h {
        s.human = human_from_bytes(&case.human);
    }
    if case.pin_headers {
        let base = &b.inputs;
        s.robot.version = CONTRACT_VERSION;
        s.robot.mode %= 3;
        s.robot.stamp_ns = base.robot.stamp_ns;
        s.path.version = CONTRACT_VERSION;
        s.path.id = s.robot.path_id;
        s.path.path.n_segments = s.path.path.n_segments % MAX_PATH_SEGMENTS as u32 + 1;
        s.path.timing.n_segments = s.path.timing.n_segments % MAX_TIMING_SEGMENTS as u32 + 1;
        s.human.version = CONTRACT_VERSION;
        s.human.count %= MAX_HUMAN_CAPSULES as u32 + 1;
        s.human.stamp_ns = base.human.stamp_ns;
    }
    let now_ns = b.now_ns.wrapping_add_signed(case.now_offset_ns);
    let mut ws = CheckWorkspace::new(&fx.cfg);
    run_checked(fx, &mut ws, &inputs_of(&s, now_ns))?;
    Ok(())
}

// ---------------------------------------------------------------------------
// (b) one field of a valid input set set to a hostile value

/// A field of the inputs of a check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Field {
    Now,
    RobotVersion,
    RobotMode,
    RobotSeq,
    RobotStamp,
    RobotPathId,
    RobotQ(usize),
    RobotQd(usize),
    RobotGamma,
    RobotGammaDot,
    RobotGammaDdot,
    RobotDof,
    PathVersion,
    PathReserved,
    PathId,
    PathStamp,
    PathSegments,
    PathDof,
    PathBreak(usize),
    PathCoeff(usize, usize, usize),
    LawSegments,
    LawPadding,
    LawBreak(usize),
    LawCoeff(usize, usize),
    HumanVersion,
    HumanCount,
    HumanSeq,
    HumanStamp,
    CapsuleA(usize, usize),
    CapsuleB(usize, usize),
    CapsuleRadius(usize),
}

pub fn field() -> impl Strategy<Value = Field> {
    use Field::*;
    let scalar = prop::sample::select(vec![
        Now,
        RobotVersion,
        RobotMode,
        RobotSeq,
        RobotStamp,
        RobotPathId,
        RobotGamma,
        RobotGammaDot,
        RobotGammaDdot,
        RobotDof,
        PathVersion,
        PathReserved,
        PathId,
        PathStamp,
        PathSegments,
        PathDof,
        LawSegments,
        LawPadding,
        HumanVersion,
        HumanCount,
        HumanSeq,
        HumanStamp,
    ]);
    prop_oneof![
        6 => scalar.boxed(),
        2 => prop_oneof![6 => 0..DOF, 1 => 0..MAX_DOF].prop_map(RobotQ).boxed(),
        1 => prop_oneof![6 => 0..DOF, 1 => 0..MAX_DOF].prop_map(RobotQd).boxed(),
        1 => (0..=MAX_PATH_SEGMENTS).prop_map(PathBreak).boxed(),
        // Bias towards the segments in use (5 of 16).
        2 => (prop_oneof![3 => 0..6usize, 1 => 0..MAX_PATH_SEGMENTS], prop_oneof![6 => 0..DOF, 1 => 0..MAX_DOF], 0..POLY_COEFFS)
            .prop_map(|(k, j, c)| PathCoeff(k, j, c))
            .boxed(),
        1 => (0..=MAX_TIMING_SEGMENTS).prop_map(LawBreak).boxed(),
        1 => (prop_oneof![3 => 0..4usize, 1 => 0..MAX_TIMING_SEGMENTS], 0..POLY_COEFFS)
            .prop_map(|(k, c)| LawCoeff(k, c))
            .boxed(),
        1 => (prop_oneof![3 => 0..7usize, 1 => 0..MAX_HUMAN_CAPSULES], 0..3usize)
            .prop_map(|(k, c)| CapsuleA(k, c))
            .boxed(),
        1 => (prop_oneof![3 => 0..7usize, 1 => 0..MAX_HUMAN_CAPSULES], 0..3usize)
            .prop_map(|(k, c)| CapsuleB(k, c))
            .boxed(),
        1 => prop_oneof![3 => 0..7usize, 1 => 0..MAX_HUMAN_CAPSULES]
            .prop_map(CapsuleRadius)
            .boxed(),
    ]
}

/// A hostile floating-point value, relative to the value it replaces.
#[derive(Debug, Clone, Copy)]
pub enum HostileF64 {
    Special(f64),
    Offset(f64),
    Scale(f64),
    Ulps(i64),
    Bits(u64),
}

pub const SPECIAL_F64: [f64; 20] = [
    f64::NAN,
    -f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    5e-324,
    0.0,
    -0.0,
    1e308,
    -1e308,
    1.0,
    -1.0,
    1e-9,
    -1e-9,
    1e9,
    2.0,
    100.0,
];

pub fn hostile_f64() -> impl Strategy<Value = HostileF64> {
    prop_oneof![
        4 => prop::sample::select(SPECIAL_F64.to_vec()).prop_map(HostileF64::Special),
        1 => Just(HostileF64::Bits(0x7ff8_0000_0000_0001)), // NaN with a payload
        4 => (any::<bool>(), -15i32..=3)
            .prop_map(|(neg, e)| HostileF64::Offset(if neg { -1.0 } else { 1.0 } * 10f64.powi(e))),
        1 => prop::sample::select(vec![-1.0, 0.0, 0.5, 2.0, 1.0 + 1e-9, 1e3, 1e300])
            .prop_map(HostileF64::Scale),
        1 => (-4i64..=4).prop_map(HostileF64::Ulps),
        1 => any::<u64>().prop_map(HostileF64::Bits),
        1 => any::<f64>().prop_map(HostileF64::Special),
    ]
}

pub fn resolve_f64(h: HostileF64, base: f64) -> f64 {
    match h {
        HostileF64::Special(v) => v,
        HostileF64::Offset(d) => base + d,
        HostileF64::Scale(s) => base * s,
        HostileF64::Ulps(n) => f64::from_bits(base.to_bits().wrapping_add_signed(n)),
        HostileF64::Bits(b) => f64::from_bits(b),
    }
}

/// A hostile integer value, relative to the value it replaces.
#[derive(Debug, Clone, Copy)]
pub enum HostileInt {
    Special(u64),
    Delta(i64),
    Any(u64),
}

pub const SPECIAL_INT: [u64; 16] = [
    0,
    1,
    2,
    3,
    4,
    16,
    17,
    u32::MAX as u64 - 1,
    u32::MAX as u64,
    1 << 31,
    1 << 32,
    1 << 63,
    i64::MAX as u64,
    u64::MAX - 1,
    u64::MAX,
    u64::MAX / 1_000_000_000,
];

pub fn hostile_int() -> impl Strategy<Value = HostileInt> {
    // Stamp deltas around the limits: max_future 1 ms, max_robot_age 5 ms,
    // max_human_age 50 ms.
    let around = prop::sample::select(vec![
        1i64,
        999_999,
        1_000_000,
        1_000_001,
        4_999_999,
        5_000_000,
        5_000_001,
        49_999_999,
        50_000_000,
        50_000_001,
        1_000_000_000,
    ]);
    prop_oneof![
        3 => prop::sample::select(SPECIAL_INT.to_vec()).prop_map(HostileInt::Special),
        3 => (-3i64..=3).prop_map(HostileInt::Delta),
        3 => (around, any::<bool>()).prop_map(|(d, neg)| HostileInt::Delta(if neg { -d } else { d })),
        1 => (-100_000_000i64..100_000_000).prop_map(HostileInt::Delta),
        1 => any::<u64>().prop_map(HostileInt::Any),
    ]
}

pub fn resolve_u64(h: HostileInt, base: u64) -> u64 {
    match h {
        HostileInt::Special(v) | HostileInt::Any(v) => v,
        HostileInt::Delta(d) => base.wrapping_add_signed(d),
    }
}

pub fn resolve_u32(h: HostileInt, base: u32) -> u32 {
    match h {
        HostileInt::Special(v) | HostileInt::Any(v) => v.min(u64::from(u32::MAX)) as u32,
        HostileInt::Delta(d) => (i64::from(base).wrapping_add(d)) as u32,
    }
}

/// One mutation: a field and a hostile value for it (the kind that fits).
#[derive(Debug, Clone, Copy)]
pub struct Mutation {
    pub field: Field,
    pub float: HostileF64,
    pub int: HostileInt,
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    (field(), hostile_f64(), hostile_int()).prop_map(|(field, float, int)| Mutation {
        field,
        float,
        int,
    })
}

pub fn apply(m: &Mutation, s: &mut ScenarioInputs, now_ns: &mut u64) {
    use Field::*;
    let f = |x: &mut f64| *x = resolve_f64(m.float, *x);
    let u = |x: &mut u64| *x = resolve_u64(m.int, *x);
    let w = |x: &mut u32| *x = resolve_u32(m.int, *x);
    let (r, p, h) = (&mut s.robot, &mut s.path, &mut s.human);
    match m.field {
        Now => u(now_ns),
        RobotVersion => w(&mut r.version),
        RobotMode => w(&mut r.mode),
        RobotSeq => u(&mut r.seq),
        RobotStamp => u(&mut r.stamp_ns),
        RobotPathId => u(&mut r.path_id),
        RobotQ(i) => f(&mut r.q[i]),
        RobotQd(i) => f(&mut r.qd[i]),
        RobotGamma => f(&mut r.gamma),
        RobotGammaDot => f(&mut r.gamma_dot),
        RobotGammaDdot => f(&mut r.gamma_ddot),
        RobotDof => w(&mut r.dof),
        PathVersion => w(&mut p.version),
        PathReserved => w(&mut p.reserved),
        PathId => u(&mut p.id),
        PathStamp => u(&mut p.stamp_ns),
        PathSegments => w(&mut p.path.n_segments),
        PathDof => w(&mut p.path.dof),
        PathBreak(k) => f(&mut p.path.breaks[k]),
        PathCoeff(k, j, c) => f(&mut p.path.coeffs[k][j][c]),
        LawSegments => w(&mut p.timing.n_segments),
        LawPadding => w(&mut p.timing.reserved),
        LawBreak(k) => f(&mut p.timing.breaks[k]),
        LawCoeff(k, c) => f(&mut p.timing.coeffs[k][c]),
        HumanVersion => w(&mut h.version),
        HumanCount => w(&mut h.count),
        HumanSeq => u(&mut h.seq),
        HumanStamp => u(&mut h.stamp_ns),
        CapsuleA(k, c) => f(&mut h.capsules[k].a[c]),
        CapsuleB(k, c) => f(&mut h.capsules[k].b[c]),
        CapsuleRadius(k) => f(&mut h.capsules[k].radius),
    }
}

/// What the documented rules say about a mutated input set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Expect {
    /// The field is not read (unused slot, padding): the same command as
    /// the unmutated baseline.
    Same,
    /// Acceptable: passes validation.
    Pass,
    /// A stop with this reason.
    Reject(Reason),
    /// Either a stop with this reason or acceptable (the oracle does not
    /// model the whole geometry, e.g. whether a new coefficient keeps the
    /// robot on its path).
    RejectOrPass(Reason),
    /// A stop with one of these reasons.
    OneOf(Reason, Reason),
}

/// The age rule: `Some(reason)` if a sample stamped `stamp` is rejected at
/// `now`.
pub fn age_verdict(now_ns: u64, stamp: u64, max_age: f64, max_future: f64) -> Option<Reason> {
    let (now, t) = (ns_to_s(now_ns), ns_to_s(stamp));
    if t > now + max_future {
        Some(Reason::InvalidInput)
    } else if now - t > max_age {
        Some(Reason::StaleInput)
    } else {
        None
    }
}

pub fn on_path(r: &RobotState, path: &JointPath, tol: f64) -> bool {
    let p = path.eval(r.gamma);
    (0..DOF).all(|i| (p.q[i] - r.q[i]).abs() <= tol)
}

// ---------------------------------------------------------------------------
// The oracle's reading of "the robot state is what it claims"

/// A verdict of the oracle's own numbers: within the tolerance, outside
/// it, or too close to it to call (its numbers are not the validator's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tri {
    Yes,
    No,
    Unsure,
}

impl Tri {
    pub fn and(self, other: Tri) -> Tri {
        match (self, other) {
            (Tri::No, _) | (_, Tri::No) => Tri::No,
            (Tri::Yes, Tri::Yes) => Tri::Yes,
            _ => Tri::Unsure,
        }
    }
    pub fn all(it: impl IntoIterator<Item = Tri>) -> Tri {
        it.into_iter().fold(Tri::Yes, Tri::and)
    }
    /// Yes if one is, no if all are not.
    pub fn any(it: impl IntoIterator<Item = Tri>) -> Tri {
        it.into_iter().fold(Tri::No, |a, b| match (a, b) {
            (Tri::Yes, _) | (_, Tri::Yes) => Tri::Yes,
            (Tri::No, Tri::No) => Tri::No,
            _ => Tri::Unsure,
        })
    }
}

/// `|residual| ≤ tol`, unsure within 1e-4 of the tolerance (plus 1e-12).
pub fn within(residual: f64, tol: f64) -> Tri {
    let slack = 1e-4 * tol + 1e-12;
    if !(residual.abs() <= tol + slack) {
        Tri::No
    } else if residual.abs() <= tol - slack {
        Tri::Yes
    } else {
        Tri::Unsure
    }
}

/// `γ` and `γ̇` at the expected point `e` (gamma, rate and timing
/// tolerances).
pub fn at_point(cfg: &ServiceConfig, r: &RobotState, e: &TimingPoint) -> Tri {
    let dt = cfg.timing_tolerance;
    within(
        r.gamma - e.gamma,
        cfg.gamma_tolerance + e.gamma_dot.abs() * dt,
    )
    .and(within(
        r.gamma_dot - e.gamma_dot,
        cfg.rate_tolerance + e.gamma_ddot.abs() * dt,
    ))
}

/// The controller's own stop engaged at `t_e`, at `t_s`.
pub fn own_stop_at(law: &TimingLaw, t_e: f64, t_s: f64, t_wc: f64) -> TimingPoint {
    ControllerCore::stop_point(&ControllerCore::own_stop_plan(law, t_e, t_wc), t_s)
}

/// Regula falsi (Illinois) for the root of `f` in `[a, b]`, `f(a) = fa`
/// and `f(b) = fb` of opposite signs: the end with the smaller residual.
pub fn regula_falsi(
    f: &dyn Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
) -> f64 {
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        if !(c > a && c < b) {
            break;
        }
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if (fc < 0.0) == (fa < 0.0) {
            (a, fa) = (c, fc);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (b, fb) = (c, fc);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    if f(a).abs() <= f(b).abs() { a } else { b }
}

/// The candidate points at `t_s` of the own stops engaged at `t_e ∈ [t_s
/// − t_wc, t_s]`: the two ends of the interval, and every engagement time
/// that puts `γ` where the state says (the residual need not be monotone
/// in `t_e`): a scan of 256 steps, each sign change refined by regula
/// falsi, and near each sampled extremum of the residual a ternary search
/// for that extremum, and the roots on both sides if it crosses zero.
pub fn own_stop_candidates(law: &TimingLaw, t_s: f64, t_wc: f64, gamma: f64) -> Vec<TimingPoint> {
    const N: usize = 256;
    let te: Vec<f64> = (0..=N)
        .map(|k| match k {
            0 => t_s - t_wc,
            N => t_s,
            _ => t_s - t_wc + t_wc * k as f64 / N as f64,
        })
        .collect();
    let res = |t: f64| own_stop_at(law, t, t_s, t_wc).gamma - gamma;
    let g: Vec<f64> = te.iter().map(|&t| res(t)).collect();
    let mut at = vec![te[0], te[N]];
    for k in 0..N {
        if g[k] == 0.0 {
            at.push(te[k]);
        } else if g[k + 1] != 0.0 && (g[k] < 0.0) != (g[k + 1] < 0.0) {
            at.push(regula_falsi(&res, te[k], te[k + 1], g[k], g[k + 1]));
        }
        if k >= 1 && (g[k] - g[k - 1]) * (g[k + 1] - g[k]) < 0.0 && g[k].abs() < g[k - 1].abs() {
            // The extremum itself (towards zero), not a root.
            let (mut a, mut b, sign) = (te[k - 1], te[k + 1], g[k].signum());
            for _ in 0..100 {
                let (c, d) = (a + (b - a) / 3.0, b - (b - a) / 3.0);
                if sign * res(c) < sign * res(d) {
                    b = d;
                } else {
                    a = c;
                }
            }
            let m = 0.5 * (a + b);
            at.push(m);
            let gm = res(m);
            if gm != 0.0 && (gm < 0.0) != (g[k] < 0.0) {
                at.push(regula_falsi(&res, te[k - 1], m, g[k - 1], gm));
                at.push(regula_falsi(&res, m, te[k + 1], gm, g[k + 1]));
            }
        }
    }
    let mut out: Vec<TimingPoint> = at.iter().map(|&t| own_stop_at(law, t, t_s, t_wc)).collect();
    // A flat stretch (the law at rest) gives many equal candidates.
    out.dedup_by(|x, y| x == y);
    out
}

/// The mode's rule for `γ`, `γ̇` (and at rest `q̇`): following, on the law
/// at the stamp; stopping, on a plan commanded for the path (engaged at
/// its `t*`) or on the controller's own stop; stopped, at rest where a law
/// that holds says.
pub fn expectation(
    cfg: &ServiceConfig,
    r: &RobotState,
    p: &PathMessage,
    stops: &CommandedStops,
) -> Tri {
    let t_s = ns_to_s(r.stamp_ns);
    let law = &p.timing;
    match RobotMode::from_u32(r.mode) {
        None => Tri::No,
        Some(RobotMode::Following) => at_point(cfg, r, &law.eval(t_s)),
        Some(RobotMode::Stopping) => {
            let commanded = stops
                .for_path(p.id)
                .filter(|plan| t_s >= plan.t_star - cfg.timing_tolerance)
                .map(|plan| at_point(cfg, r, &ControllerCore::stop_point(plan, t_s)));
            let own = own_stop_candidates(law, t_s, cfg.search.t_wc, r.gamma)
                .into_iter()
                .map(|e| at_point(cfg, r, &e))
                .collect::<Vec<_>>();
            Tri::any(commanded.chain(own))
        }
        Some(RobotMode::Stopped) => {
            let e = law.eval(t_s);
            Tri::all(r.qd.iter().map(|v| within(*v, cfg.speed_tolerance)))
                .and(within(r.gamma_dot, cfg.rate_tolerance))
                .and(within(e.gamma_dot, cfg.rate_tolerance))
                .and(at_point(cfg, r, &e))
        }
    }
}

/// `q̇` is the path speed `q′(γ) γ̇`.
pub fn speed_on_path(cfg: &ServiceConfig, r: &RobotState, path: &JointPath) -> Tri {
    let dq = path.eval(r.gamma).dq;
    Tri::all((0..DOF).map(|i| within(r.qd[i] - dq[i] * r.gamma_dot, cfg.speed_tolerance)))
}

/// No joint moved farther than `q̇_max Δt + jump_tolerance` since the last
/// accepted state `(stamp, q)` (a stamp not older: ordering is checked
/// first).
pub fn continuous(fx: &Fixture, r: &RobotState, last: Option<(u64, [f64; MAX_DOF])>) -> Tri {
    let Some((stamp, q)) = last else {
        return Tri::Yes;
    };
    let dt = ns_to_s(r.stamp_ns.saturating_sub(stamp));
    Tri::all((0..DOF).map(|i| {
        within(
            r.q[i] - q[i],
            fx.model.limits.qd_max[i] * dt + fx.cfg.jump_tolerance,
        )
    }))
}

/// What the workspace remembers of the last accepted robot state:
/// `(seq, stamp, q)`.
pub fn last_robot(ws: &CheckWorkspace) -> Option<(u64, u64, [f64; MAX_DOF])> {
    ws.last_robot_seq
        .map(|s| (s, ws.last_robot_stamp, ws.last_robot_q))
}

/// The documented rules for a robot state and it against its path
/// message, in their documented order, for a path message and a human
/// sample that are valid: the verdict, `None` if acceptable.
pub fn robot_rules(
    fx: &Fixture,
    r: &RobotState,
    p: &PathMessage,
    now_ns: u64,
    last: Option<(u64, u64, [f64; MAX_DOF])>,
    stops: &CommandedStops,
) -> Expect {
    let (cfg, lim) = (&fx.cfg, &fx.model.limits);
    let invalid = Expect::Reject(Reason::InvalidInput);
    if r.version != CONTRACT_VERSION {
        return Expect::Reject(Reason::WrongVersion);
    }
    let rates = [r.gamma, r.gamma_dot, r.gamma_ddot];
    if r.mode > 2
        || r.q
            .iter()
            .chain(&r.qd)
            .chain(&rates)
            .any(|x| !x.is_finite())
    {
        return invalid;
    }
    // The arm's joint count, zero beyond it.
    if r.dof as usize != DOF || r.q[DOF..].iter().chain(&r.qd[DOF..]).any(|x| *x != 0.0) {
        return invalid;
    }
    if r.seq == 0 {
        return invalid;
    }
    if went_back(last.map(|(s, t, _)| (s, t)), r.seq, r.stamp_ns) {
        return Expect::Reject(Reason::OutOfOrder);
    }
    if let Some(reason) = age_verdict(now_ns, r.stamp_ns, cfg.max_robot_age, cfg.max_future) {
        return Expect::Reject(reason);
    }
    let tol = cfg.limit_tolerance;
    let limits = (0..DOF).all(|i| {
        r.q[i] >= lim.q_min[i] - tol
            && r.q[i] <= lim.q_max[i] + tol
            && r.qd[i].abs() <= lim.qd_max[i] + tol
    });
    let range = r.gamma >= -GAMMA_ROUNDING
        && r.gamma <= 1.0 + GAMMA_ROUNDING
        && r.gamma_dot >= -cfg.rate_tolerance;
    if !(limits && range) {
        return invalid;
    }
    let jump = continuous(fx, r, last.map(|(_, t, q)| (t, q)));
    if jump == Tri::No {
        return invalid;
    }
    if r.path_id != p.id {
        return if jump == Tri::Yes {
            Expect::Reject(Reason::UnknownPath)
        } else {
            Expect::OneOf(Reason::InvalidInput, Reason::UnknownPath)
        };
    }
    let claims = jump
        .and(if on_path(r, &p.path, cfg.path_tolerance) {
            Tri::Yes
        } else {
            Tri::No
        })
        .and(expectation(cfg, r, p, stops))
        .and(speed_on_path(cfg, r, &p.path));
    match claims {
        Tri::Yes => Expect::Pass,
        Tri::No => invalid,
        Tri::Unsure => Expect::RejectOrPass(Reason::InvalidInput),
    }
}

/// The oracle for one mutation of `base` giving `s` (and `now_ns`).
pub fn expect(
    fx: &Fixture,
    field: Field,
    base: &Baseline,
    s: &ScenarioInputs,
    now_ns: u64,
    before: &CheckWorkspace,
) -> Expect {
    use Expect::*;
    use Field::*;
    let cfg = &fx.cfg;
    let (r, p, h) = (&s.robot, &s.path, &s.human);
    let b = &base.inputs;
    let invalid = Reject(Reason::InvalidInput);
    let last = (before.last_robot_seq, before.last_human_seq);
    let robot = || robot_rules(fx, r, p, now_ns, last_robot(before), &before.stops);
    let age = |stamp, max_age| age_verdict(now_ns, stamp, max_age, cfg.max_future);
    let path_n = b.path.path.n_segments as usize;
    let law_n = b.path.timing.n_segments as usize;
    let count = b.human.count as usize;
    let version = |v: u32| {
        if v == CONTRACT_VERSION {
            Same
        } else {
            Reject(Reason::WrongVersion)
        }
    };
    match field {
        Now => match age(r.stamp_ns, cfg.max_robot_age)
            .or_else(|| age(h.stamp_ns, cfg.max_human_age))
        {
            Some(reason) => Reject(reason),
            None => Pass,
        },
        RobotVersion => version(r.version),
        RobotMode if r.mode == b.robot.mode => Same,
        RobotPathId => {
            if r.path_id == p.id {
                Same
            } else {
                Reject(Reason::UnknownPath)
            }
        }
        // A joint beyond the arm's: zero is the padding, anything else is
        // not this arm's state.
        RobotQ(i) if i >= DOF => {
            if r.q[i] == 0.0 {
                Same
            } else {
                invalid
            }
        }
        RobotQd(i) if i >= DOF => {
            if r.qd[i] == 0.0 {
                Same
            } else {
                invalid
            }
        }
        RobotDof if r.dof == b.robot.dof => Same,
        RobotDof => invalid,
        PathDof if p.path.dof == b.path.path.dof => Same,
        PathDof => invalid,
        RobotMode | RobotSeq | RobotStamp | RobotQ(_) | RobotQd(_) | RobotGamma | RobotGammaDot
        | RobotGammaDdot => robot(),
        PathVersion => version(p.version),
        PathReserved | LawPadding => Same,
        PathId => {
            if p.id == r.path_id {
                Same
            } else {
                Reject(Reason::UnknownPath)
            }
        }
        PathStamp => Pass,
        PathSegments => {
            if p.path.n_segments as usize == path_n {
                Same
            } else {
                invalid
            }
        }
        PathBreak(k) => {
            let v = p.path.breaks[k];
            if k > path_n {
                Same
            } else if v == b.path.path.breaks[k] {
                Pass
            } else if v.is_finite()
                && k != 0
                && k != path_n
                && p.path.breaks[k - 1] < v
                && v < p.path.breaks[k + 1]
            {
                // An interior break moved between its neighbours: the
                // path may still be valid (C² at rest-to-rest waypoints).
                RejectOrPass(Reason::InvalidInput)
            } else {
                invalid
            }
        }
        PathCoeff(k, j, c) => {
            let v = p.path.coeffs[k][j][c];
            if k >= path_n || (j >= DOF && v == 0.0) {
                Same
            } else if j >= DOF || !v.is_finite() {
                // A coefficient of a joint the arm does not have, or NaN.
                invalid
            } else {
                RejectOrPass(Reason::InvalidInput)
            }
        }
        LawSegments => match p.timing.n_segments as usize {
            n if n == law_n => Same,
            n if n == 0 || n > MAX_TIMING_SEGMENTS => invalid,
            _ => RejectOrPass(Reason::InvalidInput),
        },
        LawBreak(k) => {
            let v = p.timing.breaks[k];
            if k > law_n {
                Same
            } else if v.is_finite()
                && (k == 0 || p.timing.breaks[k - 1] < v)
                && (k == law_n || v < p.timing.breaks[k + 1])
            {
                RejectOrPass(Reason::InvalidInput)
            } else {
                invalid
            }
        }
        LawCoeff(k, c) => {
            if k >= law_n {
                Same
            } else if !p.timing.coeffs[k][c].is_finite() {
                invalid
            } else {
                RejectOrPass(Reason::InvalidInput)
            }
        }
        HumanVersion => version(h.version),
        HumanCount => match h.count as usize {
            n if n == count => Same,
            n if n > MAX_HUMAN_CAPSULES => invalid,
            _ => Pass,
        },
        HumanSeq => {
            if h.seq == 0 {
                invalid
            } else if last.1.is_some_and(|l| h.seq < l) {
                Reject(Reason::OutOfOrder)
            } else {
                Pass
            }
        }
        HumanStamp if last.1.is_some() && h.stamp_ns < b.human.stamp_ns => {
            Reject(Reason::OutOfOrder)
        }
        HumanStamp => match age(h.stamp_ns, cfg.max_human_age) {
            Some(reason) => Reject(reason),
            None => Pass,
        },
        CapsuleA(k, c) | CapsuleB(k, c) => {
            let v = if matches!(field, CapsuleA(..)) {
                h.capsules[k].a[c]
            } else {
                h.capsules[k].b[c]
            };
            if k >= count {
                Same
            } else if !v.is_finite() || v.abs() > cfg.max_coordinate {
                invalid
            } else {
                Pass
            }
        }
        CapsuleRadius(k) => {
            let v = h.capsules[k].radius;
            if k >= count {
                Same
            } else if !(0.0..=cfg.max_human_radius).contains(&v) {
                invalid
            } else {
                Pass
            }
        }
    }
}

/// A one-field case: baseline, mutation, and the workspace's last
/// accepted sequence numbers (none, or the baseline's).
#[derive(Debug, Clone, Copy)]
pub struct OneCase {
    pub baseline: usize,
    pub mutation: Mutation,
    pub primed: bool,
}

pub fn one_case() -> impl Strategy<Value = OneCase> {
    (0..FIXTURE.baselines.len(), mutation(), any::<bool>()).prop_map(
        |(baseline, mutation, primed)| OneCase {
            baseline,
            mutation,
            primed,
        },
    )
}

pub fn workspace(fx: &Fixture, b: &Baseline, primed: bool) -> CheckWorkspace {
    let mut ws = CheckWorkspace::new(&fx.cfg);
    ws.stops = b.stops;
    if primed {
        ws.last_robot_seq = Some(b.inputs.robot.seq);
        ws.last_human_seq = Some(b.inputs.human.seq);
        ws.last_robot_stamp = b.inputs.robot.stamp_ns;
        ws.last_robot_q = b.inputs.robot.q;
        ws.last_human_stamp = b.inputs.human.stamp_ns;
    }
    ws
}

pub fn check_one(case: &OneCase) -> Result<(), TestCaseError> {
    let fx = &*FIXTURE;
    let b = &fx.baselines[case.baseline];
    let mut s = b.inputs;
    let mut now_ns = b.now_ns;
    apply(&case.mutation, &mut s, &mut now_ns);
    let mut ws = workspace(fx, b, case.primed);
    let want = expect(fx, case.mutation.field, b, &s, now_ns, &ws);
    let (cmd, report) = run_checked(fx, &mut ws, &inputs_of(&s, now_ns))?;
    let rejected = report.input_error;
    match want {
        Expect::Same => prop_assert_eq!(cmd, b.cmd, "an unread field changed the command"),
        Expect::Pass => prop_assert!(
            rejected.is_none(),
            "acceptable input rejected: {:?}",
            rejected
        ),
        Expect::Reject(reason) => {
            prop_assert_eq!(cmd.action, Action::Stop as u32, "not stopped: {:?}", cmd);
            prop_assert_eq!(
                cmd.reason,
                reason as u32,
                "expected {}, got {:?}",
                reason.name(),
                rejected
            );
        }
        Expect::RejectOrPass(reason) => {
            if let Some(e) = rejected {
                prop_assert_eq!(e.reason(), reason, "{:?}", e);
            }
        }
        Expect::OneOf(a, b) => {
            prop_assert_eq!(cmd.action, Action::Stop as u32, "not stopped: {:?}", cmd);
            prop_assert!(
                cmd.reason == a as u32 || cmd.reason == b as u32,
                "expected {} or {}, got {:?}",
                a.name(),
                b.name(),
                rejected
            );
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// (c) sequences of checks on one workspace

/// Which robot state a check sees.
#[derive(Debug, Clone, Copy)]
pub enum RobotPick {
    /// New sequence number, sampled at the last 1 kHz tick.
    Fresh,
    /// The last one sent again.
    Repeat,
    /// One sent `n + 1` samples ago.
    Older(usize),
    /// New sequence number, stamped beyond `max_robot_age`.
    Stale,
    /// New sequence number, stamped 10 ms in the future.
    Future,
    /// Fresh, with a NaN joint position.
    NotFinite,
    /// The controller restarted: sequence numbers from 1 again, fresh.
    Restart,
    /// Fresh, stopping on the controller's own stop engaged this many ms
    /// before the stamp.
    OwnStop(u32),
    /// None received.
    Missing,
}

/// Which human sample a check sees.
#[derive(Debug, Clone, Copy)]
pub enum HumanPick {
    Fresh,
    Restart,
    Repeat,
    Older(usize),
    Stale,
    Future,
    Missing,
}

/// Which path message a check sees.
#[derive(Debug, Clone, Copy)]
pub enum PathPick {
    /// The one the robot follows.
    Current,
    /// Another id (same content): the robot refers to an unknown path.
    Other,
    /// None received.
    Missing,
}

#[derive(Debug, Clone, Copy)]
pub struct Step {
    pub dt_us: u64,
    pub robot: RobotPick,
    pub path: PathPick,
    pub human: HumanPick,
}

pub fn step() -> impl Strategy<Value = Step> {
    let dt = prop_oneof![
        3 => prop::sample::select(vec![0u64, 1, 200, 999, 1000, 1001, 4999, 5000, 5001, 6000, 50_001]),
        1 => 0u64..100_000,
    ];
    let robot = prop_oneof![
        6 => Just(RobotPick::Fresh),
        2 => Just(RobotPick::Repeat),
        2 => (0usize..4).prop_map(RobotPick::Older),
        1 => Just(RobotPick::Stale),
        1 => Just(RobotPick::Future),
        1 => Just(RobotPick::NotFinite),
        1 => Just(RobotPick::Restart),
        2 => prop::sample::select(vec![0u32, 1, 5, 30, 120, 400, 499]).prop_map(RobotPick::OwnStop),
        1 => Just(RobotPick::Missing),
    ];
    let path = prop_oneof![
        12 => Just(PathPick::Current),
        1 => Just(PathPick::Other),
        1 => Just(PathPick::Missing),
    ];
    let human = prop_oneof![
        6 => Just(HumanPick::Fresh),
        2 => Just(HumanPick::Repeat),
        2 => (0usize..4).prop_map(HumanPick::Older),
        1 => Just(HumanPick::Stale),
        1 => Just(HumanPick::Future),
        1 => Just(HumanPick::Restart),
        1 => Just(HumanPick::Missing),
    ];
    (dt, robot, path, human).prop_map(|(dt_us, robot, path, human)| Step {
        dt_us,
        robot,
        path,
        human,
    })
}

/// The last accepted sample of a channel: sequence number and stamp.
pub type Accepted = Option<(u64, u64)>;

/// The last accepted robot state: sequence number, stamp and `q`.
pub type RobotAccepted = Option<(u64, u64, [f64; MAX_DOF])>;

/// The ordering rule: a stamp older than the last accepted one is a
/// reordering; a sequence number below the last accepted one is a
/// reordering or a replay, unless the stamp is newer (a restarted
/// publisher).
pub fn went_back(accepted: Accepted, seq: u64, stamp: u64) -> bool {
    accepted.is_some_and(|(s, t)| stamp < t || (seq < s && stamp <= t))
}

/// The independent rule for these message kinds, in the documented order
/// of the checks.
pub fn sequence_verdict(
    fx: &Fixture,
    inp: &CheckInputs<'_>,
    accepted: (RobotAccepted, Accepted),
    stops: &CommandedStops,
) -> Expect {
    use Expect::*;
    let cfg = &fx.cfg;
    let (Some(r), Some(p), Some(h)) = (inp.robot, inp.path, inp.human) else {
        return Reject(Reason::StaleInput);
    };
    if r.q.iter().any(|x| !x.is_finite()) {
        return Reject(Reason::InvalidInput);
    }
    if went_back(accepted.0.map(|(s, t, _)| (s, t)), r.seq, r.stamp_ns) {
        return Reject(Reason::OutOfOrder);
    }
    if let Some(reason) = age_verdict(inp.now_ns, r.stamp_ns, cfg.max_robot_age, cfg.max_future) {
        return Reject(reason);
    }
    let jump = continuous(fx, r, accepted.0.map(|(_, t, q)| (t, q)));
    if jump == Tri::No {
        return Reject(Reason::InvalidInput);
    }
    if r.path_id != p.id {
        return match jump {
            Tri::Yes => Reject(Reason::UnknownPath),
            _ => OneOf(Reason::InvalidInput, Reason::UnknownPath),
        };
    }
    let claims = jump
        .and(expectation(cfg, r, p, stops))
        .and(speed_on_path(cfg, r, &p.path));
    if claims == Tri::No {
        return Reject(Reason::InvalidInput);
    }
    let human = if went_back(accepted.1, h.seq, h.stamp_ns) {
        Some(Reason::OutOfOrder)
    } else {
        age_verdict(inp.now_ns, h.stamp_ns, cfg.max_human_age, cfg.max_future)
    };
    match (claims, human) {
        (Tri::Yes, None) => Pass,
        (Tri::Yes, Some(reason)) => Reject(reason),
        (_, None) => RejectOrPass(Reason::InvalidInput),
        (_, Some(reason)) => OneOf(Reason::InvalidInput, reason),
    }
}

/// The messages sent so far on one channel.
pub struct Sent<T> {
    pub items: Vec<T>,
    pub next: u64,
}

impl<T> Default for Sent<T> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            next: 1,
        }
    }
}

impl<T: Copy> Sent<T> {
    pub fn next_seq(&mut self) -> u64 {
        self.next += 1;
        self.next - 1
    }
    pub fn push(&mut self, m: T) -> T {
        self.items.push(m);
        m
    }
    /// The one sent `k` before the last (wrapping around the history).
    pub fn back(&self, k: usize) -> Option<T> {
        let len = self.items.len();
        (len > 0).then(|| self.items[len - 1 - k % len])
    }
}

pub fn check_sequence(task: usize, t_start: f64, steps: &[Step]) -> Result<(), TestCaseError> {
    let fx = &*FIXTURE;
    let task = &fx.tasks[task];
    let human_model = far_human();
    let sample = |t: f64, seq: u64| scenario_inputs(task, &human_model, t, seq, PATH_ID);
    let current = sample(t_start, 0).path;
    let mut other = current;
    other.id = PATH_ID + 1;
    let mut ws = CheckWorkspace::new(&fx.cfg);
    let mut robots = Sent::<RobotState>::default();
    let mut humans = Sent::<HumanState>::default();
    let mut accepted: (RobotAccepted, Accepted) = (None, None);
    let mut t = t_start;
    let stale_r = fx.cfg.max_robot_age + 0.002;
    let stale_h = fx.cfg.max_human_age + 0.002;
    for (n, st) in steps.iter().enumerate() {
        t += st.dt_us as f64 * 1e-6;
        let now_ns = s_to_ns(t);
        let new_r = |robots: &mut Sent<RobotState>, at: f64| {
            let r = sample(at, robots.next_seq()).robot;
            robots.push(r)
        };
        let robot = match st.robot {
            RobotPick::Fresh => Some(new_r(&mut robots, t)),
            RobotPick::Stale => Some(new_r(&mut robots, t - stale_r)),
            RobotPick::Future => Some(new_r(&mut robots, t + 0.01)),
            RobotPick::NotFinite => {
                let mut r = new_r(&mut robots, t);
                r.q[3] = f64::NAN;
                Some(r)
            }
            RobotPick::Restart => {
                robots.next = 1;
                Some(new_r(&mut robots, t))
            }
            RobotPick::OwnStop(ms) => {
                let mut r = sample(t, robots.next_seq()).robot;
                let t_s = ns_to_s(r.stamp_ns);
                let p = own_stop_at(
                    &task.timing,
                    t_s - f64::from(ms) * 1e-3,
                    t_s,
                    fx.cfg.search.t_wc,
                );
                r = state_on(&r, &task.path, &p, RobotMode::Stopping);
                Some(robots.push(r))
            }
            RobotPick::Repeat => Some(match robots.back(0) {
                Some(r) => r,
                None => new_r(&mut robots, t),
            }),
            RobotPick::Older(k) => Some(match robots.back(k) {
                Some(r) => r,
                None => new_r(&mut robots, t),
            }),
            RobotPick::Missing => None,
        };
        let new_h = |humans: &mut Sent<HumanState>, at: f64| {
            let h = sample(at, humans.next_seq()).human;
            humans.push(h)
        };
        let human = match st.human {
            HumanPick::Fresh => Some(new_h(&mut humans, t)),
            HumanPick::Stale => Some(new_h(&mut humans, t - stale_h)),
            HumanPick::Future => Some(new_h(&mut humans, t + 0.01)),
            HumanPick::Restart => {
                humans.next = 1;
                Some(new_h(&mut humans, t))
            }
            HumanPick::Repeat => Some(match humans.back(0) {
                Some(h) => h,
                None => new_h(&mut humans, t),
            }),
            HumanPick::Older(k) => Some(match humans.back(k) {
                Some(h) => h,
                None => new_h(&mut humans, t),
            }),
            HumanPick::Missing => None,
        };
        let path = match st.path {
            PathPick::Current => Some(&current),
            PathPick::Other => Some(&other),
            PathPick::Missing => None,
        };
        let inp = CheckInputs {
            now_ns,
            robot: robot.as_ref(),
            path,
            human: human.as_ref(),
        };
        let want = sequence_verdict(fx, &inp, accepted, &ws.stops);
        let (cmd, report) = run_checked(fx, &mut ws, &inp)?;
        let got = report.input_error;
        match want {
            Expect::Reject(reason) => {
                prop_assert_eq!(cmd.action, Action::Stop as u32, "step {}: {:?}", n, cmd);
                prop_assert_eq!(
                    cmd.reason,
                    reason as u32,
                    "step {}: expected {}, got {:?}",
                    n,
                    reason.name(),
                    got
                );
            }
            Expect::OneOf(a, b) => prop_assert!(
                got.is_some_and(|e| e.reason() == a || e.reason() == b),
                "step {}: expected {} or {}, got {:?}",
                n,
                a.name(),
                b.name(),
                got
            ),
            Expect::RejectOrPass(reason) => prop_assert!(
                got.is_none_or(|e| e.reason() == reason),
                "step {}: expected {} or acceptance, got {:?}",
                n,
                reason.name(),
                got
            ),
            Expect::Pass | Expect::Same => prop_assert!(
                got.is_none(),
                "step {}: acceptable inputs rejected: {:?}",
                n,
                got
            ),
        }
        if got.is_none() {
            accepted = (
                inp.robot.map(|r| (r.seq, r.stamp_ns, r.q)),
                inp.human.map(|h| (h.seq, h.stamp_ns)),
            );
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Reproducers of the findings of the first big run (docs/fuzzing.md); they
// failed on the code as found (commit bb4d4d7) and guard the fixes.

/// A human capsule at the robot's hand.
pub fn human_at_hand(fx: &Fixture, s: &mut ScenarioInputs) {
    let mut fr = ssm_core::kinematics::Frames::new();
    ssm_core::kinematics::forward_kinematics(&fx.model, &s.robot.q, &mut fr);
    let hand = fr.pos[8].0;
    s.human.capsules[0] = Capsule {
        a: [hand[0] + 0.2, hand[1], hand[2]],
        b: [hand[0] + 0.2, hand[1], hand[2] + 0.2],
        radius: 0.05,
    };
}
