//! What the daemon measures: preallocated HDR histograms (recorded in ns,
//! reported in µs) and counters, and the final report.

use super::DaemonError;
use hdrhistogram::Histogram;
use serde::Serialize;
use ssm_shm_types::{Action, Reason, SafetyCommand};
use std::path::Path;

/// Largest recordable value, ns (60 s); larger values are clamped.
const MAX_NS: u64 = 60_000_000_000;

/// Buckets per decade of [`Latency::buckets_us`] (log-spaced): what
/// `service.json`'s `check_us_histogram` holds, and how `ssm plot-latency`
/// reads it.
pub const BUCKETS_PER_DECADE: f64 = 40.0;

/// A latency histogram: ns, 3 significant digits, 1 ns … 60 s.
#[derive(Debug, Clone)]
pub struct Latency(Histogram<u64>);

impl Latency {
    /// Empty (all buckets allocated now, none later).
    ///
    /// # Errors
    ///
    /// Never with these constant bounds; typed for safety.
    pub fn new() -> Result<Self, DaemonError> {
        Histogram::new_with_bounds(1, MAX_NS, 3)
            .map(Self)
            .map_err(|_| DaemonError::Setting("histogram bounds"))
    }

    /// Record `ns` (clamped into 1 ns … 60 s; never allocates).
    #[inline]
    pub fn record(&mut self, ns: u64) {
        let _ = self.0.record(ns.clamp(1, MAX_NS));
    }

    /// Number of values.
    pub fn len(&self) -> u64 {
        self.0.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// p50, p99, p99.9, max in µs (zeros when empty).
    pub fn summary(&self) -> Percentiles {
        if self.0.is_empty() {
            return Percentiles::default();
        }
        let us = |ns: u64| ns as f64 / 1000.0;
        Percentiles {
            p50: us(self.0.value_at_quantile(0.5)),
            p99: us(self.0.value_at_quantile(0.99)),
            p999: us(self.0.value_at_quantile(0.999)),
            max: us(self.0.max()),
        }
    }

    /// Buckets `(upper edge µs, count)` of the recorded values (what the
    /// offline `ssm plot-latency` draws from `service.json`).
    pub fn buckets_us(&self) -> Vec<(f64, u64)> {
        // Aggregate the histogram's fine buckets into 40 log-spaced bins
        // per decade, so that the plot shows a distribution, not noise.
        let per_decade = BUCKETS_PER_DECADE;
        let mut out: Vec<(f64, u64)> = Vec::new();
        for v in self.0.iter_recorded() {
            let us = v.value_iterated_to() as f64 / 1000.0;
            let edge = 10f64.powf((us.max(1e-3).log10() * per_decade).ceil() / per_decade);
            match out.last_mut() {
                Some((e, c)) if (*e - edge).abs() <= 1e-9 * edge => *c += v.count_at_value(),
                _ => out.push((edge, v.count_at_value())),
            }
        }
        out
    }
}

/// Percentiles of a latency, µs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest.
    pub max: f64,
}

/// Everything counted while running.
#[derive(Debug, Clone)]
pub struct Stats {
    /// Checks run (= commands built).
    pub checks: u64,
    /// Checks whose compute time plus start lateness exceeded the period,
    /// plus ticks skipped because the loop fell a whole period behind.
    pub deadline_misses: u64,
    /// Ticks skipped (included in `deadline_misses`).
    pub skipped_ticks: u64,
    /// Commands with [`Action::Stop`].
    pub stops: u64,
    /// Commands per [`Reason`], in wire order ([`Reason::ALL`]).
    pub reasons: [u64; Reason::WIRE_SLOTS],
    /// Commands that could not be sent.
    pub send_errors: u64,
    /// Failed receives (any input).
    pub receive_errors: u64,
    /// Compute time of a check: inputs read, check, command sent.
    pub check: Latency,
    /// Age of the robot state at the check (`t0 − stamp`, 0 if stamped
    /// ahead); only checks that had a robot state.
    pub input_age: Latency,
    /// Start of a check after its tick (lateness of the wake-up).
    pub jitter: Latency,
    /// `WATCHDOG=1` sent to systemd.
    pub watchdog_pings: u64,
    /// Publisher restarts seen (controller or tracker came back).
    pub sessions: u64,
    /// Resident memory after setup, at the first summary line and at the
    /// end, KiB (0: unknown).
    pub rss_kib: [u64; 3],
    /// The real-time settings in force.
    pub realtime: super::RealtimeStatus,
    /// The check period, µs (the deadline of every check).
    pub period_us: f64,
}

/// Resident memory of this process, KiB (`VmRSS` of `/proc/self/status`),
/// 0 if unknown.
pub fn resident_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("VmRSS:"))?;
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        })
        .unwrap_or(0)
}

