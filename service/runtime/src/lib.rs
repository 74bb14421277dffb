//! The safety service's runtime: what runs beside the robot. The thin
//! real-time daemon around the pure [`check`] of `ssm_core` ([`serve`]),
//! the flight recorder and its bit-for-bit replay ([`recording`]), and
//! their command line ([`cli`]; the binary `ssmd`, which the systemd unit
//! runs). It stands on `ssm_shm_types`, `ssm_core`, `ssm_model` and the
//! client's ports only: no optimiser, no plotting, no random numbers, no
//! lab (checked by `.ci/runtime-tree`). Pictures are drawn offline by
//! the `ssm` command (`ssm plot-latency`, `ssm replay --report`).
//!
//! One thread, one loop, on `CLOCK_MONOTONIC`:
//!
//! 1. sleep until the next tick of a fixed grid (`clock_nanosleep` with
//!    an absolute deadline: µs resolution, no drift, correct at 1 kHz;
//!    iceoryx2 0.10 WaitSet intervals round to whole ms;
//!    the thread's timer slack is set to 1 ns, else the kernel may add
//!    up to 50 µs to every wake-up);
//! 2. drain the three input subscribers, keeping the newest sample of
//!    each (buffer 1 and safe overflow: there is at most one), and the
//!    robot's once more if its state names neither of the two paths kept;
//! 3. run [`check`] with `now_ns` = the clock read right after the inputs
//!    (so every sample used was stamped at or before it);
//! 4. publish exactly one [`SafetyCommand`](ssm_shm_types::SafetyCommand), also when inputs are missing
//!    (a stop, never silence);
//! 5. record compute time, robot-state age and start lateness in
//!    preallocated HDR histograms, count deadline misses and reasons.
//!
//! Nothing is allocated in the loop except by iceoryx2 itself and by the
//! periodic summary line (once per [`ServeOptions::log_every`]).
//!
//! Shutdown: iceoryx2's signal handler (installed by the node; mode
//! `HandleTerminationRequests`) records SIGINT/SIGTERM; the loop asks
//! `node.wait(Duration::ZERO)` after every check and when a sleep was
//! interrupted, so it stops within one period, writes the report and
//! drops its ports (no stale shared memory left behind).
//!
//! A dead peer's (or an earlier daemon's) resources are removed at start
//! (`Node::try_cleanup_dead_nodes`, on top of iceoryx2's default cleanup
//! on node creation), so a restart after `kill -9` works.

#![deny(missing_docs)]

pub mod cli;
pub mod clock;
mod error;
pub mod notify;
pub mod ports;
mod realtime;
pub mod recording;
mod stats;

pub use clock::{Wake, monotonic_ns, set_timer_slack_ns, sleep_until};
pub use error::DaemonError;
pub use notify::{Notifier, WatchdogGate};
pub use ports::{Input, Output, Ports, open_latest};
pub use realtime::{RealtimeStatus, apply_realtime};
pub use stats::{Latency, Percentiles, ServeReport, Stats, resident_kib, write_report};

use iceoryx2::prelude::*;
use ssm_core::check::{CheckInputs, CheckWorkspace, InputError, check};
use ssm_core::config::ServiceConfig;
use ssm_core::model::RobotModel;
use ssm_shm_types::{PathMessage, Reason, RobotState};
use std::path::PathBuf;
use std::time::Duration;

/// Default node name of the daemon ([`ssm_shm_types::services::SERVICE_NODE_NAME`]).
pub const NODE_NAME: &str = ssm_shm_types::services::SERVICE_NODE_NAME;

/// What [`serve`] runs.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Validated settings (rate: [`CheckSettings::period`](ssm_core::config::CheckSettings::period)).
    pub config: ServiceConfig,
    /// The robot model.
    pub model: RobotModel,
    /// Prefix of every service name (empty: the plain names of
    /// [`ssm_shm_types::services`]).
    pub prefix: String,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Where to write `service.json` at exit (the report and its latency histogram).
    pub report_dir: Option<PathBuf>,
    /// Stop after this many checks (tests); `None`: until SIGINT/SIGTERM.
    pub max_checks: Option<u64>,
    /// Interval of the one-line summary log.
    pub log_every: Duration,
}

