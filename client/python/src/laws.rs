//! The path `q(γ)`, the timing law `γ(t)` and the stop plan, as the
//! contract defines them (§4–§6): built and evaluated by
//! `ssm_shm_types`, so a Python controller computes exactly what the
//! service verifies.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ssm_shm_types::{JointPath, POLY_COEFFS, PathError, StopPlan, TimingLaw, TimingPoint};

fn value_error(what: &str, e: PathError) -> PyErr {
    PyValueError::new_err(format!("{what}: {e}"))
}

fn point(p: TimingPoint) -> (f64, f64, f64) {
    (p.gamma, p.gamma_dot, p.gamma_ddot)
}

/// A stop plan: from `t_star` (s of `CLOCK_MONOTONIC`) at
/// `(gamma, gamma_dot, gamma_ddot)`, to rest in `t_s` s, with the law
/// `kind` names (`"brake"`: three phases of constant jerk, `phase` and
/// `jerk`; `"quintic"`: `t_s` alone). `StopPlan(...)` is a quintic,
/// `StopPlan.brake(...)` a jerk-limited brake (contract §6).
#[pyclass(name = "StopPlan", frozen, module = "ssm_client._native")]
#[derive(Clone)]
pub struct PyStopPlan(pub StopPlan);

impl PyStopPlan {
    pub(crate) fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t_star", self.0.t_star)?;
        d.set_item("gamma", self.0.gamma)?;
        d.set_item("gamma_dot", self.0.gamma_dot)?;
        d.set_item("gamma_ddot", self.0.gamma_ddot)?;
        d.set_item("t_s", self.0.t_s)?;
        d.set_item("kind", self.kind())?;
        d.set_item("phase", self.0.phase.to_vec())?;
        d.set_item("jerk", self.0.jerk.to_vec())?;
        Ok(d)
    }
}

#[pymethods]
impl PyStopPlan {
    #[new]
    fn new(t_star: f64, gamma: f64, gamma_dot: f64, gamma_ddot: f64, t_s: f64) -> Self {
        Self(StopPlan::new(t_star, gamma, gamma_dot, gamma_ddot, t_s))
    }
    /// The shortest jerk-limited brake from `(gamma, gamma_dot,
    /// gamma_ddot)` at `t_star` with peak deceleration `decel` (1/s²) and
    /// ramp jerk `jerk` (1/s³).
    #[staticmethod]
    fn brake(
        t_star: f64,
        gamma: f64,
        gamma_dot: f64,
        gamma_ddot: f64,
        decel: f64,
        jerk: f64,
    ) -> PyResult<Self> {
        StopPlan::brake(t_star, gamma, gamma_dot, gamma_ddot, decel, jerk)
            .map(Self)
            .ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err(
                    "brake: gamma_dot >= 0, decel > 0 and jerk > 0, all finite",
                )
            })
    }
    /// The law: `"brake"`, `"quintic"` or `"unknown"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.0.law().map_or("unknown", |l| l.name())
    }
    /// A brake's phase durations (ramp in, hold, ramp out), s.
    #[getter]
    fn phase(&self) -> [f64; 3] {
        self.0.phase
    }
    /// A brake's jerk in each phase, 1/s³.
    #[getter]
    fn jerk(&self) -> [f64; 3] {
        self.0.jerk
    }
    /// Start of the stop, s of `CLOCK_MONOTONIC`.
    #[getter]
    fn t_star(&self) -> f64 {
        self.0.t_star
    }
    /// `γ(t*)`.
    #[getter]
    fn gamma(&self) -> f64 {
        self.0.gamma
    }
    /// `γ̇(t*)`, 1/s.
    #[getter]
    fn gamma_dot(&self) -> f64 {
        self.0.gamma_dot
    }
    /// `γ̈(t*)`, 1/s².
    #[getter]
    fn gamma_ddot(&self) -> f64 {
        self.0.gamma_ddot
    }
    /// Stop time, s.
    #[getter]
    fn t_s(&self) -> f64 {
        self.0.t_s
    }
    /// `(γ, γ̇, γ̈)` at `t` (s of `CLOCK_MONOTONIC`); a stop reaching the
    /// end of the path rests at `γ = 1` (`ssm_shm_types::stop_point`,
    /// what a controller executes).
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        point(ssm_shm_types::stop_point(&self.0, t))
    }
    /// Path distance the stop covers (in γ).
    fn distance(&self) -> f64 {
        self.0.distance()
    }
    /// Every field as a dict.
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.to_dict(py)
    }
    /// The longest stop from `(gamma, gamma_dot, gamma_ddot)` that neither
    /// reverses nor leaves the path, at most `t_max` s.
    #[staticmethod]
    fn longest_time(gamma: f64, gamma_dot: f64, gamma_ddot: f64, t_max: f64) -> f64 {
        StopPlan::longest_time(gamma, gamma_dot, gamma_ddot, t_max)
    }
    fn __repr__(&self) -> String {
        let p = &self.0;
        format!(
            "StopPlan(kind={:?}, t_star={}, gamma={}, gamma_dot={}, gamma_ddot={}, t_s={}, phase={:?}, jerk={:?})",
            self.kind(),
            p.t_star,
            p.gamma,
            p.gamma_dot,
            p.gamma_ddot,
            p.t_s,
            p.phase,
            p.jerk
        )
    }
}

