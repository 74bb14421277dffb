//! The C API (`include/ssm_client.h`, generated from this file and
//! `src/driver/config.rs` by cbindgen): the [`Driver`] behind an opaque
//! `SsmController*`. The settings are the driver's own [`DriverConfig`]
//! (`#[repr(C)]`), named `SsmConfig` in C (`cbindgen.toml` renames it).
//!
//! ```c
//! SsmController *ctl;
//! if (ssm_controller_open("", NULL, &ctl) != SSM_STATUS_OK) { puts(ssm_last_open_error()); return 2; }
//! ssm_controller_set_task(ctl, waypoints, n_waypoints, dof, 2.0);
//! for (;;) {                                  /* every 1 ms */
//!     SsmSetpoint sp;
//!     if (ssm_controller_tick(ctl, ssm_monotonic_ns(), NULL, NULL, &sp) != SSM_STATUS_OK) break;
//!     /* command sp.q, sp.qd, sp.qdd */
//!     if (sp.finished) break;
//! }
//! ssm_controller_close(ctl);
//! ```
//!
//! Rules: every function returns an [`SsmStatus`] (0 = `SSM_STATUS_OK`)
//! and never aborts: null pointers, misaligned arrays and bad sizes are
//! codes, and a panic inside is caught (`SSM_STATUS_PANIC`; the handle then
//! refuses further calls but `close`). [`ssm_error_message`] names a code;
//! [`ssm_controller_last_error`] tells the handle's last error in detail
//! (a fixed buffer, no allocation), [`ssm_last_open_error`] the calling
//! thread's last failed open. After `open`, no call allocates or blocks.
//! A handle belongs to the thread that opened it (iceoryx2's
//! single-threaded ports): open it in the control thread.
//!
//! Catching a panic needs unwinding: a library built with
//! `panic = "abort"` (the workspace's release profile) aborts instead.
//! None is expected: the driver has no panicking path.
#![allow(unsafe_code)]

use crate::controller::OwnStop;
use crate::driver::{Driver, DriverConfig, DriverError, OpenError, Phase, Setpoint};
use core::ffi::{c_char, c_int};
use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Most joints of a task (`MAX_DOF` of the contract).
pub const SSM_MAX_DOF: u32 = 8;
/// Most waypoints of a task, start pose included.
pub const SSM_MAX_WAYPOINTS: u32 = 16;
/// The message contract's version this library speaks.
pub const SSM_CONTRACT_VERSION: u32 = 3;
// A literal for cbindgen's `#define`; the contract's value, checked.
const _: () = assert!(SSM_CONTRACT_VERSION == ssm_shm_types::CONTRACT_VERSION);
const _: () = assert!(SSM_MAX_DOF as usize == ssm_shm_types::MAX_DOF);

/// `CLOCK_MONOTONIC` in ns (`tv_sec·10⁹ + tv_nsec`), the one clock of the
/// contract; 0 if the clock cannot be read ([`crate::clock::monotonic_ns`]).
pub fn monotonic_ns() -> u64 {
    crate::clock::monotonic_ns().unwrap_or(0)
}

/// The result of every call; 0 is success.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SsmStatus {
    /// Success.
    Ok = 0,
    /// A required pointer is NULL.
    NullPointer = 1,
    /// An argument is malformed: a prefix that is not UTF-8, a misaligned
    /// array, a size that overflows.
    InvalidArgument = 2,
    /// A setting of `SsmConfig` is not finite and positive.
    InvalidConfig = 3,
    /// The ports could not be opened (iceoryx2; see `ssm_last_open_error`).
    Open = 4,
    /// `ssm_controller_tick` before any `ssm_controller_set_task`.
    NoTask = 5,
    /// A task is running: set the next task once `finished`.
    Busy = 6,
    /// A joint count of 0, above `SSM_MAX_DOF`, or not the previous task's.
    Dof = 7,
    /// Fewer than 2 or more than `SSM_MAX_WAYPOINTS` waypoints.
    Waypoints = 8,
    /// A waypoint value is NaN or infinite.
    NotFinite = 9,
    /// The leg duration is not finite and positive.
    LegDuration = 10,
    /// The next task does not start at the setpoint the robot stands at.
    Discontinuous = 11,
    /// The path or law could not be built.
    Path = 12,
    /// `now_ns` went back, or is not `CLOCK_MONOTONIC` in ns.
    Clock = 13,
    /// A measured joint value is NaN or infinite.
    Measurement = 14,
    /// A panic was caught; the handle is unusable (close it).
    Panic = 15,
    /// `SsmConfig::t_wc` is set and is not the service's `t_wc`: the
    /// controller does not start (0 takes the service's).
    WorstCase = 16,
}

