//! The service configuration, two-stage.

use crate::stop::{LimitSet, SearchConfig, VerifyConfig};
use serde::Deserialize;
use ssm_shm_types::StopLaw;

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

/// `[check]`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCheck {
    /// Safety checks per second.
    pub rate_hz: f64,
    /// Controller setpoints per second (the verification grid).
    pub controller_rate_hz: f64,
    /// Reaction time t_r, s: from the check to the start of a stop.
    pub reaction_time: f64,
}

/// `[zones]`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawZones {
    /// Human speed v_h, m/s (ISO/TS 15066: 1.6).
    pub human_speed: f64,
    /// Perception and measurement error ξ, m.
    pub perception_error: f64,
    /// Clearance a restart needs on the zones of the motion it starts, m.
    pub restart_margin: f64,
    /// How far after `t*` a law's motion is checked as a restart, s.
    pub restart_lookahead: f64,
}

/// `[stop_time]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStopTime {
    /// Weight w0 of the stop time.
    pub w0: f64,
    /// Weight w1 of its change.
    pub w1: f64,
    /// Worst-case stop time t_wc, s (fallback and initial value).
    pub worst_case: f64,
    /// Shortest stop time considered, s.
    pub min: f64,
    /// Candidate grid, s (at least).
    pub resolution: f64,
    /// Candidate grid relative to the previous stop time.
    pub relative_resolution: f64,
    /// Verifications allowed per check.
    pub max_verifications: u32,
    /// Work allowed per check, in robust torque evaluations (the work
    /// budget; every pass of a verification counts by its cost).
    pub work_budget: u32,
    /// Utilisation the predictor aims at, in (0, 1].
    pub target_utilization: f64,
    /// `"all"` (position, speed, acceleration, jerk, robust torque) or
    /// `"torque"` (robust torque only, as published).
    pub limits: String,
    /// Also verify torque-rate limits.
    pub check_torque_rate: bool,
    /// The stop law: `"brake"` (jerk-limited) or `"quintic"` (the
    /// paper's).
    pub law: String,
}

/// `[inputs]`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInputs {
    /// Oldest acceptable robot state, s.
    pub max_robot_age: f64,
    /// Oldest acceptable human sample, s.
    pub max_human_age: f64,
    /// Largest allowed distance between the reported joint positions and
    /// the path at the reported γ, rad (tracking error).
    pub path_tolerance: f64,
    /// Largest allowed `|q̇ − q′(γ) γ̇|` (and `|q̇|` at rest), rad/s.
    pub speed_tolerance: f64,
    /// Allowed `|γ − γ_expected|` beyond the timing tolerance.
    pub gamma_tolerance: f64,
    /// Allowed `|γ̇ − γ̇_expected|` beyond the timing tolerance, 1/s.
    pub rate_tolerance: f64,
    /// How far in time a state may lie from its stamp on its law, s.
    pub timing_tolerance: f64,
    /// Allowed `|Δq|` beyond `q̇_max Δt` between accepted states, rad.
    pub jump_tolerance: f64,
    /// Allowed excess over the joint limits, rad (or rad/s for speeds).
    pub limit_tolerance: f64,
    /// Allowed clock skew: samples stamped up to this far in the future
    /// are accepted, s.
    pub max_future: f64,
    /// Largest human capsule radius accepted, m.
    pub max_human_radius: f64,
    /// Largest coordinate magnitude of a human capsule end accepted, m.
    pub max_coordinate: f64,
}

/// A bad service configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Unreadable file.
    #[error("cannot read {path}")]
    Io {
        /// Path.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
    /// Not TOML, or unknown/missing field or wrong type (named).
    #[error("service config does not match the format: {0}")]
    Format(String),
    /// A text value that is not one of the choices.
    #[error("service config field `{field}` is \"{value}\": must be {allowed}")]
    Choice {
        /// Field path.
        field: &'static str,
        /// Value found.
        value: String,
        /// The choices.
        allowed: &'static str,
    },
    /// A value out of its range.
    #[error("service config field `{field}` is {value}: {why}")]
    Invalid {
        /// Field path.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What is allowed.
        why: &'static str,
    },
}

