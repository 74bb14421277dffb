//! The runtime's subcommands (`ssmd serve|record|replay`; the same
//! subcommands of `ssm`), and the loading of settings and model files
//! they share with the offline tools.

pub mod record;
pub mod replay;
pub mod serve;

use anyhow::Context;
use ssm_core::RobotModel;
use std::path::Path;

/// Load the model file and apply a payload override.
pub fn load_model(
    path: &Path,
    named_by: &str,
    payload_max: Option<f64>,
) -> anyhow::Result<RobotModel> {
    let (model, notes) = ssm_model::files::load_model_with_notes(path)
        .with_context(|| format!("robot model (named by {named_by})"))?;
    if let Some(n) = notes {
        say_notes(path, &n, payload_max.unwrap_or(model.payload.mass_max));
    }
    match payload_max {
        Some(kg) => model.with_payload_max(kg).context("--payload-max"),
        None => Ok(model),
    }
}

/// An error and its causes on one line, each said once: a cause whose
/// text the line already holds (an error that prints its source, as
/// `cannot read F: No such file`, then the source itself) is left out.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if s.is_empty() || out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out
}

/// Say what loading a robot file left out: ignored joints, and the mass
/// beyond the tip (a warning when the payload bound does not cover it).
fn say_notes(path: &Path, n: &ssm_model::LoadNotes, payload_max: f64) {
    for j in &n.ignored_joints {
        tracing::info!(
            "{}: joint \"{j}\" moves a branch off the base; ignored (it cannot move the arm)",
            path.display()
        );
    }
    if n.beyond_tip.is_empty() {
        return;
    }
    let what = format!(
        "{}: {} link(s) beyond tip_link ({}) weigh {:.3} kg and are not the arm's: the payload \
         bound must cover them",
        path.display(),
        n.beyond_tip.len(),
        n.beyond_tip.join(", "),
        n.mass_beyond_tip
    );
    if n.mass_beyond_tip > payload_max {
        tracing::warn!("{what}, and payload.mass_max = {payload_max} kg does not");
    } else {
        tracing::info!("{what} (payload.mass_max = {payload_max} kg)");
    }
}

/// What named the model file: `--model` or the settings' `model` key.
pub fn model_named_by(config: &Path, flag: bool) -> String {
    if flag {
        "--model".to_string()
    } else {
        format!("`model` in {}", config.display())
    }
}

/// Load the service settings.
pub fn load_config(path: &Path) -> anyhow::Result<ssm_core::config::ServiceConfig> {
    ssm_model::files::load_config(path).context("service settings (named by --config)")
}

/// Load the service settings with `check.rate_hz` replaced by `rate_hz`
/// (if given), validated as if written in the file.
pub fn load_config_rate(
    path: &Path,
    rate_hz: Option<f64>,
) -> anyhow::Result<ssm_core::config::ServiceConfig> {
    let Some(rate) = rate_hz else {
        return load_config(path);
    };
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "service settings (named by --config): cannot read {}",
            path.display()
        )
    })?;
    let mut raw: ssm_core::config::RawServiceConfig = toml::from_str(&text)
        .map_err(|e| ssm_core::config::ConfigError::Format(e.to_string()))
        .with_context(|| format!("loading {}", path.display()))?;
    raw.check.rate_hz = rate;
    ssm_core::config::ServiceConfig::from_raw(&raw)
        .with_context(|| format!("{} with --rate-hz {rate}", path.display()))
}

/// The model file the settings name, relative to the settings' folder.
pub fn model_path(config: &Path, cfg: &ssm_core::config::ServiceConfig) -> std::path::PathBuf {
    config
        .parent()
        .unwrap_or_else(|| Path::new("."))
        .join(&cfg.model)
}

/// The robot model: `--model` if given, else the settings' `model` key
/// (relative to the settings file); with a payload override.
pub fn model_for(
    config: &Path,
    cfg: &ssm_core::config::ServiceConfig,
    flag: Option<&Path>,
    payload_max: Option<f64>,
) -> anyhow::Result<RobotModel> {
    let path = flag.map_or_else(|| model_path(config, cfg), Path::to_path_buf);
    load_model(&path, &model_named_by(config, flag.is_some()), payload_max)
}

/// A limit set named on the command line (`all` or `torque`).
pub fn parse_limits(name: &str) -> anyhow::Result<ssm_core::stop::LimitSet> {
    ssm_core::stop::LimitSet::parse(name)
        .ok_or_else(|| anyhow::anyhow!("--limits {name}: must be `all` or `torque`"))
}

#[cfg(test)]
mod tests {
    use super::error_text;

    #[test]
    fn a_cause_already_said_is_not_said_again() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file (os error 2)");
        let e = anyhow::Error::new(ssm_model::RobotFileError::Io {
            path: "nope.urdf".into(),
            source: io,
        })
        .context("robot model (named by --model)");
        assert_eq!(
            error_text(&e),
            "robot model (named by --model): cannot read nope.urdf: No such file (os error 2)"
        );
        // The alternate form says the OS error twice; this is what it fixes.
        assert_eq!(format!("{e:#}").matches("os error 2").count(), 2);
    }
}
