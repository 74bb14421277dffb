//! Validation of the inputs of a check: every bad input becomes a typed
//! error (and the check a stop).

use super::ns_to_s;
use crate::config::ServiceConfig;
use crate::model::RobotModel;
use ssm_shm_types::{
    CONTRACT_VERSION, DOF, HumanState, MAX_HUMAN_CAPSULES, PathError, PathMessage, Reason,
    RobotMode, RobotState,
};

/// The inputs of one check: the newest sample of each channel (or none).
#[derive(Debug, Clone, Copy)]
pub struct CycleInputs<'a> {
    /// Time of the check `t0`, ns (monotonic).
    pub now_ns: u64,
    /// Newest robot state.
    pub robot: Option<&'a RobotState>,
    /// Newest path message.
    pub path: Option<&'a PathMessage>,
    /// Newest human sample.
    pub human: Option<&'a HumanState>,
}

/// Which input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Robot state.
    Robot,
    /// Path message.
    Path,
    /// Human sample.
    Human,
}

/// Why the inputs were rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum InputError {
    /// No sample received yet.
    #[error("no {0:?} sample received")]
    Missing(Source),
    /// The newest sample is older than allowed.
    #[error("{0:?} sample is stale")]
    Stale(Source),
    /// Stamped in the future beyond the allowed clock skew.
    #[error("{0:?} sample is stamped in the future")]
    FromFuture(Source),
    /// Stamp went back, or sequence number went back without a newer
    /// stamp (a replayed or reordered sample).
    #[error("{0:?} sample is out of order (stamp or sequence number went back)")]
    OutOfOrder(Source),
    /// Another contract version.
    #[error("{0:?} sample has another contract version")]
    WrongVersion(Source),
    /// NaN or infinity.
    #[error("{0:?} sample holds NaN or infinity")]
    NotFinite(Source),
    /// A joint position or speed beyond its limit, or a bad count/radius.
    #[error("{0:?} sample is out of range")]
    OutOfRange(Source),
    /// Unknown robot mode value.
    #[error("unknown robot mode")]
    BadMode,
    /// The robot follows a path id the service has not received.
    #[error("robot follows a path the service has not received")]
    UnknownPath,
    /// The path message's path is malformed.
    #[error("path is malformed: {0}")]
    BadPath(PathError),
    /// The path message's timing law is malformed.
    #[error("timing law is malformed: {0}")]
    BadTiming(PathError),
    /// The robot is not where its path and timing law say.
    #[error("robot state is off its path or timing law")]
    OffPath,
    /// The inputs passed every check, yet the safety check's numbers came
    /// out NaN or infinite (not expected: validation bounds every input).
    #[error("the inputs make the safety check's numbers non-finite")]
    NotComputable,
}

impl InputError {
    /// The reason carried by the stop command.
    pub fn reason(&self) -> Reason {
        match self {
            InputError::Missing(_) | InputError::Stale(_) => Reason::StaleInput,
            InputError::OutOfOrder(_) => Reason::OutOfOrder,
            InputError::WrongVersion(_) => Reason::WrongVersion,
            InputError::UnknownPath => Reason::UnknownPath,
            _ => Reason::InvalidInput,
        }
    }
}

/// Inputs that passed validation.
#[derive(Debug, Clone, Copy)]
pub struct Validated<'a> {
    /// Robot state.
    pub robot: &'a RobotState,
    /// Robot mode.
    pub mode: RobotMode,
    /// Path message.
    pub path: &'a PathMessage,
    /// Human sample (count ≤ capacity, all finite).
    pub human: &'a HumanState,
    /// The robot state starts a new session (its publisher restarted).
    pub robot_restarted: bool,
    /// The human sample starts a new session.
    pub human_restarted: bool,
}

/// Where a sample stands against the last accepted one of its channel,
/// `last = (seq, stamp_ns)`:
///
/// * stamp older than the last → out of order (whatever the number);
/// * number lower, stamp newer → a new session: the publisher restarted
///   and counts from 1 again (`Ok(true)`);
/// * number lower, same stamp → out of order;
/// * otherwise in order (`Ok(false)`; the same sample again is in order,
///   and its age decides).
pub fn order(
    last: Option<(u64, u64)>,
    seq: u64,
    stamp_ns: u64,
    src: Source,
) -> Result<bool, InputError> {
    match last {
        Some((_, last_stamp)) if stamp_ns < last_stamp => Err(InputError::OutOfOrder(src)),
        Some((last_seq, last_stamp)) if seq < last_seq => {
            if stamp_ns > last_stamp {
                Ok(true)
            } else {
                Err(InputError::OutOfOrder(src))
            }
        }
        _ => Ok(false),
    }
}

