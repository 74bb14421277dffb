//! One command's scene: capsules as spheres and cylinders, zones coloured
//! by the decision, the model's frames; encoded as Foxglove's protobuf
//! schemas and a JSON record for plots.

use crate::recording::wire::from_bytes;
use foxglove::Encode;
use foxglove::schemas::{
    Color, CylinderPrimitive, FrameTransform, FrameTransforms, KeyValuePair, Pose, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use ssm_core::RobotModel;
use ssm_core::kinematics::{Frames, forward_kinematics, local_transform, ssl_end_points};
use ssm_core::scalar::{M3, V3};
use ssm_shm_types::{
    Action, FLAG_FALLBACK, HumanState, MAX_DOF, MAX_SSL, Reason, RobotState, SafetyCommand,
};
use std::borrow::Cow;
use std::collections::VecDeque;

/// Topic of the `foxglove.SceneUpdate` messages.
pub const SCENE_TOPIC: &str = "/ssm/view/scene";
/// Topic of the `foxglove.FrameTransforms` messages.
pub const TF_TOPIC: &str = "/ssm/view/tf";
/// Topic of the JSON check records (for Foxglove's plots).
pub const CHECK_TOPIC: &str = "/ssm/view/check";
/// The robot's base frame (the model's frame 0): every entity's frame and
/// the root of the transforms.
pub const BASE_FRAME: &str = "base";
/// The flange frame (the model's last frame).
pub const FLANGE_FRAME: &str = "flange";
/// Entity holding every robot capsule (solid).
pub const ROBOT_ENTITY: &str = "robot";
/// Entity holding every human capsule.
pub const HUMANS_ENTITY: &str = "humans";
/// Entity holding the decision as text.
pub const STATUS_ENTITY: &str = "status";
/// Prefix of the zone entities: `zone/0`, `zone/1`, … (one per robot
/// capsule of the model, translucent, coloured by [`ZoneState`]).
pub const ZONE_ENTITY_PREFIX: &str = "zone/";

/// Alpha of the zones.
const ZONE_ALPHA: f64 = 0.25;
/// Colour of the robot capsules.
const ROBOT_COLOR: [f64; 4] = [0.35, 0.45, 0.60, 1.0];
/// Colour of the human capsules.
const HUMAN_COLOR: [f64; 4] = [0.60, 0.35, 0.85, 0.9];
/// Robot states kept to find the one a command answers (`state_seq`):
/// 64 at the recorder's rates is more than the command lags behind.
const KEEP_ROBOT: usize = 64;
/// Human samples kept likewise (`human_seq`).
const KEEP_HUMAN: usize = 16;

/// The JSON schema of the check records ([`CHECK_TOPIC`]).
const CHECK_SCHEMA: &str = r#"{
  "title": "ssm.view.Check",
  "description": "One safety check (ssm::SafetyCommand::v3) as numbers for plots; docs/foxglove.md",
  "type": "object",
  "properties": {
    "seq": {"type": "integer"},
    "stamp_ns": {"type": "integer"},
    "state_seq": {"type": "integer"},
    "human_seq": {"type": "integer"},
    "action": {"type": "string", "enum": ["continue", "stop"]},
    "stop": {"type": "integer", "description": "1 for a stop, else 0"},
    "reason": {"type": "string"},
    "reason_code": {"type": "integer"},
    "state": {"type": "string", "enum": ["continue", "fallback", "danger", "rejected"]},
    "min_clearance": {"type": ["number", "null"], "description": "m; null: none (nobody seen, or rejected)"},
    "t_s": {"type": ["number", "null"], "description": "s; null without a plan"},
    "t_wc": {"type": ["number", "null"]},
    "gamma": {"type": ["number", "null"]},
    "gamma_dot": {"type": ["number", "null"]},
    "radii": {"type": "array", "items": {"type": "number"}},
    "radius_max": {"type": ["number", "null"]},
    "humans": {"type": "integer", "description": "human capsules in the sample read"},
    "q": {"type": "array", "items": {"type": "number"}, "description": "rad, the answered robot state"}
  }
}"#;

