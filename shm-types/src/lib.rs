//! The contract between the safety service and its peers (controller,
//! human tracker, tools).
//!
//! Everything both sides must agree on bit for bit lives here: the sizes of
//! the fixed arrays, the joint-space [`JointPath`] `q(γ)`, the
//! [`TimingLaw`] `γ(t)`, and the [`StopPlan`] (the jerk-limited brake, or
//! the quintic of the method: docs/method.md §2), all `#[repr(C)]` plain data evaluated without
//! allocation, so that the controller executes exactly the stop the
//! service verified.
//!
//! One clock, two units: every time is `CLOCK_MONOTONIC` (shared by all
//! processes on the machine). Message stamps (`stamp_ns`) are `u64`
//! nanoseconds; the times inside a timing law, a stop plan and a command
//! (`TimingLaw::breaks`, `StopPlan::t_star`, `StopPlan::t_s`,
//! `SafetyCommand::t_wc`) are `f64` seconds of the same clock,
//! `t = stamp_ns · 1e-9` (durations in seconds). `docs/contract.md` is
//! the contract as a document.
//!
//! ```
//! use ssm_shm_types::{JointPath, StopPlan, TimingLaw};
//! let w = [[0.0; 7], [0.5; 7]]; // two waypoints of a 7-joint arm
//! let path = JointPath::rest_to_rest(&w).unwrap();
//! let law = TimingLaw::to_rest(10.0, 11.8, 12.2).unwrap();
//! let now = law.eval(11.0);
//! let plan = StopPlan::new(11.0, now.gamma, now.gamma_dot, now.gamma_ddot, 0.2);
//! let end = plan.eval(11.2); // t* + t_s: at rest
//! assert_eq!(end.gamma_dot, 0.0);
//! assert!((path.eval(end.gamma).q[0] - 0.25).abs() < 0.1);
//! ```
#![deny(missing_docs)]
#![no_std]

extern crate alloc;

pub mod brake;
mod messages;
mod own_stop;
mod path;
mod poly;
pub mod services;
mod stop;
mod timing;

pub use messages::{
    Action, CONTRACT_VERSION, Capsule, FLAG_EARLIER_PLAN, FLAG_FALLBACK, HumanState,
    MAX_HUMAN_CAPSULES, PathMessage, Reason, RobotMode, RobotState, SafetyCommand,
};
pub use own_stop::{own_stop_plan, stop_point};
pub use path::{JointPath, MAX_PATH_SEGMENTS, MAX_TERM, MIN_SEGMENT, PathError, PathPoint};
pub use poly::POLY_COEFFS;
pub use stop::{PlanError, REVERSAL_ROUNDING, StopLaw, StopPlan};
pub use timing::{GAMMA_ROUNDING, MAX_TIMING_SEGMENTS, TimingLaw, TimingPoint};

/// Most actuated joints of a monitored arm.
///
/// Every joint-space array in the messages and in the safety core has this
/// capacity; a message says how many of its entries are used (its `dof`),
/// the rest are zero. A robot file with more joints is rejected at load
/// time.
pub const MAX_DOF: usize = 8;

/// `values` (a robot's joints) as a joint-space array: zero beyond them;
/// entries beyond [`MAX_DOF`] are dropped.
pub fn pad(values: &[f64]) -> [f64; MAX_DOF] {
    let mut out = [0.0; MAX_DOF];
    for (o, v) in out.iter_mut().zip(values) {
        *o = *v;
    }
    out
}

/// Most robot sphere-swept lines (capsules) that form the safety zones.
pub const MAX_SSL: usize = 12;

// The layouts are part of the contract (iceoryx2 also checks size and
// alignment when a port opens a service): a change here is a change of
// `CONTRACT_VERSION` and of the `::vN` suffix of the type names.
const _: () = {
    use core::mem::{align_of, size_of};
    assert!(size_of::<StopPlan>() == 96);
    assert!(size_of::<Capsule>() == 56);
    assert!(size_of::<JointPath>() == 6288);
    assert!(size_of::<TimingLaw>() == 912);
    assert!(size_of::<RobotState>() == 192);
    assert!(size_of::<PathMessage>() == 7224);
    assert!(size_of::<HumanState>() == 920);
    assert!(size_of::<SafetyCommand>() == 272);
    assert!(align_of::<RobotState>() == 8);
    assert!(align_of::<PathMessage>() == 8);
    assert!(align_of::<HumanState>() == 8);
    assert!(align_of::<SafetyCommand>() == 8);
};
