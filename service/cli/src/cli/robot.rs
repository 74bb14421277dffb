//! `ssm robot check FILE`: the robot-file doctor. One command an
//! integrator runs before anything else: it loads the robot (or DH model)
//! file and prints what the service will run with, where each limit comes
//! from, what gravity asks of each joint at `home` and over the joint
//! range (nominal and robust, against the effort limit), and whether the
//! reference scenario can draw tasks for this mount. Each problem is one
//! line with its fix; the exit code says whether the file is fit (0 fit,
//! 1 not fit, 2 not loadable).

use anyhow::Context;
use ssm_core::RobotModel;
use ssm_core::dynamics::{DynamicsWorkspace, inverse_dynamics};
use ssm_shm_types::MAX_DOF;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Load a robot file and say whether the service can run it, and why not.
    Check(CheckArgs),
}

/// Arguments of `ssm robot check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// The robot file (or DH model file).
    file: PathBuf,
    /// Payload mass bound in kg instead of the file's.
    #[arg(long)]
    payload_max: Option<f64>,
    /// Service settings whose stop law, limit set, `t_wc` and work budget
    /// the stop search uses.
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Poses sampled over the joint ranges for the gravity check.
    #[arg(long, default_value_t = 2000, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    samples: usize,
}

/// The file is loadable but not fit: `n` problems (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("{0} problem(s): the robot file is not fit to run")]
pub struct NotFit(pub usize);

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.command {
        Command::Check(a) => check(a),
    }
}

/// Gravity (`q̇ = q̈ = 0`) at `q`: nominal, and the robust band's largest
/// magnitude per joint.
fn gravity(
    model: &RobotModel,
    ws: &mut DynamicsWorkspace,
    q: &[f64; MAX_DOF],
) -> ([f64; MAX_DOF], [f64; MAX_DOF]) {
    let zero = [0.0; MAX_DOF];
    let nominal = inverse_dynamics(model, ws, q, &zero, &zero);
    (nominal, ssm_lab::stopping::static_load(model, ws, q))
}

