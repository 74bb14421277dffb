//! Step 2 of the tick before the task runs (contract §9): the robot
//! stands at the task's start on a hold law until the service answers one
//! of its states with *continue*; then the controller takes the service's
//! `t_wc` (or does not start, when the settings name another) and starts
//! the task's law [`DriverConfig::start_delay`] later, under the next id.

use super::step::Decision;
use super::{Driver, DriverConfig, DriverError, Phase, Stage, task::TaskSpec};
use crate::controller::ControllerCore;
use ssm_shm_types::{Action, SafetyCommand};

/// Where the start-up stands after this tick's command.
// Boxing the decision would allocate in the tick.
#[allow(clippy::large_enum_variant)]
pub(super) enum StartUp {
    /// No answer yet: publish this (the hold at the start).
    Waiting(Decision),
    /// The service answered with this tick's command: the state machine
    /// runs from now, the command consumed.
    Answered,
    /// The start-up was over before this tick.
    Done,
}

impl Driver {
    /// The start-up's step at `t` with this tick's `fresh` command.
    pub(super) fn start_up(
        &mut self,
        task: &TaskSpec,
        t: f64,
        fresh: Option<SafetyCommand>,
    ) -> Result<StartUp, DriverError> {
        let Stage::Waiting { law, id } = self.stage else {
            return Ok(StartUp::Done);
        };
        if !self.answers_a_state(fresh) {
            return Ok(StartUp::Waiting(Decision {
                law,
                id,
                point: law.eval(t),
                phase: Phase::Waiting,
                stop_engaged: false,
            }));
        }
        // The service answers: one t_wc (its own), then the task's law
        // starts soon, under the next id.
        let service = service_t_wc(&self.cfg, fresh)?;
        self.t_wc = service;
        let start = t + self.cfg.start_delay;
        let nominal = task.law(start, self.cfg.brake).map_err(DriverError::Path)?;
        self.stage = Stage::Running(ControllerCore::new(
            nominal,
            id + 1,
            t,
            service,
            self.cfg.watchdog_timeout,
        ));
        self.law_start = start;
        Ok(StartUp::Answered)
    }

    /// `fresh` is a *continue* answering a state this driver sent
    /// (`0 < state_seq ≤` the last `seq` sent, stamped after the first).
    fn answers_a_state(&self, fresh: Option<SafetyCommand>) -> bool {
        fresh.is_some_and(|c| {
            c.action == Action::Continue as u32
                && c.state_seq > 0
                && c.state_seq <= self.seq
                && c.stamp_ns >= self.first_state_ns
        })
    }
}

/// The service's `t_wc` from its first answer: finite and positive, and
/// the settings' own if they name one.
fn service_t_wc(cfg: &DriverConfig, answer: Option<SafetyCommand>) -> Result<f64, DriverError> {
    let service = answer.map_or(f64::NAN, |c| c.t_wc);
    if !(service.is_finite() && service > 0.0)
        || (cfg.t_wc > 0.0 && (service - cfg.t_wc).abs() > 1e-12)
    {
        return Err(DriverError::WorstCase {
            ours: cfg.t_wc,
            service,
        });
    }
    Ok(service)
}