fn age_check(
    now: f64,
    stamp_ns: u64,
    max_age: f64,
    max_future: f64,
    src: Source,
) -> Result<(), InputError> {
    let t = ns_to_s(stamp_ns);
    if t > now + max_future {
        return Err(InputError::FromFuture(src));
    }
    if now - t > max_age {
        return Err(InputError::Stale(src));
    }
    Ok(())
}

/// Validate the inputs against the model, the settings and the last
/// accepted `(sequence number, stamp)` of the robot and human channels
/// (see [`order`]).
pub fn validate_inputs<'a>(
    model: &RobotModel,
    cfg: &ServiceConfig,
    inp: &CycleInputs<'a>,
    last_robot: Option<(u64, u64)>,
    last_human: Option<(u64, u64)>,
) -> Result<Validated<'a>, InputError> {
    let now = ns_to_s(inp.now_ns);
    let robot = inp.robot.ok_or(InputError::Missing(Source::Robot))?;
    let path = inp.path.ok_or(InputError::Missing(Source::Path))?;
    let human = inp.human.ok_or(InputError::Missing(Source::Human))?;

    // Robot state.
    if robot.version != CONTRACT_VERSION {
        return Err(InputError::WrongVersion(Source::Robot));
    }
    let mode = RobotMode::from_u32(robot.mode).ok_or(InputError::BadMode)?;
    if robot
        .q
        .iter()
        .chain(robot.qd.iter())
        .any(|x| !x.is_finite())
        || !(robot.gamma.is_finite() && robot.gamma_dot.is_finite() && robot.gamma_ddot.is_finite())
    {
        return Err(InputError::NotFinite(Source::Robot));
    }
    let robot_restarted = order(last_robot, robot.seq, robot.stamp_ns, Source::Robot)?;
    age_check(
        now,
        robot.stamp_ns,
        cfg.max_robot_age,
        cfg.max_future,
        Source::Robot,
    )?;
    let l = &model.limits;
    let tol = cfg.limit_tolerance;
    for i in 0..DOF {
        if robot.q[i] < l.q_min[i] - tol
            || robot.q[i] > l.q_max[i] + tol
            || robot.qd[i].abs() > l.qd_max[i] + tol
        {
            return Err(InputError::OutOfRange(Source::Robot));
        }
    }
    if !(-1e-9..=1.0 + 1e-9).contains(&robot.gamma) || robot.gamma_dot < -1e-9 {
        return Err(InputError::OutOfRange(Source::Robot));
    }

    // Path message.
    if path.version != CONTRACT_VERSION {
        return Err(InputError::WrongVersion(Source::Path));
    }
    if robot.path_id != path.id {
        return Err(InputError::UnknownPath);
    }
    path.path.validate().map_err(InputError::BadPath)?;
    path.timing.validate().map_err(InputError::BadTiming)?;
    let on_path = path.path.eval(robot.gamma);
    if (0..DOF).any(|i| (on_path.q[i] - robot.q[i]).abs() > cfg.path_tolerance) {
        return Err(InputError::OffPath);
    }
    if mode == RobotMode::Following {
        let expected = path.timing.eval(ns_to_s(robot.stamp_ns));
        if (expected.gamma - robot.gamma).abs() > 1e-6 + 1e-3 * expected.gamma_dot.abs() {
            return Err(InputError::OffPath);
        }
    }

    // Human sample.
    if human.version != CONTRACT_VERSION {
        return Err(InputError::WrongVersion(Source::Human));
    }
    let human_restarted = order(last_human, human.seq, human.stamp_ns, Source::Human)?;
    age_check(
        now,
        human.stamp_ns,
        cfg.max_human_age,
        cfg.max_future,
        Source::Human,
    )?;
    let n = human.count as usize;
    if n > MAX_HUMAN_CAPSULES {
        return Err(InputError::OutOfRange(Source::Human));
    }
    for c in &human.capsules[..n] {
        if c.a.iter().chain(c.b.iter()).any(|x| !x.is_finite()) || !c.radius.is_finite() {
            return Err(InputError::NotFinite(Source::Human));
        }
        if c.radius < 0.0 || c.radius > 2.0 || c.a.iter().chain(c.b.iter()).any(|x| x.abs() > 100.0)
        {
            return Err(InputError::OutOfRange(Source::Human));
        }
    }
    Ok(Validated {
        robot,
        mode,
        path,
        human,
        robot_restarted,
        human_restarted,
    })
}