/// What the controller is doing (`SsmSetpoint::phase`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SsmPhase {
    /// Following the task's law (also holding its start before it
    /// starts, and resting at its end). Reported as mode 0.
    Following = 0,
    /// Executing a stop. Mode 1.
    Stopping = 1,
    /// At rest after a stop. Mode 2.
    Stopped = 2,
    /// Following a restart law. Mode 0.
    Restarting = 3,
    /// Standing at the task's start until the service first answers.
    /// Mode 0.
    Waiting = 4,
}

/// Why the controller last stopped on its own (`SsmSetpoint::last_own_stop`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SsmOwnStop {
    /// No own stop in the current task.
    None = 0,
    /// No command by the last plan's `t*` (the watchdog).
    Watchdog = 1,
    /// A stop command without a plan.
    NoPlan = 2,
    /// A stop plan for another path id.
    OtherPath = 3,
    /// A stop plan that arrived after its `t*`.
    Late = 4,
    /// A stop plan that cannot be executed (unknown law, NaN, phases that
    /// do not add up).
    BadPlan = 5,
}

/// The setpoint of one tick, and what the controller is doing.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsmSetpoint {
    /// Joint positions, rad (the first `dof`; 0 beyond).
    pub q: [f64; 8],
    /// Joint speeds, rad/s.
    pub qd: [f64; 8],
    /// Joint accelerations, rad/s².
    pub qdd: [f64; 8],
    /// Path coordinate γ ∈ [0, 1].
    pub gamma: f64,
    /// γ̇, 1/s.
    pub gamma_dot: f64,
    /// γ̈, 1/s².
    pub gamma_ddot: f64,
    /// Id of the path message the published state refers to.
    pub path_id: u64,
    /// `seq` of the newest command handled (0: none yet).
    pub command_seq: u64,
    /// Its action (0 continue, 1 stop), if `command_seq > 0`.
    pub last_action: u32,
    /// Its reason (the contract's `Reason`), if `command_seq > 0`.
    pub last_reason: u32,
    /// Joints in use.
    pub dof: u32,
    /// Phase after this tick.
    pub phase: SsmPhase,
    /// Own stops (watchdog and without a usable plan) since open.
    pub own_stops: u32,
    /// Why the last own stop of the current task was taken.
    pub last_own_stop: SsmOwnStop,
    /// A stop (commanded or own) engaged at this tick.
    pub stop_engaged: bool,
    /// The task is done; stays true until a next task is taken.
    pub finished: bool,
}

/// Counters since open (`ssm_controller_stats`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsmStats {
    /// Successful ticks.
    pub ticks: u64,
    /// Robot states sent.
    pub states_published: u64,
    /// Path messages sent.
    pub paths_published: u64,
    /// Commands handled.
    pub commands: u64,
    /// Sends that failed.
    pub publish_failures: u64,
    /// Command reads that failed.
    pub receive_errors: u64,
    /// Round trips measured (state sent → command answering it received).
    pub round_trips: u64,
    /// Stops engaged (commanded and own).
    pub stops: u32,
    /// Own stops: no command by the deadline.
    pub watchdog_stops: u32,
    /// Own stops: a stop command without a usable plan.
    pub unplanned_stops: u32,
    /// Tasks finished.
    pub tasks_finished: u32,
    /// The last finished task's time from its law's start, s (NaN: none).
    pub last_task_time_s: f64,
    /// Round trip p50, µs (NaN: none).
    pub round_trip_p50_us: f64,
    /// Round trip p99, µs.
    pub round_trip_p99_us: f64,
    /// Round trip p99.9, µs.
    pub round_trip_p999_us: f64,
    /// Round trip max, µs.
    pub round_trip_max_us: f64,
}

/// Bytes of a handle's error message, NUL included.
const DETAIL: usize = 320;

/// A controller handle (opaque to C).
pub struct SsmController {
    driver: Driver,
    detail: [u8; DETAIL],
    poisoned: bool,
}

