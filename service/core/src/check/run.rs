//! The safety check itself (docs/architecture.md §5, steps 1–5).

use super::inputs::{
    AcceptedRobot, CheckInputs, CommandedStops, Executing, History, InputError, validate_inputs,
};
use super::ns_to_s;
use super::path_limits::{PathLimit, path_limit_violation};
use crate::config::CheckSettings;
use crate::kinematics::{forward_kinematics, ssl_end_points};
use crate::model::RobotModel;
use crate::scalar::V3;
use crate::stop::{SearchOutcome, VerifyWorkspace, shortest_stop, work};
use crate::zones::{KinematicsWorkspace, closest_human, swept_distance};
use ssm_shm_types::{
    Action, CONTRACT_VERSION, FLAG_EARLIER_PLAN, FLAG_FALLBACK, GAMMA_ROUNDING, JointPath, MAX_DOF,
    MAX_SSL, MAX_TIMING_SEGMENTS, PathMessage, Reason, RobotMode, SafetyCommand, StopPlan,
    TimingLaw, TimingPoint, stop_point,
};

/// What the zones of a check describe: the motion the robot will make.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ZoneMotion {
    /// At rest on a law that holds it (no motion within the look-ahead).
    #[default]
    AtRest,
    /// Following its law to `t*`, then the plan sent.
    Following,
    /// Executing a stop: the rest of that stop.
    Stopping,
    /// At rest, with a law that starts to move within the look-ahead: the
    /// restart up to where a stop engages, then that stop.
    Restart,
}

/// Diagnostics of the last check (not part of the command).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CheckReport {
    /// The stop-time search, if it ran.
    pub search: Option<SearchOutcome>,
    /// The input error, if the inputs were rejected.
    pub input_error: Option<InputError>,
    /// The inputs passed validation, yet the check's numbers came out NaN
    /// or infinite (not expected: validation bounds every input); the
    /// command is a stop without a plan, reason `invalid_input`.
    pub non_finite: bool,
    /// The robot moves within the horizon of the check.
    pub moving: bool,
    /// Swept distances `S_r,k + S_s,k`, m.
    pub swept: [f64; MAX_SSL],
    /// What the zones describe.
    pub motion: ZoneMotion,
    /// The plan sent is the most recent one an earlier check verified
    /// (this check verified none).
    pub earlier_plan: bool,
    /// Work done (every pass, the swept distances included), in sub-units
    /// of [`crate::stop::work`].
    pub work: u32,
}

/// The last path message whose motion was checked against the joint
/// limits, and the result (a path message is checked once, not at every
/// check).
#[derive(Debug, Clone, Copy)]
pub struct PathLimitCache {
    message: Option<PathMessage>,
    result: Option<PathLimit>,
}

impl PathLimitCache {
    /// The result for `msg` on `model`, computed if the message differs
    /// from the last one.
    pub fn check(&mut self, model: &RobotModel, msg: &PathMessage) -> Option<PathLimit> {
        if self.message.as_ref() != Some(msg) {
            self.result = path_limit_violation(model, &msg.path, &msg.timing);
            self.message = Some(*msg);
        }
        self.result
    }
}

/// Everything the check keeps between calls; built once.
#[derive(Debug, Clone)]
pub struct CheckWorkspace {
    /// Verification buffers.
    pub verify: VerifyWorkspace,
    /// Kinematics buffers.
    pub kin: KinematicsWorkspace,
    /// `t_s,prev` (the quintic's search).
    pub t_prev: f64,
    /// Last accepted robot sequence number.
    pub last_robot_seq: Option<u64>,
    /// Last accepted human sequence number.
    pub last_human_seq: Option<u64>,
    /// Stamp of the last accepted robot state, ns.
    pub last_robot_stamp: u64,
    /// Joint positions of the last accepted robot state (continuity).
    pub last_robot_q: [f64; MAX_DOF],
    /// Stamp of the last accepted human sample, ns.
    pub last_human_stamp: u64,
    /// Publisher restarts seen (sequence number back, stamp newer).
    pub sessions: u64,
    /// Sequence number of the last command.
    pub command_seq: u64,
    /// The stop plans commanded recently (a stopping robot must be on one
    /// of them, or on its own stop).
    pub stops: CommandedStops,
    /// The most recent verified plan sent, with its path id.
    pub last_verified: Option<(u64, StopPlan)>,
    /// The path messages' joint-limit check.
    pub path_limits: PathLimitCache,
    /// Diagnostics of the last check.
    pub report: CheckReport,
}

