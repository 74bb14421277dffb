//! `ssm simulate`: the method's reference experiments, with reports.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use ssm_lab::sim::experiments::{
    RobustnessCase, RunTimes, SWEEP_BOUNDS, SweepRun, payload_sweep, robustness,
};
use ssm_testkit::scenario::Spread;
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

/// Where the waypoints of the tasks are drawn.
#[derive(Clone, Copy, Debug, Default, clap::ValueEnum)]
pub enum Waypoints {
    /// Uniform over each joint's range, 5 % inside the limits (the reference).
    #[default]
    JointRange,
    /// Within 1 rad of the ready pose (the former reference).
    AroundReady,
}

impl Waypoints {
    /// The draw.
    pub fn spread(self) -> Spread {
        match self {
            Waypoints::JointRange => Spread::joint_range(),
            Waypoints::AroundReady => Spread::around_ready(1.0),
        }
    }

    /// Its name in the reports.
    pub fn label(self) -> &'static str {
        match self {
            Waypoints::JointRange => "joint-range",
            Waypoints::AroundReady => "around-ready",
        }
    }
}

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model or robot file (a URDF arm), instead of the settings'
    /// `model`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The experiment.
    #[arg(long, value_enum)]
    experiment: Experiment,
    /// Runs (per case or per payload bound), at least 1.
    #[arg(long, default_value_t = 100, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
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
    /// Limit set the stops are verified against: `all` or `torque` (the
    /// method as published); default: the settings' `stop_time.limits`.
    #[arg(long)]
    limits: Option<String>,
    /// Where the tasks' waypoints are drawn.
    #[arg(long, value_enum, default_value_t = Waypoints::JointRange)]
    waypoints: Waypoints,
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
    let mut cfg = super::load_config(&args.config)?;
    if let Some(l) = &args.limits {
        cfg.verify.limits = super::parse_limits(l)?;
    }
    let model = super::model_for(&args.config, &cfg, args.model.as_deref(), None)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let started = std::time::Instant::now();
    let spread = args.waypoints.spread();
    match args.experiment {
        Experiment::Robustness => {
            let pb = progress(2 * args.sims);
            let cases = robustness(
                &model,
                &cfg,
                spread,
                args.sims,
                args.param_sets,
                args.seed,
                &|| pb.inc(1),
            )
            .map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
            pb.finish_and_clear();
            write_robustness(
                &args.out,
                &cases,
                args.waypoints.label(),
                cfg.verify.limits.name(),
                args.param_sets,
            )?;
        }
        Experiment::PayloadSweep => {
            let pb = progress(SWEEP_BOUNDS.len() * args.sims);
            let runs = payload_sweep(&model, &cfg, spread, args.sims, args.seed, &|| pb.inc(1))
                .map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
            pb.finish_and_clear();
            write_sweep(
                &args.out,
                &runs,
                args.sims,
                args.waypoints.label(),
                cfg.verify.limits.name(),
            )?;
            super::simulate_plots::sweep_plots(&args.out, &runs, &model, &cfg, spread, args.seed)?;
        }
    }
    eprintln!(
        "ssm simulate: done in {:.1} s, results in {}",
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

/// Means over runs of the time a run spends in each phase: `time_*_s`
/// and their fractions of the task time (mean of the per-run fractions).
fn time_means<'a>(runs: impl Iterator<Item = &'a RunTimes> + Clone) -> serde_json::Value {
    serde_json::json!({
        "mean_task_time_s": mean(runs.clone().map(|r| r.task_time_s)),
        "mean_stops": mean(runs.clone().map(|r| f64::from(r.stops))),
        "mean_stop_time_ms": 1e3 * mean(runs.clone().map(|r| r.mean_stop_time_s)),
        "fallbacks": runs.clone().map(|r| u64::from(r.fallbacks)).sum::<u64>(),
        "mean_time_stopping_s": mean(runs.clone().map(|r| r.phase_times.stop)),
        "mean_time_at_rest_s": mean(runs.clone().map(|r| r.phase_times.rest)),
        "mean_time_restarting_s": mean(runs.clone().map(|r| r.phase_times.restart)),
        "mean_stopping_fraction": mean(runs.clone().map(RunTimes::stopping_fraction)),
        "mean_rest_fraction": mean(runs.clone().map(RunTimes::rest_fraction)),
        "mean_restarting_fraction": mean(runs.clone().map(RunTimes::restarting_fraction)),
        "mean_interrupted_fraction": mean(runs.map(RunTimes::interrupted_fraction)),
    })
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn write_robustness(
    out: &Path,
    cases: &[RobustnessCase],
    waypoints: &str,
    limits: &str,
    param_sets: usize,
) -> anyhow::Result<()> {
    let js: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| {
            let mut v = serde_json::json!({
                "name": c.name, "sims": c.sims, "violating_sims": c.violating_sims,
                "violation_rate": c.violation_rate,
                "max_torque_ratio": {"median": median(&c.max_torque_ratios),
                                     "max": c.max_torque_ratios.iter().copied().fold(f64::NAN, f64::max)},
                "unfinished_sims": c.unfinished,
            });
            if let (Some(o), serde_json::Value::Object(t)) =
                (v.as_object_mut(), time_means(c.runs.iter()))
            {
                o.extend(t);
            }
            v
        })
        .collect();
    write_json(
        &out.join("results.json"),
        &serde_json::json!({"experiment": "robustness", "waypoints": waypoints, "limits": limits, "cases": js}),
    )?;
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(out.join("runs.csv"))
            .with_context(|| format!("writing {}", out.display()))?,
    );
    writeln!(
        csv,
        "case,sim,max_torque_ratio,task_time_s,stops,fallbacks,time_stopping_s,time_at_rest_s,time_restarting_s,stopping_fraction,rest_fraction,restarting_fraction,interrupted_fraction"
    )?;
    for c in cases {
        for (i, (ratio, r)) in c.max_torque_ratios.iter().zip(&c.runs).enumerate() {
            writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                c.name,
                i,
                ratio,
                r.task_time_s,
                r.stops,
                r.fallbacks,
                r.phase_times.stop,
                r.phase_times.rest,
                r.phase_times.restart,
                r.stopping_fraction(),
                r.rest_fraction(),
                r.restarting_fraction(),
                r.interrupted_fraction()
            )?;
        }
    }
    csv.flush()?;
    super::simulate_plots::robustness_plot(out, cases, param_sets, limits)?;
    for (c, v) in cases.iter().zip(&js) {
        println!(
            "{:8} sims {:4}  violating {:4} ({:5.1} %)  max |tau|/tau_max median {:.3} max {:.3}",
            c.name,
            c.sims,
            c.violating_sims,
            100.0 * c.violation_rate,
            median(&c.max_torque_ratios),
            c.max_torque_ratios.iter().copied().fold(f64::NAN, f64::max)
        );
        println!(
            "         mean stop {:.1} ms  task time {:.2} s  stops {:.2}  no verified stop {}  stopping / at rest / restarting {:.1} / {:.1} / {:.1} % (all {:.1} %)",
            f(&v["mean_stop_time_ms"]),
            f(&v["mean_task_time_s"]),
            f(&v["mean_stops"]),
            v["fallbacks"],
            100.0 * f(&v["mean_stopping_fraction"]),
            100.0 * f(&v["mean_rest_fraction"]),
            100.0 * f(&v["mean_restarting_fraction"]),
            100.0 * f(&v["mean_interrupted_fraction"])
        );
    }
    Ok(())
}

