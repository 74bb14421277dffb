//! The service configuration, two-stage: the raw file ([`super::raw`]),
//! validated into an immutable [`ServiceConfig`].

use super::error::ConfigError;
use super::raw::{RawCheck, RawInputs, RawRealtime, RawServiceConfig, RawStopTime, RawZones};
use crate::stop::{LimitSet, SearchConfig, VerifyConfig};
use ssm_shm_types::StopLaw;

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
        check: CheckSettings::from_sections(
            &RawCheck::fallback(),
            &RawZones::fallback(),
            &RawStopTime::fallback(),
            &RawInputs::fallback(),
            StopLaw::Brake,
            LimitSet::All,
        ),
        realtime: RealtimeConfig::default(),
    }
}

impl CheckSettings {
    /// From the sections of a file whose ranges hold (or of the fallback)
    /// and its parsed choices: the rates become periods, the stop-time
    /// settings the search's and the verification's.
    fn from_sections(
        c: &RawCheck,
        z: &RawZones,
        st: &RawStopTime,
        ip: &RawInputs,
        law: StopLaw,
        limits: LimitSet,
    ) -> Self {
        let dt = 1.0 / c.controller_rate_hz;
        CheckSettings {
            period: 1.0 / c.rate_hz,
            controller_dt: dt,
            reaction_time: c.reaction_time,
            human_speed: z.human_speed,
            perception_error: z.perception_error,
            restart_margin: z.restart_margin,
            restart_lookahead: z.restart_lookahead,
            search: SearchConfig {
                w0: st.w0,
                w1: st.w1,
                t_min: st.min,
                t_wc: st.worst_case,
                max_verifications: st.max_verifications,
                work_budget: st.work_budget,
                resolution: st.resolution,
                relative_resolution: st.relative_resolution,
                target: st.target_utilization,
                law,
            },
            verify: VerifyConfig {
                dt,
                limits,
                check_torque_rate: st.check_torque_rate,
            },
            max_robot_age: ip.max_robot_age,
            max_human_age: ip.max_human_age,
            path_tolerance: ip.path_tolerance,
            speed_tolerance: ip.speed_tolerance,
            gamma_tolerance: ip.gamma_tolerance,
            rate_tolerance: ip.rate_tolerance,
            timing_tolerance: ip.timing_tolerance,
            jump_tolerance: ip.jump_tolerance,
            limit_tolerance: ip.limit_tolerance,
            max_future: ip.max_future,
            max_human_radius: ip.max_human_radius,
            max_coordinate: ip.max_coordinate,
        }
    }
}

impl ServiceConfig {
    /// Parse and validate TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let raw: RawServiceConfig =
            toml::from_str(text).map_err(|e| ConfigError::Format(e.to_string()))?;
        Self::from_raw(&raw)
    }

    /// Validate: the ranges of `[check]`, `[zones]` and `[stop_time]`, its
    /// choices, `[realtime]`, the ranges of `[inputs]`; the first failure
    /// is the error.
    pub fn from_raw(r: &RawServiceConfig) -> Result<Self, ConfigError> {
        r.check.check_ranges(r)?;
        r.zones.check_ranges(r)?;
        let st = &r.stop_time;
        st.check_ranges(r)?;
        let law = StopLaw::parse(&st.law).ok_or_else(|| ConfigError::Choice {
            field: "stop_time.law",
            value: st.law.clone(),
            allowed: "\"brake\" or \"quintic\"",
        })?;
        let limits = LimitSet::parse(&st.limits).ok_or_else(|| ConfigError::Choice {
            field: "stop_time.limits",
            value: st.limits.clone(),
            allowed: "\"all\" or \"torque\"",
        })?;
        let realtime = realtime(&r.realtime)?;
        r.inputs.check_ranges(r)?;
        Ok(ServiceConfig {
            model: r.model.clone(),
            check: CheckSettings::from_sections(&r.check, &r.zones, st, &r.inputs, law, limits),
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
    fn s_22_shipped_settings_are_the_default_and_valid() {
        let sut = ServiceConfig::from_toml_str(SHIPPED).unwrap();
        assert_eq!(sut, ServiceConfig::default());
        assert!((sut.period - 0.005).abs() < 1e-15);
        assert!((sut.controller_dt - 0.001).abs() < 1e-15);
        assert_eq!(sut.verify.limits, LimitSet::All);
    }

    #[test]
    fn s_22_bad_setting_values_name_their_field() {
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
