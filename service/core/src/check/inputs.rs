//! Validation of the inputs of a check: every bad input becomes a typed
//! error (and the check a stop).
//!
//! Besides form and range, a robot state is checked against what it
//! claims, in this order (each failure an [`InputError::Inconsistent`]
//! naming its [`Check`]; the tolerances are the `[inputs]` settings):
//!
//! * **continuity** with the previous accepted state (any session, any
//!   path id: a robot cannot teleport): `|q_i − q_prev,i| ≤ q̇_max,i ·
//!   (stamp − stamp_prev) + jump_tolerance` ([`Check::Jump`]);
//! * `q` on the path at its `γ` (`path_tolerance`, [`InputError::OffPath`]);
//! * `γ`, `γ̇` at the expected timing point `E` at its stamp `t_s`, which
//!   depends on the mode:
//!   * following: `E` = the path message's law at `t_s`;
//!   * stopping: `E` = one of the stop plans this service commanded for
//!     this path id ([`CommandedStops`], engaged at its `t*`) at `t_s`, or
//!     the controller's own stop ([`own_stop_plan`])
//!     engaged at some `t_e ∈ [t_s − t_wc, t_s]` (see `own_stop`) at
//!     `t_s`; each at the point the controller executes
//!     ([`stop_point`]) ([`Check::NotOnStopPlan`]);
//!   * stopped: the state at rest (`|q̇_i| ≤ speed_tolerance`, `|γ̇| ≤
//!     rate_tolerance`, [`Check::MovingAtRest`]) and the law holding at
//!     the stamp (`|E.γ̇| ≤ rate_tolerance`, [`Check::LawDoesNotHold`]),
//!     `E` = the law at `t_s`;
//!
//!   with `|γ − E.γ| ≤ gamma_tolerance + |E.γ̇| · timing_tolerance`
//!   ([`Check::OffLaw`]) and `|γ̇ − E.γ̇| ≤ rate_tolerance + |E.γ̈| ·
//!   timing_tolerance` ([`Check::RateOffLaw`]);
//! * `q̇` along the path: `|q̇_i − q′_i(γ) γ̇| ≤ speed_tolerance`
//!   ([`Check::SpeedOffPath`]).

use super::ns_to_s;
use super::own_stop::own_stop_engagement;
use crate::config::CheckSettings;
use crate::model::RobotModel;
use ssm_shm_types::{
    CONTRACT_VERSION, GAMMA_ROUNDING, HumanState, MAX_DOF, MAX_HUMAN_CAPSULES, PathError,
    PathMessage, Reason, RobotMode, RobotState, StopPlan, TimingPoint,
};
use ssm_shm_types::{own_stop_plan, stop_point};

/// The inputs of one check: the newest sample of each channel (or none).
#[derive(Debug, Clone, Copy)]
pub struct CheckInputs<'a> {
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

/// Which consistency check of a robot state failed (see the module
/// documentation for the rules and their tolerances).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Check {
    /// `γ` is not where the law it follows (or its stop plan, or the law
    /// holding it) puts it at its stamp.
    #[error("off law: gamma is not where its timing law, stop plan or hold puts it at the stamp")]
    OffLaw,
    /// `γ̇` disagrees with the law (or stop plan) at its stamp.
    #[error("rate off law: gamma_dot disagrees with its timing law or stop plan at the stamp")]
    RateOffLaw,
    /// Mode stopping, but on no stop the robot can be executing: none of
    /// the plans this service commanded for the path, nor the
    /// controller's own `t_wc` stop engaged within `t_wc` before the stamp.
    #[error(
        "not on a stop plan: stopping, but neither on a commanded stop plan nor on its own t_wc stop"
    )]
    NotOnStopPlan,
    /// Mode stopped, but the published law moves at the stamp.
    #[error("law does not hold: stopped, but the published timing law moves at the stamp")]
    LawDoesNotHold,
    /// Mode stopped, but `q̇` or `γ̇` is not zero.
    #[error("moving at rest: stopped, but joint speeds or gamma_dot are not zero")]
    MovingAtRest,
    /// `q̇` is not the path speed `q′(γ) γ̇`.
    #[error("speed off path: joint speeds disagree with the path speed q'(gamma) * gamma_dot")]
    SpeedOffPath,
    /// `q` moved farther since the last accepted state than the joint
    /// speed limits allow.
    #[error("jump: joint positions moved farther since the last accepted state than qd_max allows")]
    Jump,
}