impl CheckWorkspace {
    /// Fresh state: `t_s,prev = t_wc`.
    pub fn new(cfg: &CheckSettings) -> Self {
        Self {
            verify: VerifyWorkspace::new(),
            kin: KinematicsWorkspace::default(),
            t_prev: cfg.search.t_wc,
            last_robot_seq: None,
            last_human_seq: None,
            last_robot_stamp: 0,
            last_robot_q: [0.0; MAX_DOF],
            last_human_stamp: 0,
            sessions: 0,
            command_seq: 0,
            stops: CommandedStops::new(),
            last_verified: None,
            path_limits: PathLimitCache {
                message: None,
                result: None,
            },
            report: CheckReport::default(),
        }
    }

    /// What validation needs from the earlier checks: the last accepted
    /// robot state and human sample, the stop plans commanded.
    pub fn history(&self) -> History<'_> {
        History {
            robot: self.last_robot_seq.map(|seq| AcceptedRobot {
                seq,
                stamp_ns: self.last_robot_stamp,
                q: self.last_robot_q,
            }),
            human: self.last_human_seq.map(|s| (s, self.last_human_stamp)),
            stops: &self.stops,
        }
    }
}

/// Rates below this count as rest (1/s).
const REST: f64 = 1e-9;

/// Where the robot's timing comes from over a stretch of the zones.
#[derive(Clone, Copy)]
enum Source<'a> {
    /// The path message's law.
    Law(&'a TimingLaw),
    /// A stop plan (executed as the controller does: at rest at `γ = 1`).
    Plan(StopPlan),
}

impl Source<'_> {
    fn eval(&self, t: f64) -> TimingPoint {
        match self {
            Source::Law(l) => l.eval(t),
            Source::Plan(p) => stop_point(p, t),
        }
    }
}

/// The motion the zones describe and the plan the command carries.
struct Described<'a> {
    what: ZoneMotion,
    /// The motion before the plan's `t*` (or, stopping, the whole rest of
    /// the stop): its source and time span.
    before: Option<(Source<'a>, f64, f64)>,
    /// The plan sent (`plan_valid = 1`).
    plan: StopPlan,
    /// The plan's own motion is part of the zones.
    sweep_plan: bool,
    /// From the check time until the robot is at rest on this motion, s
    /// (the human's time to walk: `S_h = v_h (age + until_rest)`).
    until_rest: f64,
    /// The plan is verified in this check.
    verified: bool,
}

/// The first time after `t` (within `horizon`) at which `law` moves: the
/// start of the first segment past `t` whose polynomial is not constant
/// (or `t` itself inside one); `None` if it holds within the horizon.
fn first_motion(law: &TimingLaw, t: f64, horizon: f64) -> Option<f64> {
    let n = (law.n_segments as usize).min(MAX_TIMING_SEGMENTS);
    for k in 0..n {
        let (b0, b1) = (law.breaks[k], law.breaks[k + 1]);
        if b1 <= t {
            continue;
        }
        let start = b0.max(t);
        if start > t + horizon {
            return None;
        }
        if law.coeffs[k][1..].iter().any(|c| *c != 0.0) {
            return Some(start);
        }
    }
    None
}

