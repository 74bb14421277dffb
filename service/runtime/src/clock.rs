//! The monotonic clock in nanoseconds, and sleeping until an absolute
//! instant of it (`clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`).
//!
//! Stamps in the messages are `CLOCK_MONOTONIC` nanoseconds, shared by all
//! processes of the machine (read by [`ssm_client::clock`], which the C
//! API and the Python package use too).
#![allow(unsafe_code)] // libc calls on plain values, see the SAFETY notes

pub use ssm_client::clock::monotonic_ns;

/// Set this thread's timer slack to `ns` (Linux `PR_SET_TIMERSLACK`):
/// the kernel may otherwise delay a timed wake-up by up to 50 µs to batch
/// it with others, which shows up as start jitter of every check.
///
/// # Errors
///
/// The OS error if the kernel refuses.
pub fn set_timer_slack_ns(ns: u64) -> std::io::Result<()> {
    // SAFETY: PR_SET_TIMERSLACK takes a plain integer argument.
    let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0) };
    if rc != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

/// How a [`sleep_until`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// The instant was reached.
    Reached,
    /// A signal handler ran first (check for a termination request, then
    /// sleep again).
    Interrupted,
}

/// Sleep until `deadline_ns` of `CLOCK_MONOTONIC` (returns at once if it
/// has passed). Absolute deadlines do not drift: a late wake-up does not
/// shift the following ones.
///
/// # Errors
///
/// The OS error for anything but an interruption by a signal.
pub fn sleep_until(deadline_ns: u64) -> std::io::Result<Wake> {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: `ts` is a valid timespec; the remainder pointer may be null
    // with TIMER_ABSTIME.
    let rc = unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
    match rc {
        0 => Ok(Wake::Reached),
        libc::EINTR => Ok(Wake::Interrupted),
        e => Err(std::io::Error::from_raw_os_error(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sleeps_until_an_absolute_instant() {
        let t0 = monotonic_ns().unwrap();
        assert_eq!(sleep_until(t0 + 2_000_000).unwrap(), Wake::Reached);
        let t1 = monotonic_ns().unwrap();
        assert!(t1 >= t0 + 2_000_000, "{t0} {t1}");
        // A passed deadline returns at once.
        assert_eq!(sleep_until(t0).unwrap(), Wake::Reached);
    }
}
