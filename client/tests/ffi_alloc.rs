//! The C API after open: no allocation in `set_task`, `tick`, `stats` and
//! the error paths (a counting global allocator, counting only inside the
//! window on the calling thread), over a whole cycle against an in-process
//! stand-in for the service (start-up, a commanded stop executed exactly,
//! rest, restart, finish, a next task, finish); and the error codes and
//! messages. No `ssm serve` needed: the ports are created on their own,
//! under a prefix of this process.
#![allow(unsafe_code, clippy::unwrap_used, clippy::panic)] // test code

use ssm_client::DriverConfig;
use ssm_client::ffi::*;
use ssm_client::ports::{Input, Output};
use ssm_shm_types::services::{self, MAX_PUBLISHERS, service_name};
use ssm_shm_types::{
    Action, CONTRACT_VERSION, PathMessage, RobotMode, RobotState, SafetyCommand, StopPlan,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicU32, Ordering};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
    static OUTSTANDING: Cell<i64> = const { Cell::new(0) };
}

fn counting() -> bool {
    COUNTING.try_with(Cell::get).unwrap_or(false)
}

fn note(size: usize) {
    if counting() {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        let _ = LARGEST.try_with(|n| n.set(n.get().max(size)));
        let _ = OUTSTANDING.try_with(|n| n.set(n.get() + size as i64));
    }
}

fn freed(size: usize) {
    if counting() {
        let _ = OUTSTANDING.try_with(|n| n.set(n.get() - size as i64));
    }
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        freed(layout.size());
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        freed(layout.size());
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// What a window of calls allocated on this thread.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Window {
    /// Allocations.
    allocations: u64,
    /// The largest, bytes.
    largest: usize,
    /// Bytes allocated and not freed by the end of the window.
    outstanding: i64,
}

impl core::ops::AddAssign for Window {
    fn add_assign(&mut self, o: Self) {
        self.allocations += o.allocations;
        self.largest = self.largest.max(o.largest);
        self.outstanding += o.outstanding;
    }
}

/// `f`, and what it allocated on this thread.
fn counted<R>(f: impl FnOnce() -> R) -> (R, Window) {
    let before = (ALLOCATIONS.with(Cell::get), OUTSTANDING.with(Cell::get));
    LARGEST.with(|l| l.set(0));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    let w = Window {
        allocations: ALLOCATIONS.with(Cell::get) - before.0,
        largest: LARGEST.with(Cell::get),
        outstanding: OUTSTANDING.with(Cell::get) - before.1,
    };
    (r, w)
}

/// What iceoryx2 0.10 allocates per sample sent: `Publisher::loan_uninit`
/// (under `send_copy`) puts the loaned sample's shared state in an `Rc`
/// (`arc_sync_policy::single_threaded`, 48 B), freed when the sample is
/// sent. Nothing else may allocate: per send exactly one block this
/// small, none left over.
fn only_the_send_blocks(w: Window, sends: u64) {
    assert_eq!(
        w.allocations, sends,
        "allocations other than iceoryx2's one block per sample sent: {w:?}, {sends} sends"
    );
    assert!(w.largest <= 64, "{w:?}");
    assert_eq!(w.outstanding, 0, "memory kept: {w:?}");
}

static N: AtomicU32 = AtomicU32::new(0);