/// How far (rad) a joint may move over the rest of a law and still count
/// as standing: a robot whose joints the law no longer moves (a law that
/// brakes `γ` over a path segment that holds the last waypoint) is at
/// rest, whatever its `γ̇`. One microradian: a micrometre at a metre.
pub const JOINTS_STILL: f64 = 1e-6;

/// Whether `path` moves no joint by more than [`JOINTS_STILL`] between
/// `γ_a` and `γ_b` (mean-value bound: `sup |q′| · |γ_b − γ_a|`).
fn joints_still(model: &RobotModel, path: &JointPath, g_a: f64, g_b: f64) -> bool {
    // Cheap first: a joint displaced between the ends moves.
    let (qa, qb) = (path.eval(g_a).q, path.eval(g_b).q);
    if (0..model.dof).any(|i| !((qa[i] - qb[i]).abs() <= JOINTS_STILL)) {
        return false;
    }
    let pb = crate::stop::path_box(path, g_a.min(g_b), g_a.max(g_b));
    let span = (g_b - g_a).abs();
    (0..model.dof).all(|i| pb[1][i].mag() * span <= JOINTS_STILL)
}

/// The smallest clearance `d − r_h − r_SZ,k` over the capsule pairs, from
/// each robot capsule's smallest surface gap: `+∞` when the sample holds
/// no capsule (`any_human` false); `None` when a gap or a radius is not a
/// number a clearance can be claimed from (NaN, or not finite while a
/// human is seen: a stop, never silence).
pub fn min_clearance(gaps: &[f64], radii: &[f64], any_human: bool) -> Option<f64> {
    let mut m = f64::INFINITY;
    for (g, r) in gaps.iter().zip(radii) {
        if !r.is_finite() || g.is_nan() || (any_human && !g.is_finite()) {
            return None;
        }
        m = m.min(g - r);
    }
    Some(m)
}

