//! `ssm`: the robust speed-and-separation monitoring service and its tools.
//!
//! Subcommands: `dynamics` (torque and robust enclosures for states read as
//! JSON lines), `tightness` (enclosure width against a sampled inner
//! estimate), `bench` (the safety check on the reference scenario).

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ssm",
    version,
    about = "Robust speed-and-separation monitoring for collaborative robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Nominal torque and robust torque enclosures for states given as JSON lines.
    Dynamics(cli::dynamics::Args),
    /// How much wider than a sampled inner estimate each enclosure is.
    Tightness(cli::tightness::Args),
    /// The safety check on the reference scenario: latency, stop times, the SQP baseline.
    Bench(cli::bench::Args),
    /// The method's reference experiments in closed loop (robustness, payload sweep).
    Simulate(cli::simulate::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Dynamics(a) => cli::dynamics::run(&a),
        Command::Tightness(a) => cli::tightness::run(&a),
        Command::Bench(a) => cli::bench::run(&a),
        Command::Simulate(a) => cli::simulate::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ssm: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
