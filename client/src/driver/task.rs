//! The task: its path and nominal law ([`task_path_and_law`]), setting it
//! ([`Driver::set_task`]: the checks, then a fixed-size copy) and taking
//! it at the next tick (`take_next_task`).

use super::{Driver, DriverError, MAX_WAYPOINTS, START_TOLERANCE, Setpoint, Stage};
use crate::controller::ControllerCore;
use ssm_shm_types::{JointPath, MAX_DOF, PathError, TimingLaw};

/// The path and nominal law of a task: through `waypoints` (start pose
/// first; each row the joints in use), one rest-to-rest quintic leg of
/// `leg_duration` s per pair of waypoints from `t0`, then a hold at the
/// last waypoint over which the law brakes `γ` to rest in `brake` s
/// ([`JointPath::rest_to_rest_with_hold`], [`TimingLaw::to_rest`]). The one
/// construction of the reference task (`ssm_testkit::scenario::Task::new`),
/// the driver and the mock controller. Allocates nothing.
pub fn task_path_and_law<W: AsRef<[f64]>>(
    waypoints: &[W],
    leg_duration: f64,
    t0: f64,
    brake: f64,
) -> Result<(JointPath, TimingLaw), PathError> {
    let legs = waypoints.len().saturating_sub(1) as f64;
    let t_brake = t0 + legs * leg_duration;
    let t_end = t_brake + brake;
    let timing = TimingLaw::to_rest(t0, t_brake, t_end)?;
    let hold = TimingLaw::brake_start(t0, t_brake, t_end);
    let path = JointPath::rest_to_rest_with_hold(waypoints, hold)?;
    Ok((path, timing))
}

/// A task as given: waypoints padded to [`MAX_DOF`].
#[derive(Debug, Clone, Copy)]
pub(super) struct TaskSpec {
    /// Waypoints in use.
    n: usize,
    /// Joints in use.
    pub(super) dof: usize,
    waypoints: [[f64; MAX_DOF]; MAX_WAYPOINTS],
    leg_duration: f64,
    /// The task's path (the same for every law of the task).
    pub(super) path: JointPath,
    /// The nominal rate over the legs, 1/s (what a restart returns to).
    pub(super) rate: f64,
}

impl TaskSpec {
    /// Copy `n` checked waypoints of `dof` joints and build the path.
    fn new(
        waypoints: &[f64],
        n: usize,
        dof: usize,
        leg_duration: f64,
        brake: f64,
    ) -> Result<Self, DriverError> {
        let mut spec = TaskSpec {
            n,
            dof,
            waypoints: [[0.0; MAX_DOF]; MAX_WAYPOINTS],
            leg_duration,
            path: JointPath::default(),
            rate: 0.0,
        };
        for (k, row) in waypoints.chunks_exact(dof).enumerate() {
            spec.waypoints[k][..dof].copy_from_slice(row);
        }
        let rows = spec.rows();
        let (path, law) =
            task_path_and_law(&rows[..n], leg_duration, 0.0, brake).map_err(DriverError::Path)?;
        spec.path = path;
        // The nominal rate over the legs (what a restart returns to).
        spec.rate = law.eval(0.5 * (law.start() + law.breaks[1])).gamma_dot;
        Ok(spec)
    }

    fn rows(&self) -> [&[f64]; MAX_WAYPOINTS] {
        core::array::from_fn(|k| &self.waypoints[k][..self.dof])
    }

    /// The task's nominal law from `t0`.
    pub(super) fn law(&self, t0: f64, brake: f64) -> Result<TimingLaw, PathError> {
        let rows = self.rows();
        task_path_and_law(&rows[..self.n], self.leg_duration, t0, brake).map(|(_, law)| law)
    }
}

