//! Why recording or replay failed.

use ssm_client::ports::PortError;

/// A recording could not be made or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// iceoryx2 node creation failed.
    #[error("iceoryx2 node: {0}")]
    Node(#[from] iceoryx2::node::NodeCreationFailure),
    /// The node name is invalid.
    #[error("node name: {0:?}")]
    NodeName(iceoryx2::prelude::SemanticStringError),
    /// A service or subscriber could not be opened.
    #[error("{0}")]
    Port(#[from] PortError),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The MCAP writer or reader failed.
    #[error("{path}: MCAP: {source}")]
    Mcap {
        /// The file.
        path: String,
        /// Why.
        source: mcap::McapError,
    },
    /// A recording lacks something the replay needs.
    #[error("{0}")]
    Content(String),
    /// The recorder's capture thread failed or ended early.
    #[error("capture thread: {0}")]
    Capture(String),
    /// A setting is out of range.
    #[error("{0}")]
    Setting(String),
    /// The monotonic clock could not be read.
    #[error("clock: {0}")]
    Clock(std::io::Error),
}
