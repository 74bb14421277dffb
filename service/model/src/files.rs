//! Reading the model and settings files (the core parses text only): the
//! thin file layer the daemon, the simulator and the tools use. Errors
//! name the path ([`RobotFileError::Io`], [`SettingsFileError::Io`]).

use crate::robot_file::{
    LoadNotes, RobotFileError, build_with_notes, is_robot_file, read, read_sources,
    robot_file_model,
};
use ssm_core::config::{ConfigError, ServiceConfig};
use ssm_core::model::RobotModel;
use std::path::Path;

/// Why a settings file was not loaded.
#[derive(Debug, thiserror::Error)]
pub enum SettingsFileError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The text is not valid settings (the message names the field).
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// Read, parse and validate a model file: a robot file that names a URDF
/// ([`crate::robot_file`]) or a DH model file (`config/panda.toml`).
///
/// # Errors
///
/// [`RobotFileError::Io`] (naming the path) if it cannot be read,
/// [`RobotFileError::Model`] with the errors of
/// [`RobotModel::from_toml_str`] for a DH model file, or the other
/// errors of a robot file.
pub fn load_model(path: impl AsRef<Path>) -> Result<RobotModel, RobotFileError> {
    let path = path.as_ref();
    let text = read(path)?;
    if is_robot_file(&text) {
        robot_file_model(&text, path)
    } else {
        Ok(RobotModel::from_toml_str(&text)?)
    }
}

/// [`load_model`], and for a robot file what its loading left out
/// ([`LoadNotes`]: joints ignored, the links beyond the tip and their
/// mass); `None` for a DH model file.
///
/// # Errors
///
/// As [`load_model`].
pub fn load_model_with_notes(
    path: impl AsRef<Path>,
) -> Result<(RobotModel, Option<LoadNotes>), RobotFileError> {
    let path = path.as_ref();
    let text = read(path)?;
    if is_robot_file(&text) {
        let s = read_sources(&text, path)?;
        let (model, notes) =
            build_with_notes(&s.file, &s.urdf, &s.urdf_path.display().to_string())?;
        Ok((model, Some(notes)))
    } else {
        Ok((RobotModel::from_toml_str(&text)?, None))
    }
}

/// Read, parse and validate a settings file.
///
/// # Errors
///
/// [`SettingsFileError::Io`] (naming the path) if it cannot be read, else
/// the errors of [`ServiceConfig::from_toml_str`].
pub fn load_config(path: impl AsRef<Path>) -> Result<ServiceConfig, SettingsFileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| SettingsFileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(ServiceConfig::from_toml_str(&text)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_file_is_an_error_naming_the_path() {
        let e = load_model("/nonexistent/panda.toml").unwrap_err();
        assert!(e.to_string().contains("/nonexistent/panda.toml"), "{e}");
        let e = load_config("/nonexistent/service.toml").unwrap_err();
        assert!(e.to_string().contains("/nonexistent/service.toml"), "{e}");
    }

    #[test]
    fn the_shipped_files_load() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config");
        assert!(load_model(format!("{dir}/panda.toml")).is_ok());
        assert!(load_config(format!("{dir}/service.toml")).is_ok());
    }
}