/// What a command decided, as the zones show it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneState {
    /// Continue: clear, or the robot at rest (green).
    Continue,
    /// Stop: no stop verified in this check, or a restart refused
    /// without a verified stop (orange).
    Fallback,
    /// Stop: the robot executes a stop, or stays at rest because its
    /// restart would enter an occupied zone (yellow).
    Stopping,
    /// Stop: a human inside a zone while the robot moves (red).
    Danger,
    /// Stop: the inputs were stale, invalid, out of order, of another
    /// version or of an unknown path (grey).
    Rejected,
}

impl ZoneState {
    /// The state of command `c`.
    pub fn of(c: &SafetyCommand) -> Self {
        match Reason::from_u32(c.reason) {
            Some(Reason::Danger) => Self::Danger,
            Some(Reason::NoVerifiedStop) => Self::Fallback,
            Some(Reason::RobotStopping | Reason::DangerAtRest) => Self::Stopping,
            Some(Reason::Clear | Reason::RobotAtRest) => {
                if c.flags & FLAG_FALLBACK != 0 {
                    Self::Fallback
                } else {
                    Self::Continue
                }
            }
            _ => Self::Rejected,
        }
    }

    /// Lower-case name (the `state` of a check record).
    pub fn name(self) -> &'static str {
        match self {
            Self::Continue => "continue",
            Self::Fallback => "fallback",
            Self::Stopping => "stopping",
            Self::Danger => "danger",
            Self::Rejected => "rejected",
        }
    }

    /// Opaque colour, RGBA in 0..=1 (the zones use it at alpha 0.25).
    pub fn rgba(self) -> [f64; 4] {
        match self {
            Self::Continue => [0.20, 0.75, 0.30, 1.0],
            Self::Fallback => [1.00, 0.60, 0.10, 1.0],
            Self::Stopping => [0.95, 0.85, 0.15, 1.0],
            Self::Danger => [0.90, 0.15, 0.15, 1.0],
            Self::Rejected => [0.55, 0.55, 0.55, 1.0],
        }
    }
}

/// A channel of the view: what an MCAP file or the WebSocket server
/// declares for it.
#[derive(Debug, Clone)]
pub struct ViewChannel {
    /// Topic.
    pub topic: &'static str,
    /// Schema name (`foxglove.SceneUpdate`, …).
    pub schema_name: String,
    /// Schema encoding (`protobuf`, `jsonschema`).
    pub schema_encoding: String,
    /// Schema data (a `FileDescriptorSet`, a JSON schema).
    pub schema_data: Cow<'static, [u8]>,
    /// Message encoding (`protobuf`, `json`).
    pub message_encoding: String,
}

fn channel_of<T: Encode>(topic: &'static str) -> ViewChannel {
    let (schema_name, schema_encoding, schema_data) = match T::get_schema() {
        Some(s) => (s.name, s.encoding, s.data),
        None => (String::new(), String::new(), Cow::Borrowed(&[][..])),
    };
    ViewChannel {
        topic,
        schema_name,
        schema_encoding,
        schema_data,
        message_encoding: T::get_message_encoding(),
    }
}

/// The view's channels, in the order of [`View::parts`]: scene,
/// transforms, check records.
pub fn view_channels() -> [ViewChannel; 3] {
    [
        channel_of::<SceneUpdate>(SCENE_TOPIC),
        channel_of::<FrameTransforms>(TF_TOPIC),
        ViewChannel {
            topic: CHECK_TOPIC,
            schema_name: "ssm.view.Check".into(),
            schema_encoding: "jsonschema".into(),
            schema_data: Cow::Borrowed(CHECK_SCHEMA.as_bytes()),
            message_encoding: "json".into(),
        },
    ]
}

/// A view message could not be encoded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// Protobuf encoding failed (a buffer too small: not with a `Vec`).
    #[error("protobuf: {0}")]
    Protobuf(<SceneUpdate as Encode>::Error),
    /// JSON encoding failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// One command's view, encoded, in the order of [`view_channels`].
#[derive(Debug, Clone, Default)]
pub struct View {
    /// `foxglove.SceneUpdate`, protobuf.
    pub scene: Vec<u8>,
    /// `foxglove.FrameTransforms`, protobuf.
    pub transforms: Vec<u8>,
    /// The check record, JSON.
    pub check: Vec<u8>,
}

