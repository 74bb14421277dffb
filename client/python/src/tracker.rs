//! The tracker's port: human samples from capsule rows, validated as the
//! service validates them (contract §10) before anything is sent.

use crate::{node, port_error};
use iceoryx2::prelude::*;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use ssm_client::ports::TrackerPorts;
use ssm_shm_types::{CONTRACT_VERSION, Capsule, HumanState, MAX_HUMAN_CAPSULES};

/// Largest capsule radius the service accepts (`inputs.max_human_radius`,
/// shipped 2.0 m).
pub const MAX_RADIUS: f64 = 2.0;
/// Largest `|coordinate|` the service accepts (`inputs.max_coordinate`,
/// shipped 100 m).
pub const MAX_COORDINATE: f64 = 100.0;

/// Why `rows` would be refused by the service, if it would.
pub fn invalid(rows: &[[f64; 7]]) -> Option<String> {
    if rows.len() > MAX_HUMAN_CAPSULES {
        return Some(format!(
            "{} capsules; at most {MAX_HUMAN_CAPSULES} fit a human sample",
            rows.len()
        ));
    }
    for (i, r) in rows.iter().enumerate() {
        if let Some(k) = r.iter().position(|v| !v.is_finite()) {
            return Some(format!("capsule {i}: column {k} is {} (not finite)", r[k]));
        }
        if let Some(k) = r[..6].iter().position(|v| v.abs() > MAX_COORDINATE) {
            return Some(format!(
                "capsule {i}: coordinate {} (column {k}) is beyond ±{MAX_COORDINATE} m",
                r[k]
            ));
        }
        if !(r[6] >= 0.0 && r[6] <= MAX_RADIUS) {
            return Some(format!(
                "capsule {i}: radius {} m is outside [0, {MAX_RADIUS}] m",
                r[6]
            ));
        }
    }
    None
}

/// The human tracker's port on `{prefix}/ssm/human`.
///
/// `publish(capsules, stamp_ns)` sends one sample: `capsules` rows
/// `[ax, ay, az, bx, by, bz, radius]` in m, robot base frame; `stamp_ns`
/// the camera's capture time in ns of `CLOCK_MONOTONIC`. `seq` counts
/// from 1. An empty list means "nobody seen"; a tracker that cannot see
/// must stop publishing instead.
#[pyclass(unsendable, subclass, module = "ssm_client._native")]
pub struct Tracker {
    ports: TrackerPorts,
    _node: Node<ipc::Service>,
    seq: u64,
    stamp_ns: u64,
    prefix: String,
}

#[pymethods]
impl Tracker {
    #[new]
    #[pyo3(signature = (prefix = ""))]
    fn new(prefix: &str) -> PyResult<Self> {
        let node = node("ssm_tracker_py")?;
        let ports = TrackerPorts::open(&node, prefix).map_err(port_error)?;
        Ok(Self {
            ports,
            _node: node,
            seq: 0,
            stamp_ns: 0,
            prefix: prefix.to_owned(),
        })
    }

    /// Publish `capsules` (rows of 7 floats) stamped `stamp_ns`; returns
    /// the sample's `seq`. Raises `ValueError` (nothing sent) for more
    /// than 16 capsules, a non-finite value, a radius outside [0, 2] m, a
    /// coordinate beyond ±100 m, a zero stamp or a stamp older than the
    /// previous sample's.
    fn publish(&mut self, capsules: Vec<[f64; 7]>, stamp_ns: u64) -> PyResult<u64> {
        if let Some(why) = invalid(&capsules) {
            return Err(PyValueError::new_err(why));
        }
        if stamp_ns == 0 {
            return Err(PyValueError::new_err(
                "stamp_ns is 0; it must be the capture time in ns of CLOCK_MONOTONIC",
            ));
        }
        if stamp_ns < self.stamp_ns {
            return Err(PyValueError::new_err(format!(
                "stamp_ns {stamp_ns} is older than the previous sample's {}; stamps never go back",
                self.stamp_ns
            )));
        }
        let seq = self.seq + 1;
        let mut s = HumanState {
            version: CONTRACT_VERSION,
            count: capsules.len() as u32,
            seq,
            stamp_ns,
            ..Default::default()
        };
        for (c, r) in s.capsules.iter_mut().zip(&capsules) {
            *c = Capsule {
                a: [r[0], r[1], r[2]],
                b: [r[3], r[4], r[5]],
                radius: r[6],
            };
        }
        if !self.ports.human.send(s) {
            return Err(port_error(format!(
                "human sample {seq} not sent on `{}`",
                ssm_shm_types::services::service_name(&self.prefix, ssm_shm_types::services::HUMAN)
            )));
        }
        self.seq = seq;
        self.stamp_ns = stamp_ns;
        Ok(seq)
    }

    /// `seq` of the last sample sent (0 before the first).
    #[getter]
    fn seq(&self) -> u64 {
        self.seq
    }

    /// The service-name prefix.
    #[getter]
    fn prefix(&self) -> &str {
        &self.prefix
    }
}
