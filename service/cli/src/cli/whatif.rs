//! `ssm replay FILE…`: the runtime's bit-for-bit replay
//! ([`ssm_runtime::cli::replay`], also `ssmd replay`), and with
//! `--report DIR` a what-if: the recorded inputs replayed open loop with
//! the settings given (`--config`, `--model`, `--payload-max`,
//! `--limits`, `--rate-hz`; none: the recorded ones), every decision set
//! against the recorded one: `DIR/whatif.json` (stops added and removed,
//! episodes, a task-time estimate, radii and `t_s` distributions; see
//! `ssm_runtime::recording::WhatIfReport`), `DIR/timeline.png`, and a
//! short summary on stdout. With `--at TIME` also `DIR/cell_<t>.png`, the
//! cell at the check nearest TIME in three views. The pictures are drawn
//! here, offline ([`crate::picture`]); the runtime draws nothing.

use crate::picture::{self, CellCheck};
use anyhow::Context;
use ssm_runtime::cli::replay::{self as base, Overrides};
use ssm_runtime::recording::{self, Recording, ReplaySettings, WhatIfError, WhatIfRun};
use std::path::{Path, PathBuf};

/// Arguments: the runtime's replay, and the what-if's.
#[derive(clap::Args)]
#[group(skip)]
pub struct Args {
    #[command(flatten)]
    base: base::Args,
    /// Write a what-if report into this folder: whatif.json and
    /// timeline.png (recorded vs the settings given), and print a summary.
    /// The replay is then open loop: the recorded stop plans count as
    /// commanded (the recorded robot executed them), and `mismatches`
    /// counts against that replay.
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Also draw the cell at the check nearest TIME into
    /// `DIR/cell_<t>.png`: seconds since the recording's first check (e.g.
    /// `4.25`), or `mono:` and seconds of CLOCK_MONOTONIC (e.g.
    /// `mono:81234.5`, the clock of every stamp). Needs --report.
    #[arg(
        long,
        value_name = "TIME",
        requires = "report",
        allow_hyphen_values = true
    )]
    at: Option<String>,
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let Some(dir) = &args.report else {
        return base::run(&args.base);
    };
    let rec = Recording::read(&args.base.files)?;
    let s = base::print_files(&rec, &args.base)?;
    whatif(&rec, &args.base, args.at.as_deref(), &s, dir)
}

/// What the settings of `args` change, for titles (`recorded settings`
/// if nothing).
fn overrides(args: &base::Args, s: &ReplaySettings) -> String {
    let mut v = Vec::new();
    if let Some(p) = &args.config {
        v.push(format!(
            "--config {} (human_speed {} m/s)",
            p.file_name().map_or_else(
                || p.display().to_string(),
                |f| f.to_string_lossy().into_owned()
            ),
            s.config.human_speed
        ));
    }
    if let Some(p) = &args.model {
        v.push(format!("--model {}", p.display()));
    }
    if let Some(kg) = args.payload_max {
        v.push(format!("--payload-max {kg} kg"));
    }
    if let Some(l) = &args.limits {
        v.push(format!("--limits {l}"));
    }
    if let Some(r) = args.rate_hz {
        v.push(format!("--rate-hz {r}"));
    }
    if v.is_empty() {
        "the recorded settings".into()
    } else {
        v.join(", ")
    }
}

/// The settings of a replay, described for whatif.json.
fn describe(s: &ReplaySettings, config: &str, model: &str) -> serde_json::Value {
    serde_json::json!({
        "config": config,
        "model": model,
        "model_name": s.model.name,
        "payload_max_kg": s.model.payload.mass_max,
        "limits": s.config.verify.limits.name(),
        "rate_hz": 1.0 / s.config.period,
        "human_speed_m_s": s.config.human_speed,
        "reaction_time_s": s.config.reaction_time,
        "perception_error_m": s.config.perception_error,
    })
}

/// `--at TIME` as ns of CLOCK_MONOTONIC, checked against the recording.
fn at_ns(at: &str, rec: &Recording, period: f64) -> Result<u64, WhatIfError> {
    let (first, last) = match (rec.command.first(), rec.command.last()) {
        (Some(a), Some(b)) => (a.msg.stamp_ns, b.msg.stamp_ns),
        _ => return Err(WhatIfError::NoChecks),
    };
    let bad = || WhatIfError::BadTime(at.to_string());
    let t = at.trim();
    let abs_s = match t.strip_prefix("mono:") {
        Some(m) => m.trim().parse::<f64>().map_err(|_| bad())?,
        None => t.parse::<f64>().map_err(|_| bad())? + first as f64 * 1e-9,
    };
    let slack = period.max(0.0);
    let (lo, hi) = (first as f64 * 1e-9 - slack, last as f64 * 1e-9 + slack);
    if !abs_s.is_finite() || abs_s < lo || abs_s > hi {
        return Err(WhatIfError::OutsideRecording {
            at: at.to_string(),
            span: (last - first) as f64 * 1e-9,
            first: first as f64 * 1e-9,
            last: last as f64 * 1e-9,
        });
    }
    Ok((abs_s * 1e9).round().max(0.0) as u64)
}

