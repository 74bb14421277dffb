//! The reference scenario as inputs of the check (open loop): a random
//! Panda task (start pose, five waypoints, 2 s rest-to-rest quintic legs,
//! each leg also robustly torque-feasible at the payload bound and clear
//! of the floor and of the robot's base column) and the walking human,
//! sampled into the messages the service receives.
//!
//! Waypoints are drawn over the joint range ([`REFERENCE_SPREAD`]: each
//! joint uniform within its position limits, 5 % of its range inside
//! both), so that the arm reaches the human's line; the former draw,
//! within 1 rad of the ready pose, stays available
//! ([`Spread::around_ready`], [`reference_task_with`]).
//!
//! Clearance (our choice, [`leg_clear`]): at [`CLEARANCE_POINTS`] evenly
//! spaced points of each leg (in joint space, the leg is a straight line),
//! every capsule stays above the floor `z = 0` (the robot stands on it),
//! and the capsules not attached to the shoulder (all but the first) stay
//! out of the base column, a capsule of radius [`BASE_COLUMN_RADIUS`]
//! from the floor to the shoulder (frame 2). Between two check points an
//! end of a capsule moves up to about 0.13 m; a scan 20 times finer of
//! 200 reference tasks found no capsule below the floor (the lowest
//! 1.2 mm above it). Collisions between the arm's own links are not
//! checked (beyond what the joint limits exclude).

use rand::SeedableRng;
use ssm_core::dynamics::{DynamicsWorkspace, robust_torque_bounds};
use ssm_core::kinematics::{Frames, forward_kinematics, ssl_end_points};
use ssm_core::model::RobotModel;
use ssm_core::scalar::V3;
use ssm_core::zones::segment_distance;

use super::human::{HumanModel, walking_human};
use super::rules::{Refusals, Rule, up};
use super::trajectory::{
    KinematicLimits, Spread, Task, TaskError, joint_range_acceptance, random_task,
};
use ssm_core::model::MountKind;
use ssm_shm_types::{
    CONTRACT_VERSION, HumanState, MAX_DOF, PathMessage, RobotMode, RobotState, TimingPoint,
};

/// Where the reference task's waypoints are drawn: over the joint range.
pub const REFERENCE_SPREAD: Spread = Spread::joint_range();

/// Radius of the base column (the Panda's link 0 and the shoulder
/// housing, from the floor up to the shoulder), m: our choice, about the
/// housing's half width.
pub const BASE_COLUMN_RADIUS: f64 = 0.10;

/// Points of a leg (both ends included) at which [`leg_clear`] checks.
pub const CLEARANCE_POINTS: usize = 21;

/// Whether the capsules at `q` pass the scenario's rules
/// ([`pose_refusal`] finds none). `frames` is a buffer.
pub fn pose_clear(model: &RobotModel, frames: &mut Frames<f64>, q: &[f64; MAX_DOF]) -> bool {
    pose_refusal(model, frames, q).is_none()
}