impl ServeOptions {
    /// Run `model` with `config` on the plain service names, no report,
    /// until a signal, a summary every 10 s.
    pub fn new(config: ServiceConfig, model: RobotModel) -> Self {
        Self {
            config,
            model,
            prefix: String::new(),
            node_name: NODE_NAME.to_owned(),
            report_dir: None,
            max_checks: None,
            log_every: Duration::from_secs(10),
        }
    }
}

/// Whether a termination request (SIGINT/SIGTERM) has arrived.
fn termination_requested(node: &Node<ipc::Service>) -> bool {
    node.wait(Duration::ZERO).is_err()
}

/// Run the safety service until SIGINT/SIGTERM or `max_checks` checks;
/// then write the report (if a folder is given) and return it.
///
/// # Errors
///
/// [`DaemonError`] if the node, a service or a port cannot be set up, the
/// clock cannot be read, or the report cannot be written. Errors of single
/// sends and receives while running are counted, not returned.
pub fn serve(opts: &ServeOptions) -> Result<ServeReport, DaemonError> {
    let cfg = &opts.config;
    let period_ns = (cfg.period * 1e9).round();
    if !(1.0..1e10).contains(&period_ns) {
        return Err(DaemonError::Setting("check period must be in 1 ns..10 s"));
    }
    let period_ns = period_ns as u64;
    let log_every_ns = u64::try_from(opts.log_every.as_nanos())
        .unwrap_or(u64::MAX)
        .max(period_ns);

    let node = NodeBuilder::new()
        .name(&NodeName::new(&opts.node_name)?)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()?;
    let cleaned = node.try_cleanup_dead_nodes();
    if cleaned.cleanups + cleaned.failed_cleanups > 0 {
        tracing::info!(
            cleaned = cleaned.cleanups,
            failed = cleaned.failed_cleanups,
            "removed resources of dead iceoryx2 nodes"
        );
    }
    let ports = Ports::open(&node, &opts.prefix).map_err(|e| ports::explain(&node, opts, e))?;
    if let Err(e) = set_timer_slack_ns(1) {
        tracing::warn!(error = %e, "cannot reduce the timer slack; wake-ups may be up to 50 µs late");
    }
    let mut stats = Stats::new()?;
    let mut ws = CheckWorkspace::new(cfg);
    let (mut robot, mut human) = (None, None);
    let mut paths = PathPair::default();
    stats.realtime = apply_realtime(&cfg.realtime);
    stats.rss_kib[0] = resident_kib();
    let mut notifier = Notifier::from_env(monotonic_ns().map_err(DaemonError::Clock)?);
    let names = ssm_shm_types::services::service_name(&opts.prefix, "ssm/*");
    tracing::info!(
        services = %names,
        robot = %opts.model.name,
        dof = opts.model.dof,
        capsules = opts.model.ssl.len(),
        rate_hz = 1.0 / cfg.period,
        max_checks = ?opts.max_checks,
        watchdog = ?notifier.watchdog(),
        "ssm serve: running"
    );
    notifier.ready(&format!(
        "serving {names} at {:.0} Hz; waiting for inputs",
        1.0 / cfg.period
    ));

    let clock = |r: std::io::Result<u64>| r.map_err(DaemonError::Clock);
    let mut deadline = clock(monotonic_ns())?.saturating_add(period_ns);
    let mut next_log = deadline.saturating_add(log_every_ns);
    let mut logged = (0u64, 0u64); // checks, stops at the last summary
    let mut last_reason = Reason::StaleInput;
    let mut next_input_warning = 0u64;
    let mut terminated = termination_requested(&node);
    while !terminated && opts.max_checks.is_none_or(|m| stats.checks < m) {
        match sleep_until(deadline).map_err(DaemonError::Clock)? {
            Wake::Reached => {}
            Wake::Interrupted => {
                terminated = termination_requested(&node);
                continue;
            }
        }
        let t0 = clock(monotonic_ns())?;
        let late = t0.saturating_sub(deadline);
        stats.jitter.record(late);

        for fresh in [
            ports.robot.update(&mut robot),
            paths.update(&ports.path),
            ports.human.update(&mut human),
        ] {
            if fresh.is_err() {
                stats.receive_errors += 1;
            }
        }
        // A state naming a path older than both kept: read before a path
        // switch, the path after the next one (this thread preempted in
        // between while the controller, at rest, re-timed its restart law
        // twice). The newest state names a path read.
        if paths.behind(robot.as_ref()) && ports.robot.update(&mut robot).is_err() {
            stats.receive_errors += 1;
        }
        // The check's time is read after the inputs (timing contract: every
        // sample it uses was stamped at or before it). Read before them, a
        // sample published while this thread was preempted in between
        // would look stamped in the future.
        let t_check = clock(monotonic_ns())?;
        if let Some(r) = &robot {
            stats.input_age.record(t_check.saturating_sub(r.stamp_ns));
        }
        let cmd = check(
            &opts.model,
            cfg,
            &mut ws,
            &CheckInputs {
                now_ns: t_check,
                robot: robot.as_ref(),
                path: paths.for_robot(robot.as_ref()),
                human: human.as_ref(),
            },
        );
        if !ports.command.send(cmd) {
            stats.send_errors += 1;
        }
        stats.count(&cmd);
        if let Some(r) = Reason::from_u32(cmd.reason) {
            last_reason = r;
        }
        if let Some(e) = ws.report.input_error
            && !matches!(e, InputError::Missing(_) | InputError::Stale(_))
            && t0 >= next_input_warning
        {
            // Rare rejections are worth a line (at most one per summary
            // interval); missing/stale inputs show in the summary counts.
            next_input_warning = t0.saturating_add(log_every_ns);
            tracing::warn!(error = %e, state_seq = cmd.state_seq, "input rejected: stop");
        }
        if ws.report.non_finite && t0 >= next_input_warning {
            next_input_warning = t0.saturating_add(log_every_ns);
            tracing::warn!(
                state_seq = cmd.state_seq,
                "the check's numbers came out non-finite: stop"
            );
        }

        let t1 = clock(monotonic_ns())?;
        let compute = t1.saturating_sub(t0);
        stats.check.record(compute);
        let met = compute.saturating_add(late) <= period_ns;
        if !met {
            stats.deadline_misses += 1;
        }
        stats.sessions = ws.sessions;
        notifier.on_check(t1, met);
        stats.watchdog_pings = notifier.pings;
        deadline = deadline.saturating_add(period_ns);
        if t1 >= deadline.saturating_add(period_ns) {
            // Fell more than a whole period behind: skip the ticks that
            // passed, keep the grid.
            let n = (t1 - deadline) / period_ns;
            deadline = deadline.saturating_add(n.saturating_mul(period_ns));
            stats.skipped_ticks += n;
            stats.deadline_misses += n;
        }
        if t1 >= next_log {
            next_log = next_log.saturating_add(log_every_ns).max(t1);
            if stats.rss_kib[1] == 0 {
                stats.rss_kib[1] = resident_kib();
            }
            summary(&stats, logged, last_reason, "ssm serve");
            notifier.status(&status_line(&stats, last_reason));
            logged = (stats.checks, stats.stops);
        }
        terminated = termination_requested(&node);
    }
    stats.rss_kib[2] = resident_kib();
    notifier.stopping(&format!("stopping; {}", status_line(&stats, last_reason)));
    summary(
        &stats,
        (0, 0),
        last_reason,
        if terminated {
            "ssm serve: terminated by signal"
        } else {
            "ssm serve: check limit reached"
        },
    );
    drop(ports);
    match &opts.report_dir {
        Some(dir) => write_report(dir, &stats),
        None => Ok(stats.report()),
    }
}

