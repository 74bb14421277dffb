//! `ssm mock-tracker`: the walking human of the reference experiment,
//! published over shared memory at a fixed rate.

use anyhow::Context;
use iceoryx2::prelude::*;
use ssm_client::ports::TrackerPorts;
use ssm_runtime::{monotonic_ns, sleep_until};
use ssm_shm_types::{CONTRACT_VERSION, HumanState};
use ssm_testkit::scenario::{HumanModel, walking_human};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Service-name prefix (must match `ssm serve --prefix`).
    #[arg(long, default_value = "")]
    prefix: String,
    /// Samples per second.
    #[arg(long, default_value_t = 1000.0)]
    rate_hz: f64,
    /// Stop after this many seconds (default: until SIGINT/SIGTERM).
    #[arg(long)]
    seconds: Option<f64>,
    /// Lateral offset of the walking line from the robot base, m.
    #[arg(long, default_value_t = 0.5)]
    distance: f64,
    /// Robot model or robot file whose mount says where the floor is (the
    /// human walks on it); without it, on the base's own `xy` plane.
    #[arg(long)]
    model: Option<std::path::PathBuf>,
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if !(args.rate_hz > 0.0 && args.rate_hz <= 10_000.0) {
        anyhow::bail!("--rate-hz must be in (0, 10000]");
    }
    let node = NodeBuilder::new()
        .name(&NodeName::new("ssm_mock_tracker")?)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<ipc::Service>()
        .context("creating the iceoryx2 node")?;
    let name = ssm_shm_types::services::service_name(&args.prefix, ssm_shm_types::services::HUMAN);
    let ports = TrackerPorts::open(&node, &args.prefix)?;
    let floor = match &args.model {
        Some(m) => ssm_testkit::scenario::FloorFrame::of(
            &ssm_model::files::load_model(m).with_context(|| format!("--model {}", m.display()))?,
        ),
        None => ssm_testkit::scenario::FloorFrame::BASE,
    };
    let human = HumanModel {
        start: [-1.0, args.distance],
        end: [1.0, args.distance],
        floor,
        ..HumanModel::default()
    };
    let period = (1e9 / args.rate_hz) as u64;
    let t0 = monotonic_ns()?;
    let end = args.seconds.map(|s| t0 + (s * 1e9) as u64);
    let mut deadline = t0;
    let mut seq = 0u64;
    tracing::info!(%name, rate_hz = args.rate_hz, "ssm mock-tracker: running");
    while node.wait(core::time::Duration::ZERO).is_ok() {
        let now = monotonic_ns()?;
        if end.is_some_and(|e| now >= e) {
            break;
        }
        seq += 1;
        let caps = walking_human(&human, (now - t0) as f64 * 1e-9);
        let mut s = HumanState {
            version: CONTRACT_VERSION,
            count: caps.len() as u32,
            seq,
            stamp_ns: now,
            ..Default::default()
        };
        s.capsules[..caps.len()].copy_from_slice(&caps);
        if !ports.human.send(s) {
            tracing::warn!("human sample not sent");
        }
        deadline += period;
        if deadline < now {
            deadline = now + period;
        }
        sleep_until(deadline)?;
    }
    tracing::info!(samples = seq, "ssm mock-tracker: done");
    Ok(())
}
