//! `ssm serve`: the safety service daemon (see `ssm_runtime`).

use crate::{ServeOptions, serve};
use anyhow::Context;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model or robot file (a URDF arm), instead of the settings'
    /// `model`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Service settings; the model file is the settings' `model`, relative
    /// to this file's folder.
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Safety checks per second, instead of the settings' `check.rate_hz`.
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Write `service.json` and `service_latency.png` into this folder at exit.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Prefix of every iceoryx2 service name (several instances, tests).
    #[arg(long, default_value = "")]
    prefix: String,
    /// Stop after this many checks (default: run until SIGINT/SIGTERM).
    #[arg(long, alias = "cycles")]
    checks: Option<u64>,
    /// Seconds between summary log lines.
    #[arg(long, default_value_t = 10.0)]
    log_every: f64,
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let cfg = super::load_config_rate(&args.config, args.rate_hz)?;
    let model = super::model_for(&args.config, &cfg, args.model.as_deref(), None)?;
    let log_every = Duration::try_from_secs_f64(args.log_every)
        .ok()
        .filter(|d| !d.is_zero())
        .context("--log-every must be a positive number of seconds")?;
    let mut opts = ServeOptions::new(cfg, model);
    opts.prefix.clone_from(&args.prefix);
    opts.report_dir.clone_from(&args.report);
    opts.max_checks = args.checks;
    opts.log_every = log_every;
    let report = serve(&opts)?;
    if let Some(dir) = &args.report {
        eprintln!(
            "ssm serve: {} checks, {} deadline misses; report in {}",
            report.checks,
            report.deadline_misses,
            dir.display()
        );
    }
    Ok(())
}
