//! Client side of the safety service: what a controller integrator links,
//! and the scenario models the mocks, the simulator and the benchmarks
//! share (random joint trajectories, the walking human).
//!
//! ```
//! use ssm_client::scenario::{walking_human, HumanModel};
//! let h = HumanModel::default();
//! let caps = walking_human(&h, 2.5);
//! assert_eq!(caps.len(), 6);
//! ```
#![deny(missing_docs)]

pub mod controller;
pub mod ports;
pub mod scenario;

pub use ssm_shm_types::{DOF, NUM_SSL};
