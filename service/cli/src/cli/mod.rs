//! Subcommands of the `ssm` binary (I/O around the library). `serve`,
//! `record` and `replay` are the runtime's ([`ssm_runtime::cli`]); the
//! what-if of `replay --report` and every other subcommand are offline.

pub mod bench;
pub mod demo;
pub mod dynamics;
pub mod fit_capsules;
pub mod mock_controller;
pub mod mock_tracker;
pub mod plot_latency;
pub mod robot;
pub mod simulate;
pub mod simulate_plots;
pub mod stopping_report;
pub mod task;
pub mod tightness;
pub mod whatif;

pub use ssm_runtime::cli::{
    load_config, load_config_rate, load_model, model_for, model_named_by, model_path, parse_limits,
};
