//! Names and keys of the metadata records of a recording.

/// `version` (this program's), `contract_version`, `prefix`,
/// `started_monotonic_ns`, `started_unix_ns`, `file_index`, `flush_s`,
/// `rotate_mb`, `rotate_s`.
pub const RECORDING: &str = "ssm.recording";
/// `path`, `sha256`, `text`, `rate_hz` (the `--rate-hz` override, empty
/// when none).
pub const CONFIG: &str = "ssm.config";
/// `path`, `sha256`, `text`, `kind` (`robot file` or `dh`), `named_by`.
pub const MODEL: &str = "ssm.model";
/// For a robot file: its URDF's `path`, `sha256`, `text`.
pub const URDF: &str = "ssm.urdf";
/// Per topic `T`: `T.service` (iceoryx2 name), `T.type`,
/// `T.subscriber_max_buffer_size`, `T.buffer` (what the recorder got),
/// `T.history_size`, `T.max_subscribers`.
pub const CHANNELS: &str = "ssm.channels";
/// At the end of a file closed normally: per topic `T.messages`,
/// `T.gaps` (samples missing between recorded sequence numbers),
/// `T.sessions`, `T.first_seq`, `T.last_seq`; `not_written`.
pub const SUMMARY: &str = "ssm.summary";

/// Key `path`.
pub const PATH: &str = "path";
/// Key `sha256`.
pub const SHA256: &str = "sha256";
/// Key `text`.
pub const TEXT: &str = "text";
/// Key `rate_hz`.
pub const RATE_HZ: &str = "rate_hz";
/// Key `version`.
pub const VERSION: &str = "version";