/// A joint-space path `q(γ)`, `γ ∈ [0, 1]` (contract §4).
///
/// `JointPath(breaks, coeffs)` from breaks `0 = b0 < … < bn = 1` and
/// `coeffs[k][joint][n]` (6 power coefficients per joint and segment),
/// or `JointPath.rest_to_rest(waypoints)`.
#[pyclass(name = "JointPath", frozen, module = "ssm_client._native")]
#[derive(Clone)]
pub struct PyJointPath(pub JointPath);

#[pymethods]
impl PyJointPath {
    #[new]
    fn new(breaks: Vec<f64>, coeffs: Vec<Vec<[f64; POLY_COEFFS]>>) -> PyResult<Self> {
        JointPath::new(&breaks, &coeffs)
            .map(Self)
            .map_err(|e| value_error("path", e))
    }
    /// Through `waypoints` (rows of joint positions, rad): a rest-to-rest
    /// quintic per leg, legs of equal length in γ.
    #[staticmethod]
    fn rest_to_rest(waypoints: Vec<Vec<f64>>) -> PyResult<Self> {
        JointPath::rest_to_rest(&waypoints)
            .map(Self)
            .map_err(|e| value_error("path", e))
    }
    /// As `rest_to_rest` over `[0, hold_from]`, then holding the last
    /// waypoint until `γ = 1`.
    #[staticmethod]
    fn rest_to_rest_with_hold(waypoints: Vec<Vec<f64>>, hold_from: f64) -> PyResult<Self> {
        JointPath::rest_to_rest_with_hold(&waypoints, hold_from)
            .map(Self)
            .map_err(|e| value_error("path", e))
    }
    /// Joints in use.
    #[getter]
    fn dof(&self) -> u32 {
        self.0.dof
    }
    /// Segments in use.
    #[getter]
    fn n_segments(&self) -> u32 {
        self.0.n_segments
    }
    /// `(q(γ), q′(γ))`, each a list of `dof` floats (rad).
    fn eval(&self, gamma: f64) -> (Vec<f64>, Vec<f64>) {
        let p = self.0.eval(gamma);
        let n = self.0.dof as usize;
        (p.q[..n].to_vec(), p.dq[..n].to_vec())
    }
}

/// A timing law `γ(t)`, `t` in s of `CLOCK_MONOTONIC` (contract §5).
///
/// `TimingLaw(breaks, coeffs)` from absolute breaks (s) and
/// `coeffs[k][n]` (6 power coefficients of `τ = t − breaks[k]` per
/// segment), or `TimingLaw.to_rest(...)`, `TimingLaw.hold(...)`.
#[pyclass(name = "TimingLaw", frozen, module = "ssm_client._native")]
#[derive(Clone)]
pub struct PyTimingLaw(pub TimingLaw);

#[pymethods]
impl PyTimingLaw {
    #[new]
    fn new(breaks: Vec<f64>, coeffs: Vec<[f64; POLY_COEFFS]>) -> PyResult<Self> {
        TimingLaw::new(&breaks, &coeffs)
            .map(Self)
            .map_err(|e| value_error("timing law", e))
    }
    /// `γ` from 0 at `t_start` at a constant rate, braking C² from
    /// `t_brake` to rest at `γ = 1` at `t_end` (s of `CLOCK_MONOTONIC`).
    #[staticmethod]
    fn to_rest(t_start: f64, t_brake: f64, t_end: f64) -> PyResult<Self> {
        TimingLaw::to_rest(t_start, t_brake, t_end)
            .map(Self)
            .map_err(|e| value_error("timing law", e))
    }
    /// A law holding `gamma` at rest (from `t`).
    #[staticmethod]
    fn hold(t: f64, gamma: f64) -> PyResult<Self> {
        TimingLaw::hold(t, gamma)
            .map(Self)
            .map_err(|e| value_error("timing law", e))
    }
    /// First break, s.
    #[getter]
    fn start(&self) -> f64 {
        self.0.start()
    }
    /// Last break, s.
    #[getter]
    fn end(&self) -> f64 {
        self.0.end()
    }
    /// `(γ, γ̇, γ̈)` at `t` (s of `CLOCK_MONOTONIC`).
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        point(self.0.eval(t))
    }
}

/// The restart law from rest at `gamma0`: holds it until `t_start`, ramps
/// to the rate `rate` (1/s) in `ramp` s, brakes to rest at `γ = 1` in
/// `brake` s (`ssm_client::restart_law`).
#[pyfunction]
pub fn restart_law(
    t_start: f64,
    gamma0: f64,
    rate: f64,
    ramp: f64,
    brake: f64,
) -> PyResult<PyTimingLaw> {
    ssm_client::restart_law(t_start, gamma0, rate, ramp, brake)
        .map(PyTimingLaw)
        .map_err(|e| value_error("restart law", e))
}

/// The stop a controller takes on its own at `t` on `law`, at most
/// `t_wc` s long (contract §9).
#[pyfunction]
pub fn own_stop_plan(law: &PyTimingLaw, t: f64, t_wc: f64) -> PyStopPlan {
    PyStopPlan(ssm_shm_types::own_stop_plan(&law.0, t, t_wc))
}
