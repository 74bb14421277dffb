//! What-if: the recorded inputs replayed **open loop** with other
//! settings (settings file, model, payload bound, limit set), every
//! replayed decision set against the recorded one.
//!
//! Definitions (what `whatif.json` counts):
//!
//! * **Following**: the robot state a command names is in mode
//!   `following`. Only then does a controller take a stop (docs/contract.md
//!   §9); a stop answering a stopping or stopped robot changes nothing.
//! * **Stop check**: a check answering `stop` (any reason) while the
//!   recorded robot is following. A **flip** is a check whose recorded and
//!   replayed answers differ in that sense: `continue → stop` (the what-if
//!   adds a stop check) or `stop → continue` (removes one).
//! * **Stop episode**: a maximal run of consecutive stop checks. A what-if
//!   episode that shares no check with a recorded one is **added**; a
//!   recorded episode that shares none with a what-if one is **removed**.
//! * **Moving check**: a check whose command says the robot moves (reason
//!   `clear`, `danger`, `no_verified_stop` or `robot_stopping`); the radii, `t_s` and
//!   clearance distributions are over these, per setting.
//!
//! **Task time (an estimate).** The robot's motion after a changed
//! decision is not simulated: the recorded inputs are replayed open loop,
//! so after an added stop the recorded robot goes on moving in the
//! replay, and after a removed one it stands as recorded. The estimate is
//! the recorded duration (first to last check),
//!
//! * plus one check period per `continue → stop` flip: the robot would
//!   have stood at least while the check said stop (braking and
//!   restarting are not counted; a longer episode, or one that starts
//!   earlier, counts by its extra checks),
//! * minus one check period per `stop → continue` flip outside a removed
//!   episode,
//! * minus, for every removed episode, the recorded standstill it caused
//!   (from its first stop check to the first later check at which the
//!   recorded robot follows and moves again, or the end of the recording).

use super::read::Recording;
use super::replay::{ReplayOptions, ReplayReport, ReplaySettings, Replayed, replay_with};
use serde::Serialize;
use ssm_core::check::ns_to_s;
use ssm_shm_types::{Action, Reason, RobotMode, SafetyCommand};

