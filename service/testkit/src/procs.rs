//! The start of the service's processes in the end-to-end tests: run
//! `ssm` subcommands as real processes (stderr to a log file, killed on
//! drop), signal them, and watch their shared-memory services from the
//! test process. Timeouts are functional (conditions within seconds),
//! never latency. A failure here is a test's failure, so this module
//! panics with a message instead of returning errors.
//!
//! The binary is a type parameter ([`Binary`]): an integration test names
//! the one its build made (`env!("CARGO_BIN_EXE_ssm")`, known only there).
#![allow(unsafe_code, clippy::unwrap_used, clippy::panic)] // test fixture

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use ssm_client::ports::{Channel, open_latest};
use ssm_shm_types::services::service_name;
use std::fmt::Debug;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

static COUNTER: AtomicU32 = AtomicU32::new(0);

/// A service-name prefix no other test (or test process) uses.
pub fn unique_prefix(tag: &str) -> String {
    format!(
        "{tag}_{}_{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// A fresh scratch folder for `prefix`.
pub fn scratch(prefix: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ssm_test_{prefix}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped service settings.
pub fn shipped_config() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/service.toml")
}

/// The binary a [`Proc`] runs.
pub trait Binary {
    /// Its path (an integration test: `env!("CARGO_BIN_EXE_ssm")`).
    const PATH: &'static str;
}

/// An `ssm` child process.
pub struct Proc<B: Binary> {
    /// What it runs (for messages).
    pub what: String,
    /// The child.
    pub child: Child,
    /// Its stderr.
    pub log: PathBuf,
    _bin: std::marker::PhantomData<B>,
}

impl<B: Binary> Proc<B> {
    /// Start `ssm <args>` with extra environment, stderr into `dir/<tag>.log`.
    pub fn start(dir: &Path, tag: &str, args: &[&str], env: &[(&str, &str)]) -> Self {
        let log = dir.join(format!("{tag}.log"));
        let mut cmd = Command::new(B::PATH);
        cmd.args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&log).unwrap());
        for (k, v) in env {
            cmd.env(k, v);
        }
        Self {
            what: format!("ssm {}", args.join(" ")),
            child: cmd.spawn().unwrap(),
            log,
            _bin: std::marker::PhantomData,
        }
    }

    /// Process id.
    pub fn pid(&self) -> libc::pid_t {
        libc::pid_t::try_from(self.child.id()).unwrap()
    }

    /// Send `sig`.
    pub fn signal(&self, sig: libc::c_int) {
        // SAFETY: a signal to our own child process.
        assert_eq!(unsafe { libc::kill(self.pid(), sig) }, 0, "{}", self.what);
    }

    /// Still running?
    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Wait up to `limit` for the exit.
    pub fn wait_exit(&mut self, limit: Duration) -> Option<ExitStatus> {
        let until = Instant::now() + limit;
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return Some(s);
            }
            if Instant::now() >= until {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// SIGTERM and a clean exit within 10 s.
    pub fn terminate(&mut self) -> ExitStatus {
        self.signal(libc::SIGTERM);
        let s = self.wait_exit(Duration::from_secs(10));
        s.unwrap_or_else(|| panic!("{} ignored SIGTERM:\n{}", self.what, self.log()))
    }

    /// SIGKILL and reap.
    pub fn kill9(&mut self) {
        self.signal(libc::SIGKILL);
        let _ = self.child.wait();
    }

    /// Its stderr so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl<B: Binary> Drop for Proc<B> {
    fn drop(&mut self) {
        if self.alive() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// An iceoryx2 node of the test process (no signal handling: the test
/// harness owns the signals).
pub fn node(name: &str) -> Node<ipc::Service> {
    NodeBuilder::new()
        .name(&NodeName::new(name).unwrap())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap()
}

/// Open the channel `name` with the ssm settings, retrying (up to
/// `limit`) while a peer process is creating the same service.
pub fn channel<T: Debug + ZeroCopySend>(
    node: &Node<ipc::Service>,
    name: &str,
    max_publishers: usize,
    limit: Duration,
) -> Channel<T> {
    let until = Instant::now() + limit;
    loop {
        match open_latest::<T>(node, name, max_publishers) {
            Ok(c) => return c,
            Err(e) if Instant::now() < until => {
                eprintln!("retrying {name}: {e}");
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
}

/// A subscriber on `prefix` + `base` (retrying while a peer creates it),
/// with its channel (keep both alive).
pub struct Watch<T: Debug + ZeroCopySend + Copy + 'static> {
    _channel: Channel<T>,
    sub: Subscriber<ipc::Service, T, ()>,
    /// Newest sample seen.
    pub latest: Option<T>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Watch<T> {
    /// Subscribe.
    pub fn new(node: &Node<ipc::Service>, prefix: &str, base: &str, max_publishers: usize) -> Self {
        let name = service_name(prefix, base);
        let channel = channel::<T>(node, &name, max_publishers, Duration::from_secs(10));
        let sub = channel.subscriber_builder().create().unwrap();
        Self {
            _channel: channel,
            sub,
            latest: None,
        }
    }

    /// Drain; whether a new sample came.
    pub fn poll(&mut self) -> bool {
        let mut fresh = false;
        while let Some(s) = self.sub.receive().unwrap() {
            self.latest = Some(*s);
            fresh = true;
        }
        fresh
    }

    /// Poll every millisecond until `ok` holds for a new sample (returns
    /// it) or `limit` passes (None).
    pub fn until(&mut self, limit: Duration, mut ok: impl FnMut(&T) -> bool) -> Option<T> {
        let end = Instant::now() + limit;
        while Instant::now() < end {
            if self.poll()
                && let Some(s) = self.latest
                && ok(&s)
            {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        None
    }
}

/// Read a JSON report.
pub fn read_json(path: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&t).unwrap()
}

/// Number of iceoryx2 nodes of process `pid` that are dead (their process
/// is gone, their resources still there).
pub fn dead_nodes_of(pid: libc::pid_t) -> usize {
    use iceoryx2::node::{NodeState, NodeView};
    let mut n = 0;
    Node::<ipc::Service>::list(iceoryx2::config::Config::global_config(), |s| {
        if let NodeState::Dead(d) = &s
            && d.details()
                .as_ref()
                .is_some_and(|x| x.process_id().value() == pid)
        {
            n += 1;
        }
        CallbackProgression::Continue
    })
    .unwrap();
    n
}

/// `ssm record` on `prefix` into `out` with `extra` (and `--summary
/// DIR/TAG.json`), started and subscribed: waits until `first` (its first
/// file: `out`, or the first of a rotated series) exists.
pub fn recorder<B: Binary>(
    dir: &Path,
    tag: &str,
    prefix: &str,
    out: &Path,
    first: &Path,
    extra: &[&str],
) -> Proc<B> {
    let summary = dir.join(format!("{tag}.json"));
    let mut args = vec![
        "record",
        "--prefix",
        prefix,
        "--out",
        out.to_str().unwrap(),
        "--config",
        shipped_config(),
        "--summary",
        summary.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let mut rec = Proc::<B>::start(dir, tag, &args, &[]);
    let until = Instant::now() + Duration::from_secs(30);
    while !first.exists() {
        assert!(rec.alive(), "recorder exited:\n{}", rec.log());
        assert!(Instant::now() < until, "recorder did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    rec
}
