//! [`serve`]: the daemon's loop, one step a function. Set up once
//! ([`Serving::start`]: node, ports, workspace, real-time settings,
//! `READY=1`); then per tick: sleep to the grid, read the inputs
//! ([`Serving::read_inputs`]), the clock, the check and its one command
//! ([`Serving::decide`]), the rejections worth a line
//! ([`Serving::warn_rejections`]), the deadline and the watchdog
//! ([`Serving::keep_time`]), the summary ([`Serving::log_summary`]); at the
//! end the report ([`Serving::finish`]). Nothing is allocated per tick but
//! by iceoryx2 and the summary line.

mod paths;
mod status;

use crate::{
    DaemonError, Notifier, Ports, ServeOptions, ServeReport, Stats, Wake, apply_realtime,
    monotonic_ns, ports, resident_kib, set_timer_slack_ns, sleep_until, write_report,
};
use iceoryx2::prelude::*;
use paths::PathPair;
use ssm_core::check::{CheckInputs, CheckWorkspace, InputError, check};
use ssm_shm_types::{HumanState, Reason, RobotState, SafetyCommand};
use status::{status_line, summary};
use std::time::Duration;

/// Whether a termination request (SIGINT/SIGTERM) has arrived.
fn termination_requested(node: &Node<ipc::Service>) -> bool {
    node.wait(Duration::ZERO).is_err()
}

fn clock(r: std::io::Result<u64>) -> Result<u64, DaemonError> {
    r.map_err(DaemonError::Clock)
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
    let mut s = Serving::start(opts)?;
    let mut terminated = termination_requested(&s.node);
    while !terminated && opts.max_checks.is_none_or(|m| s.stats.checks < m) {
        match sleep_until(s.deadline).map_err(DaemonError::Clock)? {
            Wake::Reached => {}
            Wake::Interrupted => {
                terminated = termination_requested(&s.node);
                continue;
            }
        }
        s.tick()?;
        terminated = termination_requested(&s.node);
    }
    s.finish(terminated)
}

/// What the loop holds, set up once before the first tick.
struct Serving<'a> {
    opts: &'a ServeOptions,
    node: Node<ipc::Service>,
    ports: Ports,
    stats: Stats,
    ws: CheckWorkspace,
    robot: Option<RobotState>,
    human: Option<HumanState>,
    paths: PathPair,
    notifier: Notifier,
    period_ns: u64,
    log_every_ns: u64,
    /// The next tick of the grid.
    deadline: u64,
    next_log: u64,
    /// Checks and stops at the last summary.
    logged: (u64, u64),
    last_reason: Reason,
    next_input_warning: u64,
}

impl<'a> Serving<'a> {
    /// The node (dead peers' resources removed), the four ports, the
    /// workspace, the real-time settings, `READY=1`; the first tick one
    /// period from now.
    fn start(opts: &'a ServeOptions) -> Result<Self, DaemonError> {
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
        let ws = CheckWorkspace::new(cfg);
        stats.realtime = apply_realtime(&cfg.realtime);
        stats.period_us = period_ns as f64 / 1000.0;
        stats.rss_kib[0] = resident_kib();
        let mut notifier = Notifier::from_env(clock(monotonic_ns())?);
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
        let deadline = clock(monotonic_ns())?.saturating_add(period_ns);
        Ok(Self {
            opts,
            node,
            ports,
            stats,
            ws,
            robot: None,
            human: None,
            paths: PathPair::default(),
            notifier,
            period_ns,
            log_every_ns,
            deadline,
            next_log: deadline.saturating_add(log_every_ns),
            logged: (0, 0),
            last_reason: Reason::StaleInput,
            next_input_warning: 0,
        })
    }

    /// One check, at the tick just reached.
    fn tick(&mut self) -> Result<(), DaemonError> {
        let t0 = clock(monotonic_ns())?;
        let late = t0.saturating_sub(self.deadline);
        self.stats.jitter.record(late);
        self.read_inputs();
        // The check's time is read after the inputs (timing contract: every
        // sample it uses was stamped at or before it). Read before them, a
        // sample published while this thread was preempted in between
        // would look stamped in the future.
        let t_check = clock(monotonic_ns())?;
        let cmd = self.decide(t_check);
        self.warn_rejections(t0, &cmd);
        let t1 = clock(monotonic_ns())?;
        self.keep_time(t0, late, t1);
        self.log_summary(t1);
        Ok(())
    }

