//! The contract between the safety service and its peers (controller,
//! human tracker, tools).
//!
//! Everything both sides must agree on bit for bit lives here: the sizes of
//! the fixed arrays, and (as the product grows) the `#[repr(C)]` message
//! types and the pure functions both sides evaluate identically.
//!
//! ```
//! use ssm_shm_types::{DOF, NUM_SSL};
//! let q = [0.0_f64; DOF];
//! assert_eq!(q.len(), 7);
//! assert_eq!(NUM_SSL, 4);
//! ```
#![deny(missing_docs)]
#![no_std]

/// Number of actuated joints of the monitored arm (the Franka Emika Panda).
///
/// Every joint-space array in the messages and in the safety core has this
/// length; a model file with another count is rejected at load time.
pub const DOF: usize = 7;

/// Number of robot sphere-swept lines (capsules) that form the safety zones.
pub const NUM_SSL: usize = 4;
