//! The reference task: from a start pose through five random joint-space
//! waypoints, each leg a rest-to-rest quintic of fixed duration (2 s).
//!
//! The path is [`JointPath::rest_to_rest_with_hold`] (one segment per leg,
//! then a short segment holding the last waypoint) and the timing law is
//! linear in time over the legs, so each leg is exactly the quintic
//! `q_k + Δ_k (10s³ − 15s⁴ + 6s⁵)`, `s = (t − t_k)/T`; over the hold the
//! law brakes `γ` to rest in [`BRAKE_TIME`] (a law must end at rest) while
//! the arm already stands at its last waypoint. A leg is redrawn
//! until it is kinematically feasible (peak speed `1.875|Δ|/T`, peak
//! acceleration `5.7735|Δ|/T²`, peak jerk `60|Δ|/T³` within the limits)
//! and accepted by the caller's `accept` test (e.g. robust torques, the
//! floor). Waypoints are drawn as a [`Spread`] says: over the joint range
//! (the reference: arbitrary points of the joint space) or near the start
//! pose.

use super::rules::{Refusals, Rule};
use rand::{Rng, RngExt};
use ssm_shm_types::{JointPath, MAX_DOF, PathError, TimingLaw};

/// The Panda's "ready" pose (its seven joints, zero beyond), the home
/// pose of `config/panda.toml`.
pub const READY_POSE: [f64; MAX_DOF] = [
    0.0,
    -core::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * core::f64::consts::FRAC_PI_4,
    0.0,
    core::f64::consts::FRAC_PI_2,
    core::f64::consts::FRAC_PI_4,
    0.0,
];

/// The kinematic limits a task must respect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicLimits {
    /// Joints in use.
    pub dof: usize,
    /// Lower position limits.
    pub q_min: [f64; MAX_DOF],
    /// Upper position limits.
    pub q_max: [f64; MAX_DOF],
    /// Speed limits.
    pub qd_max: [f64; MAX_DOF],
    /// Acceleration limits.
    pub qdd_max: [f64; MAX_DOF],
    /// Jerk limits.
    pub jerk_max: [f64; MAX_DOF],
}

/// How long the nominal law takes to brake `γ` to rest over the hold at
/// the last waypoint, s (the arm is already at rest there): the client's
/// [`ssm_client::BRAKE_TIME`].
pub const BRAKE_TIME: f64 = ssm_client::BRAKE_TIME;

/// A task: waypoints, path and nominal timing law.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// Joints in use (of the waypoints' entries).
    pub dof: usize,
    /// Start pose, then the waypoints.
    pub waypoints: Vec<[f64; MAX_DOF]>,
    /// `q(γ)`.
    pub path: JointPath,
    /// Nominal `γ(t)`.
    pub timing: TimingLaw,
    /// Duration of one leg, s.
    pub leg_duration: f64,
    /// Duration of the final brake of `γ` over the hold, s.
    pub brake: f64,
}

impl Task {
    /// The task through `waypoints` (start pose first; their first `dof`
    /// entries), legs of `leg_duration` s from `t0`, then [`BRAKE_TIME`]
    /// to rest.
    pub fn new(
        waypoints: Vec<[f64; MAX_DOF]>,
        dof: usize,
        leg_duration: f64,
        t0: f64,
    ) -> Result<Self, PathError> {
        let joints: Vec<&[f64]> = waypoints.iter().map(|w| &w[..dof.min(MAX_DOF)]).collect();
        // The one construction, shared with the client's driver.
        let (path, timing) = ssm_client::task_path_and_law(&joints, leg_duration, t0, BRAKE_TIME)?;
        Ok(Self {
            dof,
            waypoints,
            path,
            timing,
            leg_duration,
            brake: BRAKE_TIME,
        })
    }

    /// The same task started at `t0` instead.
    pub fn retimed(&self, t0: f64) -> Result<Self, PathError> {
        Self::new(self.waypoints.clone(), self.dof, self.leg_duration, t0)
    }

