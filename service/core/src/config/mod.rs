//! Service settings (`config/service.toml`): raw serde structs with
//! unknown fields denied, validated into an immutable [`ServiceConfig`].
//! Every safety-relevant number must be given in the file: there are no
//! silent defaults; [`ServiceConfig::default`] is exactly the shipped file.

mod service_config;

pub use service_config::{
    CheckSettings, ConfigError, MAX_CPU, RawRealtime, RawServiceConfig, RealtimeConfig,
    ServiceConfig,
};
