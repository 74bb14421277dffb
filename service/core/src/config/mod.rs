//! Service settings (`config/service.toml`): raw serde structs with
//! unknown fields denied, validated into an immutable [`ServiceConfig`].
//! Every safety-relevant number must be given in the file: there are no
//! silent defaults; [`ServiceConfig::default`] is exactly the shipped file.

mod error;
mod raw;
mod service_config;
mod table;

pub use error::ConfigError;
pub use raw::{RawRealtime, RawServiceConfig};
pub use service_config::{CheckSettings, MAX_CPU, RealtimeConfig, ServiceConfig};
