//! The messages exchanged over shared memory: plain `#[repr(C)]` data,
//! fixed size, every field a number or a fixed array. Each carries
//! [`CONTRACT_VERSION`]; a receiver rejects any other version.
//!
//! Time stamps (`stamp_ns`) are `u64` nanoseconds of `CLOCK_MONOTONIC`
//! (shared by all processes on the machine). The times inside a path
//! message's timing law and a command's stop plan, and `t_wc`, are `f64`
//! seconds of the same clock (`stamp_ns · 1e-9`). Lengths are metres,
//! joint positions radians, `γ` is dimensionless.

use crate::path::JointPath;
use crate::stop::StopPlan;
use crate::timing::TimingLaw;
use crate::{MAX_DOF, MAX_SSL};
use iceoryx2::prelude::ZeroCopySend;

/// Version of this contract; bump on any change of a message layout or
/// meaning.
pub const CONTRACT_VERSION: u32 = 3;

/// Capacity of the human capsule list.
pub const MAX_HUMAN_CAPSULES: usize = 16;

/// What the controller is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum RobotMode {
    /// Following the timing law of the current path message.
    Following = 0,
    /// Executing a stop plan.
    Stopping = 1,
    /// At rest after a stop, waiting to restart.
    Stopped = 2,
}

impl RobotMode {
    /// From the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Following),
            1 => Some(Self::Stopping),
            2 => Some(Self::Stopped),
            _ => None,
        }
    }
}

/// The robot's state, published by the controller at every tick (1 kHz).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::RobotState::v3")]
pub struct RobotState {
    /// [`CONTRACT_VERSION`].
    pub version: u32,
    /// [`RobotMode`] as `u32`.
    pub mode: u32,
    /// Joints in use (the model's DOF); `q` and `qd` beyond it are zero.
    pub dof: u32,
    /// Padding (zero).
    pub reserved: u32,
    /// Sequence number (a count), +1 per sample.
    pub seq: u64,
    /// Sample time, ns of `CLOCK_MONOTONIC` (`u64`). Also fixes the
    /// controller's tick grid.
    pub stamp_ns: u64,
    /// Id of the path message the robot follows.
    pub path_id: u64,
    /// Joint positions, rad (the first `dof`).
    pub q: [f64; MAX_DOF],
    /// Joint velocities, rad/s (the first `dof`).
    pub qd: [f64; MAX_DOF],
    /// Path coordinate γ (dimensionless, `[0, 1]`).
    pub gamma: f64,
    /// γ̇, 1/s.
    pub gamma_dot: f64,
    /// γ̈, 1/s².
    pub gamma_ddot: f64,
}

impl RobotState {
    /// The state of a robot exactly at `point` of `path` (path message
    /// `path_id`), in `mode`: `q = q(γ)`, `q̇ = q′(γ) γ̇`, and the point's
    /// `γ, γ̇, γ̈`. The one builder of a state from a path point, for every
    /// controller, mock and simulator (what the check predicts from).
    pub fn at_path_point(
        mode: RobotMode,
        seq: u64,
        stamp_ns: u64,
        path_id: u64,
        path: &JointPath,
        point: &crate::timing::TimingPoint,
    ) -> Self {
        let p = path.eval(point.gamma);
        Self {
            version: CONTRACT_VERSION,
            mode: mode as u32,
            dof: path.dof,
            reserved: 0,
            seq,
            stamp_ns,
            path_id,
            q: p.q,
            qd: core::array::from_fn(|i| p.dq[i] * point.gamma_dot),
            gamma: point.gamma,
            gamma_dot: point.gamma_dot,
            gamma_ddot: point.gamma_ddot,
        }
    }
}

/// The path and the timing law the robot follows when allowed to continue.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::PathMessage::v3")]
pub struct PathMessage {
    /// [`CONTRACT_VERSION`].
    pub version: u32,
    /// Padding (zero).
    pub reserved: u32,
    /// Id, changed whenever path or law change.
    pub id: u64,
    /// Publication time, ns of `CLOCK_MONOTONIC`.
    pub stamp_ns: u64,
    /// `q(γ)`, rad.
    pub path: JointPath,
    /// `γ(t)`, `t` in seconds of `CLOCK_MONOTONIC` (`stamp_ns · 1e-9`).
    pub timing: TimingLaw,
}

