//! Shared fixtures of the safety service's tests and mocks.
//!
//! * [`scenario`]: the method's reference experiment (docs/method.md §6):
//!   the reference task (random joint legs under the robot's limits), the
//!   walking human, and the scenario sampled into the messages the
//!   service receives ([`scenario::scenario_inputs`]).
//! * `procs` (feature `procs`): the start of the service's processes in
//!   the end-to-end tests (`tests/`: `ssm serve`, the mocks, the
//!   recorder as child processes; watching their channels).
//!
//! The core's, the model's and the runtime's tests take this crate as a
//! dev-dependency only: nothing that runs beside the robot links it. The
//! offline side (the simulator, the bench) and the mock controller and
//! tracker of the demo use it as a normal dependency, since they replay
//! the same scenario.
//!
//! ```
//! use ssm_core::RobotModel;
//! use ssm_testkit::scenario::reference_task;
//!
//! let model = RobotModel::panda()?;
//! let task = reference_task(&model, 7, 100.0).expect("a feasible task");
//! assert!(task.timing.end() > 100.0);
//! # Ok::<(), ssm_core::ModelError>(())
//! ```
#![deny(missing_docs)]

#[cfg(feature = "procs")]
pub mod procs;
pub mod scenario;
