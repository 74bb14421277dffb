//! Client side of the safety service: what a controller integrator links.
//! The ports to the service ([`ports`]), the controller's side of the
//! contract as a pure state machine ([`controller`]) and the restart law a
//! controller at rest publishes ([`restart_law`]). No simulation code: the
//! scenario models live in `ssm_lab::scenario`.
//!
//! ```
//! use ssm_client::restart_law;
//! // From rest at γ = 0.3, back to the rate 0.1/s in 0.5 s, then to the end.
//! let law = restart_law(10.0, 0.3, 0.1, 0.5, 0.1).unwrap();
//! assert_eq!(law.eval(9.0).gamma, 0.3);
//! assert!((law.eval(law.end()).gamma - 1.0).abs() < 1e-12);
//! ```
#![deny(missing_docs)]

pub mod controller;
pub mod ports;
mod restart;

pub use restart::restart_law;
pub use ssm_shm_types::{MAX_DOF, MAX_SSL, pad};
