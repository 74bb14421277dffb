//! `Controller`: the contract's controller state machine with its ports
//! (`ssm_client::Driver`, the same code as the C library's
//! `ssm_controller_*`), for a controller written in Python.

use crate::port_error;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ssm_client::controller::OwnStop;
use ssm_client::driver::Phase;
use ssm_client::{Driver, DriverConfig, Setpoint};

fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Following => "following",
        Phase::Stopping => "stopping",
        Phase::Stopped => "stopped",
        Phase::Restarting => "restarting",
        Phase::Waiting => "waiting",
    }
}

fn own_stop_name(o: Option<OwnStop>) -> Option<&'static str> {
    o.map(|o| match o {
        OwnStop::Watchdog => "watchdog",
        OwnStop::NoPlan(_) => "no_plan",
        OwnStop::OtherPath => "other_path",
        OwnStop::Late => "late",
        OwnStop::BadPlan => "bad_plan",
    })
}

fn setpoint_dict<'py>(py: Python<'py>, sp: &Setpoint) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = sp.dof;
    d.set_item("dof", n)?;
    d.set_item("q", sp.q[..n].to_vec())?;
    d.set_item("qd", sp.qd[..n].to_vec())?;
    d.set_item("qdd", sp.qdd[..n].to_vec())?;
    d.set_item("gamma", sp.gamma)?;
    d.set_item("gamma_dot", sp.gamma_dot)?;
    d.set_item("gamma_ddot", sp.gamma_ddot)?;
    d.set_item("phase", phase_name(sp.phase))?;
    d.set_item("stop_engaged", sp.stop_engaged)?;
    d.set_item("finished", sp.finished)?;
    d.set_item("path_id", sp.path_id)?;
    d.set_item("own_stops", sp.own_stops)?;
    d.set_item("last_own_stop", own_stop_name(sp.last_own_stop))?;
    d.set_item("command_seq", sp.last_command.map_or(0, |c| c.seq))?;
    Ok(d)
}

/// A controller's connection to the safety service with the contract's
/// state machine (docs/contract.md §9): `Controller(prefix="",
/// restart_ramp=1.0, t_wc=0.0, check_period=0.005, reaction_time=0.010,
/// watchdog_timeout=0.02)`; `t_wc=0.0` takes the service's from its
/// commands, a value > 0 must be the service's or `tick` refuses to start
/// (`ValueError` naming both). `set_task(waypoints, leg_duration)` (rows of
/// joint positions, rad, the start pose first), then `tick()` once per
/// controller period: reads the newest command, follows the law, executes
/// commanded stops exactly, rests, restarts, stops on its own when
/// commands stop coming, publishes the path and the robot state, and
/// returns the setpoint as a dict (`q`, `qd`, `qdd`, `gamma`, …, `phase`,
/// `stop_engaged`, `finished`). On a `ValueError` from `tick` nothing
/// advanced or was published: take the robot's own safe stop.
#[pyclass(unsendable, module = "ssm_client._native")]
pub struct Controller {
    inner: Driver,
}

#[pymethods]
impl Controller {
    /// Open the controller's ports under `prefix`.
    #[new]
    #[pyo3(signature = (prefix = "", restart_ramp = 1.0, t_wc = 0.0, check_period = 0.005,
                        reaction_time = 0.010, watchdog_timeout = 0.02))]
    fn new(
        prefix: &str,
        restart_ramp: f64,
        t_wc: f64,
        check_period: f64,
        reaction_time: f64,
        watchdog_timeout: f64,
    ) -> PyResult<Self> {
        let cfg = DriverConfig {
            restart_ramp,
            t_wc,
            check_period,
            reaction_time,
            watchdog_timeout,
            ..DriverConfig::default()
        };
        cfg.validate()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let inner = Driver::open(prefix, cfg).map_err(port_error)?;
        Ok(Self { inner })
    }

    /// Set the task: `waypoints` (m rows of dof joint positions, rad, the
    /// start pose first; 2 ≤ m ≤ 16, dof ≤ 8), `leg_duration` s per leg.
    /// A next task is taken once the setpoint says `finished`, and must
    /// start where the robot stands.
    fn set_task(&mut self, waypoints: Vec<Vec<f64>>, leg_duration: f64) -> PyResult<()> {
        let dof = waypoints.first().map_or(0, Vec::len);
        if waypoints.iter().any(|w| w.len() != dof) {
            return Err(PyValueError::new_err(
                "waypoints: every row must have the same number of joints",
            ));
        }
        let flat: Vec<f64> = waypoints.concat();
        self.inner
            .set_task(&flat, dof, leg_duration)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// One tick at `now_ns` (default: `monotonic_ns()`), with the measured
    /// joint positions and speeds if the robot has them (default: the
    /// setpoint's); returns the setpoint dict.
    #[pyo3(signature = (now_ns = None, q = None, qd = None))]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        now_ns: Option<u64>,
        q: Option<Vec<f64>>,
        qd: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let now = now_ns.unwrap_or_else(ssm_client::monotonic_ns);
        let sp = self
            .inner
            .tick(now, q.as_deref(), qd.as_deref())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        setpoint_dict(py, &sp)
    }

    /// Counters since open, with the round trip's p50/p99/p99.9/max in µs.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let d = PyDict::new(py);
        d.set_item("ticks", s.ticks)?;
        d.set_item("states_published", s.states_published)?;
        d.set_item("paths_published", s.paths_published)?;
        d.set_item("commands", s.commands)?;
        d.set_item("stops", s.stops)?;
        d.set_item("watchdog_stops", s.watchdog_stops)?;
        d.set_item("unplanned_stops", s.unplanned_stops)?;
        d.set_item("tasks_finished", s.tasks_finished)?;
        d.set_item("last_task_time_s", s.last_task_time_s)?;
        d.set_item("round_trips", s.round_trips)?;
        d.set_item("round_trip_us", s.round_trip_us.to_vec())?;
        Ok(d)
    }
}