impl Stats {
    /// Empty, histograms allocated.
    ///
    /// # Errors
    ///
    /// As [`Latency::new`].
    pub fn new() -> Result<Self, DaemonError> {
        Ok(Self {
            checks: 0,
            deadline_misses: 0,
            skipped_ticks: 0,
            stops: 0,
            reasons: [0; Reason::WIRE_SLOTS],
            send_errors: 0,
            receive_errors: 0,
            check: Latency::new()?,
            input_age: Latency::new()?,
            jitter: Latency::new()?,
            watchdog_pings: 0,
            sessions: 0,
            rss_kib: [0; 3],
            realtime: super::RealtimeStatus::default(),
            period_us: 0.0,
        })
    }

    /// Count a command.
    #[inline]
    pub fn count(&mut self, cmd: &SafetyCommand) {
        self.checks += 1;
        if cmd.action == Action::Stop as u32 {
            self.stops += 1;
        }
        if let Some(n) = self.reasons.get_mut(cmd.reason as usize) {
            *n += 1;
        }
    }

    /// The report.
    pub fn report(&self) -> ServeReport {
        ServeReport {
            checks: self.checks,
            deadline_misses: self.deadline_misses,
            skipped_ticks: self.skipped_ticks,
            check_us: self.check.summary(),
            input_age_us: self.input_age.summary(),
            jitter_us: self.jitter.summary(),
            stop_commands: self.stops,
            reasons: Reason::ALL
                .iter()
                .map(|r| (r.name().to_owned(), self.reasons[*r as usize]))
                .collect(),
            send_errors: self.send_errors,
            receive_errors: self.receive_errors,
            watchdog_pings: self.watchdog_pings,
            sessions: self.sessions,
            rss_kib_setup: self.rss_kib[0],
            rss_kib_warm: self.rss_kib[1],
            rss_kib_end: self.rss_kib[2],
            realtime: self.realtime.clone(),
            period_us: self.period_us,
            check_us_histogram: self.check.buckets_us(),
        }
    }
}

/// The daemon's final report (`service.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServeReport {
    /// Checks run.
    pub checks: u64,
    /// Late checks and skipped ticks.
    pub deadline_misses: u64,
    /// Ticks skipped.
    pub skipped_ticks: u64,
    /// Compute time per check, µs.
    pub check_us: Percentiles,
    /// Robot state age at the check, µs.
    pub input_age_us: Percentiles,
    /// Lateness of the check's start after its tick, µs.
    pub jitter_us: Percentiles,
    /// Stop commands.
    pub stop_commands: u64,
    /// Commands per reason name (every reason, zeros included).
    pub reasons: std::collections::BTreeMap<String, u64>,
    /// Commands that could not be sent.
    pub send_errors: u64,
    /// Failed receives.
    pub receive_errors: u64,
    /// `WATCHDOG=1` sent to systemd (0 when not started with a watchdog).
    pub watchdog_pings: u64,
    /// Publisher restarts seen (sequence numbers from 1 again, newer stamps).
    pub sessions: u64,
    /// Resident memory after setup, KiB.
    pub rss_kib_setup: u64,
    /// Resident memory at the first summary line (warmed up), KiB.
    pub rss_kib_warm: u64,
    /// Resident memory at the end, KiB.
    pub rss_kib_end: u64,
    /// Real-time settings in force, and what was refused.
    pub realtime: super::RealtimeStatus,
    /// The check period, µs: each check's deadline.
    pub period_us: f64,
    /// The compute-time histogram: `[upper edge µs, count]` per bucket (40
    /// log-spaced buckets per decade, empty ones left out). The daemon
    /// draws no picture: `ssm plot-latency DIR` draws
    /// `DIR/service_latency.png` from it.
    pub check_us_histogram: Vec<(f64, u64)>,
}

/// Write `service.json` into `dir` (the report, with the compute-time
/// histogram; `ssm plot-latency DIR` draws it).
///
/// # Errors
///
/// [`DaemonError::ReportIo`].
pub fn write_report(dir: &Path, stats: &Stats) -> Result<ServeReport, DaemonError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| DaemonError::ReportIo { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let report = stats.report();
    let json_path = dir.join("service.json");
    let text = serde_json::to_string_pretty(&report).map_err(|e| DaemonError::ReportIo {
        path: json_path.display().to_string(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&json_path, text + "\n").map_err(io(&json_path))?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_in_microseconds() {
        let mut h = Latency::new().unwrap();
        for ns in 1..=1000u64 {
            h.record(ns * 1000);
        }
        let s = h.summary();
        assert!((s.p50 - 500.0).abs() < 1.0, "{s:?}");
        assert!((s.max - 1000.0).abs() < 1.0, "{s:?}");
        assert_eq!(Latency::new().unwrap().summary(), Percentiles::default());
    }

    #[test]
    fn report_names_every_reason() {
        let mut st = Stats::new().unwrap();
        st.count(&SafetyCommand {
            action: Action::Stop as u32,
            reason: Reason::StaleInput as u32,
            ..Default::default()
        });
        let r = st.report();
        assert_eq!(r.checks, 1);
        assert_eq!(r.stop_commands, 1);
        assert_eq!(r.reasons["stale_input"], 1);
        assert_eq!(r.reasons.len(), Reason::ALL.len());
        let v = serde_json::to_value(&r).unwrap();
        assert!(v["check_us"]["p999"].is_number());
    }
}