/// Why a what-if report or picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum WhatIfError {
    /// The recording holds no command: nothing to compare or draw.
    #[error("the recording holds no command (no check was recorded)")]
    NoChecks,
    /// `--at` lies outside the recorded checks.
    #[error(
        "--at {at}: outside the recording, whose checks run from 0 to {span:.3} s since its start \
         (CLOCK_MONOTONIC {first:.3} to {last:.3} s); give a time in that range"
    )]
    OutsideRecording {
        /// The time asked for, as given.
        at: String,
        /// The recording's last check, s since its first.
        span: f64,
        /// The first check, s of `CLOCK_MONOTONIC`.
        first: f64,
        /// The last check, s of `CLOCK_MONOTONIC`.
        last: f64,
    },
    /// `--at` is not a time.
    #[error(
        "--at {0}: not a time; give seconds since the recording's start (e.g. 4.25) or \
         `mono:` and seconds of CLOCK_MONOTONIC (e.g. mono:81234.5)"
    )]
    BadTime(String),
    /// No check near the time named a robot state found in the recording.
    #[error("no check near {0:.3} s names a recorded robot state: nothing to draw")]
    NoRobotState(f64),
    /// A figure could not be drawn.
    #[error("{path}: {source}")]
    Plot {
        /// The file.
        path: String,
        /// Why (the drawing is the offline `ssm`'s; the runtime draws nothing).
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The report could not be serialised.
    #[error("whatif.json: {0}")]
    Json(#[from] serde_json::Error),
}

/// One check of a what-if: the recorded command and the replayed one.
#[derive(Debug, Clone, Copy)]
pub struct CheckPair {
    /// The check's time, s since the recording's first check.
    pub t: f64,
    /// The recorded command.
    pub recorded: SafetyCommand,
    /// The replayed command (`None`: its inputs are not in the recording).
    pub whatif: Option<SafetyCommand>,
    /// The recorded robot state the command names is in mode `following`.
    pub following: bool,
}

/// The checks of a recording, recorded and replayed with `settings`.
#[derive(Debug, Clone, Default)]
pub struct WhatIfRun {
    /// The first check's stamp, ns of `CLOCK_MONOTONIC` (time 0).
    pub start_ns: u64,
    /// Every check, in the recorded order.
    pub checks: Vec<CheckPair>,
    /// What the replay found (mismatches are against the recorded
    /// commands).
    pub replay: ReplayReport,
    /// Check period of the what-if settings, s.
    pub period: f64,
}

/// Whether a command says the robot moves (following, or stopping).
pub fn is_moving(c: &SafetyCommand) -> bool {
    c.reason == Reason::Clear as u32
        || c.reason == Reason::Danger as u32
        || c.reason == Reason::NoVerifiedStop as u32
        || c.reason == Reason::RobotStopping as u32
}

/// Whether a command is a stop.
pub fn is_stop(c: &SafetyCommand) -> bool {
    c.action == Action::Stop as u32
}

/// Replay `rec` open loop with `settings` (see [`ReplayOptions`]), also
/// handing every check to `visit` (e.g. to keep the one a picture needs).
pub fn run_whatif<'a>(
    rec: &'a Recording,
    settings: &ReplaySettings,
    mut visit: impl FnMut(&Replayed<'a>),
) -> WhatIfRun {
    let start_ns = rec.command.first().map_or(0, |c| c.msg.stamp_ns);
    let mut checks = Vec::with_capacity(rec.command.len());
    let opts = ReplayOptions {
        recorded_stops: true,
    };
    let replay = replay_with(rec, settings, opts, |r| {
        checks.push(CheckPair {
            t: ns_to_s(r.recorded.stamp_ns.saturating_sub(start_ns)),
            recorded: *r.recorded,
            whatif: r.replayed,
            following: r
                .robot
                .is_some_and(|s| s.mode == RobotMode::Following as u32),
        });
        visit(r);
    });
    WhatIfRun {
        start_ns,
        checks,
        replay,
        period: settings.config.period,
    }
}

/// p50, p99 and the largest of some values (nearest rank).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Values.
    pub n: usize,
    /// Median.
    pub p50: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl Spread {
    /// The spread of the finite `values`.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            let n = v.len();
            (n > 0).then(|| v[((p * n as f64).ceil() as usize).clamp(1, n) - 1])
        };
        Self {
            n: v.len(),
            p50: rank(0.5),
            p99: rank(0.99),
            max: v.last().copied(),
        }
    }
}

/// The distributions of one setting, over its moving checks.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Distributions {
    /// Moving checks.
    pub moving_checks: usize,
    /// The largest zone radius `r_SZ,k` of each check, m.
    pub radius_max_m: Spread,
    /// Each robot capsule's zone radius `r_SZ,k`, m.
    pub radius_per_capsule_m: Vec<Spread>,
    /// Stop time `t_s` of the plan, s.
    pub t_s_s: Spread,
    /// `min_clearance`, m (checks with a human capsule).
    pub min_clearance_m: Spread,
}

fn distributions<'a>(cmds: impl Iterator<Item = &'a SafetyCommand> + Clone) -> Distributions {
    let moving = cmds.filter(|c| is_moving(c));
    let n_ssl = moving
        .clone()
        .map(|c| c.num_radii as usize)
        .max()
        .unwrap_or(0);
    let radii = |c: &SafetyCommand| c.radii[..(c.num_radii as usize).min(c.radii.len())].to_vec();
    Distributions {
        moving_checks: moving.clone().count(),
        radius_max_m: Spread::of(
            moving
                .clone()
                .map(|c| radii(c).into_iter().fold(f64::NAN, f64::max)),
        ),
        radius_per_capsule_m: (0..n_ssl)
            .map(|k| Spread::of(moving.clone().filter_map(|c| radii(c).get(k).copied())))
            .collect(),
        t_s_s: Spread::of(
            moving
                .clone()
                .filter(|c| c.plan_valid == 1)
                .map(|c| c.plan.t_s),
        ),
        min_clearance_m: Spread::of(moving.map(|c| c.min_clearance).filter(|&m| m != f64::MAX)),
    }
}