fn unique_prefix(tag: &str) -> String {
    format!(
        "ffi_{tag}_{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

fn open(prefix: &str, cfg: Option<DriverConfig>) -> *mut SsmController {
    let p = CString::new(prefix).unwrap();
    let mut ctl = null_mut();
    let cfg_ptr = cfg.as_ref().map_or(null(), |c| c as *const DriverConfig);
    let s = unsafe { ssm_controller_open(p.as_ptr(), cfg_ptr, &mut ctl) };
    assert_eq!(s, SsmStatus::Ok, "{}", unsafe {
        CStr::from_ptr(ssm_last_open_error()).to_string_lossy()
    });
    assert!(!ctl.is_null());
    ctl
}

fn last_error(ctl: *mut SsmController) -> String {
    unsafe { CStr::from_ptr(ssm_controller_last_error(ctl)) }
        .to_string_lossy()
        .into_owned()
}

fn blank() -> SsmSetpoint {
    SsmSetpoint {
        q: [0.0; 8],
        qd: [0.0; 8],
        qdd: [0.0; 8],
        gamma: 0.0,
        gamma_dot: 0.0,
        gamma_ddot: 0.0,
        path_id: 0,
        command_seq: 0,
        last_action: 0,
        last_reason: 0,
        dof: 0,
        phase: SsmPhase::Following,
        own_stops: 0,
        last_own_stop: SsmOwnStop::None,
        stop_engaged: false,
        finished: false,
    }
}

fn blank_stats() -> SsmStats {
    SsmStats {
        ticks: 0,
        states_published: 0,
        paths_published: 0,
        commands: 0,
        publish_failures: 0,
        receive_errors: 0,
        round_trips: 0,
        stops: 0,
        watchdog_stops: 0,
        unplanned_stops: 0,
        tasks_finished: 0,
        last_task_time_s: 0.0,
        round_trip_p50_us: 0.0,
        round_trip_p99_us: 0.0,
        round_trip_p999_us: 0.0,
        round_trip_max_us: 0.0,
    }
}

/// Two joints, out and back.
const TASK: [f64; 6] = [0.0, 0.0, 0.4, -0.3, 0.1, 0.2];

#[test]
fn s_15_waits_without_a_service_and_allocates_nothing() {
    let ctl = open(&unique_prefix("alone"), None);
    let mut sp = blank();
    let mut st = blank_stats();
    let (statuses, n) = counted(|| {
        let mut bad = 0u32;
        if unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 3, 2, 0.5) } != SsmStatus::Ok {
            bad += 1;
        }
        for _ in 0..5000 {
            let now = ssm_monotonic_ns();
            if unsafe { ssm_controller_tick(ctl, now, null(), null(), &mut sp) } != SsmStatus::Ok
                || sp.phase != SsmPhase::Waiting
            {
                bad += 1;
            }
        }
        if unsafe { ssm_controller_stats(ctl, &mut st) } != SsmStatus::Ok {
            bad += 1;
        }
        bad
    });
    assert_eq!(statuses, 0, "{}", last_error(ctl));
    only_the_send_blocks(n, st.states_published + st.paths_published);
    assert_eq!(st.ticks, 5000);
    assert_eq!(st.states_published, 5000, "{st:?}");
    assert!(st.paths_published >= 1);
    // Standing at the start, at rest.
    assert_eq!((sp.q[0], sp.q[1], sp.qd[0], sp.gamma), (0.0, 0.0, 0.0, 0.0));
    unsafe { ssm_controller_close(ctl) };
}

/// The service's side, in this process: answers the newest state every
/// 5 ticks, commands one stop mid-task, checks the stop is executed as
/// planned.
struct FakeService {
    _node: iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
    state: Input<RobotState>,
    path: Input<PathMessage>,
    command: Output<SafetyCommand>,
    latest_state: Option<RobotState>,
    paths: Vec<PathMessage>,
    seq: u64,
    stop: Option<(u64, StopPlan)>,
    stopping_states: u32,
}

impl FakeService {
    fn open(prefix: &str) -> Self {
        use iceoryx2::prelude::*;
        let node = NodeBuilder::new()
            .name(&NodeName::new("fake_service").unwrap())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let name = |b| service_name(prefix, b);
        Self {
            state: Input::open(&node, &name(services::ROBOT_STATE), MAX_PUBLISHERS).unwrap(),
            path: Input::open(&node, &name(services::PATH), MAX_PUBLISHERS).unwrap(),
            command: Output::open(&node, &name(services::COMMAND), MAX_PUBLISHERS).unwrap(),
            _node: node,
            latest_state: None,
            paths: Vec::new(),
            seq: 0,
            stop: None,
            stopping_states: 0,
        }
    }

