//! The model file as written: serde structs, unknown fields denied.
//! [`RobotModel::from_raw`](super::RobotModel::from_raw) validates it.
//!
//! Units: metres, radians, kilograms, seconds, newton metres. Frame 0 is
//! the base; frame `i` (`1..=dof`, up to `MAX_DOF` joints) is attached to
//! link `i` and turns about its own z axis. Each joint places its frame in
//! the previous one either by the modified Denavit–Hartenberg convention
//! (Craig), `RotX(alpha) · TransX(a) · RotZ(q + theta_offset) · TransZ(d)`,
//! or by a fixed `origin` (translation, then rotation) followed by
//! `RotZ(q)`. Frame `dof + 1` is the flange, fixed to the last link.
//! A robot file that names a URDF (`ssm_lab::robot_file`) is turned into
//! this form.

use serde::Deserialize;

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    /// Free-text name.
    pub name: String,
    /// Gravity vector in the base frame, m/s².
    pub gravity: [f64; 3],
    /// The point the links' `inertia` tensors are taken about.
    pub inertia_reference: InertiaReference,
    /// One entry per joint, base to tip.
    pub joints: Vec<RawJoint>,
    /// The flange frame, fixed to the last link.
    pub flange: RawFlange,
    /// Relative uncertainty of the dynamic parameters.
    pub uncertainty: RawUncertainty,
    /// Payload bounds.
    pub payload: RawPayload,
    /// Robot capsules (sphere-swept lines).
    pub ssl: Vec<RawSsl>,
    /// Home pose (one value per joint, rad, within the position limits),
    /// where demos and scenarios start.
    pub home: Vec<f64>,
    /// How the base is mounted (default: on a surface, on the floor);
    /// what the reference scenario keeps the arm clear of.
    #[serde(default)]
    pub mount: Option<RawMount>,
}

/// The `[mount]` section.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawMount {
    /// `"surface"` (default) or `"body"`.
    #[serde(default)]
    pub kind: RawMountKind,
    /// Height of the base origin above the floor along `−gravity`, m
    /// (default 0).
    #[serde(default)]
    pub floor_height: f64,
    /// The body (for `kind = "body"`): a capsule in the base frame.
    #[serde(default)]
    pub body: Option<RawBody>,
}

/// What the base is fixed to.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum RawMountKind {
    /// A floor, wall or ceiling.
    #[default]
    Surface,
    /// A link of a body (torso, mast).
    Body,
}

/// A body capsule in the base frame.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    /// One end of the axis, m.
    pub a: [f64; 3],
    /// The other end, m.
    pub b: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// The point an inertia tensor is taken about (axes: the link frame's).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum InertiaReference {
    /// About the link's centre of mass.
    Com,
    /// About the link frame's origin; converted to the centre of mass on
    /// loading by the parallel-axis theorem.
    Origin,
}

/// Modified DH row.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDh {
    /// Twist about the previous x axis, rad.
    pub alpha: f64,
    /// Length along the previous x axis, m.
    pub a: f64,
    /// Offset along the new z axis, m.
    pub d: f64,
    /// Joint angle offset θ − q, rad.
    #[serde(default)]
    pub theta_offset: f64,
}

/// A fixed placement: translation `xyz`, then the rotation given either as
/// URDF roll–pitch–yaw (`rpy`: `Rz(yaw) Ry(pitch) Rx(roll)`) or as a
/// row-major matrix (`rot`), one of the two.
#[derive(Debug, Clone, Copy, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawOrigin {
    /// Origin in the parent frame, m.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub rpy: Option<[f64; 3]>,
    /// Rotation matrix, rows.
    pub rot: Option<[[f64; 3]; 3]>,
}

/// One joint with its link.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    /// Name.
    pub name: String,
    /// Kinematics as a DH row (or give `origin`).
    pub dh: Option<RawDh>,
    /// Kinematics as a fixed placement before `RotZ(q)` (or give `dh`).
    pub origin: Option<RawOrigin>,
    /// Limits.
    pub limits: RawLimits,
    /// Joint friction.
    pub friction: RawFriction,
    /// The link this joint moves.
    pub link: RawLink,
}

