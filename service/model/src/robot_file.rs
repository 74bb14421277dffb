//! Robot files: any serial arm from the URDF its maker publishes.
//!
//! A robot file (TOML) names a URDF (relative to the robot file), the
//! chain `base_link → tip_link`, and what a URDF does not hold: the
//! acceleration and jerk limits, the uncertainty box, the payload bound,
//! a home pose and (optionally) the capsules:
//!
//! ```toml
//! name = "UR5"
//! urdf = "ur5/ur5_robot.urdf"
//! base_link = "base_link"
//! tip_link = "tool0"
//! home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
//! [limits]
//! qdd_max = 10.0          # one value for every joint, or one per joint
//! jerk_max = 5000.0
//! [uncertainty]           # as in the DH model files, plus absolute floors
//! mass = 0.05
//! com = 0.05
//! inertia = 0.10
//! viscous = 0.10
//! coulomb = 0.10
//! floor = { com = 0.005, inertia = 1e-4 }
//! [payload]
//! mass_max = 1.0
//! com_min = [-0.05, -0.05, 0.0]
//! com_max = [0.05, 0.05, 0.15]
//! [[ssl]]                 # optional: by link name, in that link's frame
//! name = "upper_arm"
//! radius = 0.08
//! a = { link = "upper_arm_link", point = [0.0, 0.0, 0.0] }
//! b = { link = "forearm_link", point = [0.0, 0.0, 0.0] }
//! ```
//!
//! Optional: `gravity = [x, y, z]` in the base frame (default `[0, 0,
//! −9.81]`: a side or hanging mount turns it) and `[mount]` (`kind =
//! "surface" | "body"`, `floor_height`, `body = { a, b, radius }`): what
//! the reference scenario keeps the arm clear of (docs/robots.md);
//! `[brakes]` (`delay`, `torque`, one value or one per joint): the
//! integrator's brake data for the stopping report's category 0
//! (docs/stopping.md). The check uses neither.
//!
//! The chain: the bodies are the links on the path from `base_link` to
//! `tip_link`; fixed joints on it are merged into their parent body, and
//! fixed side branches of its links into those links (they move with
//! them); a side branch behind a moving joint is an error (the chain
//! branches), and everything beyond the tip is the payload's. Moving
//! joints are revolute or continuous (a continuous joint gets the range
//! `±2π`); their position, speed and effort limits are the URDF's, their
//! friction its `<dynamics damping friction>` unless the robot file gives
//! `[friction]`. Meshes are not read. Each joint frame is turned so that
//! its axis is z (the core's convention), and the inertials and capsule
//! points are expressed in the turned frames: the kinematics and the
//! dynamics are the URDF's exactly (checked against Pinocchio by
//! `service/lab/tests/urdf_robots.rs`). Without `[[ssl]]` every body gets one capsule
//! from its joint's origin to the next joint's (radius
//! `capsule_radius`, default 0.06 m), the last one to the flange.
//!
//! Errors name the robot-file field, or the URDF element and its line.

use serde::Deserialize;
use ssm_core::model::raw::{
    InertiaReference, RawFlange, RawFramePoint, RawFriction, RawJoint, RawLimits, RawLink,
    RawModel, RawOrigin, RawPayload, RawSsl, RawUncertainty,
};
use ssm_core::model::{ModelError, RobotModel};
use std::path::{Path, PathBuf};

/// Position range of a continuous joint, rad (one turn either way).
pub const CONTINUOUS_RANGE: f64 = 2.0 * core::f64::consts::PI;

/// Default radius of the capsules made when a robot file gives none, m.
pub const DEFAULT_CAPSULE_RADIUS: f64 = 0.06;

/// Torque-rate limit when a robot file gives none: the effort limit per
/// millisecond (only used by the `check_torque_rate` option).
pub const DEFAULT_TAU_RATE_PER_EFFORT: f64 = 1000.0;

/// One value for every joint, or one per joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum PerJoint {
    /// The same for all joints.
    All(f64),
    /// Per joint, base to tip.
    Each(Vec<f64>),
}

impl PerJoint {
    fn get(&self, field: &str, n: usize) -> Result<Vec<f64>, RobotFileError> {
        match self {
            PerJoint::All(v) => Ok(vec![*v; n]),
            PerJoint::Each(v) if v.len() == n => Ok(v.clone()),
            PerJoint::Each(v) => Err(RobotFileError::Field {
                field: field.to_owned(),
                message: format!("has {} values; the chain has {n} joints", v.len()),
            }),
        }
    }
}

/// `[limits]`: what a URDF does not give.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileLimits {
    /// Acceleration limit, rad/s².
    pub qdd_max: PerJoint,
    /// Jerk limit, rad/s³.
    pub jerk_max: PerJoint,
    /// Torque-rate limit, N m/s (default: the effort limit per ms).
    pub tau_rate_max: Option<PerJoint>,
}