impl Check {
    /// All checks.
    pub const ALL: [Check; 7] = [
        Check::OffLaw,
        Check::RateOffLaw,
        Check::NotOnStopPlan,
        Check::LawDoesNotHold,
        Check::MovingAtRest,
        Check::SpeedOffPath,
        Check::Jump,
    ];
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
    /// Sequence number 0: numbers start at 1 (a command's `state_seq` 0
    /// means "no state").
    #[error("{0:?} sample has sequence number 0 (sequence numbers start at 1)")]
    ZeroSeq(Source),
    /// Another contract version.
    #[error("{0:?} sample has another contract version")]
    WrongVersion(Source),
    /// NaN or infinity.
    #[error("{0:?} sample holds NaN or infinity")]
    NotFinite(Source),
    /// A joint position or speed beyond its limit, `γ` outside the path,
    /// `γ̇` negative, or a bad count/radius/coordinate.
    #[error("{0:?} sample is out of range")]
    OutOfRange(Source),
    /// Unknown robot mode value.
    #[error("unknown robot mode")]
    BadMode,
    /// The sample's joint count is not the model's, or an entry beyond it
    /// is not zero.
    #[error("{0:?} sample has another joint count than the model (or non-zero entries beyond it)")]
    WrongDof(Source),
    /// The robot follows a path id the service has not received.
    #[error("robot follows a path the service has not received")]
    UnknownPath,
    /// The path message's path is malformed.
    #[error("path is malformed: {0}")]
    BadPath(PathError),
    /// The path message's timing law is malformed.
    #[error("timing law is malformed: {0}")]
    BadTiming(PathError),
    /// The robot's joint positions are not on its path at its `γ`.
    #[error("robot state is off its path: q is not q(gamma)")]
    OffPath,
    /// The robot state contradicts what it claims (its law, its stop, its
    /// rest, its path speed, its previous state).
    #[error("robot state inconsistent: {0}")]
    Inconsistent(Check),
    /// The path message's motion leaves a joint's range or speed limit.
    #[error("path message refused: {0}")]
    BeyondLimit(super::path_limits::PathLimit),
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

/// How many commanded plans [`CommandedStops`] remembers: more than the
/// commands a check rate up to 2 kHz issues between the one whose plan the
/// controller executes and its first stopping state (`t_r` plus the round
/// trip, 10 ms + a few periods: 12 at 1 kHz, 24 at 2 kHz), twice over.
pub const STOP_PLAN_MEMORY: usize = 64;

/// The plans this service sent recently that a controller may execute,
/// with their path ids: those of every command with action stop, and the
/// verified plan of every continue (executed on silence, contract §9),
/// that answered a state not already stopping (a controller only takes a
/// stop while following; which one it takes, the first it received, is
/// not necessarily the last one sent). A fixed-capacity ring, newest
/// first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandedStops {
    entries: [(u64, StopPlan); STOP_PLAN_MEMORY],
    len: usize,
    next: usize,
}

impl Default for CommandedStops {
    fn default() -> Self {
        Self::new()
    }
}

impl CommandedStops {
    /// None remembered.
    pub const fn new() -> Self {
        Self {
            entries: [(0, StopPlan::new(0.0, 0.0, 0.0, 0.0, 0.0)); STOP_PLAN_MEMORY],
            len: 0,
            next: 0,
        }
    }

    /// Remember `plan`, commanded for path `path_id` (the oldest is
    /// forgotten when full).
    pub fn record(&mut self, path_id: u64, plan: StopPlan) {
        self.entries[self.next] = (path_id, plan);
        self.next = (self.next + 1) % STOP_PLAN_MEMORY;
        self.len = (self.len + 1).min(STOP_PLAN_MEMORY);
    }

    /// Plans remembered.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Nothing remembered.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The plans commanded for `path_id`, newest first.
    pub fn for_path(&self, path_id: u64) -> impl Iterator<Item = &StopPlan> + '_ {
        (1..=self.len)
            .map(move |k| &self.entries[(self.next + STOP_PLAN_MEMORY - k) % STOP_PLAN_MEMORY])
            .filter(move |(id, _)| *id == path_id)
            .map(|(_, p)| p)
    }
}

/// The last accepted robot state, as far as validation needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AcceptedRobot {
    /// Sequence number.
    pub seq: u64,
    /// Stamp, ns.
    pub stamp_ns: u64,
    /// Joint positions, rad.
    pub q: [f64; MAX_DOF],
}