/// The command nearest `t_ns` that names a robot state.
fn nearest(rec: &Recording, t_ns: u64) -> Option<usize> {
    rec.command
        .iter()
        .enumerate()
        .filter(|(_, c)| c.msg.state_seq != 0)
        .min_by_key(|(_, c)| c.msg.stamp_ns.abs_diff(t_ns))
        .map(|(i, _)| i)
}

fn fmt_spread(s: &recording::Spread, unit: &str) -> String {
    match (s.p50, s.p99, s.max) {
        (Some(a), Some(b), Some(c)) => format!("{a:.3}/{b:.3}/{c:.3} {unit}"),
        _ => "none".into(),
    }
}

/// The what-if: report, timeline, cell picture, summary.
fn whatif(
    rec: &Recording,
    args: &base::Args,
    at: Option<&str>,
    s: &ReplaySettings,
    dir: &Path,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--report: cannot create {}", dir.display()))?;
    // Check --at before the replay runs.
    let at = at
        .map(|a| {
            let t = at_ns(a, rec, s.config.period)?;
            nearest(rec, t)
                .map(|i| (a, i))
                .ok_or(WhatIfError::NoRobotState(
                    t.saturating_sub(rec.command.first().map_or(0, |c| c.msg.stamp_ns)) as f64
                        * 1e-9,
                ))
        })
        .transpose()?;
    let start_ns = rec.command.first().map_or(0, |c| c.msg.stamp_ns);
    let mut cell: Option<CellCheck> = None;
    let run: WhatIfRun = recording::run_whatif(rec, s, |r| {
        if at.is_some_and(|(_, i)| i == r.index) {
            cell = CellCheck::from_replayed(r, start_ns, true);
        }
    });
    // Open loop with other settings, a changed decision is what the
    // what-if is for: said as differences, not mismatches.
    println!(
        "what-if: the recorded inputs replayed open loop with {}",
        overrides(args, s)
    );
    base::print_replay_as(&run.replay, "differences from the recording");

    let config_src = args
        .config
        .as_ref()
        .map_or_else(|| "recorded".to_string(), |p| p.display().to_string());
    let model_src = args
        .model
        .as_ref()
        .map_or_else(|| "recorded".to_string(), |p| p.display().to_string());
    let recorded_s = base::settings_with(rec, &Overrides::default())?;
    let desc = serde_json::json!({
        "recorded": describe(&recorded_s, "recorded", "recorded"),
        "what_if": describe(s, &config_src, &model_src),
        "what_if_overrides": overrides(args, s),
    });
    let report = recording::whatif_report(rec, &run, desc);
    let json = dir.join("whatif.json");
    recording::write_report(&json, &report)?;
    let name = rec
        .files
        .first()
        .and_then(|f| f.path.file_name())
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    let png = dir.join("timeline.png");
    picture::timeline_png(
        &png,
        &run,
        &format!("{name}: recorded vs what-if ({})", overrides(args, s)),
    )?;
    let st = &report.stops;
    let ep = &report.episodes;
    let tt = &report.task_time;
    println!("what-if: {}", overrides(args, s));
    println!(
        "stop commands: recorded {}, what-if {}",
        st.recorded, st.what_if
    );
    println!("continue to stop: {}", st.continue_to_stop);
    println!("stop to continue: {}", st.stop_to_continue);
    println!("episodes: recorded {}, what-if {}", ep.recorded, ep.what_if);
    println!("episodes added: {}", ep.added);
    println!("episodes removed: {}", ep.removed);
    println!(
        "task time: {:.2} s recorded{}, {:.2} s estimated ({:+.2} s; an estimate, open loop: the motion after a changed decision is not simulated)",
        tt.recorded_s,
        if tt.finished {
            " (from the path's start to its end, as the demo counts it)"
        } else {
            " (the task did not finish in the recording: its span)"
        },
        tt.estimated_s,
        tt.delta_s
    );
    println!(
        "largest radius p50/p99/max: recorded {}, what-if {}",
        fmt_spread(&report.recorded.radius_max_m, "m"),
        fmt_spread(&report.what_if.radius_max_m, "m")
    );
    println!(
        "t_s p50/p99/max: recorded {}, what-if {}",
        fmt_spread(&report.recorded.t_s_s, "s"),
        fmt_spread(&report.what_if.t_s_s, "s")
    );
    println!("report: {}", json.display());
    println!("timeline: {}", png.display());
    if let Some((a, i)) = at {
        let chk = cell.ok_or_else(|| {
            WhatIfError::NoRobotState(
                rec.command[i].msg.stamp_ns.saturating_sub(start_ns) as f64 * 1e-9,
            )
        })?;
        // The geometry of the recorded model (a --model may differ).
        let model = if args.model.is_some() {
            recorded_s.model.clone()
        } else {
            s.model.clone()
        };
        let whatif_given = overrides(args, s) != "the recorded settings";
        let chk = CellCheck {
            whatif: if whatif_given { chk.whatif } else { None },
            ..chk
        };
        let out = dir.join(format!("cell_{:.3}.png", chk.t));
        picture::cell_png(&out, &model, &chk)?;
        println!(
            "cell: {} (--at {a}: check {} at {:.3} s, {} ({}))",
            out.display(),
            chk.recorded.seq,
            chk.t,
            picture::action_name(&chk.recorded),
            picture::reason_name(&chk.recorded)
        );
    }
    Ok(())
}
