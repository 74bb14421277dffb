//! `ssmd`: the safety service as it runs beside the robot (the systemd
//! unit's binary). Three subcommands, the same as `ssm`'s: `serve` (the
//! daemon), `record` (the flight recorder), `replay` (the check re-run on
//! a recording, every command compared bit for bit). Its dependency tree
//! holds no optimiser, plotting, random numbers or lab; the offline tools
//! (demo, mocks, bench, simulator, pictures) are the `ssm` command's.

use clap::{Parser, Subcommand};
use ssm_runtime::cli;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ssmd",
    version,
    about = "The speed-and-separation monitoring safety service (runtime only; offline tools: ssm)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The safety service: read robot, path and human over shared memory, publish commands.
    Serve(cli::serve::Args),
    /// The flight recorder: every sample of the four services into an MCAP file.
    Record(cli::record::Args),
    /// Re-run the check on a recording's inputs; compare every command bit for bit.
    Replay(cli::replay::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Logs (the daemon's summary lines) go to stderr, plain text (journald
    // under systemd); stdout stays data.
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(false)
        .with_max_level(tracing::Level::INFO)
        .try_init();
    // iceoryx2 warns on every start that it found no config file of its
    // own and uses its defaults, which is what we want (the channel
    // settings are ours, shm-types): only its errors are shown, unless
    // IOX2_LOG_LEVEL asks for more.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let result = match cli.command {
        Command::Serve(a) => cli::serve::run(&a),
        Command::Record(a) => cli::record::run(&a),
        Command::Replay(a) => cli::replay::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("ssmd: error: {}", cli::error_text(&e));
            ExitCode::from(2)
        }
    }
}