/// The first rule of the scenario the capsules at `q` break, by the
/// model's mount ([`ssm_core::model::Mount`]):
///
/// * a base on a surface: every capsule on the `z ≥ 0` side of the base
///   (for those attached at the shoulder their axis, and none for those
///   on the base and the first link, which only turn about the base), and
///   out of the base column (from the base up to frame 1's origin: the
///   Panda's shoulder) but for those attached at or below the shoulder
///   (an end on frame 0, 1 or 2);
/// * a base on a body: every capsule but those on the base and the first
///   link out of the body's capsule;
/// * both: above the floor, `floor_height` below the base origin against
///   gravity, with the same margins (for a base on the floor with gravity
///   along `−z` that is the first rule itself).
///
/// `frames` is a buffer.
pub fn pose_refusal(
    model: &RobotModel,
    frames: &mut Frames<f64>,
    q: &[f64; MAX_DOF],
) -> Option<Rule> {
    forward_kinematics(model, q, frames);
    let ends = ssl_end_points(model, frames);
    let (foot, shoulder) = (V3::zero(), frames.pos[1]);
    let up = up(model);
    let floor = model.mount.floor_height;
    let surface = matches!(model.mount.kind, MountKind::Surface);
    // On a surface, on the floor, gravity along −z: the floor is the
    // mounting plane (one rule, counted as the floor).
    let floor_is_mount = surface && floor == 0.0 && up == [0.0, 0.0, 1.0];
    let height = |p: &V3<f64>| p.0[0] * up[0] + p.0[1] * up[1] + p.0[2] * up[2];
    for ((a, b), s) in ends.iter().zip(&model.ssl) {
        // A capsule attached at or below the shoulder (frames 0 to 2) is
        // part of the column itself: its axis stays above the floor (its
        // housing may reach down to the mounting plane); a capsule on the
        // base or the first link (frames 0 and 1) only turns about the
        // base.
        let at_shoulder = s.a.frame.min(s.b.frame) <= 2;
        let on_base = s.a.frame.max(s.b.frame) <= 1;
        let margin = if at_shoulder { 0.0 } else { s.radius };
        match model.mount.kind {
            MountKind::Surface => {
                if !(on_base || a.0[2].min(b.0[2]) - margin >= 0.0) {
                    return Some(if floor_is_mount {
                        Rule::Floor
                    } else {
                        Rule::MountingPlane
                    });
                }
                if !at_shoulder
                    && segment_distance(a, b, &foot, &shoulder).0 < s.radius + BASE_COLUMN_RADIUS
                {
                    return Some(Rule::BaseColumn);
                }
            }
            MountKind::Body {
                a: ba,
                b: bb,
                radius,
            } => {
                if !on_base && segment_distance(a, b, &V3(ba), &V3(bb)).0 < s.radius + radius {
                    return Some(Rule::Body);
                }
            }
        }
        if !floor_is_mount && !on_base && height(a).min(height(b)) - margin < -floor {
            return Some(Rule::Floor);
        }
    }
    None
}

/// Whether the straight joint-space leg `from → to` passes
/// [`pose_clear`] at [`CLEARANCE_POINTS`] evenly spaced points.
pub fn leg_clear(model: &RobotModel, from: &[f64; MAX_DOF], to: &[f64; MAX_DOF]) -> bool {
    leg_refusal(model, from, to).is_none()
}

/// The first rule a point of the straight joint-space leg `from → to`
/// breaks ([`pose_refusal`] at [`CLEARANCE_POINTS`] evenly spaced points).
pub fn leg_refusal(model: &RobotModel, from: &[f64; MAX_DOF], to: &[f64; MAX_DOF]) -> Option<Rule> {
    let mut frames = Frames::new();
    let n = CLEARANCE_POINTS.max(2) - 1;
    (0..=n).find_map(|k| {
        let s = k as f64 / n as f64;
        let q = core::array::from_fn(|i| from[i] + (to[i] - from[i]) * s);
        pose_refusal(model, &mut frames, &q)
    })
}

/// The kinematic limits of a model.
pub fn kinematic_limits(model: &RobotModel) -> KinematicLimits {
    let l = &model.limits;
    KinematicLimits {
        dof: model.dof,
        q_min: l.q_min,
        q_max: l.q_max,
        qd_max: l.qd_max,
        qdd_max: l.qdd_max,
        jerk_max: l.jerk_max,
    }
}

