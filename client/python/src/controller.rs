//! The controller's outputs: robot states and path messages.

use crate::laws::{PyJointPath, PyTimingLaw};
use crate::{clock, node, port_error};
use iceoryx2::prelude::*;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use ssm_client::ports::Output;
use ssm_shm_types::services::{self, MAX_PUBLISHERS, service_name};
use ssm_shm_types::{
    CONTRACT_VERSION, MAX_DOF, PathMessage, RobotMode, RobotState, TimingPoint, pad,
};

/// A mode given as 0/1/2 or "following"/"stopping"/"stopped".
fn mode_of(mode: &Bound<'_, PyAny>) -> PyResult<RobotMode> {
    let m = if let Ok(v) = mode.extract::<u32>() {
        RobotMode::from_u32(v)
    } else if let Ok(s) = mode.extract::<String>() {
        match s.as_str() {
            "following" => Some(RobotMode::Following),
            "stopping" => Some(RobotMode::Stopping),
            "stopped" => Some(RobotMode::Stopped),
            _ => None,
        }
    } else {
        None
    };
    m.ok_or_else(|| {
        PyValueError::new_err(format!(
            "mode {mode}: one of 0 'following', 1 'stopping', 2 'stopped'"
        ))
    })
}

fn now_or(stamp_ns: Option<u64>) -> PyResult<u64> {
    match stamp_ns {
        Some(s) => Ok(s),
        None => clock::monotonic_ns().map_err(|e| PyOSError::new_err(e.to_string())),
    }
}

/// Publishes robot states on `{prefix}/ssm/robot_state`; `seq` counts
/// from 1 per publisher object (a new object is a new session).
#[pyclass(unsendable, module = "ssm_client._native")]
pub struct RobotStatePublisher {
    out: Output<RobotState>,
    _node: Node<ipc::Service>,
    seq: u64,
    name: String,
}

impl RobotStatePublisher {
    fn send(&mut self, mut s: RobotState) -> PyResult<u64> {
        if s.stamp_ns == 0 {
            return Err(PyValueError::new_err("stamp_ns is 0"));
        }
        if let Some(v) =
            s.q.iter()
                .chain(&s.qd)
                .chain(&[s.gamma, s.gamma_dot, s.gamma_ddot])
                .find(|v| !v.is_finite())
        {
            return Err(PyValueError::new_err(format!(
                "robot state: {v} is not finite (q, qd, gamma, gamma_dot, gamma_ddot)"
            )));
        }
        s.seq = self.seq + 1;
        if !self.out.send(s) {
            return Err(port_error(format!(
                "robot state {} not sent on `{}`",
                s.seq, self.name
            )));
        }
        self.seq = s.seq;
        Ok(s.seq)
    }
}

#[pymethods]
impl RobotStatePublisher {
    #[new]
    #[pyo3(signature = (prefix = ""))]
    fn new(prefix: &str) -> PyResult<Self> {
        let node = node("ssm_robot_state_py")?;
        let name = service_name(prefix, services::ROBOT_STATE);
        let out = Output::open(&node, &name, MAX_PUBLISHERS).map_err(port_error)?;
        Ok(Self {
            out,
            _node: node,
            seq: 0,
            name,
        })
    }

    /// Publish a state: `mode` (0/'following', 1/'stopping',
    /// 2/'stopped'), the path message id, the measured `q` and `qd` (rad,
    /// rad/s; `dof = len(q)` ≤ 8), the commanded `gamma, gamma_dot,
    /// gamma_ddot`, and the stamp (default: now). Returns its `seq`.
    #[pyo3(signature = (mode, path_id, q, qd, gamma, gamma_dot, gamma_ddot, stamp_ns = None))]
    #[allow(clippy::too_many_arguments)] // the message's fields
    fn publish(
        &mut self,
        mode: &Bound<'_, PyAny>,
        path_id: u64,
        q: Vec<f64>,
        qd: Vec<f64>,
        gamma: f64,
        gamma_dot: f64,
        gamma_ddot: f64,
        stamp_ns: Option<u64>,
    ) -> PyResult<u64> {
        let mode = mode_of(mode)?;
        if q.is_empty() || q.len() > MAX_DOF || qd.len() != q.len() {
            return Err(PyValueError::new_err(format!(
                "{} positions and {} velocities; between 1 and {MAX_DOF} each, the same count",
                q.len(),
                qd.len()
            )));
        }
        let s = RobotState {
            version: CONTRACT_VERSION,
            mode: mode as u32,
            dof: q.len() as u32,
            reserved: 0,
            seq: 0,
            stamp_ns: now_or(stamp_ns)?,
            path_id,
            q: pad(&q),
            qd: pad(&qd),
            gamma,
            gamma_dot,
            gamma_ddot,
        };
        self.send(s)
    }

    /// Publish the state of a robot exactly on `path` at `(gamma,
    /// gamma_dot, gamma_ddot)`: `q = q(γ)`, `qd = q′(γ)·γ̇`
    /// (`RobotState::at_path_point`). Returns its `seq`.
    #[pyo3(signature = (mode, path_id, path, gamma, gamma_dot, gamma_ddot, stamp_ns = None))]
    #[allow(clippy::too_many_arguments)] // the message's fields
    fn publish_on_path(
        &mut self,
        mode: &Bound<'_, PyAny>,
        path_id: u64,
        path: &PyJointPath,
        gamma: f64,
        gamma_dot: f64,
        gamma_ddot: f64,
        stamp_ns: Option<u64>,
    ) -> PyResult<u64> {
        let mode = mode_of(mode)?;
        let point = TimingPoint {
            gamma,
            gamma_dot,
            gamma_ddot,
            gamma_dddot: 0.0,
        };
        let s = RobotState::at_path_point(mode, 0, now_or(stamp_ns)?, path_id, &path.0, &point);
        self.send(s)
    }

    /// `seq` of the last state sent (0 before the first).
    #[getter]
    fn seq(&self) -> u64 {
        self.seq
    }
}

/// Publishes path messages on `{prefix}/ssm/path`. Publish on every
/// change (a new id) and again periodically (the mock: every 100 ms),
/// before the robot states that refer to it.
#[pyclass(unsendable, module = "ssm_client._native")]
pub struct PathPublisher {
    out: Output<PathMessage>,
    _node: Node<ipc::Service>,
    name: String,
}

#[pymethods]
impl PathPublisher {
    #[new]
    #[pyo3(signature = (prefix = ""))]
    fn new(prefix: &str) -> PyResult<Self> {
        let node = node("ssm_path_py")?;
        let name = service_name(prefix, services::PATH);
        let out = Output::open(&node, &name, MAX_PUBLISHERS).map_err(port_error)?;
        Ok(Self {
            out,
            _node: node,
            name,
        })
    }

    /// Publish `path` with `law` under `path_id`, stamped `stamp_ns`
    /// (default: now).
    #[pyo3(signature = (path_id, path, law, stamp_ns = None))]
    fn publish(
        &mut self,
        path_id: u64,
        path: &PyJointPath,
        law: &PyTimingLaw,
        stamp_ns: Option<u64>,
    ) -> PyResult<()> {
        let m = PathMessage {
            version: CONTRACT_VERSION,
            reserved: 0,
            id: path_id,
            stamp_ns: now_or(stamp_ns)?,
            path: path.0,
            timing: law.0,
        };
        if !self.out.send(m) {
            return Err(port_error(format!(
                "path message {path_id} not sent on `{}`",
                self.name
            )));
        }
        Ok(())
    }
}