/// What validation knows from earlier checks (kept by the workspace,
/// changed only by accepted inputs and the commands they led to).
#[derive(Debug, Clone, Copy)]
pub struct History<'a> {
    /// The last accepted robot state.
    pub robot: Option<AcceptedRobot>,
    /// The last accepted human sample, `(sequence number, stamp_ns)`.
    pub human: Option<(u64, u64)>,
    /// The stop plans commanded recently.
    pub stops: &'a CommandedStops,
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
    /// The stop a stopping robot executes (mode stopping only).
    pub executing: Option<Executing>,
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

/// `γ`, `γ̇` of the state against the expected point `e`.
fn on_point(r: &RobotState, e: &TimingPoint, cfg: &CheckSettings) -> Result<(), Check> {
    let dt = cfg.timing_tolerance;
    if !((r.gamma - e.gamma).abs() <= cfg.gamma_tolerance + e.gamma_dot.abs() * dt) {
        return Err(Check::OffLaw);
    }
    if !((r.gamma_dot - e.gamma_dot).abs() <= cfg.rate_tolerance + e.gamma_ddot.abs() * dt) {
        return Err(Check::RateOffLaw);
    }
    Ok(())
}

/// The stop a stopping robot was found executing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Executing {
    /// A stop plan this service commanded (verified when it was sent).
    Commanded(StopPlan),
    /// The controller's own stop ([`own_stop_plan`], not verified).
    Own(StopPlan),
}

impl Executing {
    /// The plan.
    pub fn plan(&self) -> &StopPlan {
        match self {
            Executing::Commanded(p) | Executing::Own(p) => p,
        }
    }
}

/// The mode's expectation: `γ`, `γ̇` (and at rest `q̇`) against the law,
/// the stop or the hold the state can be on.
fn expectation(
    r: &RobotState,
    mode: RobotMode,
    path: &PathMessage,
    stops: &CommandedStops,
    cfg: &CheckSettings,
) -> Result<Option<Executing>, Check> {
    let t_s = ns_to_s(r.stamp_ns);
    let law = &path.timing;
    match mode {
        RobotMode::Following => on_point(r, &law.eval(t_s), cfg).map(|_| None),
        RobotMode::Stopping => {
            // A commanded plan is engaged at its t* (at the first tick at
            // or after it).
            let commanded = stops.for_path(path.id).find(|p| {
                t_s >= p.t_star - cfg.timing_tolerance
                    && on_point(r, &stop_point(p, t_s), cfg).is_ok()
            });
            if let Some(p) = commanded {
                return Ok(Some(Executing::Commanded(*p)));
            }
            let matches = |e: &TimingPoint| on_point(r, e, cfg).is_ok();
            match own_stop_engagement(law, t_s, cfg.search.t_wc, r.gamma, matches) {
                Some(t_e) => Ok(Some(Executing::Own(own_stop_plan(
                    law,
                    t_e,
                    cfg.search.t_wc,
                )))),
                None => Err(Check::NotOnStopPlan),
            }
        }
        RobotMode::Stopped => {
            if r.qd.iter().any(|v| !(v.abs() <= cfg.speed_tolerance))
                || !(r.gamma_dot.abs() <= cfg.rate_tolerance)
            {
                return Err(Check::MovingAtRest);
            }
            let e = law.eval(t_s);
            if !(e.gamma_dot.abs() <= cfg.rate_tolerance) {
                return Err(Check::LawDoesNotHold);
            }
            on_point(r, &e, cfg).map(|_| None)
        }
    }
}

/// Validate the inputs against the model, the settings and what earlier
/// checks accepted and commanded (`history`; see [`order`] and the module
/// documentation): each present, then the robot state, the path message
/// and the state against it, the human sample.
pub fn validate_inputs<'a>(
    model: &RobotModel,
    cfg: &CheckSettings,
    inp: &CheckInputs<'a>,
    history: &History<'_>,
) -> Result<Validated<'a>, InputError> {
    let now = ns_to_s(inp.now_ns);
    let robot = inp.robot.ok_or(InputError::Missing(Source::Robot))?;
    let path = inp.path.ok_or(InputError::Missing(Source::Path))?;
    let human = inp.human.ok_or(InputError::Missing(Source::Human))?;
    let (mode, robot_restarted) = robot_state(model, cfg, now, robot, history.robot.as_ref())?;
    let executing = state_on_path(model, cfg, robot, mode, path, history.stops)?;
    let human_restarted = human_sample(cfg, now, human, history.human)?;
    Ok(Validated {
        robot,
        mode,
        path,
        human,
        robot_restarted,
        human_restarted,
        executing,
    })
}

