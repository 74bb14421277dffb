//! `ssmd replay FILE…` (and `ssm replay`): the pure check re-run on every
//! recorded check's inputs, with the recorded settings and model unless
//! overridden; every command compared bit for bit (see
//! [`crate::recording`] for the rules). Prints `mismatches: N` on a line
//! of its own.
//!
//! The what-if (`ssm replay --report DIR`: whatif.json and its pictures)
//! is the offline `ssm`'s, built on [`settings`], [`print_files`] and
//! [`print_replay`] here.

use crate::recording::{self, Recording, ReplaySettings, meta};
use anyhow::Context;
use std::path::{Path, PathBuf};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (the files of a rotated series in order).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Settings instead of the recorded ones.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Model or robot file instead of the recorded one.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// `check.rate_hz` instead of the recorded one (or the override the
    /// recording names).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// Payload mass bound in kg instead of the model's.
    #[arg(long)]
    pub payload_max: Option<f64>,
    /// The limit set the stop time is verified against, `all` or `torque`,
    /// instead of the settings' `stop_time.limits`.
    #[arg(long)]
    pub limits: Option<String>,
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
///
/// # Errors
///
/// A file that cannot be read or validated, or a recording without
/// the settings or model it needs.
pub fn settings(rec: &Recording, args: &Args) -> anyhow::Result<ReplaySettings> {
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
pub struct Overrides<'a> {
    /// Settings file.
    pub config: Option<&'a Path>,
    /// Model or robot file.
    pub model: Option<&'a Path>,
    /// `check.rate_hz`.
    pub rate_hz: Option<f64>,
    /// Payload mass bound, kg.
    pub payload_max: Option<f64>,
    /// Limit set name.
    pub limits: Option<&'a str>,
}

/// The recorded settings and model with `args` in their place.
///
/// # Errors
///
/// As [`settings`].
pub fn settings_with(rec: &Recording, args: &Overrides<'_>) -> anyhow::Result<ReplaySettings> {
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
        if ssm_model::robot_file::is_robot_file(text) {
            let file: ssm_model::robot_file::RobotFile =
                toml::from_str(text).context("the recorded robot file")?;
            let urdf = rec
                .meta(meta::URDF, meta::TEXT)
                .context("the recording holds no URDF (ssm.urdf); give --model")?;
            let urdf_path = rec.meta(meta::URDF, meta::PATH).unwrap_or("robot.urdf");
            ssm_model::robot_file::build(&file, urdf, urdf_path)
                .context("the recorded robot file")?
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
///
/// # Errors
///
/// A recording that cannot be read, or settings that cannot be built.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let rec = Recording::read(&args.files)?;
    let s = print_files(&rec, args)?;
    let r = recording::replay(&rec, &s);
    print_replay(&r);
    Ok(())
}

/// Print the files and inputs of `rec` and build the replay's settings.
///
/// # Errors
///
/// As [`settings`].
pub fn print_files(rec: &Recording, args: &Args) -> anyhow::Result<ReplaySettings> {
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
    let s = settings(rec, args)?;
    println!(
        "inputs: {} robot states, {} path messages, {} human samples, {} commands",
        rec.robot.len(),
        rec.path.len(),
        rec.human.len(),
        rec.command.len()
    );
    Ok(s)
}

/// The replay's lines (`mismatches: N` last).
pub fn print_replay(r: &recording::ReplayReport) {
    print_replay_as(r, "mismatches");
}

/// The replay's lines with the last one named `last` (`mismatches`, or
/// for a what-if `differences from the recording`).
pub fn print_replay_as(r: &recording::ReplayReport, last: &str) {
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
    println!("{last}: {}", r.mismatches);
}
