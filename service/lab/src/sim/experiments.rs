//! The method's reference experiments (docs/method.md §6), as pure functions
//! of the model, the settings, the number of runs and the seed; runs are
//! spread over all cores (rayon) and their order does not change results.

use super::closed_loop::{PhaseTimes, SimOptions, SimResult, simulate};
use super::evaluate::evaluate_torques;
use crate::sampling::sample_params;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use ssm_core::config::ServiceConfig;
use ssm_core::model::RobotModel;
use ssm_testkit::scenario::{FloorFrame, HumanModel, Task, TaskError};
use ssm_testkit::scenario::{Spread, reference_task_with};

/// Seed of run `i` of an experiment seeded `seed`.
pub fn run_seed(seed: u64, i: usize) -> u64 {
    seed.wrapping_mul(1_000_003).wrapping_add(i as u64)
}

/// The task and human of run `i`: the reference task (waypoints drawn as
/// `spread` says) drawn feasible at `payload_bound`, and the walking human
/// with a random phase.
pub fn run_scenario(
    model: &RobotModel,
    spread: Spread,
    payload_bound: f64,
    seed: u64,
    i: usize,
) -> Result<(Task, HumanModel), TaskError> {
    let s = run_seed(seed, i);
    let m = model
        .with_payload_max(payload_bound)
        .unwrap_or_else(|_| model.clone());
    let task = reference_task_with(&m, s, 100.0, spread)?;
    let mut rng = ChaCha8Rng::seed_from_u64(s ^ 0x5EED_F4A1);
    let human = HumanModel {
        phase: rng.random_range(0.0..10.0),
        floor: FloorFrame::of(&m),
        ..HumanModel::default()
    };
    Ok((task, human))
}

/// One case of the robustness experiment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobustnessCase {
    /// `robust` or `nominal`.
    pub name: String,
    /// Runs.
    pub sims: usize,
    /// Runs whose recorded motion needs more than a torque limit for some
    /// of the parameter sets drawn.
    pub violating_sims: usize,
    /// `violating_sims / sims`.
    pub violation_rate: f64,
    /// Per run, max over joints, time and parameter sets of `|τ_i|/τ_max,i`.
    pub max_torque_ratios: Vec<f64>,
    /// Runs that did not finish within the time limit.
    pub unfinished: usize,
    /// Per run: task time, stops, fallbacks, time in each phase.
    pub runs: Vec<RunTimes>,
}

/// How a run went in time: task time, stops, fallbacks and the time in
/// each controller phase.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunTimes {
    /// Time to reach the last waypoint, s (NaN if unfinished).
    pub task_time_s: f64,
    /// Stops engaged.
    pub stops: u32,
    /// Checks without a verified stop (answered `stop`).
    pub fallbacks: u32,
    /// Mean `t_s` over the checks while the robot followed its law and
    /// moved, s (NaN if there were none).
    pub mean_stop_time_s: f64,
    /// Time in each phase until the last waypoint, s.
    pub phase_times: PhaseTimes,
}

impl RunTimes {
    /// Of a run.
    pub fn of(r: &SimResult) -> Self {
        Self {
            task_time_s: r.task_time.unwrap_or(f64::NAN),
            stops: r.stops,
            fallbacks: r.fallbacks,
            mean_stop_time_s: if r.stop_times.is_empty() {
                f64::NAN
            } else {
                r.stop_times.iter().sum::<f64>() / r.stop_times.len() as f64
            },
            phase_times: r.phase_times,
        }
    }

    /// Fraction of the task time stopping.
    pub fn stopping_fraction(&self) -> f64 {
        self.phase_times.fraction(self.phase_times.stop)
    }

    /// Fraction of the task time at rest.
    pub fn rest_fraction(&self) -> f64 {
        self.phase_times.fraction(self.phase_times.rest)
    }

    /// Fraction of the task time restarting.
    pub fn restarting_fraction(&self) -> f64 {
        self.phase_times.fraction(self.phase_times.restart)
    }

    /// Fraction of the task time stopping, at rest or restarting.
    pub fn interrupted_fraction(&self) -> f64 {
        self.phase_times.fraction(self.phase_times.interrupted())
    }
}

