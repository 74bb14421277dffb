//! The work budget's units: what each pass of a check costs, in
//! fractions of one robust torque evaluation (the unit of the settings'
//! `stop_time.work_budget`).
//!
//! Measured in release on the 2-core development machine
//! (`service/core/tests/work_costs.rs` prints them): a robust torque
//! evaluation ~2.1 µs, a joint state with its kinematic ratios ~0.12 µs,
//! a regressor (torque-rate pass) ~1 µs, a step of the swept distance
//! (forward kinematics and capsule velocities) ~0.46 µs, and the geometric
//! bounds of one of the path's 64 stretches of `γ` (three regressors in
//! Taylor–ball arithmetic, kept until the path changes) ~155 µs.

/// Sub-units per unit: every cost below is in `1/SCALE` of a robust
/// torque evaluation.
pub const SCALE: u32 = 32;
/// One robust torque evaluation.
pub const TORQUE: u32 = SCALE;
/// One point of the kinematic pass.
pub const KINEMATIC: u32 = 2;
/// One point of the torque-rate pass.
pub const RATE: u32 = 16;
/// One step of a swept-distance integral.
pub const SWEPT: u32 = 8;
/// The geometric bounds of one stretch of the path.
pub const GEOMETRY: u32 = 74 * SCALE;

/// `units` of the settings in sub-units.
#[inline]
pub fn from_units(units: u32) -> u32 {
    units.saturating_mul(SCALE)
}

/// Sub-units in units (for reports).
#[inline]
pub fn to_units(sub: u32) -> f64 {
    f64::from(sub) / f64::from(SCALE)
}

/// The swept-distance work of a motion `duration` s long on a grid of
/// `dt` (its steps and one more).
#[inline]
pub fn swept(duration: f64, dt: f64) -> u32 {
    let steps = if dt > 0.0 && duration > 0.0 {
        (duration / dt).ceil().min(1e6) as u32
    } else {
        0
    };
    (steps + 1).saturating_mul(SWEPT)
}
