//! The safety check itself (docs/architecture.md §5, steps 1–5).

use super::inputs::{
    AcceptedRobot, CheckInputs, CommandedStops, History, InputError, validate_inputs,
};
use super::ns_to_s;
use crate::config::CheckSettings;
use crate::kinematics::{forward_kinematics, ssl_end_points};
use crate::model::RobotModel;
use crate::scalar::V3;
use crate::stop::{SearchOutcome, VerifyWorkspace, min_stop_time};
use crate::zones::{KinematicsWorkspace, closest_human, swept_distance};
use ssm_shm_types::{
    Action, CONTRACT_VERSION, FLAG_FALLBACK, GAMMA_ROUNDING, MAX_DOF, MAX_SSL, Reason, RobotMode,
    SafetyCommand, StopPlan,
};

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
}

/// Everything the check keeps between calls; built once.
#[derive(Debug, Clone)]
pub struct CheckWorkspace {
    /// Verification buffers.
    pub verify: VerifyWorkspace,
    /// Kinematics buffers.
    pub kin: KinematicsWorkspace,
    /// `t_s,prev`.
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
    // The ordering and continuity state changes only when the inputs are
    // accepted (a rejected sample, e.g. a restart with another input
    // missing, must not let a replay through later).
    let v = match validate_inputs(model, cfg, inp, &ws.history()) {
        Ok(v) => v,
        Err(e) => {
            cmd.reason = e.reason() as u32;
            ws.report.input_error = Some(e);
            return cmd;
        }
    };
    ws.last_robot_seq = Some(v.robot.seq);
    ws.last_human_seq = Some(v.human.seq);
    ws.last_robot_stamp = v.robot.stamp_ns;
    ws.last_robot_q = v.robot.q;
    ws.last_human_stamp = v.human.stamp_ns;
    ws.sessions += u64::from(v.robot_restarted) + u64::from(v.human_restarted);
    cmd.path_id = v.path.id;

    // 2. Predict the path state at t* on the law the robot would follow.
    // The robot's geometry is that of its sample, up to max_robot_age
    // before t0: its motion is predicted from the sample's stamp (or t0,
    // if stamped slightly after it).
    let now = ns_to_s(inp.now_ns);
    let t_sample = ns_to_s(v.robot.stamp_ns).min(now);
    let t_star = now + cfg.reaction_time;
    let law = &v.path.timing;
    let path = &v.path.path;
    let start = law.eval(t_star);
    let sampled = law.eval(t_sample);
    // At the end of the path (within rounding) nothing is left to stop:
    // the law ends there at rest, and the joints move as q′ γ̇ → 0.
    let at_end = sampled.gamma >= 1.0 - GAMMA_ROUNDING;
    let moving = !at_end
        && (sampled.gamma_dot > REST
            || start.gamma_dot > REST
            || start.gamma - sampled.gamma > REST);
    ws.report.moving = moving;

    // 3. Minimum verified stop time. A law that has arrived at the end of
    // the path by t* (γ* = 1 within rounding, where it is at rest) leaves
    // nothing to stop from t* on: the plan is the standstill there.
    let arrived = start.gamma >= 1.0 - GAMMA_ROUNDING;
    let (t_s, fallback) = if moving && !arrived {
        let t_ref = ns_to_s(v.robot.stamp_ns);
        let s = min_stop_time(
            model,
            &mut ws.verify,
            path,
            t_star,
            &start,
            ws.t_prev,
            t_ref,
            &cfg.verify,
            &cfg.search,
        );
        ws.report.search = Some(s);
        ws.t_prev = s.t_s;
        (s.t_s, !s.verified)
    } else {
        (cfg.search.t_min, false)
    };
    cmd.plan = StopPlan::new(t_star, start.gamma, start.gamma_dot, start.gamma_ddot, t_s);
    cmd.plan_valid = 1;
    if fallback {
        cmd.flags |= FLAG_FALLBACK;
    }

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
    if moving {
        let dt = cfg.controller_dt;
        swept_distance(
            model,
            &mut ws.kin,
            path,
            |t| law.eval(t),
            t_sample,
            t_star,
            dt,
            &delta,
            &mut swept,
        );
        let plan = cmd.plan;
        swept_distance(
            model,
            &mut ws.kin,
            path,
            |t| plan.eval(t),
            t_star,
            t_star + t_s,
            dt,
            &delta,
            &mut swept,
        );
    }
    ws.report.swept = swept;
    // The human may have walked since the sample: S_h = v_h (age + t_r + t_s).
    let human_age = ns_to_s(inp.now_ns.saturating_sub(v.human.stamp_ns));
    let s_h = cfg.human_speed * (human_age + cfg.reaction_time + t_s);
    let mut min_clearance = f64::INFINITY;
    for (k, s) in model.ssl.iter().enumerate().take(n_ssl) {
        cmd.radii[k] = s.radius + swept[k] + s_h + cfg.perception_error;
        min_clearance = min_clearance.min(gap[k] - cmd.radii[k]);
    }
    // +∞ (no capsule in the sample) is encoded as f64::MAX.
    cmd.min_clearance = if min_clearance.is_finite() {
        min_clearance
    } else {
        f64::MAX
    };

    // Defence in depth: validation bounds every input so that nothing can
    // overflow; should a number still come out NaN or infinite, that is
    // no verified answer: stop (the controller stops with t_wc).
    let p = &cmd.plan;
    if !(cmd.radii.iter().all(|r| r.is_finite())
        && [p.t_star, p.gamma, p.gamma_dot, p.gamma_ddot, p.t_s]
            .iter()
            .all(|x| x.is_finite()))
    {
        cmd.action = Action::Stop as u32;
        cmd.reason = Reason::InvalidInput as u32;
        cmd.plan_valid = 0;
        cmd.min_clearance = f64::NAN;
        ws.report.non_finite = true;
        return cmd;
    }

    // 5. Decision: danger only while the robot moves (a robot at rest is compliant).
    let danger = moving && min_clearance < 0.0;
    let (action, reason) = if danger {
        (Action::Stop, Reason::Danger)
    } else if !moving {
        (Action::Continue, Reason::RobotAtRest)
    } else if fallback {
        (Action::Continue, Reason::VerificationFallback)
    } else {
        (Action::Continue, Reason::Clear)
    };
    cmd.action = action as u32;
    cmd.reason = reason as u32;
    // A controller takes a stop only while following (the first it
    // receives): remember every plan it may execute. One answering a
    // stopping state cannot be (it ignores stops while stopping, and after
    // the stop it follows a new path id), and would crowd out the one it
    // executes.
    if action == Action::Stop && v.mode != RobotMode::Stopping {
        ws.stops.record(cmd.path_id, cmd.plan);
    }
    cmd
}
