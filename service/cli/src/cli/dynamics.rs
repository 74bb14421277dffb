//! `ssm dynamics`: one JSON state per line in, one JSON torque record out.

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use ssm_core::dynamics::{
    DynamicsWorkspace, interval_rnea, inverse_dynamics, robust_torque_bounds,
};
use ssm_shm_types::pad;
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
    /// Input file of JSON lines `{"q":[..],"qd":[..],"qdd":[..]}` (arrays of
    /// the model's DOF), or `-` for stdin.
    #[arg(long)]
    input: PathBuf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

#[derive(Serialize)]
struct Record {
    tau: Vec<f64>,
    tau_lo: Vec<f64>,
    tau_hi: Vec<f64>,
    naive_lo: Vec<f64>,
    naive_hi: Vec<f64>,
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
    let dof = model.dof;
    let shape = format!("{{\"q\":[{dof} numbers],\"qd\":[{dof}],\"qdd\":[{dof}]}}");
    for (n, line) in reader.lines().enumerate() {
        let lineno = n + 1;
        let line = line.with_context(|| format!("input line {lineno}: cannot read"))?;
        if line.trim().is_empty() {
            bail!("input line {lineno}: empty line; expected {shape}");
        }
        let s: State = serde_json::from_str(&line)
            .with_context(|| format!("input line {lineno}: expected {shape}"))?;
        for (name, v) in [("q", &s.q), ("qd", &s.qd), ("qdd", &s.qdd)] {
            if v.len() != dof {
                bail!(
                    "input line {lineno}: `{name}` has {} numbers; the model ({}) has {dof} joints: expected {shape}",
                    v.len(),
                    model.name
                );
            }
        }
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
        let (q, qd, qdd) = (pad(&s.q), pad(&s.qd), pad(&s.qdd));
        let tau = inverse_dynamics(&model, &mut ws, &q, &qd, &qdd);
        let tight = robust_torque_bounds(&model, &mut ws, &q, &qd, &qdd);
        let naive = interval_rnea(&model, &mut ws, &q, &qd, &qdd);
        let rec = Record {
            tau: tau[..dof].to_vec(),
            tau_lo: tight[..dof].iter().map(|x| x.lo).collect(),
            tau_hi: tight[..dof].iter().map(|x| x.hi).collect(),
            naive_lo: naive[..dof].iter().map(|x| x.lo).collect(),
            naive_hi: naive[..dof].iter().map(|x| x.hi).collect(),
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
