//! [`Driver::tick`] as its sequence of steps, and step 0, the checks of
//! its inputs. The steps live beside: 1 the command intake
//! (`command.rs`), 2 the start-up (`startup.rs`) or the running state
//! machine (`machine.rs`, with the restart law of `restart.rs`), 3 and 4
//! the path, the state and the setpoint (`publish.rs`).

use super::step::TickInput;
use super::{
    Driver, DriverError, MAX_CLOCK_AHEAD_NS, MAX_CLOCK_BEHIND_NS, Setpoint, startup::StartUp,
};

impl Driver {
    /// One controller tick at `now_ns` (`CLOCK_MONOTONIC`, ns; never
    /// earlier than the previous tick's), with the measured joint
    /// positions and speeds if the robot has them (one per joint of the
    /// task; `None`: the setpoint's, as a simulated robot). Reads the
    /// newest command, steps the state machine, publishes the path (on a
    /// new id and every
    /// [`DriverConfig::path_period`](super::DriverConfig::path_period))
    /// and the robot state, and returns the setpoint to execute.
    ///
    /// On an error nothing advanced and nothing was published: command
    /// the robot's own safe stop.
    pub fn tick(
        &mut self,
        now_ns: u64,
        measured_q: Option<&[f64]>,
        measured_qd: Option<&[f64]>,
    ) -> Result<Setpoint, DriverError> {
        // 0. The inputs; a task set since the last tick.
        self.check_clock(now_ns)?;
        self.check_measurements(measured_q, measured_qd)?;
        let t = now_ns as f64 * 1e-9;
        self.take_next_task(t)?;
        self.last_now_ns = Some(now_ns);
        let Some(task) = self.task else {
            return Err(DriverError::NoTask);
        };
        // 1. The newest command.
        let fresh = self.read_command(now_ns);
        // 2. The state machine: the start-up until the service answers,
        // then the task (the answer itself is the start-up's).
        let decision = match self.start_up(&task, t, fresh)? {
            StartUp::Waiting(decision) => decision,
            StartUp::Answered => self.step_machine(&task, t, None)?,
            StartUp::Done => self.step_machine(&task, t, fresh)?,
        };
        // 3, 4. The path message and the robot state; the setpoint.
        let input = TickInput {
            now_ns,
            fresh,
            measured_q,
            measured_qd,
        };
        Ok(self.publish(&task, &input, &decision))
    }

    /// `now_ns` is not before the previous tick's and is
    /// `CLOCK_MONOTONIC` in ns (within [`MAX_CLOCK_AHEAD_NS`] ahead and
    /// [`MAX_CLOCK_BEHIND_NS`] behind it).
    fn check_clock(&self, now_ns: u64) -> Result<(), DriverError> {
        if let Some(last_ns) = self.last_now_ns
            && now_ns < last_ns
        {
            return Err(DriverError::ClockBack { now_ns, last_ns });
        }
        // An unreadable clock reads 0: every stamp is then "not this clock".
        let mono = crate::clock::monotonic_ns().unwrap_or(0);
        if now_ns > mono.saturating_add(MAX_CLOCK_AHEAD_NS)
            || now_ns.saturating_add(MAX_CLOCK_BEHIND_NS) < mono
        {
            return Err(DriverError::Clock {
                now_ns,
                monotonic_ns: mono,
            });
        }
        Ok(())
    }

    /// A task is set, and each measurement given has one finite value per
    /// joint of the task.
    fn check_measurements(
        &self,
        measured_q: Option<&[f64]>,
        measured_qd: Option<&[f64]>,
    ) -> Result<(), DriverError> {
        let dof = self.dof();
        if dof == 0 {
            return Err(DriverError::NoTask);
        }
        for (what, m) in [("q", measured_q), ("qd", measured_qd)] {
            if let Some(m) = m {
                if m.len() != dof {
                    return Err(DriverError::Measurement {
                        what,
                        joint: m.len(),
                    });
                }
                if let Some(joint) = m.iter().position(|x| !x.is_finite()) {
                    return Err(DriverError::Measurement { what, joint });
                }
            }
        }
        Ok(())
    }
}