/// The newest path message and the one before it (of another id).
///
/// The controller publishes a new path before the states that follow it,
/// and the daemon reads the robot state before the path; so a state read
/// in the same check as a newer path may still refer to the previous one,
/// which is kept for exactly that case (not an unknown path).
#[derive(Default)]
struct PathPair {
    newest: Option<PathMessage>,
    previous: Option<PathMessage>,
}

impl PathPair {
    fn update(&mut self, input: &Input<PathMessage>) -> Result<bool, iceoryx2::port::ReceiveError> {
        let mut latest = None;
        let fresh = input.update(&mut latest)?;
        if let Some(p) = latest {
            if self.newest.is_some_and(|n| n.id != p.id) {
                self.previous = self.newest;
            }
            self.newest = Some(p);
        }
        Ok(fresh)
    }

    /// The robot state names a path other than both kept (an unknown one,
    /// or one this reader skipped).
    fn behind(&self, robot: Option<&RobotState>) -> bool {
        robot.is_some_and(|r| self.for_robot(Some(r)).is_some_and(|p| p.id != r.path_id))
    }

    /// The path the robot state refers to, else the newest.
    fn for_robot(&self, robot: Option<&RobotState>) -> Option<&PathMessage> {
        match (robot, &self.previous) {
            (Some(r), Some(prev))
                if self.newest.is_some_and(|n| n.id != r.path_id) && prev.id == r.path_id =>
            {
                Some(prev)
            }
            _ => self.newest.as_ref(),
        }
    }
}