/// A stop episode: consecutive stop checks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Episode {
    /// First stop check, s since the recording's start.
    pub start_s: f64,
    /// Last stop check, s.
    pub end_s: f64,
    /// Stop checks.
    pub checks: usize,
    /// Index of the first check (in the recording's order).
    #[serde(skip)]
    pub first: usize,
    /// Index of the last check.
    #[serde(skip)]
    pub last: usize,
    /// For a removed episode: the recorded standstill it caused, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub standstill_s: Option<f64>,
}

/// The stop episodes of a sequence of stop flags.
fn episodes(checks: &[CheckPair], stop: impl Fn(&CheckPair) -> bool) -> Vec<Episode> {
    let mut out: Vec<Episode> = Vec::new();
    let mut open = false;
    for (i, c) in checks.iter().enumerate() {
        if stop(c) {
            match out.last_mut() {
                Some(e) if open => {
                    e.end_s = c.t;
                    e.checks += 1;
                    e.last = i;
                }
                _ => out.push(Episode {
                    start_s: c.t,
                    end_s: c.t,
                    checks: 1,
                    first: i,
                    last: i,
                    standstill_s: None,
                }),
            }
            open = true;
        } else {
            open = false;
        }
    }
    out
}

fn overlaps(a: &Episode, b: &Episode) -> bool {
    a.first <= b.last && b.first <= a.last
}

/// The recorded standstill after the episode `e`: from its first check to
/// the first later check at which the robot follows and moves again,
/// after it has stopped following; or to the end of the recording.
fn standstill(checks: &[CheckPair], e: &Episode) -> f64 {
    let end = checks.last().map_or(e.end_s, |c| c.t);
    let mut left = false;
    for c in &checks[e.last + 1..] {
        if !c.following {
            left = true;
        } else if left && is_moving(&c.recorded) {
            return c.t - e.start_s;
        }
    }
    end - e.start_s
}

/// Stop checks (while following) per setting, and the flips.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StopCounts {
    /// Recorded stop checks.
    pub recorded: usize,
    /// Replayed stop checks.
    pub what_if: usize,
    /// Checks that flip continue → stop.
    pub continue_to_stop: usize,
    /// Checks that flip stop → continue.
    pub stop_to_continue: usize,
}

/// Stop episodes per setting, the added and removed ones.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EpisodeCounts {
    /// Recorded episodes.
    pub recorded: usize,
    /// Replayed episodes.
    pub what_if: usize,
    /// What-if episodes sharing no check with a recorded one.
    pub added: usize,
    /// Recorded episodes sharing no check with a what-if one.
    pub removed: usize,
    /// The added episodes.
    pub added_list: Vec<Episode>,
    /// The removed episodes (with their recorded standstill).
    pub removed_list: Vec<Episode>,
}

/// The task-time estimate (see the module documentation).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TaskTime {
    /// The recorded task time, s: as the demo's controller counts it
    /// (`TASK_TIME`) if the recorded robot finished its first path,
    /// else from the first to the last recorded check.
    pub recorded_s: f64,
    /// The recorded robot finished its first path (`recorded_s` is the
    /// task time, not the recording's span).
    pub finished: bool,
    /// What `recorded_s` measures.
    pub definition: &'static str,
    /// The estimate with the what-if settings, s.
    pub estimated_s: f64,
    /// `estimated_s − recorded_s`.
    pub delta_s: f64,
    /// Standing added: one check period per `continue → stop` flip, s.
    pub added_standing_s: f64,
    /// Standing given back: the recorded standstill of the removed
    /// episodes and one period per other `stop → continue` flip, s.
    pub removed_standing_s: f64,
    /// How the estimate is made.
    pub method: &'static str,
}

/// What the replay with the what-if settings found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ReplayCounts {
    /// Recorded commands.
    pub commands: u64,
    /// Compared bit for bit (synchronised).
    pub compared: u64,
    /// Of those, not identical.
    pub mismatches: u64,
    /// Not synchronised.
    pub unsynced: u64,
    /// Not replayed (inputs missing).
    pub missing_inputs: u64,
    /// Checks whose action differs (any robot mode).
    pub action_differs: usize,
    /// Checks whose recorded robot state is following.
    pub following_checks: usize,
}

