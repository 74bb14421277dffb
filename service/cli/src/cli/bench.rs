//! `ssm bench --json`: the check on N states of the reference scenario,
//! with the paper's SQP baseline on the same inputs and the robust
//! time-optimal stop as the physical reference on a sample of them. Both
//! of those know the robust torque limits only, so they are compared with
//! the stop verified under the limit set `torque` (the SQP's plans are
//! verified against that set too); the other limit set's stops are
//! reported beside the settings' own (`other_limits`).

use super::load_model;
use super::simulate::Waypoints;
use ssm_core::check::{CheckInputs, CheckWorkspace, check, ns_to_s};
use ssm_core::dynamics::DynamicsWorkspace;
use ssm_core::stop::{LimitSet, VerifyWorkspace, verify_stop};
use ssm_lab::sqp::{SqpConfig, sqp_stop_time};
use ssm_lab::time_optimal::{
    TimeOptimalConfig, phase_plane_stop, stop_time_lower_bound, time_optimal_stop,
};
use ssm_testkit::scenario::HumanModel;
use ssm_testkit::scenario::{reference_task_with, scenario_inputs};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Print one JSON object (every figure) instead of the table.
    #[arg(long)]
    json: bool,
    /// Safety checks to run, at least 1.
    #[arg(long, alias = "cycles", default_value_t = 10_000, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    checks: usize,
    /// Payload mass bound in kg (default: the model file's).
    #[arg(long)]
    payload_max: Option<f64>,
    /// Seed of the scenario.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Service settings.
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Robot model (default: the settings' model file).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Checks on which the time-optimal reference is computed (spread evenly).
    #[arg(long, default_value_t = 40)]
    reference_samples: usize,
    /// Limit set a stop is verified against: `all` or `torque` (default:
    /// the settings' `stop_time.limits`).
    #[arg(long)]
    limits: Option<String>,
    /// Verify torque-rate limits too (default: the settings').
    #[arg(long)]
    torque_rate_limit: bool,
    /// Where the tasks' waypoints are drawn.
    #[arg(long, value_enum, default_value_t = Waypoints::JointRange)]
    waypoints: Waypoints,
}

/// Steps of the phase-plane reference per braking curve.
const PHASE_PLANE_STEPS: usize = 40;

/// Smallest joint speed (rad/s) at which the time-optimal reference is sampled.
const REFERENCE_MIN_SPEED: f64 = 0.2;

fn pct(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let r = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[r.clamp(1, sorted.len()) - 1]
}

fn summary(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    serde_json::json!({
        "p50": pct(&v, 50.0), "p99": pct(&v, 99.0), "p999": pct(&v, 99.9), "max": v.last().copied().unwrap_or(f64::NAN)
    })
}