/// One safety check. Deterministic in its arguments; allocates nothing.
pub fn check(
    model: &RobotModel,
    cfg: &CheckSettings,
    ws: &mut CheckWorkspace,
    inp: &CheckInputs<'_>,
) -> SafetyCommand {
    ws.command_seq += 1;
    ws.report = CheckReport::default();
    let mut cmd = SafetyCommand {
        version: CONTRACT_VERSION,
        action: Action::Stop as u32,
        seq: ws.command_seq,
        stamp_ns: inp.now_ns,
        state_seq: inp.robot.map_or(0, |r| r.seq),
        human_seq: inp.human.map_or(0, |h| h.seq),
        t_wc: cfg.search.t_wc,
        // Nothing computed (yet): no clearance claimed.
        min_clearance: f64::NAN,
        ..Default::default()
    };
    // 1. Validate. The ordering and continuity state changes only when the
    // inputs are accepted (a rejected sample, e.g. a restart with another
    // input missing, must not let a replay through later).
    let v = match validate_inputs(model, cfg, inp, &ws.history()) {
        Ok(v) => v,
        Err(e) => {
            cmd.reason = e.reason() as u32;
            ws.report.input_error = Some(e);
            return cmd;
        }
    };
    // A path message whose motion leaves the joint range or the speed
    // limits is refused as it is published (checked once per message).
    if let Some(e) = ws.path_limits.check(model, v.path) {
        cmd.reason = Reason::InvalidInput as u32;
        ws.report.input_error = Some(InputError::BeyondLimit(e));
        return cmd;
    }
    ws.last_robot_seq = Some(v.robot.seq);
    ws.last_human_seq = Some(v.human.seq);
    ws.last_robot_stamp = v.robot.stamp_ns;
    ws.last_robot_q = v.robot.q;
    ws.last_human_stamp = v.human.stamp_ns;
    ws.sessions += u64::from(v.robot_restarted) + u64::from(v.human_restarted);
    cmd.path_id = v.path.id;

    // 2.–3. The motion the robot will make, and the plan: the robot's
    // geometry is that of its sample, up to max_robot_age before t0, so
    // its motion is predicted from the sample's stamp (or t0, if stamped
    // slightly after it).
    let now = ns_to_s(inp.now_ns);
    let t_sample = ns_to_s(v.robot.stamp_ns).min(now);
    let t_ref = ns_to_s(v.robot.stamp_ns);
    let path = &v.path.path;
    let law = &v.path.timing;
    let d = match v.executing {
        Some(ex) => stopping(&ex, t_sample, now, cfg.search.t_min),
        None => following(model, cfg, ws, v.path, v.mode, t_sample, t_ref, now),
    };
    ws.report.motion = d.what;
    ws.report.moving = matches!(d.what, ZoneMotion::Following | ZoneMotion::Stopping);
    cmd.plan = d.plan;
    cmd.plan_valid = 1;

    // 4. Zones: δ from the current geometry, swept distances, radii.
    forward_kinematics(model, &v.robot.q, &mut ws.kin.frames);
    let ends = ssl_end_points(model, &ws.kin.frames);
    let humans = &v.human.capsules[..v.human.count as usize];
    let mut delta = [V3::<f64>::zero(); MAX_SSL];
    let mut gap = [f64::INFINITY; MAX_SSL];
    let n_ssl = model.ssl.len().min(MAX_SSL);
    cmd.num_radii = n_ssl as u32;
    for k in 0..n_ssl {
        if let Some(c) = closest_human(&ends[k].0, &ends[k].1, humans) {
            delta[k] = c.delta;
            gap[k] = c.gap;
        }
    }
    let mut swept = [0.0; MAX_SSL];
    let dt = cfg.controller_dt;
    let mut steps = 0.0;
    if let Some((src, a, b)) = d.before {
        sweep(model, &mut ws.kin, path, src, a, b, dt, &delta, &mut swept);
        steps += ((b - a) / dt).ceil().max(0.0) + 1.0;
    }
    if d.sweep_plan {
        let (a, b) = (d.plan.t_star, d.plan.t_star + d.plan.t_s);
        sweep(
            model,
            &mut ws.kin,
            path,
            Source::Plan(d.plan),
            a,
            b,
            dt,
            &delta,
            &mut swept,
        );
        steps += ((b - a) / dt).ceil().max(0.0) + 1.0;
    }
    ws.report.swept = swept;
    ws.report.work = ws
        .report
        .search
        .map_or(0, |s| s.work)
        .saturating_add((steps as u32).saturating_mul(work::SWEPT));
    // The human may have walked since the sample, and walks on until the
    // robot is at rest: S_h = v_h (age + until_rest).
    let human_age = ns_to_s(inp.now_ns.saturating_sub(v.human.stamp_ns));
    let s_h = cfg.human_speed * (human_age + d.until_rest);
    for (k, s) in model.ssl.iter().enumerate().take(n_ssl) {
        cmd.radii[k] = s.radius + swept[k] + s_h + cfg.perception_error;
    }
    let clearance = min_clearance(&gap[..n_ssl], &cmd.radii[..n_ssl], !humans.is_empty());

    // Defence in depth: validation bounds every input so that nothing can
    // overflow; should a number still come out NaN or infinite (a radius,
    // a gap, the plan), that is no verified answer: stop (the controller
    // stops with t_wc).
    let p = &cmd.plan;
    let finite_plan = [p.t_star, p.gamma, p.gamma_dot, p.gamma_ddot, p.t_s]
        .iter()
        .chain(p.phase.iter())
        .chain(p.jerk.iter())
        .all(|x| x.is_finite());
    let Some(clearance) = clearance.filter(|_| finite_plan) else {
        cmd.action = Action::Stop as u32;
        cmd.reason = Reason::InvalidInput as u32;
        cmd.plan_valid = 0;
        cmd.min_clearance = f64::NAN;
        ws.report.non_finite = true;
        return cmd;
    };
    // +∞ (no capsule in the sample) is encoded as f64::MAX.
    cmd.min_clearance = if clearance.is_finite() {
        clearance
    } else {
        f64::MAX
    };

    // 5. Decision. Continue only with a plan verified in this check.
    let inside = clearance < 0.0;
    let (action, reason) = match d.what {
        ZoneMotion::Stopping => {
            if !d.verified {
                cmd.flags |= FLAG_FALLBACK;
            }
            (
                Action::Stop,
                if inside {
                    Reason::Danger
                } else {
                    Reason::RobotStopping
                },
            )
        }
        ZoneMotion::Following => {
            if d.verified {
                if inside {
                    (Action::Stop, Reason::Danger)
                } else {
                    (Action::Continue, Reason::Clear)
                }
            } else {
                if ws.report.earlier_plan {
                    cmd.flags |= FLAG_EARLIER_PLAN;
                } else {
                    cmd.flags |= FLAG_FALLBACK;
                }
                (
                    Action::Stop,
                    if inside {
                        Reason::Danger
                    } else {
                        Reason::NoVerifiedStop
                    },
                )
            }
        }
        ZoneMotion::Restart => {
            if d.verified && clearance >= cfg.restart_margin {
                (Action::Continue, Reason::RobotAtRest)
            } else {
                // Stay at rest: a stop from the law at t*. Where the law
                // still holds the robot there (it moves only later), the
                // standstill; where its ramp has begun by t*, the stop
                // found from there (verified, or flagged).
                let t_star = now + cfg.reaction_time;
                if d.plan.t_star > t_star + 1e-9 {
                    cmd.plan = at_rest(law, t_star, cfg.search.t_min);
                } else if !d.verified {
                    cmd.flags |= FLAG_FALLBACK;
                }
                (
                    Action::Stop,
                    if d.verified {
                        Reason::DangerAtRest
                    } else {
                        Reason::NoVerifiedStop
                    },
                )
            }
        }
        ZoneMotion::AtRest => (Action::Continue, Reason::RobotAtRest),
    };
    cmd.action = action as u32;
    cmd.reason = reason as u32;
    if d.verified && action == Action::Continue {
        ws.last_verified = Some((cmd.path_id, cmd.plan));
    }
    // A controller takes a stop only while following (the first it
    // receives), and on silence it executes the last continue's verified
    // plan (contract §9): remember every plan it may execute. One
    // answering a stopping state cannot be (it ignores commands while
    // stopping, and after the stop it follows a new path id), and would
    // crowd out the one it executes.
    let executable = action == Action::Stop || (d.verified && action == Action::Continue);
    if executable && v.mode != RobotMode::Stopping {
        ws.stops.record(cmd.path_id, cmd.plan);
    }
    cmd
}