    /// The same waypoints backwards (from the last to the start), from `t0`.
    pub fn reversed(&self, t0: f64) -> Result<Self, PathError> {
        let mut back = self.waypoints.clone();
        back.reverse();
        Self::new(back, self.dof, self.leg_duration, t0)
    }

    /// Where the hold at the last waypoint starts (`γ`): the arm has
    /// reached its last waypoint once `γ` is there.
    pub fn hold_from(&self) -> f64 {
        let n = self.path.n_segments as usize;
        self.path.breaks[n.saturating_sub(1)]
    }

    /// The nominal path rate (1/s) over the legs.
    pub fn rate(&self) -> f64 {
        self.timing
            .eval(0.5 * (self.timing.start() + self.timing.breaks[1]))
            .gamma_dot
    }
}

/// Why no task could be drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskError {
    /// A leg was redrawn too often without passing the checks.
    NoFeasibleLeg {
        /// Leg index.
        leg: usize,
        /// Of the last waypoint's draws, those beyond the speed,
        /// acceleration or jerk limits of a leg of the task's duration.
        kinematic: usize,
        /// Those the scenario's rules refused (floor, base column, robust
        /// torque: the acceptance of the caller).
        rules: usize,
    },
    /// The reference scenario's leg `leg` could not be drawn: the counts
    /// of the last waypoint's draws, by the rule each broke.
    NoClearLeg {
        /// Leg index.
        leg: usize,
        /// Draws beyond the kinematic limits of a leg.
        kinematic: usize,
        /// Draws refused by the scenario's rules, per rule.
        refused: Refusals,
    },
    /// The start pose (the model's home) itself breaks a rule of the
    /// scenario: every leg from it would.
    HomeRefused {
        /// The rule.
        rule: Rule,
    },
    /// Path or law construction failed.
    Path(PathError),
}

impl core::fmt::Display for TaskError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TaskError::NoFeasibleLeg {
                leg,
                kinematic,
                rules,
            } => write!(
                f,
                "no feasible leg {leg} of the reference task: of the last {} draws, {kinematic} \
                 broke the speed, acceleration or jerk limits of a leg and {rules} a rule of the \
                 scenario (every capsule above z = 0 of the base and outside the base column, \
                 and within the robust torque limits; docs/method.md §6), after \
                 {MAX_BACKTRACKS} backtracks; check that the home pose is one the arm holds \
                 (`ssm robot check`)",
                kinematic + rules
            ),
            TaskError::NoClearLeg {
                leg,
                kinematic,
                refused,
            } => write!(
                f,
                "no feasible leg {leg} of the reference task: of the last {} draws, {kinematic} \
                 broke the speed, acceleration or jerk limits of a 2 s leg; refused: {refused} \
                 (the scenario's rules: docs/robots.md, \"The reference scenario\"; `ssm robot \
                 check` says which home and mount the arm needs)",
                kinematic + refused.total()
            ),
            TaskError::HomeRefused { rule } => write!(
                f,
                "the home pose is {}: every leg of the reference task from it would be; choose \
                 another home, or describe the mount ([mount] kind, floor_height, body: \
                 docs/robots.md)",
                rule.describe()
            ),
            TaskError::Path(e) => write!(f, "the task's path or law: {e}"),
        }
    }
}

impl std::error::Error for TaskError {}

fn leg_ok(a: &[f64; MAX_DOF], b: &[f64; MAX_DOF], t: f64, lim: &KinematicLimits) -> bool {
    (0..lim.dof).all(|i| {
        let d = (b[i] - a[i]).abs();
        1.875 * d / t <= lim.qd_max[i]
            && 5.773_502_7 * d / (t * t) <= lim.qdd_max[i]
            && 60.0 * d / (t * t * t) <= lim.jerk_max[i]
    })
}

