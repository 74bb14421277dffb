//! Stopping performance of single-axis moves: the service's own verified
//! stop of one joint moving at a given speed through a pose (a row of a
//! maker's stopping table, as ISO 10218-1 Annex B lays them out), what it
//! costs in joint angle and tool travel, which limit binds, and the
//! largest speed at which the service finds a verified stop at all.
//!
//! The stop is found by the check's own search ([`ssm_core::stop::shortest_stop`],
//! the law, limit set and work budget of the settings) and verified by its
//! own verification; the binding limit is read off the verified plan by
//! sampling it densely, apart from the verification ([`peaks`]).
//!
//! ```
//! use ssm_core::RobotModel;
//! use ssm_core::config::ServiceConfig;
//! use ssm_lab::stopping::{axis_move, axis_stop};
//! let model = RobotModel::panda().unwrap();
//! let settings = ServiceConfig::default().check;
//! // Joint 1 of the Panda at its home pose, turning at 1 rad/s.
//! let mv = axis_move(&model, &model.home, 0, 1.0, 1.0).unwrap();
//! let stop = axis_stop(&model, &settings, &mv);
//! assert!(stop.outcome.verified && stop.joint_distance > 0.0);
//! ```

mod axis_move;
mod axis_stop;
mod brakes;
mod fastest;
mod inverse;
mod monotone;
mod peaks;
mod replay;
mod separation;
mod static_load;
mod table;

pub use axis_move::{AxisMove, AxisMoveError, MAX_SPAN, axis_move};
pub use axis_stop::{AxisStop, axis_stop};
pub use brakes::{Brake, Category0, Category0Error, category0};
pub use fastest::{FastestSpeed, fastest_verified_speed};
pub use inverse::{DISTANCES, STEPS, SeparationConstants, SpeedLimit, separation_at, speed_limits};
pub use monotone::{MonotoneBreak, monotone_breaks, tolerance};
pub use peaks::{Binding, Peaks, peaks};
pub use replay::{ReplayCheck, replay_stop};
pub use separation::{Separation, separation};
pub use static_load::static_load;
pub use table::{
    EXTENSION_TOLERANCE, LEVELS, Row, TOP_SPEED, TableSpec, draw_poses, extension_poses,
    level_speed, lever, service_stop, stopping_table,
};