/// A stop plan at rest: from the law's state at `t_star`, `t_s` long.
fn at_rest(law: &TimingLaw, t_star: f64, t_s: f64) -> StopPlan {
    let s = law.eval(t_star);
    StopPlan::new(t_star, s.gamma, s.gamma_dot, s.gamma_ddot, t_s)
}

#[allow(clippy::too_many_arguments)]
fn sweep(
    model: &RobotModel,
    kin: &mut KinematicsWorkspace,
    path: &JointPath,
    src: Source<'_>,
    from: f64,
    to: f64,
    dt: f64,
    delta: &[V3<f64>; MAX_SSL],
    out: &mut [f64; MAX_SSL],
) {
    swept_distance(model, kin, path, |t| src.eval(t), from, to, dt, delta, out);
}

/// A stopping robot: the zones are the rest of the stop it executes
/// (commanded, or its own), from its sample on.
fn stopping<'a>(ex: &Executing, t_sample: f64, now: f64, t_min: f64) -> Described<'a> {
    let mut p = *ex.plan();
    if !(p.t_s > 0.0) {
        // An own stop taken at rest (or at the end): the robot rests
        // where it is, as the controller does; said as the standstill.
        p = StopPlan::new(p.t_star, p.gamma, 0.0, 0.0, t_min);
    }
    let end = p.t_star + p.t_s;
    Described {
        what: ZoneMotion::Stopping,
        before: Some((Source::Plan(p), t_sample, end.max(t_sample))),
        plan: p,
        sweep_plan: false,
        until_rest: (end - now).max(0.0),
        verified: matches!(ex, Executing::Commanded(_)),
    }
}