/// Robustness (docs/method.md §6): `sims` runs each of the robust check (box,
/// payload bound 1 kg) and of the nominal check (nominal parameters, no
/// payload); every recorded sample re-evaluated with `sets` parameter
/// sets drawn in the box with a payload in [0, 1] kg. Waypoints drawn as
/// `spread` says.
pub fn robustness(
    model: &RobotModel,
    cfg: &ServiceConfig,
    spread: Spread,
    sims: usize,
    sets: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<RobustnessCase>, TaskError> {
    let boxed = model
        .with_payload_max(1.0)
        .unwrap_or_else(|_| model.clone());
    let nominal = model.with_known_parameters(&model.nominal_parameters());
    let scenarios: Vec<(Task, HumanModel)> = (0..sims)
        .into_par_iter()
        .map(|i| run_scenario(model, spread, 1.0, seed, i))
        .collect::<Result<_, _>>()?;
    let mut cases = Vec::new();
    for (name, check) in [("robust", &boxed), ("nominal", &nominal)] {
        let out: Vec<(f64, bool, RunTimes)> = scenarios
            .par_iter()
            .enumerate()
            .map(|(i, (task, human))| {
                let r = simulate(
                    check,
                    None,
                    cfg,
                    task,
                    human,
                    &SimOptions {
                        record: true,
                        max_time: 120.0,
                    },
                );
                let mut rng = ChaCha8Rng::seed_from_u64(run_seed(seed, i) ^ 0xe7a1);
                let e = evaluate_torques(&boxed, &r.samples, sets, 1.0, &mut rng);
                tick();
                (e.max_torque_ratio, e.violating, RunTimes::of(&r))
            })
            .collect();
        let violating = out.iter().filter(|x| x.1).count();
        cases.push(RobustnessCase {
            name: name.to_string(),
            sims,
            violating_sims: violating,
            violation_rate: violating as f64 / sims.max(1) as f64,
            max_torque_ratios: out.iter().map(|x| x.0).collect(),
            unfinished: out.iter().filter(|x| !x.2.task_time_s.is_finite()).count(),
            runs: out.iter().map(|x| x.2).collect(),
        });
    }
    Ok(cases)
}

/// Metrics of one run of the payload sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SweepRun {
    /// Payload bound of the check, kg.
    pub payload_bound_kg: f64,
    /// Run index.
    pub sim: usize,
    /// Mean `t_s` over the checks while moving, s.
    pub mean_stop_time_s: f64,
    /// Mean radius of each zone (robot capsule) over those checks, m.
    pub mean_radius_m: Vec<f64>,
    /// Time to reach the last waypoint, s (NaN if unfinished).
    pub task_time_s: f64,
    /// Stops engaged.
    pub stops: u32,
    /// Mean of `t_s / t_s,oracle` over those checks.
    pub oracle_ratio: f64,
    /// Checks with the unverified fallback stop time.
    pub fallbacks: u32,
    /// Time stopping (executing stop plans) until the last waypoint, s.
    pub time_stopping_s: f64,
    /// Time at rest after stops, s.
    pub time_at_rest_s: f64,
    /// Time restarting (on restart laws), s.
    pub time_restarting_s: f64,
    /// `time_stopping_s` over the task time.
    pub stopping_fraction: f64,
    /// `time_at_rest_s` over the task time.
    pub rest_fraction: f64,
    /// `time_restarting_s` over the task time.
    pub restarting_fraction: f64,
    /// Stopping, at rest or restarting, over the task time.
    pub interrupted_fraction: f64,
}

/// Per-run metrics of a run (definitions of docs/method.md §6).
pub fn run_metrics(bound: f64, sim: usize, r: &SimResult) -> SweepRun {
    let t = RunTimes::of(r);
    let n = r.stop_times.len().max(1) as f64;
    let capsules = r.radii.first().map_or(0, Vec::len);
    let mut radii = vec![0.0; capsules];
    for x in &r.radii {
        for (k, v) in x.iter().enumerate().take(capsules) {
            radii[k] += v / n;
        }
    }
    let ratios: Vec<f64> = r
        .stop_times
        .iter()
        .zip(&r.oracle_stop_times)
        .filter(|(_, o)| **o > 0.0)
        .map(|(s, o)| s / o)
        .collect();
    SweepRun {
        payload_bound_kg: bound,
        sim,
        mean_stop_time_s: t.mean_stop_time_s,
        mean_radius_m: radii,
        task_time_s: r.task_time.unwrap_or(f64::NAN),
        stops: r.stops,
        oracle_ratio: if ratios.is_empty() {
            f64::NAN
        } else {
            ratios.iter().sum::<f64>() / ratios.len() as f64
        },
        fallbacks: r.fallbacks,
        time_stopping_s: r.phase_times.stop,
        time_at_rest_s: r.phase_times.rest,
        time_restarting_s: r.phase_times.restart,
        stopping_fraction: t.stopping_fraction(),
        rest_fraction: t.rest_fraction(),
        restarting_fraction: t.restarting_fraction(),
        interrupted_fraction: t.interrupted_fraction(),
    }
}

/// The payload bounds of the sweep, kg.
pub const SWEEP_BOUNDS: [f64; 7] = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5];

/// Fluency (docs/method.md §6): for every bound of [`SWEEP_BOUNDS`], the same
/// `sims` scenarios (drawn feasible at 1.5 kg); the oracle knows the true
/// parameters, drawn in the box with a payload in [0, bound]. Waypoints
/// drawn as `spread` says.
pub fn payload_sweep(
    model: &RobotModel,
    cfg: &ServiceConfig,
    spread: Spread,
    sims: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<SweepRun>, TaskError> {
    let scenarios: Vec<(Task, HumanModel)> = (0..sims)
        .into_par_iter()
        .map(|i| run_scenario(model, spread, 1.5, seed, i))
        .collect::<Result<_, _>>()?;
    let jobs: Vec<(usize, usize)> = (0..SWEEP_BOUNDS.len())
        .flat_map(|b| (0..sims).map(move |i| (b, i)))
        .collect();
    let runs = jobs
        .par_iter()
        .map(|&(b, i)| {
            let bound = SWEEP_BOUNDS[b];
            let check = model
                .with_payload_max(bound)
                .unwrap_or_else(|_| model.clone());
            let mut rng = ChaCha8Rng::seed_from_u64(run_seed(seed, i) ^ 0x0ac1e);
            let truth = sample_params(&check, &mut rng, 0.0, bound);
            let oracle = check.with_known_parameters(&truth);
            let (task, human) = &scenarios[i];
            let r = simulate(
                &check,
                Some(&oracle),
                cfg,
                task,
                human,
                &SimOptions {
                    record: false,
                    max_time: 120.0,
                },
            );
            tick();
            run_metrics(bound, i, &r)
        })
        .collect();
    Ok(runs)
}