/// `[brakes]`: the integrator's brake data, for the category-0 column of
/// `ssm stopping-report` (the check does not use it).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileBrakes {
    /// From the stop signal until the brake's torque acts, s.
    pub delay: PerJoint,
    /// The brake's torque (dynamic, the least it guarantees), N m.
    pub torque: PerJoint,
}

/// The `[brakes]` of a robot file's text, per joint `(delay s, torque N m)`
/// for `n` joints, validated (finite, delay ≥ 0, torque > 0); `None` if
/// the file has none.
pub fn read_brakes(text: &str, n: usize) -> Result<Option<Vec<(f64, f64)>>, RobotFileError> {
    let file: RobotFile =
        toml::from_str(text).map_err(|e| RobotFileError::Format(e.to_string()))?;
    let Some(b) = file.brakes else {
        return Ok(None);
    };
    let delay = b.delay.get("brakes.delay", n)?;
    let torque = b.torque.get("brakes.torque", n)?;
    for (i, (d, t)) in delay.iter().zip(&torque).enumerate() {
        if !(d.is_finite() && *d >= 0.0) {
            return Err(RobotFileError::Field {
                field: format!("brakes.delay[{i}]"),
                message: format!("is {d}: a delay is a finite number of seconds >= 0"),
            });
        }
        if !(t.is_finite() && *t > 0.0) {
            return Err(RobotFileError::Field {
                field: format!("brakes.torque[{i}]"),
                message: format!("is {t}: a brake torque is a finite number of N m > 0"),
            });
        }
    }
    Ok(Some(delay.into_iter().zip(torque).collect()))
}

/// `[friction]`: overrides the URDF's `<dynamics>`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileFriction {
    /// Viscous coefficient, N m s.
    pub viscous: PerJoint,
    /// Coulomb coefficient, N m.
    pub coulomb: PerJoint,
}

/// A capsule end: a point in a link's frame (the URDF link frame).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkPoint {
    /// Link name (on the chain, or `base_link`).
    pub link: String,
    /// Coordinates in the link frame, m.
    pub point: [f64; 3],
}

/// A capsule by link names.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSsl {
    /// Name.
    pub name: String,
    /// Radius, m.
    pub radius: f64,
    /// First end.
    pub a: LinkPoint,
    /// Second end.
    pub b: LinkPoint,
}

/// The robot file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Free-text name (default: the URDF's robot name).
    pub name: Option<String>,
    /// The URDF, relative to the robot file.
    pub urdf: String,
    /// First link of the chain (fixed to the world).
    pub base_link: String,
    /// Last link of the chain (the flange).
    pub tip_link: String,
    /// Gravity in the base frame (default `[0, 0, −9.81]`).
    pub gravity: Option<[f64; 3]>,
    /// How the base is mounted (default: on a surface, on the floor).
    pub mount: Option<ssm_core::model::raw::RawMount>,
    /// The integrator's brake data (for the stopping report's category 0).
    pub brakes: Option<FileBrakes>,
    /// Home pose, one value per joint, rad (within the limits).
    pub home: Vec<f64>,
    /// Limits the URDF lacks.
    pub limits: FileLimits,
    /// Friction, instead of the URDF's.
    pub friction: Option<FileFriction>,
    /// Uncertainty box.
    pub uncertainty: RawUncertainty,
    /// Payload bounds.
    pub payload: RawPayload,
    /// Radius of the capsules made when `ssl` is empty, m.
    pub capsule_radius: Option<f64>,
    /// Where `package://` mesh references are: URI prefix → directory
    /// (relative to the robot file), for `ssm fit-capsules`.
    #[serde(default)]
    pub mesh_dirs: std::collections::BTreeMap<String, String>,
    /// Capsules.
    #[serde(default)]
    pub ssl: Vec<FileSsl>,
}

/// A link of the chain (or fixed to it) and where it sits: in the frame of
/// the URDF child link of its body's moving joint (`body` `k ≥ 1`), or of
/// the base (`body` 0).
#[derive(Debug, Clone)]
pub struct ChainLink {
    /// The link's name.
    pub link: String,
    /// Body index: 0 the base, `k` the `k`-th moving joint's link.
    pub body: usize,
    /// Name of the link whose frame `rot`/`pos` are in (the body's URDF
    /// child link, or the base link).
    pub body_link: String,
    /// Rotation of the link frame in the body link's frame.
    pub rot: [[f64; 3]; 3],
    /// Origin of the link frame in the body link's frame, m.
    pub pos: [f64; 3],
}

/// The links of the chain `base_link → tip_link` of `file` in the URDF
/// `text`, with their fixed side branches (the loader's rule).
///
/// # Errors
///
/// As [`build`] for the chain.
pub fn chain_links(
    file: &RobotFile,
    text: &str,
    path: &str,
) -> Result<(urdf_rs::Robot, Vec<ChainLink>), RobotFileError> {
    let robot = parse_urdf(text, path)?;
    let links = {
        let ch = chain(&robot, file, text, path)?;
        let body_link = |b: usize| {
            if b == 0 {
                file.base_link.clone()
            } else {
                ch.joints[b - 1].child.link.clone()
            }
        };
        ch.links
            .iter()
            .map(|(l, b, tf)| ChainLink {
                link: l.clone(),
                body: *b,
                body_link: body_link(*b),
                rot: tf.rot,
                pos: tf.pos,
            })
            .collect()
    };
    Ok((robot, links))
}