/// Where the waypoints of a task are drawn (each joint independently,
/// uniformly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spread {
    /// Within `±radius` rad of the start pose, clamped `margin` (a
    /// fraction of the joint's range) inside the position limits: the
    /// arm stays near its start pose.
    AroundStart {
        /// Half-width of the interval around the start pose, rad.
        radius: f64,
        /// Fraction of each joint's range kept free at both limits.
        margin: f64,
    },
    /// Over the whole position range, `margin` (a fraction of the joint's
    /// range) inside both limits: arbitrary points of the joint space.
    JointRange {
        /// Fraction of each joint's range kept free at both limits.
        margin: f64,
    },
    /// Over the position range, `margin` inside both limits, but within
    /// what one leg can reach from the previous waypoint (95 % of the
    /// largest step the speed, acceleration and jerk limits allow in one
    /// leg): for slow arms, whose joint-range draws would almost never
    /// give a feasible leg.
    Reachable {
        /// Fraction of each joint's range kept free at both limits.
        margin: f64,
    },
}

/// The largest step of joint `i` in one rest-to-rest quintic leg of `t`
/// s within its speed, acceleration and jerk limits (peaks `1.875 Δ/t`,
/// `5.7735 Δ/t²`, `60 Δ/t³`).
pub fn max_leg_step(lim: &KinematicLimits, i: usize, t: f64) -> f64 {
    (lim.qd_max[i] * t / 1.875)
        .min(lim.qdd_max[i] * t * t / 5.773_502_7)
        .min(lim.jerk_max[i] * t * t * t / 60.0)
}

/// The chance that a waypoint drawn over the joint range (`margin`
/// inside the limits) is a kinematically feasible leg from the middle of
/// the range: the product over joints of the reachable share of the range.
pub fn joint_range_acceptance(lim: &KinematicLimits, margin: f64, t: f64) -> f64 {
    (0..lim.dof)
        .map(|i| {
            let range = (1.0 - 2.0 * margin) * (lim.q_max[i] - lim.q_min[i]);
            (2.0 * max_leg_step(lim, i, t) / range).min(1.0)
        })
        .product()
}

impl Spread {
    /// Within `radius` rad of the start pose (the Panda's ready pose for
    /// the reference task), 5 % inside the limits: the draw of the
    /// reference task before the joint-range draw.
    pub const fn around_ready(radius: f64) -> Self {
        Self::AroundStart {
            radius,
            margin: 0.05,
        }
    }

    /// Over the joint range, 5 % inside the limits: the reference draw.
    pub const fn joint_range() -> Self {
        Self::JointRange { margin: 0.05 }
    }

    /// The interval joint `i` is drawn in, given the start pose, the
    /// waypoint the leg leaves and the leg duration.
    fn interval(
        &self,
        lim: &KinematicLimits,
        start: &[f64; MAX_DOF],
        from: &[f64; MAX_DOF],
        i: usize,
        t: f64,
    ) -> (f64, f64) {
        let range = lim.q_max[i] - lim.q_min[i];
        match *self {
            Spread::Reachable { margin } => {
                let step = 0.95 * max_leg_step(lim, i, t);
                (
                    (from[i] - step).max(lim.q_min[i] + margin * range),
                    (from[i] + step).min(lim.q_max[i] - margin * range),
                )
            }
            Spread::AroundStart { radius, margin } => (
                (start[i] - radius).max(lim.q_min[i] + margin * range),
                (start[i] + radius).min(lim.q_max[i] - margin * range),
            ),
            Spread::JointRange { margin } => {
                (lim.q_min[i] + margin * range, lim.q_max[i] - margin * range)
            }
        }
    }
}

/// How often a leg is redrawn before [`random_task`] redraws the
/// waypoint it starts from.
pub const MAX_LEG_DRAWS: usize = 200;

/// How often [`random_task`] redraws an earlier waypoint (from which no
/// leg was found) before it gives up.
pub const MAX_BACKTRACKS: usize = 50;

