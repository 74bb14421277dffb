//! Typed errors of the daemon: setting up the IPC, and writing the report.

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::prelude::SemanticStringError;

/// Why the daemon could not start, or could not write its report.
///
/// Errors while running (a failed receive or send) do not stop the daemon:
/// they are counted in the report, and a missing command is what the
/// controller's watchdog is for.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The iceoryx2 node could not be created.
    #[error("iceoryx2 node: {0}")]
    Node(#[from] NodeCreationFailure),
    /// The node name is not a valid iceoryx2 node name.
    #[error("node name: {0:?}")]
    NodeName(#[from] SemanticStringError),
    /// A shared-memory port could not be opened (bad name, a channel a
    /// peer created with settings or a layout the contract refuses, …).
    /// Transparent: the port error's one line is printed once.
    #[error(transparent)]
    Port(#[from] ssm_client::ports::PortError),
    /// Another safety service already publishes the commands on these
    /// services (one command publisher per controller, by contract).
    #[error(
        "another ssm service is already running on `{service}` ({pids}): \
         stop it first (systemctl stop ssm) or give this one another --prefix"
    )]
    AlreadyRunning {
        /// The command service.
        service: String,
        /// The other instance's process id(s).
        pids: String,
    },
    /// The monotonic clock could not be read.
    #[error("CLOCK_MONOTONIC: {0}")]
    Clock(std::io::Error),
    /// The settings cannot be run (for instance a period of zero).
    #[error("bad setting: {0}")]
    Setting(&'static str),
    /// The report folder or file could not be written.
    #[error("report {path}: {source}")]
    ReportIo {
        /// The file or folder.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}
