//! Replay: the pure check re-run on the inputs each recorded check read,
//! in the recorded order, on one workspace evolved as the service's was;
//! every replayed command compared with the recorded one bit for bit.
//!
//! Rules (what the recording can and cannot know):
//!
//! * **Inputs.** A command names the robot state and human sample it read
//!   (`state_seq`, `human_seq`; 0: none) and its time (`stamp_ns`, the
//!   check's `now_ns`). The state is the recorded one with that `seq`
//!   stamped last at or before `stamp_ns + max_future` (sessions restart
//!   `seq`, with newer stamps); likewise the human sample.
//! * **Path.** An accepted check names its path (`path_id`): the path
//!   message of that id recorded last before the check. A rejected check
//!   (`path_id = 0`) does not, and the service's pair of kept messages
//!   (newest, previous) is not on the wire. Its path is taken as the
//!   service would from the recorded stream (the newest published at or
//!   before the check, or the one before it if the state names that);
//!   if that does not reproduce the command, the other candidates (no
//!   path yet, the newest, the previous) are tried on a copy of the
//!   workspace and the first that reproduces it bit for bit is taken
//!   (counted as `path_inferred`). Such a check changes only the command
//!   counter of the workspace unless a candidate is accepted.
//! * **Sessions.** A command `seq` of 1 after others is a restarted
//!   service: a fresh workspace. A recording that starts after the
//!   service's first check, or misses commands (`seq` gaps), cannot know
//!   the workspace there: the checks from there up to the first accepted
//!   check that reproduces bit for bit are counted apart (`unsynced`),
//!   not as mismatches.

use super::read::{Recorded, Recording};
use super::wire::{Wire, to_bytes};
use ssm_core::RobotModel;
use ssm_core::check::{CheckInputs, CheckWorkspace, check};
use ssm_core::config::ServiceConfig;
use ssm_shm_types::{
    Action, HumanState, PathMessage, RobotMode, RobotState, SafetyCommand, StopPlan,
};
use std::collections::HashMap;

/// What replay runs the check with.
#[derive(Debug, Clone)]
pub struct ReplaySettings {
    /// The settings.
    pub config: ServiceConfig,
    /// The model.
    pub model: RobotModel,
}

/// One command that came out differently.
#[derive(Debug, Clone)]
pub struct Mismatch {
    /// The recorded command.
    pub recorded: SafetyCommand,
    /// The replayed one.
    pub replayed: SafetyCommand,
    /// The fields that differ (bit for bit).
    pub fields: Vec<&'static str>,
}

/// What [`replay`] found.
#[derive(Debug, Clone, Default)]
pub struct ReplayReport {
    /// Recorded commands.
    pub commands: u64,
    /// Commands replayed and compared while synchronised.
    pub compared: u64,
    /// Of those, the ones not identical bit for bit.
    pub mismatches: u64,
    /// Checks before the replay was synchronised (recording started after
    /// the service, or commands missing), identical or not.
    pub unsynced: u64,
    /// Checks whose robot state or human sample is not in the recording
    /// (not replayed; the replay is unsynchronised after them).
    pub missing_inputs: u64,
    /// Rejected checks whose path was found by trying the candidates.
    pub path_inferred: u64,
    /// Service sessions (fresh workspaces).
    pub sessions: u64,
    /// The first few mismatches.
    pub first: Vec<Mismatch>,
    /// Replay time, s.
    pub seconds: f64,
}

/// The fields of two commands that differ bit for bit.
pub fn differing_fields(a: &SafetyCommand, b: &SafetyCommand) -> Vec<&'static str> {
    let mut d = Vec::new();
    let f = |x: f64, y: f64| x.to_bits() != y.to_bits();
    let mut chk = |name, differ: bool| {
        if differ {
            d.push(name);
        }
    };
    chk("version", a.version != b.version);
    chk("action", a.action != b.action);
    chk("reason", a.reason != b.reason);
    chk("plan_valid", a.plan_valid != b.plan_valid);
    chk("seq", a.seq != b.seq);
    chk("stamp_ns", a.stamp_ns != b.stamp_ns);
    chk("state_seq", a.state_seq != b.state_seq);
    chk("path_id", a.path_id != b.path_id);
    chk("human_seq", a.human_seq != b.human_seq);
    chk("plan.t_star", f(a.plan.t_star, b.plan.t_star));
    chk("plan.gamma", f(a.plan.gamma, b.plan.gamma));
    chk("plan.gamma_dot", f(a.plan.gamma_dot, b.plan.gamma_dot));
    chk("plan.gamma_ddot", f(a.plan.gamma_ddot, b.plan.gamma_ddot));
    chk("plan.t_s", f(a.plan.t_s, b.plan.t_s));
    chk("t_wc", f(a.t_wc, b.t_wc));
    chk(
        "radii",
        a.radii.iter().zip(&b.radii).any(|(x, y)| f(*x, *y)),
    );
    chk("min_clearance", f(a.min_clearance, b.min_clearance));
    chk("flags", a.flags != b.flags);
    chk("num_radii", a.num_radii != b.num_radii);
    if d.is_empty() && to_bytes(a) != to_bytes(b) {
        d.push("reserved bytes");
    }
    d
}