/// The what-if report (`whatif.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct WhatIfReport {
    /// The recording's files.
    pub files: Vec<String>,
    /// The first check's stamp, s of `CLOCK_MONOTONIC` (time 0 of every
    /// time here).
    pub start_mono_s: f64,
    /// The two settings, described (`recorded`, `what_if`).
    pub settings: serde_json::Value,
    /// Definitions of the counts, in one sentence each.
    pub definitions: serde_json::Value,
    /// The replay.
    pub replay: ReplayCounts,
    /// Stop checks.
    pub stops: StopCounts,
    /// Stop episodes.
    pub episodes: EpisodeCounts,
    /// Task time.
    pub task_time: TaskTime,
    /// Radii, `t_s` and clearance, per setting.
    pub recorded: Distributions,
    /// The same with the what-if settings.
    pub what_if: Distributions,
}

const METHOD: &str = "an estimate, open loop: the recorded duration, plus one check period \
    per continue-to-stop flip (the robot would stand at least while the check says stop), \
    minus one check period per stop-to-continue flip outside a removed episode, minus the \
    recorded standstill of each removed episode (from its first stop check until the robot \
    follows and moves again); the robot's motion after a changed decision is not simulated \
    (braking and restarting after an added stop are not counted)";

/// The task time, one definition for the demo's controller
/// (`controller.json`'s `task_time_s`) and the replay.
pub const TASK_TIME: &str = "from the start of the first path's timing law to the first robot \
    state on that path at its end (gamma >= 1 - 1e-12), s";

/// The recorded task time ([`TASK_TIME`]) relative to the first check at
/// `start_ns`: `(task time, end of the task since the first check)`, if
/// the recorded robot finished its first path.
pub fn recorded_task(rec: &Recording, start_ns: u64) -> Option<(f64, f64)> {
    let first = rec.path.first()?;
    let start = first.msg.timing.start();
    let end = rec
        .robot
        .iter()
        .find(|r| r.msg.path_id == first.msg.id && r.msg.gamma >= 1.0 - 1e-12)?;
    let end_s = ns_to_s(end.msg.stamp_ns);
    Some((end_s - start, end_s - ns_to_s(start_ns)))
}

/// The stop check of a pair in the recorded run.
pub fn recorded_stop(c: &CheckPair) -> bool {
    c.following && is_stop(&c.recorded)
}

/// The stop check of a pair in the what-if run.
pub fn whatif_stop(c: &CheckPair) -> bool {
    c.following && c.whatif.is_some_and(|w| is_stop(&w))
}