/// Writes formatted text into a fixed buffer, truncating at a character
/// boundary and keeping a closing NUL.
struct Fixed<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl core::fmt::Write for Fixed<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = self.buf.len().saturating_sub(1 + self.len);
        let mut n = s.len().min(room);
        while n > 0 && !s.is_char_boundary(n) {
            n -= 1;
        }
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

fn write_fixed(buf: &mut [u8], args: core::fmt::Arguments<'_>) {
    let mut w = Fixed { buf, len: 0 };
    let _ = core::fmt::write(&mut w, args);
    let len = w.len;
    if let Some(b) = buf.get_mut(len) {
        *b = 0;
    }
}

/// The C form of a tick's setpoint.
fn setpoint_of(sp: &Setpoint) -> SsmSetpoint {
    let (command_seq, last_action, last_reason) = sp
        .last_command
        .map_or((0, 0, 0), |c| (c.seq, c.action, c.reason));
    SsmSetpoint {
        q: sp.q,
        qd: sp.qd,
        qdd: sp.qdd,
        gamma: sp.gamma,
        gamma_dot: sp.gamma_dot,
        gamma_ddot: sp.gamma_ddot,
        path_id: sp.path_id,
        command_seq,
        last_action,
        last_reason,
        dof: sp.dof as u32,
        phase: match sp.phase {
            Phase::Following => SsmPhase::Following,
            Phase::Stopping => SsmPhase::Stopping,
            Phase::Stopped => SsmPhase::Stopped,
            Phase::Restarting => SsmPhase::Restarting,
            Phase::Waiting => SsmPhase::Waiting,
        },
        own_stops: sp.own_stops,
        last_own_stop: match sp.last_own_stop {
            None => SsmOwnStop::None,
            Some(OwnStop::Watchdog) => SsmOwnStop::Watchdog,
            Some(OwnStop::NoPlan(_)) => SsmOwnStop::NoPlan,
            Some(OwnStop::OtherPath) => SsmOwnStop::OtherPath,
            Some(OwnStop::Late) => SsmOwnStop::Late,
            Some(OwnStop::BadPlan) => SsmOwnStop::BadPlan,
        },
        stop_engaged: sp.stop_engaged,
        finished: sp.finished,
    }
}

fn status_of(e: &DriverError) -> SsmStatus {
    match e {
        DriverError::Config { .. } => SsmStatus::InvalidConfig,
        DriverError::NoTask => SsmStatus::NoTask,
        DriverError::Busy => SsmStatus::Busy,
        DriverError::Dof { .. } => SsmStatus::Dof,
        DriverError::Waypoints { .. } => SsmStatus::Waypoints,
        DriverError::NotFinite { .. } => SsmStatus::NotFinite,
        DriverError::LegDuration(_) => SsmStatus::LegDuration,
        DriverError::Discontinuous { .. } => SsmStatus::Discontinuous,
        DriverError::Path(_) => SsmStatus::Path,
        DriverError::ClockBack { .. } | DriverError::Clock { .. } => SsmStatus::Clock,
        DriverError::Measurement { .. } => SsmStatus::Measurement,
        DriverError::WorstCase { .. } => SsmStatus::WorstCase,
    }
}

thread_local! {
    static OPEN_ERROR: RefCell<[u8; 1024]> = const { RefCell::new([0; 1024]) };
}

fn set_open_error(args: core::fmt::Arguments<'_>) {
    OPEN_ERROR.with(|b| {
        if let Ok(mut b) = b.try_borrow_mut() {
            write_fixed(&mut b[..], args);
        }
    });
}

/// A pointer that can be read or written as a `T`: not NULL, aligned.
fn usable<T>(p: *const T) -> Result<(), SsmStatus> {
    if p.is_null() {
        Err(SsmStatus::NullPointer)
    } else if !p.is_aligned() {
        Err(SsmStatus::InvalidArgument)
    } else {
        Ok(())
    }
}