/// Two stop plans equal bit for bit.
fn same_plan(a: &StopPlan, b: &StopPlan) -> bool {
    [a.t_star, a.gamma, a.gamma_dot, a.gamma_ddot, a.t_s]
        .iter()
        .zip([b.t_star, b.gamma, b.gamma_dot, b.gamma_ddot, b.t_s])
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Recorded samples of one input, found by `seq` (id for paths).
struct Index<'a, T> {
    all: &'a [Recorded<T>],
    by_seq: HashMap<u64, Vec<usize>>,
}

impl<'a, T: Wire> Index<'a, T> {
    fn new(all: &'a [Recorded<T>]) -> Self {
        let mut by_seq: HashMap<u64, Vec<usize>> = HashMap::new();
        for (i, r) in all.iter().enumerate() {
            by_seq.entry(r.msg.seq()).or_default().push(i);
        }
        Self { all, by_seq }
    }

    /// The sample `seq` stamped last at or before `until_ns` (else the
    /// earliest: stamped in the future, which the check rejects).
    fn find(&self, seq: u64, until_ns: u64) -> Option<&'a T> {
        let ids = self.by_seq.get(&seq)?;
        let best = ids
            .iter()
            .filter(|&&i| self.all[i].msg.stamp_ns() <= until_ns)
            .max_by_key(|&&i| (self.all[i].msg.stamp_ns(), i))
            .or_else(|| ids.iter().min_by_key(|&&i| self.all[i].msg.stamp_ns()))?;
        Some(&self.all[*best].msg)
    }
}

/// The path messages with the service's view of them: the newest
/// published at or before a time and the one before it of another id.
struct Paths<'a> {
    index: Index<'a, PathMessage>,
    /// Indices sorted by stamp.
    order: Vec<usize>,
    /// For each position in `order`, the position of the last earlier
    /// message with another id.
    previous: Vec<Option<usize>>,
}

impl<'a> Paths<'a> {
    fn new(all: &'a [Recorded<PathMessage>]) -> Self {
        let mut order: Vec<usize> = (0..all.len()).collect();
        order.sort_by_key(|&i| (all[i].msg.stamp_ns, i));
        let mut previous = Vec::with_capacity(order.len());
        let mut last_other: Option<usize> = None;
        for (pos, &i) in order.iter().enumerate() {
            if pos > 0 && all[order[pos - 1]].msg.id != all[i].msg.id {
                last_other = Some(pos - 1);
            }
            previous.push(last_other);
        }
        Self {
            index: Index::new(all),
            order,
            previous,
        }
    }

    /// (newest, previous) at `t_ns`.
    fn pair(&self, t_ns: u64) -> (Option<&'a PathMessage>, Option<&'a PathMessage>) {
        let all = self.index.all;
        let n = self.order.partition_point(|&i| all[i].msg.stamp_ns <= t_ns);
        if n == 0 {
            return (None, None);
        }
        let newest = &all[self.order[n - 1]].msg;
        let prev = self.previous[n - 1].map(|p| &all[self.order[p]].msg);
        (Some(newest), prev)
    }
}

/// How [`replay_with`] runs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReplayOptions {
    /// Open loop (for a what-if with other settings): after each check,
    /// remember the recorded command's stop plan as commanded (when the
    /// recorded command is a stop with a plan answering a state not
    /// already stopping, and the replayed command is not that very stop),
    /// so that the recorded robot, which executed the recorded service's
    /// plans, is not rejected as stopping on a plan never commanded.
    /// Off for the bit-exact replay (the recorded plans are then the
    /// replayed ones).
    pub recorded_stops: bool,
}

/// One replayed check, as [`replay_with`] hands it to its visitor.
#[derive(Debug, Clone, Copy)]
pub struct Replayed<'a> {
    /// Index of the command in [`Recording::command`].
    pub index: usize,
    /// The recorded command.
    pub recorded: &'a SafetyCommand,
    /// The replayed command (`None`: an input the command names is not in
    /// the recording; not replayed).
    pub replayed: Option<SafetyCommand>,
    /// The recorded robot state the command names (`None`: none named, or
    /// not in the recording).
    pub robot: Option<&'a RobotState>,
    /// The recorded human sample the command names.
    pub human: Option<&'a HumanState>,
    /// The path message the check ran with.
    pub path: Option<&'a PathMessage>,
    /// The replay was synchronised at this check (compared).
    pub synced: bool,
    /// The replayed command equals the recorded one bit for bit.
    pub matched: bool,
}

/// Re-run the check on every recorded command's inputs (see the module
/// documentation for the rules).
pub fn replay(rec: &Recording, s: &ReplaySettings) -> ReplayReport {
    replay_with(rec, s, ReplayOptions::default(), |_| {})
}

