//! `ssm replay FILE…`: the pure check re-run on every recorded check's
//! inputs, with the recorded settings and model unless overridden; every
//! command compared bit for bit (see `ssm_daemon::recording` for the
//! rules). Prints `mismatches: N` on a line of its own.
//!
//! With `--report DIR`, a what-if: the recorded inputs replayed open loop
//! with the settings given (`--config`, `--model`, `--payload-max`,
//! `--limits`, `--rate-hz`; none: the recorded ones), every decision set
//! against the recorded one: `DIR/whatif.json` (stops added and removed,
//! episodes, a task-time estimate, radii and `t_s` distributions; see
//! `ssm_daemon::recording::WhatIfReport`), `DIR/timeline.png`, and a
//! short summary on stdout. With `--at TIME` also `DIR/cell_<t>.png`, the
//! cell at the check nearest TIME in three views.

use anyhow::Context;
use ssm_daemon::recording::{
    self, CellCheck, Recording, ReplaySettings, WhatIfError, WhatIfRun, meta,
};
use std::path::{Path, PathBuf};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (the files of a rotated series in order).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Settings instead of the recorded ones.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Model or robot file instead of the recorded one.
    #[arg(long)]
    model: Option<PathBuf>,
    /// `check.rate_hz` instead of the recorded one (or the override the
    /// recording names).
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Payload mass bound in kg instead of the model's.
    #[arg(long)]
    payload_max: Option<f64>,
    /// The limit set the stop time is verified against, `all` or `torque`,
    /// instead of the settings' `stop_time.limits`.
    #[arg(long)]
    limits: Option<String>,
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

/// The settings from `text` with `check.rate_hz` replaced by `rate`.
fn config_from_text(
    text: &str,
    rate: Option<f64>,
) -> anyhow::Result<ssm_core::config::ServiceConfig> {
    let Some(rate) = rate else {
        return Ok(ssm_core::config::ServiceConfig::from_toml_str(text)?);
    };
    let mut raw: ssm_core::config::RawServiceConfig =
        toml::from_str(text).map_err(|e| ssm_core::config::ConfigError::Format(e.to_string()))?;
    raw.check.rate_hz = rate;
    Ok(ssm_core::config::ServiceConfig::from_raw(&raw)?)
}

/// The settings of `args`: the recorded ones with its overrides.
fn settings(rec: &Recording, args: &Args) -> anyhow::Result<ReplaySettings> {
    settings_with(
        rec,
        &Overrides {
            config: args.config.as_deref(),
            model: args.model.as_deref(),
            rate_hz: args.rate_hz,
            payload_max: args.payload_max,
            limits: args.limits.as_deref(),
        },
    )
}

/// What replaces the recorded settings (nothing: the recorded ones).
#[derive(Default)]
struct Overrides<'a> {
    config: Option<&'a Path>,
    model: Option<&'a Path>,
    rate_hz: Option<f64>,
    payload_max: Option<f64>,
    limits: Option<&'a str>,
}

fn settings_with(rec: &Recording, args: &Overrides<'_>) -> anyhow::Result<ReplaySettings> {
    let recorded_rate = rec
        .meta(meta::CONFIG, meta::RATE_HZ)
        .filter(|s| !s.is_empty())
        .map(str::parse::<f64>)
        .transpose()
        .context("the recording's rate_hz")?;
    let rate = args.rate_hz.or(recorded_rate);
    let config = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("--config: cannot read {}", p.display()))?;
            config_from_text(&text, rate).with_context(|| format!("--config {}", p.display()))?
        }
        None => {
            let text = rec
                .meta(meta::CONFIG, meta::TEXT)
                .context("the recording holds no settings (ssm.config); give --config")?;
            config_from_text(text, rate).context("the recorded settings")?
        }
    };
    let mut config = config;
    if let Some(l) = args.limits {
        config.verify.limits = super::parse_limits(l)?;
    }
    let model = match &args.model {
        Some(p) => super::load_model(p, "--model", args.payload_max)?,
        None => recorded_model(rec, args.payload_max)?,
    };
    Ok(ReplaySettings { config, model })
}