/// A capsule: segment `[a, b]` inflated by `radius` (base frame, m).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::Capsule::v1")]
pub struct Capsule {
    /// First end `(x, y, z)`, m (robot base frame).
    pub a: [f64; 3],
    /// Second end `(x, y, z)`, m (robot base frame).
    pub b: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// The human tracker's sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::HumanState::v3")]
pub struct HumanState {
    /// [`CONTRACT_VERSION`].
    pub version: u32,
    /// Capsules in use (≤ [`MAX_HUMAN_CAPSULES`]).
    pub count: u32,
    /// Sequence number (a count), +1 per sample.
    pub seq: u64,
    /// Sample time, ns of `CLOCK_MONOTONIC`.
    pub stamp_ns: u64,
    /// The capsules (the first `count` are used).
    pub capsules: [Capsule; MAX_HUMAN_CAPSULES],
}

/// What the controller must do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Action {
    /// Follow the timing law.
    Continue = 0,
    /// Stop: with the plan if `plan_valid`, else on your own with `t_wc`.
    Stop = 1,
}

/// Why the command is what it is.
///
/// Wire value 2 is not used since contract version 3 (it was
/// `verification_fallback`, a continue without a verified stop: a check
/// that verifies none now answers stop, [`Reason::NoVerifiedStop`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Reason {
    /// No danger, and a stop verified in this check; continue.
    Clear = 0,
    /// A human is inside a safety zone while the robot moves.
    Danger = 1,
    /// An input is missing or older than allowed.
    StaleInput = 3,
    /// An input is malformed, out of range or inconsistent.
    InvalidInput = 4,
    /// A sample's stamp went back, or its sequence number went back
    /// without a newer stamp (a replayed or reordered sample; a publisher
    /// that restarts with a lower `seq` and a newer stamp is a new
    /// session, not out of order).
    OutOfOrder = 5,
    /// An input carries another contract version.
    WrongVersion = 6,
    /// The robot refers to a path the service has not received.
    UnknownPath = 7,
    /// The robot is at rest and its law holds it there (no restart
    /// asked, or the restart's zones are clear): continue.
    RobotAtRest = 8,
    /// No stop verified in this check: stop, with the most recent
    /// verified plan the controller can still take
    /// ([`FLAG_EARLIER_PLAN`]), else the longest plan ([`FLAG_FALLBACK`]).
    NoVerifiedStop = 9,
    /// The robot is at rest and the restart it asks for would move it into
    /// an occupied zone (or no stop of that motion verifies): it stays at
    /// rest.
    DangerAtRest = 10,
    /// The robot executes a stop (commanded or its own); the plan is the
    /// one it executes and the zones are that plan's.
    RobotStopping = 11,
}

impl Reason {
    /// Lower-case name, for logs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Reason::Clear => "clear",
            Reason::Danger => "danger",
            Reason::StaleInput => "stale_input",
            Reason::InvalidInput => "invalid_input",
            Reason::OutOfOrder => "out_of_order",
            Reason::WrongVersion => "wrong_version",
            Reason::UnknownPath => "unknown_path",
            Reason::RobotAtRest => "robot_at_rest",
            Reason::NoVerifiedStop => "no_verified_stop",
            Reason::DangerAtRest => "danger_at_rest",
            Reason::RobotStopping => "robot_stopping",
        }
    }

    /// From the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        Self::ALL.iter().copied().find(|r| *r as u32 == v)
    }

    /// One more than the largest wire value (an array indexed by it).
    pub const WIRE_SLOTS: usize = Reason::RobotStopping as usize + 1;

    /// All reasons, in wire order.
    pub const ALL: [Reason; 11] = [
        Reason::Clear,
        Reason::Danger,
        Reason::StaleInput,
        Reason::InvalidInput,
        Reason::OutOfOrder,
        Reason::WrongVersion,
        Reason::UnknownPath,
        Reason::RobotAtRest,
        Reason::NoVerifiedStop,
        Reason::DangerAtRest,
        Reason::RobotStopping,
    ];
}