/// Run `f` on the handle behind `ctl`, catching a panic; an error's detail
/// goes into the handle's buffer.
fn with_handle(
    ctl: *mut SsmController,
    f: impl FnOnce(&mut SsmController) -> Result<(), (SsmStatus, Option<DriverError>)>,
) -> SsmStatus {
    if let Err(s) = usable(ctl.cast_const()) {
        return s;
    }
    // SAFETY: a non-null, aligned pointer the caller got from
    // `ssm_controller_open` and has not closed (the API's contract), used
    // by one thread at a time.
    let h = unsafe { &mut *ctl };
    if h.poisoned {
        return SsmStatus::Panic;
    }
    match catch_unwind(AssertUnwindSafe(|| f(h))) {
        Ok(Ok(())) => SsmStatus::Ok,
        Ok(Err((status, detail))) => {
            match detail {
                Some(e) => write_fixed(&mut h.detail, format_args!("{e}")),
                None => write_fixed(
                    &mut h.detail,
                    format_args!("{}", message(status).to_str().unwrap_or("")),
                ),
            }
            status
        }
        Err(_) => {
            h.poisoned = true;
            write_fixed(
                &mut h.detail,
                format_args!("a panic was caught in the ssm client; close the handle"),
            );
            SsmStatus::Panic
        }
    }
}

fn message(status: SsmStatus) -> &'static core::ffi::CStr {
    match status {
        SsmStatus::Ok => c"ok",
        SsmStatus::NullPointer => c"a required pointer is NULL",
        SsmStatus::InvalidArgument => {
            c"an argument is malformed (prefix not UTF-8, misaligned array, size overflow)"
        }
        SsmStatus::InvalidConfig => c"a setting is not finite and positive",
        SsmStatus::Open => c"the ports to the safety service could not be opened",
        SsmStatus::NoTask => c"no task: call ssm_controller_set_task first",
        SsmStatus::Busy => c"a task is running: set the next one once the setpoint says finished",
        SsmStatus::Dof => c"joint count 0, above SSM_MAX_DOF, or not the previous task's",
        SsmStatus::Waypoints => c"give 2 to SSM_MAX_WAYPOINTS waypoints (start pose first)",
        SsmStatus::NotFinite => c"a waypoint value is NaN or infinite",
        SsmStatus::LegDuration => c"the leg duration must be finite and > 0",
        SsmStatus::Discontinuous => c"the next task must start at the current setpoint",
        SsmStatus::Path => c"the task's path or timing law could not be built",
        SsmStatus::Clock => c"now_ns went back or is not CLOCK_MONOTONIC in ns",
        SsmStatus::Measurement => c"a measured joint value is NaN or infinite",
        SsmStatus::Panic => c"a panic was caught; close the handle",
        SsmStatus::WorstCase => {
            c"SsmConfig.t_wc is not the service's t_wc: set it to 0 (take the service's) or to the service's stop_time.worst_case"
        }
    }
}

/// The name of a status code (a static string; "unknown status" for a
/// value that is none).
#[unsafe(no_mangle)]
pub extern "C" fn ssm_error_message(code: c_int) -> *const c_char {
    const ALL: [SsmStatus; 17] = [
        SsmStatus::Ok,
        SsmStatus::NullPointer,
        SsmStatus::InvalidArgument,
        SsmStatus::InvalidConfig,
        SsmStatus::Open,
        SsmStatus::NoTask,
        SsmStatus::Busy,
        SsmStatus::Dof,
        SsmStatus::Waypoints,
        SsmStatus::NotFinite,
        SsmStatus::LegDuration,
        SsmStatus::Discontinuous,
        SsmStatus::Path,
        SsmStatus::Clock,
        SsmStatus::Measurement,
        SsmStatus::Panic,
        SsmStatus::WorstCase,
    ];
    usize::try_from(code)
        .ok()
        .and_then(|i| ALL.get(i))
        .map_or(c"unknown status".as_ptr(), |s| message(*s).as_ptr())
}

/// `CLOCK_MONOTONIC` in ns, the `now_ns` that `ssm_controller_tick` takes.
#[unsafe(no_mangle)]
pub extern "C" fn ssm_monotonic_ns() -> u64 {
    monotonic_ns()
}

/// Fill `out` with the default settings (those of `config/service.toml`).
///
/// # Safety
///
/// `out` is NULL or points to an `SsmConfig`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_config_default(out: *mut DriverConfig) -> SsmStatus {
    if let Err(s) = usable(out.cast_const()) {
        return s;
    }
    // SAFETY: checked non-null and aligned; the caller's SsmConfig.
    unsafe { out.write(DriverConfig::default()) };
    SsmStatus::Ok
}