/// The `STATUS=` line for systemd (`systemctl status ssm`).
fn status_line(stats: &Stats, last: Reason) -> String {
    let c = stats.check.summary();
    format!(
        "{} checks, {} stops, last {}, {} deadline misses, check p99 {:.0} µs max {:.0} µs",
        stats.checks,
        stats.stops,
        last.name(),
        stats.deadline_misses,
        c.p99,
        c.max
    )
}

/// One summary line: totals, and checks/stops since `since`.
fn summary(stats: &Stats, since: (u64, u64), last: Reason, what: &'static str) {
    let c = stats.check.summary();
    let a = stats.input_age.summary();
    let j = stats.jitter.summary();
    tracing::info!(
        checks = stats.checks,
        new_checks = stats.checks - since.0,
        new_stops = stats.stops - since.1,
        last_reason = last.name(),
        misses = stats.deadline_misses,
        check_p99_us = c.p99,
        check_max_us = c.max,
        age_p99_us = a.p99,
        jitter_p99_us = j.p99,
        jitter_max_us = j.max,
        sessions = stats.sessions,
        rss_kib = resident_kib(),
        "{what}"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s_18_state_before_path_switch_gets_previous_path() {
        let msg = |id| PathMessage {
            id,
            ..Default::default()
        };
        let state = |path_id| RobotState {
            path_id,
            ..Default::default()
        };
        let pair = PathPair {
            newest: Some(msg(8)),
            previous: Some(msg(7)),
        };
        assert_eq!(pair.for_robot(Some(&state(7))).map(|p| p.id), Some(7));
        assert_eq!(pair.for_robot(Some(&state(8))).map(|p| p.id), Some(8));
        // An unknown id gets the newest (and the check says unknown_path).
        assert_eq!(pair.for_robot(Some(&state(3))).map(|p| p.id), Some(8));
        assert_eq!(pair.for_robot(None).map(|p| p.id), Some(8));
        assert!(PathPair::default().for_robot(Some(&state(1))).is_none());
        // Read again only for a state on neither.
        assert!(!pair.behind(Some(&state(7))) && !pair.behind(Some(&state(8))));
        assert!(pair.behind(Some(&state(3))));
        assert!(!pair.behind(None) && !PathPair::default().behind(Some(&state(1))));
    }
}
