//! `CLOCK_MONOTONIC` in nanoseconds: the one clock of the contract (every
//! stamp, every law break and `t*`), shared by all processes of the
//! machine. `std::time::Instant` uses the same clock on Linux but does not
//! expose its value. The daemon, the C API and the Python package read it
//! here.
#![allow(unsafe_code)] // one libc call on a plain value, see the SAFETY note

/// Nanoseconds of `CLOCK_MONOTONIC` (`tv_sec·10⁹ + tv_nsec`; the same
/// clock as Python's `time.monotonic_ns()` on Linux).
///
/// # Errors
///
/// The OS error if the clock cannot be read (not on Linux in practice).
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
