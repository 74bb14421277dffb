//! Real-time settings of the daemon (`[realtime]` of the service
//! settings): lock memory, SCHED_FIFO priority, CPU affinity.
//!
//! Each is applied once at start, after the ports and histograms exist
//! (so `mlockall(MCL_CURRENT)` covers them). What the OS refuses
//! (no `CAP_IPC_LOCK`/`LimitMEMLOCK`, no `CAP_SYS_NICE`/`LimitRTPRIO`, a
//! CPU that is not there) becomes a warning naming the setting and the
//! remedy; the service runs on without it — a slower wake-up is not a
//! reason to leave the robot without a safety check, and the deadline
//! statistics show the cost.
#![allow(unsafe_code)] // libc calls on plain values, see the SAFETY notes

use serde::Serialize;
use ssm_core::config::RealtimeConfig;

/// What was applied, and what was refused.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct RealtimeStatus {
    /// Memory is locked (`mlockall` succeeded).
    pub memory_locked: bool,
    /// Future mappings are locked too (`MCL_FUTURE`).
    pub future_locked: bool,
    /// The scheduling policy now in force: `"fifo"`, `"rr"`, `"other"`, …
    pub policy: String,
    /// The real-time priority now in force (0 for non-real-time policies).
    pub priority: i32,
    /// CPUs the process may run on now (empty: could not be read).
    pub cpus: Vec<u32>,
    /// One line per setting that could not be applied.
    pub warnings: Vec<String>,
}

fn os_error() -> std::io::Error {
    std::io::Error::last_os_error()
}

/// Lock memory: `MCL_CURRENT | MCL_FUTURE` when the locked-memory limit
/// is unlimited or the process is privileged, else `MCL_CURRENT` only
/// (with `MCL_FUTURE` under a finite limit, a later allocation beyond the
/// limit would fail instead of page).
fn lock_memory(st: &mut RealtimeStatus) {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `lim` is a valid, writable rlimit owned by this frame.
    let unlimited = unsafe { libc::getrlimit(libc::RLIMIT_MEMLOCK, &mut lim) } == 0
        && lim.rlim_cur == libc::RLIM_INFINITY;
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    let flags = if unlimited || root {
        libc::MCL_CURRENT | libc::MCL_FUTURE
    } else {
        libc::MCL_CURRENT
    };
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(flags) } == 0 {
        st.memory_locked = true;
        st.future_locked = flags & libc::MCL_FUTURE != 0;
        if !st.future_locked {
            st.warnings.push(format!(
                "realtime.lock_memory: locked the current memory only (LimitMEMLOCK is {} bytes, \
                 not infinity); memory mapped later may page",
                lim.rlim_cur
            ));
        }
    } else {
        st.warnings.push(format!(
            "realtime.lock_memory: mlockall refused ({}); page faults may delay checks. \
             Grant LimitMEMLOCK=infinity (systemd) or CAP_IPC_LOCK",
            os_error()
        ));
    }
}

fn set_fifo(priority: u8, st: &mut RealtimeStatus) {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: pid 0 = this process; `param` is a valid sched_param.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        st.warnings.push(format!(
            "realtime.fifo_priority: SCHED_FIFO {priority} refused ({}); checks run with the \
             scheduling the service was started with. Grant LimitRTPRIO={priority} or \
             CAP_SYS_NICE (and do not set RestrictRealtime=yes)",
            os_error()
        ));
    }
}

fn set_affinity(cpus: &[u32], st: &mut RealtimeStatus) {
    // SAFETY: cpu_set_t is plain data; all-zero is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for &c in cpus {
        // SAFETY: `c` ≤ MAX_CPU < CPU_SETSIZE (checked by the settings).
        unsafe { libc::CPU_SET(c as usize, &mut set) };
    }
    // SAFETY: pid 0 = this process; `set` is a valid cpu_set_t of that size.
    let rc = unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) };
    if rc != 0 {
        st.warnings.push(format!(
            "realtime.cpu_affinity: {cpus:?} refused ({}); running on any CPU",
            os_error()
        ));
    }
}

fn read_back(st: &mut RealtimeStatus) {
    // SAFETY: pid 0 = this process.
    let policy = unsafe { libc::sched_getscheduler(0) };
    st.policy = match policy {
        libc::SCHED_FIFO => "fifo",
        libc::SCHED_RR => "rr",
        libc::SCHED_OTHER => "other",
        libc::SCHED_BATCH => "batch",
        libc::SCHED_IDLE => "idle",
        _ => "unknown",
    }
    .to_owned();
    let mut param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `param` is a valid, writable sched_param.
    if unsafe { libc::sched_getparam(0, &mut param) } == 0 {
        st.priority = param.sched_priority;
    }
    // SAFETY: as in `set_affinity`.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a valid, writable cpu_set_t of that size.
    if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } == 0
    {
        st.cpus = (0..=ssm_core::config::MAX_CPU)
            // SAFETY: the index is below CPU_SETSIZE.
            .filter(|&c| unsafe { libc::CPU_ISSET(c as usize, &set) })
            .collect();
    }
}

/// Apply `cfg` to this process and report what holds now. Never fails:
/// refusals are in [`RealtimeStatus::warnings`] (and logged).
pub fn apply_realtime(cfg: &RealtimeConfig) -> RealtimeStatus {
    let mut st = RealtimeStatus::default();
    if !cfg.cpu_affinity.is_empty() {
        set_affinity(&cfg.cpu_affinity, &mut st);
    }
    if let Some(p) = cfg.fifo_priority {
        set_fifo(p, &mut st);
    }
    if cfg.lock_memory {
        lock_memory(&mut st);
    }
    read_back(&mut st);
    for w in &st.warnings {
        tracing::warn!("{w}; the service runs on");
    }
    tracing::info!(
        memory_locked = st.memory_locked,
        policy = %st.policy,
        priority = st.priority,
        cpus = ?st.cpus,
        "real-time settings"
    );
    st
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_absent_cpu_is_a_warning_not_a_failure() {
        // CPU 1023 does not exist on the machines this runs on.
        let cfg = RealtimeConfig {
            lock_memory: false,
            fifo_priority: None,
            cpu_affinity: vec![1023],
        };
        let st = apply_realtime(&cfg);
        assert_eq!(st.warnings.len(), 1, "{st:?}");
        assert!(st.warnings[0].contains("realtime.cpu_affinity"), "{st:?}");
        assert!(!st.cpus.is_empty() && !st.cpus.contains(&1023), "{st:?}");
    }

    #[test]
    fn nothing_asked_nothing_changed() {
        let st = apply_realtime(&RealtimeConfig::default());
        assert!(st.warnings.is_empty());
        assert!(!st.memory_locked);
        assert!(!st.policy.is_empty());
    }
}
