//! Simulator tests: metric definitions on hand-made cases, determinism.

use super::*;
use crate::config::ServiceConfig;
use crate::model::RobotModel;
use crate::scenario::reference_task;
use ssm_client::scenario::HumanModel;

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
    let tt = sut.task_time.unwrap();
    assert!((tt - 10.0).abs() < 1.5e-3, "{tt}");
    // One check every 5 ms while moving: 2000 of them, each counted.
    assert_eq!(sut.checks, 2000);
    assert_eq!(sut.stop_times.len(), 2000);
    assert_eq!(sut.radii.len(), 2000);
    assert!(sut.samples.iter().all(|s| s.phase == Phase::Nominal));
    assert_eq!(sut.samples.len(), 10_001);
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
    let tt = sut.task_time.expect("finishes");
    assert!(tt > 10.0);
    assert!(sut.samples.iter().any(|s| s.phase == Phase::Restart));
    assert!(sut.samples.iter().any(|s| s.phase == Phase::Rest));
    assert_eq!(sut.stop_intervals.len() as u32, sut.stops);
    // The oracle knows more, so it never needs longer stops than the robust check.
    assert_eq!(sut.oracle_stop_times.len(), sut.stop_times.len());
    let worse = sut
        .stop_times
        .iter()
        .zip(&sut.oracle_stop_times)
        .filter(|(r, o)| *o > *r)
        .count();
    assert!(
        worse * 50 < sut.stop_times.len(),
        "oracle longer in {worse} checks"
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
    assert_eq!(a.task_time, b.task_time);
    assert_eq!(a.stops, b.stops);
    assert_eq!(a.stop_times, b.stop_times);
    assert_eq!(a.samples, b.samples);
}
