//! The systemd notify protocol (`sd_notify(3)`, by the `sd-notify` crate):
//! `READY=1` once every service is open, `WATCHDOG=1` only while checks
//! meet their deadline, `STATUS=…` a one-line summary, `STOPPING=1` on
//! shutdown. Without `NOTIFY_SOCKET` (not started by systemd) every call
//! is a no-op.
//!
//! The watchdog rule ([`WatchdogGate`]): a ping is due every quarter of
//! `WATCHDOG_USEC`, and is sent at the first check after that which
//! finished within its period. A stuck check sends nothing; checks that
//! keep missing their deadline send nothing; either way systemd's
//! `WatchdogSec` runs out and it restarts the service, while the
//! controller has already stopped on its own command watchdog.

use std::time::Duration;

/// When to send `WATCHDOG=1`: pure logic, no I/O.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WatchdogGate {
    interval_ns: u64,
    last_ping_ns: u64,
}

impl WatchdogGate {
    /// Pings due every `interval_ns` (at least 1 ns), counted from `now_ns`.
    pub fn new(interval_ns: u64, now_ns: u64) -> Self {
        Self {
            interval_ns: interval_ns.max(1),
            last_ping_ns: now_ns,
        }
    }

    /// Interval between pings, ns.
    pub fn interval_ns(&self) -> u64 {
        self.interval_ns
    }

    /// A check ended at `now_ns`, within its deadline or not: whether to
    /// ping now (and then the next ping is due an interval later).
    pub fn on_check(&mut self, now_ns: u64, met_deadline: bool) -> bool {
        if met_deadline && now_ns.saturating_sub(self.last_ping_ns) >= self.interval_ns {
            self.last_ping_ns = now_ns;
            true
        } else {
            false
        }
    }
}

/// The daemon's side of the notify protocol.
#[derive(Debug)]
pub struct Notifier {
    gate: Option<WatchdogGate>,
    /// `WATCHDOG=1` sent.
    pub pings: u64,
    /// Notifications that could not be sent (logged once).
    pub errors: u64,
}

impl Notifier {
    /// From the environment systemd sets (`NOTIFY_SOCKET`,
    /// `WATCHDOG_USEC`, `WATCHDOG_PID`); `now_ns` starts the first
    /// watchdog interval.
    pub fn from_env(now_ns: u64) -> Self {
        let gate = sd_notify::watchdog_enabled().map(|d| {
            let quarter = u64::try_from(d.as_nanos() / 4).unwrap_or(u64::MAX);
            WatchdogGate::new(quarter, now_ns)
        });
        Self {
            gate,
            pings: 0,
            errors: 0,
        }
    }

    /// The watchdog interval systemd asked for, if any.
    pub fn watchdog(&self) -> Option<Duration> {
        self.gate
            .map(|g| Duration::from_nanos(g.interval_ns.saturating_mul(4)))
    }

    fn send(&mut self, state: &[sd_notify::NotifyState<'_>]) {
        if let Err(e) = sd_notify::notify(state) {
            if self.errors == 0 {
                tracing::warn!(error = %e, "cannot notify systemd (NOTIFY_SOCKET)");
            }
            self.errors += 1;
        }
    }

    /// `READY=1` with a status line.
    pub fn ready(&mut self, status: &str) {
        self.send(&[
            sd_notify::NotifyState::Ready,
            sd_notify::NotifyState::Status(status),
        ]);
    }

    /// `STATUS=…`.
    pub fn status(&mut self, status: &str) {
        self.send(&[sd_notify::NotifyState::Status(status)]);
    }

    /// `STOPPING=1` with a status line.
    pub fn stopping(&mut self, status: &str) {
        self.send(&[
            sd_notify::NotifyState::Stopping,
            sd_notify::NotifyState::Status(status),
        ]);
    }

    /// A check ended at `now_ns`: ping if the watchdog is on, a ping is
    /// due and the check met its deadline.
    pub fn on_check(&mut self, now_ns: u64, met_deadline: bool) {
        if let Some(g) = &mut self.gate
            && g.on_check(now_ns, met_deadline)
        {
            self.pings += 1;
            self.send(&[sd_notify::NotifyState::Watchdog]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn s_30_pings_only_after_a_met_deadline() {
        let mut g = WatchdogGate::new(100, 0);
        assert!(!g.on_check(50, true), "not due yet");
        assert!(!g.on_check(120, false), "due, but the check was late");
        assert!(g.on_check(130, true));
        assert!(!g.on_check(200, true), "next due at 230");
        assert!(g.on_check(230, true));
    }

    #[test]
    fn checks_that_keep_missing_never_ping() {
        let mut g = WatchdogGate::new(10, 0);
        assert!((1..10_000).all(|t| !g.on_check(t, false)));
        // One check in time resumes the pings.
        assert!(g.on_check(10_000, true));
    }
}
