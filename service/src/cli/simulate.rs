//! `ssm simulate`: the method's reference experiments, with reports.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use ssm_service::sim::experiments::{
    RobustnessCase, SWEEP_BOUNDS, SweepRun, payload_sweep, robustness,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Which experiment.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Experiment {
    /// Robust vs nominal check, torques re-evaluated with parameter sets from the box.
    Robustness,
    /// Payload bound 0 to 1.5 kg: stop times, radii, task time, stops, oracle ratio.
    PayloadSweep,
}

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The experiment.
    #[arg(long, value_enum)]
    experiment: Experiment,
    /// Runs (per case or per payload bound).
    #[arg(long, default_value_t = 100)]
    sims: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder.
    #[arg(long, default_value = "report/sim")]
    out: PathBuf,
    /// Parameter sets per run for the robustness re-evaluation.
    #[arg(long, default_value_t = 100)]
    param_sets: usize,
    /// Service settings.
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
}

fn progress(n: usize) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}")
    {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

fn write_json(path: &Path, v: &serde_json::Value) -> anyhow::Result<()> {
    std::fs::write(path, serde_json::to_string_pretty(v)? + "\n")
        .with_context(|| format!("writing {}", path.display()))
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let cfg = super::load_config(&args.config)?;
    let model_path = super::model_path(&args.config, &cfg);
    let model = super::load_model(&model_path, None)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let started = std::time::Instant::now();
    match args.experiment {
        Experiment::Robustness => {
            let pb = progress(2 * args.sims);
            let cases = robustness(&model, &cfg, args.sims, args.param_sets, args.seed, &|| {
                pb.inc(1)
            })
            .map_err(|e| anyhow::anyhow!("scenario: {e:?}"))?;
            pb.finish_and_clear();
            write_robustness(&args.out, &cases)?;
        }
        Experiment::PayloadSweep => {
            let pb = progress(SWEEP_BOUNDS.len() * args.sims);
            let runs = payload_sweep(&model, &cfg, args.sims, args.seed, &|| pb.inc(1))
                .map_err(|e| anyhow::anyhow!("scenario: {e:?}"))?;
            pb.finish_and_clear();
            write_sweep(&args.out, &runs, args.sims)?;
            super::simulate_plots::sweep_plots(&args.out, &runs, &model, &cfg, args.seed)?;
        }
    }
    eprintln!(
        "ssm simulate: done in {:.1} s, results in {}",
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn write_robustness(out: &Path, cases: &[RobustnessCase]) -> anyhow::Result<()> {
    let js: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| {
            serde_json::json!({
                "name": c.name, "sims": c.sims, "violating_sims": c.violating_sims,
                "violation_rate": c.violation_rate,
                "max_torque_ratio": {"median": median(&c.max_torque_ratios),
                                     "max": c.max_torque_ratios.iter().copied().fold(f64::NAN, f64::max)},
                "unfinished_sims": c.unfinished,
            })
        })
        .collect();
    write_json(
        &out.join("results.json"),
        &serde_json::json!({"experiment": "robustness", "cases": js}),
    )?;
    super::simulate_plots::robustness_plot(out, cases)?;
    for c in cases {
        println!(
            "{:8} sims {:4}  violating {:4} ({:5.1} %)  max |tau|/tau_max median {:.3} max {:.3}",
            c.name,
            c.sims,
            c.violating_sims,
            100.0 * c.violation_rate,
            median(&c.max_torque_ratios),
            c.max_torque_ratios.iter().copied().fold(f64::NAN, f64::max)
        );
    }
    Ok(())
}

fn write_sweep(out: &Path, runs: &[SweepRun], sims: usize) -> anyhow::Result<()> {
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(out.join("runs.csv"))
            .with_context(|| format!("writing {}", out.display()))?,
    );
    writeln!(
        csv,
        "payload_bound_kg,sim,mean_stop_time_s,mean_radius_1_m,mean_radius_2_m,mean_radius_3_m,mean_radius_4_m,task_time_s,stops,oracle_ratio,fallbacks"
    )?;
    for r in runs {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.payload_bound_kg,
            r.sim,
            r.mean_stop_time_s,
            r.mean_radius_m[0],
            r.mean_radius_m[1],
            r.mean_radius_m[2],
            r.mean_radius_m[3],
            r.task_time_s,
            r.stops,
            r.oracle_ratio,
            r.fallbacks
        )?;
    }
    csv.flush()?;
    let mut rows = Vec::new();
    println!(
        "| payload bound [kg] | mean stop time [ms] | mean radius 1..4 [m] | mean task time [s] | mean stops | robust/oracle |"
    );
    println!("|---|---|---|---|---|---|");
    for b in SWEEP_BOUNDS {
        let rs: Vec<&SweepRun> = runs.iter().filter(|r| r.payload_bound_kg == b).collect();
        let radius: Vec<f64> = (0..4)
            .map(|k| mean(rs.iter().map(|r| r.mean_radius_m[k])))
            .collect();
        let row = serde_json::json!({
            "payload_bound_kg": b, "sims": sims,
            "mean_stop_time_s": mean(rs.iter().map(|r| r.mean_stop_time_s)),
            "mean_radius_m": radius,
            "mean_task_time_s": mean(rs.iter().map(|r| r.task_time_s)),
            "mean_stops": mean(rs.iter().map(|r| f64::from(r.stops))),
            "mean_oracle_ratio": mean(rs.iter().map(|r| r.oracle_ratio)),
            "unfinished_sims": rs.iter().filter(|r| !r.task_time_s.is_finite()).count(),
        });
        println!(
            "| {:.2} | {:.2} | {:.3} {:.3} {:.3} {:.3} | {:.2} | {:.2} | {:.3} |",
            b,
            1e3 * row["mean_stop_time_s"].as_f64().unwrap_or(f64::NAN),
            radius[0],
            radius[1],
            radius[2],
            radius[3],
            row["mean_task_time_s"].as_f64().unwrap_or(f64::NAN),
            row["mean_stops"].as_f64().unwrap_or(f64::NAN),
            row["mean_oracle_ratio"].as_f64().unwrap_or(f64::NAN)
        );
        rows.push(row);
    }
    write_json(
        &out.join("results.json"),
        &serde_json::json!({"experiment": "payload-sweep", "rows": rows}),
    )
}