/// Validated settings: the check's ([`CheckSettings`], also reached
/// through `Deref`), the model file and the daemon's real-time settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceConfig {
    /// Robot model file (as written in the file).
    pub model: String,
    /// What the check uses.
    pub check: CheckSettings,
    /// Real-time settings of the daemon.
    pub realtime: RealtimeConfig,
}

impl core::ops::Deref for ServiceConfig {
    type Target = CheckSettings;
    fn deref(&self) -> &CheckSettings {
        &self.check
    }
}

impl core::ops::DerefMut for ServiceConfig {
    fn deref_mut(&mut self) -> &mut CheckSettings {
        &mut self.check
    }
}

/// The settings the safety check uses (the narrow type [`crate::check`]
/// takes): no file paths, no real-time settings.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckSettings {
    /// Check period, s.
    pub period: f64,
    /// Controller period, s.
    pub controller_dt: f64,
    /// t_r, s.
    pub reaction_time: f64,
    /// v_h, m/s.
    pub human_speed: f64,
    /// ξ, m.
    pub perception_error: f64,
    /// Clearance a restart needs on its zones, m.
    pub restart_margin: f64,
    /// Look-ahead of the restart check, s.
    pub restart_lookahead: f64,
    /// Stop-time search.
    pub search: SearchConfig,
    /// Verification.
    pub verify: VerifyConfig,
    /// Oldest robot state, s.
    pub max_robot_age: f64,
    /// Oldest human sample, s.
    pub max_human_age: f64,
    /// Path tracking tolerance, rad.
    pub path_tolerance: f64,
    /// Speed tracking tolerance, rad/s.
    pub speed_tolerance: f64,
    /// γ tolerance.
    pub gamma_tolerance: f64,
    /// γ̇ tolerance, 1/s.
    pub rate_tolerance: f64,
    /// Timing tolerance, s.
    pub timing_tolerance: f64,
    /// Continuity tolerance, rad.
    pub jump_tolerance: f64,
    /// Joint-limit tolerance.
    pub limit_tolerance: f64,
    /// Future tolerance, s.
    pub max_future: f64,
    /// Largest human capsule radius, m.
    pub max_human_radius: f64,
    /// Largest human capsule coordinate, m.
    pub max_coordinate: f64,
}

/// Real-time settings of the daemon, validated (see
/// `ssm_daemon::apply_realtime`).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RealtimeConfig {
    /// Lock all present and future memory.
    pub lock_memory: bool,
    /// SCHED_FIFO priority, 1..=99, or `None`: leave the scheduling as is.
    pub fifo_priority: Option<u8>,
    /// CPUs to run on (sorted, distinct, each < 1024); empty: any.
    pub cpu_affinity: Vec<u32>,
}

/// Largest CPU number accepted (`CPU_SETSIZE` − 1).
pub const MAX_CPU: u32 = 1023;

const SHIPPED: &str = include_str!("../../../../config/service.toml");

impl Default for ServiceConfig {
    /// The shipped `config/service.toml`.
    fn default() -> Self {
        // The shipped file is checked by a test; the fallback (all NaN,
        // rejected everywhere) is unreachable in a released build.
        Self::from_toml_str(SHIPPED).unwrap_or_else(|_| unreachable_shipped())
    }
}

#[cold]
fn unreachable_shipped() -> ServiceConfig {
    ServiceConfig {
        model: String::new(),
        check: CheckSettings {
            period: f64::NAN,
            controller_dt: f64::NAN,
            reaction_time: f64::NAN,
            human_speed: f64::NAN,
            perception_error: f64::NAN,
            restart_margin: f64::NAN,
            restart_lookahead: f64::NAN,
            search: SearchConfig {
                w0: 1.0,
                w1: 0.0,
                t_min: f64::NAN,
                t_wc: f64::NAN,
                max_verifications: 0,
                work_budget: 0,
                resolution: f64::NAN,
                relative_resolution: f64::NAN,
                target: f64::NAN,
                law: StopLaw::Brake,
            },
            verify: VerifyConfig {
                dt: f64::NAN,
                limits: LimitSet::All,
                check_torque_rate: false,
            },
            max_robot_age: 0.0,
            max_human_age: 0.0,
            path_tolerance: 0.0,
            speed_tolerance: 0.0,
            gamma_tolerance: 0.0,
            rate_tolerance: 0.0,
            timing_tolerance: 0.0,
            jump_tolerance: 0.0,
            limit_tolerance: 0.0,
            max_future: 0.0,
            max_human_radius: 0.0,
            max_coordinate: 0.0,
        },
        realtime: RealtimeConfig::default(),
    }
}

