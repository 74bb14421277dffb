//! `CLOCK_MONOTONIC` in nanoseconds: the clock of every stamp.
#![allow(unsafe_code)] // one libc call on a plain value, see the SAFETY note

/// Nanoseconds of `CLOCK_MONOTONIC` (the same clock as Python's
/// `time.monotonic_ns()` on Linux and the daemon's stamps).
pub fn monotonic_ns() -> std::io::Result<u64> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec owned by this frame.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    if rc != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok((ts.tv_sec as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(ts.tv_nsec as u64))
}
