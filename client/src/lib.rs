//! Client side of the safety service: what a controller integrator links.
//! The ports to the service ([`ports`]), the controller's side of the
//! contract as a pure state machine ([`controller`]), the restart law a
//! controller at rest publishes ([`restart_law`]), the whole controller
//! loop behind one call per tick ([`driver`]) and the same as a C library
//! ([`ffi`], header `include/ssm_client.h`, built as `libssm_client.a`
//! and `libssm_client.so`). No simulation code: the scenario models live
//! in `ssm_testkit::scenario`.
//!
//! ```
//! use ssm_client::restart_law;
//! // From rest at γ = 0.3, back to the rate 0.1/s in 0.5 s, then to the end.
//! let law = restart_law(10.0, 0.3, 0.1, 0.5, 0.1).unwrap();
//! assert_eq!(law.eval(9.0).gamma, 0.3);
//! assert!((law.eval(law.end()).gamma - 1.0).abs() < 1e-12);
//! ```
#![deny(missing_docs)]

pub mod clock;
pub mod controller;
pub mod driver;
pub mod ffi;
pub mod ports;
mod restart;

pub use driver::{BRAKE_TIME, Driver, DriverConfig, DriverError, Setpoint, task_path_and_law};
pub use ffi::monotonic_ns;
pub use restart::restart_law;
pub use ssm_shm_types::{MAX_DOF, MAX_SSL, pad};