/// A following robot, or one at rest: the law to `t*` and the shortest
/// verified stop from there; at rest, a restart within the look-ahead up
/// to where a stop engages and its stop.
#[allow(clippy::too_many_arguments)]
fn following<'a>(
    model: &RobotModel,
    cfg: &CheckSettings,
    ws: &mut CheckWorkspace,
    msg: &'a PathMessage,
    mode: RobotMode,
    t_sample: f64,
    t_ref: f64,
    now: f64,
) -> Described<'a> {
    let law = &msg.timing;
    let path = &msg.path;
    let t_star = now + cfg.reaction_time;
    let start = law.eval(t_star);
    let sampled = law.eval(t_sample);
    // At the end of the path (within rounding) nothing is left to stop:
    // the law ends there at rest, and the joints move as q′ γ̇ → 0.
    let at_end = sampled.gamma >= 1.0 - GAMMA_ROUNDING;
    let moving = !at_end
        && (sampled.gamma_dot > REST
            || start.gamma_dot > REST
            || start.gamma - sampled.gamma > REST);
    // A law that no longer moves the joints (what is left of it runs over
    // a segment that holds the last waypoint) leaves the robot standing.
    let still = || {
        let end = law.eval(law.end()).gamma;
        joints_still(model, path, sampled.gamma, end)
    };
    let moving = moving && !still();
    let rest_plan = at_rest(law, t_star, cfg.search.t_min);
    let resting = Described {
        what: ZoneMotion::AtRest,
        before: None,
        plan: rest_plan,
        sweep_plan: false,
        until_rest: cfg.reaction_time + cfg.search.t_min,
        verified: true,
    };
    if !moving || mode == RobotMode::Stopped {
        // A law that starts to move soon (a robot at rest, or one whose
        // law has not begun) is a restart: check the motion it starts, up
        // to where a stop engages — this check's t* if it begins before
        // it, else one check period after it begins (the first check that
        // sees it answers by then) — and that stop.
        let horizon = t_star + cfg.restart_lookahead - t_sample;
        let Some(t_go) = (!at_end && !still())
            .then(|| first_motion(law, t_sample, horizon))
            .flatten()
        else {
            return resting;
        };
        let t_eng = if t_go < t_star {
            t_star
        } else {
            t_go + cfg.period
        };
        let from = law.eval(t_eng);
        if !(from.gamma < 1.0 - GAMMA_ROUNDING) {
            return resting;
        }
        let s = search(model, cfg, ws, path, t_eng, &from, t_ref, t_sample, t_eng);
        return Described {
            what: ZoneMotion::Restart,
            before: Some((Source::Law(law), t_sample, t_eng)),
            plan: s.plan,
            sweep_plan: true,
            until_rest: (t_eng - now) + s.plan.t_s,
            verified: s.verified,
        };
    }
    // A law that has arrived at the end of the path by t* (γ* = 1 within
    // rounding, where it is at rest) leaves nothing to stop from t* on:
    // the plan is the standstill there.
    if start.gamma >= 1.0 - GAMMA_ROUNDING {
        return Described {
            what: ZoneMotion::Following,
            before: Some((Source::Law(law), t_sample, t_star)),
            until_rest: cfg.reaction_time + cfg.search.t_min,
            ..resting
        };
    }
    let s = search(
        model, cfg, ws, path, t_star, &start, t_ref, t_sample, t_star,
    );
    let (plan, verified) = if s.verified {
        (s.plan, true)
    } else {
        // None verified: the most recent verified plan the controller can
        // still take (for this path, t* ahead of the command's arrival),
        // else the longest plan (flagged).
        match ws.last_verified {
            Some((id, p))
                if id == msg.id
                    && mode == RobotMode::Following
                    && p.t_star > now + cfg.controller_dt =>
            {
                ws.report.earlier_plan = true;
                (p, false)
            }
            _ => (s.plan, false),
        }
    };
    Described {
        what: ZoneMotion::Following,
        before: Some((Source::Law(law), t_sample, plan.t_star)),
        plan,
        sweep_plan: true,
        until_rest: (plan.t_star - now) + plan.t_s,
        verified,
    }
}