/// [`replay`], handing every check to `visit` in the recorded order.
pub fn replay_with<'a>(
    rec: &'a Recording,
    s: &ReplaySettings,
    opts: ReplayOptions,
    mut visit: impl FnMut(&Replayed<'a>),
) -> ReplayReport {
    let start = std::time::Instant::now();
    let cfg = &s.config;
    let model = &s.model;
    let robots = Index::new(&rec.robot);
    let humans = Index::new(&rec.human);
    let paths = Paths::new(&rec.path);
    let future_ns = (cfg.max_future * 1e9).max(0.0) as u64;
    let mut ws = CheckWorkspace::new(cfg);
    let mut report = ReplayReport {
        commands: rec.command.len() as u64,
        ..Default::default()
    };
    let mut last_seq: Option<u64> = None;
    let mut synced = false;
    for (index, rc) in rec.command.iter().enumerate() {
        let c = &rc.msg;
        let not_replayed = |robot, human| Replayed {
            index,
            recorded: c,
            replayed: None,
            robot,
            human,
            path: None,
            synced: false,
            matched: false,
        };
        let fresh_session = last_seq.is_none_or(|l| c.seq <= l);
        if fresh_session {
            ws = CheckWorkspace::new(cfg);
            report.sessions += 1;
            synced = c.seq == 1;
            ws.command_seq = c.seq.saturating_sub(1);
        } else if last_seq.is_some_and(|l| c.seq != l + 1) {
            synced = false;
            ws.command_seq = c.seq - 1;
        }
        last_seq = Some(c.seq);
        let until = c.stamp_ns.saturating_add(future_ns);
        let robot = match c.state_seq {
            0 => None,
            s => match robots.find(s, until) {
                Some(r) => Some(r),
                None => {
                    report.missing_inputs += 1;
                    synced = false;
                    ws.command_seq = c.seq;
                    visit(&not_replayed(None, None));
                    continue;
                }
            },
        };
        let human = match c.human_seq {
            0 => None,
            s => match humans.find(s, until) {
                Some(h) => Some(h),
                None => {
                    report.missing_inputs += 1;
                    synced = false;
                    ws.command_seq = c.seq;
                    visit(&not_replayed(robot, None));
                    continue;
                }
            },
        };
        let mut candidates: Vec<Option<&PathMessage>> = Vec::with_capacity(4);
        if c.path_id != 0 {
            candidates.push(paths.index.find(c.path_id, c.stamp_ns));
        } else {
            let (newest, prev) = paths.pair(c.stamp_ns);
            let for_robot = match (robot, prev) {
                (Some(r), Some(p))
                    if newest.is_some_and(|n| n.id != r.path_id) && p.id == r.path_id =>
                {
                    Some(p)
                }
                _ => newest,
            };
            for cand in [for_robot, None, newest, prev] {
                let id = |p: Option<&PathMessage>| p.map(|p| p.id);
                if !candidates.iter().any(|&k| id(k) == id(cand)) {
                    candidates.push(cand);
                }
            }
        }
        let run = |ws: &mut CheckWorkspace, path: Option<&PathMessage>| {
            check(
                model,
                cfg,
                ws,
                &CheckInputs {
                    now_ns: c.stamp_ns,
                    robot: robot.map(|r: &RobotState| r),
                    path,
                    human: human.map(|h: &HumanState| h),
                },
            )
        };
        let (replayed, matched, path) = if candidates.len() == 1 {
            let cmd = run(&mut ws, candidates[0]);
            let same = to_bytes(&cmd) == to_bytes(c);
            (cmd, same, candidates[0])
        } else {
            let mut found = None;
            for (i, &cand) in candidates.iter().enumerate() {
                let mut trial = ws.clone();
                let cmd = run(&mut trial, cand);
                if to_bytes(&cmd) == to_bytes(c) {
                    if i > 0 {
                        report.path_inferred += 1;
                    }
                    found = Some((trial, cmd, cand));
                    break;
                }
            }
            match found {
                Some((trial, cmd, cand)) => {
                    ws = trial;
                    (cmd, true, cand)
                }
                None => (run(&mut ws, candidates[0]), false, candidates[0]),
            }
        };
        let accepted = ws.report.input_error.is_none();
        if opts.recorded_stops
            && c.action == Action::Stop as u32
            && c.plan_valid == 1
            && robot.is_some_and(|r| r.mode != RobotMode::Stopping as u32)
            && !(replayed.action == c.action
                && replayed.plan_valid == 1
                && same_plan(&replayed.plan, &c.plan))
        {
            ws.stops.record(c.path_id, c.plan);
        }
        let mut seen = Replayed {
            index,
            recorded: c,
            replayed: Some(replayed),
            robot,
            human,
            path,
            synced,
            matched,
        };
        if !synced {
            report.unsynced += 1;
            if matched && accepted {
                synced = true;
            }
            visit(&seen);
            continue;
        }
        seen.synced = true;
        visit(&seen);
        report.compared += 1;
        if !matched {
            report.mismatches += 1;
            if report.first.len() < 5 {
                report.first.push(Mismatch {
                    recorded: *c,
                    replayed,
                    fields: differing_fields(c, &replayed),
                });
            }
        }
    }
    report.seconds = start.elapsed().as_secs_f64();
    report
}
