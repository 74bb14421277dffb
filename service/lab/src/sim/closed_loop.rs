//! One closed-loop run: an ideal-tracking 1 kHz controller follows path +
//! timing law, engages stop plans at their `t*`, and restarts by the
//! restart policy; the safety check runs at its configured rate and calls
//! [`check`]; the human walks as in docs/method.md §6.
//!
//! The controller is [`ControllerCore`], shared with the mock controller
//! (its policy is documented there); at rest the simulator publishes the
//! restart law with its ramp starting half a reaction time ahead,
//! re-timed at every check. The ramp is the shortest of
//! [`RAMP_CANDIDATES`] within the kinematic limits (95 %) and the robust
//! torque limits at every setpoint.

use ssm_client::controller::ControllerCore;
pub use ssm_client::controller::Phase;
use ssm_client::restart_law;
use ssm_core::check::{CheckInputs, CheckWorkspace, InputError, check};
use ssm_core::config::{CheckSettings, ServiceConfig};
use ssm_core::model::RobotModel;
use ssm_core::stop::{VerifyWorkspace, joint_state, torque_utilization};
use ssm_shm_types::{CONTRACT_VERSION, HumanState, MAX_DOF, PathMessage, RobotState, TimingLaw};
use ssm_testkit::scenario::{HumanModel, Task, walking_human};

/// Share of the kinematic limits a restart ramp may use at its setpoints.
pub const RAMP_KINEMATIC_SHARE: f64 = 0.95;

/// Restart ramp durations tried, shortest first, s.
pub const RAMP_CANDIDATES: [f64; 6] = [0.25, 0.5, 0.75, 1.0, 1.5, 2.5];

/// Options of a run.
#[derive(Debug, Clone, Copy)]
pub struct SimOptions {
    /// Record every controller sample.
    pub record: bool,
    /// Give up after this much simulated time, s.
    pub max_time: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            record: false,
            max_time: 120.0,
        }
    }
}

/// One controller sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since the start of the task, s.
    pub t: f64,
    /// Joint positions.
    pub q: [f64; MAX_DOF],
    /// Joint velocities.
    pub qd: [f64; MAX_DOF],
    /// Joint accelerations.
    pub qdd: [f64; MAX_DOF],
    /// Path coordinate γ.
    pub gamma: f64,
    /// Phase.
    pub phase: Phase,
}

/// Time spent in each controller [`Phase`], s, where a restart law
/// counts as restarting only while it is slower than the nominal path
/// rate (its ramp): once back at the nominal rate (a restart law follows
/// the path to its end) the robot counts as following nominally.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PhaseTimes {
    /// Following at the nominal path rate (the nominal law, or a restart
    /// law after its ramp).
    pub nominal: f64,
    /// Executing a stop.
    pub stop: f64,
    /// At rest after a stop.
    pub rest: f64,
    /// On a restart law below the nominal path rate (its ramp).
    pub restart: f64,
}

impl PhaseTimes {
    /// Count `dt` s in `phase` at path rate `gamma_dot`, the nominal rate
    /// being `rate`.
    pub fn add(&mut self, phase: Phase, gamma_dot: f64, rate: f64, dt: f64) {
        *match phase {
            Phase::Following => &mut self.nominal,
            Phase::Stopping => &mut self.stop,
            Phase::Stopped => &mut self.rest,
            Phase::Restarting if gamma_dot < rate * (1.0 - 1e-9) => &mut self.restart,
            Phase::Restarting => &mut self.nominal,
        } += dt;
    }

    /// All phases, s.
    pub fn total(&self) -> f64 {
        self.nominal + self.stop + self.rest + self.restart
    }

    /// Stopping, at rest or restarting, s: the time lost to the stops.
    pub fn interrupted(&self) -> f64 {
        self.stop + self.rest + self.restart
    }

    /// `x / total()` (NaN if nothing was counted).
    pub fn fraction(&self, x: f64) -> f64 {
        let t = self.total();
        if t > 0.0 { x / t } else { f64::NAN }
    }

    /// The sum of two accounts.
    pub fn plus(&self, o: &PhaseTimes) -> PhaseTimes {
        PhaseTimes {
            nominal: self.nominal + o.nominal,
            stop: self.stop + o.stop,
            rest: self.rest + o.rest,
            restart: self.restart + o.restart,
        }
    }
}

