//! The offline side of robust speed-and-separation monitoring: everything
//! around the pure check of `ssm_core` that is not on the safety path.
//!
//! * [`sqp`]: the paper's SQP stop-time baseline (Clarabel QPs);
//! * [`time_optimal`]: the robust time-optimal stop, the physical
//!   reference (LP/SOCP programme over a hull of the uncertainty);
//! * [`tightness`], [`sampling`], [`sample_torque`]: enclosure width
//!   against sampled inner estimates, and parameter sets drawn from the
//!   uncertainty box;
//! * [`sim`]: the closed-loop simulator around the very same
//!   `ssm_core::check::check` the daemon runs;
//! * [`report`]: the figures (PNG);
//! * [`fit_capsules`]: capsules fitted to a robot file's URDF collision
//!   geometry.
//!
//! The scenario of the reference experiment (random tasks, the walking
//! human, the inputs of the check) is `ssm_testkit::scenario`; model and
//! robot files are read by `ssm_model`.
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

pub mod fit_capsules;
pub mod report;
mod sample_torque;
pub mod sampling;
pub mod sim;
pub mod sqp;
pub mod stopping;
pub mod tightness;
pub mod time_optimal;

pub use sample_torque::sample_torque;
pub use sampling::sample_params;
pub use tightness::{RatioStats, TightnessReport, extremal_params, random_state, tightness_report};