impl View {
    /// The messages, in the order of [`view_channels`].
    pub fn parts(&self) -> [&[u8]; 3] {
        [&self.scene, &self.transforms, &self.check]
    }
}

/// Builds the view of every command from the inputs seen before it.
///
/// Feed it the recorded samples in the order received ([`Self::sample`]);
/// each command gives a [`View`].
#[derive(Debug, Clone)]
pub struct SceneBuilder {
    model: RobotModel,
    frame_names: Vec<String>,
    frames: Frames<f64>,
    robots: VecDeque<RobotState>,
    humans: VecDeque<HumanState>,
    view: View,
}

/// The frames' names: `base`, the joint names (frames 1..=dof), `flange`;
/// `joint<i>` for a name that is empty or taken.
fn frame_names(model: &RobotModel) -> Vec<String> {
    let mut names = vec![BASE_FRAME.to_owned()];
    for i in 0..model.dof {
        let n = model.joint_names.get(i).map_or("", String::as_str);
        let taken = n.is_empty() || n == FLANGE_FRAME || names.iter().any(|m| m == n);
        names.push(if taken {
            format!("joint{}", i + 1)
        } else {
            n.to_owned()
        });
    }
    names.push(FLANGE_FRAME.to_owned());
    names
}

fn v3(p: &V3<f64>) -> Vector3 {
    Vector3 {
        x: p.0[0],
        y: p.0[1],
        z: p.0[2],
    }
}

fn color(c: [f64; 4]) -> Color {
    Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a: c[3],
    }
}

const IDENTITY: Quaternion = Quaternion {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

/// The unit quaternion of a rotation matrix (row-major, orthonormal).
pub(crate) fn quaternion(m: &M3<f64>) -> Quaternion {
    let r = &m.0;
    let tr = r[0][0] + r[1][1] + r[2][2];
    let (x, y, z, w) = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        (
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
            0.25 * s,
        )
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        (
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        )
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        (
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        )
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        (
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        )
    };
    let n = (x * x + y * y + z * z + w * w).sqrt();
    Quaternion {
        x: x / n,
        y: y / n,
        z: z / n,
        w: w / n,
    }
}

/// The rotation taking the z axis onto unit vector `u` (a Foxglove
/// cylinder's axis is its z axis).
fn z_onto(u: [f64; 3]) -> Quaternion {
    let w = 1.0 + u[2];
    if w < 1e-9 {
        // u = −z: half a turn about x.
        return Quaternion {
            x: 1.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
    }
    // (w, z × u) normalised: z × u = (−u_y, u_x, 0).
    let (x, y) = (-u[1], u[0]);
    let n = (x * x + y * y + w * w).sqrt();
    Quaternion {
        x: x / n,
        y: y / n,
        z: 0.0,
        w: w / n,
    }
}

fn finite(p: &[f64; 3]) -> bool {
    p.iter().all(|x| x.is_finite())
}

/// A capsule of radius `r` about segment `a`–`b`: two spheres and, when
/// the ends are apart, a cylinder; nothing for a non-finite one.
fn capsule(entity: &mut SceneEntity, a: [f64; 3], b: [f64; 3], r: f64, c: [f64; 4]) {
    if !(finite(&a) && finite(&b) && r.is_finite() && r >= 0.0) {
        return;
    }
    let d = 2.0 * r;
    let sphere = |p: [f64; 3]| SpherePrimitive {
        pose: Some(Pose {
            position: Some(Vector3 {
                x: p[0],
                y: p[1],
                z: p[2],
            }),
            orientation: Some(IDENTITY),
        }),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: Some(color(c)),
    };
    entity.spheres.push(sphere(a));
    let axis = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if len < 1e-6 {
        return;
    }
    entity.spheres.push(sphere(b));
    let u = [axis[0] / len, axis[1] / len, axis[2] / len];
    entity.cylinders.push(CylinderPrimitive {
        pose: Some(Pose {
            position: Some(Vector3 {
                x: 0.5 * (a[0] + b[0]),
                y: 0.5 * (a[1] + b[1]),
                z: 0.5 * (a[2] + b[2]),
            }),
            orientation: Some(z_onto(u)),
        }),
        size: Some(Vector3 { x: d, y: d, z: len }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color(c)),
    });
}

/// `ns` of `CLOCK_MONOTONIC` as a Foxglove time.
fn timestamp(ns: u64) -> Option<Timestamp> {
    let sec = u32::try_from(ns / 1_000_000_000).ok()?;
    Timestamp::new_checked(sec, (ns % 1_000_000_000) as u32)
}

fn reason_name(c: &SafetyCommand) -> &'static str {
    Reason::from_u32(c.reason).map_or("unknown", |r| r.name())
}