/// The first joint (0-based) whose robust torque exceeds its limit at one
/// of 41 points of the rest-to-rest quintic leg `from → to` of duration
/// `t`.
pub fn leg_torque_excess(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    from: &[f64; MAX_DOF],
    to: &[f64; MAX_DOF],
    t: f64,
) -> Option<usize> {
    (0..=40).find_map(|n| {
        let s = n as f64 / 40.0;
        let (p, v, a) = (
            10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
            (30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / t,
            (60.0 * s - 180.0 * s * s + 120.0 * s.powi(3)) / (t * t),
        );
        let q = core::array::from_fn(|i| from[i] + (to[i] - from[i]) * p);
        let qd = core::array::from_fn(|i| (to[i] - from[i]) * v);
        let qdd = core::array::from_fn(|i| (to[i] - from[i]) * a);
        let b = robust_torque_bounds(model, ws, &q, &qd, &qdd);
        (0..model.dof).find(|&i| b[i].lo.abs().max(b[i].hi.abs()) > model.limits.tau_max[i])
    })
}

/// The reference task for `seed`, starting at `t0` s: from the model's
/// home pose (the Panda's ready pose) through five waypoints drawn as [`REFERENCE_SPREAD`] says.
pub fn reference_task(model: &RobotModel, seed: u64, t0: f64) -> Result<Task, TaskError> {
    reference_task_with(model, seed, t0, REFERENCE_SPREAD)
}

/// The reference task for `seed`, starting at `t0` s, waypoints drawn as
/// `spread` says; every leg kinematically feasible, clear
/// ([`leg_refusal`]) and robustly torque-feasible
/// ([`leg_torque_excess`]).
pub fn reference_task_with(
    model: &RobotModel,
    seed: u64,
    t0: f64,
    spread: Spread,
) -> Result<Task, TaskError> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut ws = DynamicsWorkspace::new();
    let lim = kinematic_limits(model);
    // A slow arm (its legs reach little of its joint range): draw where a
    // leg can reach, not over the whole range (the Panda's draw is kept).
    let spread = match spread {
        Spread::JointRange { margin } if joint_range_acceptance(&lim, margin, 2.0) < 1e-3 => {
            Spread::Reachable { margin }
        }
        s => s,
    };
    if let Some(rule) = pose_refusal(model, &mut Frames::new(), &model.home) {
        return Err(TaskError::HomeRefused { rule });
    }
    // The refusals of the leg being drawn (reset when its start changes:
    // on a failure they are the failing leg's).
    let mut refused = Refusals::default();
    let mut leg_from = None;
    let drawn = random_task(&mut rng, &lim, &model.home, 5, 2.0, spread, t0, |a, b| {
        if leg_from != Some(*a) {
            leg_from = Some(*a);
            refused = Refusals::default();
        }
        let rule = leg_refusal(model, a, b).or_else(|| {
            leg_torque_excess(model, &mut ws, a, b, 2.0).map(|joint| Rule::Torque { joint })
        });
        if let Some(r) = rule {
            refused.add(r);
        }
        rule.is_none()
    });
    match drawn {
        Err(TaskError::NoFeasibleLeg { leg, kinematic, .. }) => Err(TaskError::NoClearLeg {
            leg,
            kinematic,
            refused,
        }),
        other => other,
    }
}

/// Messages at a check time, open loop (the robot follows its nominal law).
#[derive(Debug, Clone, Copy)]
pub struct ScenarioInputs {
    /// Robot state, sampled on the 1 kHz grid just before the check.
    pub robot: RobotState,
    /// The path message.
    pub path: PathMessage,
    /// The human sample.
    pub human: HumanState,
}