/// Open the controller's ports under `prefix` (the `--prefix` of `ssm
/// serve`, "" for none) with `config` (NULL: the defaults) and write the
/// handle to `*out` (NULL on failure). The only call that allocates. On
/// failure `ssm_last_open_error()` tells why.
///
/// # Safety
///
/// `prefix` is NULL or a NUL-terminated string; `config` is NULL or points
/// to an `SsmConfig`; `out` is NULL or points to a writable pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_controller_open(
    prefix: *const c_char,
    config: *const DriverConfig,
    out: *mut *mut SsmController,
) -> SsmStatus {
    let r = catch_unwind(AssertUnwindSafe(|| {
        if let Err(s) = usable(out.cast_const()) {
            set_open_error(format_args!("out is NULL or misaligned"));
            return s;
        }
        // SAFETY: checked non-null and aligned.
        unsafe { out.write(core::ptr::null_mut()) };
        if prefix.is_null() {
            set_open_error(format_args!("prefix is NULL (pass \"\" for no prefix)"));
            return SsmStatus::NullPointer;
        }
        // SAFETY: a NUL-terminated string (the caller's contract).
        let Ok(prefix) = unsafe { core::ffi::CStr::from_ptr(prefix) }.to_str() else {
            set_open_error(format_args!("prefix is not UTF-8"));
            return SsmStatus::InvalidArgument;
        };
        let cfg = if config.is_null() {
            DriverConfig::default()
        } else if !config.is_aligned() {
            set_open_error(format_args!("config is misaligned"));
            return SsmStatus::InvalidArgument;
        } else {
            // SAFETY: checked non-null and aligned; the caller's SsmConfig.
            unsafe { config.read() }
        };
        match Driver::open(prefix, cfg) {
            Ok(driver) => {
                let h = Box::new(SsmController {
                    driver,
                    detail: [0; DETAIL],
                    poisoned: false,
                });
                set_open_error(format_args!(""));
                // SAFETY: checked above.
                unsafe { out.write(Box::into_raw(h)) };
                SsmStatus::Ok
            }
            Err(e) => {
                set_open_error(format_args!("{e}"));
                match e {
                    OpenError::Config(_) => SsmStatus::InvalidConfig,
                    _ => SsmStatus::Open,
                }
            }
        }
    }));
    r.unwrap_or_else(|_| {
        set_open_error(format_args!("a panic was caught while opening"));
        SsmStatus::Panic
    })
}

/// Why the calling thread's last `ssm_controller_open` failed ("" after a
/// success). Valid until the thread's next open.
#[unsafe(no_mangle)]
pub extern "C" fn ssm_last_open_error() -> *const c_char {
    OPEN_ERROR.with(|b| b.as_ptr().cast::<c_char>().cast_const())
}

/// Set the task: `n_waypoints` rows of `dof` joint positions (rad), row by
/// row, the start pose first; `leg_duration` s per leg. The first task may
/// start anywhere; a next one is taken once the setpoint says `finished`,
/// must have the same `dof` and start at the current setpoint (1e-6 rad),
/// and starts 0.2 s (`start_delay`) after the next tick. Copies the
/// waypoints; allocates nothing.
///
/// # Safety
///
/// `ctl` is NULL or an open handle; `waypoints` is NULL or points to
/// `n_waypoints · dof` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_controller_set_task(
    ctl: *mut SsmController,
    waypoints: *const f64,
    n_waypoints: usize,
    dof: u32,
    leg_duration: f64,
) -> SsmStatus {
    with_handle(ctl, |h| {
        usable(waypoints).map_err(|s| (s, None))?;
        if n_waypoints > SSM_MAX_WAYPOINTS as usize || dof > SSM_MAX_DOF || dof == 0 {
            // Checked by the driver with the right message; no slice of a
            // size the caller did not mean.
            let dof = dof as usize;
            let e = if dof == 0 || dof > SSM_MAX_DOF as usize {
                DriverError::Dof {
                    found: dof,
                    expected: h.driver.dof(),
                }
            } else {
                DriverError::Waypoints {
                    values: n_waypoints.saturating_mul(dof),
                    dof,
                }
            };
            return Err((status_of(&e), Some(e)));
        }
        let len = n_waypoints * dof as usize;
        // SAFETY: non-null, aligned, `len` doubles (the caller's contract),
        // len ≤ 128.
        let w = unsafe { core::slice::from_raw_parts(waypoints, len) };
        h.driver
            .set_task(w, dof as usize, leg_duration)
            .map_err(|e| (status_of(&e), Some(e)))
    })
}

