//! The safety check allocates nothing: a counting global allocator around
//! 2,000 checks of the reference scenario (continue, danger and bad-input
//! branches included).
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use ssm_core::RobotModel;
use ssm_core::config::ServiceConfig;
use ssm_core::cycle::{CycleInputs, CycleWorkspace, cycle};
use ssm_lab::scenario::HumanModel;
use ssm_lab::scenario::{reference_task, scenario_inputs};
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

#[test]
fn two_thousand_checks_allocate_nothing() {
    let model = RobotModel::panda().unwrap();
    let cfg = ServiceConfig::default();
    let task = reference_task(&model, 7, 10.0).unwrap();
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
    let mut ws = CycleWorkspace::new(&cfg);
    let mut reasons = [0usize; 16];
    COUNTING.store(true, Ordering::SeqCst);
    for (now_ns, s) in &inputs {
        let inp = CycleInputs {
            now_ns: *now_ns,
            robot: Some(&s.robot),
            path: Some(&s.path),
            human: Some(&s.human),
        };
        let cmd = cycle(&model, &cfg, &mut ws, &inp);
        reasons[cmd.reason as usize % 16] += 1;
    }
    COUNTING.store(false, Ordering::SeqCst);
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0, "the cycle allocated");
    // The run covered the branches that matter.
    assert!(
        reasons[0] > 0 && reasons[1] > 0 && reasons[4] > 0,
        "{reasons:?}"
    );
}