fn range(
    field: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    why: &'static str,
) -> Result<f64, ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(ConfigError::Invalid {
            field,
            value: v,
            why,
        })
    }
}

impl ServiceConfig {
    /// Parse and validate TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let raw: RawServiceConfig =
            toml::from_str(text).map_err(|e| ConfigError::Format(e.to_string()))?;
        Self::from_raw(&raw)
    }

    /// Validate.
    pub fn from_raw(r: &RawServiceConfig) -> Result<Self, ConfigError> {
        let rate = range(
            "check.rate_hz",
            r.check.rate_hz,
            1.0,
            2000.0,
            "must be in 1..=2000 Hz",
        )?;
        let crate_hz = range(
            "check.controller_rate_hz",
            r.check.controller_rate_hz,
            10.0,
            10_000.0,
            "must be in 10..=10000 Hz",
        )?;
        if crate_hz < rate {
            return Err(ConfigError::Invalid {
                field: "check.controller_rate_hz",
                value: crate_hz,
                why: "must not be below check.rate_hz",
            });
        }
        let t_r = range(
            "check.reaction_time",
            r.check.reaction_time,
            0.0,
            1.0,
            "must be in 0..=1 s",
        )?;
        if !(t_r >= 1.0 / rate) {
            return Err(ConfigError::Invalid {
                field: "check.reaction_time",
                value: t_r,
                why: "must be at least one check period (1 / check.rate_hz): a stop a check \
                      commands cannot start before the command can reach the controller",
            });
        }
        let v_h = range(
            "zones.human_speed",
            r.zones.human_speed,
            f64::MIN_POSITIVE,
            10.0,
            "must be in (0, 10] m/s: the zones grow with the human's speed; 0 would \
             assume a person who never moves",
        )?;
        let xi = range(
            "zones.perception_error",
            r.zones.perception_error,
            0.0,
            2.0,
            "must be in 0..=2 m: the tracker's and the measurement's error cannot be negative",
        )?;
        let restart_margin = range(
            "zones.restart_margin",
            r.zones.restart_margin,
            0.0,
            2.0,
            "must be in 0..=2 m",
        )?;
        let restart_lookahead = range(
            "zones.restart_lookahead",
            r.zones.restart_lookahead,
            1.0 / rate,
            10.0,
            "must be at least one check period (1 / check.rate_hz) and at most 10 s: every \
             restart must be checked by some check before its motion begins",
        )?;
        let st = &r.stop_time;
        let w0 = range("stop_time.w0", st.w0, f64::MIN_POSITIVE, 1e6, "must be > 0")?;
        let w1 = range("stop_time.w1", st.w1, f64::MIN_POSITIVE, 1e6, "must be > 0")?;
        let t_wc = range(
            "stop_time.worst_case",
            st.worst_case,
            1e-3,
            10.0,
            "must be in 0.001..=10 s",
        )?;
        let t_min = range(
            "stop_time.min",
            st.min,
            1e-4,
            t_wc,
            "must be in 0.0001 s..=stop_time.worst_case",
        )?;
        let res = range(
            "stop_time.resolution",
            st.resolution,
            1e-5,
            0.1,
            "must be in 1e-5..=0.1 s",
        )?;
        let rel_res = range(
            "stop_time.relative_resolution",
            st.relative_resolution,
            0.0,
            0.1,
            "must be in 0..=0.1",
        )?;
        if st.max_verifications == 0 || st.max_verifications > 64 {
            return Err(ConfigError::Invalid {
                field: "stop_time.max_verifications",
                value: f64::from(st.max_verifications),
                why: "must be in 1..=64",
            });
        }
        if !(16..=100_000).contains(&st.work_budget) {
            return Err(ConfigError::Invalid {
                field: "stop_time.work_budget",
                value: f64::from(st.work_budget),
                why: "must be in 16..=100000",
            });
        }
        let law = StopLaw::parse(&st.law).ok_or_else(|| ConfigError::Choice {
            field: "stop_time.law",
            value: st.law.clone(),
            allowed: "\"brake\" or \"quintic\"",
        })?;
        let target = range(
            "stop_time.target_utilization",
            st.target_utilization,
            0.5,
            1.0,
            "must be in 0.5..=1",
        )?;
        let limits = LimitSet::parse(&st.limits).ok_or_else(|| ConfigError::Choice {
            field: "stop_time.limits",
            value: st.limits.clone(),
            allowed: "\"all\" or \"torque\"",
        })?;
        let ip = &r.inputs;
        let dt = 1.0 / crate_hz;
        let realtime = realtime(&r.realtime)?;
        Ok(ServiceConfig {
            model: r.model.clone(),
            check: CheckSettings {
                period: 1.0 / rate,
                controller_dt: dt,
                reaction_time: t_r,
                human_speed: v_h,
                perception_error: xi,
                restart_margin,
                restart_lookahead,
                search: SearchConfig {
                    w0,
                    w1,
                    t_min,
                    t_wc,
                    max_verifications: st.max_verifications,
                    work_budget: st.work_budget,
                    resolution: res,
                    relative_resolution: rel_res,
                    target,
                    law,
                },
                verify: VerifyConfig {
                    dt,
                    limits,
                    check_torque_rate: st.check_torque_rate,
                },
                max_robot_age: range(
                    "inputs.max_robot_age",
                    ip.max_robot_age,
                    1e-4,
                    1.0,
                    "must be in 0.0001..=1 s",
                )?,
                max_human_age: range(
                    "inputs.max_human_age",
                    ip.max_human_age,
                    1e-4,
                    2.0,
                    "must be in 0.0001..=2 s",
                )?,
                path_tolerance: range(
                    "inputs.path_tolerance",
                    ip.path_tolerance,
                    0.0,
                    1.0,
                    "must be in 0..=1 rad",
                )?,
                speed_tolerance: range(
                    "inputs.speed_tolerance",
                    ip.speed_tolerance,
                    0.0,
                    10.0,
                    "must be in 0..=10 rad/s",
                )?,
                gamma_tolerance: range(
                    "inputs.gamma_tolerance",
                    ip.gamma_tolerance,
                    0.0,
                    0.1,
                    "must be in 0..=0.1",
                )?,
                rate_tolerance: range(
                    "inputs.rate_tolerance",
                    ip.rate_tolerance,
                    0.0,
                    10.0,
                    "must be in 0..=10 1/s",
                )?,
                timing_tolerance: range(
                    "inputs.timing_tolerance",
                    ip.timing_tolerance,
                    0.0,
                    0.1,
                    "must be in 0..=0.1 s",
                )?,
                jump_tolerance: range(
                    "inputs.jump_tolerance",
                    ip.jump_tolerance,
                    0.0,
                    1.0,
                    "must be in 0..=1 rad",
                )?,
                limit_tolerance: range(
                    "inputs.limit_tolerance",
                    ip.limit_tolerance,
                    0.0,
                    1.0,
                    "must be in 0..=1",
                )?,
                max_future: range(
                    "inputs.max_future",
                    ip.max_future,
                    0.0,
                    0.1,
                    "must be in 0..=0.1 s",
                )?,
                max_human_radius: range(
                    "inputs.max_human_radius",
                    ip.max_human_radius,
                    1e-3,
                    10.0,
                    "must be in 0.001..=10 m",
                )?,
                max_coordinate: range(
                    "inputs.max_coordinate",
                    ip.max_coordinate,
                    1e-3,
                    1e4,
                    "must be in 0.001..=10000 m",
                )?,
            },
            realtime,
        })
    }
}