    /// One check at `now_ns`; `stop_at`: command a stop once following at
    /// this γ (once).
    fn check(&mut self, now_ns: u64, stop_at: f64) {
        self.state.update(&mut self.latest_state).unwrap();
        let mut p = None;
        self.path.update(&mut p).unwrap();
        if let Some(p) = p
            && self.paths.last().is_none_or(|l| l.id != p.id)
        {
            self.paths.push(p);
        }
        let Some(s) = self.latest_state else { return };
        let Some(path) = self.paths.iter().rev().find(|p| p.id == s.path_id) else {
            panic!("state on path {} never published", s.path_id);
        };
        let t_s = s.stamp_ns as f64 * 1e-9;
        if s.mode == RobotMode::Stopping as u32
            && let Some((id, plan)) = self.stop
            && id == s.path_id
        {
            // Executed exactly as planned.
            let e = plan.eval(t_s);
            assert!((s.gamma - e.gamma).abs() < 1e-9, "{s:?} vs {plan:?}");
            self.stopping_states += 1;
        }
        let t_star = now_ns as f64 * 1e-9 + 0.05;
        let e = path.timing.eval(t_star);
        let plan = StopPlan::new(t_star, e.gamma, e.gamma_dot, e.gamma_ddot, 0.1);
        let stop = self.stop.is_none()
            && s.mode == RobotMode::Following as u32
            && s.gamma >= stop_at
            && s.gamma_dot > 0.0;
        if stop {
            self.stop = Some((s.path_id, plan));
        }
        self.seq += 1;
        let cmd = SafetyCommand {
            version: CONTRACT_VERSION,
            action: if stop {
                Action::Stop as u32
            } else {
                Action::Continue as u32
            },
            reason: if stop { 1 } else { 0 },
            plan_valid: 1,
            seq: self.seq,
            stamp_ns: now_ns,
            state_seq: s.seq,
            path_id: s.path_id,
            plan,
            t_wc: 0.5,
            ..Default::default()
        };
        assert!(self.command.send(cmd));
    }
}

