//! The process-level tests' fixtures: `ssm_testkit::procs` with the `ssm`
//! binary of this build.
#![allow(dead_code, unused_imports)] // each test uses a part

pub use ssm_testkit::procs::{
    Watch, channel, dead_nodes_of, node, read_json, scratch, shipped_config, unique_prefix,
};

/// The `ssm` binary this test build made.
pub struct Ssm;

impl ssm_testkit::procs::Binary for Ssm {
    const PATH: &'static str = env!("CARGO_BIN_EXE_ssm");
}

/// An `ssm` child process.
pub type Proc = ssm_testkit::procs::Proc<Ssm>;

/// `ssm record` on `prefix` into `out` (see [`ssm_testkit::procs::recorder`]).
pub fn recorder(
    dir: &std::path::Path,
    tag: &str,
    prefix: &str,
    out: &std::path::Path,
    first: &std::path::Path,
    extra: &[&str],
) -> Proc {
    ssm_testkit::procs::recorder::<Ssm>(dir, tag, prefix, out, first, extra)
}

/// A tool this test needs is missing: under CI (`CI` set) that is a
/// failure, since `.ci/run` installs what the tests need; elsewhere the
/// test says so and skips.
pub fn missing_tool(why: &str) {
    let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false");
    assert!(
        !ci,
        "{why}; CI is set, so this test fails instead of skipping (install the tool)"
    );
    eprintln!("skipped: {why}");
}
