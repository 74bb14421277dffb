//! The tracker's port: human samples from capsule rows, validated as the
//! service validates them (contract §10) before anything is sent.

use crate::{node, port_error};
use iceoryx2::prelude::*;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyDict, PyInt, PyString};
use ssm_client::ports::TrackerPorts;
use ssm_shm_types::{CONTRACT_VERSION, Capsule, HumanState, MAX_HUMAN_CAPSULES};

/// Largest capsule radius the service accepts (`inputs.max_human_radius`,
/// shipped 2.0 m).
pub const MAX_RADIUS: f64 = 2.0;
/// Largest `|coordinate|` the service accepts (`inputs.max_coordinate`,
/// shipped 100 m).
pub const MAX_COORDINATE: f64 = 100.0;

/// How far ahead of `CLOCK_MONOTONIC` a stamp may be (the service's
/// `inputs.max_future`, shipped 1 ms): a stamp further ahead is refused
/// here, before it is sent (the service would refuse it, and every later
/// sample would look older than it).
pub const MAX_FUTURE_NS: u64 = 1_000_000;

/// The type's name of `v`, for messages.
fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".to_owned(), |n| n.to_string())
}

/// `stamp_ns` as a stamp: an `int` in `1 ..= 2⁶⁴ − 1` (a `bool` is no
/// stamp), else a `TypeError`/`ValueError` naming the argument.
pub fn stamp_arg(v: &Bound<'_, PyAny>) -> PyResult<u64> {
    if v.is_instance_of::<PyBool>() || !v.is_instance_of::<PyInt>() {
        return Err(PyTypeError::new_err(format!(
            "stamp_ns must be an int (the capture time in ns of CLOCK_MONOTONIC), not {}",
            type_name(v)
        )));
    }
    let n: i128 = v.extract().map_err(|_| {
        PyValueError::new_err(
            "stamp_ns is out of range: give ns of CLOCK_MONOTONIC in 1 ..= 2**64 - 1",
        )
    })?;
    u64::try_from(n).ok().filter(|&s| s > 0).ok_or_else(|| {
        PyValueError::new_err(format!(
            "stamp_ns {n} is out of range: give the capture time in ns of CLOCK_MONOTONIC \
                 (1 ..= 2**64 - 1)"
        ))
    })
}

/// `capsules` as rows of 7 floats: a sequence (list, tuple, array) of
/// sequences of 7 real numbers; a `bool` or a complex number is no
/// coordinate. Errors name the argument and the index.
pub fn capsules_arg(v: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 7]>> {
    let not_rows = |what: String| {
        PyTypeError::new_err(format!(
            "capsules must be a sequence of rows [ax, ay, az, bx, by, bz, radius], not {what}"
        ))
    };
    if v.is_instance_of::<PyDict>() || v.is_instance_of::<PyString>() {
        return Err(not_rows(type_name(v)));
    }
    let rows = v.try_iter().map_err(|_| not_rows(type_name(v)))?;
    let mut out = Vec::new();
    for (i, row) in rows.enumerate() {
        let row = row?;
        if row.is_instance_of::<PyDict>() || row.is_instance_of::<PyString>() {
            return Err(not_rows(format!("a {} as capsules[{i}]", type_name(&row))));
        }
        let items = row
            .try_iter()
            .map_err(|_| not_rows(format!("a {} as capsules[{i}]", type_name(&row))))?;
        let mut r = [0.0; 7];
        let mut k = 0;
        for x in items {
            let x = x?;
            if k == 7 {
                k += 1;
                break;
            }
            if x.is_instance_of::<PyBool>() || x.is_instance_of::<PyComplex>() {
                return Err(PyTypeError::new_err(format!(
                    "capsules[{i}][{k}] is a {}: give a real number (m)",
                    type_name(&x)
                )));
            }
            r[k] = x.extract::<f64>().map_err(|_| {
                PyTypeError::new_err(format!(
                    "capsules[{i}][{k}] is a {}: give a real number (m)",
                    type_name(&x)
                ))
            })?;
            k += 1;
        }
        if k != 7 {
            return Err(PyValueError::new_err(format!(
                "capsules[{i}] has {} values; a capsule row is [ax, ay, az, bx, by, bz, radius]",
                if k > 7 {
                    "more than 7".to_owned()
                } else {
                    k.to_string()
                }
            )));
        }
        out.push(r);
    }
    Ok(out)
}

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
    /// the sample's `seq`. Raises `TypeError` for what is not rows of 7
    /// real numbers or not an int stamp, and `ValueError` (nothing sent)
    /// for more than 16 capsules, a non-finite value, a radius outside
    /// [0, 2] m, a coordinate beyond ±100 m, a stamp out of range, more
    /// than 1 ms ahead of `CLOCK_MONOTONIC` (e.g. `time.time_ns()`), or
    /// older than the previous sample's. A refused sample changes nothing:
    /// the next one is judged against the last one sent.
    fn publish(
        &mut self,
        capsules: &Bound<'_, PyAny>,
        stamp_ns: &Bound<'_, PyAny>,
    ) -> PyResult<u64> {
        let stamp_ns = stamp_arg(stamp_ns)?;
        let capsules = capsules_arg(capsules)?;
        if let Some(why) = invalid(&capsules) {
            return Err(PyValueError::new_err(why));
        }
        let now = ssm_client::monotonic_ns();
        if stamp_ns > now.saturating_add(MAX_FUTURE_NS) {
            return Err(PyValueError::new_err(format!(
                "stamp_ns {stamp_ns} is {:.3} s ahead of CLOCK_MONOTONIC ({now}); the service \
                 accepts at most 1 ms: give the capture time in ns of CLOCK_MONOTONIC \
                 (time.monotonic_ns(), not time.time_ns())",
                (stamp_ns - now) as f64 * 1e-9
            )));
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
