//! `ssm stopping-report`: the stopping-performance table of a robot file
//! for a risk assessment (category 1: a controlled stop on the path), each
//! stop found and verified by the check itself, with the protective
//! separation distance of ISO/TS 15066 and the inverse table of speeds.
//! Writes `stopping.md`, `stopping.csv` and `stopping.json` to `--out`.

use anyhow::Context;
use ssm_lab::stopping::{
    Brake, Category0, Category0Error, DISTANCES, EXTENSION_TOLERANCE, LEVELS, Row,
    SeparationConstants, SpeedLimit, TableSpec, category0, draw_poses, extension_poses,
    monotone_breaks, speed_limits, stopping_table,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot file (or model file).
    #[arg(long)]
    model: PathBuf,
    /// Service settings (stop law, limit set, t_wc, work budget, v_h, t_r, ξ).
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Payload mass bound in kg instead of the file's (the 100 % level).
    #[arg(long)]
    payload_max: Option<f64>,
    /// Joints: `3` (the first three, the default), `all`, or a list such as `1,2,5`.
    #[arg(long, default_value = "3")]
    joints: String,
    /// Poses drawn for the extension levels.
    #[arg(long, default_value_t = 256, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(8..=100_000))]
    poses: usize,
    /// Vertex parameter sets each stop is replayed with.
    #[arg(long, default_value_t = 16, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000))]
    replay_sets: usize,
    /// Seed of the poses and the replay.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

fn parse_joints(s: &str, dof: usize) -> anyhow::Result<Vec<usize>> {
    match s {
        "all" => Ok((0..dof).collect()),
        "3" => Ok((0..dof.min(3)).collect()),
        list => list
            .split(',')
            .map(|x| {
                let j: usize = x
                    .trim()
                    .parse()
                    .with_context(|| format!("--joints: {x:?} is not a joint number"))?;
                anyhow::ensure!(
                    (1..=dof).contains(&j),
                    "--joints: joint {j} is not one of the robot's 1..={dof}"
                );
                Ok(j - 1)
            })
            .collect(),
    }
}

fn sha256_file(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(ssm_runtime::recording::sha256_hex(&bytes))
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let cfg = ssm_model::files::load_config(&args.config)
        .with_context(|| format!("--config {}", args.config.display()))?;
    let settings = cfg.check.clone();
    let model = ssm_model::files::load_model(&args.model)
        .with_context(|| format!("--model {}", args.model.display()))?;
    let model = match args.payload_max {
        Some(kg) => model.with_payload_max(kg).context("--payload-max")?,
        None => model,
    };
    let joints = parse_joints(&args.joints, model.dof)?;
    let spec = TableSpec {
        joints: joints.clone(),
        poses: args.poses,
        replay_sets: args.replay_sets,
        seed: args.seed,
    };
    let rows = stopping_table(&model, &settings, &spec);
    // The constant terms of S_p: the tool's capsule (the one on the frame
    // nearest the flange), the perception error, no robot position term.
    let tool_capsule = model
        .ssl
        .iter()
        .max_by_key(|s| s.a.frame.max(s.b.frame))
        .map_or(0.0, |s| s.radius);
    let k = SeparationConstants {
        c: tool_capsule,
        z_d: settings.perception_error,
        z_r: 0.0,
    };
    // Per joint, the pose of 100 % extension and its lever: the inverse
    // table's and the charts'.
    let drawn = draw_poses(&model, spec.poses, spec.seed);
    let full: Vec<(usize, [f64; ssm_shm_types::MAX_DOF], f64)> = joints
        .iter()
        .map(|&j| {
            let [.., (pose, lever, _)] = extension_poses(&model, &drawn, j);
            (j, pose, lever)
        })
        .collect();
    let limits: Vec<SpeedLimit> = full
        .iter()
        .flat_map(|(j, pose, lever)| speed_limits(&model, &settings, pose, *j, *lever, &k))
        .collect();
    let breaks = monotone_breaks(&rows, &settings);
    let elapsed = started.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;

    // Inputs and their hashes.
    let text = std::fs::read_to_string(&args.model)?;
    // Category 0, where the robot file gives [brakes].
    let brakes = if ssm_model::is_robot_file(&text) {
        ssm_model::robot_file::read_brakes(&text, model.dof)
            .with_context(|| format!("--model {}: [brakes]", args.model.display()))?
    } else {
        None
    };
    let cat0: Vec<Option<Result<Category0, Category0Error>>> = rows
        .iter()
        .map(|r| {
            let &(delay, torque) = brakes.as_ref()?.get(r.joint)?;
            let m = model.with_payload_max(r.payload).ok()?;
            Some(category0(
                &m,
                &r.pose,
                r.joint,
                r.speed,
                r.lever,
                Brake { delay, torque },
            ))
        })
        .collect();
    let cat0_json = |c: &Option<Result<Category0, Category0Error>>| match c {
        None => serde_json::Value::Null,
        Some(Ok(c)) => serde_json::json!({
            "source": "computed from the integrator's [brakes] data (rigid arm, the other joints held by their brakes); not verified by the check",
            "stop": c,
        }),
        Some(Err(e)) => serde_json::json!({"error": e.to_string()}),
    };
    let mut inputs = serde_json::json!({
        "robot_file": {"path": args.model.display().to_string(), "sha256": sha256_file(&args.model)?},
        "settings": {"path": args.config.display().to_string(), "sha256": sha256_file(&args.config)?},
        "program": {"name": "ssm", "version": env!("CARGO_PKG_VERSION")},
        "robot": model.name,
        "payload_max_kg": model.payload.mass_max,
        "stop_law": settings.search.law.name(),
        "limits": settings.verify.limits.name(),
        "t_wc_s": settings.search.t_wc,
        "work_budget": settings.search.work_budget,
        "poses": spec.poses, "replay_sets": spec.replay_sets, "seed": spec.seed,
    });
    if ssm_model::is_robot_file(&text) {
        let s = ssm_model::robot_file::read_sources(&text, &args.model)?;
        inputs["urdf"] = serde_json::json!({
            "path": s.urdf_path.display().to_string(),
            "sha256": sha256_file(&s.urdf_path)?,
        });
    }
    let sp_of = |r: &Row| {
        k.of(
            &settings,
            r.stop.outcome.t_s,
            r.tool_speed,
            r.stop.tool_distance,
        )
    };
    let row_json: Vec<serde_json::Value> = rows
        .iter()
        .zip(&cat0)
        .map(|(r, c0)| {
            serde_json::json!({
                "category0": cat0_json(c0),
                "joint": r.joint + 1,
                "speed_pct": (100.0 * r.levels[0]).round(),
                "extension_pct": (100.0 * r.levels[1]).round(),
                "payload_pct": (100.0 * r.levels[2]).round(),
                "speed_rad_s": r.speed,
                "extension": r.extension,
                "lever_m": r.lever,
                "payload_kg": r.payload,
                "pose_rad": &r.pose[..model.dof],
                "verified": r.verified(),
                "within_work_budget": r.within_budget,
                "stop_time_s": r.stop.outcome.t_s,
                "joint_distance_rad": r.stop.joint_distance,
                "tool_distance_m": r.stop.tool_distance,
                "tool_speed_m_s": r.tool_speed,
                "binding": r.binding().map(|b| serde_json::json!({
                    "joint": b.joint + 1, "limit": b.limit.name(), "ratio": b.ratio})),
                "separation": sp_of(r),
                "replay": r.replay,
            })
        })
        .collect();
    let report = serde_json::json!({
        "inputs": inputs,
        "category": "1 (a controlled stop on the path)",
        "pose_selection": format!(
            "{} poses drawn uniformly over the joint ranges (within ±π, seed {}); for joint j the lever of a pose is the flange origin's distance from j's axis and the reach the largest lever drawn; the pose of an extension level e is, among the poses whose lever is within {:.0} % of the reach of e·reach, the one whose robust gravity torque on j is the largest share of its effort (the other joints where they load j most); j starts at the middle of its range, turning toward its upper end",
            spec.poses, spec.seed, 100.0 * EXTENSION_TOLERANCE),
        "separation_terms": {
            "v_h_m_s": settings.human_speed, "t_r_s": settings.reaction_time,
            "c_m": k.c, "c": "the radius of the robot capsule nearest the flange",
            "z_d_m": k.z_d, "z_d": "the settings' perception error",
            "z_r_m": k.z_r, "z_r": "robot position uncertainty: not in the robot file (0)",
        },
        "rows": row_json,
        "speed_limits": limits.iter().map(|l| serde_json::json!({
            "joint": l.joint + 1, "distance_m": l.distance, "tool_speed_m_s": l.tool_speed,
            "joint_speed_rad_s": l.joint_speed, "at_joint_limit": l.at_limit,
        })).collect::<Vec<_>>(),
        "monotone_breaks": breaks,
        "run_time_s": elapsed,
    });
    let json_path = args.out.join("stopping.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&report)? + "\n")?;

    // CSV, one line per row.
    let mut csv = String::from(
        "joint,speed_pct,extension_pct,payload_pct,speed_rad_s,lever_m,payload_kg,verified,within_work_budget,stop_time_ms,joint_distance_rad,tool_distance_m,tool_speed_m_s,binding_joint,binding_limit,binding_pct,s_h_m,s_r_m,b_m,c_m,z_d_m,z_r_m,s_p_m,replay_nominal_torque_ratio,replay_box_torque_ratio,replay_kinematic_ratio,replay_within_limits,cat0_stop_ms,cat0_angle_rad,cat0_tool_m\n",
    );
    for (r, c0) in rows.iter().zip(&cat0) {
        let c0 = match c0 {
            Some(Ok(c)) => format!("{:.2},{:.4},{:.4}", 1e3 * c.t_s, c.angle, c.tool_distance),
            _ => ",,".to_string(),
        };
        let s = sp_of(r);
        let (bj, bl, bp) = r.binding().map_or((String::new(), "", String::new()), |b| {
            (
                (b.joint + 1).to_string(),
                b.limit.name(),
                format!("{:.1}", 100.0 * b.ratio),
            )
        });
        let _ = writeln!(
            csv,
            "{},{:.0},{:.0},{:.0},{:.4},{:.4},{:.3},{},{},{:.2},{:.4},{:.4},{:.4},{bj},{bl},{bp},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{c0}",
            r.joint + 1,
            100.0 * r.levels[0],
            100.0 * r.levels[1],
            100.0 * r.levels[2],
            r.speed,
            r.lever,
            r.payload,
            r.verified(),
            r.within_budget,
            1e3 * r.stop.outcome.t_s,
            r.stop.joint_distance,
            r.stop.tool_distance,
            r.tool_speed,
            s.s_h,
            s.s_r,
            s.b,
            s.c,
            s.z_d,
            s.z_r,
            s.s_p,
            r.replay.nominal_torque_ratio,
            r.replay.box_torque_ratio,
            r.replay.kinematic_ratio,
            r.replay.within_limits
        );
    }
    std::fs::write(args.out.join("stopping.csv"), csv)?;

    // Markdown: one table per joint, the inverse table, the checks.
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Stopping performance: {}\n\nCategory 1 (a controlled stop on the path), every stop found and verified by the check itself ({} law, limits \"{}\", t_wc {} s, work budget {}), robust over the uncertainty box with the payload bound at each level (100 % = {} kg). Program ssm {}; inputs and their SHA-256 in `stopping.json`. Computed in {:.1} s.\n",
        model.name,
        settings.search.law.name(),
        settings.verify.limits.name(),
        settings.search.t_wc,
        settings.search.work_budget,
        model.payload.mass_max,
        env!("CARGO_PKG_VERSION"),
        elapsed
    );
    let _ = writeln!(
        md,
        "**Poses.** {}\n",
        report["pose_selection"].as_str().unwrap_or("")
    );
    let _ = writeln!(
        md,
        "**Separation.** `S_p = v_h (t_r + t_s) + v_r t_r + B + C + Z_d + Z_r` (ISO/TS 15066) with v_h = {} m/s, t_r = {} s, `v_r` the flange's speed at the stop's start, `B` its travel over the stop, C = {:.3} m (the robot capsule nearest the flange), Z_d = {} m (perception error), Z_r = 0 (robot position uncertainty: not in the robot file).\n",
        settings.human_speed, settings.reaction_time, k.c, k.z_d
    );
    for &j in &joints {
        let _ = writeln!(
            md,
            "## Joint {}\n\n| speed % | ext. % | payload % | speed rad/s | lever m | stop ms | joint rad | tool m | binds | S_p m | replay | cat. 0 ms / rad ([brakes]) |\n|---|---|---|---|---|---|---|---|---|---|---|---|",
            j + 1
        );
        for (r, c0) in rows.iter().zip(&cat0).filter(|(r, _)| r.joint == j) {
            let c0 = match c0 {
                None => "-".to_string(),
                Some(Ok(c)) => format!("{:.1} / {:.3}", 1e3 * c.t_s, c.angle),
                Some(Err(e)) => e.to_string(),
            };
            let stop = if !r.verified() {
                r.stop.violation.map_or("none verified".to_string(), |v| {
                    format!(
                        "none verified (the longest stop: joint {} {} {:.0} %)",
                        v.joint + 1,
                        v.limit.name(),
                        100.0 * v.ratio
                    )
                })
            } else if r.within_budget {
                format!("{:.1}", 1e3 * r.stop.outcome.t_s)
            } else {
                format!("{:.1} (beyond the budget)", 1e3 * r.stop.outcome.t_s)
            };
            let binds = r.binding().map_or("-".to_string(), |b| {
                format!(
                    "joint {} {} {:.0} %",
                    b.joint + 1,
                    b.limit.name(),
                    100.0 * b.ratio
                )
            });
            let _ = writeln!(
                md,
                "| {:.0} | {:.0} | {:.0} | {:.3} | {:.3} | {stop} | {:.3} | {:.3} | {binds} | {} | {} | {c0} |",
                100.0 * r.levels[0],
                100.0 * r.levels[1],
                100.0 * r.levels[2],
                r.speed,
                r.lever,
                r.stop.joint_distance,
                r.stop.tool_distance,
                if r.verified() {
                    format!("{:.3}", sp_of(r).s_p)
                } else {
                    "-".to_string()
                },
                if !r.verified() {
                    "-"
                } else if r.replay.within_limits {
                    "within limits"
                } else {
                    "BREAKS A LIMIT"
                }
            );
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(
        md,
        "## The largest tool speed for a separation distance\n\nThe pose of 100 % extension, 100 % payload; {} speeds scanned up to the joint's limit, interpolated.\n\n| joint | {} |\n|---|{}",
        ssm_lab::stopping::STEPS,
        DISTANCES.map(|d| format!("S_p ≤ {d} m")).join(" | "),
        "---|".repeat(DISTANCES.len())
    );
    for &j in &joints {
        let cells: Vec<String> = limits
            .iter()
            .filter(|l| l.joint == j)
            .map(|l| match (l.tool_speed, l.joint_speed) {
                (Some(v), Some(w)) => format!(
                    "{v:.2} m/s ({w:.2} rad/s{})",
                    if l.at_limit {
                        ", the joint's limit"
                    } else {
                        ""
                    }
                ),
                _ => "none".to_string(),
            })
            .collect();
        let _ = writeln!(md, "| {} | {} |", j + 1, cells.join(" | "));
    }
    let _ = writeln!(md, "\n## Checks\n");
    let replayed = rows.iter().filter(|r| r.verified()).count();
    let broke = rows
        .iter()
        .filter(|r| r.verified() && !r.replay.within_limits)
        .count();
    let _ = writeln!(
        md,
        "- Every verified stop replayed apart from the check (every 0.5 ms, nominal parameters and {} vertex sets of the box): {replayed} replayed, {broke} break a limit.",
        spec.replay_sets
    );
    if breaks.is_empty() {
        let _ = writeln!(
            md,
            "- The stop time does not fall as speed, extension or payload rises (within the search's resolution or 11 %)."
        );
    } else {
        for b in &breaks {
            let _ = writeln!(
                md,
                "- Joint {}: the stop time falls with {} from {:.1} to {:.1} ms (levels {:?} → {:?}): {}.",
                b.joint + 1,
                b.axis,
                1e3 * b.t_from,
                1e3 * b.t_to,
                b.from.map(|x| (100.0 * x).round()),
                b.to.map(|x| (100.0 * x).round()),
                b.why
            );
        }
    }
    let _ = writeln!(
        md,
        "- Category 0: {}",
        if brakes.is_some() {
            "computed from the integrator's `[brakes]` data (delay, torque per joint): drives cut, the brake acting after its delay; a rigid arm with the other joints held by their brakes, the joint's inertia and static load robust over the box, friction left out. Computed, not verified by the check."
        } else {
            "the robot file has no `[brakes]` section (delay and torque per joint): no category-0 column."
        }
    );
    let _ = writeln!(
        md,
        "- Levels: {:?} % of the speed limit (the top one 99.9 %: a state exactly at the limit leaves the check's between-point margin no room), of the reach, of the payload bound.",
        LEVELS.map(|x| (100.0 * x).round())
    );
    std::fs::write(args.out.join("stopping.md"), &md)?;
    let charts = charts(&model, &settings, &full, &args.out)?;
    let html = html_page(&model.name, &md, &charts)?;
    std::fs::write(args.out.join("stopping.html"), html)?;
    println!(
        "ssm stopping-report: {} rows ({} joints) in {:.1} s; {} verified, {} beyond the work budget, {} replays break a limit, {} monotonicity breaks",
        rows.len(),
        joints.len(),
        elapsed,
        rows.iter().filter(|r| r.verified()).count(),
        rows.iter()
            .filter(|r| r.verified() && !r.within_budget)
            .count(),
        broke,
        breaks.len()
    );
    println!(
        "report: {} (tables), {} (one page, offline), stopping.csv, stopping.json, {}",
        args.out.join("stopping.md").display(),
        args.out.join("stopping.html").display(),
        charts
            .iter()
            .map(|p| p
                .file_name()
                .map_or(String::new(), |f| f.to_string_lossy().into_owned()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// Speeds of the charts, % of each joint's limit.
const CHART_SPEEDS: [f64; 10] = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0];

/// Charts like the makers': stop time and stopping distance (joint angle,
/// tool travel) against speed for the three payload levels, a panel per
/// joint, at the pose of 100 % extension. Returns the files written.
fn charts(
    model: &ssm_core::RobotModel,
    settings: &ssm_core::config::CheckSettings,
    full: &[(usize, [f64; ssm_shm_types::MAX_DOF], f64)],
    out: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    use ssm_lab::report::{SeriesPanel, TrajectoryFigure, trajectory_figure};
    use ssm_lab::stopping::{axis_move, level_speed, service_stop};
    // Per joint, per payload level: (stop ms, joint rad, tool m) per speed.
    let mut curves: Vec<(usize, Vec<[Vec<f64>; 3]>)> = Vec::new();
    for &(j, pose, _) in full {
        let mut per_payload = Vec::new();
        for p in LEVELS {
            let m = model.with_payload_max(p * model.payload.mass_max)?;
            let mut c: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
            for pct in CHART_SPEEDS {
                let v = level_speed(&m, j, pct / 100.0);
                let (t, d, tool) = match axis_move(&m, &pose, j, 1.0, v) {
                    Ok(mv) => {
                        let (s, _) = service_stop(&m, settings, &mv);
                        if s.outcome.verified {
                            (1e3 * s.outcome.t_s, s.joint_distance, s.tool_distance)
                        } else {
                            (f64::NAN, f64::NAN, f64::NAN)
                        }
                    }
                    Err(_) => (f64::NAN, f64::NAN, f64::NAN),
                };
                c[0].push(t);
                c[1].push(d);
                c[2].push(tool);
            }
            per_payload.push(c);
        }
        curves.push((j, per_payload));
    }
    let mut files = Vec::new();
    for (k, (file, what, unit)) in [
        ("stop_time.png", "stop time", "ms"),
        ("stop_angle.png", "stopping angle", "rad"),
        ("stop_distance.png", "tool stopping distance", "m"),
    ]
    .into_iter()
    .enumerate()
    {
        let panels: Vec<SeriesPanel> = curves
            .iter()
            .map(|(j, per)| SeriesPanel {
                y_label: format!("joint {} [{unit}]", j + 1),
                // A payload level with a speed of no verified stop is left
                // out of the chart (the table says which).
                series: per
                    .iter()
                    .zip(LEVELS)
                    .filter(|(c, _)| c[k].iter().all(|x| x.is_finite()))
                    .map(|(c, p)| {
                        (
                            format!(
                                "payload {:.0} % ({:.2} kg)",
                                100.0 * p,
                                p * model.payload.mass_max
                            ),
                            c[k].clone(),
                        )
                    })
                    .collect(),
                ..Default::default()
            })
            .collect();
        let panels: Vec<SeriesPanel> = panels
            .into_iter()
            .filter(|p| !p.series.is_empty())
            .collect();
        if panels.is_empty() {
            continue;
        }
        let spec = TrajectoryFigure {
            title: format!(
                "{what} [{unit}] against speed, per joint (100 % extension, category 1)"
            ),
            t: CHART_SPEEDS.to_vec(),
            panels,
            x_label: Some("speed [% of the joint's limit]".into()),
            ..Default::default()
        };
        let path = out.join(file);
        trajectory_figure(&path, &spec).with_context(|| format!("writing {}", path.display()))?;
        files.push(path);
    }
    Ok(files)
}

/// One page that holds the report: the Markdown's tables as HTML, the
/// charts embedded (base64), no outside resource.
fn html_page(title: &str, md: &str, charts: &[PathBuf]) -> anyhow::Result<String> {
    use base64::Engine as _;
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;")
    };
    // Markdown's **bold** and `code`, after escaping.
    let inline = |s: &str| {
        let mut out = String::new();
        for (i, part) in esc(s).split("**").enumerate() {
            if i % 2 == 1 {
                out.push_str("<b>");
                out.push_str(part);
                out.push_str("</b>");
            } else {
                out.push_str(part);
            }
        }
        let mut code = String::new();
        for (i, part) in out.split('`').enumerate() {
            if i % 2 == 1 {
                code.push_str("<code>");
                code.push_str(part);
                code.push_str("</code>");
            } else {
                code.push_str(part);
            }
        }
        code
    };
    let mut h = format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Stopping performance: {}</title>\n<style>body{{font-family:sans-serif;max-width:1250px;margin:2em auto;color:#222}}table{{border-collapse:collapse;margin:1em 0;font-size:13px}}td,th{{border:1px solid #bbb;padding:2px 6px;text-align:right}}th{{background:#eee}}img{{max-width:100%;border:1px solid #ddd;margin:1em 0}}code{{background:#f4f4f4}}</style></head><body>\n",
        esc(title)
    );
    let mut in_table = false;
    for line in md.lines() {
        let t = line.trim();
        if t.starts_with('|') {
            let cells: Vec<&str> = t.trim_matches('|').split('|').map(str::trim).collect();
            if cells.iter().all(|c| c.chars().all(|ch| ch == '-')) {
                continue;
            }
            if !in_table {
                h.push_str("<table>\n<tr>");
                for c in &cells {
                    h.push_str(&format!("<th>{}</th>", esc(c)));
                }
                h.push_str("</tr>\n");
                in_table = true;
            } else {
                h.push_str("<tr>");
                for c in &cells {
                    h.push_str(&format!("<td>{}</td>", esc(c)));
                }
                h.push_str("</tr>\n");
            }
            continue;
        }
        if in_table {
            h.push_str("</table>\n");
            in_table = false;
        }
        if let Some(x) = t.strip_prefix("## ") {
            h.push_str(&format!("<h2>{}</h2>\n", esc(x)));
        } else if let Some(x) = t.strip_prefix("# ") {
            h.push_str(&format!("<h1>{}</h1>\n", esc(x)));
        } else if let Some(x) = t.strip_prefix("- ") {
            h.push_str(&format!("<p>• {}</p>\n", inline(x)));
        } else if !t.is_empty() {
            h.push_str(&format!("<p>{}</p>\n", inline(t)));
        }
    }
    if in_table {
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Charts</h2>\n");
    for c in charts {
        let bytes = std::fs::read(c).with_context(|| format!("reading {}", c.display()))?;
        let name = c
            .file_name()
            .map_or(String::new(), |f| f.to_string_lossy().into_owned());
        h.push_str(&format!(
            "<img alt=\"{}\" src=\"data:image/png;base64,{}\">\n",
            esc(&name),
            base64::engine::general_purpose::STANDARD.encode(bytes)
        ));
    }
    h.push_str("</body></html>\n");
    Ok(h)
}
