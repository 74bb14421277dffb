//! What the steps of a tick hand on to each other: the checked inputs
//! ([`TickInput`]) and step 2's decision ([`Decision`]). Plain data, so
//! that the steps import it and not each other.

use super::Phase;
use ssm_shm_types::{SafetyCommand, TimingLaw, TimingPoint};

/// What a tick was given, once checked, and the command it read.
#[derive(Debug, Clone, Copy)]
pub(super) struct TickInput<'a> {
    /// The tick's time, ns (`CLOCK_MONOTONIC`).
    pub(super) now_ns: u64,
    /// The newest command, if not handled at an earlier tick.
    pub(super) fresh: Option<SafetyCommand>,
    /// Measured joint positions (`None`: the setpoint's).
    pub(super) measured_q: Option<&'a [f64]>,
    /// Measured joint speeds (`None`: the setpoint's).
    pub(super) measured_qd: Option<&'a [f64]>,
}

/// What step 2 decided: the law and id the state refers to, the timing
/// point to execute, the phase after the tick and whether a stop engaged.
#[derive(Debug, Clone, Copy)]
pub(super) struct Decision {
    /// The published law (the path message's timing).
    pub(super) law: TimingLaw,
    /// Its path id.
    pub(super) id: u64,
    /// `γ, γ̇, γ̈` now.
    pub(super) point: TimingPoint,
    /// Phase after this tick.
    pub(super) phase: Phase,
    /// A stop (commanded or own) engaged at this tick.
    pub(super) stop_engaged: bool,
}
