//! From files to a validated [`RobotModel`](ssm_core::RobotModel): the model files and robot
//! files (URDF) of the safety service, and its settings file.
//!
//! The core (`ssm_core`) parses and validates text only; this crate owns
//! everything about files: reading them ([`files`]), and building a model
//! from the URDF a robot file names ([`robot_file`]), with errors that
//! name the path, the robot-file field, or the URDF element and its line.
//! The daemon (`ssmd`), the offline tools and the tests load models
//! through it.
//!
//! ```
//! let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config");
//! let panda = ssm_model::load_model(format!("{dir}/panda.toml"))?;
//! let ur5 = ssm_model::load_model(format!("{dir}/robots/ur5.toml"))?;
//! assert_eq!((panda.dof, ur5.dof), (7, 6));
//! # Ok::<(), ssm_model::RobotFileError>(())
//! ```
#![deny(missing_docs)]

pub mod files;
pub mod robot_file;

pub use files::{SettingsFileError, load_config, load_model, load_model_with_notes};
pub use robot_file::{LoadNotes, RobotFileError, is_robot_file, load_robot_file};
