//! The safety check on the reference scenario (criterion).
//!
//! Run: `cargo bench -p ssm-lab --bench check`.
//!
//! Each `check/*` benchmark walks through 2,000 checks 5 ms apart and
//! starts a fresh workspace when it wraps around (else every later check
//! would see its states go back in time and measure only the out-of-order
//! rejection); `validate/*` times the input validation alone.

use criterion::{Criterion, criterion_group, criterion_main};
use ssm_client::controller::ControllerCore;
use ssm_core::RobotModel;
use ssm_core::check::{CheckInputs, CheckWorkspace, check, validate_inputs};
use ssm_core::config::ServiceConfig;
use ssm_shm_types::RobotMode;
use ssm_testkit::scenario::HumanModel;
use ssm_testkit::scenario::{ScenarioInputs, reference_task, scenario_inputs};
use std::hint::black_box;

fn walk(
    c: &mut Criterion,
    name: &str,
    model: &RobotModel,
    cfg: &ServiceConfig,
    inputs: &[(u64, ScenarioInputs)],
) {
    let mut ws = CheckWorkspace::new(cfg);
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            k += 1;
            if k == inputs.len() {
                k = 0;
                ws = CheckWorkspace::new(cfg);
            }
            let (now_ns, s) = &inputs[k];
            let inp = CheckInputs {
                now_ns: *now_ns,
                robot: Some(&s.robot),
                path: Some(&s.path),
                human: Some(&s.human),
            };
            black_box(check(model, cfg, &mut ws, &inp))
        })
    });
}

fn bench(c: &mut Criterion) {
    let model = RobotModel::panda().expect("shipped model loads");
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 1, 100.0).expect("scenario");
    let human = HumanModel::default();
    let t0 = |n: u64| 100.0 + n as f64 * cfg.period;
    let following: Vec<_> = (0..2000u64)
        .map(|n| {
            let s = scenario_inputs(&task, &human, t0(n), n + 1, 1);
            ((t0(n) * 1e9).round() as u64, s)
        })
        .collect();
    walk(c, "check/reference_scenario", &model, &cfg, &following);
    // The same checks with the robot on the controller's own t_wc stop,
    // engaged 0.1 s before each stamp (a new stop every check: the
    // validation searches its engagement time).
    let stopping: Vec<_> = following
        .iter()
        .map(|(now_ns, s)| {
            let mut s = *s;
            let t = s.robot.stamp_ns as f64 * 1e-9;
            let plan = ControllerCore::own_stop_plan(&task.timing, t - 0.1, cfg.search.t_wc);
            let p = plan.eval(t);
            let pp = task.path.eval(p.gamma);
            s.robot.mode = RobotMode::Stopping as u32;
            s.robot.q = pp.q;
            s.robot.qd = core::array::from_fn(|i| pp.dq[i] * p.gamma_dot);
            s.robot.gamma = p.gamma;
            s.robot.gamma_dot = p.gamma_dot;
            s.robot.gamma_ddot = p.gamma_ddot;
            (*now_ns, s)
        })
        .collect();
    walk(c, "check/stopping_own_stop", &model, &cfg, &stopping);
    // The validation alone (a fresh history: no continuity check, no
    // commanded plan; the stopping states are found on their own stop).
    let fresh = CheckWorkspace::new(&cfg);
    for (name, set) in [
        ("validate/following", &following),
        ("validate/stopping_own_stop", &stopping),
    ] {
        let mut k = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % set.len();
                let (now_ns, s) = &set[k];
                let inp = CheckInputs {
                    now_ns: *now_ns,
                    robot: Some(&s.robot),
                    path: Some(&s.path),
                    human: Some(&s.human),
                };
                black_box(validate_inputs(&model, &cfg, &inp, &fresh.history()).is_ok())
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
