//! `ssm mock-controller`: a 1 kHz controller on the reference task over
//! shared memory, with the client's controller state machine (executes
//! the verified stop plans, restarts, watchdog), measuring the round trip
//! state published → command answering it received.

use anyhow::Context;
use iceoryx2::prelude::*;
use ssm_client::controller::{ControllerCore, OwnStop, Phase};
use ssm_client::ports::{ControllerPorts, RoundTrip};
use ssm_core::stop::VerifyWorkspace;
use ssm_lab::sim::{PhaseTimes, RESTART_LEAD, restart_for};
use ssm_runtime::{monotonic_ns, sleep_until};
use ssm_shm_types::{
    CONTRACT_VERSION, JointPath, PathMessage, Reason, RobotState, SafetyCommand, TimingLaw,
};
use ssm_testkit::scenario::reference_task;
use std::path::PathBuf;

/// The longest a restart law's ramp starts after the law is published,
/// s: a round trip slower than this (a stalled service) waits for the
/// service to recover rather than for the round trip.
const MAX_RESTART_LEAD: f64 = 0.25;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model or robot file (a URDF arm), instead of the settings'
    /// `model`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Service-name prefix (must match `ssm serve --prefix`).
    #[arg(long, default_value = "")]
    prefix: String,
    /// Service settings (rates, t_wc, the model).
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Safety checks per second, instead of the settings' `check.rate_hz`.
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Payload mass bound in kg for the restart checks (default: the model file's).
    #[arg(long)]
    payload_max: Option<f64>,
    /// Scenario seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Write `controller.json` here.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Own stop this many check periods (at least a reaction time) after a
    /// command without a plan (a plan covers until its t*).
    #[arg(long, default_value_t = 4.0)]
    watchdog_periods: f64,
    /// After the task ends, run it backwards to the start and so on until
    /// `--seconds` (default: exit when the task ends).
    #[arg(long)]
    repeat: bool,
}

