//! End to end over real processes and real shared memory: the demo, a
//! killed service, a silent tracker. Functional timeouts only.
#![allow(clippy::unwrap_used, clippy::panic, unsafe_code)] // test code

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

const CONFIG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/service.toml");
static N: AtomicU32 = AtomicU32::new(0);
/// One scenario at a time: each runs three real-time processes, and the
/// CI machine has two cores.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn unique(name: &str) -> (String, PathBuf) {
    let n = N.fetch_add(1, Ordering::SeqCst);
    let prefix = format!("t{}_{name}_{n}", std::process::id());
    let dir = std::env::temp_dir().join(&prefix);
    std::fs::create_dir_all(&dir).unwrap();
    (prefix, dir)
}

struct Kids(Vec<Child>);
impl Drop for Kids {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn ssm(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn wait(c: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let t = Instant::now();
    while t.elapsed() < limit {
        if let Some(s) = c.try_wait().unwrap() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

fn signal(c: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(c.id() as libc::pid_t, sig);
    }
}

fn json(p: PathBuf) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap()
}

#[test]
fn the_demo_stops_for_the_human_resumes_and_finishes_the_task() {
    let _one = serial();
    let (_, dir) = unique("demo");
    let d = dir.to_str().unwrap();
    let mut demo = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args(["demo", "--report", d, "--config", CONFIG])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let status = wait(&mut demo, Duration::from_secs(150)).expect("demo ends");
    assert!(status.success());
    let ctl = json(dir.join("controller.json"));
    let svc = json(dir.join("service.json"));
    assert_eq!(ctl["finished"], true, "{ctl}");
    // The walking human made the service command stops, the controller
    // executed them and resumed (it finished).
    assert!(svc["reasons"]["danger"].as_u64().unwrap() > 0, "{svc}");
    assert!(ctl["stops"].as_u64().unwrap() > 0, "{ctl}");
    assert!(svc["cycles"].as_u64().unwrap() > 1000);
    assert!(dir.join("service_latency.png").exists());
}

#[test]
fn a_killed_service_makes_the_controller_stop_on_its_own() {
    let _one = serial();
    let (prefix, dir) = unique("kill");
    let d = dir.to_str().unwrap();
    let mut kids = Kids(vec![
        ssm(&["serve", "--prefix", &prefix, "--config", CONFIG]),
        ssm(&["mock-tracker", "--prefix", &prefix, "--seconds", "20"]),
    ]);
    let mut ctl = ssm(&[
        "mock-controller",
        "--prefix",
        &prefix,
        "--config",
        CONFIG,
        "--seconds",
        "6",
        "--report",
        d,
    ]);
    std::thread::sleep(Duration::from_secs(3));
    signal(&kids.0[0], libc::SIGKILL);
    let status = wait(&mut ctl, Duration::from_secs(30)).expect("controller ends");
    assert!(status.success());
    let rep = json(dir.join("controller.json"));
    assert!(rep["watchdog_stops"].as_u64().unwrap() >= 1, "{rep}");
    assert_eq!(rep["finished"], false);
    for k in &mut kids.0 {
        let _ = k.kill();
    }
}

#[test]
fn a_silent_tracker_means_stale_input_stops() {
    let _one = serial();
    let (prefix, dir) = unique("silent");
    let d = dir.to_str().unwrap();
    let mut kids = Kids(vec![ssm(&[
        "serve", "--prefix", &prefix, "--config", CONFIG, "--report", d,
    ])]);
    let mut ctl = ssm(&[
        "mock-controller",
        "--prefix",
        &prefix,
        "--config",
        CONFIG,
        "--seconds",
        "2",
    ]);
    let _ = wait(&mut ctl, Duration::from_secs(30)).expect("controller ends");
    signal(&kids.0[0], libc::SIGTERM);
    let _ = wait(&mut kids.0[0], Duration::from_secs(10)).expect("service stops on SIGTERM");
    let svc = json(dir.join("service.json"));
    assert!(
        svc["reasons"]["stale_input"].as_u64().unwrap() > 100,
        "{svc}"
    );
    assert_eq!(svc["reasons"]["clear"], 0);
    assert_eq!(svc["reasons"]["danger"], 0);
}
