//! Errors of validating the service settings (the core parses text
//! only: reading the file, and its errors, are the caller's).

/// A bad service configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML, or unknown/missing field or wrong type (named).
    #[error("service config does not match the format: {0}")]
    Format(String),
    /// A text value that is not one of the choices.
    #[error("service config field `{field}` is \"{value}\": must be {allowed}")]
    Choice {
        /// Field path.
        field: &'static str,
        /// Value found.
        value: String,
        /// The choices.
        allowed: &'static str,
    },
    /// A value out of its range.
    #[error("service config field `{field}` is {value}: {why}")]
    Invalid {
        /// Field path.
        field: &'static str,
        /// Value found.
        value: f64,
        /// What is allowed.
        why: &'static str,
    },
}
