//! Subcommands of the `ssm` binary (I/O around the library).

pub mod bench;
pub mod demo;
pub mod dynamics;
pub mod mock_controller;
pub mod mock_tracker;
pub mod serve;
pub mod simulate;
pub mod simulate_plots;
pub mod tightness;

use anyhow::Context;
use ssm_service::RobotModel;
use std::path::Path;

/// Load the model file and apply a payload override.
pub fn load_model(path: &Path, payload_max: Option<f64>) -> anyhow::Result<RobotModel> {
    let model = RobotModel::load(path).with_context(|| format!("loading {}", path.display()))?;
    match payload_max {
        Some(kg) => model.with_payload_max(kg).context("--payload-max"),
        None => Ok(model),
    }
}

/// Load the service settings.
pub fn load_config(path: &Path) -> anyhow::Result<ssm_service::config::ServiceConfig> {
    ssm_service::config::ServiceConfig::load(path)
        .with_context(|| format!("loading {}", path.display()))
}

/// The model file the settings name, relative to the settings' folder.
pub fn model_path(config: &Path, cfg: &ssm_service::config::ServiceConfig) -> std::path::PathBuf {
    config
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join(&cfg.model)
}
