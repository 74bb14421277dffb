//! Preallocated buffers of the dynamics algorithms.

use super::motion::Motion;
use super::regressor::Regressor;

/// Every buffer the dynamics algorithms write; built once, reused at each
/// call, so that no call allocates.
#[derive(Debug, Clone, Default)]
pub struct DynamicsWorkspace {
    /// Body motion of the last forward pass.
    pub motion: Motion,
    /// Regressor of the last [`regressor`](super::regressor) call.
    pub regressor: Regressor,
}

impl DynamicsWorkspace {
    /// A fresh workspace.
    pub fn new() -> Self {
        Self::default()
    }
}
