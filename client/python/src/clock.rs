//! `CLOCK_MONOTONIC` in nanoseconds: the clock of every stamp
//! (`ssm_client::clock`, shared with the daemon and the C API).

pub use ssm_client::clock::monotonic_ns;
