//! Steps 3 and 4 of the tick: the path message (on a new id, or due
//! again), then the robot state (only on a path the service can have);
//! and the setpoint returned, with the counters.

use super::step::{Decision, TickInput};
use super::{CommandSummary, Driver, Phase, Setpoint, Stage, task::TaskSpec};
use ssm_shm_types::{CONTRACT_VERSION, PathMessage, RobotMode, RobotState, SafetyCommand};

impl Driver {
    /// The command handled, the path message, the robot state; the
    /// setpoint of `decision`.
    pub(super) fn publish(
        &mut self,
        task: &TaskSpec,
        input: &TickInput<'_>,
        decision: &Decision,
    ) -> Setpoint {
        self.record_command(input.fresh);
        self.publish_path(input.now_ns, task, decision);
        // A state names only a path the service can have.
        if self.published_id == Some(decision.id) {
            self.publish_state(task, input, decision);
        }
        self.setpoint(task, decision)
    }

    /// The fresh command is the one handled last.
    fn record_command(&mut self, fresh: Option<SafetyCommand>) {
        if let Some(cmd) = fresh {
            self.stats.commands += 1;
            self.last_cmd = Some(CommandSummary {
                seq: cmd.seq,
                action: cmd.action,
                reason: cmd.reason,
            });
        }
    }

    /// The path message with the decided law, on a new id or once
    /// [`DriverConfig::path_period`](super::DriverConfig::path_period)
    /// has passed since the last one sent.
    fn publish_path(&mut self, now_ns: u64, task: &TaskSpec, decision: &Decision) {
        let id = decision.id;
        let path_ns = (self.cfg.path_period * 1e9) as u64;
        if self.published_id != Some(id) || now_ns.saturating_sub(self.last_path_ns) >= path_ns {
            let msg = PathMessage {
                version: CONTRACT_VERSION,
                reserved: 0,
                id,
                stamp_ns: now_ns,
                path: task.path,
                timing: decision.law,
            };
            if self.ports.path.send(msg) {
                self.published_id = Some(id);
                self.last_path_ns = now_ns;
                self.stats.paths_published += 1;
            } else {
                self.stats.publish_failures += 1;
            }
        }
    }

    /// The robot state at the decided point (the measured joints where
    /// given), under the next `seq`.
    fn publish_state(&mut self, task: &TaskSpec, input: &TickInput<'_>, decision: &Decision) {
        let now_ns = input.now_ns;
        self.seq += 1;
        let mode = match decision.phase {
            Phase::Stopping => RobotMode::Stopping,
            Phase::Stopped => RobotMode::Stopped,
            _ => RobotMode::Following,
        };
        let (id, point) = (decision.id, &decision.point);
        let mut st = RobotState::at_path_point(mode, self.seq, now_ns, id, &task.path, point);
        if let Some(q) = input.measured_q {
            st.q[..q.len()].copy_from_slice(q);
        }
        if let Some(qd) = input.measured_qd {
            st.qd[..qd.len()].copy_from_slice(qd);
        }
        if self.ports.state.send(st) {
            self.rtt.sent(self.seq, now_ns);
            self.stats.states_published += 1;
            if self.first_state_ns == 0 {
                self.first_state_ns = now_ns;
            }
        } else {
            self.stats.publish_failures += 1;
        }
    }

    /// The setpoint `(q, q̇, q̈)` of the decided point on the task's path,
    /// the own-stop counters and the tick counted.
    fn setpoint(&mut self, task: &TaskSpec, decision: &Decision) -> Setpoint {
        let point = decision.point;
        let p = task.path.eval(point.gamma);
        let (v, a) = (point.gamma_dot, point.gamma_ddot);
        let (last_own_stop, (wd, up)) = match &self.stage {
            Stage::Running(core) => (
                core.last_own_stop,
                (core.watchdog_stops, core.unplanned_stops),
            ),
            _ => (None, (0, 0)),
        };
        self.stats.watchdog_stops = self.own_stops_done.0 + wd;
        self.stats.unplanned_stops = self.own_stops_done.1 + up;
        self.stats.ticks += 1;
        let sp = Setpoint {
            dof: task.dof,
            q: p.q,
            qd: core::array::from_fn(|i| p.dq[i] * v),
            qdd: core::array::from_fn(|i| p.dq[i] * a + p.ddq[i] * v * v),
            gamma: point.gamma,
            gamma_dot: v,
            gamma_ddot: a,
            phase: decision.phase,
            stop_engaged: decision.stop_engaged,
            finished: self.finished,
            path_id: decision.id,
            own_stops: self.stats.watchdog_stops + self.stats.unplanned_stops,
            last_own_stop,
            last_command: self.last_cmd,
        };
        self.last_setpoint = Some(sp);
        sp
    }
}
