//! `ssm`: the robust speed-and-separation monitoring service and its tools.
//!
//! Subcommands: `serve` (the daemon), `demo` (daemon, mock tracker and mock
//! controller as three processes over shared memory), `mock-controller`
//! (a 1 kHz controller on the reference task), `mock-tracker` (the walking
//! human), `dynamics` (torque and robust enclosures for states read as
//! JSON lines), `tightness` (enclosure width against a sampled inner
//! estimate), `bench` (the safety check on the reference scenario) and
//! `simulate` (the closed-loop reference experiments).
//!
//! `serve`, `record` and `replay` are the runtime's (`ssm_runtime`, whose
//! own binary `ssmd` is what the systemd unit runs, without the lab);
//! this binary composes them with the offline tools.

mod cli;
mod picture;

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
    /// Capsules fitted to a robot file's URDF collision geometry (its `[[ssl]]` section).
    FitCapsules(cli::fit_capsules::Args),
    /// The safety check on the reference scenario: latency, stop times, the SQP baseline.
    Bench(cli::bench::Args),
    /// The method's reference experiments in closed loop (robustness, payload sweep).
    Simulate(cli::simulate::Args),
    /// A 1 kHz controller on the reference task over shared memory (executes stops, restarts).
    MockController(cli::mock_controller::Args),
    /// The product demo: service, mock tracker and mock controller as three processes.
    Demo(cli::demo::Args),
    /// The walking human over shared memory.
    MockTracker(cli::mock_tracker::Args),
    /// The reference task as a task file for a C/C++ controller (client/examples/cpp).
    Task(cli::task::Args),
    /// The safety service: read robot, path and human over shared memory, publish commands.
    Serve(ssm_runtime::cli::serve::Args),
    /// The flight recorder: every sample of the four services into an MCAP file.
    Record(ssm_runtime::cli::record::Args),
    /// Re-run the check on a recording's inputs; compare every command bit for bit.
    Replay(cli::whatif::Args),
    /// Draw a serve report's compute-time histogram (DIR/service_latency.png).
    PlotLatency(cli::plot_latency::Args),
    /// The robot-file doctor: `ssm robot check FILE` says whether the service can run it, and why not.
    Robot(cli::robot::Args),
    /// The stopping-performance table of a robot file (category 1), with S_p and speed limits.
    StoppingReport(cli::stopping_report::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Logs (the daemon's summary lines) go to stderr; stdout stays data.
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_max_level(tracing::Level::INFO)
        .try_init();
    // iceoryx2 warns on every start that no config file of its own was
    // found (`./config/iceoryx2.toml`, `~/.config/iceoryx2/`, `/etc/iceoryx2/`)
    // and that it uses its defaults, which is what we want: the channel
    // settings are ours (shm-types). Only its errors are shown, unless
    // IOX2_LOG_LEVEL asks for more.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let result = match cli.command {
        Command::Dynamics(a) => cli::dynamics::run(&a),
        Command::Tightness(a) => cli::tightness::run(&a),
        Command::FitCapsules(a) => cli::fit_capsules::run(&a),
        Command::Bench(a) => cli::bench::run(&a),
        Command::Simulate(a) => cli::simulate::run(&a),
        Command::MockController(a) => cli::mock_controller::run(&a),
        Command::Demo(a) => cli::demo::run(&a),
        Command::MockTracker(a) => cli::mock_tracker::run(&a),
        Command::Task(a) => cli::task::run(&a),
        Command::Serve(a) => ssm_runtime::cli::serve::run(&a),
        Command::Record(a) => ssm_runtime::cli::record::run(&a),
        Command::Replay(a) => cli::whatif::run(&a),
        Command::PlotLatency(a) => cli::plot_latency::run(&a),
        Command::Robot(a) => cli::robot::run(&a),
        Command::StoppingReport(a) => cli::stopping_report::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ssm: error: {}", ssm_runtime::cli::error_text(&e));
            ExitCode::from(cli::robot::exit_code(&e))
        }
    }
}