fn check(a: &CheckArgs) -> anyhow::Result<()> {
    let (model, notes) = ssm_model::files::load_model_with_notes(&a.file)
        .with_context(|| format!("loading {}", a.file.display()))?;
    let model = match a.payload_max {
        Some(kg) => model.with_payload_max(kg).context("--payload-max")?,
        None => model,
    };
    let text = std::fs::read_to_string(&a.file)?;
    let robot_file = ssm_model::is_robot_file(&text);
    let n = model.dof;
    let mut out = String::new();
    let mut problems: Vec<String> = Vec::new();
    let _ = writeln!(out, "{}: {}", a.file.display(), model.name);
    if robot_file {
        let s = ssm_model::robot_file::read_sources(&text, &a.file)?;
        let _ = writeln!(
            out,
            "  URDF {}, chain {} → {}",
            s.urdf_path.display(),
            s.file.base_link,
            s.file.tip_link
        );
        let _ = writeln!(
            out,
            "  capsules: {} ({})",
            model.ssl.len(),
            if s.file.ssl.is_empty() {
                "one per body from the joint origins (no [[ssl]]: `ssm fit-capsules` fits them to the collision geometry)"
            } else {
                "the robot file's [[ssl]]"
            }
        );
    } else {
        let _ = writeln!(out, "  a DH model file; capsules: {}", model.ssl.len());
    }
    let bodies = model.nominal_bodies();
    let arm_mass: f64 = bodies[..n].iter().map(|b| b.mass).sum();
    let _ = writeln!(
        out,
        "  joints {n}, moving bodies {n} ({arm_mass:.3} kg with the fixed links merged into them), payload bound {} kg",
        model.payload.mass_max
    );
    if let Some(notes) = &notes {
        for j in &notes.ignored_joints {
            let _ = writeln!(
                out,
                "  ignored: joint \"{j}\" moves a branch off the base (it cannot move the arm)"
            );
        }
        if notes.beyond_tip.is_empty() {
            let _ = writeln!(out, "  beyond the tip: nothing");
        } else {
            let _ = writeln!(
                out,
                "  beyond the tip: {:.3} kg in {} (not the arm's: the payload's; of the bound {} kg, {:.3} kg remain for the load)",
                notes.mass_beyond_tip,
                notes.beyond_tip.join(", "),
                model.payload.mass_max,
                (model.payload.mass_max - notes.mass_beyond_tip).max(0.0)
            );
            if notes.mass_beyond_tip > model.payload.mass_max {
                problems.push(format!(
                    "the links beyond the tip weigh {:.3} kg, more than the payload bound {} kg: \
                     raise [payload] mass_max to at least {:.3} kg plus the tool's load",
                    notes.mass_beyond_tip, model.payload.mass_max, notes.mass_beyond_tip
                ));
            }
        }
    }
    let _ = writeln!(
        out,
        "  limits: position, speed and effort from {}; acceleration and jerk from {} \
         (ours unless you set them: give your arm's)",
        if robot_file {
            "the URDF's <limit>"
        } else {
            "the model file"
        },
        if robot_file {
            "the robot file's [limits]"
        } else {
            "the model file"
        }
    );
    let g = model.gravity;
    let _ = writeln!(
        out,
        "  mount: {}, the floor {} m below the base origin, gravity [{}, {}, {}] m/s² in the base frame",
        match model.mount.kind {
            ssm_core::model::MountKind::Surface =>
                "on a surface (the arm stays on z >= 0 of the base, out of the base column)"
                    .to_string(),
            ssm_core::model::MountKind::Body { radius, .. } =>
                format!("on a body (the arm stays out of its capsule, radius {radius} m)"),
        },
        model.mount.floor_height,
        g[0],
        g[1],
        g[2]
    );
    let l = &model.limits;
    let _ = writeln!(
        out,
        "\n  joint | range rad         | q̇ max rad/s | q̈ max rad/s² | q⃛ max rad/s³ | effort N·m"
    );
    for i in 0..n {
        let _ = writeln!(
            out,
            "  {:>5} | {:>7.3} .. {:<7.3} | {:>11.3} | {:>13.2} | {:>13.1} | {:>10.1}",
            i + 1,
            l.q_min[i],
            l.q_max[i],
            l.qd_max[i],
            l.qdd_max[i],
            l.jerk_max[i],
            l.tau_max[i]
        );
    }
    // Gravity at home, and over a sample of the joint ranges.
    let mut ws = DynamicsWorkspace::new();
    let (nominal, worst) = gravity(&model, &mut ws, &model.home);
    let _ = writeln!(
        out,
        "\n  gravity at home (q̇ = q̈ = 0): nominal, robust |τ| (the box, the payload, friction), effort"
    );
    for i in 0..n {
        let use_pct = 100.0 * worst[i] / l.tau_max[i];
        let _ = writeln!(
            out,
            "  {:>5} | {:>9.2} | {:>9.2} | {:>8.1} | {:>5.1} %",
            i + 1,
            nominal[i],
            worst[i],
            l.tau_max[i],
            use_pct
        );
        if !(worst[i] <= l.tau_max[i]) {
            problems.push(format!(
                "joint {}: holding home needs up to {:.1} N·m (robust; nominal {:.1}), more than its effort {:.1} N·m: \
                 the arm cannot hold its home pose; choose a home the arm holds (e.g. the arm raised), or check \
                 the effort limit, the payload bound and the uncertainty box",
                i + 1,
                worst[i],
                nominal[i],
                l.tau_max[i]
            ));
        }
    }
    let mut peak = [0.0f64; MAX_DOF];
    let mut beyond = [0usize; MAX_DOF];
    for q in ssm_lab::stopping::draw_poses(&model, a.samples, 1) {
        let (_, w) = gravity(&model, &mut ws, &q);
        for i in 0..n {
            peak[i] = peak[i].max(w[i] / l.tau_max[i]);
            if w[i] > l.tau_max[i] {
                beyond[i] += 1;
            }
        }
    }
    let _ = writeln!(
        out,
        "\n  gravity over {} poses of the joint ranges (within ±π): largest robust |τ| / effort, poses beyond it",
        a.samples
    );
    for i in 0..n {
        let _ = writeln!(
            out,
            "  {:>5} | {:>5.1} % | {:>5.1} % of the poses",
            i + 1,
            100.0 * peak[i],
            100.0 * beyond[i] as f64 / a.samples as f64
        );
    }
    fastest_stops(a, &model, &mut out, &mut problems)?;
    // The reference scenario (the demo's and the bench's tasks).
    match ssm_testkit::scenario::reference_task(&model, 1, 100.0) {
        Ok(t) => {
            let _ = writeln!(
                out,
                "\n  reference scenario: draws a task for this mount ({} legs, seed 1)",
                t.waypoints.len().saturating_sub(1)
            );
        }
        Err(e) => problems.push(format!(
            "the reference scenario draws no task for this mount ({e}): the demo, the bench and \
             the simulator cannot run it; the service itself can"
        )),
    }
    print!("{out}");
    if problems.is_empty() {
        println!("\nfit: no problem found");
        Ok(())
    } else {
        println!("\nnot fit: {} problem(s)", problems.len());
        for p in &problems {
            println!("  problem: {p}");
        }
        Err(NotFit(problems.len()).into())
    }
}