/// Result of a run.
#[derive(Debug, Clone, Default)]
pub struct SimResult {
    /// Time to reach the last waypoint (stops and restarts included), s;
    /// `None` if the run gave up. (The law then brakes `γ` to rest over the
    /// hold at that waypoint, [`Task::brake`], not counted.)
    pub task_time: Option<f64>,
    /// Stops engaged.
    pub stops: u32,
    /// Checks run.
    pub checks: u32,
    /// `t_s` at each check while the robot followed its law and moved.
    pub stop_times: Vec<f64>,
    /// Zone radii at those checks (one per robot capsule).
    pub radii: Vec<Vec<f64>>,
    /// `t_s` the oracle (true parameters known) would choose at those checks.
    pub oracle_stop_times: Vec<f64>,
    /// Checks whose stop time was the unverified fallback.
    pub fallbacks: u32,
    /// Every controller sample (if recorded).
    pub samples: Vec<Sample>,
    /// Times (since start) at which stops were engaged, and their ends.
    pub stop_intervals: Vec<(f64, f64)>,
    /// Checks whose inputs the service rejected (the simulated controller
    /// must send consistent states in every phase: 0).
    pub rejected: u32,
    /// The first rejection: time since start and the error.
    pub first_rejection: Option<(f64, InputError)>,
    /// Time in each phase until the last waypoint was reached (their sum
    /// is the task time; until the time limit if the run gave up): the
    /// phase of each 1 kHz controller tick, one period each (restarting:
    /// a restart law below the nominal rate, see [`PhaseTimes`]).
    pub phase_times: PhaseTimes,
}

fn ramp_feasible(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    task: &Task,
    law: &TimingLaw,
    dt: f64,
) -> bool {
    let (t0, t1) = (law.start(), law.breaks[1].min(law.end()));
    let n = ((t1 - t0) / dt).ceil() as usize;
    let l = &model.limits;
    // Kinematic limits with 5 % to spare (the check verifies stops from
    // every state of the ramp, whose first instant is the ramp's own),
    // and the robust torque.
    let k = RAMP_KINEMATIC_SHARE;
    (0..=n).all(|m| {
        let tp = law.eval((t0 + m as f64 * dt).min(t1));
        let x = joint_state(&task.path, &tp);
        (0..model.dof).all(|i| {
            x.qd[i].abs() <= k * l.qd_max[i]
                && x.qdd[i].abs() <= k * l.qdd_max[i]
                && x.qddd[i].abs() <= k * l.jerk_max[i]
        }) && torque_utilization(model, &mut ws.dynamics, &task.path, &tp)
            .iter()
            .all(|u| *u <= 1.0)
    })
}

/// The shortest restart ramp of [`RAMP_CANDIDATES`] within the kinematic limits
/// ([`RAMP_KINEMATIC_SHARE`]) and the robust torque limits at every setpoint.
pub fn choose_restart(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    task: &Task,
    t_start: f64,
    gamma: f64,
    rate: f64,
    dt: f64,
) -> Option<TimingLaw> {
    RAMP_CANDIDATES.iter().find_map(|r| {
        let law = restart_law(t_start, gamma, rate, *r, task.brake).ok()?;
        ramp_feasible(model, ws, task, &law, dt).then_some(law)
    })
}

/// When a controller at rest starts its restart ramp, in reaction times
/// after the instant it publishes the law: half a reaction time ahead, so
/// that the check that reads the law sees it still holding.
pub const RESTART_LEAD: f64 = 0.5;

/// The restart law a controller at rest (`ctl`) publishes at `t` s on
/// `task`: the ramp starts `lead` s ahead (the simulator:
/// [`RESTART_LEAD`] reaction times; the mock controller: a round trip
/// ahead), from where it rests, back to the task's nominal rate; the
/// shortest of [`choose_restart`]. The one rule of the simulator and the
/// mock controller.
pub fn restart_for(
    model: &RobotModel,
    ws: &mut VerifyWorkspace,
    task: &Task,
    ctl: &ControllerCore,
    t: f64,
    lead: f64,
    cfg: &CheckSettings,
) -> Option<TimingLaw> {
    choose_restart(
        model,
        ws,
        task,
        t + lead,
        ctl.rest_gamma(),
        task.rate(),
        cfg.controller_dt,
    )
}

