//! Client side of the safety service: what a controller integrator links.
//!
//! At this stage the crate re-exports the shared contract; the publish /
//! subscribe ports, the stop-plan executor and the command watchdog follow
//! with the daemon.
//!
//! ```
//! assert_eq!(ssm_client::DOF, 7);
//! ```
#![deny(missing_docs)]

pub use ssm_shm_types::{DOF, NUM_SSL};
