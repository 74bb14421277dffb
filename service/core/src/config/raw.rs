//! The file as written: `config/service.toml` section by section, every
//! field required and unknown fields denied. The scalar settings are one
//! table (documentation, type, fallback, ranges: [`settings_table!`]); the
//! structured ones (`model`, `[realtime]`) are written by hand.

use super::error::ConfigError;
use super::table::settings_table;
use serde::Deserialize;

/// The file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawServiceConfig {
    /// Robot model file, relative to this file's folder (or absolute).
    pub model: String,
    /// Rates and reaction time.
    pub check: RawCheck,
    /// Safety-zone terms.
    pub zones: RawZones,
    /// Stop-time search.
    pub stop_time: RawStopTime,
    /// Input validation.
    pub inputs: RawInputs,
    /// Real-time settings of the daemon.
    pub realtime: RawRealtime,
}

/// `[realtime]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRealtime {
    /// Lock all present and future memory (`mlockall`).
    pub lock_memory: bool,
    /// SCHED_FIFO priority of the check thread, 1..=99; 0 leaves the
    /// scheduling as started (e.g. by the systemd unit).
    pub fifo_priority: u32,
    /// CPUs the daemon may run on; empty: any.
    pub cpu_affinity: Vec<u32>,
}

settings_table! {
    given r: RawServiceConfig;

    /// `[check]`.
    #[derive(Debug, Clone, Copy)]
    [check] RawCheck {
        /// Safety checks per second.
        rate_hz: f64 = f64::NAN, [1.0, 2000.0] "must be in 1..=2000 Hz";
        /// Controller setpoints per second (the verification grid).
        controller_rate_hz: f64 = f64::NAN,
            [10.0, 10_000.0] "must be in 10..=10000 Hz",
            [r.check.rate_hz, f64::INFINITY] "must not be below check.rate_hz";
        /// Reaction time t_r, s: from the check to the start of a stop.
        reaction_time: f64 = f64::NAN,
            [0.0, 1.0] "must be in 0..=1 s",
            [1.0 / r.check.rate_hz, f64::INFINITY]
            "must be at least one check period (1 / check.rate_hz): a stop a check \
             commands cannot start before the command can reach the controller";
    }

    /// `[zones]`.
    #[derive(Debug, Clone, Copy)]
    [zones] RawZones {
        /// Human speed v_h, m/s (ISO/TS 15066: 1.6).
        human_speed: f64 = f64::NAN,
            [f64::MIN_POSITIVE, 10.0]
            "must be in (0, 10] m/s: the zones grow with the human's speed; 0 would \
             assume a person who never moves";
        /// Perception and measurement error ξ, m.
        perception_error: f64 = f64::NAN,
            [0.0, 2.0]
            "must be in 0..=2 m: the tracker's and the measurement's error cannot be negative";
        /// Clearance a restart needs on the zones of the motion it starts, m.
        restart_margin: f64 = f64::NAN, [0.0, 2.0] "must be in 0..=2 m";
        /// How far after `t*` a law's motion is checked as a restart, s.
        restart_lookahead: f64 = f64::NAN,
            [1.0 / r.check.rate_hz, 10.0]
            "must be at least one check period (1 / check.rate_hz) and at most 10 s: every \
             restart must be checked by some check before its motion begins";
    }

    /// `[stop_time]`.
    #[derive(Debug, Clone)]
    [stop_time] RawStopTime {
        /// Weight w0 of the stop time.
        w0: f64 = 1.0, [f64::MIN_POSITIVE, 1e6] "must be > 0";
        /// Weight w1 of its change.
        w1: f64 = 0.0, [f64::MIN_POSITIVE, 1e6] "must be > 0";
        /// Worst-case stop time t_wc, s (fallback and initial value).
        worst_case: f64 = f64::NAN, [1e-3, 10.0] "must be in 0.001..=10 s";
        /// Shortest stop time considered, s.
        min: f64 = f64::NAN,
            [1e-4, r.stop_time.worst_case] "must be in 0.0001 s..=stop_time.worst_case";
        /// Candidate grid, s (at least).
        resolution: f64 = f64::NAN, [1e-5, 0.1] "must be in 1e-5..=0.1 s";
        /// Candidate grid relative to the previous stop time.
        relative_resolution: f64 = f64::NAN, [0.0, 0.1] "must be in 0..=0.1";
        /// Verifications allowed per check.
        max_verifications: u32 = 0, [1.0, 64.0] "must be in 1..=64";
        /// Work allowed per check, in robust torque evaluations (the work
        /// budget; every pass of a verification counts by its cost).
        work_budget: u32 = 0, [16.0, 100_000.0] "must be in 16..=100000";
        /// Utilisation the predictor aims at, in (0, 1].
        target_utilization: f64 = f64::NAN, [0.5, 1.0] "must be in 0.5..=1";
        /// `"all"` (position, speed, acceleration, jerk, robust torque) or
        /// `"torque"` (robust torque only, as published).
        limits: String = String::new();
        /// Also verify torque-rate limits.
        check_torque_rate: bool = false;
        /// The stop law: `"brake"` (jerk-limited) or `"quintic"` (the
        /// paper's).
        law: String = String::new();
    }

    /// `[inputs]`.
    #[derive(Debug, Clone, Copy)]
    [inputs] RawInputs {
        /// Oldest acceptable robot state, s.
        max_robot_age: f64 = 0.0, [1e-4, 1.0] "must be in 0.0001..=1 s";
        /// Oldest acceptable human sample, s.
        max_human_age: f64 = 0.0, [1e-4, 2.0] "must be in 0.0001..=2 s";
        /// Largest allowed distance between the reported joint positions and
        /// the path at the reported γ, rad (tracking error).
        path_tolerance: f64 = 0.0, [0.0, 1.0] "must be in 0..=1 rad";
        /// Largest allowed `|q̇ − q′(γ) γ̇|` (and `|q̇|` at rest), rad/s.
        speed_tolerance: f64 = 0.0, [0.0, 10.0] "must be in 0..=10 rad/s";
        /// Allowed `|γ − γ_expected|` beyond the timing tolerance.
        gamma_tolerance: f64 = 0.0, [0.0, 0.1] "must be in 0..=0.1";
        /// Allowed `|γ̇ − γ̇_expected|` beyond the timing tolerance, 1/s.
        rate_tolerance: f64 = 0.0, [0.0, 10.0] "must be in 0..=10 1/s";
        /// How far in time a state may lie from its stamp on its law, s.
        timing_tolerance: f64 = 0.0, [0.0, 0.1] "must be in 0..=0.1 s";
        /// Allowed `|Δq|` beyond `q̇_max Δt` between accepted states, rad.
        jump_tolerance: f64 = 0.0, [0.0, 1.0] "must be in 0..=1 rad";
        /// Allowed excess over the joint limits, rad (or rad/s for speeds).
        limit_tolerance: f64 = 0.0, [0.0, 1.0] "must be in 0..=1";
        /// Allowed clock skew: samples stamped up to this far in the future
        /// are accepted, s.
        max_future: f64 = 0.0, [0.0, 0.1] "must be in 0..=0.1 s";
        /// Largest human capsule radius accepted, m.
        max_human_radius: f64 = 0.0, [1e-3, 10.0] "must be in 0.001..=10 m";
        /// Largest coordinate magnitude of a human capsule end accepted, m.
        max_coordinate: f64 = 0.0, [1e-3, 1e4] "must be in 0.001..=10000 m";
    }
}