/// Joint limits.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLimits {
    /// Lower position limit, rad.
    pub q_min: f64,
    /// Upper position limit, rad.
    pub q_max: f64,
    /// Speed limit, rad/s.
    pub qd_max: f64,
    /// Acceleration limit, rad/s².
    pub qdd_max: f64,
    /// Jerk limit, rad/s³.
    pub jerk_max: f64,
    /// Torque limit, N m.
    pub tau_max: f64,
    /// Torque-rate limit, N m/s.
    pub tau_rate_max: f64,
}

/// Friction `viscous · q̇ + coulomb · sign(q̇)`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFriction {
    /// Viscous coefficient, N m s.
    pub viscous: f64,
    /// Coulomb coefficient, N m.
    pub coulomb: f64,
}

/// Inertial parameters of a link, in the link frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m.
    pub com: [f64; 3],
    /// Inertia about the centre of mass `[Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`, kg m².
    pub inertia: [f64; 6],
}

/// Flange frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFlange {
    /// Fixed transform from the last joint frame as a DH row (its
    /// `theta_offset` is the fixed rotation about z), or give `origin`.
    pub dh: Option<RawDh>,
    /// Fixed transform from the last joint frame.
    pub origin: Option<RawOrigin>,
}

/// Relative uncertainty (0.05 = ±5 %) per parameter group.
#[derive(Debug, Clone, Copy, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawRelative {
    /// Mass.
    pub mass: Option<f64>,
    /// Each centre-of-mass coordinate.
    pub com: Option<f64>,
    /// Each inertia tensor component.
    pub inertia: Option<f64>,
    /// Viscous friction.
    pub viscous: Option<f64>,
    /// Coulomb friction.
    pub coulomb: Option<f64>,
}

/// Uncertainty section: defaults for all links, then per-link overrides.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawUncertainty {
    /// Mass, relative.
    pub mass: f64,
    /// Centre of mass, relative per coordinate.
    pub com: f64,
    /// Inertia, relative per component.
    pub inertia: f64,
    /// Viscous friction, relative.
    pub viscous: f64,
    /// Coulomb friction, relative.
    pub coulomb: f64,
    /// Absolute floors of the half-widths (a zero product of inertia still
    /// gets a width): half-width `max(relative · |x|, floor)`.
    #[serde(default)]
    pub floor: RawFloor,
    /// Overrides for single links.
    #[serde(default, rename = "link")]
    pub links: Vec<RawLinkOverride>,
}

/// Absolute floors of the uncertainty half-widths (all default 0).
#[derive(Debug, Clone, Copy, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RawFloor {
    /// Mass, kg.
    #[serde(default)]
    pub mass: f64,
    /// Each centre-of-mass coordinate, m.
    #[serde(default)]
    pub com: f64,
    /// Each inertia tensor component, kg m².
    #[serde(default)]
    pub inertia: f64,
    /// Viscous friction, N m s.
    #[serde(default)]
    pub viscous: f64,
    /// Coulomb friction, N m.
    #[serde(default)]
    pub coulomb: f64,
}

/// An override for one link (1-based, as in the DH table).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLinkOverride {
    /// Link number, `1..=dof`.
    pub link: usize,
    /// The overridden values.
    #[serde(flatten)]
    pub relative: RawRelative,
}

/// Payload: a point mass in `[0, mass_max]` whose centre lies in a box in
/// the flange frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPayload {
    /// Upper mass bound, kg.
    pub mass_max: f64,
    /// Lower corner of the centre-of-mass box, flange frame, m.
    pub com_min: [f64; 3],
    /// Upper corner of the centre-of-mass box, flange frame, m.
    pub com_max: [f64; 3],
}

/// A point fixed in a frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFramePoint {
    /// Frame number: 0 base, `1..=dof` joints, `dof + 1` flange.
    pub frame: usize,
    /// Coordinates in that frame, m.
    pub point: [f64; 3],
}

/// A robot capsule.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSsl {
    /// Name.
    pub name: String,
    /// Radius r_v, m.
    pub radius: f64,
    /// First segment end.
    pub a: RawFramePoint,
    /// Second segment end.
    pub b: RawFramePoint,
}