fn write_sweep(
    out: &Path,
    runs: &[SweepRun],
    sims: usize,
    waypoints: &str,
    limits: &str,
) -> anyhow::Result<()> {
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(out.join("runs.csv"))
            .with_context(|| format!("writing {}", out.display()))?,
    );
    // One radius column per robot capsule of the model.
    let capsules = runs
        .iter()
        .map(|r| r.mean_radius_m.len())
        .max()
        .unwrap_or(0);
    let radius_cols: String = (1..=capsules)
        .map(|k| format!("mean_radius_{k}_m,"))
        .collect();
    writeln!(
        csv,
        "payload_bound_kg,sim,mean_stop_time_s,{radius_cols}task_time_s,stops,oracle_ratio,fallbacks,time_stopping_s,time_at_rest_s,time_restarting_s,stopping_fraction,rest_fraction,restarting_fraction,interrupted_fraction"
    )?;
    for r in runs {
        let radii: String = (0..capsules)
            .map(|k| format!("{},", r.mean_radius_m.get(k).copied().unwrap_or(f64::NAN)))
            .collect();
        writeln!(
            csv,
            "{},{},{},{radii}{},{},{},{},{},{},{},{},{},{},{}",
            r.payload_bound_kg,
            r.sim,
            r.mean_stop_time_s,
            r.task_time_s,
            r.stops,
            r.oracle_ratio,
            r.fallbacks,
            r.time_stopping_s,
            r.time_at_rest_s,
            r.time_restarting_s,
            r.stopping_fraction,
            r.rest_fraction,
            r.restarting_fraction,
            r.interrupted_fraction
        )?;
    }
    csv.flush()?;
    let mut rows = Vec::new();
    println!(
        "| payload bound [kg] | mean stop time [ms] | mean radius 1..{capsules} [m] | mean task time [s] | mean stops | robust/oracle | stopping / at rest / restarting [% of task time] | fallbacks |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for b in SWEEP_BOUNDS {
        let rs: Vec<&SweepRun> = runs.iter().filter(|r| r.payload_bound_kg == b).collect();
        let radius: Vec<f64> = (0..capsules)
            .map(|k| {
                mean(
                    rs.iter()
                        .map(|r| r.mean_radius_m.get(k).copied().unwrap_or(f64::NAN)),
                )
            })
            .collect();
        let row = serde_json::json!({
            "payload_bound_kg": b, "sims": sims,
            "mean_stop_time_s": mean(rs.iter().map(|r| r.mean_stop_time_s)),
            "mean_radius_m": radius,
            "mean_task_time_s": mean(rs.iter().map(|r| r.task_time_s)),
            "mean_stops": mean(rs.iter().map(|r| f64::from(r.stops))),
            "mean_oracle_ratio": mean(rs.iter().map(|r| r.oracle_ratio)),
            "unfinished_sims": rs.iter().filter(|r| !r.task_time_s.is_finite()).count(),
            "fallbacks": rs.iter().map(|r| u64::from(r.fallbacks)).sum::<u64>(),
            "mean_time_stopping_s": mean(rs.iter().map(|r| r.time_stopping_s)),
            "mean_time_at_rest_s": mean(rs.iter().map(|r| r.time_at_rest_s)),
            "mean_time_restarting_s": mean(rs.iter().map(|r| r.time_restarting_s)),
            "mean_stopping_fraction": mean(rs.iter().map(|r| r.stopping_fraction)),
            "mean_rest_fraction": mean(rs.iter().map(|r| r.rest_fraction)),
            "mean_restarting_fraction": mean(rs.iter().map(|r| r.restarting_fraction)),
            "mean_interrupted_fraction": mean(rs.iter().map(|r| r.interrupted_fraction)),
        });
        let radii: Vec<String> = radius.iter().map(|r| format!("{r:.3}")).collect();
        println!(
            "| {:.2} | {:.2} | {} | {:.2} | {:.2} | {:.3} | {:.1} / {:.1} / {:.1} (all {:.1}) | {} |",
            b,
            1e3 * f(&row["mean_stop_time_s"]),
            radii.join(" "),
            f(&row["mean_task_time_s"]),
            f(&row["mean_stops"]),
            f(&row["mean_oracle_ratio"]),
            100.0 * f(&row["mean_stopping_fraction"]),
            100.0 * f(&row["mean_rest_fraction"]),
            100.0 * f(&row["mean_restarting_fraction"]),
            100.0 * f(&row["mean_interrupted_fraction"]),
            row["fallbacks"]
        );
        rows.push(row);
    }
    write_json(
        &out.join("results.json"),
        &serde_json::json!({"experiment": "payload-sweep", "waypoints": waypoints, "limits": limits, "rows": rows}),
    )
}