/// The robot state on its own: form, order, age, range and continuity
/// with the previous accepted state `prev`. Its mode, and whether it
/// starts a new session.
fn robot_state(
    model: &RobotModel,
    cfg: &CheckSettings,
    now: f64,
    robot: &RobotState,
    prev: Option<&AcceptedRobot>,
) -> Result<(RobotMode, bool), InputError> {
    if robot.version != CONTRACT_VERSION {
        return Err(InputError::WrongVersion(Source::Robot));
    }
    let mode = RobotMode::from_u32(robot.mode).ok_or(InputError::BadMode)?;
    let n = model.dof;
    if robot.dof as usize != n
        || robot.q[n.min(MAX_DOF)..]
            .iter()
            .chain(robot.qd[n.min(MAX_DOF)..].iter())
            .any(|x| *x != 0.0)
    {
        return Err(InputError::WrongDof(Source::Robot));
    }
    if robot
        .q
        .iter()
        .chain(robot.qd.iter())
        .any(|x| !x.is_finite())
        || !(robot.gamma.is_finite() && robot.gamma_dot.is_finite() && robot.gamma_ddot.is_finite())
    {
        return Err(InputError::NotFinite(Source::Robot));
    }
    if robot.seq == 0 {
        return Err(InputError::ZeroSeq(Source::Robot));
    }
    let last_robot = prev.map(|r| (r.seq, r.stamp_ns));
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
    for i in 0..n {
        if robot.q[i] < l.q_min[i] - tol
            || robot.q[i] > l.q_max[i] + tol
            || robot.qd[i].abs() > l.qd_max[i] + tol
        {
            return Err(InputError::OutOfRange(Source::Robot));
        }
    }
    if !(-GAMMA_ROUNDING..=1.0 + GAMMA_ROUNDING).contains(&robot.gamma)
        || robot.gamma_dot < -cfg.rate_tolerance
    {
        return Err(InputError::OutOfRange(Source::Robot));
    }
    if let Some(prev) = prev {
        // The stamp is not older (ordering above).
        let dt = ns_to_s(robot.stamp_ns.saturating_sub(prev.stamp_ns));
        if (0..n)
            .any(|i| !((robot.q[i] - prev.q[i]).abs() <= l.qd_max[i] * dt + cfg.jump_tolerance))
        {
            return Err(InputError::Inconsistent(Check::Jump));
        }
    }
    Ok((mode, robot_restarted))
}

/// The path message, and the robot state against it: on the path at its
/// `γ`, on what its mode expects ([`expectation`]), at the speed the path
/// gives. The stop a stopping robot executes.
fn state_on_path(
    model: &RobotModel,
    cfg: &CheckSettings,
    robot: &RobotState,
    mode: RobotMode,
    path: &PathMessage,
    stops: &CommandedStops,
) -> Result<Option<Executing>, InputError> {
    let n = model.dof;
    if path.version != CONTRACT_VERSION {
        return Err(InputError::WrongVersion(Source::Path));
    }
    if robot.path_id != path.id {
        return Err(InputError::UnknownPath);
    }
    path.path.validate().map_err(InputError::BadPath)?;
    if path.path.dof as usize != n {
        return Err(InputError::WrongDof(Source::Path));
    }
    path.timing.validate().map_err(InputError::BadTiming)?;
    let on_path = path.path.eval(robot.gamma);
    if (0..n).any(|i| !((on_path.q[i] - robot.q[i]).abs() <= cfg.path_tolerance)) {
        return Err(InputError::OffPath);
    }
    let executing = expectation(robot, mode, path, stops, cfg).map_err(InputError::Inconsistent)?;
    if (0..n)
        .any(|i| !((robot.qd[i] - on_path.dq[i] * robot.gamma_dot).abs() <= cfg.speed_tolerance))
    {
        return Err(InputError::Inconsistent(Check::SpeedOffPath));
    }
    Ok(executing)
}

/// The human sample: form, order, age and range; whether it starts a new
/// session (`last`: the last accepted one's `(seq, stamp_ns)`).
fn human_sample(
    cfg: &CheckSettings,
    now: f64,
    human: &HumanState,
    last: Option<(u64, u64)>,
) -> Result<bool, InputError> {
    if human.version != CONTRACT_VERSION {
        return Err(InputError::WrongVersion(Source::Human));
    }
    if human.seq == 0 {
        return Err(InputError::ZeroSeq(Source::Human));
    }
    let human_restarted = order(last, human.seq, human.stamp_ns, Source::Human)?;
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
        if !(0.0..=cfg.max_human_radius).contains(&c.radius)
            || c.a
                .iter()
                .chain(c.b.iter())
                .any(|x| x.abs() > cfg.max_coordinate)
        {
            return Err(InputError::OutOfRange(Source::Human));
        }
    }
    Ok(human_restarted)
}
