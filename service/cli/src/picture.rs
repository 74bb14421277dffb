//! The pictures of a what-if: the recording's timeline (clearance, the
//! largest zone radius, `t_s`, the decisions; recorded vs what-if) and
//! the cell at one check (three orthographic views).
//!
//! The drawing itself is generic and lives in `ssm_lab::report`
//! ([`ssm_lab::report::timeline`], [`ssm_lab::report::cell_view`]); this
//! module turns recorded and replayed commands into their data.

use ssm_core::RobotModel;
use ssm_core::check::ns_to_s;
use ssm_core::kinematics::{Frames, forward_kinematics, ssl_end_points};
use ssm_lab::report::{
    CellCapsule, CellLayer, CellView, DecisionRow, Timeline, TimelinePanel, TimelineSeries,
    cell_view, timeline,
};
use ssm_runtime::recording::Replayed;
use ssm_runtime::recording::{
    CheckPair, WhatIfError, WhatIfRun, is_moving, is_stop, recorded_stop, whatif_stop,
};
use ssm_shm_types::{HumanState, MAX_DOF, PathMessage, Reason, RobotState, SafetyCommand};
use std::path::Path;

fn plot_err(path: &Path) -> impl FnOnce(ssm_lab::report::PlotError) -> WhatIfError + '_ {
    move |source| WhatIfError::Plot {
        path: path.display().to_string(),
        source: Box::new(source),
    }
}

/// The name of a command's reason.
pub fn reason_name(c: &SafetyCommand) -> &'static str {
    Reason::from_u32(c.reason).map_or("unknown", |r| r.name())
}

/// `stop` or `continue`.
pub fn action_name(c: &SafetyCommand) -> &'static str {
    if is_stop(c) { "stop" } else { "continue" }
}

/// A command's clearance, NaN when it has none (rejected, nobody seen).
fn clearance(c: &SafetyCommand) -> f64 {
    if c.min_clearance == f64::MAX {
        f64::NAN
    } else {
        c.min_clearance
    }
}

/// The largest zone radius, NaN without radii.
fn radius_max(c: &SafetyCommand) -> f64 {
    c.radii[..(c.num_radii as usize).min(c.radii.len())]
        .iter()
        .copied()
        .fold(f64::NAN, f64::max)
}

/// `t_s` of a moving check with a plan, else NaN.
fn stop_time(c: &SafetyCommand) -> f64 {
    if c.plan_valid == 1 && is_moving(c) {
        c.plan.t_s
    } else {
        f64::NAN
    }
}

/// Decision categories of the timeline.
const STOP: usize = 0;
const CONTINUE: usize = 1;
const NOT_FOLLOWING: usize = 2;
const NOT_REPLAYED: usize = 3;

/// The spans of one decision row: runs of equal categories, each check
/// lasting up to the next (the last one `period`).
fn spans(
    checks: &[CheckPair],
    period: f64,
    cat: impl Fn(&CheckPair) -> usize,
) -> Vec<(f64, f64, usize)> {
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for (i, c) in checks.iter().enumerate() {
        let end = checks.get(i + 1).map_or(c.t + period, |n| n.t);
        let k = cat(c);
        match out.last_mut() {
            Some(s) if s.2 == k => s.1 = end,
            _ => out.push((c.t, end, k)),
        }
    }
    out
}

