//! The driver's settings and their check. [`DriverConfig`] is also the C
//! API's settings struct (`SsmConfig` in `include/ssm_client.h`): cbindgen
//! reads this file beside `src/ffi.rs` (`tests/header.rs`) and renames it
//! (`cbindgen.toml`). Keep every field C-compatible (`f64`); a field added
//! here is a field of the C struct.
//!
//! Only [`DriverConfig`] may be `pub` and C-shaped here: cbindgen exports
//! every public constant and `#[repr(C)]` type of this file.

use super::{BRAKE_TIME, DriverError};

/// The controller's settings; the times are s. The defaults (Rust:
/// [`Default`]; C: `ssm_config_default`, or NULL to `ssm_controller_open`)
/// are the values of `config/service.toml` and the mock controller.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverConfig {
    /// Own stop duration `t_wc` (shorter where it would reverse or leave
    /// the path). 0 (the default) takes the service's from its commands; a
    /// value > 0 must be the service's `stop_time.worst_case`, else the
    /// controller does not start (`DriverError::WorstCase`, C:
    /// `SSM_STATUS_WORST_CASE`).
    pub t_wc: f64,
    /// The service's check period, `1 / check.rate_hz`: 0.005.
    pub check_period: f64,
    /// The service's reaction time `t_r` (`check.reaction_time`): 0.010.
    pub reaction_time: f64,
    /// Own stop this long after a command without a plan (a plan covers
    /// the robot until its `t*`): `max(4 check periods, t_r)` = 0.02.
    pub watchdog_timeout: f64,
    /// The restart law's ramp from rest back to the task's rate: 1.0. The
    /// service checks the robot can follow it.
    pub restart_ramp: f64,
    /// The laws' final brake over the hold at the last waypoint
    /// (`BRAKE_TIME`): 0.1.
    pub brake: f64,
    /// A task's law starts this long after the service's first
    /// *continue* (or after the tick that takes a next task): 0.2.
    pub start_delay: f64,
    /// The path message is sent again this often (and on every new id):
    /// 0.1.
    pub path_period: f64,
    /// The longest lead of a restart law's ramp (a slower round trip, a
    /// stalled service, waits for the service instead): 0.25.
    pub max_restart_lead: f64,
}

impl Default for DriverConfig {
    fn default() -> Self {
        Self {
            t_wc: 0.0,
            check_period: 0.005,
            reaction_time: 0.010,
            watchdog_timeout: 0.02,
            restart_ramp: 1.0,
            brake: BRAKE_TIME,
            start_delay: 0.2,
            path_period: 0.1,
            max_restart_lead: 0.25,
        }
    }
}

impl DriverConfig {
    /// Every field finite and positive (`t_wc` may be 0: the service's).
    pub fn validate(&self) -> Result<(), DriverError> {
        if !(self.t_wc == 0.0 || (self.t_wc > 0.0 && self.t_wc < 1e6)) {
            return Err(DriverError::Config {
                field: "t_wc",
                value: self.t_wc,
            });
        }
        let fields = [
            ("check_period", self.check_period),
            ("reaction_time", self.reaction_time),
            ("watchdog_timeout", self.watchdog_timeout),
            ("restart_ramp", self.restart_ramp),
            ("brake", self.brake),
            ("start_delay", self.start_delay),
            ("path_period", self.path_period),
            ("max_restart_lead", self.max_restart_lead),
        ];
        for (field, value) in fields {
            if !(value > 0.0 && value < 1e6) {
                return Err(DriverError::Config { field, value });
            }
        }
        Ok(())
    }
}
