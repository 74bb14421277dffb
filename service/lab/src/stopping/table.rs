//! The stopping table of a robot (ISO 10218-1 Annex B as makers lay it
//! out): for each joint, its single-axis stop at 33 / 66 / 100 % of its
//! speed limit, of its extension and of the payload bound, each stop found
//! and verified by the check itself.
//!
//! **The pose of a row.** `poses` poses are drawn uniformly over the joint
//! ranges (within ±π, seeded). For joint `j` the *lever* of a pose is the
//! flange origin's distance from joint `j`'s axis, and the *reach* the
//! largest lever of the drawn poses; the pose of extension level `e` is,
//! among the drawn poses whose lever is within 5 % of the reach of
//! `e · reach` (the closest one if none is), the one whose robust gravity
//! torque on joint `j` is the largest share of its effort (at the payload
//! bound): the other joints where they load joint `j` most. Joint `j`
//! itself starts at the middle of its range, turning toward its upper end.
//!
//! **A row's stop.** [`axis_stop`] with the payload bound at the row's
//! level; if the check's work budget ends its search first, the search is
//! repeated with an unlimited budget and the row says so
//! ([`Row::within_budget`]): the service itself answers `stop` to that
//! motion.

use super::axis_move::{AxisMove, axis_move};
use super::axis_stop::{AxisStop, axis_stop};
use super::peaks::Binding;
use super::replay::{ReplayCheck, replay_stop};
use super::static_load::static_load;
use rand::{RngExt, SeedableRng};
use ssm_core::RobotModel;
use ssm_core::config::CheckSettings;
use ssm_core::dynamics::DynamicsWorkspace;
use ssm_core::kinematics::{Frames, forward_kinematics};
use ssm_core::stop::StopTimeError;
use ssm_shm_types::MAX_DOF;

/// The levels of speed, extension and payload, as shares of their maxima.
pub const LEVELS: [f64; 3] = [1.0 / 3.0, 2.0 / 3.0, 1.0];

/// The 100 % speed level's share of the joint's speed limit: a state
/// exactly at the limit leaves the check's between-point margin no room
/// (the speed may only fall, but the margin is added both ways), so the
/// table's top speed is 99.9 % of the limit.
pub const TOP_SPEED: f64 = 0.999;

/// Joint `j`'s speed at `share` of its limit, the top at [`TOP_SPEED`],
/// rad/s.
pub fn level_speed(model: &RobotModel, j: usize, share: f64) -> f64 {
    share.min(TOP_SPEED) * model.limits.qd_max[j]
}

/// Within this share of the reach a drawn pose counts as at its level.
pub const EXTENSION_TOLERANCE: f64 = 0.05;

/// What to tabulate.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSpec {
    /// Joints (0-based).
    pub joints: Vec<usize>,
    /// Poses drawn for the extension levels.
    pub poses: usize,
    /// Vertex parameter sets each row's stop is replayed with.
    pub replay_sets: usize,
    /// Seed of the poses and the replay.
    pub seed: u64,
}

/// One row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Joint (0-based).
    pub joint: usize,
    /// Levels (shares of the maxima) of speed, extension, payload.
    pub levels: [f64; 3],
    /// Joint speed at the stop's start, rad/s.
    pub speed: f64,
    /// The pose's lever ÷ the reach.
    pub extension: f64,
    /// The lever, m.
    pub lever: f64,
    /// Payload bound, kg.
    pub payload: f64,
    /// The pose (joint `joint` at the start of the stop).
    pub pose: [f64; MAX_DOF],
    /// The stop.
    pub stop: AxisStop,
    /// The check's own budget verified it (else: verified only with an
    /// unlimited budget, or not at all).
    pub within_budget: bool,
    /// The tool point's (flange origin's) speed at the start, m/s:
    /// `speed · lever`.
    pub tool_speed: f64,
    /// The stop replayed apart from the check.
    pub replay: ReplayCheck,
}

impl Row {
    /// The stop verified (within the budget or beyond it).
    pub fn verified(&self) -> bool {
        self.stop.outcome.verified
    }

    /// The limit the stop comes closest to.
    pub fn binding(&self) -> Option<Binding> {
        self.stop.binding
    }
}