/// The report of a what-if run; `settings` describes both settings.
pub fn whatif_report(
    rec: &Recording,
    run: &WhatIfRun,
    settings: serde_json::Value,
) -> WhatIfReport {
    let checks = &run.checks;
    let mut stops = StopCounts::default();
    for c in checks {
        let (r, w) = (recorded_stop(c), whatif_stop(c));
        stops.recorded += usize::from(r);
        stops.what_if += usize::from(w);
        stops.continue_to_stop += usize::from(!r && w);
        stops.stop_to_continue += usize::from(r && !w);
    }
    let rec_eps = episodes(checks, recorded_stop);
    let wi_eps = episodes(checks, whatif_stop);
    let added: Vec<Episode> = wi_eps
        .iter()
        .filter(|w| !rec_eps.iter().any(|r| overlaps(r, w)))
        .copied()
        .collect();
    let removed: Vec<Episode> = rec_eps
        .iter()
        .filter(|r| !wi_eps.iter().any(|w| overlaps(r, w)))
        .map(|r| Episode {
            standstill_s: Some(standstill(checks, r)),
            ..*r
        })
        .collect();
    let span = checks.last().map_or(0.0, |c| c.t);
    let task = recorded_task(rec, run.start_ns);
    let (recorded_s, until) = task.unwrap_or((span, span));
    // Each continue → stop flip: the robot would stand for that check's
    // period; each stop → continue flip outside a removed episode: it would
    // move for that period; a removed episode: its recorded standstill.
    // Only what happens before the recorded task ends counts.
    let in_task = |e: &&Episode| checks.get(e.first).is_some_and(|c| c.t <= until);
    let in_removed = |i: usize| removed.iter().any(|e| e.first <= i && i <= e.last);
    let (mut to_stop, mut to_continue) = (0usize, 0usize);
    for (i, c) in checks.iter().enumerate().take_while(|(_, c)| c.t <= until) {
        let (r, w) = (recorded_stop(c), whatif_stop(c));
        to_stop += usize::from(!r && w);
        to_continue += usize::from(r && !w && !in_removed(i));
    }
    let added_standing_s = to_stop as f64 * run.period;
    let removed_standing_s = to_continue as f64 * run.period
        + removed
            .iter()
            .filter(in_task)
            .filter_map(|e| e.standstill_s)
            .sum::<f64>();
    let estimated_s = (recorded_s + added_standing_s - removed_standing_s).max(0.0);
    WhatIfReport {
        files: rec
            .files
            .iter()
            .map(|f| f.path.display().to_string())
            .collect(),
        start_mono_s: ns_to_s(run.start_ns),
        settings,
        definitions: serde_json::json!({
            "stop_check": "a check answering stop (any reason) while the recorded robot state it names is in mode following",
            "episode": "a maximal run of consecutive stop checks",
            "added": "a what-if episode sharing no check with a recorded episode",
            "removed": "a recorded episode sharing no check with a what-if episode",
            "moving_check": "a check whose command says the robot moves (reason clear, danger, no_verified_stop or robot_stopping): the distributions are over these",
            "open_loop": "the recorded inputs are replayed as they were; the robot's motion after a changed decision is not simulated",
        }),
        replay: ReplayCounts {
            commands: run.replay.commands,
            compared: run.replay.compared,
            mismatches: run.replay.mismatches,
            unsynced: run.replay.unsynced,
            missing_inputs: run.replay.missing_inputs,
            action_differs: checks
                .iter()
                .filter(|c| c.whatif.is_some_and(|w| w.action != c.recorded.action))
                .count(),
            following_checks: checks.iter().filter(|c| c.following).count(),
        },
        stops,
        episodes: EpisodeCounts {
            recorded: rec_eps.len(),
            what_if: wi_eps.len(),
            added: added.len(),
            removed: removed.len(),
            added_list: added,
            removed_list: removed,
        },
        task_time: TaskTime {
            recorded_s,
            finished: task.is_some(),
            definition: if task.is_some() {
                TASK_TIME
            } else {
                "the recorded robot did not finish its first path: from the first to the last recorded check, s"
            },
            estimated_s,
            delta_s: estimated_s - recorded_s,
            added_standing_s,
            removed_standing_s,
            method: METHOD,
        },
        recorded: distributions(checks.iter().map(|c| &c.recorded)),
        what_if: distributions(checks.iter().filter_map(|c| c.whatif.as_ref())),
    }
}

