//! The C++ example controller (`client/examples/cpp/controller.cpp`),
//! built here with the system compiler against the client's static
//! library and header, runs the reference task (`ssm task`) end to end
//! against `ssm serve` and the walking human of `ssm mock-tracker`: the
//! service commands stops, the controller executes them, resumes and
//! finishes, and every state it sent is valid. Skipped (with a line
//! saying so) where no `g++` is installed. The tick cost and the round
//! trip are printed, not asserted.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, missing_tool, read_json, scratch, shipped_config, unique_prefix};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `libssm_client.a` of this build: cargo builds the client's staticlib
/// with it as a dependency of the `ssm` binary, into the folder of this
/// test's executable (`target/<profile>/deps`).
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.ancestors()
        .skip(1)
        .take(3)
        .map(|d| d.join("libssm_client.a"))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("no libssm_client.a beside {}", exe.display()))
}

/// Kills the child on drop (a failed assertion leaves no controller).
struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

#[test]
fn s_12_cpp_controller_executes_commanded_stops() {
    if !Command::new("g++")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        missing_tool("no g++ on this machine (the C++ controller cannot be built)");
        return;
    }
    let prefix = unique_prefix("cpp");
    let dir = scratch(&prefix);
    let d = dir.to_str().unwrap();
    let exe = dir.join("controller");
    let root = repo();
    let out = Command::new("g++")
        .args(["-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(root.join("client/include"))
        .arg(root.join("client/examples/cpp/controller.cpp"))
        .arg(static_lib())
        .args(["-lpthread", "-ldl", "-lm", "-lrt", "-o"])
        .arg(&exe)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "g++ failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let config = shipped_config();
    let task = dir.join("task.txt");
    let mut writer = Proc::start(
        &dir,
        "task",
        &["task", "--config", config, "--out", task.to_str().unwrap()],
        &[],
    );
    let made = writer
        .wait_exit(Duration::from_secs(60))
        .expect("ssm task ends");
    assert!(made.success(), "{}", writer.log());

    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve", "--prefix", &prefix, "--config", config, "--report", d,
        ],
        &[],
    );
    // The human walks at 0.5 m (the demo's): the service commands stops.
    let _tracker = Proc::start(
        &dir,
        "tracker",
        &["mock-tracker", "--prefix", &prefix, "--seconds", "120"],
        &[],
    );
    let log = std::fs::File::create(dir.join("controller.log")).unwrap();
    let mut ctl = Kill(
        Command::new(&exe)
            .arg(&task)
            .arg(&prefix)
            .arg("60")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log)
            .spawn()
            .unwrap(),
    );
    let until = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(s) = ctl.0.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < until, "the C++ controller did not end");
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut line = String::new();
    std::io::Read::read_to_string(ctl.0.stdout.as_mut().unwrap(), &mut line).unwrap();
    let controller_log = std::fs::read_to_string(dir.join("controller.log")).unwrap_or_default();
    serve.terminate();
    let svc = read_json(&dir.join("service.json"));
    let rep: serde_json::Value = serde_json::from_str(line.trim())
        .unwrap_or_else(|e| panic!("controller output {line:?}: {e}\n{controller_log}"));
    eprintln!("C++ controller: {rep}");
    eprintln!("service reasons: {}", svc["reasons"]);

    assert!(status.success(), "{rep}\n{controller_log}");
    assert_eq!(rep["finished"], true, "{rep}");
    // The walking human made the service command stops; the controller
    // executed them (each engaged stop is counted) and resumed.
    assert!(svc["reasons"]["danger"].as_u64().unwrap() > 0, "{svc}");
    assert!(rep["stops_executed"].as_u64().unwrap() >= 1, "{rep}");
    assert!(svc["checks"].as_u64().unwrap() > 1000, "{svc}");
    // Every state it sent, in every phase, is what it claims, on a path
    // the service has.
    assert_eq!(svc["reasons"]["invalid_input"], 0, "{svc}");
    assert_eq!(svc["reasons"]["unknown_path"], 0, "{svc}");
}
