//! `ssm record`: the flight recorder, a process of its own beside the
//! service (see `ssm_runtime::recording`).

#[cfg(feature = "view")]
use crate::recording::scene::{LiveView, ViewOptions};
use crate::recording::{self, RecordOptions, meta};
use anyhow::Context;
use std::path::{Path, PathBuf};
#[cfg(feature = "view")]
use std::sync::Arc;
use std::time::Duration;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Prefix of every iceoryx2 service name (the service's `--prefix`).
    #[arg(long, default_value = "")]
    prefix: String,
    /// The recording: FILE.mcap, or FILE-0001.mcap, FILE-0002.mcap, …
    /// with --rotate-mb or --rotate-s.
    #[arg(long)]
    out: PathBuf,
    /// The settings the service runs with (`ssm serve --config`): stored
    /// in the recording (text and SHA-256) for the replay.
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// The model the service runs with (`ssm serve --model`), instead of
    /// the settings' `model`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The service's `--rate-hz`, if it was given one.
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Start a new file when one reaches this many MB (10⁶ bytes).
    #[arg(long)]
    rotate_mb: Option<f64>,
    /// Start a new file when one is this many seconds old.
    #[arg(long)]
    rotate_s: Option<f64>,
    /// Finish a chunk and hand it to the OS at least this often, s (what
    /// a `kill -9` may lose).
    #[arg(long, default_value_t = 0.25)]
    flush_s: f64,
    /// Stop after this many seconds (default: until SIGINT/SIGTERM).
    #[arg(long)]
    seconds: Option<f64>,
    /// Write the summary (counts, gaps per channel, CPU time) as JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Also write the Foxglove view beside the raw channels: per command
    /// a `foxglove.SceneUpdate` (capsules, zones coloured by the
    /// decision, humans, the reason), the model's `foxglove.FrameTransforms`
    /// and a JSON check record for plots (docs/foxglove.md).
    #[arg(long)]
    foxglove: bool,
    /// Serve the same view live over Foxglove's WebSocket protocol on
    /// 127.0.0.1 (Foxglove: Open connection, ws://127.0.0.1:PORT).
    #[arg(long)]
    live: bool,
    /// Port of --live (0: any free one; the one taken is printed).
    #[arg(long, default_value_t = 8765)]
    port: u16,
}

fn read(path: &Path, what: &str) -> anyhow::Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("{what}: cannot read {}", path.display()))
}

fn positive(v: Option<f64>, flag: &str) -> anyhow::Result<Option<Duration>> {
    v.map(|s| {
        Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .with_context(|| format!("{flag} must be a positive number"))
    })
    .transpose()
}

/// The metadata of the settings, the model and (for a robot file) its
/// URDF, as the service would load them, and the model; fails as `ssm
/// serve` would.
pub fn sources_and_model(
    config: &Path,
    model: Option<&Path>,
    rate_hz: Option<f64>,
) -> anyhow::Result<(Vec<mcap::records::Metadata>, ssm_core::RobotModel)> {
    let cfg = super::load_config_rate(config, rate_hz)?;
    let robot = super::model_for(config, &cfg, model, None)?;
    let text = read(config, "--config")?;
    let rate = rate_hz.map_or_else(String::new, |r| r.to_string());
    let mut out = vec![recording::source_metadata(
        meta::CONFIG,
        config,
        &text,
        &[(meta::RATE_HZ, rate)],
    )];
    let model_path = model.map_or_else(|| super::model_path(config, &cfg), Path::to_path_buf);
    let model_text = read(&model_path, "model")?;
    let robot_file = ssm_model::robot_file::is_robot_file(&model_text);
    out.push(recording::source_metadata(
        meta::MODEL,
        &model_path,
        &model_text,
        &[
            (
                "kind",
                if robot_file { "robot file" } else { "dh" }.to_owned(),
            ),
            ("named_by", super::model_named_by(config, model.is_some())),
        ],
    ));
    if robot_file {
        let s = ssm_model::robot_file::read_sources(&model_text, &model_path)
            .with_context(|| format!("robot file {}", model_path.display()))?;
        out.push(recording::source_metadata(
            meta::URDF,
            &s.urdf_path,
            &s.urdf,
            &[],
        ));
    }
    Ok((out, robot))
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let (sources, model) = sources_and_model(&args.config, args.model.as_deref(), args.rate_hz)?;
    #[cfg(not(feature = "view"))]
    {
        let _ = model;
        anyhow::ensure!(
            !(args.foxglove || args.live),
            "--foxglove/--live: this recorder (ssmd) is built without the Foxglove view; \
             record with `ssm record --foxglove` (the raw channels are the same)"
        );
    }
    #[cfg(feature = "view")]
    let live = if args.live {
        let l = LiveView::start("127.0.0.1", args.port).context("--live")?;
        eprintln!(
            "ssm record: live view at ws://127.0.0.1:{} (Foxglove: Open connection, Foxglove WebSocket)",
            l.port()
        );
        Some(Arc::new(l))
    } else {
        None
    };
    #[cfg(feature = "view")]
    let view = (args.foxglove || live.is_some()).then(|| ViewOptions {
        model,
        in_file: args.foxglove,
        live: live.clone(),
    });
    let opts = RecordOptions {
        prefix: args.prefix.clone(),
        out: args.out.clone(),
        sources,
        rotate_bytes: args
            .rotate_mb
            .map(|mb| {
                anyhow::ensure!(mb > 0.0 && mb.is_finite(), "--rotate-mb must be positive");
                Ok((mb * 1e6) as u64)
            })
            .transpose()?,
        rotate_after: positive(args.rotate_s, "--rotate-s")?,
        flush: positive(Some(args.flush_s), "--flush-s")?.unwrap_or(Duration::from_millis(250)),
        duration: positive(args.seconds, "--seconds")?,
        #[cfg(feature = "view")]
        view,
    };
    let result = recording::record(&opts);
    drop(opts);
    #[cfg(feature = "view")]
    if let Some(l) = live.and_then(|l| Arc::try_unwrap(l).ok()) {
        l.stop();
    }
    let s = result?;
    for (t, c) in &s.channels {
        eprintln!(
            "ssm record: {t}: {} messages, {} lost (sequence gaps), {} sessions, buffer {}",
            c.messages, c.gaps, c.sessions, c.buffer
        );
    }
    eprintln!(
        "ssm record: {:.1} s, CPU {:.2} s ({:.1} %), {} not written, {} write errors; files: {}",
        s.seconds,
        s.cpu_s,
        100.0 * s.cpu_s / s.seconds.max(1e-9),
        s.not_written,
        s.write_errors,
        s.files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if args.foxglove || args.live {
        eprintln!(
            "ssm record: Foxglove view of {} commands ({} not encoded)",
            s.scenes, s.scene_errors
        );
    }
    if let Some(p) = &args.summary {
        let text = serde_json::to_string_pretty(&s)?;
        std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