/// What loading a robot file did beyond building the model: what it left
/// out, in words an integrator can check against the arm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadNotes {
    /// Moving joints that branch off the base's links (a head, a laser):
    /// ignored, since they cannot move the arm.
    pub ignored_joints: Vec<String>,
    /// Links beyond `tip_link` (a hand, cameras): their mass is not the
    /// arm's; the payload bound must cover it.
    pub beyond_tip: Vec<String>,
    /// Their total mass, kg (the URDF's inertials).
    pub mass_beyond_tip: f64,
}

/// What loading `file` (URDF `text`, read from `path`) leaves out: see
/// [`LoadNotes`].
///
/// # Errors
///
/// As [`build`] for the chain.
pub fn load_notes(file: &RobotFile, text: &str, path: &str) -> Result<LoadNotes, RobotFileError> {
    build_with_notes(file, text, path).map(|(_, n)| n)
}

/// [`LoadNotes`] of the parsed URDF `robot` and its `chain`.
fn notes_of(robot: &urdf_rs::Robot, ch: &Chain<'_>, file: &RobotFile) -> LoadNotes {
    let mut beyond: Vec<&str> = Vec::new();
    let mut k = 0;
    let mut frontier = vec![file.tip_link.as_str()];
    while k < frontier.len() {
        let at = frontier[k];
        k += 1;
        for j in robot.joints.iter().filter(|j| j.parent.link == at) {
            frontier.push(j.child.link.as_str());
            beyond.push(j.child.link.as_str());
        }
        if frontier.len() > robot.links.len() + 1 {
            break; // a loop; the chain's checks name it
        }
    }
    let mass = |name: &str| {
        robot
            .links
            .iter()
            .find(|l| l.name == name)
            .map_or(0.0, |l| l.inertial.mass.value)
    };
    LoadNotes {
        ignored_joints: ch.ignored.clone(),
        mass_beyond_tip: beyond.iter().map(|n| mass(n)).sum(),
        beyond_tip: beyond.iter().map(|n| (*n).to_owned()).collect(),
    }
}