/// The flange origin's distance from joint `j`'s axis at `q`, m.
pub fn lever(model: &RobotModel, frames: &mut Frames<f64>, q: &[f64; MAX_DOF], j: usize) -> f64 {
    forward_kinematics(model, q, frames);
    let (o, r) = (frames.pos[j + 1], frames.rot[j + 1]);
    let a = [r.0[0][2], r.0[1][2], r.0[2][2]];
    let p = frames.pos[model.dof + 1].sub(&o).0;
    let along = p[0] * a[0] + p[1] * a[1] + p[2] * a[2];
    let d = [
        p[0] - along * a[0],
        p[1] - along * a[1],
        p[2] - along * a[2],
    ];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// The poses of joint `j`'s extension levels ([`LEVELS`]) from `drawn`:
/// `(pose, lever, lever ÷ reach)` each (see the module documentation).
pub fn extension_poses(
    model: &RobotModel,
    drawn: &[[f64; MAX_DOF]],
    j: usize,
) -> [([f64; MAX_DOF], f64, f64); 3] {
    let mut frames = Frames::new();
    let mut ws = DynamicsWorkspace::new();
    let l = &model.limits;
    let mid = 0.5 * (l.q_min[j] + l.q_max[j]);
    let scored: Vec<([f64; MAX_DOF], f64, f64)> = drawn
        .iter()
        .map(|q| {
            let mut q = *q;
            q[j] = mid;
            let lv = lever(model, &mut frames, &q, j);
            let load = static_load(model, &mut ws, &q)[j] / l.tau_max[j];
            (q, lv, load)
        })
        .collect();
    let reach = scored
        .iter()
        .map(|s| s.1)
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    LEVELS.map(|e| {
        let near = |s: &&([f64; MAX_DOF], f64, f64)| (s.1 / reach - e).abs() <= EXTENSION_TOLERANCE;
        let best = scored
            .iter()
            .filter(near)
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .or_else(|| {
                scored
                    .iter()
                    .min_by(|a, b| (a.1 / reach - e).abs().total_cmp(&(b.1 / reach - e).abs()))
            });
        best.map_or((model.home, 0.0, 0.0), |s| (s.0, s.1, s.1 / reach))
    })
}

/// The poses drawn for the extension levels.
pub fn draw_poses(model: &RobotModel, n: usize, seed: u64) -> Vec<[f64; MAX_DOF]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let l = &model.limits;
    (0..n.max(1))
        .map(|_| {
            core::array::from_fn(|i| {
                if i < model.dof {
                    let (lo, hi) = (
                        l.q_min[i].max(-core::f64::consts::PI),
                        l.q_max[i].min(core::f64::consts::PI),
                    );
                    lo + (hi - lo) * rng.random::<f64>()
                } else {
                    0.0
                }
            })
        })
        .collect()
}

/// The check's stop of `mv`; if the check's work budget ends the search
/// first, the stop found with an unlimited budget, and `false`.
pub fn service_stop(
    model: &RobotModel,
    settings: &CheckSettings,
    mv: &AxisMove,
) -> (AxisStop, bool) {
    let first = axis_stop(model, settings, mv);
    let out_of_budget = first.outcome.fallback == Some(StopTimeError::Budget)
        || first
            .violation
            .is_some_and(|v| v.limit == ssm_core::stop::Limit::Budget);
    if out_of_budget {
        let mut unlimited = settings.clone();
        unlimited.search.work_budget = 1 << 20;
        (axis_stop(model, &unlimited, mv), false)
    } else {
        (first, first.outcome.verified)
    }
}

/// Every row of the table: per joint of `spec`, extension × payload ×
/// speed at [`LEVELS`] (27 rows a joint).
pub fn stopping_table(model: &RobotModel, settings: &CheckSettings, spec: &TableSpec) -> Vec<Row> {
    let drawn = draw_poses(model, spec.poses, spec.seed);
    let mut rows = Vec::new();
    for &j in spec.joints.iter().filter(|&&j| j < model.dof) {
        let poses = extension_poses(model, &drawn, j);
        for (ei, (pose, lv, ext)) in poses.iter().enumerate() {
            for (pi, p) in LEVELS.iter().enumerate() {
                let payload = p * model.payload.mass_max;
                let Ok(m) = model.with_payload_max(payload) else {
                    continue;
                };
                for (si, s) in LEVELS.iter().enumerate() {
                    let speed = level_speed(model, j, *s);
                    let Ok(mv) = axis_move(&m, pose, j, 1.0, speed) else {
                        continue;
                    };
                    let (stop, within_budget) = service_stop(&m, settings, &mv);
                    let replay = replay_stop(
                        &m,
                        &mv.path,
                        &stop.outcome.plan,
                        spec.replay_sets,
                        spec.seed ^ ((j as u64) << 8),
                    );
                    rows.push(Row {
                        joint: j,
                        levels: [LEVELS[si], LEVELS[ei], LEVELS[pi]],
                        speed,
                        extension: *ext,
                        lever: *lv,
                        payload,
                        pose: *pose,
                        stop,
                        within_budget,
                        tool_speed: speed * lv,
                        replay,
                    });
                }
            }
        }
    }
    rows
}