/// Writes the timeline of `run` to `path`: min clearance, the largest
/// zone radius and `t_s` (recorded and what-if lines), and the decisions
/// (stop while following, continue, robot not following) of both.
///
/// # Errors
///
/// [`WhatIfError::NoChecks`] for fewer than two checks,
/// [`WhatIfError::Plot`] if drawing fails.
pub fn timeline_png(path: &Path, run: &WhatIfRun, title: &str) -> Result<(), WhatIfError> {
    let checks = &run.checks;
    if checks.len() < 2 {
        return Err(WhatIfError::NoChecks);
    }
    let t: Vec<f64> = checks.iter().map(|c| c.t).collect();
    let two = |f: fn(&SafetyCommand) -> f64| {
        vec![
            TimelineSeries {
                label: "recorded".into(),
                values: checks.iter().map(|c| f(&c.recorded)).collect(),
            },
            TimelineSeries {
                label: "what-if".into(),
                values: checks
                    .iter()
                    .map(|c| c.whatif.as_ref().map_or(f64::NAN, f))
                    .collect(),
            },
        ]
    };
    let category = |stop: fn(&CheckPair) -> bool, replayed: bool| {
        move |c: &CheckPair| {
            if replayed && c.whatif.is_none() {
                NOT_REPLAYED
            } else if !c.following {
                NOT_FOLLOWING
            } else if stop(c) {
                STOP
            } else {
                CONTINUE
            }
        }
    };
    let spec = Timeline {
        title: title.to_string(),
        t,
        panels: vec![
            TimelinePanel {
                y_label: "clearance [m]".into(),
                series: two(clearance),
                reference: Some((0.0, "0: a human in a zone".into())),
            },
            TimelinePanel {
                y_label: "max r_SZ,k [m]".into(),
                series: two(radius_max),
                reference: None,
            },
            TimelinePanel {
                y_label: "t_s [s]".into(),
                series: two(stop_time),
                reference: None,
            },
        ],
        rows: vec![
            DecisionRow {
                label: "recorded".into(),
                spans: spans(checks, run.period, category(recorded_stop, false)),
            },
            DecisionRow {
                label: "what-if".into(),
                spans: spans(checks, run.period, category(whatif_stop, true)),
            },
        ],
        categories: vec![
            ("stop (robot following)".into(), [214, 39, 40]),
            ("continue".into(), [170, 220, 170]),
            ("robot stopping or stopped".into(), [200, 200, 200]),
            ("not replayed (inputs missing)".into(), [250, 225, 120]),
        ],
    };
    timeline(path, &spec).map_err(plot_err(path))
}

/// One check to draw: what the recording and the replay hold for it.
#[derive(Debug, Clone, Copy)]
pub struct CellCheck {
    /// The check's time, s since the recording's first check.
    pub t: f64,
    /// The recorded command.
    pub recorded: SafetyCommand,
    /// The what-if command, if other settings were replayed.
    pub whatif: Option<SafetyCommand>,
    /// The recorded robot state the command names.
    pub robot: RobotState,
    /// The recorded human sample it names.
    pub human: Option<HumanState>,
    /// The path message the check ran with.
    pub path: Option<PathMessage>,
}

impl CellCheck {
    /// From a replayed check (`None` without a robot state);
    /// `whatif` says whether the replayed command is a what-if's.
    pub fn from_replayed(r: &Replayed<'_>, start_ns: u64, whatif: bool) -> Option<Self> {
        Some(Self {
            t: ns_to_s(r.recorded.stamp_ns.saturating_sub(start_ns)),
            recorded: *r.recorded,
            whatif: if whatif { r.replayed } else { None },
            robot: *r.robot?,
            human: r.human.copied(),
            path: r.path.copied(),
        })
    }
}

/// The robot's capsule axes at `q`.
fn axes(model: &RobotModel, q: &[f64; MAX_DOF]) -> Vec<([f64; 3], [f64; 3])> {
    let mut frames = Frames::new();
    forward_kinematics(model, q, &mut frames);
    let ends = ssl_end_points(model, &frames);
    ends.iter()
        .take(model.ssl.len())
        .map(|(a, b)| (a.0, b.0))
        .collect()
}

/// Points along the stop plan: `q(γ)` for γ from `γ*` to where the plan
/// comes to rest.
fn plan_poses(c: &SafetyCommand, path: &PathMessage, n: usize) -> Vec<[f64; MAX_DOF]> {
    let p = &c.plan;
    let end = p.eval(p.t_star + p.t_s).gamma;
    (0..n)
        .map(|i| {
            let g = p.gamma + (end - p.gamma) * i as f64 / (n - 1).max(1) as f64;
            path.path.eval(g).q
        })
        .collect()
}

/// `x` to 3 decimals with a real minus sign.
fn signed(x: f64) -> String {
    format!("{x:.3}").replacen('-', "−", 1)
}

fn fmt_clearance(c: &SafetyCommand) -> String {
    if c.min_clearance == f64::MAX {
        "nobody seen".into()
    } else if c.min_clearance.is_nan() {
        "none (inputs rejected)".into()
    } else {
        format!("min clearance {} m", signed(c.min_clearance))
    }
}

