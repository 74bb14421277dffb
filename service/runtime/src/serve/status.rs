//! The daemon's summary line and systemd `STATUS=` line.

use crate::{Stats, resident_kib};
use ssm_shm_types::Reason;

/// The `STATUS=` line for systemd (`systemctl status ssm`).
pub(super) fn status_line(stats: &Stats, last: Reason) -> String {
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
pub(super) fn summary(stats: &Stats, since: (u64, u64), last: Reason, what: &'static str) {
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
