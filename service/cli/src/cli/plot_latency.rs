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
    let listed: Vec<(f64, u64)> = serde_json::from_value(v["check_us_histogram"].clone())
        .with_context(|| {
            format!(
                "{}: no `check_us_histogram` (written by ssm serve --report)",
                json.display()
            )
        })?;
    if listed.is_empty() {
        return Ok(None);
    }
    let buckets = with_lower_edges(&listed);
    let p = &v["check_us"];
    let mut lines: Vec<(String, f64)> = ["p50", "p99", "p999", "max"]
        .map(|k| {
            let name = if k == "p999" { "p99.9" } else { k };
            (name.to_owned(), p[k].as_f64().unwrap_or(f64::NAN))
        })
        .to_vec();
    if let Some(period) = v["period_us"].as_f64().filter(|x| *x > 0.0) {
        lines.push(("deadline".to_owned(), period));
    }
    let png = dir.join("service_latency.png");
    ssm_lab::report::latency_histogram(
        &png,
        &format!(
            "ssm serve: compute time per check ({} checks; the deadline is the check period)",
            v["checks"].as_u64().unwrap_or(0)
        ),
        &buckets,
        &lines,
    )
    .with_context(|| format!("drawing {}", png.display()))?;
    Ok(Some(png))
}

/// The daemon lists only the buckets that hold a value, each by its upper
/// edge; a bar spans from the previous listed edge. An empty bucket
/// `(edge, 0)` is put before each listed one whose lower neighbour is not
/// listed, so that each bar is its own bucket
/// (1/[`BUCKETS_PER_DECADE`](ssm_runtime::BUCKETS_PER_DECADE) of a decade).
fn with_lower_edges(listed: &[(f64, u64)]) -> Vec<(f64, u64)> {
    let step = 10f64.powf(1.0 / ssm_runtime::BUCKETS_PER_DECADE);
    let mut out: Vec<(f64, u64)> = Vec::with_capacity(2 * listed.len());
    for &(hi, c) in listed {
        let lo = hi / step;
        if out.last().is_none_or(|&(prev, _)| prev < lo * (1.0 - 1e-9)) {
            out.push((lo, 0));
        }
        out.push((hi, c));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::with_lower_edges;

    #[test]
    fn each_bar_is_its_own_bucket() {
        let step = 10f64.powf(1.0 / 40.0);
        // Two buckets a decade apart: each gets its own lower edge.
        let b = with_lower_edges(&[(10.0, 3), (100.0, 1)]);
        assert_eq!(b.len(), 4);
        assert!((b[0].0 - 10.0 / step).abs() < 1e-9 && b[0].1 == 0);
        assert!((b[2].0 - 100.0 / step).abs() < 1e-9 && b[2].1 == 0);
        // Neighbours: no empty bucket between them.
        let b = with_lower_edges(&[(10.0, 3), (10.0 * step, 2)]);
        assert_eq!(b.len(), 3, "{b:?}");
    }
}