fn is_stop(c: &SafetyCommand) -> bool {
    c.action == Action::Stop as u32
}

/// A command's clearance, `None` when it has none (nobody seen: MAX;
/// rejected: NaN).
fn clearance(c: &SafetyCommand) -> Option<f64> {
    (c.min_clearance.is_finite() && c.min_clearance != f64::MAX).then_some(c.min_clearance)
}

fn radii(c: &SafetyCommand) -> &[f64] {
    &c.radii[..(c.num_radii as usize).min(MAX_SSL)]
}

/// The check record ([`CHECK_TOPIC`]).
#[derive(serde::Serialize)]
struct CheckRecord<'a> {
    seq: u64,
    stamp_ns: u64,
    state_seq: u64,
    human_seq: u64,
    action: &'static str,
    stop: u8,
    reason: &'static str,
    reason_code: u32,
    state: &'static str,
    min_clearance: Option<f64>,
    t_s: Option<f64>,
    t_wc: f64,
    gamma: Option<f64>,
    gamma_dot: Option<f64>,
    radii: &'a [f64],
    radius_max: Option<f64>,
    humans: u32,
    q: &'a [f64],
}

impl SceneBuilder {
    /// A builder for `model` (the model the service runs with).
    pub fn new(model: RobotModel) -> Self {
        Self {
            frame_names: frame_names(&model),
            model,
            frames: Frames::new(),
            robots: VecDeque::with_capacity(KEEP_ROBOT),
            humans: VecDeque::with_capacity(KEEP_HUMAN),
            view: View::default(),
        }
    }

    /// The model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Names of the frames [`Self::frame_transforms`] places: `base`,
    /// one per joint, `flange`.
    pub fn frame_names(&self) -> &[String] {
        &self.frame_names
    }

    /// Note a robot state (for the commands that answer it).
    pub fn robot_state(&mut self, s: &RobotState) {
        if self.robots.len() == KEEP_ROBOT {
            self.robots.pop_front();
        }
        self.robots.push_back(*s);
    }

    /// Note a human sample.
    pub fn human_state(&mut self, h: &HumanState) {
        if self.humans.len() == KEEP_HUMAN {
            self.humans.pop_front();
        }
        self.humans.push_back(*h);
    }

    /// Take one recorded sample of channel `k` (the order of
    /// `services::ALL`: robot state, path, human, command) as bytes; a
    /// command gives its view.
    ///
    /// # Errors
    ///
    /// [`SceneError`] if the view cannot be encoded.
    pub fn sample(&mut self, k: usize, bytes: &[u8]) -> Result<Option<&View>, SceneError> {
        match k {
            0 => {
                if let Some(s) = from_bytes::<RobotState>(bytes) {
                    self.robot_state(&s);
                }
                Ok(None)
            }
            2 => {
                if let Some(h) = from_bytes::<HumanState>(bytes) {
                    self.human_state(&h);
                }
                Ok(None)
            }
            3 => match from_bytes::<SafetyCommand>(bytes) {
                Some(c) => self.command(&c).map(Some),
                None => Ok(None),
            },
            _ => Ok(None),
        }
    }

    /// The joint positions of the robot state `c` answers (`state_seq`),
    /// else of the latest state, else the model's home pose.
    pub fn answered_q(&self, c: &SafetyCommand) -> [f64; MAX_DOF] {
        self.robots
            .iter()
            .rev()
            .find(|s| s.seq == c.state_seq)
            .or_else(|| self.robots.back())
            .map_or(self.model.home, |s| s.q)
    }

