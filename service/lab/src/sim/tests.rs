//! Simulator tests: metric definitions on hand-made cases, determinism.

use super::*;
use ssm_core::config::ServiceConfig;
use ssm_core::model::RobotModel;
use ssm_testkit::scenario::HumanModel;
use ssm_testkit::scenario::{Spread, reference_task};

fn far() -> HumanModel {
    HumanModel {
        start: [-1.0, 4.0],
        end: [1.0, 4.0],
        ..HumanModel::default()
    }
}

#[test]
fn with_the_human_far_away_the_task_takes_its_nominal_time_without_stops() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 11, 50.0).unwrap();
    let sut = simulate(
        &model,
        None,
        &cfg,
        &task,
        &far(),
        &SimOptions {
            record: true,
            max_time: 30.0,
        },
    );
    assert_eq!(sut.stops, 0);
    assert_eq!((sut.rejected, sut.first_rejection), (0, None));
    let tt = sut.task_time.unwrap();
    assert!((tt - 10.0).abs() < 1.5e-3, "{tt}");
    // One check every 5 ms while moving, the final 0.1 s brake of γ over
    // the hold included: 2020 of them, each counted; a stop search in all
    // but the last 20, where the law brakes γ over the segment that holds
    // the last waypoint (the joints stand: nothing to stop).
    assert_eq!(sut.checks, 2020);
    assert_eq!(sut.stop_times.len(), 2000);
    assert_eq!(sut.radii.len(), 2000);
    assert!(sut.samples.iter().all(|s| s.phase == Phase::Following));
    assert_eq!(sut.samples.len(), 10_101);
    let pt = sut.phase_times;
    assert!((pt.nominal - tt).abs() < 1e-9, "{pt:?}");
    assert_eq!((pt.stop, pt.rest, pt.restart), (0.0, 0.0, 0.0));
    assert_eq!(pt.fraction(pt.interrupted()), 0.0);
}

#[test]
fn the_walking_human_causes_stops_and_restarts_and_the_task_still_ends() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 50.0).unwrap();
    let oracle = model.with_known_parameters(&model.nominal_parameters());
    let sut = simulate(
        &model,
        Some(&oracle),
        &cfg,
        &task,
        &HumanModel::default(),
        &SimOptions {
            record: true,
            max_time: 60.0,
        },
    );
    assert!(sut.stops > 0, "{sut:?}");
    // Following, stopping, at rest, restarting: every state consistent.
    assert_eq!((sut.rejected, sut.first_rejection), (0, None));
    let tt = sut.task_time.expect("finishes");
    assert!(tt > 10.0);
    assert!(sut.samples.iter().any(|s| s.phase == Phase::Restarting));
    assert!(sut.samples.iter().any(|s| s.phase == Phase::Stopped));
    assert_eq!(sut.stop_intervals.len() as u32, sut.stops);
    // The phase times add up to the task time; each is the count of the
    // 1 kHz samples in that phase before the last waypoint.
    let pt = sut.phase_times;
    assert!((pt.total() - tt).abs() < 1e-6, "{pt:?} vs {tt}");
    assert!(pt.stop > 0.0 && pt.rest > 0.0 && pt.restart > 0.0, "{pt:?}");
    let before_end = |p: Phase| {
        sut.samples
            .iter()
            .filter(|s| s.t < tt - 1e-9 && s.phase == p)
            .count() as f64
            * cfg.controller_dt
    };
    assert!((pt.stop - before_end(Phase::Stopping)).abs() < 1e-6);
    assert!((pt.rest - before_end(Phase::Stopped)).abs() < 1e-6);
    // Restarting: on a restart law below the nominal rate; after its ramp
    // the robot follows at the nominal rate, counted as nominal.
    let rate = task.rate();
    let ramps = sut
        .samples
        .windows(2)
        .filter(|w| {
            w[1].t < tt + 1e-9
                && w[0].phase == Phase::Restarting
                && (w[1].gamma - w[0].gamma) / cfg.controller_dt < rate * (1.0 - 1e-6)
        })
        .count() as f64
        * cfg.controller_dt;
    assert!(
        (pt.restart - ramps).abs() < 0.05 * pt.restart + 0.01,
        "{pt:?} vs {ramps}"
    );
    assert!(pt.restart < before_end(Phase::Restarting) - 0.1, "{pt:?}");
    // Every stop is at least a few ms, every stop interval is counted.
    let stopping: f64 = sut.stop_intervals.iter().map(|(a, b)| b - a).sum();
    assert!(
        (pt.stop - stopping).abs() < 2e-3 * f64::from(sut.stops),
        "{pt:?}"
    );
    // The oracle knows more, so it does not need longer stops than the
    // robust check: both searches stop within a grid step or two of their
    // minimum, and with the full limit set both often sit on the same
    // kinematic limit, so "longer" counts only what exceeds two grid steps
    // and 5 %.
    assert_eq!(sut.oracle_stop_times.len(), sut.stop_times.len());
    let step = cfg.search.resolution;
    let worse = sut
        .stop_times
        .iter()
        .zip(&sut.oracle_stop_times)
        .filter(|(r, o)| **o > **r * 1.05 + 2.0 * step)
        .count();
    assert!(
        worse * 50 < sut.stop_times.len(),
        "oracle longer in {worse} of {} checks",
        sut.stop_times.len()
    );
}

