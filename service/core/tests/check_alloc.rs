//! The safety check allocates nothing: a counting global allocator around
//! 2,000 checks of the reference scenario (continue, danger and bad-input
//! branches included) under each limit set, with and without the
//! torque-rate check, and with the verification fallback.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use ssm_core::RobotModel;
use ssm_core::check::{CheckInputs, CheckWorkspace, check};
use ssm_core::config::ServiceConfig;
use ssm_core::stop::LimitSet;
use ssm_shm_types::FLAG_FALLBACK;
use ssm_testkit::scenario::HumanModel;
use ssm_testkit::scenario::{reference_task, scenario_inputs};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;
static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// 2,000 checks by `model` of the reference scenario of `shipped` (the
/// arm as shipped: the payload bound of `model` may make every task
/// infeasible) under `cfg`: the allocations counted and the reasons and
/// fallbacks seen.
fn run(
    model: &RobotModel,
    shipped: &RobotModel,
    cfg: &ServiceConfig,
) -> (usize, [usize; 16], usize) {
    let task = reference_task(shipped, 7, 10.0).unwrap();
    let human = HumanModel::default();
    // Inputs prepared up front (building them may allocate; the check may not).
    let inputs: Vec<_> = (0..2000u64)
        .map(|n| {
            let t0 = 10.0 + n as f64 * 0.005;
            let mut s = scenario_inputs(&task, &human, t0, n + 1, 1);
            if n % 97 == 0 {
                s.robot.q[3] = f64::NAN; // bad input branch
            }
            ((t0 * 1e9).round() as u64, s)
        })
        .collect();
    let mut ws = CheckWorkspace::new(cfg);
    let mut reasons = [0usize; 16];
    let mut fallbacks = 0;
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    for (now_ns, s) in &inputs {
        let inp = CheckInputs {
            now_ns: *now_ns,
            robot: Some(&s.robot),
            path: Some(&s.path),
            human: Some(&s.human),
        };
        let cmd = check(model, cfg, &mut ws, &inp);
        reasons[cmd.reason as usize % 16] += 1;
        fallbacks += usize::from(cmd.flags & FLAG_FALLBACK != 0);
    }
    COUNTING.store(false, Ordering::SeqCst);
    (ALLOCATIONS.load(Ordering::SeqCst), reasons, fallbacks)
}

/// One test (the allocator is global): every limit set and option, and
/// the verification fallback.
#[test]
fn two_thousand_checks_allocate_nothing_under_every_limit_set_and_the_fallback() {
    let model = RobotModel::panda().unwrap();
    let base = ServiceConfig::default();
    assert_eq!(base.verify.limits, LimitSet::All);
    let mut torque = base.clone();
    torque.verify.limits = LimitSet::Torque;
    let mut rate = base.clone();
    rate.verify.check_torque_rate = true;
    let mut torque_rate = torque.clone();
    torque_rate.verify.check_torque_rate = true;
    for (name, cfg) in [
        ("all", &base),
        ("torque", &torque),
        ("all + torque rate", &rate),
        ("torque + torque rate", &torque_rate),
    ] {
        let (allocs, reasons, _) = run(&model, &model, cfg);
        assert_eq!(allocs, 0, "the check allocated ({name})");
        // The run covered the branches that matter: continue, danger,
        // invalid input.
        assert!(
            reasons[0] > 0 && reasons[1] > 0 && reasons[4] > 0,
            "{name}: {reasons:?}"
        );
    }
    // A payload bound no stop can carry: nothing verifies, every plan is
    // the fallback.
    let heavy = model.with_payload_max(30.0).unwrap();
    let (allocs, _, fallbacks) = run(&heavy, &model, &base);
    assert_eq!(allocs, 0, "the check allocated (fallback)");
    assert!(fallbacks > 100, "{fallbacks} fallbacks");
    // An arm of another joint count and capsule count, from its URDF.
    let ur5 = ssm_model::files::load_model(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/robots/ur5.toml"
    ))
    .unwrap();
    assert_eq!((ur5.dof, ur5.ssl.len()), (6, 6));
    let (allocs, reasons, _) = run(&ur5, &ur5, &base);
    assert_eq!(allocs, 0, "the check allocated (UR5)");
    assert!(reasons[0] > 0 && reasons[4] > 0, "UR5: {reasons:?}");
}