/// Build the messages of `task` and `human` for a check at `t0` s (robot
/// sample at the last 1 kHz tick at or before `t0`, human sample at `t0`).
pub fn scenario_inputs(
    task: &Task,
    human: &HumanModel,
    t0: f64,
    seq: u64,
    path_id: u64,
) -> ScenarioInputs {
    let t_state = (t0 * 1000.0).floor() / 1000.0;
    let tp: TimingPoint = task.timing.eval(t_state);
    let robot = RobotState::at_path_point(
        RobotMode::Following,
        seq,
        (t_state * 1e9).round() as u64,
        path_id,
        &task.path,
        &tp,
    );
    let path = PathMessage {
        version: CONTRACT_VERSION,
        reserved: 0,
        id: path_id,
        stamp_ns: (task.timing.start() * 1e9) as u64,
        path: task.path,
        timing: task.timing,
    };
    let caps = walking_human(human, t0);
    let mut hs = HumanState {
        version: CONTRACT_VERSION,
        count: caps.len() as u32,
        seq,
        stamp_ns: (t0 * 1e9).round() as u64,
        ..Default::default()
    };
    hs.capsules[..caps.len()].copy_from_slice(&caps);
    ScenarioInputs {
        robot,
        path,
        human: hs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::READY_POSE;

    fn lowest_point(model: &RobotModel, frames: &mut Frames<f64>, q: &[f64; MAX_DOF]) -> f64 {
        forward_kinematics(model, q, frames);
        ssl_end_points(model, frames)
            .iter()
            .zip(&model.ssl)
            .map(|((a, b), s)| a.0[2].min(b.0[2]) - s.radius)
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn the_floor_and_the_base_column_are_refused_the_ready_pose_is_not() {
        let model = RobotModel::panda().unwrap();
        let mut frames = Frames::new();
        assert!(pose_clear(&model, &mut frames, &READY_POSE));
        // Shoulder tilted far forward, elbow bent: the hand goes under
        // the floor.
        let down = ssm_shm_types::pad(&[0.0, 1.7, 0.0, -1.6, 0.0, 1.6, 0.0]);
        assert!(lowest_point(&model, &mut frames, &down) < 0.0);
        assert!(!pose_clear(&model, &mut frames, &down));
        // Elbow folded back and down along the column.
        let folded = ssm_shm_types::pad(&[0.0, -0.2, 0.0, -3.0, 0.0, 0.5, 0.0]);
        forward_kinematics(&model, &folded, &mut frames);
        let ends = ssl_end_points(&model, &frames);
        let column = segment_distance(&ends[3].0, &ends[3].1, &V3::zero(), &frames.pos[2]).0;
        assert!(
            column < model.ssl[3].radius + BASE_COLUMN_RADIUS,
            "{column}"
        );
        assert!(!pose_clear(&model, &mut frames, &folded));
        // A leg is refused if any point of it is, not only its ends.
        assert!(!leg_clear(&model, &READY_POSE, &down));
    }

    #[test]
    fn reference_legs_stay_above_the_floor_between_the_check_points_and_reach_out() {
        let model = RobotModel::panda().unwrap();
        let mut frames = Frames::new();
        let (mut dip, mut far): (f64, f64) = (f64::INFINITY, 0.0);
        for seed in 0..10 {
            let task = reference_task(&model, seed, 0.0).unwrap();
            for leg in task.waypoints.windows(2) {
                // 10 times finer than the check.
                for k in 0..=200 {
                    let s = k as f64 / 200.0;
                    let q = core::array::from_fn(|i| leg[0][i] + (leg[1][i] - leg[0][i]) * s);
                    dip = dip.min(lowest_point(&model, &mut frames, &q));
                    let hand = frames.pos[8];
                    far = far.max(hand.0[1].abs().max(hand.0[0].abs()));
                }
            }
        }
        assert!(dip > -0.01, "a capsule dips {dip} m below the floor");
        // The flange gets at least as far from the base as the human's line.
        assert!(far > 0.5, "{far}");
    }

    #[test]
    fn reference_tasks_are_drawn_for_every_seed_at_the_largest_payload_bound() {
        // At 1.5 kg some waypoints are dead ends (the arm stretched out,
        // joint 2 close to its torque limit at rest, e.g. seed 12): the
        // draw backs off from them.
        let model = RobotModel::panda().unwrap().with_payload_max(1.5).unwrap();
        for seed in 0..60 {
            let task = reference_task(&model, seed, 0.0);
            assert!(task.is_ok(), "seed {seed}: {task:?}");
        }
    }

    #[test]
    fn the_former_draw_stays_near_the_ready_pose() {
        let model = RobotModel::panda().unwrap();
        let task = reference_task_with(&model, 3, 0.0, Spread::around_ready(1.0)).unwrap();
        for w in &task.waypoints {
            assert!((0..model.dof).all(|i| (w[i] - READY_POSE[i]).abs() <= 1.0));
        }
        assert_ne!(task, reference_task(&model, 3, 0.0).unwrap());
    }

    /// The Panda from its DH file with another gravity and `[mount]`.
    fn mounted(gravity: &str, mount: &str) -> RobotModel {
        let text = include_str!("../../../../config/panda.toml")
            .replace("gravity = [0.0, 0.0, -9.81]", gravity);
        RobotModel::from_toml_str(&format!("{text}\n{mount}")).unwrap()
    }

    #[test]
    fn a_hanging_arm_and_a_wall_arm_get_tasks_and_the_human_walks_on_their_floor() {
        // Hanging from a ceiling 2.2 m above the floor: gravity along +z of
        // the base, the arm on the base's z >= 0 side (below the ceiling).
        let hanging = mounted(
            "gravity = [0.0, 0.0, 9.81]",
            "[mount]\nfloor_height = 2.2\n",
        );
        let task = reference_task(&hanging, 1, 0.0).unwrap();
        let mut frames = Frames::new();
        for w in &task.waypoints {
            assert!(pose_clear(&hanging, &mut frames, w));
        }
        // The human's head is below the base by 2.2 − 1.70 m, its feet on
        // the floor: in the base frame, z = 2.2 − height.
        let floor = crate::scenario::FloorFrame::of(&hanging);
        let h = HumanModel {
            floor,
            ..HumanModel::default()
        };
        let head = walking_human(&h, 0.0)[0];
        assert!((head.b[2] - (2.2 - 1.70)).abs() < 1e-12, "{:?}", head.b);
        // The same walk on the floor of the floor-mounted arm is the old one.
        let base = walking_human(&HumanModel::default(), 0.0)[0];
        assert_eq!(base.b[2], 1.70);
        assert_eq!(
            crate::scenario::FloorFrame::of(&RobotModel::panda().unwrap()),
            crate::scenario::FloorFrame::BASE
        );
        // On a wall: gravity along −x of the base, the floor 1 m below.
        let wall = mounted(
            "gravity = [-9.81, 0.0, 0.0]",
            "[mount]\nfloor_height = 1.0\n",
        );
        assert!(reference_task(&wall, 2, 0.0).is_ok());
        // Every waypoint above that floor: x > −1 m less the capsule radii.
        let t = reference_task(&wall, 2, 0.0).unwrap();
        for w in &t.waypoints {
            forward_kinematics(&wall, w, &mut frames);
            for ((a, b), c) in ssl_end_points(&wall, &frames).iter().zip(&wall.ssl) {
                let low = a.0[0].min(b.0[0]);
                assert!(low > -1.0 - c.radius, "{low}");
            }
        }
    }

    #[test]
    fn a_home_below_the_floor_and_an_arm_without_room_say_which_rule() {
        // On a wall with gravity along +x of the base and the floor at the
        // base: the ready pose reaches forward (+x), through that floor.
        let wall = mounted(
            "gravity = [9.81, 0.0, 0.0]",
            "[mount]\nfloor_height = 0.0\n",
        );
        let e = reference_task(&wall, 1, 0.0).unwrap_err();
        assert_eq!(e, TaskError::HomeRefused { rule: Rule::Floor }, "{e}");
        assert!(
            e.to_string().contains("the home pose is below the floor"),
            "{e}"
        );
        // A body mount whose body swallows the whole arm's reach: every
        // draw is refused, and the line names the rule with its count.
        let body = mounted(
            "gravity = [0.0, 0.0, -9.81]",
            "[mount]\nkind = \"body\"\nbody = { a = [0.6, 0.0, 0.0], b = [0.6, 0.0, 1.2], radius = 0.35 }\n",
        );
        match reference_task(&body, 1, 0.0) {
            Err(TaskError::NoClearLeg { refused, .. }) => {
                assert!(refused.body > 0, "{refused:?}");
                let text = reference_task(&body, 1, 0.0).unwrap_err().to_string();
                assert!(
                    text.contains(&format!("{} in the body it is mounted on", refused.body)),
                    "{text}"
                );
            }
            Err(TaskError::HomeRefused { rule }) => assert_eq!(rule, Rule::Body),
            other => panic!("{other:?}"),
        }
    }
}
