//! The safety check on the reference scenario (criterion).
//!
//! Run: `cargo bench -p ssm-service --bench cycle`.

use criterion::{Criterion, criterion_group, criterion_main};
use ssm_client::scenario::HumanModel;
use ssm_service::RobotModel;
use ssm_service::config::ServiceConfig;
use ssm_service::cycle::{CycleInputs, CycleWorkspace, cycle};
use ssm_service::scenario::{reference_task, scenario_inputs};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = RobotModel::panda().expect("shipped model loads");
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 1, 100.0).expect("scenario");
    let human = HumanModel::default();
    let inputs: Vec<_> = (0..2000u64)
        .map(|n| {
            let t0 = 100.0 + n as f64 * cfg.period;
            (
                (t0 * 1e9).round() as u64,
                scenario_inputs(&task, &human, t0, n + 1, 1),
            )
        })
        .collect();
    let mut ws = CycleWorkspace::new(&cfg);
    let mut k = 0usize;
    c.bench_function("cycle/reference_scenario", |b| {
        b.iter(|| {
            k = (k + 1) % inputs.len();
            let (now_ns, s) = &inputs[k];
            let inp = CycleInputs {
                now_ns: *now_ns,
                robot: Some(&s.robot),
                path: Some(&s.path),
                human: Some(&s.human),
            };
            black_box(cycle(&model, &cfg, &mut ws, &inp))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
