//! The safety check itself (ARCHITECTURE.md timing contract, steps 1–5).

use super::inputs::{CycleInputs, InputError, validate_inputs};
use super::ns_to_s;
use crate::config::ServiceConfig;
use crate::kinematics::{forward_kinematics, ssl_end_points};
use crate::model::RobotModel;
use crate::scalar::V3;
use crate::stop::{SearchOutcome, VerifyWorkspace, min_stop_time};
use crate::zones::{KinematicsWorkspace, closest_human, swept_distance};
use ssm_shm_types::{
    Action, CONTRACT_VERSION, FLAG_FALLBACK, NUM_SSL, Reason, SafetyCommand, StopPlan,
};

/// Diagnostics of the last check (not part of the command).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CycleReport {
    /// The stop-time search, if it ran.
    pub search: Option<SearchOutcome>,
    /// The input error, if the inputs were rejected.
    pub input_error: Option<InputError>,
    /// The robot moves within the horizon of the check.
    pub moving: bool,
    /// Swept distances `S_r,k + S_s,k`, m.
    pub swept: [f64; NUM_SSL],
}

/// Everything the check keeps between calls; built once.
#[derive(Debug, Clone)]
pub struct CycleWorkspace {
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
    /// Stamp of the last accepted human sample, ns.
    pub last_human_stamp: u64,
    /// Publisher restarts seen (sequence number back, stamp newer).
    pub sessions: u64,
    /// Sequence number of the last command.
    pub command_seq: u64,
    /// Diagnostics of the last check.
    pub report: CycleReport,
}

impl CycleWorkspace {
    /// Fresh state: `t_s,prev = t_wc`.
    pub fn new(cfg: &ServiceConfig) -> Self {
        Self {
            verify: VerifyWorkspace::new(),
            kin: KinematicsWorkspace::default(),
            t_prev: cfg.search.t_wc,
            last_robot_seq: None,
            last_human_seq: None,
            last_robot_stamp: 0,
            last_human_stamp: 0,
            sessions: 0,
            command_seq: 0,
            report: CycleReport::default(),
        }
    }
}

/// Rates below this count as rest (1/s).
const REST: f64 = 1e-9;

/// One safety check. Deterministic in its arguments; allocates nothing.
pub fn cycle(
    model: &RobotModel,
    cfg: &ServiceConfig,
    ws: &mut CycleWorkspace,
    inp: &CycleInputs<'_>,
) -> SafetyCommand {
    ws.command_seq += 1;
    ws.report = CycleReport::default();
    let mut cmd = SafetyCommand {
        version: CONTRACT_VERSION,
        action: Action::Stop as u32,
        seq: ws.command_seq,
        stamp_ns: inp.now_ns,
        state_seq: inp.robot.map_or(0, |r| r.seq),
        t_wc: cfg.search.t_wc,
        min_clearance: f64::MAX,
        ..Default::default()
    };
    // The ordering state changes only when the inputs are accepted (a
    // rejected sample, e.g. a restart with another input missing, must
    // not let a replay through later).
    let last_robot = ws.last_robot_seq.map(|s| (s, ws.last_robot_stamp));
    let last_human = ws.last_human_seq.map(|s| (s, ws.last_human_stamp));
    let v = match validate_inputs(model, cfg, inp, last_robot, last_human) {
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
    ws.last_human_stamp = v.human.stamp_ns;
    ws.sessions += u64::from(v.robot_restarted) + u64::from(v.human_restarted);
    cmd.path_id = v.path.id;

    // 2. Predict the path state at t* on the law the robot would follow.
    let now = ns_to_s(inp.now_ns);
    let t_star = now + cfg.reaction_time;
    let law = &v.path.timing;
    let path = &v.path.path;
    let start = law.eval(t_star);
    let moving = law.eval(now).gamma_dot > REST
        || start.gamma_dot > REST
        || start.gamma - law.eval(now).gamma > REST;
    ws.report.moving = moving;

    // 3. Minimum verified stop time.
    let (t_s, fallback) = if moving {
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
    let mut delta = [V3::<f64>::zero(); NUM_SSL];
    let mut gap = [f64::INFINITY; NUM_SSL];
    for k in 0..NUM_SSL {
        if let Some(c) = closest_human(&ends[k].0, &ends[k].1, humans) {
            delta[k] = c.delta;
            gap[k] = c.gap;
        }
    }
    let mut swept = [0.0; NUM_SSL];
    if moving {
        let dt = cfg.controller_dt;
        swept_distance(
            model,
            &mut ws.kin,
            path,
            |t| law.eval(t),
            now,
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
    let s_h = cfg.human_speed * (cfg.reaction_time + t_s);
    let mut min_clearance = f64::INFINITY;
    for k in 0..NUM_SSL {
        cmd.radii[k] = model.ssl[k].radius + swept[k] + s_h + cfg.perception_error;
        min_clearance = min_clearance.min(gap[k] - cmd.radii[k]);
    }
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
        let e = InputError::NotComputable;
        cmd.action = Action::Stop as u32;
        cmd.reason = e.reason() as u32;
        cmd.plan_valid = 0;
        ws.report.input_error = Some(e);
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
    cmd
}