    /// Drain the three subscribers, keeping the newest sample of each (and
    /// the robot's once more if its state names neither path kept).
    fn read_inputs(&mut self) {
        for fresh in [
            self.ports.robot.update(&mut self.robot),
            self.paths.update(&self.ports.path),
            self.ports.human.update(&mut self.human),
        ] {
            if fresh.is_err() {
                self.stats.receive_errors += 1;
            }
        }
        // A state naming a path older than both kept: read before a path
        // switch, the path after the next one (this thread preempted in
        // between while the controller, at rest, re-timed its restart law
        // twice). The newest state names a path read.
        if self.paths.behind(self.robot.as_ref())
            && self.ports.robot.update(&mut self.robot).is_err()
        {
            self.stats.receive_errors += 1;
        }
    }

    /// The check at `t_check` and its one command, sent and counted.
    fn decide(&mut self, t_check: u64) -> SafetyCommand {
        if let Some(r) = &self.robot {
            self.stats
                .input_age
                .record(t_check.saturating_sub(r.stamp_ns));
        }
        let cmd = check(
            &self.opts.model,
            &self.opts.config,
            &mut self.ws,
            &CheckInputs {
                now_ns: t_check,
                robot: self.robot.as_ref(),
                path: self.paths.for_robot(self.robot.as_ref()),
                human: self.human.as_ref(),
            },
        );
        if !self.ports.command.send(cmd) {
            self.stats.send_errors += 1;
        }
        self.stats.count(&cmd);
        if let Some(r) = Reason::from_u32(cmd.reason) {
            self.last_reason = r;
        }
        cmd
    }

    /// Rare rejections are worth a line (at most one per summary
    /// interval); missing/stale inputs show in the summary counts.
    fn warn_rejections(&mut self, t0: u64, cmd: &SafetyCommand) {
        let state_seq = cmd.state_seq;
        if let Some(e) = self.ws.report.input_error
            && !matches!(e, InputError::Missing(_) | InputError::Stale(_))
            && t0 >= self.next_input_warning
        {
            self.next_input_warning = t0.saturating_add(self.log_every_ns);
            tracing::warn!(error = %e, state_seq, "input rejected: stop");
        }
        if self.ws.report.non_finite && t0 >= self.next_input_warning {
            self.next_input_warning = t0.saturating_add(self.log_every_ns);
            tracing::warn!(state_seq, "the check's numbers came out non-finite: stop");
        }
    }

    /// Compute time, the deadline met or missed, the watchdog gate, and the
    /// next tick (ticks that passed are skipped; the grid is kept).
    fn keep_time(&mut self, t0: u64, late: u64, t1: u64) {
        let compute = t1.saturating_sub(t0);
        self.stats.check.record(compute);
        let met = compute.saturating_add(late) <= self.period_ns;
        if !met {
            self.stats.deadline_misses += 1;
        }
        self.stats.sessions = self.ws.sessions;
        self.notifier.on_check(t1, met);
        self.stats.watchdog_pings = self.notifier.pings;
        self.deadline = self.deadline.saturating_add(self.period_ns);
        if t1 >= self.deadline.saturating_add(self.period_ns) {
            // Fell more than a whole period behind: skip the ticks that
            // passed, keep the grid.
            let n = (t1 - self.deadline) / self.period_ns;
            self.deadline = self
                .deadline
                .saturating_add(n.saturating_mul(self.period_ns));
            self.stats.skipped_ticks += n;
            self.stats.deadline_misses += n;
        }
    }

    /// The summary line and `STATUS=` every `log_every`.
    fn log_summary(&mut self, t1: u64) {
        if t1 >= self.next_log {
            self.next_log = self.next_log.saturating_add(self.log_every_ns).max(t1);
            if self.stats.rss_kib[1] == 0 {
                self.stats.rss_kib[1] = resident_kib();
            }
            summary(&self.stats, self.logged, self.last_reason, "ssm serve");
            self.notifier
                .status(&status_line(&self.stats, self.last_reason));
            self.logged = (self.stats.checks, self.stats.stops);
        }
    }

    /// `STOPPING=1`, the last summary, the ports dropped, the report.
    fn finish(mut self, terminated: bool) -> Result<ServeReport, DaemonError> {
        self.stats.rss_kib[2] = resident_kib();
        self.notifier.stopping(&format!(
            "stopping; {}",
            status_line(&self.stats, self.last_reason)
        ));
        summary(
            &self.stats,
            (0, 0),
            self.last_reason,
            if terminated {
                "ssm serve: terminated by signal"
            } else {
                "ssm serve: check limit reached"
            },
        );
        drop(self.ports);
        match &self.opts.report_dir {
            Some(dir) => write_report(dir, &self.stats),
            None => Ok(self.stats.report()),
        }
    }
}
