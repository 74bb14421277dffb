//! `ssm task --out FILE`: the reference task (the one `ssm mock-controller`
//! runs) as a task file for a controller built on the C library
//! (`client/examples/cpp/controller.cpp`): the first line `dof
//! leg_duration_s`, then one waypoint per line (the start pose first), the
//! joint positions in rad; `#` lines are comments.

use anyhow::Context;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model or robot file, instead of the settings' `model`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Service settings (they name the model).
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Scenario seed (as `ssm mock-controller --seed`).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where to write the task file.
    #[arg(long)]
    out: PathBuf,
}

/// The task file of `task`'s waypoints.
pub fn task_file(task: &ssm_testkit::scenario::Task, what: &str) -> String {
    let mut s = format!(
        "# {what}\n# dof leg_duration_s, then one waypoint per line (rad), the start pose first\n{} {}\n",
        task.dof, task.leg_duration
    );
    for w in &task.waypoints {
        let row: Vec<String> = w[..task.dof].iter().map(|x| format!("{x:?}")).collect();
        let _ = writeln!(s, "{}", row.join(" "));
    }
    s
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let cfg = super::load_config(&args.config)?;
    let model = super::model_for(&args.config, &cfg, args.model.as_deref(), None)?;
    let task = ssm_testkit::scenario::reference_task(&model, args.seed, 0.0)
        .map_err(|e| anyhow::anyhow!("scenario: {e}"))?;
    let what = format!(
        "ssm reference task, robot {}, seed {} ({} waypoints)",
        model.name,
        args.seed,
        task.waypoints.len()
    );
    std::fs::write(&args.out, task_file(&task, &what))
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!("{}", args.out.display());
    Ok(())
}