/// One 1 kHz tick at `now_ns` (`ssm_monotonic_ns()`; never before the
/// previous tick's): read the newest command, step the state machine,
/// publish the path (when due) and the robot state, and write the setpoint
/// to execute to `*out`. `q_measured` / `qd_measured` are the robot's
/// measured joint positions / speeds (`dof` doubles each), or NULL to
/// report the setpoint's. Non-blocking, allocation-free.
///
/// On any status but `SSM_STATUS_OK` nothing advanced, nothing was
/// published and `*out` is untouched: command the robot's own safe stop.
///
/// # Safety
///
/// `ctl` is NULL or an open handle; `q_measured` and `qd_measured` are
/// NULL or point to `dof` doubles; `out` is NULL or points to an
/// `SsmSetpoint`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_controller_tick(
    ctl: *mut SsmController,
    now_ns: u64,
    q_measured: *const f64,
    qd_measured: *const f64,
    out: *mut SsmSetpoint,
) -> SsmStatus {
    with_handle(ctl, |h| {
        usable(out.cast_const()).map_err(|s| (s, None))?;
        let dof = h.driver.dof();
        let measured = |p: *const f64| -> Result<Option<&[f64]>, (SsmStatus, Option<DriverError>)> {
            if p.is_null() {
                return Ok(None);
            }
            if !p.is_aligned() {
                return Err((SsmStatus::InvalidArgument, None));
            }
            // SAFETY: non-null, aligned, `dof` doubles (the caller's
            // contract); dof ≤ 8.
            Ok(Some(unsafe { core::slice::from_raw_parts(p, dof) }))
        };
        let (q, qd) = (measured(q_measured)?, measured(qd_measured)?);
        let sp = h
            .driver
            .tick(now_ns, q, qd)
            .map_err(|e| (status_of(&e), Some(e)))?;
        let c = setpoint_of(&sp);
        // SAFETY: checked non-null and aligned; the caller's SsmSetpoint.
        unsafe { out.write(c) };
        Ok(())
    })
}

/// Write the counters since open, with the round-trip percentiles, to
/// `*out`. Allocation-free.
///
/// # Safety
///
/// `ctl` is NULL or an open handle; `out` is NULL or points to an
/// `SsmStats`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_controller_stats(
    ctl: *mut SsmController,
    out: *mut SsmStats,
) -> SsmStatus {
    with_handle(ctl, |h| {
        usable(out.cast_const()).map_err(|s| (s, None))?;
        let s = h.driver.stats();
        let c = SsmStats {
            ticks: s.ticks,
            states_published: s.states_published,
            paths_published: s.paths_published,
            commands: s.commands,
            publish_failures: s.publish_failures,
            receive_errors: s.receive_errors,
            round_trips: s.round_trips,
            stops: s.stops,
            watchdog_stops: s.watchdog_stops,
            unplanned_stops: s.unplanned_stops,
            tasks_finished: s.tasks_finished,
            last_task_time_s: s.last_task_time_s,
            round_trip_p50_us: s.round_trip_us[0],
            round_trip_p99_us: s.round_trip_us[1],
            round_trip_p999_us: s.round_trip_us[2],
            round_trip_max_us: s.round_trip_us[3],
        };
        // SAFETY: checked non-null and aligned; the caller's SsmStats.
        unsafe { out.write(c) };
        Ok(())
    })
}

/// The handle's last error in detail (a NUL-terminated string in the
/// handle, valid until its next failing call or close; "" if none). For a
/// NULL handle, a static string saying so.
///
/// # Safety
///
/// `ctl` is NULL or an open handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_controller_last_error(ctl: *const SsmController) -> *const c_char {
    if usable(ctl).is_err() {
        return c"the handle is NULL or misaligned".as_ptr();
    }
    // SAFETY: an open handle (the caller's contract).
    unsafe { (*ctl).detail.as_ptr().cast::<c_char>() }
}

/// Close the handle (its ports go; the service then sees no states and
/// stops the robot with stale input). NULL is a no-op. Allocation is
/// freed here.
///
/// # Safety
///
/// `ctl` is NULL or an open handle, not used after.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ssm_controller_close(ctl: *mut SsmController) {
    if usable(ctl.cast_const()).is_err() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: from Box::into_raw in ssm_controller_open, not closed
        // before (the caller's contract).
        drop(unsafe { Box::from_raw(ctl) });
    }));
}
