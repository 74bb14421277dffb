//! Python bindings of the ssm client (`ssm_client._native`): the
//! tracker's port (`Tracker`), the command reader (`CommandReader`),
//! the controller's ports (`RobotStatePublisher`, `PathPublisher`), the
//! controller state machine with its ports (`Controller`, the C library's
//! driver) and the path, law and stop-plan types a Python controller
//! evaluates.
//!
//! Every port opens its channel with the contract's settings
//! (`ssm_client::ports`), under a service-name prefix that must match
//! `ssm serve --prefix`. A port failure raises `PortError` with the one
//! line of `ssm_client::ports::PortError`; a bad value raises
//! `ValueError` naming it, and nothing is sent. The ports are iceoryx2
//! `ipc` ports: single-threaded, so each object must be used from the
//! thread that created it (pyo3 `unsendable`).
#![deny(missing_docs)]

mod clock;
mod command;
mod controller;
mod driver;
mod laws;
mod tracker;

use iceoryx2::prelude::*;
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;

create_exception!(
    _native,
    PortError,
    PyRuntimeError,
    "A shared-memory port could not be opened or used (one line naming the service)."
);

/// A `PortError` from anything displayable.
pub(crate) fn port_error(e: impl std::fmt::Display) -> PyErr {
    PortError::new_err(e.to_string())
}

/// An iceoryx2 node for one port object. Signal handling is off: the
/// Python interpreter owns SIGINT/SIGTERM (KeyboardInterrupt).
pub(crate) fn node(name: &str) -> PyResult<Node<ipc::Service>> {
    let name = NodeName::new(name).map_err(|e| port_error(format!("node name `{name}`: {e:?}")))?;
    NodeBuilder::new()
        .name(&name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| port_error(format!("iceoryx2 node: {e}")))
}

/// `CLOCK_MONOTONIC` now, in ns: the clock every stamp is on.
///
/// A human sample's stamp is the camera's capture time on this clock
/// (not the publish time): the service grows its zones by
/// 1.6 m/s x (check time - stamp).
#[pyfunction]
fn monotonic_ns() -> PyResult<u64> {
    clock::monotonic_ns().map_err(|e| PyOSError::new_err(e.to_string()))
}

/// Python bindings of the ssm client.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // iceoryx2 warns on stderr that no config file was loaded; errors only
    // (IOX2_LOG_LEVEL overrides), as the daemon does.
    set_log_level_from_env_or(LogLevel::Error);
    m.add("PortError", m.py().get_type::<PortError>())?;
    m.add_function(wrap_pyfunction!(monotonic_ns, m)?)?;
    m.add("CONTRACT_VERSION", ssm_shm_types::CONTRACT_VERSION)?;
    m.add("MAX_HUMAN_CAPSULES", ssm_shm_types::MAX_HUMAN_CAPSULES)?;
    m.add("MAX_DOF", ssm_shm_types::MAX_DOF)?;
    m.add("MAX_HUMAN_RADIUS", tracker::MAX_RADIUS)?;
    m.add("MAX_COORDINATE", tracker::MAX_COORDINATE)?;
    m.add_class::<tracker::Tracker>()?;
    m.add_class::<command::Command>()?;
    m.add_class::<command::CommandReader>()?;
    m.add_class::<laws::PyStopPlan>()?;
    m.add_class::<laws::PyJointPath>()?;
    m.add_class::<laws::PyTimingLaw>()?;
    m.add_function(wrap_pyfunction!(laws::restart_law, m)?)?;
    m.add_function(wrap_pyfunction!(laws::own_stop_plan, m)?)?;
    m.add_class::<controller::RobotStatePublisher>()?;
    m.add_class::<controller::PathPublisher>()?;
    m.add_class::<driver::Controller>()?;
    Ok(())
}