#[test]
fn same_inputs_same_run() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 5, 50.0).unwrap();
    let a = simulate(
        &model,
        None,
        &cfg,
        &task,
        &HumanModel::default(),
        &SimOptions {
            record: true,
            max_time: 40.0,
        },
    );
    let b = simulate(
        &model,
        None,
        &cfg,
        &task,
        &HumanModel::default(),
        &SimOptions {
            record: true,
            max_time: 40.0,
        },
    );
    assert_eq!((a.rejected, a.first_rejection), (0, None));
    assert_eq!(a.task_time, b.task_time);
    assert_eq!(a.stops, b.stops);
    assert_eq!(a.stop_times, b.stop_times);
    assert_eq!(a.samples, b.samples);
}

#[test]
fn metric_definitions_on_a_hand_made_run() {
    use super::experiments::run_metrics;
    let r = SimResult {
        task_time: Some(12.5),
        stops: 2,
        checks: 10,
        stop_times: vec![0.02, 0.04, 0.06],
        radii: [
            [0.3, 0.4, 0.5, 0.6],
            [0.5, 0.4, 0.3, 0.2],
            [0.4, 0.4, 0.4, 0.4],
        ]
        .iter()
        .map(|r| r.to_vec())
        .collect(),
        oracle_stop_times: vec![0.01, 0.04, 0.03],
        fallbacks: 1,
        phase_times: PhaseTimes {
            nominal: 10.0,
            stop: 0.5,
            rest: 1.25,
            restart: 0.75,
        },
        ..SimResult::default()
    };
    let sut = run_metrics(0.75, 3, &r);
    assert!((sut.mean_stop_time_s - 0.04).abs() < 1e-15);
    for (k, want) in [0.4, 0.4, 0.4, 0.4].iter().enumerate() {
        assert!((sut.mean_radius_m[k] - want).abs() < 1e-15);
    }
    assert_eq!(sut.task_time_s, 12.5);
    assert_eq!(sut.stops, 2);
    // Mean of the per-check ratios (2 + 1 + 2) / 3, not the ratio of means.
    assert!((sut.oracle_ratio - 5.0 / 3.0).abs() < 1e-12);
    assert_eq!((sut.payload_bound_kg, sut.sim, sut.fallbacks), (0.75, 3, 1));
    assert_eq!(
        (
            sut.time_stopping_s,
            sut.time_at_rest_s,
            sut.time_restarting_s
        ),
        (0.5, 1.25, 0.75)
    );
    assert_eq!(
        (
            sut.stopping_fraction,
            sut.rest_fraction,
            sut.restarting_fraction
        ),
        (0.04, 0.1, 0.06)
    );
    assert!((sut.interrupted_fraction - 0.2).abs() < 1e-15);
    let unfinished = run_metrics(
        0.0,
        0,
        &SimResult {
            task_time: None,
            ..r
        },
    );
    assert!(unfinished.task_time_s.is_nan());
}

#[test]
fn the_robustness_experiment_is_deterministic_by_seed() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let run = |seed| {
        super::experiments::robustness(&model, &cfg, Spread::joint_range(), 2, 3, seed, &|| {})
            .unwrap()
    };
    let (a, b, c) = (run(4), run(4), run(5));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a[0].name, "robust");
    assert_eq!(a[0].sims, 2);
    assert_eq!(a[0].runs.len(), 2);
    for r in &a[0].runs {
        assert!(
            (r.phase_times.total() - r.task_time_s).abs() < 1e-6,
            "{r:?}"
        );
    }
}