/// Per joint, the fastest single-axis move from home (either direction)
/// for which the check finds a verified stop.
fn fastest_stops(
    a: &CheckArgs,
    model: &RobotModel,
    out: &mut String,
    problems: &mut Vec<String>,
) -> anyhow::Result<()> {
    use ssm_lab::stopping::fastest_verified_speed;
    let settings = ssm_model::files::load_config(&a.config)
        .with_context(|| format!("--config {}", a.config.display()))?
        .check;
    let _ = writeln!(
        out,
        "\n  fastest verified stop from home ({} law, limits \"{}\", t_wc {} s, work budget {}; \
         each joint alone, both directions, the slower one; within 1 % of q̇ max counts as q̇ max):",
        settings.search.law.name(),
        settings.verify.limits.name(),
        settings.search.t_wc,
        settings.search.work_budget
    );
    let _ = writeln!(
        out,
        "  joint | speed rad/s | of q̇ max | stop ms | stop rad | tool m | binds"
    );
    for j in 0..model.dof {
        let mut slowest: Option<ssm_lab::stopping::FastestSpeed> = None;
        for dir in [1.0, -1.0] {
            // A joint at its range end cannot move that way: skip it.
            let Ok(f) = fastest_verified_speed(model, &settings, &model.home, j, dir) else {
                continue;
            };
            if slowest.is_none_or(|s| f.speed < s.speed) {
                slowest = Some(f);
            }
        }
        let Some(f) = slowest else {
            let _ = writeln!(out, "  {:>5} | no room to move from home", j + 1);
            continue;
        };
        let top = model.limits.qd_max[j];
        match &f.stop {
            Some(s) => {
                let binds = s.binding.map_or("-".to_string(), |b| {
                    format!(
                        "joint {} {} ({:.0} %)",
                        b.joint + 1,
                        b.limit.name(),
                        100.0 * b.ratio
                    )
                });
                let _ = writeln!(
                    out,
                    "  {:>5} | {:>11.3} | {:>6.1} % | {:>7.1} | {:>8.3} | {:>6.3} | {binds}",
                    j + 1,
                    f.speed,
                    100.0 * f.speed / top,
                    1e3 * s.outcome.t_s,
                    s.joint_distance,
                    s.tool_distance
                );
            }
            None => {
                let _ = writeln!(out, "  {:>5} | none found", j + 1);
            }
        }
        let why = f.above.map_or(String::new(), |s| {
            let reason = s.outcome.fallback.map_or("", stop_failure);
            match s.violation {
                Some(v) => format!(
                    "{reason}: the longest stop breaks joint {}'s {} ({:.0} % of its limit)",
                    v.joint + 1,
                    v.limit.name(),
                    100.0 * v.ratio
                ),
                None => reason.to_string(),
            }
        });
        if f.stop.is_none() {
            problems.push(format!(
                "joint {}: the check finds no verified stop from home even at {:.4} rad/s ({why}): \
                 the service would stop the robot at every check; check the effort limits, the \
                 home pose, the payload bound and [limits]",
                j + 1,
                top / 1024.0
            ));
        } else if f.speed < 0.99 * top {
            let _ = writeln!(
                out,
                "        above {:.3} rad/s: {why}; the service answers stop to a faster move of joint {} \
                 from home (fix: limit the task's speed there, or give the arm's own [limits], a \
                 longer t_wc or a larger work budget)",
                f.speed,
                j + 1
            );
        }
    }
    Ok(())
}

fn stop_failure(e: ssm_core::stop::StopTimeError) -> &'static str {
    use ssm_core::stop::StopTimeError as E;
    match e {
        E::NoneVerified => "no stop within t_wc verifies",
        E::WorstCaseInfeasible => "even the longest stop within t_wc breaks a limit",
        E::ReversalBound => "every stop would reverse along the path",
        E::PathEnd => "the joint's range ends before it can stop",
        E::Budget => "the work budget runs out before a stop verifies",
    }
}

/// The exit code of an error of `ssm`: 1 for a file that loads but is not
/// fit, 2 for everything else.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<NotFit>().is_some() {
        1
    } else {
        2
    }
}