/// The recorded model, with a payload override.
fn recorded_model(
    rec: &Recording,
    payload_max: Option<f64>,
) -> anyhow::Result<ssm_core::RobotModel> {
    let model = {
        let text = rec
            .meta(meta::MODEL, meta::TEXT)
            .context("the recording holds no model (ssm.model); give --model")?;
        if ssm_lab::robot_file::is_robot_file(text) {
            let file: ssm_lab::robot_file::RobotFile =
                toml::from_str(text).context("the recorded robot file")?;
            let urdf = rec
                .meta(meta::URDF, meta::TEXT)
                .context("the recording holds no URDF (ssm.urdf); give --model")?;
            let urdf_path = rec.meta(meta::URDF, meta::PATH).unwrap_or("robot.urdf");
            ssm_lab::robot_file::build(&file, urdf, urdf_path).context("the recorded robot file")?
        } else {
            ssm_core::RobotModel::from_toml_str(text).context("the recorded model")?
        }
    };
    match payload_max {
        Some(kg) => model.with_payload_max(kg).context("--payload-max"),
        None => Ok(model),
    }
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let rec = Recording::read(&args.files)?;
    for f in &rec.files {
        println!(
            "file: {} ({} messages{})",
            f.path.display(),
            f.messages,
            if f.truncated {
                ", cut short: read up to its last whole chunk"
            } else {
                ""
            }
        );
    }
    let s = settings(&rec, args)?;
    println!(
        "inputs: {} robot states, {} path messages, {} human samples, {} commands",
        rec.robot.len(),
        rec.path.len(),
        rec.human.len(),
        rec.command.len()
    );
    if let Some(dir) = &args.report {
        return whatif(&rec, args, &s, dir);
    }
    let r = recording::replay(&rec, &s);
    print_replay(&r);
    Ok(())
}

/// The replay's lines (`mismatches: N` last).
fn print_replay(r: &recording::ReplayReport) {
    for m in &r.first {
        println!(
            "mismatch: command seq {} (state {}, path {}, human {}): {}",
            m.recorded.seq,
            m.recorded.state_seq,
            m.recorded.path_id,
            m.recorded.human_seq,
            m.fields.join(", ")
        );
    }
    println!("sessions: {}", r.sessions);
    println!("unsynced: {}", r.unsynced);
    println!("missing inputs: {}", r.missing_inputs);
    println!("path inferred: {}", r.path_inferred);
    println!("compared: {}", r.compared);
    println!(
        "replay: {:.3} s, {:.0} checks/s",
        r.seconds,
        r.commands as f64 / r.seconds.max(1e-9)
    );
    println!("mismatches: {}", r.mismatches);
}

/// What the settings of `args` change, for titles (`recorded settings`
/// if nothing).
fn overrides(args: &Args, s: &ReplaySettings) -> String {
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
fn whatif(rec: &Recording, args: &Args, s: &ReplaySettings, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--report: cannot create {}", dir.display()))?;
    // Check --at before the replay runs.
    let at = args
        .at
        .as_deref()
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
    print_replay(&run.replay);

    let config_src = args
        .config
        .as_ref()
        .map_or_else(|| "recorded".to_string(), |p| p.display().to_string());
    let model_src = args
        .model
        .as_ref()
        .map_or_else(|| "recorded".to_string(), |p| p.display().to_string());
    let recorded_s = settings_with(rec, &Overrides::default())?;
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
    recording::timeline_png(
        &png,
        &run,
        &format!("{name}: recorded vs what-if ({})", overrides(args, s)),
    )?;
    let st = &report.stops;
    let ep = &report.episodes;
    let tt = &report.task_time;
    println!("what-if: {}", overrides(args, s));
    println!(
        "stop checks: recorded {}, what-if {}",
        st.recorded, st.what_if
    );
    println!("continue to stop: {}", st.continue_to_stop);
    println!("stop to continue: {}", st.stop_to_continue);
    println!("episodes: recorded {}, what-if {}", ep.recorded, ep.what_if);
    println!("episodes added: {}", ep.added);
    println!("episodes removed: {}", ep.removed);
    println!(
        "task time: {:.2} s recorded, {:.2} s estimated ({:+.2} s; an estimate, open loop: the motion after a changed decision is not simulated)",
        tt.recorded_s, tt.estimated_s, tt.delta_s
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
        recording::cell_png(&out, &model, &chk)?;
        println!(
            "cell: {} (--at {a}: check {} at {:.3} s, {} ({}))",
            out.display(),
            chk.recorded.seq,
            chk.t,
            recording::action_name(&chk.recorded),
            recording::reason_name(&chk.recorded)
        );
    }
    Ok(())
}