/// Why a robot file was not loaded.
#[derive(Debug, thiserror::Error)]
pub enum RobotFileError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not valid TOML, or not the robot-file format (the message names the
    /// field and line).
    #[error("robot file does not match the format: {0}")]
    Format(String),
    /// A robot-file field has a value that cannot be used.
    #[error("robot file field `{field}` {message}")]
    Field {
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The URDF is not valid XML or URDF.
    #[error("URDF {path}: {message}")]
    Urdf {
        /// The URDF path.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// The URDF's chain or one of its elements cannot be used.
    #[error("URDF {path}, {element} (line {line}): {message}")]
    Element {
        /// The URDF path.
        path: String,
        /// E.g. `link "wrist_1_link"`.
        element: String,
        /// Line in the URDF (0 if not found).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The model built from it failed validation.
    #[error("{0}")]
    Model(#[from] ModelError),
}

/// Whether `text` is a robot file (it names a URDF) rather than a DH
/// model file.
pub fn is_robot_file(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("urdf"))
}

/// A robot file as read: the file, its URDF's text and path.
#[derive(Debug, Clone)]
pub struct RobotSources {
    /// The robot file.
    pub file: RobotFile,
    /// The URDF's text.
    pub urdf: String,
    /// The URDF's path (relative to the robot file's folder).
    pub urdf_path: PathBuf,
}

/// Parse the robot file `text` (read from `path`) and read its URDF.
///
/// # Errors
///
/// [`RobotFileError::Format`], or [`RobotFileError::Io`] for the URDF.
pub fn read_sources(text: &str, path: &Path) -> Result<RobotSources, RobotFileError> {
    let file: RobotFile =
        toml::from_str(text).map_err(|e| RobotFileError::Format(e.to_string()))?;
    let urdf_path = path
        .parent()
        .map_or_else(|| PathBuf::from(&file.urdf), |d| d.join(&file.urdf));
    let urdf = read(&urdf_path)?;
    Ok(RobotSources {
        file,
        urdf,
        urdf_path,
    })
}

/// Build the validated model of the robot file `text` (read from `path`).
///
/// # Errors
///
/// See [`RobotFileError`].
pub fn robot_file_model(text: &str, path: &Path) -> Result<RobotModel, RobotFileError> {
    let s = read_sources(text, path)?;
    build(&s.file, &s.urdf, &s.urdf_path.display().to_string())
}

/// Read a robot file and its URDF, and build the validated model.
///
/// # Errors
///
/// See [`RobotFileError`].
pub fn load_robot_file(path: impl AsRef<Path>) -> Result<RobotModel, RobotFileError> {
    let path = path.as_ref();
    robot_file_model(&read(path)?, path)
}

/// Parse the URDF `text` (read from `path`).
fn parse_urdf(text: &str, path: &str) -> Result<urdf_rs::Robot, RobotFileError> {
    urdf_rs::read_from_string(text).map_err(|e| {
        locate_urdf_error(text, path).unwrap_or_else(|| RobotFileError::Urdf {
            path: path.to_owned(),
            message: e.to_string(),
        })
    })
}

/// The joint types a URDF may name.
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// The value of attribute `attr` in the tag text `tag` (`<limit a="1" …`).
fn attribute<'t>(tag: &'t str, attr: &str) -> Option<&'t str> {
    for q in ['"', '\''] {
        let key = format!(" {attr}={q}");
        if let Some(i) = tag.find(&key) {
            let rest = &tag[i + key.len()..];
            return rest.find(q).map(|e| &rest[..e]);
        }
    }
    None
}

/// The element and line of what urdf-rs refused, found by reading the
/// text again (its messages, serde's, name neither): an empty or non-XML
/// text, an unknown joint type, a mass or limit that is no number, a
/// `<limit>` without `effort` or `velocity`. `None` if none of these.
fn locate_urdf_error(text: &str, path: &str) -> Option<RobotFileError> {
    if !text.contains("<robot") {
        return Some(RobotFileError::Urdf {
            path: path.to_owned(),
            message: "not a URDF: no <robot> element (is it XML at all?)".into(),
        });
    }
    let line_at = |at: usize| text[..at].matches('\n').count() + 1;
    let mut at = 0;
    // The enclosing <joint>/<link> of a tag, by its name, for messages.
    let mut owner: (&str, &str) = ("robot", "");
    while let Some(i) = text[at..].find('<') {
        let start = at + i;
        let end = text[start..].find('>').map_or(text.len(), |e| start + e);
        let tag = &text[start..end];
        at = end.max(start + 1);
        let elem = |kind: &str, name: &str, message: String| RobotFileError::Element {
            path: path.to_owned(),
            element: format!("{kind} \"{name}\""),
            line: line_at(start),
            message,
        };
        if tag.starts_with("<joint ") || tag.starts_with("<joint\t") {
            owner = ("joint", attribute(tag, "name").unwrap_or(""));
            if let Some(t) = attribute(tag, "type")
                && !JOINT_TYPES.contains(&t)
            {
                return Some(elem(
                    "joint",
                    owner.1,
                    format!(
                        "has type=\"{t}\"; a URDF joint is one of {}",
                        JOINT_TYPES.join(", ")
                    ),
                ));
            }
        } else if tag.starts_with("<link ") || tag.starts_with("<link\t") {
            owner = ("link", attribute(tag, "name").unwrap_or(""));
        } else if tag.starts_with("<mass ") {
            if let Some(v) = attribute(tag, "value")
                && v.trim().parse::<f64>().is_err()
            {
                return Some(elem(
                    owner.0,
                    owner.1,
                    format!("has <mass value=\"{v}\">: give a number in kg, no unit"),
                ));
            }
        } else if tag.starts_with("<limit ") {
            for a in ["effort", "velocity", "lower", "upper"] {
                if let Some(v) = attribute(tag, a)
                    && v.trim().parse::<f64>().is_err()
                {
                    return Some(elem(
                        owner.0,
                        owner.1,
                        format!("has <limit {a}=\"{v}\">: give a number in SI units, no unit"),
                    ));
                }
            }
            for a in ["effort", "velocity"] {
                if attribute(tag, a).is_none() {
                    return Some(elem(
                        owner.0,
                        owner.1,
                        format!("has a <limit> without {a}=: the URDF format requires it"),
                    ));
                }
            }
        }
    }
    None
}

/// The error about the URDF element `<tag name="name">` of `text` (read
/// from `path`), with its line.
pub fn element_error(
    path: &str,
    text: &str,
    tag: &str,
    name: &str,
    message: String,
) -> RobotFileError {
    RobotFileError::Element {
        path: path.to_owned(),
        element: format!("{tag} \"{name}\""),
        line: line_of(text, tag, name),
        message,
    }
}

/// The text of the file at `path` (an error naming it).
pub(crate) fn read(path: &Path) -> Result<String, RobotFileError> {
    std::fs::read_to_string(path).map_err(|source| RobotFileError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// The line of the element `<tag name="name"` in `text` (1-based; 0 if
/// not found).
pub fn line_of(text: &str, tag: &str, name: &str) -> usize {
    let quoted = [format!("name=\"{name}\""), format!("name='{name}'")];
    let mut from = 0;
    while let Some(at) = quoted
        .iter()
        .filter_map(|q| text[from..].find(q.as_str()).map(|i| from + i))
        .min()
    {
        let open = text[..at].rfind('<').unwrap_or(0);
        if text[open + 1..].starts_with(tag) {
            return text[..at].matches('\n').count() + 1;
        }
        from = at + 1;
    }
    0
}

/// A 3×3 matrix, row-major.
pub type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn tr(a: &M3) -> M3 {
    core::array::from_fn(|i| core::array::from_fn(|j| a[j][i]))
}

fn mv(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

fn add(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| a[i] + b[i])
}

const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A rigid transform `x ↦ rot · x + pos`.
#[derive(Debug, Clone, Copy)]
pub struct Tf {
    /// Rotation (row-major).
    pub rot: M3,
    /// Translation, m.
    pub pos: [f64; 3],
}

impl Tf {
    const ID: Tf = Tf {
        rot: I3,
        pos: [0.0; 3],
    };
    /// The transform of a URDF `<origin xyz rpy>`.
    pub fn of(p: &urdf_rs::Pose) -> Tf {
        Tf {
            rot: ssm_core::model::rpy_matrix(p.rpy.0),
            pos: p.xyz.0,
        }
    }
    /// `self` then `b` (`b` expressed in `self`'s frame).
    pub fn then(&self, b: &Tf) -> Tf {
        Tf {
            rot: mul(&self.rot, &b.rot),
            pos: self.apply(&b.pos),
        }
    }
    /// The point `p` mapped: `rot · p + pos`.
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        add(&mv(&self.rot, p), &self.pos)
    }
    fn rotated(rot: M3) -> Tf {
        Tf { rot, pos: [0.0; 3] }
    }
}

/// A rotation taking z to the unit vector `a`.
fn z_to(a: &[f64; 3]) -> M3 {
    let [x, y, z] = *a;
    if z > 1.0 - 1e-15 {
        return I3;
    }
    if z < -1.0 + 1e-15 {
        // Half a turn about x.
        return [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
    }
    // Rodrigues about k = z × a / |z × a|, angle acos(z).
    let s = (x * x + y * y).sqrt();
    let (kx, ky) = (-y / s, x / s);
    let (c, sn) = (z, s);
    let v = 1.0 - c;
    [
        [c + kx * kx * v, kx * ky * v, ky * sn],
        [kx * ky * v, c + ky * ky * v, -kx * sn],
        [-ky * sn, kx * sn, c],
    ]
}

/// Mass, centre of mass and inertia about it (a 3×3 matrix), in one frame.
#[derive(Debug, Clone, Copy)]
struct Body {
    m: f64,
    c: [f64; 3],
    i: M3,
}

impl Body {
    const ZERO: Body = Body {
        m: 0.0,
        c: [0.0; 3],
        i: [[0.0; 3]; 3],
    };

    /// A link's inertial, in the frame `tf` maps the link frame into.
    fn of(l: &urdf_rs::Link, tf: &Tf) -> Body {
        let ine = &l.inertial;
        let t = tf.then(&Tf::of(&ine.origin));
        let n = &ine.inertia;
        let local = [
            [n.ixx, n.ixy, n.ixz],
            [n.ixy, n.iyy, n.iyz],
            [n.ixz, n.iyz, n.izz],
        ];
        Body {
            m: ine.mass.value,
            c: t.pos,
            i: mul(&mul(&t.rot, &local), &tr(&t.rot)),
        }
    }

    /// The union of two rigid bodies (parallel-axis theorem).
    fn join(&self, o: &Body) -> Body {
        let m = self.m + o.m;
        if m <= 0.0 {
            return Body::ZERO;
        }
        let c: [f64; 3] = core::array::from_fn(|k| (self.m * self.c[k] + o.m * o.c[k]) / m);
        let shift = |b: &Body| -> M3 {
            let d: [f64; 3] = core::array::from_fn(|k| b.c[k] - c[k]);
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            core::array::from_fn(|r| {
                core::array::from_fn(|s| {
                    b.i[r][s] + b.m * (if r == s { dd } else { 0.0 } - d[r] * d[s])
                })
            })
        };
        let (a, b) = (shift(self), shift(o));
        Body {
            m,
            c,
            i: core::array::from_fn(|r| core::array::from_fn(|s| a[r][s] + b[r][s])),
        }
    }

    /// In the frame whose rotation (in this body's frame) is `r`.
    fn seen_from(&self, r: &M3) -> Body {
        let rt = tr(r);
        Body {
            m: self.m,
            c: mv(&rt, &self.c),
            i: mul(&mul(&rt, &self.i), r),
        }
    }
}

/// The chain between base and tip, as the loader sees it.
struct Chain<'a> {
    /// The moving joints, base to tip.
    joints: Vec<&'a urdf_rs::Joint>,
    /// Per moving joint: the fixed transform from the previous moving
    /// joint's child link (or the base) to this joint's origin frame.
    before: Vec<Tf>,
    /// Fixed transform from the last moving joint's child to the tip.
    to_tip: Tf,
    /// Every link on the path and the fixed side branches: (name, body
    /// index 0..=n where 0 is the base and k the k-th moving joint's
    /// child, transform from that body's URDF child frame to the link).
    links: Vec<(String, usize, Tf)>,
    /// Moving joints off the base's links, ignored (they cannot move the
    /// arm).
    ignored: Vec<String>,
}

/// What every URDF must be before its chain is read: a tree. Link names
/// unique, and no link the child of two joints (Pinocchio refuses both).
fn tree_rules(robot: &urdf_rs::Robot, text: &str, path: &str) -> Result<(), RobotFileError> {
    for (k, l) in robot.links.iter().enumerate() {
        if robot.links[..k].iter().any(|o| o.name == l.name) {
            return Err(element_error(
                path,
                text,
                "link",
                &l.name,
                "is defined twice: link names must be unique (rename one)".into(),
            ));
        }
        let mut parents = robot.joints.iter().filter(|j| j.child.link == l.name);
        if let (Some(a), Some(b)) = (parents.next(), parents.next()) {
            return Err(element_error(
                path,
                text,
                "link",
                &l.name,
                format!(
                    "is the child of two joints, \"{}\" and \"{}\": a URDF is a tree (one \
                     parent joint per link)",
                    a.name, b.name
                ),
            ));
        }
    }
    Ok(())
}

fn chain<'a>(
    robot: &'a urdf_rs::Robot,
    file: &RobotFile,
    text: &str,
    path: &str,
) -> Result<Chain<'a>, RobotFileError> {
    let elem =
        |tag: &str, name: &str, message: String| element_error(path, text, tag, name, message);
    tree_rules(robot, text, path)?;
    for (field, name) in [("base_link", &file.base_link), ("tip_link", &file.tip_link)] {
        if !robot.links.iter().any(|l| &l.name == name) {
            return Err(RobotFileError::Field {
                field: field.to_owned(),
                message: format!("names link \"{name}\", which {path} does not have"),
            });
        }
    }
    // Walk up from the tip to the base.
    let mut up = Vec::new();
    let mut at = file.tip_link.as_str();
    while at != file.base_link {
        let Some(j) = robot.joints.iter().find(|j| j.child.link == at) else {
            return Err(elem(
                "link",
                at,
                format!(
                    "no joint leads to it from base_link \"{}\": tip_link is not below base_link",
                    file.base_link
                ),
            ));
        };
        up.push(j);
        at = j.parent.link.as_str();
        if up.len() > robot.joints.len() {
            return Err(elem("joint", &j.name, "the joints form a loop".into()));
        }
    }
    up.reverse();
    let on_path: Vec<&str> = core::iter::once(file.base_link.as_str())
        .chain(up.iter().map(|j| j.child.link.as_str()))
        .collect();
    let mut out = Chain {
        joints: Vec::new(),
        before: Vec::new(),
        to_tip: Tf::ID,
        links: vec![(file.base_link.clone(), 0, Tf::ID)],
        ignored: Vec::new(),
    };
    let mut acc = Tf::ID;
    for j in &up {
        use urdf_rs::JointType as T;
        match j.joint_type {
            T::Fixed => {
                acc = acc.then(&Tf::of(&j.origin));
                out.links
                    .push((j.child.link.clone(), out.joints.len(), acc));
            }
            T::Revolute | T::Continuous if j.mimic.is_some() => {
                let of = j.mimic.as_ref().map_or("", |m| m.joint.as_str());
                return Err(elem(
                    "joint",
                    &j.name,
                    format!(
                        "mimics joint \"{of}\" (<mimic>): the check would treat it as an \
                         independent joint; a coupled joint on the chain is not supported \
                         (end the chain before it, or make it fixed)"
                    ),
                ));
            }
            T::Revolute | T::Continuous => {
                out.before.push(acc.then(&Tf::of(&j.origin)));
                out.joints.push(j);
                acc = Tf::ID;
                out.links
                    .push((j.child.link.clone(), out.joints.len(), Tf::ID));
            }
            _ => {
                return Err(elem(
                    "joint",
                    &j.name,
                    format!(
                        "is {:?}; the chain's moving joints must be revolute or continuous",
                        j.joint_type
                    ),
                ));
            }
        }
    }
    out.to_tip = acc;
    // Side branches off the path (not beyond the tip): fixed ones move
    // with their link; a moving one makes the chain branch.
    let tip = file.tip_link.as_str();
    let mut k = 0;
    while k < out.links.len() {
        let (name, body, tf) = out.links[k].clone();
        k += 1;
        if name == tip {
            continue;
        }
        for j in robot.joints.iter().filter(|j| j.parent.link == name) {
            if on_path.contains(&j.child.link.as_str()) {
                continue;
            }
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                if body == 0 {
                    // Off the base (a head, a laser on the torso): it
                    // cannot move the arm's joints. Ignored, and said so.
                    out.ignored.push(j.name.clone());
                    continue;
                }
                return Err(elem(
                    "joint",
                    &j.name,
                    format!(
                        "moves link \"{}\" off the chain at link \"{name}\": the chain branches \
                         (choose a tip_link at or before \"{name}\", or make the branch fixed)",
                        j.child.link
                    ),
                ));
            }
            out.links
                .push((j.child.link.clone(), body, tf.then(&Tf::of(&j.origin))));
        }
    }
    Ok(out)
}

