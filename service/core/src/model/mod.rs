//! The robot model: the TOML file format ([`raw`]), its validation into an
//! immutable [`RobotModel`], and the parameter box of the uncertain
//! dynamics.

pub mod barycentric;
mod box_tables;
mod checks;
mod error;
mod param_sample;
pub mod raw;
mod robot_model;
mod types;
mod validate;

pub use barycentric::{BaryBox, NUM_BARY};
pub use box_tables::BoxTables;
pub use error::{ModelError, Problem};
pub use param_sample::ParamSample;
pub use robot_model::RobotModel;
pub use types::{
    FramePoint, Friction, JointLimits, JointPlacement, LinkInertia, MAX_BODIES, MAX_FRAMES,
    MAX_MAGNITUDE, Mount, MountKind, ParamBox, PayloadBound, SslSpec,
};
pub use validate::rpy_matrix;