/// Mean, p99 and max of ratios, and how many (for `lower_bound_ratio`).
fn ratio_summary(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    serde_json::json!({
        "mean": mean(&v), "p99": pct(&v, 99.0), "max": v.last().copied().unwrap_or(f64::NAN),
        "samples": v.len(), "min_joint_speed": REFERENCE_MIN_SPEED,
    })
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut cfg = super::load_config(&args.config)?;
    if let Some(l) = &args.limits {
        cfg.verify.limits = super::parse_limits(l)?;
    }
    cfg.verify.check_torque_rate |= args.torque_rate_limit;
    let model_path = match &args.model {
        Some(p) => p.clone(),
        None => super::model_path(&args.config, &cfg),
    };
    let model = load_model(
        &model_path,
        &super::model_named_by(&args.config, args.model.is_some()),
        args.payload_max,
    )?;
    let human = HumanModel {
        floor: ssm_testkit::scenario::FloorFrame::of(&model),
        ..HumanModel::default()
    };
    let checks_per_task = (10.0 / cfg.period).round() as usize;
    let mut ws = CheckWorkspace::new(&cfg);
    // The same inputs checked under the other limit set, for comparison.
    let mut other_cfg = cfg.clone();
    other_cfg.verify.limits = match cfg.verify.limits {
        LimitSet::All => LimitSet::Torque,
        LimitSet::Torque => LimitSet::All,
    };
    let mut other_ws = CheckWorkspace::new(&other_cfg);
    let (mut other_us, mut other_stop_ms, mut other_setpoints, mut other_verifications) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut vws = VerifyWorkspace::new();
    let mut dws = DynamicsWorkspace::new();
    let sqp_cfg = SqpConfig {
        w0: cfg.search.w0,
        w1: cfg.search.w1,
        max_iterations: 10,
        constraint_points: 10,
        t_min: cfg.search.t_min,
        t_max: cfg.search.t_wc,
    };
    let topp_cfg = TimeOptimalConfig::default();
    let mut sqp_prev = cfg.search.t_wc;
    let (mut check_us, mut sqp_us) = (Vec::with_capacity(args.checks), Vec::new());
    let (mut stop_ms, mut sqp_stop_ms, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let (mut fallbacks, mut moving, mut unverified, mut danger) = (0usize, 0usize, 0usize, 0usize);
    let mut verifications = Vec::new();
    // Geometric bounds computed per check, and the slowest check's
    // (time µs, geometric bounds, torque evaluations).
    let mut geometry = Vec::new();
    let mut slowest = (0.0f64, 0.0f64, 0u32);
    let mut fallback_reasons = std::collections::BTreeMap::<String, usize>::new();
    let mut setpoints = Vec::new();
    let mut work = Vec::new();
    let mut ramps_ms = Vec::new();
    // Verified t_s ÷ the time-optimal stop with jerk relaxed (the phase
    // plane: the lower bound of the issue), and ÷ the relaxation bound,
    // under both limit sets, where the arm moves (as for the time-optimal
    // ratio).
    let (mut lb_ratio, mut other_lb_ratio) = (Vec::new(), Vec::new());
    let (mut rx_ratio, mut other_rx_ratio) = (Vec::new(), Vec::new());
    let mut lb_errors = 0usize;
    let every = (args.checks / args.reference_samples.max(1)).max(1);
    let mut task = reference_task_with(&model, args.seed, 100.0, args.waypoints.spread())
        .map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
    let mut task_no = 0u64;
    for n in 0..args.checks {
        let k = n % checks_per_task;
        if n > 0 && k == 0 {
            task_no += 1;
            let t0 = 100.0 + task_no as f64 * 20.0;
            task = reference_task_with(&model, args.seed + task_no, t0, args.waypoints.spread())
                .map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
        }
        let t0 = task.timing.start() + k as f64 * cfg.period;
        let s = scenario_inputs(&task, &human, t0, n as u64 + 1, task_no + 1);
        let now_ns = (t0 * 1e9).round() as u64;
        let inp = CheckInputs {
            now_ns,
            robot: Some(&s.robot),
            path: Some(&s.path),
            human: Some(&s.human),
        };
        let geo0 = ws.verify.between.geometry_evaluations;
        let t = Instant::now();
        let cmd = check(&model, &cfg, &mut ws, &inp);
        let us = t.elapsed().as_secs_f64() * 1e6;
        check_us.push(us);
        let geo = (ws.verify.between.geometry_evaluations - geo0) as f64;
        geometry.push(geo);
        if us > slowest.0 {
            slowest = (us, geo, ws.report.search.map_or(0, |s| s.setpoints));
        }
        if cmd.reason == ssm_shm_types::Reason::Danger as u32 {
            danger += 1;
        }
        let t = Instant::now();
        let other_cmd = check(&model, &other_cfg, &mut other_ws, &inp);
        other_us.push(t.elapsed().as_secs_f64() * 1e6);
        let speed = s.robot.qd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if speed >= REFERENCE_MIN_SPEED {
            for (search, plan, limits, out, rx) in [
                (
                    ws.report.search,
                    cmd.plan,
                    cfg.verify.limits,
                    &mut lb_ratio,
                    &mut rx_ratio,
                ),
                (
                    other_ws.report.search,
                    other_cmd.plan,
                    other_cfg.verify.limits,
                    &mut other_lb_ratio,
                    &mut other_rx_ratio,
                ),
            ] {
                let Some(search) = search.filter(|x| x.verified) else {
                    continue;
                };
                let start = ssm_shm_types::TimingPoint {
                    gamma: plan.gamma,
                    gamma_dot: plan.gamma_dot,
                    gamma_ddot: plan.gamma_ddot,
                    gamma_dddot: 0.0,
                };
                match phase_plane_stop(
                    &model,
                    &mut dws,
                    &s.path.path,
                    &start,
                    limits,
                    PHASE_PLANE_STEPS,
                ) {
                    Ok(t) if t > 0.0 => out.push(search.t_s / t),
                    _ => lb_errors += 1,
                }
                if let Ok(lb) = stop_time_lower_bound(
                    &model,
                    &mut dws,
                    &s.path.path,
                    &start,
                    search.t_s,
                    limits,
                ) && lb.t_s > 0.0
                {
                    rx.push(search.t_s / lb.t_s);
                }
            }
        }
        if let Some(o) = other_ws.report.search {
            other_stop_ms.push(o.t_s * 1e3);
            other_setpoints.push(f64::from(o.setpoints));
            other_verifications.push(f64::from(o.verifications));
        }
        let Some(search) = ws.report.search else {
            continue;
        };
        // The stop under the torque limits only: what the SQP and the
        // time-optimal reference (both torque-only) compare with.
        let (torque_search, torque_verify) = if cfg.verify.limits == LimitSet::Torque {
            (Some(search), &cfg.verify)
        } else {
            (other_ws.report.search, &other_cfg.verify)
        };
        moving += 1;
        verifications.push(f64::from(search.verifications));
        setpoints.push(f64::from(search.setpoints));
        work.push(ssm_core::stop::work::to_units(ws.report.work));
        stop_ms.push(search.t_s * 1e3);
        if search.verified && search.plan.law() == Some(ssm_shm_types::StopLaw::Brake) {
            // The jerk's share: the ramps in and out of the brake.
            ramps_ms.push((search.plan.phase[0] + search.plan.phase[2]) * 1e3);
        }
        if !search.verified {
            fallbacks += 1;
            let why = search
                .fallback
                .map_or_else(|| "unknown".to_string(), |e| format!("{e:?}"));
            *fallback_reasons.entry(why).or_insert(0usize) += 1;
        }
        // The paper's SQP on the same inputs.
        let p = cmd.plan;
        let t = Instant::now();
        let sqp = sqp_stop_time(
            &model,
            &mut dws,
            &s.path.path,
            p.t_star,
            p.gamma,
            p.gamma_dot,
            p.gamma_ddot,
            sqp_prev,
            &sqp_cfg,
        );
        sqp_us.push(t.elapsed().as_secs_f64() * 1e6);
        sqp_prev = sqp.t_s;
        sqp_stop_ms.push(sqp.t_s * 1e3);
        // A quintic (the SQP's law) from the same start, whatever law the
        // check used.
        let plan =
            ssm_shm_types::StopPlan::new(p.t_star, p.gamma, p.gamma_dot, p.gamma_ddot, sqp.t_s);
        if !verify_stop(
            &model,
            &mut vws,
            &s.path.path,
            &plan,
            ns_to_s(s.robot.stamp_ns),
            torque_verify,
            true,
        )
        .feasible
        {
            unverified += 1;
        }
        // The physical limit, on a sample.
        // Only where the arm really moves: near a waypoint (q' = 0) the
        // time-optimal stop of the path coordinate tends to 0 s, and the
        // ratio says nothing about braking.
        if n % every == 0
            && let Some(ts) = torque_search
            && ts.verified
            && speed >= REFERENCE_MIN_SPEED
            && let Ok(opt) = time_optimal_stop(
                &model,
                &mut dws,
                &s.path.path,
                p.gamma,
                p.gamma_dot,
                &topp_cfg,
            )
            && opt.t_s > 0.0
        {
            ratios.push(ts.t_s / opt.t_s);
        }
    }
    let torque_verify_name = LimitSet::Torque.name();
    let out = serde_json::json!({
        "checks": args.checks,
        "check_us": summary(check_us),
        "stop_time_ms": {"mean": mean(&stop_ms), "max": stop_ms.iter().copied().fold(f64::NAN, f64::max)},
        "stop_law": cfg.search.law.name(),
        "no_verified_stop_fraction": if moving > 0 { fallbacks as f64 / moving as f64 } else { 0.0 },
        "no_verified_stop_reasons": fallback_reasons,
        "lower_bound_ratio": ratio_summary(lb_ratio),
        "relaxation_bound_ratio": ratio_summary(rx_ratio),
        "lower_bound_failures": lb_errors,
        "work_per_check": summary(work),
        "brake_ramps_ms": {"mean": mean(&ramps_ms), "samples": ramps_ms.len()},
        "sqp_baseline": {
            "check_us": summary(sqp_us),
            "stop_time_ms": {"mean": mean(&sqp_stop_ms)},
            "unverified_fraction": if moving > 0 { unverified as f64 / moving as f64 } else { 0.0 },
            "verified_against": torque_verify_name,
        },
        "time_optimal_ratio": {"mean": mean(&ratios), "max": ratios.iter().copied().fold(f64::NAN, f64::max), "min": ratios.iter().copied().fold(f64::NAN, f64::min), "samples": ratios.len(), "min_joint_speed": REFERENCE_MIN_SPEED, "limits": "torque"},
        "moving_checks": moving,
        "danger_checks": danger,
        "mean_verifications": mean(&verifications),
        "mean_setpoints": mean(&setpoints),
        "setpoints_per_check": summary(setpoints.clone()),
        "verifications_per_check": summary(verifications.clone()),
        "geometry_evaluations_per_check": summary(geometry),
        "slowest_check": {"us": slowest.0, "geometry_evaluations": slowest.1, "setpoints": slowest.2},
        "payload_max_kg": model.payload.mass_max,
        "limits": cfg.verify.limits.name(),
        "waypoints": args.waypoints.label(),
        "other_limits": {
            "limits": other_cfg.verify.limits.name(),
            "check_us": summary(other_us),
            "stop_time_ms": {"mean": mean(&other_stop_ms), "max": other_stop_ms.iter().copied().fold(f64::NAN, f64::max)},
            "setpoints_per_check": summary(other_setpoints),
            "verifications_per_check": summary(other_verifications),
            "lower_bound_ratio": ratio_summary(other_lb_ratio),
            "relaxation_bound_ratio": ratio_summary(other_rx_ratio),
        },
        "torque_rate_limit": cfg.verify.check_torque_rate,
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print!("{}", table(&out, &model.name));
    }
    Ok(())
}

/// The figures a person reads first, as a table (`--json` has them all).
fn table(v: &serde_json::Value, robot: &str) -> String {
    use std::fmt::Write as _;
    let f = |x: &serde_json::Value| {
        x.as_f64()
            .map_or_else(|| "–".to_owned(), |x| format!("{x:.1}"))
    };
    let r = |x: &serde_json::Value| {
        x.as_f64()
            .map_or_else(|| "–".to_owned(), |x| format!("{x:.3}"))
    };
    let pct = |x: &serde_json::Value| {
        x.as_f64()
            .map_or_else(|| "–".to_owned(), |x| format!("{:.2} %", 100.0 * x))
    };
    let us = |c: &serde_json::Value| {
        format!(
            "{} / {} / {} / {}",
            f(&c["p50"]),
            f(&c["p99"]),
            f(&c["p999"]),
            f(&c["max"])
        )
    };
    let o = &v["other_limits"];
    let q = &v["sqp_baseline"];
    let mut t = String::new();
    let _ = writeln!(
        t,
        "ssm bench: {} checks of the reference scenario ({} moving), {robot}, stop law {}, payload ≤ {} kg",
        v["checks"],
        v["moving_checks"],
        v["stop_law"].as_str().unwrap_or("?"),
        v["payload_max_kg"]
    );
    let _ = writeln!(t);
    let _ = writeln!(
        t,
        "| | limits {} (the settings') | limits {} (same inputs) | SQP baseline (paper) |",
        v["limits"].as_str().unwrap_or("?"),
        o["limits"].as_str().unwrap_or("?")
    );
    let _ = writeln!(t, "|---|---|---|---|");
    let _ = writeln!(
        t,
        "| check time p50 / p99 / p99.9 / max, µs | {} | {} | {} |",
        us(&v["check_us"]),
        us(&o["check_us"]),
        us(&q["check_us"])
    );
    let _ = writeln!(
        t,
        "| stop time mean / max, ms | {} / {} | {} / {} | {} / – |",
        f(&v["stop_time_ms"]["mean"]),
        f(&v["stop_time_ms"]["max"]),
        f(&o["stop_time_ms"]["mean"]),
        f(&o["stop_time_ms"]["max"]),
        f(&q["stop_time_ms"]["mean"])
    );
    let _ = writeln!(
        t,
        "| stop ÷ time-optimal lower bound, mean / p99 / max | {} / {} / {} | {} / {} / {} | – |",
        r(&v["lower_bound_ratio"]["mean"]),
        r(&v["lower_bound_ratio"]["p99"]),
        r(&v["lower_bound_ratio"]["max"]),
        r(&o["lower_bound_ratio"]["mean"]),
        r(&o["lower_bound_ratio"]["p99"]),
        r(&o["lower_bound_ratio"]["max"])
    );
    let _ = writeln!(
        t,
        "| verifications per check p50 / max | {} / {} | {} / {} | – |",
        v["verifications_per_check"]["p50"],
        v["verifications_per_check"]["max"],
        o["verifications_per_check"]["p50"],
        o["verifications_per_check"]["max"]
    );
    let _ = writeln!(
        t,
        "| moving checks without a verified stop | {} | – | {} unverified |",
        pct(&v["no_verified_stop_fraction"]),
        pct(&q["unverified_fraction"])
    );
    let _ = writeln!(t);
    let _ = writeln!(t, "every figure: --json");
    t
}
