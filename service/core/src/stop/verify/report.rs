//! What a verification finds: the limits, the first violation, the
//! utilisations, and how they are recorded.

use ssm_shm_types::MAX_DOF;

/// Which limit a violation concerns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Joint torque.
    Torque,
    /// Joint position range.
    Position,
    /// Joint speed.
    Speed,
    /// Joint acceleration.
    Acceleration,
    /// Joint jerk.
    Jerk,
    /// Joint torque rate.
    TorqueRate,
    /// The stop would run backwards along the path.
    Reversal,
    /// The stop would end beyond the end of the path.
    PathEnd,
    /// The check's work budget of torque evaluations ran out before the
    /// plan was verified (not verified, so treated as infeasible).
    Budget,
}

impl Limit {
    /// Lower-case name, for reports.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Torque => "torque",
            Limit::Position => "position",
            Limit::Speed => "speed",
            Limit::Acceleration => "acceleration",
            Limit::Jerk => "jerk",
            Limit::TorqueRate => "torque_rate",
            Limit::Reversal => "reversal",
            Limit::PathEnd => "path_end",
            Limit::Budget => "budget",
        }
    }
}

/// Which limits a stop is verified against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitSet {
    /// Joint position range, speed, acceleration and jerk, and the robust
    /// torque: a stop the robot's motion interface accepts (the default).
    All,
    /// The robust torque only: the method as published.
    Torque,
}

impl LimitSet {
    /// From its name (`"all"`, `"torque"`).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "all" => Some(LimitSet::All),
            "torque" => Some(LimitSet::Torque),
            _ => None,
        }
    }

    /// The name in the settings file and reports.
    pub fn name(self) -> &'static str {
        match self {
            LimitSet::All => "all",
            LimitSet::Torque => "torque",
        }
    }
}

/// The first limit found exceeded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Start of the interval (or the setpoint) where it was found, s.
    pub t: f64,
    /// Joint (0-based).
    pub joint: usize,
    /// Which limit.
    pub limit: Limit,
    /// Value ÷ limit (> 1).
    pub ratio: f64,
}

/// Result of verifying one plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Every checked limit holds at every instant.
    pub feasible: bool,
    /// Per joint: largest robust torque ÷ torque limit over the intervals
    /// checked (all of them unless the check stopped early).
    pub torque_util: [f64; MAX_DOF],
    /// Per joint: the largest of the torque, acceleration and jerk
    /// utilisations (the ones a longer stop lowers), for the search.
    pub joint_util: [f64; MAX_DOF],
    /// Largest ratio over all checked limits and joints.
    pub utilization: f64,
    /// Intervals of the stop (between setpoints, from `t*`, to the end).
    pub intervals: u32,
    /// Points whose robust torque was evaluated.
    pub setpoints: u32,
    /// Work done, in sub-units of [`crate::stop::work`] (every pass).
    pub work: u32,
    /// Refinement level, the larger of the kinematic and the torque
    /// passes' (each refines by its own margins): points `dt / 2^level` apart.
    pub level: u32,
    /// The largest margin added, as a share of its limit.
    pub margin_share: f64,
    /// The first violation, if any.
    pub violation: Option<Violation>,
}

impl Verification {
    /// Nothing checked yet: feasible, no utilisation, no work.
    pub(super) fn new() -> Self {
        Self {
            feasible: true,
            torque_util: [0.0; MAX_DOF],
            joint_util: [0.0; MAX_DOF],
            utilization: 0.0,
            intervals: 0,
            setpoints: 0,
            work: 0,
            level: 0,
            margin_share: 0.0,
            violation: None,
        }
    }

    /// Record `ratio` for `joint`/`limit` at `t`; false if it violates.
    #[inline]
    pub(super) fn note(&mut self, ratio: f64, joint: usize, limit: Limit, t: f64) -> bool {
        self.utilization = self.utilization.max(ratio);
        if ratio.is_nan() || ratio > 1.0 {
            self.feasible = false;
            if self.violation.is_none() {
                self.violation = Some(Violation {
                    t,
                    joint,
                    limit,
                    ratio,
                });
            }
            return false;
        }
        true
    }

    /// Charge `w` sub-units of work (at `t`) against `budget`: false, and
    /// the plan not verified ([`Limit::Budget`]), if it would exceed it (a
    /// pass that would is not run).
    pub(super) fn charge(&mut self, budget: u32, w: u32, t: f64) -> bool {
        if self.work.saturating_add(w) <= budget {
            self.work += w;
            return true;
        }
        self.feasible = false;
        if self.violation.is_none() {
            self.violation = Some(Violation {
                t,
                joint: 0,
                limit: Limit::Budget,
                ratio: f64::INFINITY,
            });
        }
        false
    }
}