/// The path message of path `id` with `law`.
fn path_message(id: u64, stamp_ns: u64, path: &JointPath, law: &TimingLaw) -> PathMessage {
    PathMessage {
        version: CONTRACT_VERSION,
        reserved: 0,
        id,
        stamp_ns,
        path: *path,
        timing: *law,
    }
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let cfg = super::load_config_rate(&args.config, args.rate_hz)?;
    let model = super::model_for(&args.config, &cfg, args.model.as_deref(), args.payload_max)?;
    let node = NodeBuilder::new()
        .name(&NodeName::new("ssm_mock_controller")?)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()
        .context("creating the iceoryx2 node")?;
    let ports = ControllerPorts::open(&node, &args.prefix)?;
    let dt_ns = (cfg.controller_dt * 1e9) as u64;

    // After a command without a plan; at least a reaction time (a check's
    // plan covers that much, so a shorter timeout only adds own stops).
    let watchdog_timeout = (args.watchdog_periods * cfg.period).max(cfg.reaction_time);
    let mut rtt = RoundTrip::new()?;
    let mut latest: Option<SafetyCommand> = None;
    let mut last_seq: u64;

    // Before moving: stand at the start of the path (path id 0, a law that
    // holds γ = 0 for now) and wait (up to 10 s, or --seconds) until the service answers
    // one of these states with continue, so the task starts on a service
    // that has all inputs (else its first command is a stale-input stop).
    let mut task = reference_task(&model, args.seed, monotonic_ns()? as f64 * 1e-9 + 1e3)
        .map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
    let t_wait = monotonic_ns()?;
    let mut seq = 0u64;
    loop {
        let now_ns = monotonic_ns()?;
        if (now_ns - t_wait) as f64 * 1e-9 > args.seconds.min(10.0) {
            anyhow::bail!(
                "no continue from the safety service within {} s (is `ssm serve --prefix {}` \
                 running, and the tracker?); last command: {latest:?}",
                args.seconds.min(10.0),
                args.prefix
            );
        }
        if ports.command.update(&mut latest).is_ok()
            && let Some(cmd) = latest
            && cmd.state_seq > 0
            && cmd.state_seq <= seq
            && cmd.action == ssm_shm_types::Action::Continue as u32
        {
            last_seq = cmd.seq;
            break;
        }
        if seq.is_multiple_of(100) {
            let _ = ports
                .path
                .send(path_message(0, now_ns, &task.path, &task.timing));
        }
        seq += 1;
        let at_start = task.timing.eval(now_ns as f64 * 1e-9); // γ = 0, at rest
        let _ = ports.state.send(RobotState::at_path_point(
            Phase::Following.mode(),
            seq,
            now_ns,
            0,
            &task.path,
            &at_start,
        ));
        sleep_until(now_ns + dt_ns)?;
    }
    let start = monotonic_ns()? as f64 * 1e-9 + 0.2;
    task = task
        .retimed(start)
        .map_err(|e| anyhow::anyhow!("timing: {e}"))?;
    let rate = task.rate();
    let mut task_times: Vec<f64> = Vec::new();
    let (mut watchdog_stops, mut unplanned_stops) = (0u32, 0u32);
    let mut own_stops_seen = (0u32, 0u32);
    let mut ctl = ControllerCore::new(
        task.timing,
        1,
        start - 0.2,
        cfg.search.t_wc,
        watchdog_timeout,
    );
    let mut vws = VerifyWorkspace::new();
    let per_check = (cfg.period / cfg.controller_dt).round().max(1.0) as u64;
    let (mut stops, mut task_time, mut tick) = (0u32, None::<f64>, 0u64);
    let mut published_id = 0u64;
    // Time in each phase while on a task (from its law's start to its end),
    // summed over the tasks: the phase of a tick until the next one.
    let mut phase_times = PhaseTimes::default();
    let mut counting: Option<(f64, Phase, f64)> = None;
    let t_end = monotonic_ns()? + (args.seconds * 1e9) as u64;
    let mut deadline = monotonic_ns()?;
    tracing::info!(prefix = %args.prefix, "ssm mock-controller: running the reference task");
    while node.wait(core::time::Duration::ZERO).is_ok() {
        let now_ns = monotonic_ns()?;
        if now_ns >= t_end {
            break;
        }
        let t = now_ns as f64 * 1e-9;
        // Newest command.
        if ports.command.update(&mut latest).is_ok()
            && let Some(cmd) = latest
            && cmd.seq != last_seq
        {
            last_seq = cmd.seq;
            rtt.answered(cmd.state_seq, now_ns);
            ctl.on_command(&cmd, t);
        }
        let mut tk = ctl.tick(t);
        if tk.engaged.is_some() {
            stops += 1;
        }
        if let Some((t_prev, phase, gamma_dot)) = counting {
            phase_times.add(phase, gamma_dot, rate, t - t_prev);
        }
        counting =
            (t >= task.timing.start() && !tk.finished).then_some((t, tk.phase, tk.point.gamma_dot));
        if (ctl.watchdog_stops, ctl.unplanned_stops) != own_stops_seen {
            own_stops_seen = (ctl.watchdog_stops, ctl.unplanned_stops);
            let why = match ctl.last_own_stop {
                Some(OwnStop::Watchdog) => "no command by the last plan's t* (watchdog)".to_owned(),
                Some(OwnStop::NoPlan(r)) => format!(
                    "stop command without a plan (reason {})",
                    Reason::from_u32(r).map_or("?", |r| r.name())
                ),
                Some(OwnStop::OtherPath) => "stop plan for another path id".to_owned(),
                Some(OwnStop::Late) => "stop plan arrived after its t*".to_owned(),
                Some(OwnStop::BadPlan) => "stop plan that cannot be executed".to_owned(),
                None => "?".to_owned(),
            };
            tracing::warn!(gamma = tk.point.gamma, "own stop with t_wc: {why}");
        }
        if tk.finished {
            task_times.push(t - task.timing.start());
            if task_time.is_none() {
                task_time = Some(t - task.timing.start());
            }
            if !args.repeat {
                break;
            }
            // The same waypoints backwards, from where the robot stands.
            task = task
                .reversed(t + 0.2)
                .map_err(|e| anyhow::anyhow!("path: {e}"))?;
            watchdog_stops += ctl.watchdog_stops;
            unplanned_stops += ctl.unplanned_stops;
            own_stops_seen = (0, 0);
            let (_, id) = ctl.published();
            ctl = ControllerCore::new(task.timing, id + 1, t, cfg.search.t_wc, watchdog_timeout);
            // This tick's state is on the new path (its start), not γ = 1
            // of the old one.
            tk = ctl.tick(t);
        }
        // At rest the published law must hold at every state's stamp, and
        // a continue must answer it before its ramp begins (the controller
        // commits to no law whose ramp has started). So the restart law's
        // ramp starts a round trip ahead (twice the p99 measured so far, at
        // least half a reaction time), and the law keeps its id until its
        // ramp is one check period away; then it is re-timed, as at once
        // should a late tick find the ramp started. On coming to rest it
        // replaces the hold law the controller published in the same tick:
        // a hold sent and replaced within one check period may never be
        // read by the service, yet name the states it reads (an unknown
        // path). While no feasible ramp was found, it is tried again every
        // check period.
        let came_to_rest = tk.phase == Phase::Stopping;
        let due = came_to_rest
            || (ctl.holding() && tick % per_check == 0)
            || (!ctl.holding() && ctl.published().0.eval(t + cfg.period).gamma_dot > 0.0);
        if ctl.phase() == Phase::Stopped && due {
            let ([_, rtt_p99_us, _, _], answered) = rtt.summary_us();
            let round_trip = if answered > 0 { 2e-6 * rtt_p99_us } else { 0.0 };
            let lead = (RESTART_LEAD * cfg.reaction_time)
                .max(round_trip + cfg.period)
                .min(MAX_RESTART_LEAD);
            if let Some(l) = restart_for(&model, &mut vws, &task, &ctl, t, lead, &cfg) {
                ctl.publish(l);
            }
        }
        let (law, id) = ctl.published();
        if (id != published_id || tick % 100 == 0)
            && ports.path.send(path_message(id, now_ns, &task.path, law))
        {
            published_id = id;
        }
        // A state names only a path the service can have (else it is an
        // unknown path to it); until the path message goes out, none.
        if published_id == id {
            seq += 1;
            let st = RobotState::at_path_point(
                ctl.phase().mode(),
                seq,
                now_ns,
                id,
                &task.path,
                &tk.point,
            );
            if ports.state.send(st) {
                rtt.sent(seq, now_ns);
            }
        }
        tick += 1;
        deadline += dt_ns;
        if deadline < now_ns {
            deadline = now_ns + dt_ns;
        }
        sleep_until(deadline)?;
    }
    let ([p50, p99, p999, max], answered) = rtt.summary_us();
    let pt = phase_times;
    let report = serde_json::json!({
        "task_time_s": task_time,
        "finished": task_time.is_some(),
        "stops_executed": stops,
        "time_nominal_s": pt.nominal,
        "time_stopping_s": pt.stop,
        "time_at_rest_s": pt.rest,
        "time_restarting_s": pt.restart,
        "stopping_fraction": pt.fraction(pt.stop),
        "rest_fraction": pt.fraction(pt.rest),
        "restarting_fraction": pt.fraction(pt.restart),
        "interrupted_fraction": pt.fraction(pt.interrupted()),
        "watchdog_stops": watchdog_stops + ctl.watchdog_stops,
        "unplanned_stops": unplanned_stops + ctl.unplanned_stops,
        "tasks_finished": task_times.len(),
        "task_times_s": task_times,
        "states_published": seq,
        "round_trip_us": {"p50": p50, "p99": p99, "p999": p999, "max": max, "count": answered},
    });
    println!("{report}");
    if let Some(dir) = &args.report {
        std::fs::create_dir_all(dir)?;
        std::fs::write(
            dir.join("controller.json"),
            serde_json::to_string_pretty(&report)? + "\n",
        )?;
    }
    Ok(())
}