/// Write `report` as pretty JSON to `path`.
///
/// # Errors
///
/// [`WhatIfError::Json`], [`WhatIfError::Io`].
pub fn write_report(path: &std::path::Path, report: &WhatIfReport) -> Result<(), WhatIfError> {
    let text = serde_json::to_string_pretty(report)? + "\n";
    std::fs::write(path, text).map_err(|source| WhatIfError::Io {
        path: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(t: f64, rec_stop: bool, wi_stop: bool, following: bool) -> CheckPair {
        let cmd = |stop: bool| SafetyCommand {
            action: if stop { 1 } else { 0 },
            reason: if stop { 1 } else { 0 },
            ..Default::default()
        };
        CheckPair {
            t,
            recorded: cmd(rec_stop),
            whatif: Some(cmd(wi_stop)),
            following,
        }
    }

    #[test]
    fn the_task_time_runs_from_the_path_s_start_to_its_end_as_the_controller_counts_it() {
        use crate::recording::read::Recorded;
        use ssm_shm_types::{PathMessage, RobotState, TimingLaw};
        let mut rec = Recording::default();
        let timing = TimingLaw::to_rest(100.0, 110.0, 110.1).unwrap();
        rec.path.push(Recorded {
            log_time: 0,
            msg: PathMessage {
                id: 7,
                timing,
                ..Default::default()
            },
        });
        // Robot states every 0.5 s; γ reaches 1 at 112.5 s (after stops).
        for k in 0..30u64 {
            let t = 99.0 + 0.5 * k as f64;
            rec.robot.push(Recorded {
                log_time: 0,
                msg: RobotState {
                    path_id: 7,
                    stamp_ns: (t * 1e9) as u64,
                    gamma: ((t - 100.0) / 12.5).clamp(0.0, 1.0),
                    ..Default::default()
                },
            });
        }
        // A state of another path at its end does not count.
        rec.robot.insert(
            0,
            Recorded {
                log_time: 0,
                msg: RobotState {
                    path_id: 6,
                    stamp_ns: 99_000_000_000,
                    gamma: 1.0,
                    ..Default::default()
                },
            },
        );
        let (task, end) = recorded_task(&rec, 99_000_000_000).unwrap();
        assert!((task - 12.5).abs() < 1e-9, "{task}");
        assert!((end - 13.5).abs() < 1e-9, "{end}");
        // Without a state at the end: none (the report then uses the span).
        rec.robot.retain(|r| r.msg.gamma < 1.0);
        assert!(recorded_task(&rec, 0).is_none());
    }

    #[test]
    fn spread_takes_nearest_ranks_and_skips_non_finite_values() {
        let sut = Spread::of((1..=100).map(f64::from).chain([f64::NAN]));
        assert_eq!(sut.n, 100);
        assert_eq!(sut.p50, Some(50.0));
        assert_eq!(sut.p99, Some(99.0));
        assert_eq!(sut.max, Some(100.0));
        assert_eq!(Spread::of([]).p50, None);
    }

    #[test]
    fn episodes_added_and_removed_are_those_sharing_no_check() {
        // Recorded: one episode at 1–2 (then the robot stands: not
        // following at 3–4, moves again at 5). What-if: the same episode
        // one check earlier, and a new one at 6–7.
        let checks = vec![
            pair(0.0, false, true, true),
            pair(1.0, true, true, true),
            pair(2.0, true, true, true),
            pair(3.0, false, false, false),
            pair(4.0, false, false, false),
            pair(5.0, false, false, true),
            pair(6.0, false, true, true),
            pair(7.0, false, true, true),
            pair(8.0, false, false, true),
        ];
        let run = WhatIfRun {
            checks,
            period: 0.5,
            ..Default::default()
        };
        let sut = whatif_report(&Recording::default(), &run, serde_json::Value::Null);
        assert_eq!(sut.stops.recorded, 2);
        assert_eq!(sut.stops.what_if, 5);
        assert_eq!(sut.stops.continue_to_stop, 3);
        assert_eq!(sut.stops.stop_to_continue, 0);
        assert_eq!((sut.episodes.recorded, sut.episodes.what_if), (1, 2));
        assert_eq!((sut.episodes.added, sut.episodes.removed), (1, 0));
        assert_eq!(sut.task_time.recorded_s, 8.0);
        assert_eq!(sut.task_time.added_standing_s, 1.5);
        assert_eq!(sut.task_time.estimated_s, 9.5);
    }

    #[test]
    fn a_removed_episode_gives_back_its_recorded_standstill() {
        let checks = vec![
            pair(0.0, false, false, true),
            pair(1.0, true, false, true),
            pair(2.0, false, false, false),
            pair(3.0, false, false, false),
            pair(4.0, false, false, true),
            pair(5.0, false, false, true),
        ];
        let run = WhatIfRun {
            checks,
            period: 0.5,
            ..Default::default()
        };
        let sut = whatif_report(&Recording::default(), &run, serde_json::Value::Null);
        assert_eq!((sut.episodes.added, sut.episodes.removed), (0, 1));
        assert_eq!(sut.stops.stop_to_continue, 1);
        // From the stop at 1 s to moving again at 4 s (reason 0: clear).
        assert_eq!(sut.episodes.removed_list[0].standstill_s, Some(3.0));
        assert_eq!(sut.task_time.estimated_s, 2.0);
    }
}
