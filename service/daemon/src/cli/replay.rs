//! `ssm replay FILE…`: the pure check re-run on every recorded check's
//! inputs, with the recorded settings and model unless overridden; every
//! command compared bit for bit (see `ssm_daemon::recording` for the
//! rules). Prints `mismatches: N` on a line of its own.

use anyhow::Context;
use ssm_daemon::recording::{self, Recording, ReplaySettings, meta};
use std::path::PathBuf;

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

fn settings(rec: &Recording, args: &Args) -> anyhow::Result<ReplaySettings> {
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
    let model = match &args.model {
        Some(p) => super::load_model(p, "--model", None)?,
        None => {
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
                ssm_lab::robot_file::build(&file, urdf, urdf_path)
                    .context("the recorded robot file")?
            } else {
                ssm_core::RobotModel::from_toml_str(text).context("the recorded model")?
            }
        }
    };
    Ok(ReplaySettings { config, model })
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
    let r = recording::replay(&rec, &s);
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
    Ok(())
}