/// The checks of a task on its own: `dof` joints (`expected` after the
/// first task), 2..=[`MAX_WAYPOINTS`] whole waypoints, finite values, a
/// finite positive leg duration. The number of waypoints.
fn check_task(
    waypoints: &[f64],
    dof: usize,
    expected: usize,
    leg_duration: f64,
) -> Result<usize, DriverError> {
    if dof == 0 || dof > MAX_DOF || (expected != 0 && dof != expected) {
        return Err(DriverError::Dof {
            found: dof,
            expected,
        });
    }
    let n = waypoints.len() / dof;
    if !waypoints.len().is_multiple_of(dof) || !(2..=MAX_WAYPOINTS).contains(&n) {
        return Err(DriverError::Waypoints {
            values: waypoints.len(),
            dof,
        });
    }
    if let Some(i) = waypoints.iter().position(|x| !x.is_finite()) {
        return Err(DriverError::NotFinite {
            waypoint: i / dof,
            joint: i % dof,
        });
    }
    if !(leg_duration > 0.0 && leg_duration < 1e6) {
        return Err(DriverError::LegDuration(leg_duration));
    }
    Ok(n)
}

/// A next task starts at the setpoint `sp` the robot stands at (each of
/// the first waypoint's `dof` joints within [`START_TOLERANCE`]).
fn check_start(waypoints: &[f64], dof: usize, sp: &Setpoint) -> Result<(), DriverError> {
    for j in 0..dof {
        if !((waypoints[j] - sp.q[j]).abs() <= START_TOLERANCE) {
            return Err(DriverError::Discontinuous {
                joint: j,
                found: waypoints[j],
                expected: sp.q[j],
            });
        }
    }
    Ok(())
}

impl Driver {
    /// Set the task: `waypoints` row by row (`dof` values each, start pose
    /// first, 2..=[`MAX_WAYPOINTS`] rows), `leg_duration` s per leg. The
    /// first task may start anywhere (the service checks the robot is
    /// there); a next one is taken once the current one has finished (or
    /// while still waiting for the service's first answer), must have the
    /// same joints and start at the setpoint the robot stands at, and
    /// starts [`DriverConfig::start_delay`](super::DriverConfig::start_delay)
    /// after the next tick.
    pub fn set_task(
        &mut self,
        waypoints: &[f64],
        dof: usize,
        leg_duration: f64,
    ) -> Result<(), DriverError> {
        let expected = self.task.map_or(0, |t| t.dof);
        let n = check_task(waypoints, dof, expected, leg_duration)?;
        if matches!(self.stage, Stage::Running(_)) && !self.finished {
            return Err(DriverError::Busy);
        }
        if let Some(sp) = &self.last_setpoint {
            check_start(waypoints, dof, sp)?;
        }
        let spec = TaskSpec::new(waypoints, n, dof, leg_duration, self.cfg.brake)?;
        self.next = Some(spec);
        Ok(())
    }

    /// Take a task set since the last tick: the first one (or one set
    /// while waiting) stands at its start on a new hold law; a next one
    /// after a finished task starts its law `start_delay` from now.
    pub(super) fn take_next_task(&mut self, t: f64) -> Result<(), DriverError> {
        let Some(next) = self.next else {
            return Ok(());
        };
        match &self.stage {
            Stage::Idle | Stage::Waiting { .. } => {
                let law = TimingLaw::hold(t, 0.0).map_err(DriverError::Path)?;
                let id = self.next_id;
                self.next_id += 1;
                self.stage = Stage::Waiting { law, id };
            }
            Stage::Running(core) => {
                let start = t + self.cfg.start_delay;
                let law = next.law(start, self.cfg.brake).map_err(DriverError::Path)?;
                let id = self.next_id.max(core.published().1 + 1);
                self.own_stops_done.0 += core.watchdog_stops;
                self.own_stops_done.1 += core.unplanned_stops;
                self.stage = Stage::Running(ControllerCore::new(
                    law,
                    id,
                    t,
                    core.t_wc(),
                    self.cfg.watchdog_timeout,
                ));
                self.next_id = id + 1;
                self.law_start = start;
                self.finished = false;
            }
        }
        self.task = Some(next);
        self.next = None;
        Ok(())
    }
}