fn realtime(r: &RawRealtime) -> Result<RealtimeConfig, ConfigError> {
    let fifo_priority = match u8::try_from(r.fifo_priority) {
        Ok(0) => None,
        Ok(p) if p <= 99 => Some(p),
        _ => {
            return Err(ConfigError::Invalid {
                field: "realtime.fifo_priority",
                value: f64::from(r.fifo_priority),
                why: "must be in 0..=99 (0: leave the scheduling as started)",
            });
        }
    };
    let mut cpus = r.cpu_affinity.clone();
    cpus.sort_unstable();
    for (i, &c) in cpus.iter().enumerate() {
        if c > MAX_CPU {
            return Err(ConfigError::Invalid {
                field: "realtime.cpu_affinity",
                value: f64::from(c),
                why: "CPU numbers must be in 0..=1023",
            });
        }
        if i > 0 && cpus[i - 1] == c {
            return Err(ConfigError::Invalid {
                field: "realtime.cpu_affinity",
                value: f64::from(c),
                why: "lists a CPU twice",
            });
        }
    }
    Ok(RealtimeConfig {
        lock_memory: r.lock_memory,
        fifo_priority,
        cpu_affinity: cpus,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_file_is_the_default_and_valid() {
        let sut = ServiceConfig::from_toml_str(SHIPPED).unwrap();
        assert_eq!(sut, ServiceConfig::default());
        assert!((sut.period - 0.005).abs() < 1e-15);
        assert!((sut.controller_dt - 0.001).abs() < 1e-15);
        assert_eq!(sut.verify.limits, LimitSet::All);
    }

    #[test]
    fn bad_values_name_their_field() {
        let cases = [
            ("rate_hz = 200.0", "rate_hz = -5.0", "check.rate_hz"),
            (
                "reaction_time = 0.010",
                "reaction_time = nan",
                "check.reaction_time",
            ),
            ("w1 = 0.5", "w1 = 0.0", "stop_time.w1"),
            ("min = 0.002", "min = 0.9", "stop_time.min"),
            (
                "max_verifications = 8",
                "max_verifications = 0",
                "stop_time.max_verifications",
            ),
            (
                "controller_rate_hz = 1000.0",
                "controller_rate_hz = 100.0",
                "check.controller_rate_hz",
            ),
            (
                "fifo_priority = 0",
                "fifo_priority = 100",
                "realtime.fifo_priority",
            ),
            (
                "cpu_affinity = []",
                "cpu_affinity = [1, 1]",
                "realtime.cpu_affinity",
            ),
            (
                "cpu_affinity = []",
                "cpu_affinity = [4096]",
                "realtime.cpu_affinity",
            ),
            ("limits = \"all\"", "limits = \"jerk\"", "stop_time.limits"),
            (
                "max_human_age = 0.5",
                "max_human_age = 3.0",
                "inputs.max_human_age",
            ),
            (
                "speed_tolerance = 0.05",
                "speed_tolerance = -1",
                "inputs.speed_tolerance",
            ),
            (
                "timing_tolerance = 0.001",
                "timing_tolerance = nan",
                "inputs.timing_tolerance",
            ),
            (
                "jump_tolerance = 0.01",
                "jump_tolerance = 2.0",
                "inputs.jump_tolerance",
            ),
            (
                "max_human_radius = 2.0",
                "max_human_radius = 0.0",
                "inputs.max_human_radius",
            ),
            // A person who never moves, a negative perception error, a
            // reaction shorter than one check period: refused.
            (
                "human_speed = 1.6",
                "human_speed = 0.0",
                "zones.human_speed",
            ),
            (
                "human_speed = 1.6",
                "human_speed = -1.6",
                "zones.human_speed",
            ),
            (
                "perception_error = 0.10",
                "perception_error = -0.01",
                "zones.perception_error",
            ),
            (
                "reaction_time = 0.010",
                "reaction_time = 0.004",
                "check.reaction_time",
            ),
            (
                "restart_lookahead = 0.5",
                "restart_lookahead = 0.001",
                "zones.restart_lookahead",
            ),
            (
                "restart_margin = 0.05",
                "restart_margin = -0.1",
                "zones.restart_margin",
            ),
            ("law = \"brake\"", "law = \"cubic\"", "stop_time.law"),
            (
                "work_budget = 320",
                "work_budget = 8",
                "stop_time.work_budget",
            ),
        ];
        for (from, to, field) in cases {
            assert!(SHIPPED.contains(from), "{from}");
            let e = ServiceConfig::from_toml_str(&SHIPPED.replacen(from, to, 1)).unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
        }
        let e =
            ServiceConfig::from_toml_str(&SHIPPED.replacen("[zones]\n", "[zones]\nspeed = 1\n", 1))
                .unwrap_err();
        assert!(e.to_string().contains("speed"), "{e}");
        let e =
            ServiceConfig::from_toml_str(&SHIPPED.replacen("human_speed = 1.6", "# removed", 1))
                .unwrap_err();
        assert!(e.to_string().contains("human_speed"), "{e}");
    }
}
