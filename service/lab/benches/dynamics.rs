//! Inverse-dynamics benchmarks on the Panda: nominal RNEA, the published
//! interval RNEA, the barycentric-box bound, the service's robust
//! enclosure, and the Lagrangian reference (for scale).
//!
//! Run: `cargo bench -p ssm-lab --bench dynamics` (it measures
//! `ssm_core::dynamics`; the random states come from `ssm_lab::tightness``.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use ssm_core::RobotModel;
use ssm_core::dynamics::{
    DynamicsWorkspace, bary_box_bounds, interval_rnea, inverse_dynamics, lagrange_inverse_dynamics,
    robust_torque_bounds,
};
use ssm_lab::random_state;
use ssm_shm_types::MAX_DOF;
use std::hint::black_box;

type State = ([f64; MAX_DOF], [f64; MAX_DOF], [f64; MAX_DOF]);

fn states(model: &RobotModel) -> Vec<State> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    (0..256).map(|_| random_state(model, &mut rng)).collect()
}

fn bench(c: &mut Criterion) {
    let model = RobotModel::panda().expect("shipped model loads");
    let xs = states(&model);
    let mut ws = DynamicsWorkspace::new();
    let mut g = c.benchmark_group("panda");
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % xs.len();
        xs[k]
    };
    g.bench_function("nominal_rnea", |b| {
        b.iter(|| {
            let (q, qd, qdd) = next();
            black_box(inverse_dynamics(&model, &mut ws, &q, &qd, &qdd))
        })
    });
    g.bench_function("interval_rnea", |b| {
        b.iter(|| {
            let (q, qd, qdd) = next();
            black_box(interval_rnea(&model, &mut ws, &q, &qd, &qdd))
        })
    });
    g.bench_function("bary_box_bounds", |b| {
        b.iter(|| {
            let (q, qd, qdd) = next();
            black_box(bary_box_bounds(&model, &mut ws, &q, &qd, &qdd))
        })
    });
    g.bench_function("robust_bounds", |b| {
        b.iter(|| {
            let (q, qd, qdd) = next();
            black_box(robust_torque_bounds(&model, &mut ws, &q, &qd, &qdd))
        })
    });
    let bodies = model.nominal_bodies();
    g.bench_function("lagrange_reference", |b| {
        b.iter(|| {
            let (q, qd, qdd) = next();
            black_box(lagrange_inverse_dynamics(
                &model,
                &bodies,
                &model.friction,
                &q,
                &qd,
                &qdd,
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
