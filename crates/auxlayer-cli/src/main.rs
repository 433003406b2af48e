//! `auxlayer`: the command line over the `auxlayer` library.
use auxlayer_cli::{cli::Cli, execute};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    if !serves_websockets(&cli) {
        auxlayer_cli::restore_sigpipe();
    }
    if let Err(message) = auxlayer::processor_supported() {
        eprintln!("error: {message}");
        return ExitCode::from(1);
    }
    match execute(cli) {
        Ok(code) => code,
        Err(err) => {
            // A closed pipe (e.g. `auxlayer run ... --json | head`) is not an error.
            if err.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            if let Some(u) = err.downcast_ref::<auxlayer_cli::UsageError>() {
                eprintln!("error: {u}\n\nFor more information, try '--help'.");
                return ExitCode::from(2);
            }
            eprintln!("error: {err:#}");
            ExitCode::from(1)
        }
    }
}

/// Whether the command serves a Foxglove WebSocket server (`--foxglove`): its writes to
/// a client that went away must stay errors, not a signal that ends the run, so it keeps
/// Rust's "ignore SIGPIPE" until the server has stopped (then it restores the default
/// before printing its results).
fn serves_websockets(cli: &Cli) -> bool {
    #[cfg(feature = "foxglove")]
    {
        use auxlayer_cli::cli::Command;
        match &cli.command {
            Command::Net(a) => a.foxglove.is_some(),
            Command::Watch(a) => a.foxglove.is_some(),
            _ => false,
        }
    }
    #[cfg(not(feature = "foxglove"))]
    {
        let _ = cli;
        false
    }
}
