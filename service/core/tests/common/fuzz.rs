//! The property runner both fuzz targets share: case count from
//! `SSM_FUZZ_CASES`, no failure files, timing and (with
//! `SSM_FUZZ_OUTCOMES`) the outcome counts on stderr.

use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::time::Instant;

/// Cases per property: `SSM_FUZZ_CASES`, else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("SSM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(default)
}

/// 512 cases unless `SSM_FUZZ_CASES` says otherwise; nothing written.
pub fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(512),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

thread_local! {
    /// Outcomes seen by the current property and how often.
    static OUTCOMES: RefCell<BTreeMap<String, u64>> = const { RefCell::new(BTreeMap::new()) };
}

/// Count one outcome of the current property.
pub fn count(outcome: String) {
    OUTCOMES.with(|o| *o.borrow_mut().entry(outcome).or_default() += 1);
}

/// Run one property with [`config`]; print its case count and time
/// (`--nocapture`), and with `SSM_FUZZ_OUTCOMES` set, the outcomes.
pub fn run_property<S: Strategy>(
    name: &str,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    OUTCOMES.with(|o| o.borrow_mut().clear());
    let cfg = config();
    let mut runner = TestRunner::new(cfg.clone());
    let start = Instant::now();
    let result = runner.run(&strategy, test);
    eprintln!(
        "{}::{name}: {} cases, {:.1} s",
        env!("CARGO_CRATE_NAME"),
        cfg.cases,
        start.elapsed().as_secs_f64()
    );
    if std::env::var_os("SSM_FUZZ_OUTCOMES").is_some() {
        OUTCOMES.with(|o| {
            for (k, n) in o.borrow().iter() {
                eprintln!("    {n:>9}  {k}");
            }
        });
    }
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}
