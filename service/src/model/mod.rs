//! The robot model: the TOML file format ([`raw`]), its validation into an
//! immutable [`RobotModel`], and the parameter box of the uncertain
//! dynamics.

pub mod barycentric;
mod error;
pub mod raw;
mod robot_model;
mod sampling;
mod validate;

pub use barycentric::{BaryBox, NUM_BARY};
pub use sampling::{sample_params, ParamSample};
pub use error::{ModelError, Problem};
pub use robot_model::{
    DhFrame, FramePoint, Friction, JointLimits, LinkInertia, ParamBox, PayloadBound, RobotModel,
    SslSpec, NUM_BODIES, NUM_FRAMES,
};
