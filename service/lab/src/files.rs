//! Reading the model and settings files (the core parses text only): the
//! thin file layer the CLI, the simulator and the tools use. Errors name
//! the path ([`ModelError::Io`], [`ConfigError::Io`]).

use crate::robot_file::{RobotFileError, is_robot_file, robot_file_model};
use ssm_core::config::{ConfigError, ServiceConfig};
use ssm_core::model::{ModelError, RobotModel};
use std::path::Path;

/// Read, parse and validate a model file: a robot file that names a URDF
/// ([`crate::robot_file`]) or a DH model file (`config/panda.toml`).
///
/// # Errors
///
/// [`ModelError::Io`] (naming the path) if it cannot be read, the errors
/// of [`RobotModel::from_toml_str`], or those of a robot file
/// ([`RobotFileError`]).
pub fn load_model(path: impl AsRef<Path>) -> Result<RobotModel, RobotFileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.display().to_string(),
        source,
    })?;
    if is_robot_file(&text) {
        robot_file_model(&text, path)
    } else {
        Ok(RobotModel::from_toml_str(&text)?)
    }
}

/// Read, parse and validate a settings file.
///
/// # Errors
///
/// [`ConfigError::Io`] (naming the path) if it cannot be read, else the
/// errors of [`ServiceConfig::from_toml_str`].
pub fn load_config(path: impl AsRef<Path>) -> Result<ServiceConfig, ConfigError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.display().to_string(),
        source,
    })?;
    ServiceConfig::from_toml_str(&text)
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
