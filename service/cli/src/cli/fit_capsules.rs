//! `ssm fit-capsules ROBOT_FILE`: capsules fitted to the URDF's collision
//! geometry, printed as the robot file's `[[ssl]]` section (or appended to
//! it with `--write`), for the user to check and edit.

use anyhow::{Context, bail};
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The robot file (it names the URDF).
    robot_file: PathBuf,
    /// Append the section to the robot file (which must have no `[[ssl]]`
    /// yet) instead of printing it.
    #[arg(long)]
    write: bool,
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let caps = ssm_lab::fit_capsules::fit_robot_file(&args.robot_file)
        .with_context(|| format!("fitting capsules for {}", args.robot_file.display()))?;
    for c in &caps {
        tracing::info!(
            link = %c.link,
            radius = c.radius,
            points = c.points,
            "capsule fitted"
        );
    }
    let section = ssm_lab::fit_capsules::to_toml(&caps);
    if !args.write {
        print!("{section}");
        return Ok(());
    }
    let text = std::fs::read_to_string(&args.robot_file)
        .with_context(|| format!("reading {}", args.robot_file.display()))?;
    if text.lines().any(|l| l.trim() == "[[ssl]]") {
        bail!(
            "{} has capsules already ([[ssl]]): remove them to fit new ones, or print with no --write",
            args.robot_file.display()
        );
    }
    let mut out = text;
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out.push('\n');
    out.push_str(&section);
    // The whole file, capsules included, must load before a byte of it is
    // written; then it replaces the old one in one rename (same folder),
    // so a failure leaves the robot file as it was.
    ssm_model::robot_file::robot_file_model(&out, &args.robot_file).with_context(|| {
        format!(
            "the fitted capsules do not load; {} is unchanged (print them with no --write, \
             fix them by hand and add them)",
            args.robot_file.display()
        )
    })?;
    let tmp = args.robot_file.with_extension("toml.fit-capsules.tmp");
    std::fs::write(&tmp, &out).with_context(|| format!("writing {}", tmp.display()))?;
    if let Err(e) = std::fs::rename(&tmp, &args.robot_file) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("replacing {}", args.robot_file.display()));
    }
    println!(
        "{} capsules written to {}",
        caps.len(),
        args.robot_file.display()
    );
    Ok(())
}