/// Run `task` with `human` in closed loop. The check uses `check_model`;
/// `oracle`, if given, is the model with the true parameters known, whose
/// stop time is recorded beside the check's at every counted check.
pub fn simulate(
    check_model: &RobotModel,
    oracle: Option<&RobotModel>,
    cfg: &ServiceConfig,
    task: &Task,
    human: &HumanModel,
    opts: &SimOptions,
) -> SimResult {
    let dt = cfg.controller_dt;
    let per_check = (cfg.period / dt).round().max(1.0) as u64;
    let t0 = task.timing.start();
    let rate = task.rate();
    let mut res = SimResult::default();
    let mut ws = CheckWorkspace::new(cfg);
    let mut oracle_ws = VerifyWorkspace::new();
    let mut oracle_prev = cfg.search.t_wc;
    let mut restart_ws = VerifyWorkspace::new();
    let mut ctl = ControllerCore::new(task.timing, 1, t0, cfg.search.t_wc, 3.0 * cfg.period);
    let mut seq = 0u64;
    let max_ticks = (opts.max_time / dt).ceil() as u64;
    let mut reached = None;
    for tick in 0..=max_ticks {
        let t = t0 + tick as f64 * dt;
        let tk = ctl.tick(t);
        if let Some(p) = tk.engaged {
            res.stops += 1;
            res.stop_intervals
                .push((p.t_star - t0, p.t_star + p.t_s - t0));
        }
        let tp = tk.point;
        let js = joint_state(&task.path, &tp);
        if opts.record {
            res.samples.push(Sample {
                t: t - t0,
                q: js.q,
                qd: js.qd,
                qdd: js.qdd,
                gamma: tp.gamma,
                phase: tk.phase,
            });
        }
        if reached.is_none() && tp.gamma >= task.hold_from() - 1e-12 {
            reached = Some(t - t0);
        }
        if reached.is_none() {
            res.phase_times.add(tk.phase, tp.gamma_dot, rate, dt);
        }
        if tk.finished {
            res.task_time = reached.or(Some(t - t0));
            break;
        }
        if tick % per_check != 0 {
            continue;
        }
        // At rest: publish the restart law, ramp half a reaction time ahead.
        if ctl.phase() == Phase::Stopped {
            let lead = RESTART_LEAD * cfg.reaction_time;
            match restart_for(check_model, &mut restart_ws, task, &ctl, t, lead, cfg) {
                Some(l) => {
                    ctl.publish(l);
                }
                None => continue,
            }
        }
        // The check.
        seq += 1;
        let (published, path_id) = ctl.published();
        let stamp_ns = (t * 1e9).round() as u64;
        let robot =
            RobotState::at_path_point(ctl.phase().mode(), seq, stamp_ns, path_id, &task.path, &tp);
        let pm = PathMessage {
            version: CONTRACT_VERSION,
            reserved: 0,
            id: path_id,
            stamp_ns,
            path: task.path,
            timing: *published,
        };
        let caps = walking_human(human, t - t0);
        let mut hs = HumanState {
            version: CONTRACT_VERSION,
            count: caps.len() as u32,
            seq,
            stamp_ns,
            ..Default::default()
        };
        hs.capsules[..caps.len()].copy_from_slice(&caps);
        let inp = CheckInputs {
            now_ns: stamp_ns,
            robot: Some(&robot),
            path: Some(&pm),
            human: Some(&hs),
        };
        let cmd = check(check_model, cfg, &mut ws, &inp);
        res.checks += 1;
        if let Some(e) = ws.report.input_error {
            res.rejected += 1;
            res.first_rejection.get_or_insert((t - t0, e));
        }
        let following = matches!(ctl.phase(), Phase::Following | Phase::Restarting);
        if following && let Some(s) = ws.report.search {
            res.stop_times.push(s.t_s);
            res.radii
                .push(cmd.radii[..(cmd.num_radii as usize).min(cmd.radii.len())].to_vec());
            if !s.verified {
                res.fallbacks += 1;
            }
            if let Some(om) = oracle {
                let p = cmd.plan;
                let start = ssm_shm_types::TimingPoint {
                    gamma: p.gamma,
                    gamma_dot: p.gamma_dot,
                    gamma_ddot: p.gamma_ddot,
                    gamma_dddot: 0.0,
                };
                let o = ssm_core::stop::shortest_stop(
                    om,
                    &mut oracle_ws,
                    &task.path,
                    p.t_star,
                    &start,
                    oracle_prev,
                    t,
                    &cfg.verify,
                    &cfg.search,
                );
                oracle_prev = o.t_s;
                res.oracle_stop_times.push(o.t_s);
            }
        }
        ctl.on_command(&cmd, t);
    }
    res
}