    /// The human sample `c` read (`human_seq`; none if 0), else the
    /// latest.
    fn answered_human(&self, c: &SafetyCommand) -> Option<&HumanState> {
        if c.human_seq == 0 {
            return None;
        }
        self.humans
            .iter()
            .rev()
            .find(|h| h.seq == c.human_seq)
            .or_else(|| self.humans.back())
    }

    /// The scene of command `c`: entity [`ROBOT_ENTITY`], one
    /// `zone/<k>` per robot capsule of the model (radius `radii[k]`, or
    /// the capsule's own beyond `num_radii`), [`HUMANS_ENTITY`] and
    /// [`STATUS_ENTITY`]; all in [`BASE_FRAME`], stamped `c.stamp_ns`.
    pub fn scene_update(&mut self, c: &SafetyCommand) -> SceneUpdate {
        let q = self.answered_q(c);
        let q_ok = q[..self.model.dof].iter().all(|x| x.is_finite());
        forward_kinematics(&self.model, &q, &mut self.frames);
        let ends = ssl_end_points(&self.model, &self.frames);
        let state = ZoneState::of(c);
        let stamp = timestamp(c.stamp_ns);
        let entity = |id: String| SceneEntity {
            timestamp: stamp,
            frame_id: BASE_FRAME.to_owned(),
            id,
            ..Default::default()
        };
        let n_ssl = self.model.ssl.len().min(MAX_SSL);
        let mut robot = entity(ROBOT_ENTITY.to_owned());
        let mut zones = Vec::with_capacity(n_ssl);
        let mut top = f64::NEG_INFINITY;
        let [zr, zg, zb, _] = state.rgba();
        let zone_color = [zr, zg, zb, ZONE_ALPHA];
        for (k, s) in self.model.ssl.iter().enumerate().take(n_ssl) {
            let (a, b) = (ends[k].0.0, ends[k].1.0);
            let r_zone = if k < c.num_radii as usize {
                c.radii[k]
            } else {
                s.radius
            };
            let mut zone = entity(format!("{ZONE_ENTITY_PREFIX}{k}"));
            zone.metadata = vec![
                KeyValuePair {
                    key: "capsule".into(),
                    value: s.name.clone(),
                },
                KeyValuePair {
                    key: "radius_m".into(),
                    value: format!("{r_zone:.4}"),
                },
                KeyValuePair {
                    key: "state".into(),
                    value: state.name().into(),
                },
            ];
            if q_ok {
                capsule(&mut robot, a, b, s.radius, ROBOT_COLOR);
                capsule(&mut zone, a, b, r_zone, zone_color);
                if r_zone.is_finite() {
                    top = top.max(a[2].max(b[2]) + r_zone);
                }
            }
            zones.push(zone);
        }
        let mut humans = entity(HUMANS_ENTITY.to_owned());
        let mut n_humans = 0u32;
        if let Some(h) = self.answered_human(c) {
            let n = (h.count as usize).min(h.capsules.len());
            for cap in &h.capsules[..n] {
                capsule(&mut humans, cap.a, cap.b, cap.radius, HUMAN_COLOR);
                n_humans += 1;
            }
        }
        let mut status = entity(STATUS_ENTITY.to_owned());
        let z = if top.is_finite() { top + 0.15 } else { 1.5 };
        let fmt = |v: Option<f64>, unit: &str| {
            v.map_or_else(|| "–".to_owned(), |x| format!("{x:.3} {unit}"))
        };
        let t_s = (c.plan_valid == 1).then_some(c.plan.t_s);
        status.texts.push(TextPrimitive {
            pose: Some(Pose {
                position: Some(Vector3 { x: 0.0, y: 0.0, z }),
                orientation: Some(IDENTITY),
            }),
            billboard: true,
            font_size: 16.0,
            scale_invariant: true,
            color: Some(color(state.rgba())),
            text: format!(
                "{} ({})\nclearance {}  t_s {}\ncheck {}  humans {}",
                if is_stop(c) { "STOP" } else { "continue" },
                reason_name(c),
                fmt(clearance(c), "m"),
                fmt(t_s, "s"),
                c.seq,
                n_humans
            ),
        });
        let mut entities = Vec::with_capacity(n_ssl + 3);
        entities.push(robot);
        entities.extend(zones);
        entities.push(humans);
        entities.push(status);
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    /// The model's frames at the `q` of the robot state `c` answers: one
    /// transform per joint frame and the flange, each in its parent
    /// (`base` → first joint → … → `flange`), stamped `c.stamp_ns`.
    pub fn frame_transforms(&self, c: &SafetyCommand) -> FrameTransforms {
        let q = self.answered_q(c);
        let n = self.model.dof;
        let stamp = timestamp(c.stamp_ns);
        let mut transforms = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let qi = if i < n { q[i] } else { 0.0 };
            if !qi.is_finite() {
                continue;
            }
            let (rot, pos) = local_transform(&self.model.joints[i], qi);
            let (Some(parent), Some(child)) =
                (self.frame_names.get(i), self.frame_names.get(i + 1))
            else {
                continue;
            };
            transforms.push(FrameTransform {
                timestamp: stamp,
                parent_frame_id: parent.clone(),
                child_frame_id: child.clone(),
                translation: Some(v3(&pos)),
                rotation: Some(quaternion(&rot)),
            });
        }
        FrameTransforms { transforms }
    }

