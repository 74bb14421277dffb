//! `ssm dynamics`: one JSON state per line in, one JSON torque record out.

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use ssm_core::dynamics::{
    DynamicsWorkspace, interval_rnea, inverse_dynamics, robust_torque_bounds,
};
use ssm_shm_types::DOF;
use std::io::{BufRead, BufWriter, Write};
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model file.
    #[arg(long, default_value = "config/panda.toml")]
    model: PathBuf,
    /// Payload mass bound in kg (default: the model file's).
    #[arg(long)]
    payload_max: Option<f64>,
    /// Input file of JSON lines `{"q":[..7],"qd":[..7],"qdd":[..7]}`, or `-` for stdin.
    #[arg(long)]
    input: PathBuf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    q: [f64; DOF],
    qd: [f64; DOF],
    qdd: [f64; DOF],
}

#[derive(Serialize)]
struct Record {
    tau: [f64; DOF],
    tau_lo: [f64; DOF],
    tau_hi: [f64; DOF],
    naive_lo: [f64; DOF],
    naive_hi: [f64; DOF],
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let model = super::load_model(&args.model, "--model", args.payload_max)?;
    let reader: Box<dyn BufRead> = if args.input.as_os_str() == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        let f = std::fs::File::open(&args.input)
            .with_context(|| format!("opening input {}", args.input.display()))?;
        Box::new(std::io::BufReader::new(f))
    };
    let mut out = BufWriter::new(std::io::stdout().lock());
    let mut ws = DynamicsWorkspace::new();
    for (n, line) in reader.lines().enumerate() {
        let lineno = n + 1;
        let line = line.with_context(|| format!("input line {lineno}: cannot read"))?;
        if line.trim().is_empty() {
            bail!(
                "input line {lineno}: empty line; expected {{\"q\":[7 numbers],\"qd\":[7],\"qdd\":[7]}}"
            );
        }
        let s: State = serde_json::from_str(&line).with_context(|| {
            format!("input line {lineno}: expected {{\"q\":[7 numbers],\"qd\":[7],\"qdd\":[7]}}")
        })?;
        // Beyond the joint ranges or speed limits the torques are still
        // defined, but no robot state of the model is: say so.
        let l = &model.limits;
        for i in 0..s.q.len() {
            if !(l.q_min[i]..=l.q_max[i]).contains(&s.q[i]) {
                tracing::warn!(
                    line = lineno,
                    joint = i + 1,
                    q = s.q[i],
                    "q beyond the joint range"
                );
            }
            if s.qd[i].abs() > l.qd_max[i] {
                tracing::warn!(
                    line = lineno,
                    joint = i + 1,
                    qd = s.qd[i],
                    "qd beyond the speed limit"
                );
            }
        }
        let tau = inverse_dynamics(&model, &mut ws, &s.q, &s.qd, &s.qdd);
        let tight = robust_torque_bounds(&model, &mut ws, &s.q, &s.qd, &s.qdd);
        let naive = interval_rnea(&model, &mut ws, &s.q, &s.qd, &s.qdd);
        let rec = Record {
            tau,
            tau_lo: tight.map(|x| x.lo),
            tau_hi: tight.map(|x| x.hi),
            naive_lo: naive.map(|x| x.lo),
            naive_hi: naive.map(|x| x.hi),
        };
        // A non-finite input or result (an overflow, e.g. 1e300 rad/s) is
        // an error, not a `null` in the output.
        let finite = [&s.q, &s.qd, &s.qdd, &rec.tau, &rec.tau_lo, &rec.tau_hi]
            .iter()
            .all(|a| a.iter().all(|x| x.is_finite()));
        if !finite {
            bail!(
                "input line {lineno}: the torques are not finite (input out of any physical range)"
            );
        }
        serde_json::to_writer(&mut out, &rec)?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    Ok(())
}