/// Writes the cell at `chk` to `path`: the robot's capsules at the
/// recorded `q` (through `model`'s kinematics), their safety zones (the
/// robot segment inflated by the command's `r_SZ,k`, which includes the
/// capsule radius `r_v,k`), the what-if zones (dashed) if they differ,
/// the human capsules of the sample the command names, and the stop
/// plan's swept path (capsule axes at 7 points from `γ*` to rest, and the
/// trace of the last capsule's far end).
///
/// # Errors
///
/// [`WhatIfError::Plot`] if drawing fails.
pub fn cell_png(path: &Path, model: &RobotModel, chk: &CellCheck) -> Result<(), WhatIfError> {
    let c = &chk.recorded;
    let robot = axes(model, &chk.robot.q);
    let zone = |cmd: &SafetyCommand| -> Vec<CellCapsule> {
        robot
            .iter()
            .zip(&cmd.radii[..(cmd.num_radii as usize).min(cmd.radii.len())])
            .map(|(&(a, b), &r)| CellCapsule { a, b, radius: r })
            .collect()
    };
    let blue = [31, 119, 180];
    let mut layers = vec![CellLayer::Capsules {
        label: "safety zone r_SZ,k (recorded)".into(),
        color: blue,
        fill: 0.10,
        dashed: false,
        capsules: zone(c),
    }];
    if let Some(w) = &chk.whatif
        && w.radii
            .iter()
            .zip(&c.radii)
            .any(|(x, y)| x.to_bits() != y.to_bits())
    {
        layers.push(CellLayer::Capsules {
            label: "safety zone r_SZ,k (what-if)".into(),
            color: [148, 103, 189],
            fill: 0.0,
            dashed: true,
            capsules: zone(w),
        });
    }
    let mut plan_note = String::from("no stop plan (none verified)");
    if let (1, Some(p)) = (c.plan_valid, &chk.path) {
        let poses = plan_poses(c, p, 7);
        let lines: Vec<Vec<[f64; 3]>> = poses
            .iter()
            .flat_map(|q| axes(model, q))
            .map(|(a, b)| vec![a, b])
            .collect();
        let tip: Vec<[f64; 3]> = plan_poses(c, p, 40)
            .iter()
            .filter_map(|q| axes(model, q).last().map(|s| s.1))
            .collect();
        layers.push(CellLayer::Lines {
            label: "stop plan: capsule axes from γ* to rest".into(),
            color: [44, 160, 44],
            width: 2,
            lines,
        });
        layers.push(CellLayer::Lines {
            label: "stop plan: path of the last capsule's end".into(),
            color: [23, 120, 23],
            width: 4,
            lines: vec![tip],
        });
        let end = c.plan.eval(c.plan.t_star + c.plan.t_s).gamma;
        plan_note = format!(
            "stop plan: γ* {:.4} → {:.4}, t_s {:.3} s{}",
            c.plan.gamma,
            end,
            c.plan.t_s,
            if c.flags & ssm_shm_types::FLAG_FALLBACK != 0 {
                " (fallback)"
            } else {
                ""
            }
        );
    }
    layers.push(CellLayer::Capsules {
        label: "robot capsules (recorded q)".into(),
        color: blue,
        fill: 0.75,
        dashed: false,
        capsules: robot
            .iter()
            .zip(&model.ssl)
            .map(|(&(a, b), s)| CellCapsule {
                a,
                b,
                radius: s.radius,
            })
            .collect(),
    });
    let humans: Vec<CellCapsule> = chk.human.map_or_else(Vec::new, |h| {
        h.capsules[..(h.count as usize).min(h.capsules.len())]
            .iter()
            .map(|k| CellCapsule {
                a: k.a,
                b: k.b,
                radius: k.radius,
            })
            .collect()
    });
    layers.push(CellLayer::Capsules {
        label: format!("human capsules (sample {})", chk.human.map_or(0, |h| h.seq)),
        color: [255, 127, 14],
        fill: 0.65,
        dashed: false,
        capsules: humans,
    });
    let title = format!(
        "t = {:.3} s (CLOCK_MONOTONIC {:.3} s), check {}: {} ({}), {}",
        chk.t,
        ns_to_s(c.stamp_ns),
        c.seq,
        action_name(c),
        reason_name(c),
        fmt_clearance(c)
    );
    let mut subtitle = format!(
        "robot state {} ({}), path {}; {plan_note}",
        chk.robot.seq,
        match chk.robot.mode {
            0 => "following",
            1 => "stopping",
            2 => "stopped",
            _ => "unknown mode",
        },
        c.path_id,
    );
    if let Some(w) = &chk.whatif {
        subtitle.push_str(&format!(
            "; what-if: {} ({}), {}",
            action_name(w),
            reason_name(w),
            fmt_clearance(w)
        ));
    }
    let spec = CellView {
        title,
        subtitle,
        layers,
    };
    cell_view(path, &spec).map_err(plot_err(path))
}
