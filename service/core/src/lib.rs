//! Robust speed-and-separation monitoring for collaborative robots: the
//! pure safety check of the `ssm` service.
//!
//! No clocks, no I/O, no solver on the safety path, checked by
//! `tests/purity.rs` (its `Cargo.toml` names none of the offline or
//! runtime crates; its sources use no `std::time`, `std::fs`, `std::net`
//! or `std::thread` outside test code). Models and settings are parsed
//! from text ([`RobotModel::from_toml_str`],
//! [`config::ServiceConfig::from_toml_str`]); reading files is the
//! caller's (`ssm_lab::files`). The offline baselines, the simulator and
//! the figures are in `ssm_lab`, the daemon and the CLI in `ssm-daemon`.
//!
//! The method (Scalera et al. 2023, see `docs/method.md`)
//! bounds the torque any parameter set of an uncertainty box can need with
//! interval arithmetic; this crate computes those bounds two ways (the
//! published interval Newton–Euler, and a tighter exact-over-box regressor
//! form) and checks both against an independent Lagrangian formulation.
//!
//! ```
//! use ssm_core::{dynamics, model::RobotModel};
//!
//! let model = RobotModel::panda()?;          // config/panda.toml, validated
//! let mut ws = dynamics::DynamicsWorkspace::new();
//! // Joint-space arrays hold `MAX_DOF` entries, the model's `dof` in use.
//! let q = ssm_shm_types::pad(&[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]);
//! let still = [0.0; ssm_shm_types::MAX_DOF];
//! let tau = dynamics::inverse_dynamics(&model, &mut ws, &q, &still, &still);
//! let band = dynamics::robust_torque_bounds(&model, &mut ws, &q, &still, &still);
//! assert!(band[1].contains(tau[1]));
//! # Ok::<(), ssm_core::model::ModelError>(())
//! ```
#![deny(missing_docs)]

pub mod check;
pub mod config;
pub mod dynamics;
pub mod kinematics;
pub mod model;
pub mod scalar;
pub mod stop;
pub mod zones;

pub use model::{ModelError, RobotModel};
pub use scalar::Interval;
