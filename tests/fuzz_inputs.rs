//! Property-based fuzzing of the inputs of the safety check
//! (`ssm_core::check::check`): whatever the three messages hold, the
//! check returns a command and never panics; a command that lets the robot
//! continue comes only from inputs that pass validation; every rejection
//! is a stop whose reason is the one of the typed [`InputError`].
//!
//! Properties:
//! - `raw_bytes_*`: random bytes read as each message (all fields are
//!   `u32`/`u64`/`f64`, so every bit pattern is a valid value; the bytes
//!   fill the fields in declaration order, which is the `#[repr(C)]`
//!   layout: no implicit padding, checked below);
//! - `one_field_mutated_*`: one field of a valid input set set to a hostile
//!   value (NaN, ±∞, ±huge, 0, −0, off by one ulp, off by one, `u64::MAX`,
//!   random bits...), judged by an oracle written from the documented
//!   rules, independent of `validate_inputs`;
//! - `several_fields_mutated_*`: 2–8 such mutations at once;
//! - `sequences_*`: 2–12 checks on one workspace with fresh, repeated,
//!   older, stale, future-stamped, non-finite, restarted (sequence numbers
//!   from 1 again), stopping (on the controller's own stop) and missing
//!   messages, and a path message of another id.
//!
//! Every case also checks: the command agrees with an independent call of
//! `validate_inputs`; an accepted input set meets the documented rules
//! (written here again, not taken from `validate_inputs`); an accepted
//! command holds finite numbers (a NaN radius would read as "no danger"),
//! a rejected one claims no clearance (NaN).
//!
//! The rules for a robot state against what it claims (docs/contract.md,
//! `[inputs]` settings) are written here again: continuity with the last
//! accepted state, `q` on the path, `γ`/`γ̇` at the point the mode expects
//! (following: the law at the stamp; stopping: a stop plan the service
//! commanded for the path, or the controller's own `t_wc` stop engaged
//! within `t_wc` before the stamp, found here by a scan, regula falsi and
//! ternary searches;
//! stopped: at rest on a law that holds), `q̇` the path speed, sequence
//! numbers from 1. Where the oracle's own numbers come within a hair of a
//! tolerance it accepts either verdict.
//! The findings of the first big run (docs/fuzzing.md, "Findings") are
//! fixed; their reproducers are the `finding_*` regression tests.
//!
//! Cases per property: `SSM_FUZZ_CASES` (default 512; see docs/fuzzing.md
//! for the big run). `PROPTEST_RNG_SEED` fixes the seed. No failure files
//! are written.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

// Only the property-test helpers of `common` (the rest needs the `ssm`
// binary and iceoryx2).
#[path = "common/fuzz.rs"]
mod fuzz;

use fuzz::{count, run_property};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use ssm_client::controller::ControllerCore;
use ssm_core::RobotModel;
use ssm_core::check::{
    Check, CheckInputs, CheckReport, CheckWorkspace, CommandedStops, InputError, check, ns_to_s,
    path_limit_violation, validate_inputs,
};
use ssm_core::config::ServiceConfig;
use ssm_lab::scenario::{HumanModel, Task};
use ssm_lab::scenario::{ScenarioInputs, reference_task, scenario_inputs};
use ssm_shm_types::{
    Action, CONTRACT_VERSION, Capsule, GAMMA_ROUNDING, HumanState, JointPath, MAX_DOF,
    MAX_HUMAN_CAPSULES, MAX_PATH_SEGMENTS, MAX_TIMING_SEGMENTS, POLY_COEFFS, PathMessage, Reason,
    RobotMode, RobotState, SafetyCommand, StopPlan, TimingLaw, TimingPoint,
};
use std::sync::LazyLock;

/// Joints of the fixture's arm (the Panda): entries beyond are padding.
const DOF: usize = 7;

// ---------------------------------------------------------------------------
// Configuration

// ---------------------------------------------------------------------------
// Fixture: model, settings and valid input sets (baselines)

const PATH_ID: u64 = 7;
const ROBOT_SEQ: u64 = 1_000;
const HUMAN_SEQ: u64 = 500;

