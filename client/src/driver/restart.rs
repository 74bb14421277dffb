//! Step 2 at rest: the restart law, the mock controller's rule. It must
//! replace the hold law in the tick the robot comes to rest (a hold sent
//! and replaced within a check period may name states the service never
//! saw the path of), is re-timed when its ramp is a check period away (a
//! continue must answer it while it still holds), and is tried again
//! every check period should it fail. The law ([`restart_law`]) ramps
//! from where the robot rests back to the task's rate with
//! [`DriverConfig::restart_ramp`], a lead ahead:
//! `max(0.5 t_r, 2 rtt_p99 + check period)`, at most
//! [`DriverConfig::max_restart_lead`].

use super::DriverConfig;
use crate::controller::{self, ControllerCore};
use crate::ports::RoundTrip;
use crate::restart_law;

/// A restart law is due at `t`: at rest short of the path's end, and the
/// robot came to rest this tick, or the hold has stood a check period
/// since the last try, or the restart law's ramp is a check period away.
pub(super) fn due(
    core: &ControllerCore,
    came_to_rest: bool,
    t: f64,
    cfg: &DriverConfig,
    last_try: f64,
) -> bool {
    core.phase() == controller::Phase::Stopped
        && core.rest_gamma() < 1.0 - 1e-12
        && (came_to_rest
            || (core.holding() && t - last_try >= cfg.check_period)
            || (!core.holding() && core.published().0.eval(t + cfg.check_period).gamma_dot > 0.0))
}

/// How far ahead of now the restart law's ramp starts, s.
pub(super) fn lead(cfg: &DriverConfig, rtt: &RoundTrip) -> f64 {
    let ([_, p99_us, _, _], answered) = rtt.summary_us();
    let round_trip = if answered > 0 { 2e-6 * p99_us } else { 0.0 };
    (0.5 * cfg.reaction_time)
        .max(round_trip + cfg.check_period)
        .min(cfg.max_restart_lead)
}

/// Publish the restart law from the rest `core` stands at back to `rate`,
/// its ramp starting at `start`; a law that cannot be built is left out
/// (tried again when next due).
pub(super) fn offer(core: &mut ControllerCore, start: f64, rate: f64, cfg: &DriverConfig) {
    if let Ok(law) = restart_law(start, core.rest_gamma(), rate, cfg.restart_ramp, cfg.brake) {
        core.publish(law);
    }
}
