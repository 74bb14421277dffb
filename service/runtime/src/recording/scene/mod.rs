//! The Foxglove view of the checks (docs/foxglove.md): for every recorded
//! command, the scene it decided on, as Foxglove's well-known schemas.
//!
//! | topic | schema (encoding) | message encoding | what |
//! |---|---|---|---|
//! | [`SCENE_TOPIC`] | `foxglove.SceneUpdate` (`protobuf`) | `protobuf` | robot capsules, their safety zones coloured by [`ZoneState`], human capsules, the reason as text |
//! | [`TF_TOPIC`] | `foxglove.FrameTransforms` (`protobuf`) | `protobuf` | the model's frames at the answered robot state's `q` |
//! | [`CHECK_TOPIC`] | `ssm.view.Check` (`jsonschema`) | `json` | the command's numbers, for plots |
//!
//! One message per topic per command, built by the recorder's writer
//! thread (never the capture thread), stamped with the command's log time
//! (receive time, ns of `CLOCK_MONOTONIC`) like the raw `/ssm/command`.
//! The geometry is the check's own: [`forward_kinematics`] at the `q` of
//! the robot state the command answers (`state_seq`), then
//! [`ssl_end_points`]; each zone is a capsule of radius `radii[k]` about
//! robot capsule `k`'s segment.
//!
//! [`forward_kinematics`]: ssm_core::kinematics::forward_kinematics
//! [`ssl_end_points`]: ssm_core::kinematics::ssl_end_points

mod build;
mod live;

pub use build::{
    BASE_FRAME, CHECK_TOPIC, FLANGE_FRAME, HUMANS_ENTITY, ROBOT_ENTITY, SCENE_TOPIC, STATUS_ENTITY,
    SceneBuilder, SceneError, TF_TOPIC, View, ViewChannel, ZONE_ENTITY_PREFIX, ZoneState,
    view_channels,
};
pub use live::{LiveView, LiveViewError};

/// What [`record`](super::record) does with the view of each command.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The model the service runs with (the capsules and frames).
    pub model: ssm_core::RobotModel,
    /// Write the view's channels into the recording.
    pub in_file: bool,
    /// Also send it to the clients of this server.
    pub live: Option<std::sync::Arc<LiveView>>,
}