/// Draw a task of `legs` legs of `leg_duration` s starting at `start` at
/// time `t0`. Waypoints are drawn uniformly as `spread` says (a joint
/// whose interval is empty sits at the middle of its range).
/// `accept(from, to)` may reject a leg (e.g. on robust torques or on
/// collisions with the floor); each leg is drawn at most
/// [`MAX_LEG_DRAWS`] times; if none passes, the waypoint it starts from
/// is dropped and its leg drawn again (a waypoint can be a dead end: the
/// arm stretched out, its static torque close to a limit, hardly any leg
/// leaving it is torque-feasible), at most [`MAX_BACKTRACKS`] times in
/// all. Without a failure the draws are those of a plain leg-by-leg draw.
#[allow(clippy::too_many_arguments)]
pub fn random_task<R: Rng + ?Sized>(
    rng: &mut R,
    lim: &KinematicLimits,
    start: &[f64; MAX_DOF],
    legs: usize,
    leg_duration: f64,
    spread: Spread,
    t0: f64,
    mut accept: impl FnMut(&[f64; MAX_DOF], &[f64; MAX_DOF]) -> bool,
) -> Result<Task, TaskError> {
    let mut waypoints = Vec::with_capacity(legs + 1);
    waypoints.push(*start);
    let mut backtracks = 0;
    while waypoints.len() <= legs {
        let leg = waypoints.len() - 1;
        let from = waypoints[leg];
        let mut found = None;
        let (mut kinematic, mut rules) = (0, 0);
        for _ in 0..MAX_LEG_DRAWS {
            let to: [f64; MAX_DOF] = core::array::from_fn(|i| {
                let (lo, hi) = spread.interval(lim, start, &from, i, leg_duration);
                if lo < hi {
                    rng.random_range(lo..hi)
                } else {
                    0.5 * (lim.q_min[i] + lim.q_max[i])
                }
            });
            if !leg_ok(&from, &to, leg_duration, lim) {
                kinematic += 1;
            } else if accept(&from, &to) {
                found = Some(to);
                break;
            } else {
                rules += 1;
            }
        }
        match found {
            Some(to) => waypoints.push(to),
            None if leg > 0 && backtracks < MAX_BACKTRACKS => {
                backtracks += 1;
                waypoints.pop();
            }
            None => {
                return Err(TaskError::NoFeasibleLeg {
                    leg,
                    kinematic,
                    rules,
                });
            }
        }
    }
    Task::new(waypoints, lim.dof, leg_duration, t0).map_err(TaskError::Path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn panda() -> KinematicLimits {
        use ssm_shm_types::pad;
        KinematicLimits {
            dof: 7,
            q_min: pad(&[
                -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
            ]),
            q_max: pad(&[2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]),
            qd_max: pad(&[2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]),
            qdd_max: pad(&[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]),
            jerk_max: pad(&[7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]),
        }
    }

    #[test]
    fn legs_are_rest_to_rest_quintics_within_limits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let lim = panda();
        let task = random_task(
            &mut rng,
            &lim,
            &READY_POSE,
            5,
            2.0,
            Spread::around_ready(1.0),
            0.0,
            |_, _| true,
        )
        .unwrap();
        assert_eq!(task.waypoints.len(), 6);
        assert_eq!(task.timing.end(), 10.0 + BRAKE_TIME);
        assert!(task.timing.validate().is_ok() && task.path.validate().is_ok());
        for k in 0..=5 {
            let g = task.timing.eval(2.0 * k as f64).gamma;
            let p = task.path.eval(g);
            for i in 0..7 {
                assert!((p.q[i] - task.waypoints[k][i]).abs() < 1e-9);
                assert!(p.dq[i].abs() < 1e-9);
                assert!(
                    task.waypoints[k][i] >= lim.q_min[i] && task.waypoints[k][i] <= lim.q_max[i]
                );
            }
        }
        // Peak speed over a fine scan stays within the limits.
        for n in 0..1000 {
            let s = task.timing.eval(n as f64 * 0.01);
            let p = task.path.eval(s.gamma);
            for i in 0..7 {
                assert!((p.dq[i] * s.gamma_dot).abs() <= lim.qd_max[i] * (1.0 + 1e-9));
            }
        }
    }

    #[test]
    fn the_joint_range_draw_covers_the_range_within_the_margin() {
        let lim = panda();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let (mut lo, mut hi) = ([f64::INFINITY; MAX_DOF], [f64::NEG_INFINITY; MAX_DOF]);
        for _ in 0..40 {
            let task = random_task(
                &mut rng,
                &lim,
                &READY_POSE,
                5,
                2.0,
                Spread::joint_range(),
                0.0,
                |_, _| true,
            )
            .unwrap();
            assert!(task.timing.validate().is_ok() && task.path.validate().is_ok());
            for w in &task.waypoints[1..] {
                for i in 0..7 {
                    let m = 0.05 * (lim.q_max[i] - lim.q_min[i]);
                    assert!(w[i] >= lim.q_min[i] + m && w[i] <= lim.q_max[i] - m);
                    lo[i] = lo[i].min(w[i]);
                    hi[i] = hi[i].max(w[i]);
                }
            }
            for leg in task.waypoints.windows(2) {
                assert!(leg_ok(&leg[0], &leg[1], 2.0, &lim));
            }
        }
        // 200 waypoints reach far beyond ±1 rad of the ready pose, to
        // within 15 % of the range of both ends, in every joint.
        for i in 0..7 {
            let r = lim.q_max[i] - lim.q_min[i];
            assert!(lo[i] < lim.q_min[i] + 0.2 * r, "joint {i}: {}", lo[i]);
            assert!(hi[i] > lim.q_max[i] - 0.2 * r, "joint {i}: {}", hi[i]);
        }
        // The old draw stays within 1 rad of the ready pose.
        let near = random_task(
            &mut rng,
            &lim,
            &READY_POSE,
            5,
            2.0,
            Spread::around_ready(1.0),
            0.0,
            |_, _| true,
        )
        .unwrap();
        for w in &near.waypoints {
            assert!((0..7).all(|i| (w[i] - READY_POSE[i]).abs() <= 1.0));
        }
    }

    #[test]
    fn same_seed_same_task_and_rejection_is_honoured() {
        let lim = panda();
        let draw = |seed| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            random_task(
                &mut rng,
                &lim,
                &READY_POSE,
                5,
                2.0,
                Spread::around_ready(1.0),
                0.0,
                |_, _| true,
            )
            .unwrap()
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
        // A dead end (no leg leaves the first waypoint drawn) is dropped
        // and redrawn.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut dead = None;
        let task = random_task(
            &mut rng,
            &lim,
            &READY_POSE,
            3,
            2.0,
            Spread::joint_range(),
            0.0,
            |a, b| {
                if *a == READY_POSE {
                    return dead.is_none() || dead != Some(*b);
                }
                if dead.is_none() {
                    dead = Some(*a);
                }
                Some(*a) != dead
            },
        )
        .unwrap();
        assert_eq!(task.waypoints.len(), 4);
        assert!(dead.is_some() && !task.waypoints.contains(&dead.unwrap()));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let e = random_task(
            &mut rng,
            &lim,
            &READY_POSE,
            5,
            2.0,
            Spread::around_ready(1.0),
            0.0,
            |_, _| false,
        )
        .unwrap_err();
        // Every draw kinematically fine was refused by the (always-false)
        // rules, and the message counts both.
        let TaskError::NoFeasibleLeg {
            leg,
            kinematic,
            rules,
        } = e
        else {
            panic!("{e}")
        };
        assert_eq!((leg, kinematic + rules), (0, MAX_LEG_DRAWS));
        assert!(rules > 0, "{e}");
        assert!(e.to_string().contains(&format!("{rules} a rule")), "{e}");
    }
}