/// Build the model of `file` from the URDF `text` (read from `path`).
///
/// # Errors
///
/// See [`RobotFileError`].
pub fn build(file: &RobotFile, text: &str, path: &str) -> Result<RobotModel, RobotFileError> {
    build_with_notes(file, text, path).map(|(m, _)| m)
}

/// [`build`], and what the loading left out ([`LoadNotes`]), from one
/// parse of the URDF.
///
/// # Errors
///
/// See [`RobotFileError`].
pub fn build_with_notes(
    file: &RobotFile,
    text: &str,
    path: &str,
) -> Result<(RobotModel, LoadNotes), RobotFileError> {
    let robot = parse_urdf(text, path)?;
    let ch = chain(&robot, file, text, path)?;
    let model = model_of(&robot, &ch, file, text, path)?;
    Ok((model, notes_of(&robot, &ch, file)))
}

/// The model of the parsed URDF `robot` and its chain `ch`.
fn model_of(
    robot: &urdf_rs::Robot,
    ch: &Chain<'_>,
    file: &RobotFile,
    text: &str,
    path: &str,
) -> Result<RobotModel, RobotFileError> {
    let n = ch.joints.len();
    let max = ssm_shm_types::MAX_DOF;
    if n == 0 || n > max {
        return Err(RobotFileError::Field {
            field: "tip_link".into(),
            message: format!(
                "gives a chain of {n} moving joints from \"{}\"; between 1 and {max} are supported",
                file.base_link
            ),
        });
    }
    let elem =
        |tag: &str, name: &str, message: String| element_error(path, text, tag, name, message);
    // Frame turns: joint frame k is the child link frame turned so that
    // the axis is z.
    let mut turn = Vec::with_capacity(n);
    for j in &ch.joints {
        let a = j.axis.xyz.0;
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if !(norm > 1e-9) || !norm.is_finite() {
            return Err(elem(
                "joint",
                &j.name,
                "has no axis (zero or not finite)".into(),
            ));
        }
        turn.push(z_to(&a.map(|x| x / norm)));
    }
    let qdd = file.limits.qdd_max.get("limits.qdd_max", n)?;
    let jerk = file.limits.jerk_max.get("limits.jerk_max", n)?;
    let tau_rate = match &file.limits.tau_rate_max {
        Some(p) => Some(p.get("limits.tau_rate_max", n)?),
        None => None,
    };
    let friction = match &file.friction {
        Some(f) => Some((
            f.viscous.get("friction.viscous", n)?,
            f.coulomb.get("friction.coulomb", n)?,
        )),
        None => None,
    };
    // Bodies: every link in body k's URDF child frame, then turned.
    let mut bodies = vec![Body::ZERO; n + 1];
    for (name, body, tf) in &ch.links {
        if *body == 0 {
            continue; // fixed to the base: carries no torque
        }
        if let Some(l) = robot.links.iter().find(|l| &l.name == name) {
            let m = l.inertial.mass.value;
            if !(m >= 0.0 && m.is_finite()) {
                return Err(elem(
                    "link",
                    name,
                    format!("has <mass value=\"{m}\">: a mass must be finite and not negative"),
                ));
            }
            bodies[*body] = bodies[*body].join(&Body::of(l, tf));
        }
    }
    let mut joints = Vec::with_capacity(n);
    for (k, j) in ch.joints.iter().enumerate() {
        let lim = &j.limit;
        let continuous = matches!(j.joint_type, urdf_rs::JointType::Continuous);
        let (q_min, q_max) = if continuous && lim.lower == 0.0 && lim.upper == 0.0 {
            (-CONTINUOUS_RANGE, CONTINUOUS_RANGE)
        } else {
            (lim.lower, lim.upper)
        };
        if !(q_min < q_max) {
            return Err(elem(
                "joint",
                &j.name,
                format!("has no position limits (<limit lower={q_min} upper={q_max}>)"),
            ));
        }
        if !(lim.velocity > 0.0) || !(lim.effort > 0.0) {
            return Err(elem(
                "joint",
                &j.name,
                format!(
                    "has no speed or effort limit (<limit velocity={} effort={}>)",
                    lim.velocity, lim.effort
                ),
            ));
        }
        let b = bodies[k + 1].seen_from(&turn[k]);
        let link_name = &j.child.link;
        if !(b.m > 0.0) {
            return Err(elem(
                "link",
                link_name,
                format!(
                    "has mass {} (with the fixed links merged into it): a moving body needs a positive mass",
                    b.m
                ),
            ));
        }
        // Placement: previous turn's inverse · fixed part · this turn.
        let prev = if k == 0 { I3 } else { turn[k - 1] };
        let t = Tf::rotated(tr(&prev))
            .then(&ch.before[k])
            .then(&Tf::rotated(turn[k]));
        let (viscous, coulomb) = match &friction {
            Some((v, c)) => (v[k], c[k]),
            None => j
                .dynamics
                .as_ref()
                .map_or((0.0, 0.0), |d| (d.damping, d.friction)),
        };
        joints.push(RawJoint {
            name: j.name.clone(),
            dh: None,
            origin: Some(RawOrigin {
                xyz: t.pos,
                rpy: None,
                rot: Some(t.rot),
            }),
            limits: RawLimits {
                q_min,
                q_max,
                qd_max: lim.velocity,
                qdd_max: qdd[k],
                jerk_max: jerk[k],
                tau_max: lim.effort,
                tau_rate_max: tau_rate
                    .as_ref()
                    .map_or(DEFAULT_TAU_RATE_PER_EFFORT * lim.effort, |r| r[k]),
            },
            friction: RawFriction { viscous, coulomb },
            link: RawLink {
                mass: b.m,
                com: b.c,
                inertia: [
                    b.i[0][0], b.i[0][1], b.i[0][2], b.i[1][1], b.i[1][2], b.i[2][2],
                ],
            },
        });
    }
    let last = turn[n - 1];
    let flange = Tf::rotated(tr(&last)).then(&ch.to_tip);
    // A link's point as a frame point of the model: frame 0 the base,
    // k the k-th joint frame (turned), the tip's links in frame n.
    let frame_point = |lp: &LinkPoint, field: &str| -> Result<RawFramePoint, RobotFileError> {
        let Some((_, body, tf)) = ch.links.iter().find(|(l, _, _)| *l == lp.link) else {
            return Err(RobotFileError::Field {
                field: format!("{field}.link"),
                message: format!(
                    "names link \"{}\", which is not on the chain {} → {}",
                    lp.link, file.base_link, file.tip_link
                ),
            });
        };
        let p = tf.apply(&lp.point);
        let p = if *body == 0 {
            p
        } else {
            mv(&tr(&turn[body - 1]), &p)
        };
        Ok(RawFramePoint {
            frame: *body,
            point: p,
        })
    };
    let mut ssl = Vec::new();
    for (k, s) in file.ssl.iter().enumerate() {
        let f = format!("ssl[{k}]");
        ssl.push(RawSsl {
            name: s.name.clone(),
            radius: s.radius,
            a: frame_point(&s.a, &format!("{f}.a"))?,
            b: frame_point(&s.b, &format!("{f}.b"))?,
        });
    }
    if ssl.is_empty() {
        // One capsule per body: from its joint's origin to the next joint's
        // origin (the last to the flange), skipping coincident origins.
        let r = file.capsule_radius.unwrap_or(DEFAULT_CAPSULE_RADIUS);
        for k in 0..n {
            let next = if k + 1 < n {
                let t = Tf::rotated(tr(&turn[k])).then(&ch.before[k + 1]);
                t.pos
            } else {
                flange.pos
            };
            let len = next.iter().map(|x| x * x).sum::<f64>().sqrt();
            if len < 1e-3 || ssl.len() >= ssm_shm_types::MAX_SSL {
                continue;
            }
            ssl.push(RawSsl {
                name: ch.joints[k].child.link.clone(),
                radius: r,
                a: RawFramePoint {
                    frame: k + 1,
                    point: [0.0; 3],
                },
                b: RawFramePoint {
                    frame: k + 1,
                    point: next,
                },
            });
        }
    }
    let raw = RawModel {
        name: file.name.clone().unwrap_or_else(|| robot.name.clone()),
        gravity: file.gravity.unwrap_or([0.0, 0.0, -9.81]),
        inertia_reference: InertiaReference::Com,
        joints,
        flange: RawFlange {
            dh: None,
            origin: Some(RawOrigin {
                xyz: flange.pos,
                rpy: None,
                rot: Some(flange.rot),
            }),
        },
        uncertainty: file.uncertainty.clone(),
        payload: file.payload,
        ssl,
        home: file.home.clone(),
        mount: file.mount,
    };
    RobotModel::from_raw(&raw).map_err(|e| rename(e, ch, text, path))
}

/// A model error about `joints[k].…` said of the URDF element it came from.
fn rename(e: ModelError, ch: &Chain<'_>, text: &str, path: &str) -> RobotFileError {
    if let ModelError::Invalid { field, problem } = &e
        && let Some(rest) = field.strip_prefix("joints[")
        && let Some((k, sub)) = rest.split_once(']')
        && let Ok(k) = k.parse::<usize>()
        && let Some(j) = ch.joints.get(k)
    {
        let (tag, name) = if sub.starts_with(".link") {
            ("link", j.child.link.as_str())
        } else {
            ("joint", j.name.as_str())
        };
        return element_error(
            path,
            text,
            tag,
            name,
            format!("{} ({field}) {problem}", sub.trim_start_matches('.')),
        );
    }
    RobotFileError::Model(e)
}