#[test]
fn a_whole_cycle_against_a_service_allocates_nothing() {
    let prefix = unique_prefix("cycle");
    let mut fake = FakeService::open(&prefix);
    let mut cfg = unsafe {
        let mut c = std::mem::zeroed();
        assert_eq!(ssm_config_default(&mut c), SsmStatus::Ok);
        c
    };
    cfg.restart_ramp = 0.25;
    cfg.start_delay = 0.05;
    let ctl = open(&prefix, Some(cfg));
    assert_eq!(
        unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 3, 2, 0.3) },
        SsmStatus::Ok
    );
    let back = [0.1, 0.2, 0.4, -0.3, 0.0, 0.0];
    let mut sp = blank();
    let mut window = Window::default();
    let mut sent_before = 0;
    let mut phases = Vec::with_capacity(16);
    let mut finished = 0;
    let mut busy_checked = false;
    for tick in 0..8000u64 {
        // The first ticks connect the peers (iceoryx2 sets up a connection
        // when a peer first appears): not counted.
        let warm = tick >= 50;
        let (s, n) = counted(|| {
            let now = ssm_monotonic_ns();
            let s = unsafe { ssm_controller_tick(ctl, now, null(), null(), &mut sp) };
            if s == SsmStatus::Ok && sp.finished && finished == 0 {
                // The next task: back from where the robot stands.
                let r = unsafe { ssm_controller_set_task(ctl, back.as_ptr(), 3, 2, 0.3) };
                (s, r)
            } else if s == SsmStatus::Ok
                && !sp.finished
                && sp.phase == SsmPhase::Following
                && sp.gamma > 0.1
            {
                // A task is running: no other is taken.
                let r = unsafe { ssm_controller_set_task(ctl, back.as_ptr(), 3, 2, 0.3) };
                (
                    s,
                    if r == SsmStatus::Busy {
                        SsmStatus::Ok
                    } else {
                        SsmStatus::Panic
                    },
                )
            } else {
                (s, SsmStatus::Ok)
            }
        });
        if warm {
            window += n;
        } else {
            let mut st = blank_stats();
            unsafe { ssm_controller_stats(ctl, &mut st) };
            sent_before = st.states_published + st.paths_published;
        }
        assert_eq!(
            s,
            (SsmStatus::Ok, SsmStatus::Ok),
            "{}: {sp:?}",
            last_error(ctl)
        );
        if !sp.finished && sp.phase == SsmPhase::Following && sp.gamma > 0.1 {
            busy_checked = true;
        }
        if sp.finished && finished == 0 {
            finished = 1;
        } else if sp.finished && finished == 1 && sp.path_id > 3 {
            finished = 2;
            break;
        }
        if phases.last() != Some(&sp.phase) {
            phases.push(sp.phase);
        }
        if tick % 5 == 4 {
            fake.check(ssm_monotonic_ns(), 0.3);
        }
        std::thread::sleep(std::time::Duration::from_micros(900));
    }
    let mut st = blank_stats();
    let (_, n) = counted(|| unsafe { ssm_controller_stats(ctl, &mut st) });
    window += n;
    assert_eq!(finished, 2, "{phases:?} {st:?}");
    assert!(busy_checked);
    use SsmPhase::*;
    // (At rest may last less than a tick: a continue for the restart law
    // can arrive at the next tick.)
    for p in [Waiting, Following, Stopping, Restarting] {
        assert!(phases.contains(&p), "{p:?} never seen: {phases:?}");
    }
    assert_eq!(st.tasks_finished, 2, "{st:?}");
    assert!(st.stops >= 1 && fake.stopping_states > 0, "{st:?}");
    assert_eq!(st.unplanned_stops, 0, "{st:?}");
    assert!(st.round_trips > 0 && st.round_trip_p50_us > 0.0, "{st:?}");
    only_the_send_blocks(
        window,
        st.states_published + st.paths_published - sent_before,
    );
    unsafe { ssm_controller_close(ctl) };
}

