//! The service's commands, read newest-first.

use crate::laws::PyStopPlan;
use crate::{node, port_error};
use iceoryx2::prelude::*;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ssm_client::ports::Input;
use ssm_shm_types::services::{self, MAX_PUBLISHERS, service_name};
use ssm_shm_types::{Action, FLAG_FALLBACK, MAX_SSL, Reason, SafetyCommand};

/// One `SafetyCommand` (contract §3, §8), every field.
///
/// `action` is `"continue"` or `"stop"`, `reason` the reason's name
/// (`"clear"`, `"danger"`, `"stale_input"`, ...); `action_code` and
/// `reason_code` are the wire values. `radii` holds `num_radii` zone
/// radii (m). `min_clearance` is NaN when nothing was computed and
/// `sys.float_info.max` when the human sample held no capsule.
#[pyclass(frozen, get_all, module = "ssm_client._native")]
#[derive(Clone)]
pub struct Command {
    /// Contract version (3).
    version: u32,
    /// Command count, +1 per check.
    seq: u64,
    /// Check time `t0`, ns of `CLOCK_MONOTONIC`.
    stamp_ns: u64,
    /// "continue" or "stop".
    action: String,
    /// Wire value of the action.
    action_code: u32,
    /// The reason's name.
    reason: String,
    /// Wire value of the reason.
    reason_code: u32,
    /// Whether `plan` is a verified plan for `path_id`.
    plan_valid: bool,
    /// `seq` of the robot state answered (0: none).
    state_seq: u64,
    /// Path id the plan refers to.
    path_id: u64,
    /// `seq` of the human sample read (0: none).
    human_seq: u64,
    /// The stop plan (`t_star` in s of `CLOCK_MONOTONIC`, `t_s` in s).
    plan: PyStopPlan,
    /// Worst-case stop time, s.
    t_wc: f64,
    /// Zone radii, m (`num_radii` of them).
    radii: Vec<f64>,
    /// Radii in use.
    num_radii: u32,
    /// Smallest clearance, m (negative: inside a zone).
    min_clearance: f64,
    /// Flags (bit 0: the plan is not verified; bit 1: an earlier check's
    /// verified plan).
    flags: u32,
    /// `flags & FLAG_FALLBACK`.
    fallback: bool,
}

impl From<&SafetyCommand> for Command {
    fn from(c: &SafetyCommand) -> Self {
        let action = match c.action {
            x if x == Action::Continue as u32 => "continue".to_owned(),
            x if x == Action::Stop as u32 => "stop".to_owned(),
            x => format!("unknown({x})"),
        };
        let reason = Reason::from_u32(c.reason)
            .map_or_else(|| format!("unknown({})", c.reason), |r| r.name().to_owned());
        let n = (c.num_radii as usize).min(MAX_SSL);
        Self {
            version: c.version,
            seq: c.seq,
            stamp_ns: c.stamp_ns,
            action,
            action_code: c.action,
            reason,
            reason_code: c.reason,
            plan_valid: c.plan_valid == 1,
            state_seq: c.state_seq,
            path_id: c.path_id,
            human_seq: c.human_seq,
            plan: PyStopPlan(c.plan),
            t_wc: c.t_wc,
            radii: c.radii[..n].to_vec(),
            num_radii: c.num_radii,
            min_clearance: c.min_clearance,
            flags: c.flags,
            fallback: c.flags & FLAG_FALLBACK != 0,
        }
    }
}

#[pymethods]
impl Command {
    /// Whether the command says stop.
    #[getter]
    fn is_stop(&self) -> bool {
        self.action_code == Action::Stop as u32
    }

    /// Every field as a dict (`plan` as a dict too).
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("version", self.version)?;
        d.set_item("seq", self.seq)?;
        d.set_item("stamp_ns", self.stamp_ns)?;
        d.set_item("action", &self.action)?;
        d.set_item("action_code", self.action_code)?;
        d.set_item("reason", &self.reason)?;
        d.set_item("reason_code", self.reason_code)?;
        d.set_item("plan_valid", self.plan_valid)?;
        d.set_item("state_seq", self.state_seq)?;
        d.set_item("path_id", self.path_id)?;
        d.set_item("human_seq", self.human_seq)?;
        d.set_item("plan", self.plan.to_dict(py)?)?;
        d.set_item("t_wc", self.t_wc)?;
        d.set_item("radii", self.radii.clone())?;
        d.set_item("num_radii", self.num_radii)?;
        d.set_item("min_clearance", self.min_clearance)?;
        d.set_item("flags", self.flags)?;
        d.set_item("fallback", self.fallback)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Command(seq={}, action={:?}, reason={:?}, plan_valid={}, state_seq={}, \
             human_seq={}, path_id={}, min_clearance={})",
            self.seq,
            self.action,
            self.reason,
            self.plan_valid,
            self.state_seq,
            self.human_seq,
            self.path_id,
            self.min_clearance
        )
    }
}

/// Reads the service's commands on `{prefix}/ssm/command`.
///
/// `latest()` drains the channel and returns the newest command received
/// so far (None before the first); compare its `seq` to see whether it is
/// new.
#[pyclass(unsendable, module = "ssm_client._native")]
pub struct CommandReader {
    input: Input<SafetyCommand>,
    _node: Node<ipc::Service>,
    latest: Option<SafetyCommand>,
    name: String,
}

#[pymethods]
impl CommandReader {
    #[new]
    #[pyo3(signature = (prefix = ""))]
    fn new(prefix: &str) -> PyResult<Self> {
        let node = node("ssm_command_reader_py")?;
        let name = service_name(prefix, services::COMMAND);
        let input = Input::open(&node, &name, MAX_PUBLISHERS).map_err(port_error)?;
        Ok(Self {
            input,
            _node: node,
            latest: None,
            name,
        })
    }

    /// The newest command received so far, or None.
    fn latest(&mut self) -> PyResult<Option<Command>> {
        self.input
            .update(&mut self.latest)
            .map_err(|e| port_error(format!("receiving on `{}`: {e}", self.name)))?;
        Ok(self.latest.as_ref().map(Command::from))
    }
}