    /// The view of command `c`, encoded (buffers reused).
    ///
    /// # Errors
    ///
    /// [`SceneError`] if a message cannot be encoded.
    pub fn command(&mut self, c: &SafetyCommand) -> Result<&View, SceneError> {
        let scene = self.scene_update(c);
        let tf = self.frame_transforms(c);
        let q = self.answered_q(c);
        let n_humans = self
            .answered_human(c)
            .map_or(0, |h| h.count.min(h.capsules.len() as u32));
        let r = radii(c);
        let record = CheckRecord {
            seq: c.seq,
            stamp_ns: c.stamp_ns,
            state_seq: c.state_seq,
            human_seq: c.human_seq,
            action: if is_stop(c) { "stop" } else { "continue" },
            stop: u8::from(is_stop(c)),
            reason: reason_name(c),
            reason_code: c.reason,
            state: ZoneState::of(c).name(),
            min_clearance: clearance(c),
            t_s: (c.plan_valid == 1).then_some(c.plan.t_s),
            t_wc: c.t_wc,
            gamma: (c.plan_valid == 1).then_some(c.plan.gamma),
            gamma_dot: (c.plan_valid == 1).then_some(c.plan.gamma_dot),
            radii: r,
            radius_max: r.iter().copied().reduce(f64::max),
            humans: n_humans,
            q: &q[..self.model.dof],
        };
        let v = &mut self.view;
        v.scene.clear();
        v.transforms.clear();
        v.check.clear();
        scene.encode(&mut v.scene).map_err(SceneError::Protobuf)?;
        tf.encode(&mut v.transforms).map_err(SceneError::Protobuf)?;
        serde_json::to_writer(&mut v.check, &record)?;
        Ok(&self.view)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code
    use super::*;
    use foxglove::Decode;

    fn rot_of(q: &Quaternion) -> [[f64; 3]; 3] {
        let (x, y, z, w) = (q.x, q.y, q.z, q.w);
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    #[test]
    fn quaternions_give_back_the_frames_of_the_forward_kinematics() {
        let model = ssm_core::RobotModel::panda().unwrap();
        let mut f = Frames::new();
        forward_kinematics(&model, &[0.3, -0.7, 1.1, -2.0, 0.4, 1.9, -0.8, 0.0], &mut f);
        for r in &f.rot {
            let sut = rot_of(&quaternion(r));
            for i in 0..3 {
                for j in 0..3 {
                    assert!((sut[i][j] - r.0[i][j]).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn a_cylinder_axis_lies_along_its_capsule() {
        for u in [
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [0.6, -0.48, 0.64],
        ] {
            let r = rot_of(&z_onto(u));
            for k in 0..3 {
                assert!((r[k][2] - u[k]).abs() < 1e-12, "{u:?}");
            }
        }
    }

    #[test]
    fn the_chained_transforms_reach_the_flange_of_the_forward_kinematics() {
        let model = ssm_core::RobotModel::panda().unwrap();
        let mut sut = SceneBuilder::new(model.clone());
        let q = [0.3, -0.7, 1.1, -2.0, 0.4, 1.9, -0.8, 0.0];
        sut.robot_state(&RobotState {
            seq: 5,
            q,
            ..Default::default()
        });
        let c = SafetyCommand {
            state_seq: 5,
            ..Default::default()
        };
        let tf = sut.frame_transforms(&c);
        assert_eq!(tf.transforms.len(), model.dof + 1);
        // Compose base → flange.
        let mut rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut pos = [0.0; 3];
        for t in &tf.transforms {
            let p = t.translation.unwrap();
            let r = rot_of(&t.rotation.unwrap());
            let p = [p.x, p.y, p.z];
            for k in 0..3 {
                pos[k] += (0..3).map(|j| rot[k][j] * p[j]).sum::<f64>();
            }
            let mut next = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    next[i][j] = (0..3).map(|k| rot[i][k] * r[k][j]).sum();
                }
            }
            rot = next;
        }
        let mut f = Frames::new();
        forward_kinematics(&model, &q, &mut f);
        for k in 0..3 {
            assert!((pos[k] - f.pos[model.dof + 1].0[k]).abs() < 1e-12);
        }
    }

    #[test]
    fn zones_are_one_per_capsule_with_the_commands_radii_and_colour() {
        let model = ssm_core::RobotModel::panda().unwrap();
        let n = model.ssl.len();
        let mut sut = SceneBuilder::new(model);
        let mut c = SafetyCommand {
            action: Action::Stop as u32,
            reason: Reason::Danger as u32,
            num_radii: n as u32,
            // Nobody seen: no clearance.
            min_clearance: f64::MAX,
            ..Default::default()
        };
        for k in 0..n {
            c.radii[k] = 0.5 + 0.01 * k as f64;
        }
        let view = sut.command(&c).unwrap().clone();
        let scene = SceneUpdate::decode(&view.scene[..]).unwrap();
        let zones: Vec<_> = scene
            .entities
            .iter()
            .filter(|e| e.id.starts_with(ZONE_ENTITY_PREFIX))
            .collect();
        assert_eq!(zones.len(), n);
        for (k, z) in zones.iter().enumerate() {
            let d = z.spheres[0].size.unwrap().x;
            assert!((d - 2.0 * c.radii[k]).abs() < 1e-12);
            let col = z.spheres[0].color.unwrap();
            assert_eq!([col.r, col.g, col.b], [0.90, 0.15, 0.15]);
        }
        let check: serde_json::Value = serde_json::from_slice(&view.check).unwrap();
        assert_eq!(check["state"], "danger");
        assert_eq!(check["stop"], 1);
        assert!(check["min_clearance"].is_null());
    }

    #[test]
    fn the_state_follows_the_reason() {
        let c = |reason: Reason, flags: u32| SafetyCommand {
            reason: reason as u32,
            flags,
            ..Default::default()
        };
        assert_eq!(ZoneState::of(&c(Reason::Clear, 0)), ZoneState::Continue);
        assert_eq!(
            ZoneState::of(&c(Reason::RobotAtRest, 0)),
            ZoneState::Continue
        );
        assert_eq!(
            ZoneState::of(&c(Reason::Clear, FLAG_FALLBACK)),
            ZoneState::Fallback
        );
        assert_eq!(
            ZoneState::of(&c(Reason::NoVerifiedStop, FLAG_FALLBACK)),
            ZoneState::Fallback
        );
        assert_eq!(
            ZoneState::of(&c(Reason::RobotStopping, 0)),
            ZoneState::Stopping
        );
        assert_eq!(
            ZoneState::of(&c(Reason::DangerAtRest, 0)),
            ZoneState::Stopping
        );
        assert_eq!(ZoneState::of(&c(Reason::Danger, 0)), ZoneState::Danger);
        for r in [
            Reason::StaleInput,
            Reason::InvalidInput,
            Reason::OutOfOrder,
            Reason::WrongVersion,
            Reason::UnknownPath,
        ] {
            assert_eq!(ZoneState::of(&c(r, 0)), ZoneState::Rejected);
        }
    }
}