/// A valid input set and the command it gets from a fresh workspace that
/// remembers `stops` (the plans its service had commanded).
#[derive(Debug, Clone, Copy)]
struct Baseline {
    now_ns: u64,
    inputs: ScenarioInputs,
    stops: CommandedStops,
    cmd: SafetyCommand,
}

struct Fixture {
    model: RobotModel,
    cfg: ServiceConfig,
    tasks: Vec<Task>,
    baselines: Vec<Baseline>,
}

/// Walking 3 m away from the robot: no danger.
fn far_human() -> HumanModel {
    HumanModel {
        start: [-1.0, 3.0],
        end: [1.0, 3.0],
        ..HumanModel::default()
    }
}

/// `γ` from 0 to 1 between `t0` and `t0 + 2 ramp + cruise`: a C² law of
/// three segments (smooth ramp up from rest, constant rate, ramp down to
/// rest), so that the continuity checks of the law have interior breaks.
fn three_segment_law(t0: f64, ramp: f64, cruise: f64) -> TimingLaw {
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
enum Kind {
    /// On the task's law at the stamp, reported in this mode.
    Law(RobotMode),
    /// Stopping on the controller's own `t_wc` stop engaged at this time.
    OwnStop(f64),
    /// Stopping on a plan its service commanded: from the law's state at
    /// this `t*`, this long.
    Commanded(f64, f64),
}

/// The robot state at `point` of `path`, consistent with it.
fn state_on(r: &RobotState, path: &JointPath, point: &TimingPoint, mode: RobotMode) -> RobotState {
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

fn baseline_inputs(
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

fn run_fresh(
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

fn inputs_of(s: &ScenarioInputs, now_ns: u64) -> CheckInputs<'_> {
    CheckInputs {
        now_ns,
        robot: Some(&s.robot),
        path: Some(&s.path),
        human: Some(&s.human),
    }
}

fn s_to_ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

static FIXTURE: LazyLock<Fixture> = LazyLock::new(|| {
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

fn reason_name(r: u32) -> &'static str {
    Reason::ALL
        .iter()
        .find(|x| **x as u32 == r)
        .map_or("unknown reason", |x| x.name())
}

fn is_input_reason(r: u32) -> bool {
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
fn acceptable(fx: &Fixture, inp: &CheckInputs<'_>, before: &CheckWorkspace) -> Result<(), String> {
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
fn run_checked(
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
fn check_accepted_numbers(fx: &Fixture, cmd: &SafetyCommand) -> Result<(), TestCaseError> {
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
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let b = self.bytes[self.at..self.at + N].try_into().unwrap();
        self.at += N;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_ne_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_ne_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    fn f64s<const N: usize>(&mut self) -> [f64; N] {
        core::array::from_fn(|_| self.f64())
    }
}

/// Writes fields in declaration order (the inverse of [`Reader`]).
#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_ne_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_ne_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.u64(x.to_bits());
        }
    }
}

fn robot_from_bytes(b: &[u8]) -> RobotState {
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

fn robot_to_bytes(m: &RobotState) -> Vec<u8> {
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

fn path_from_bytes(b: &[u8]) -> PathMessage {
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

fn path_to_bytes(m: &PathMessage) -> Vec<u8> {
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

fn human_from_bytes(b: &[u8]) -> HumanState {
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

fn human_to_bytes(m: &HumanState) -> Vec<u8> {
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

#[test]
fn byte_readers_cover_every_byte_and_round_trip() {
    let fx = &*FIXTURE;
    for b in &fx.baselines {
        let s = &b.inputs;
        let rb = robot_to_bytes(&s.robot);
        let pb = path_to_bytes(&s.path);
        let hb = human_to_bytes(&s.human);
        assert_eq!(rb.len(), size_of::<RobotState>());
        assert_eq!(pb.len(), size_of::<PathMessage>());
        assert_eq!(hb.len(), size_of::<HumanState>());
        assert_eq!(robot_from_bytes(&rb), s.robot);
        assert_eq!(path_from_bytes(&pb), s.path);
        assert_eq!(human_from_bytes(&hb), s.human);
    }
}

#[test]
fn baselines_continue_and_are_deterministic() {
    let fx = &*FIXTURE;
    assert!(fx.baselines.len() >= 10);
    for b in &fx.baselines {
        assert!(
            b.cmd.action == Action::Continue as u32 || b.cmd.reason == Reason::RobotStopping as u32
        );
        assert_eq!(
            run_fresh(&fx.model, &fx.cfg, &b.inputs, b.now_ns, &b.stops),
            b.cmd
        );
    }
    // Both "moving" and "at rest" are covered.
    let reasons: Vec<u32> = fx.baselines.iter().map(|b| b.cmd.reason).collect();
    assert!(reasons.contains(&(Reason::RobotAtRest as u32)));
    assert!(reasons.contains(&(Reason::Clear as u32)));
}

/// Which messages are random bytes.
#[derive(Debug, Clone, Copy)]
enum RawTarget {
    Robot,
    Path,
    Human,
    All,
}

/// A raw-bytes case: random bytes for some messages (the others from a
/// valid baseline), optionally with the header fields pinned to valid
/// values so that the checks behind them are reached.
#[derive(Debug, Clone)]
struct RawCase {
    baseline: usize,
    target: RawTarget,
    pin_headers: bool,
    now_offset_ns: i64,
    robot: Vec<u8>,
    path: Vec<u8>,
    human: Vec<u8>,
}

fn bytes(n: usize) -> impl Strategy<Value = Vec<u8>> {
    // u64 words: 8x fewer value trees than bytes.
    proptest::collection::vec(any::<u64>(), n.div_ceil(8)).prop_map(move |w| {
        let mut b: Vec<u8> = w.iter().flat_map(|x| x.to_ne_bytes()).collect();
        b.truncate(n);
        b
    })
}

fn raw_case() -> impl Strategy<Value = RawCase> {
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

fn check_raw(case: &RawCase) -> Result<(), TestCaseError> {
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

/// Random bytes as robot state, path message and human sample.
#[test]
fn raw_bytes_never_panic_and_stop_unless_valid() {
    run_property("raw_bytes", raw_case(), |case| check_raw(&case));
}

// ---------------------------------------------------------------------------
// (b) one field of a valid input set set to a hostile value

/// A field of the inputs of a check.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Field {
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

fn field() -> impl Strategy<Value = Field> {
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
enum HostileF64 {
    Special(f64),
    Offset(f64),
    Scale(f64),
    Ulps(i64),
    Bits(u64),
}

const SPECIAL_F64: [f64; 20] = [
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

fn hostile_f64() -> impl Strategy<Value = HostileF64> {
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

fn resolve_f64(h: HostileF64, base: f64) -> f64 {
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
enum HostileInt {
    Special(u64),
    Delta(i64),
    Any(u64),
}

const SPECIAL_INT: [u64; 16] = [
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

fn hostile_int() -> impl Strategy<Value = HostileInt> {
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

fn resolve_u64(h: HostileInt, base: u64) -> u64 {
    match h {
        HostileInt::Special(v) | HostileInt::Any(v) => v,
        HostileInt::Delta(d) => base.wrapping_add_signed(d),
    }
}

fn resolve_u32(h: HostileInt, base: u32) -> u32 {
    match h {
        HostileInt::Special(v) | HostileInt::Any(v) => v.min(u64::from(u32::MAX)) as u32,
        HostileInt::Delta(d) => (i64::from(base).wrapping_add(d)) as u32,
    }
}

/// One mutation: a field and a hostile value for it (the kind that fits).
#[derive(Debug, Clone, Copy)]
struct Mutation {
    field: Field,
    float: HostileF64,
    int: HostileInt,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    (field(), hostile_f64(), hostile_int()).prop_map(|(field, float, int)| Mutation {
        field,
        float,
        int,
    })
}

fn apply(m: &Mutation, s: &mut ScenarioInputs, now_ns: &mut u64) {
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
enum Expect {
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
fn age_verdict(now_ns: u64, stamp: u64, max_age: f64, max_future: f64) -> Option<Reason> {
    let (now, t) = (ns_to_s(now_ns), ns_to_s(stamp));
    if t > now + max_future {
        Some(Reason::InvalidInput)
    } else if now - t > max_age {
        Some(Reason::StaleInput)
    } else {
        None
    }
}

fn on_path(r: &RobotState, path: &JointPath, tol: f64) -> bool {
    let p = path.eval(r.gamma);
    (0..DOF).all(|i| (p.q[i] - r.q[i]).abs() <= tol)
}

// ---------------------------------------------------------------------------
// The oracle's reading of "the robot state is what it claims"

/// A verdict of the oracle's own numbers: within the tolerance, outside
/// it, or too close to it to call (its numbers are not the validator's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tri {
    Yes,
    No,
    Unsure,
}

impl Tri {
    fn and(self, other: Tri) -> Tri {
        match (self, other) {
            (Tri::No, _) | (_, Tri::No) => Tri::No,
            (Tri::Yes, Tri::Yes) => Tri::Yes,
            _ => Tri::Unsure,
        }
    }
    fn all(it: impl IntoIterator<Item = Tri>) -> Tri {
        it.into_iter().fold(Tri::Yes, Tri::and)
    }
    /// Yes if one is, no if all are not.
    fn any(it: impl IntoIterator<Item = Tri>) -> Tri {
        it.into_iter().fold(Tri::No, |a, b| match (a, b) {
            (Tri::Yes, _) | (_, Tri::Yes) => Tri::Yes,
            (Tri::No, Tri::No) => Tri::No,
            _ => Tri::Unsure,
        })
    }
}

/// `|residual| ≤ tol`, unsure within 1e-4 of the tolerance (plus 1e-12).
fn within(residual: f64, tol: f64) -> Tri {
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
fn at_point(cfg: &ServiceConfig, r: &RobotState, e: &TimingPoint) -> Tri {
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
fn own_stop_at(law: &TimingLaw, t_e: f64, t_s: f64, t_wc: f64) -> TimingPoint {
    ControllerCore::stop_point(&ControllerCore::own_stop_plan(law, t_e, t_wc), t_s)
}

/// Regula falsi (Illinois) for the root of `f` in `[a, b]`, `f(a) = fa`
/// and `f(b) = fb` of opposite signs: the end with the smaller residual.
fn regula_falsi(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64) -> f64 {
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
fn own_stop_candidates(law: &TimingLaw, t_s: f64, t_wc: f64, gamma: f64) -> Vec<TimingPoint> {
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
fn expectation(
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
fn speed_on_path(cfg: &ServiceConfig, r: &RobotState, path: &JointPath) -> Tri {
    let dq = path.eval(r.gamma).dq;
    Tri::all((0..DOF).map(|i| within(r.qd[i] - dq[i] * r.gamma_dot, cfg.speed_tolerance)))
}

/// No joint moved farther than `q̇_max Δt + jump_tolerance` since the last
/// accepted state `(stamp, q)` (a stamp not older: ordering is checked
/// first).
fn continuous(fx: &Fixture, r: &RobotState, last: Option<(u64, [f64; MAX_DOF])>) -> Tri {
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
fn last_robot(ws: &CheckWorkspace) -> Option<(u64, u64, [f64; MAX_DOF])> {
    ws.last_robot_seq
        .map(|s| (s, ws.last_robot_stamp, ws.last_robot_q))
}

/// The documented rules for a robot state and it against its path
/// message, in their documented order, for a path message and a human
/// sample that are valid: the verdict, `None` if acceptable.
fn robot_rules(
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
fn expect(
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
struct OneCase {
    baseline: usize,
    mutation: Mutation,
    primed: bool,
}

fn one_case() -> impl Strategy<Value = OneCase> {
    (0..FIXTURE.baselines.len(), mutation(), any::<bool>()).prop_map(
        |(baseline, mutation, primed)| OneCase {
            baseline,
            mutation,
            primed,
        },
    )
}

fn workspace(fx: &Fixture, b: &Baseline, primed: bool) -> CheckWorkspace {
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

fn check_one(case: &OneCase) -> Result<(), TestCaseError> {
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

/// One field of a valid input set set to a hostile value.
#[test]
fn one_field_mutated_gives_the_documented_verdict() {
    run_property("one_field", one_case(), |case| check_one(&case));
}

/// Several fields mutated at once: never a panic, a stop unless the
/// result is still acceptable.
#[test]
fn several_fields_mutated_never_continue_on_bad_input() {
    let strategy = (
        0..FIXTURE.baselines.len(),
        proptest::collection::vec(mutation(), 2..=8),
        any::<bool>(),
    );
    run_property(
        "several_fields",
        strategy,
        |(baseline, mutations, primed)| {
            let fx = &*FIXTURE;
            let b = &fx.baselines[baseline];
            let mut s = b.inputs;
            let mut now_ns = b.now_ns;
            for m in &mutations {
                apply(m, &mut s, &mut now_ns);
            }
            let mut ws = workspace(fx, b, primed);
            run_checked(fx, &mut ws, &inputs_of(&s, now_ns))?;
            Ok(())
        },
    );
}

/// The oracle is not vacuous: each verdict kind occurs for hand-picked
/// mutations, and a few are the documented reasons.
#[test]
fn oracle_examples() {
    let fx = &*FIXTURE;
    let b = &fx.baselines[0];
    let on = |b: &Baseline, primed: bool, field, float, int| {
        let m = Mutation { field, float, int };
        let mut s = b.inputs;
        let mut now = b.now_ns;
        apply(&m, &mut s, &mut now);
        expect(fx, field, b, &s, now, &workspace(fx, b, primed))
    };
    let one = |field, float, int| on(b, true, field, float, int);
    let nan = HostileF64::Special(f64::NAN);
    let zero = HostileInt::Delta(0);
    assert_eq!(
        one(Field::RobotQ(2), nan, zero),
        Expect::Reject(Reason::InvalidInput)
    );
    assert_eq!(
        one(Field::RobotSeq, nan, HostileInt::Delta(-1)),
        Expect::Reject(Reason::OutOfOrder)
    );
    // 6 ms older than the last accepted stamp: a reordering; with nothing
    // accepted yet, just stale.
    assert_eq!(
        one(Field::RobotStamp, nan, HostileInt::Delta(-6_000_000)),
        Expect::Reject(Reason::OutOfOrder)
    );
    let m = Mutation {
        field: Field::RobotStamp,
        float: nan,
        int: HostileInt::Delta(-6_000_000),
    };
    let (mut s, mut now) = (b.inputs, b.now_ns);
    apply(&m, &mut s, &mut now);
    assert_eq!(
        expect(fx, m.field, b, &s, now, &CheckWorkspace::new(&fx.cfg)),
        Expect::Reject(Reason::StaleInput)
    );
    // The robot state against what it claims.
    let invalid = Expect::Reject(Reason::InvalidInput);
    let set = |v: u64| HostileInt::Special(v);
    let by = |d: f64| HostileF64::Offset(d);
    assert_eq!(one(Field::RobotSeq, nan, set(0)), invalid);
    assert_eq!(one(Field::HumanSeq, nan, set(0)), invalid);
    assert_eq!(one(Field::RobotQd(3), by(0.1), zero), invalid);
    assert_eq!(one(Field::RobotGammaDot, by(1e-3), zero), invalid);
    assert_eq!(one(Field::RobotGamma, by(1e-3), zero), invalid);
    // Moving, reported stopped: no; stopping: the own stop engaged at the
    // stamp is the law there.
    assert_eq!(one(Field::RobotMode, nan, set(2)), invalid);
    assert_eq!(one(Field::RobotMode, nan, set(1)), Expect::Pass);
    // 15 mm on one joint: on the path (20 mm), but a jump from the same
    // state accepted at the same stamp (10 mm).
    assert_eq!(
        on(b, false, Field::RobotQ(1), by(0.015), zero),
        Expect::Pass
    );
    assert_eq!(on(b, true, Field::RobotQ(1), by(0.015), zero), invalid);
    // Stopping on its own stop, or on the commanded plan: reported as
    // following, no; on a service that never commanded that plan, no.
    let kind = |i: usize| RobotMode::from_u32(fx.baselines[i].inputs.robot.mode);
    let (own, commanded) = (8, 9);
    assert_eq!(kind(own), Some(RobotMode::Stopping));
    assert_eq!(kind(commanded), Some(RobotMode::Stopping));
    for i in [own, commanded] {
        assert_eq!(
            on(&fx.baselines[i], true, Field::RobotMode, nan, set(0)),
            invalid
        );
        assert_eq!(
            on(&fx.baselines[i], true, Field::RobotMode, nan, set(2)),
            invalid
        );
    }
    let c = &fx.baselines[commanded];
    let nothing = CommandedStops::new();
    assert_eq!(
        robot_rules(
            fx,
            &c.inputs.robot,
            &c.inputs.path,
            c.now_ns,
            None,
            &nothing
        ),
        invalid
    );
    assert_eq!(
        robot_rules(
            fx,
            &c.inputs.robot,
            &c.inputs.path,
            c.now_ns,
            None,
            &c.stops
        ),
        Expect::Pass
    );
    assert_eq!(
        one(Field::PathId, nan, HostileInt::Special(u64::MAX)),
        Expect::Reject(Reason::UnknownPath)
    );
    assert_eq!(
        one(Field::HumanVersion, nan, HostileInt::Special(0)),
        Expect::Reject(Reason::WrongVersion)
    );
    assert_eq!(one(Field::PathCoeff(15, 0, 0), nan, zero), Expect::Same);
    assert_eq!(
        one(Field::CapsuleRadius(0), HostileF64::Special(0.5), zero),
        Expect::Pass
    );
    for (field, float, int) in [
        (Field::RobotQ(2), nan, zero),
        (Field::RobotSeq, nan, HostileInt::Delta(-1)),
        (Field::PathCoeff(15, 0, 0), nan, zero),
        (Field::HumanCount, nan, HostileInt::Special(17)),
        (Field::RobotSeq, nan, HostileInt::Special(0)),
        (Field::HumanSeq, nan, HostileInt::Special(0)),
        (Field::RobotQd(3), HostileF64::Offset(0.1), zero),
        (Field::RobotGammaDot, HostileF64::Offset(1e-3), zero),
        (Field::RobotQ(1), HostileF64::Offset(0.015), zero),
        (Field::RobotMode, nan, HostileInt::Special(2)),
    ] {
        let case = OneCase {
            baseline: 0,
            mutation: Mutation { field, float, int },
            primed: true,
        };
        check_one(&case).unwrap();
    }
    // The stopping baselines, reported in the other modes, or a hair off.
    for baseline in [own, commanded] {
        for (field, float, int) in [
            (Field::RobotMode, nan, HostileInt::Special(0)),
            (Field::RobotMode, nan, HostileInt::Special(2)),
            (Field::RobotGamma, HostileF64::Offset(1e-7), zero),
            (Field::RobotGamma, HostileF64::Offset(1e-3), zero),
            (Field::RobotStamp, nan, HostileInt::Delta(1)),
            (Field::RobotStamp, nan, HostileInt::Delta(999_999)),
        ] {
            for primed in [false, true] {
                let case = OneCase {
                    baseline,
                    mutation: Mutation { field, float, int },
                    primed,
                };
                check_one(&case).unwrap();
            }
        }
    }
}

// ---------------------------------------------------------------------------
// (c) sequences of checks on one workspace

/// Which robot state a check sees.
#[derive(Debug, Clone, Copy)]
enum RobotPick {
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
enum HumanPick {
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
enum PathPick {
    /// The one the robot follows.
    Current,
    /// Another id (same content): the robot refers to an unknown path.
    Other,
    /// None received.
    Missing,
}

#[derive(Debug, Clone, Copy)]
struct Step {
    dt_us: u64,
    robot: RobotPick,
    path: PathPick,
    human: HumanPick,
}

fn step() -> impl Strategy<Value = Step> {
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
type Accepted = Option<(u64, u64)>;

/// The last accepted robot state: sequence number, stamp and `q`.
type RobotAccepted = Option<(u64, u64, [f64; MAX_DOF])>;

/// The ordering rule: a stamp older than the last accepted one is a
/// reordering; a sequence number below the last accepted one is a
/// reordering or a replay, unless the stamp is newer (a restarted
/// publisher).
fn went_back(accepted: Accepted, seq: u64, stamp: u64) -> bool {
    accepted.is_some_and(|(s, t)| stamp < t || (seq < s && stamp <= t))
}

/// The independent rule for these message kinds, in the documented order
/// of the checks.
fn sequence_verdict(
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
struct Sent<T> {
    items: Vec<T>,
    next: u64,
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
    fn next_seq(&mut self) -> u64 {
        self.next += 1;
        self.next - 1
    }
    fn push(&mut self, m: T) -> T {
        self.items.push(m);
        m
    }
    /// The one sent `k` before the last (wrapping around the history).
    fn back(&self, k: usize) -> Option<T> {
        let len = self.items.len();
        (len > 0).then(|| self.items[len - 1 - k % len])
    }
}

fn check_sequence(task: usize, t_start: f64, steps: &[Step]) -> Result<(), TestCaseError> {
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

/// Fresh, repeated, older, stale, future-stamped, non-finite, restarted
/// and missing messages over several checks on one workspace.
#[test]
fn sequences_stop_whenever_a_rejected_input_is_used() {
    let strategy = (
        0..2usize,
        prop_oneof![3 => 99.5f64..110.5, 1 => Just(100.0)],
        proptest::collection::vec(step(), 2..=12),
    );
    run_property("sequences", strategy, |(task, t_start, steps)| {
        check_sequence(task, t_start, &steps)
    });
}

/// The typed error of a rejection is the one `validate_inputs` names; a
/// quick hand check that the [`InputError`] → reason map is the documented
/// one for the classes the properties rely on.
#[test]
fn reason_classes() {
    use ssm_core::check::Source;
    assert_eq!(
        InputError::Missing(Source::Human).reason(),
        Reason::StaleInput
    );
    assert_eq!(
        InputError::Stale(Source::Robot).reason(),
        Reason::StaleInput
    );
    assert_eq!(
        InputError::FromFuture(Source::Robot).reason(),
        Reason::InvalidInput
    );
    assert_eq!(
        InputError::OutOfOrder(Source::Human).reason(),
        Reason::OutOfOrder
    );
    assert_eq!(
        InputError::WrongVersion(Source::Path).reason(),
        Reason::WrongVersion
    );
    assert_eq!(InputError::UnknownPath.reason(), Reason::UnknownPath);
    assert_eq!(InputError::BadMode.reason(), Reason::InvalidInput);
    assert_eq!(InputError::OffPath.reason(), Reason::InvalidInput);
    assert_eq!(
        InputError::ZeroSeq(Source::Robot).reason(),
        Reason::InvalidInput
    );
    for c in Check::ALL {
        assert_eq!(InputError::Inconsistent(c).reason(), Reason::InvalidInput);
    }
}

// ---------------------------------------------------------------------------
// Reproducers of the findings of the first big run (docs/fuzzing.md); they
// failed on the code as found (commit bb4d4d7) and guard the fixes.

/// A human capsule at the robot's hand.
fn human_at_hand(fx: &Fixture, s: &mut ScenarioInputs) {
    let mut fr = ssm_core::kinematics::Frames::new();
    ssm_core::kinematics::forward_kinematics(&fx.model, &s.robot.q, &mut fr);
    let hand = fr.pos[8].0;
    s.human.capsules[0] = Capsule {
        a: [hand[0] + 0.2, hand[1], hand[2]],
        b: [hand[0] + 0.2, hand[1], hand[2] + 0.2],
        radius: 0.05,
    };
}

/// Bug A: a timing law with finite coefficients whose values overflow is
/// accepted, and the check continues with NaN safety zones even with a
/// human at the hand.
#[test]
fn finding_a_overflowing_timing_law_continues_with_a_human_at_the_hand() {
    let fx = &*FIXTURE;
    let b = &fx.baselines[0]; // reference task, t0 = 100.9 s, moving
    let mut s = b.inputs;
    human_at_hand(fx, &mut s);
    // The unmutated inputs with the human at the hand: a danger stop.
    let cmd = run_fresh(&fx.model, &fx.cfg, &s, b.now_ns, &b.stops);
    assert_eq!(cmd.reason, Reason::Danger as u32, "{cmd:?}");
    // γ(τ) = 0.1 τ + 1e308 τ²: every coefficient finite, but γ and γ̇ are
    // +∞ from τ ≈ 1e-154 s on; the on-law tolerance 1e-6 + 1e-3 |γ̇| is +∞.
    s.path.timing.coeffs[0][2] = 1e308;
    let cmd = run_fresh(&fx.model, &fx.cfg, &s, b.now_ns, &b.stops);
    // Found: action Continue (0), reason verification_fallback (v2), radii NaN,
    // min_clearance f64::MAX. Now: the law is rejected (a term beyond
    // MAX_TERM over its segment).
    assert_eq!(cmd.action, Action::Stop as u32, "{cmd:?}");
    assert_eq!(cmd.reason, Reason::InvalidInput as u32, "{cmd:?}");
}

/// Bug B: a restarted controller's first sample (sequence number back,
/// stamp newer) that is rejected for another reason (here: no human
/// sample) still clears the last accepted sequence number; the next
/// replayed older sample is then accepted.
#[test]
fn finding_b_rejected_restart_sample_lets_a_replay_through() {
    let fx = &*FIXTURE;
    let task = &fx.tasks[0];
    let at = |t: f64, seq: u64| scenario_inputs(task, &far_human(), t, seq, PATH_ID);
    let mut ws = CheckWorkspace::new(&fx.cfg);
    // 1. Seq 1000 stamped 100.900 s: accepted.
    let good = at(100.9, 1000);
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&good, s_to_ns(100.9)),
    );
    assert_eq!(cmd.action, Action::Continue as u32);
    // 2. Seq 1 stamped 100.901 s (a restart), no human sample: rejected.
    let restart = at(100.901, 1);
    let inp = CheckInputs {
        now_ns: s_to_ns(100.901),
        robot: Some(&restart.robot),
        path: Some(&restart.path),
        human: None,
    };
    let cmd = check(&fx.model, &fx.cfg, &mut ws, &inp);
    assert_eq!(cmd.reason, Reason::StaleInput as u32);
    // 3. Seq 999 stamped 100.899 s (older than the last accepted sample in
    //    both sequence number and stamp), human fresh: must be out of order.
    let mut replay = at(100.902, 1001);
    replay.robot = at(100.899, 999).robot;
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&replay, s_to_ns(100.902)),
    );
    // Found: Continue (reason clear).
    assert_eq!(cmd.reason, Reason::OutOfOrder as u32, "{cmd:?}");
}

/// Finding C: after an accepted restart, a delayed sample of the old
/// session (higher sequence number, stamp older than the last accepted
/// one) is accepted: the state goes back in time although the
/// workspace's rule says a reordered sample "has a stamp no newer than
/// the last accepted one".
#[test]
fn finding_c_old_session_straggler_is_accepted_after_a_restart() {
    let fx = &*FIXTURE;
    let task = &fx.tasks[0];
    let at = |t: f64, seq: u64| scenario_inputs(task, &far_human(), t, seq, PATH_ID);
    let mut ws = CheckWorkspace::new(&fx.cfg);
    let old = at(100.9, 1000);
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&old, s_to_ns(100.9)),
    );
    assert_eq!(cmd.action, Action::Continue as u32);
    let mut restart = at(100.902, 1);
    restart.human.seq = 1001; // only the controller restarted
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&restart, s_to_ns(100.902)),
    );
    assert_eq!(cmd.action, Action::Continue as u32, "{:?}", ws.report);
    assert_eq!(ws.sessions, 1);
    // Old session, seq 1001 stamped 100.901 s < 100.902 s (last accepted).
    let mut straggler = at(100.903, 1002);
    straggler.robot = at(100.901, 1001).robot;
    let cmd = check(
        &fx.model,
        &fx.cfg,
        &mut ws,
        &inputs_of(&straggler, s_to_ns(100.903)),
    );
    // Found: Continue (reason clear).
    assert_eq!(cmd.reason, Reason::OutOfOrder as u32, "{cmd:?}");
}