/// The service's command, one per safety check.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("ssm::SafetyCommand::v3")]
pub struct SafetyCommand {
    /// [`CONTRACT_VERSION`].
    pub version: u32,
    /// [`Action`] as `u32`.
    pub action: u32,
    /// [`Reason`] as `u32`.
    pub reason: u32,
    /// 1 if `plan` is a verified plan for the current path, else 0.
    pub plan_valid: u32,
    /// Sequence number of the command (a count), +1 per check.
    pub seq: u64,
    /// Time of the check `t0`, ns of `CLOCK_MONOTONIC` (the plan's `t*`
    /// is `t0 · 1e-9 + t_r` in seconds).
    pub stamp_ns: u64,
    /// Sequence number of the robot state it answers (0 if none).
    pub state_seq: u64,
    /// Id of the path the plan refers to: the path message of the accepted
    /// inputs (0 when they were rejected).
    pub path_id: u64,
    /// Sequence number of the human sample it read (0 if none), as
    /// `state_seq` is the robot state's.
    pub human_seq: u64,
    /// The stop plan verified at this check, engaged or not (`t*` in
    /// seconds of `CLOCK_MONOTONIC`, `t_s` in seconds).
    pub plan: StopPlan,
    /// Worst-case stop time, s (a duration): for stopping on one's own.
    pub t_wc: f64,
    /// Safety-zone radii `r_SZ,k`, m (the first `num_radii`, one per robot
    /// capsule of the model; zero beyond).
    pub radii: [f64; MAX_SSL],
    /// Smallest `d − r_SZ,k − r_h,j` over all capsule pairs, m (negative:
    /// inside a zone). `f64::MAX` when the human sample holds no capsule
    /// (nobody to be near); NaN when the check computed none (its inputs
    /// were rejected, or its numbers came out non-finite): no clearance is
    /// claimed, which is not "no human seen".
    pub min_clearance: f64,
    /// Bit 0 ([`FLAG_FALLBACK`]): the plan is not verified (the longest
    /// plan, reason `no_verified_stop`). Bit 1 ([`FLAG_EARLIER_PLAN`]): the
    /// plan was verified by an earlier check.
    pub flags: u32,
    /// Radii in use: the model's robot capsules.
    pub num_radii: u32,
}

/// [`SafetyCommand::flags`]: the plan is not verified (no stop verified,
/// and no earlier verified plan the controller can still take: the
/// longest plan that neither reverses nor leaves the path, with `t_wc`).
pub const FLAG_FALLBACK: u32 = 1;

/// [`SafetyCommand::flags`]: this check verified no stop, and the plan is
/// the most recent one an earlier check verified whose `t*` is still
/// ahead (reason `no_verified_stop`).
pub const FLAG_EARLIER_PLAN: u32 = 2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timing::TimingPoint;

    /// `q̇` of the built state is the time derivative of `q(γ(t))` for
    /// `γ(t) = γ₀ + γ̇ t` (central difference, independent of `q′`).
    #[test]
    fn a_state_at_a_path_point_moves_as_its_path_says() {
        let w = [[0.0; 7], [0.5, -0.3, 0.2, -1.0, 0.1, 0.7, -0.4]];
        let path = JointPath::rest_to_rest(&w).unwrap();
        let (g, gd, gdd) = (0.37, 0.8, -0.2);
        let point = TimingPoint {
            gamma: g,
            gamma_dot: gd,
            gamma_ddot: gdd,
            gamma_dddot: 0.0,
        };
        let s = RobotState::at_path_point(RobotMode::Stopping, 5, 7, 9, &path, &point);
        assert_eq!(
            (s.version, s.mode, s.seq, s.stamp_ns, s.path_id),
            (CONTRACT_VERSION, 1, 5, 7, 9)
        );
        assert_eq!(s.dof, 7);
        assert_eq!(s.q[7], 0.0);
        assert_eq!((s.gamma, s.gamma_dot, s.gamma_ddot), (g, gd, gdd));
        assert_eq!(s.q, path.eval(g).q);
        let h = 1e-6;
        let (a, b) = (path.eval(g - gd * h).q, path.eval(g + gd * h).q);
        for i in 0..7 {
            let fd = (b[i] - a[i]) / (2.0 * h);
            assert!(
                (s.qd[i] - fd).abs() < 1e-6,
                "joint {i}: {} vs {fd}",
                s.qd[i]
            );
        }
    }
}
