//! `ssm plot-latency DIR`: draw `DIR/service_latency.png`, the compute
//! time per check, from the `check_us_histogram` of the `DIR/service.json`
//! that `ssm serve --report DIR` (or `ssmd serve`) wrote. The daemon
//! draws no picture itself: plotting stays out of what runs beside the
//! robot.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The report folder holding `service.json`.
    dir: PathBuf,
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let out = draw(&args.dir)?;
    match out {
        Some(p) => println!("{}", p.display()),
        None => println!(
            "no check recorded in {}: nothing to draw",
            args.dir.display()
        ),
    }
    Ok(())
}

/// Draw `dir/service_latency.png` from `dir/service.json`; `None` when the
/// report holds no check.
///
/// # Errors
///
/// A report that cannot be read or lacks the histogram, or a figure that
/// cannot be drawn.
pub fn draw(dir: &Path) -> anyhow::Result<Option<PathBuf>> {
    let json = dir.join("service.json");
    let text = std::fs::read_to_string(&json)
        .with_context(|| format!("cannot read {}", json.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", json.display()))?;
    let buckets: Vec<(f64, u64)> = serde_json::from_value(v["check_us_histogram"].clone())
        .with_context(|| {
            format!(
                "{}: no `check_us_histogram` (written by ssm serve --report)",
                json.display()
            )
        })?;
    if buckets.is_empty() {
        return Ok(None);
    }
    let p = &v["check_us"];
    let lines = ["p50", "p99", "p999", "max"].map(|k| {
        let name = if k == "p999" { "p99.9" } else { k };
        (name.to_owned(), p[k].as_f64().unwrap_or(f64::NAN))
    });
    let png = dir.join("service_latency.png");
    ssm_lab::report::latency_histogram(
        &png,
        &format!(
            "ssm serve: compute time per check ({} checks)",
            v["checks"].as_u64().unwrap_or(0)
        ),
        &buckets,
        &lines,
    )
    .with_context(|| format!("drawing {}", png.display()))?;
    Ok(Some(png))
}
