//! The systemd notify protocol of `ssm serve`, against a fake
//! `NOTIFY_SOCKET` (a Unix datagram socket this test binds, as systemd
//! would): `READY=1` once the services are open, `WATCHDOG=1` while checks
//! run in time, none while the loop is stuck (SIGSTOP: what systemd's
//! `WatchdogSec` sees of a stuck check), `STATUS=` summaries, and
//! `STOPPING=1` on SIGTERM.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, scratch, shipped_config, unique_prefix};
use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

/// A datagram and when it arrived.
struct Msg {
    at: Instant,
    text: String,
}

/// Receive for `limit`, or until `stop` holds for a message.
fn collect(sock: &UnixDatagram, limit: Duration, stop: impl Fn(&str) -> bool) -> Vec<Msg> {
    let end = Instant::now() + limit;
    let mut out = Vec::new();
    let mut buf = [0u8; 4096];
    while Instant::now() < end {
        if let Ok(n) = sock.recv(&mut buf) {
            let text = String::from_utf8_lossy(&buf[..n]).into_owned();
            let done = stop(&text);
            out.push(Msg {
                at: Instant::now(),
                text,
            });
            if done {
                break;
            }
        }
    }
    out
}

/// The socket systemd would listen on (`NOTIFY_SOCKET`), in `dir`, with
/// a short receive timeout for [`collect`].
fn fake_notify_socket(dir: &std::path::Path) -> (UnixDatagram, std::path::PathBuf) {
    let path = dir.join("notify.sock");
    let sock = UnixDatagram::bind(&path).unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    (sock, path)
}

fn is(m: &Msg, line: &str) -> bool {
    m.text.lines().any(|l| l == line)
}

#[test]
fn s_30_notify_withholds_watchdog_when_stuck() {
    let prefix = unique_prefix("notify");
    let dir = scratch(&prefix);
    let (sock, sock_path) = fake_notify_socket(&dir);
    let report = dir.join("report");
    let started = Instant::now();
    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--config",
            shipped_config(),
            "--prefix",
            &prefix,
            "--log-every",
            "0.5",
            "--report",
            report.to_str().unwrap(),
        ],
        &[
            ("NOTIFY_SOCKET", sock_path.to_str().unwrap()),
            ("WATCHDOG_USEC", "200000"), // pings due every 50 ms
        ],
    );

    // READY first, with a status line, once the services are open.
    let first = collect(&sock, Duration::from_secs(20), |_| true);
    assert_eq!(first.len(), 1, "no READY:\n{}", serve.log());
    assert!(is(&first[0], "READY=1"), "{}", first[0].text);
    assert!(
        first[0].text.contains("STATUS=serving"),
        "{}",
        first[0].text
    );

    // Running: watchdog pings at about 20 Hz, and STATUS summaries.
    let run = collect(&sock, Duration::from_millis(1500), |_| false);
    let pings: Vec<&Msg> = run.iter().filter(|m| is(m, "WATCHDOG=1")).collect();
    assert!(pings.len() >= 10, "{} pings in 1.5 s", pings.len());
    // Never faster than the quarter interval (50 ms): judged below by the
    // daemon's own count over its whole run, not by the receive times here
    // (datagrams queue while this process is descheduled and are then read
    // back to back).
    assert!(
        run.iter()
            .any(|m| m.text.starts_with("STATUS=") && m.text.contains("checks")),
        "no STATUS summary"
    );

    // Stuck: the loop does not run, so no ping for longer than
    // WATCHDOG_USEC — systemd would now abort and restart the service.
    serve.signal(libc::SIGSTOP);
    let stopped_at = Instant::now();
    std::thread::sleep(Duration::from_millis(600));
    serve.signal(libc::SIGCONT);
    let after = collect(&sock, Duration::from_millis(1000), |_| false);
    let resumed: Vec<&Msg> = after.iter().filter(|m| is(m, "WATCHDOG=1")).collect();
    assert!(!resumed.is_empty(), "no pings after the stall");
    assert!(resumed[0].at - stopped_at >= Duration::from_millis(600));

    // SIGTERM: STOPPING=1, then a clean exit with the report.
    serve.signal(libc::SIGTERM);
    let tail = collect(&sock, Duration::from_secs(10), |t| {
        t.lines().any(|l| l == "STOPPING=1")
    });
    assert!(
        tail.last().is_some_and(|m| is(m, "STOPPING=1")),
        "no STOPPING:\n{}",
        serve.log()
    );
    let status = serve.wait_exit(Duration::from_secs(10)).unwrap();
    let lifetime = started.elapsed();
    assert!(status.success(), "{status:?}\n{}", serve.log());
    let rep = common::read_json(&report.join("service.json"));
    let total_pings = rep["watchdog_pings"].as_u64().unwrap();
    let seen = pings.len() + resumed.len();
    assert!(total_pings as usize >= seen, "{total_pings} < {seen}");
    // The daemon's pings are ≥ 50 ms apart by its own clock, one gap spans
    // the ≥ 600 ms stall, and all fall within its life (shorter than
    // `lifetime`, measured around it): n ≤ (life − 600 ms)/50 ms + 2.
    let most = (lifetime.as_millis() as u64).saturating_sub(600) / 50 + 2;
    assert!(total_pings <= most, "{total_pings} pings in {lifetime:?}");
    // The stall shows as missed deadlines (skipped ticks) in the report.
    assert!(rep["deadline_misses"].as_u64().unwrap() >= 100, "{rep}");
}

#[test]
fn without_a_watchdog_there_are_no_pings_but_ready_and_stopping() {
    let prefix = unique_prefix("notify_nowd");
    let dir = scratch(&prefix);
    let (sock, sock_path) = fake_notify_socket(&dir);
    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--config",
            shipped_config(),
            "--prefix",
            &prefix,
            "--checks",
            "100",
        ],
        &[
            ("NOTIFY_SOCKET", sock_path.to_str().unwrap()),
            // A watchdog meant for another process: not ours to ping.
            ("WATCHDOG_USEC", "200000"),
            ("WATCHDOG_PID", "1"),
        ],
    );
    let msgs = collect(&sock, Duration::from_secs(30), |t| {
        t.lines().any(|l| l == "STOPPING=1")
    });
    let status = serve.wait_exit(Duration::from_secs(10)).unwrap();
    assert!(status.success(), "{}", serve.log());
    assert!(msgs.first().is_some_and(|m| is(m, "READY=1")));
    assert!(msgs.last().is_some_and(|m| is(m, "STOPPING=1")));
    assert!(!msgs.iter().any(|m| is(m, "WATCHDOG=1")));
}