/// The stop search from `start` at `t_star`, with the swept distance of
/// the motion before it (from `t_sample` to `t_before`) reserved in the
/// work budget.
#[allow(clippy::too_many_arguments)]
fn search(
    model: &RobotModel,
    cfg: &CheckSettings,
    ws: &mut CheckWorkspace,
    path: &JointPath,
    t_star: f64,
    start: &TimingPoint,
    t_ref: f64,
    t_sample: f64,
    t_before: f64,
) -> SearchOutcome {
    let dt = cfg.controller_dt;
    let steps = ((t_before - t_sample) / dt).ceil().max(0.0) + 1.0;
    ws.verify.reserve = (steps as u32).saturating_mul(work::SWEPT);
    let s = shortest_stop(
        model,
        &mut ws.verify,
        path,
        t_star,
        start,
        ws.t_prev,
        t_ref,
        &cfg.verify,
        &cfg.search,
    );
    ws.verify.reserve = 0;
    ws.report.search = Some(s);
    ws.t_prev = s.t_s;
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN or infinite gap to a human capsule is a stop, like a
    /// non-finite radius (`f64::min` would skip a NaN and claim the other
    /// pairs' clearance; the v2 check did).
    #[test]
    fn a_nan_or_infinite_gap_claims_no_clearance() {
        let radii = [0.5, 0.6];
        assert_eq!(min_clearance(&[1.0, 2.0], &radii, true), Some(0.5));
        assert_eq!(min_clearance(&[f64::NAN, 2.0], &radii, true), None);
        assert_eq!(min_clearance(&[1.0, f64::NAN], &radii, true), None);
        assert_eq!(min_clearance(&[f64::INFINITY, 2.0], &radii, true), None);
        assert_eq!(min_clearance(&[1.0, 2.0], &[0.5, f64::NAN], true), None);
        // Nobody seen: +∞ (encoded f64::MAX), not a stop.
        let none = min_clearance(&[f64::INFINITY; 2], &radii, false);
        assert_eq!(none, Some(f64::INFINITY));
        assert_eq!(min_clearance(&[f64::NAN; 2], &radii, false), None);
    }

    #[test]
    fn a_law_that_starts_later_is_found_within_the_look_ahead() {
        // Holds 0.3 until 10.5 s, then a rest-to-rest quintic to 0.4 by 11 s.
        let (d, t): (f64, f64) = (0.1, 0.5);
        let law = TimingLaw::new(
            &[10.0, 10.5, 11.0],
            &[
                [0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
                [
                    0.3,
                    0.0,
                    0.0,
                    10.0 * d / t.powi(3),
                    -15.0 * d / t.powi(4),
                    6.0 * d / t.powi(5),
                ],
            ],
        )
        .unwrap();
        assert_eq!(first_motion(&law, 10.1, 0.5), Some(10.5));
        assert_eq!(first_motion(&law, 10.1, 0.3), None);
        assert_eq!(first_motion(&law, 10.6, 0.3), Some(10.6));
        assert_eq!(first_motion(&law, 11.2, 5.0), None);
        let hold = TimingLaw::hold(10.0, 0.4).unwrap();
        assert_eq!(first_motion(&hold, 10.1, 5.0), None);
    }
}
