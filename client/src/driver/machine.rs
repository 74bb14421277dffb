//! Step 2 of the tick once the task runs: the contract's state machine,
//! [`ControllerCore`](crate::controller::ControllerCore). It takes the fresh command (a stop plan is
//! scheduled, the watchdog's deadline moves), then advances to now:
//! following the law, executing an engaged stop plan exactly from its
//! `t*`, stopping on its own with `t_wc` when no command came by the last
//! plan's `t*` (the watchdog), resting, restarting. The driver counts the
//! stops and the finish, and at rest offers the restart law
//! (`restart.rs`).

use super::step::Decision;
use super::{Driver, DriverError, Stage, restart, task::TaskSpec};
use crate::controller;
use ssm_shm_types::SafetyCommand;

impl Driver {
    /// The state machine's step at `t`, handing it `command` first.
    pub(super) fn step_machine(
        &mut self,
        task: &TaskSpec,
        t: f64,
        command: Option<SafetyCommand>,
    ) -> Result<Decision, DriverError> {
        let Stage::Running(core) = &mut self.stage else {
            return Err(DriverError::NoTask);
        };
        if let Some(cmd) = command {
            core.on_command(&cmd, t);
        }
        let tk = core.tick(t);
        let stop_engaged = tk.engaged.is_some();
        if stop_engaged {
            self.stats.stops += 1;
        }
        if tk.finished && !self.finished {
            self.finished = true;
            self.stats.tasks_finished += 1;
            self.stats.last_task_time_s = t - self.law_start;
        }
        let came_to_rest = tk.phase == controller::Phase::Stopping;
        if restart::due(core, came_to_rest, t, &self.cfg, self.last_restart_try) {
            self.last_restart_try = t;
            let lead = restart::lead(&self.cfg, &self.rtt);
            restart::offer(core, t + lead, task.rate, &self.cfg);
        }
        let (law, id) = core.published();
        let law = *law;
        self.next_id = self.next_id.max(id + 1);
        Ok(Decision {
            law,
            id,
            point: tk.point,
            phase: tk.phase.into(),
            stop_engaged,
        })
    }
}