fn status_text(code: i32) -> String {
    unsafe { CStr::from_ptr(ssm_error_message(code)) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn s_31_driver_refuses_other_clocks_never_aborts() {
    // Open.
    let mut ctl = null_mut();
    let p = CString::new(unique_prefix("errors")).unwrap();
    assert_eq!(
        unsafe { ssm_controller_open(null(), null(), &mut ctl) },
        SsmStatus::NullPointer
    );
    assert_eq!(
        unsafe { ssm_controller_open(p.as_ptr(), null(), null_mut()) },
        SsmStatus::NullPointer
    );
    let mut cfg = unsafe {
        let mut c = std::mem::zeroed();
        ssm_config_default(&mut c);
        c
    };
    cfg.t_wc = f64::NAN;
    assert_eq!(
        unsafe { ssm_controller_open(p.as_ptr(), &cfg, &mut ctl) },
        SsmStatus::InvalidConfig
    );
    assert!(ctl.is_null());
    let why = unsafe { CStr::from_ptr(ssm_last_open_error()) }.to_string_lossy();
    assert!(why.contains("t_wc"), "{why}");
    assert_eq!(
        unsafe { ssm_config_default(null_mut()) },
        SsmStatus::NullPointer
    );

    // Null handles.
    let mut sp = blank();
    assert_eq!(
        unsafe { ssm_controller_tick(null_mut(), 1, null(), null(), &mut sp) },
        SsmStatus::NullPointer
    );
    assert_eq!(
        unsafe { ssm_controller_set_task(null_mut(), TASK.as_ptr(), 3, 2, 1.0) },
        SsmStatus::NullPointer
    );
    assert!(last_error(null_mut()).contains("NULL"));
    unsafe { ssm_controller_close(null_mut()) };

    let ctl = open(p.to_str().unwrap(), None);
    let (codes, n) = counted(|| {
        let now = ssm_monotonic_ns();
        let mut out = [SsmStatus::Ok; 16];
        let mut sp = blank();
        out[0] = unsafe { ssm_controller_tick(ctl, now, null(), null(), &mut sp) };
        out[1] = unsafe { ssm_controller_set_task(ctl, null(), 3, 2, 1.0) };
        out[2] = unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 3, 0, 1.0) };
        out[3] = unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 1, 9, 1.0) };
        out[4] = unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 1, 2, 1.0) };
        out[5] = unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 17, 2, 1.0) };
        out[6] = unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 3, 2, 0.0) };
        out[7] = unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 3, 2, f64::NAN) };
        out
    });
    use SsmStatus::*;
    assert_eq!(
        &codes[..8],
        &[
            NoTask,
            NullPointer,
            Dof,
            Dof,
            Waypoints,
            Waypoints,
            LegDuration,
            LegDuration
        ]
    );
    assert_eq!(n, Window::default(), "allocations on the error paths");
    assert!(
        last_error(ctl).contains("leg duration NaN"),
        "{}",
        last_error(ctl)
    );

    let mut nan = TASK;
    nan[3] = f64::NAN;
    assert_eq!(
        unsafe { ssm_controller_set_task(ctl, nan.as_ptr(), 3, 2, 1.0) },
        NotFinite
    );
    assert!(
        last_error(ctl).contains("waypoint 1, joint 1"),
        "{}",
        last_error(ctl)
    );

    // A good task; then ticks with bad clocks and measurements.
    assert_eq!(
        unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 3, 2, 1.0) },
        Ok
    );
    let now = ssm_monotonic_ns();
    assert_eq!(
        unsafe { ssm_controller_tick(ctl, now, null(), null(), null_mut()) },
        NullPointer
    );
    assert_eq!(
        unsafe { ssm_controller_tick(ctl, now / 1000, null(), null(), &mut sp) },
        Clock,
        "microseconds are not the clock"
    );
    assert!(
        last_error(ctl).contains("CLOCK_MONOTONIC"),
        "{}",
        last_error(ctl)
    );
    assert_eq!(
        unsafe { ssm_controller_tick(ctl, now, null(), null(), &mut sp) },
        Ok
    );
    assert_eq!(
        unsafe { ssm_controller_tick(ctl, now - 1, null(), null(), &mut sp) },
        Clock,
        "time went back"
    );
    let q_bad = [0.0, f64::NAN];
    assert_eq!(
        unsafe { ssm_controller_tick(ctl, now, q_bad.as_ptr(), null(), &mut sp) },
        Measurement
    );
    assert!(
        last_error(ctl).contains("measured q of joint 1"),
        "{}",
        last_error(ctl)
    );
    let q = [0.0, 0.0];
    assert_eq!(
        unsafe { ssm_controller_tick(ctl, now, q.as_ptr(), q.as_ptr(), &mut sp) },
        Ok
    );
    // While waiting for the service, a task that starts elsewhere is
    // refused: the robot stands at the first task's start.
    let elsewhere = [0.0, 0.5, 0.4, -0.3, 0.1, 0.2];
    assert_eq!(
        unsafe { ssm_controller_set_task(ctl, elsewhere.as_ptr(), 3, 2, 1.0) },
        Discontinuous
    );
    assert!(
        last_error(ctl).contains("joint 1 = 0.5"),
        "{}",
        last_error(ctl)
    );
    // Another joint count is refused too.
    assert_eq!(
        unsafe { ssm_controller_set_task(ctl, TASK.as_ptr(), 2, 3, 1.0) },
        Dof
    );

    // Messages of every code; unknown codes are safe.
    assert_eq!(status_text(0), "ok");
    assert!(status_text(Discontinuous as i32).contains("current setpoint"));
    assert_eq!(status_text(99), "unknown status");
    assert_eq!(status_text(-1), "unknown status");
    for c in 0..16 {
        assert!(!status_text(c).is_empty() && status_text(c) != "unknown status");
    }
    unsafe { ssm_controller_close(ctl) };
}
