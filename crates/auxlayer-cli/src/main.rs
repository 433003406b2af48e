//! `auxlayer`: the command line over the `auxlayer` library.
use auxlayer_cli::{cli::Cli, execute};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    if let Err(message) = auxlayer::processor_supported() {
        eprintln!("error: {message}");
        return ExitCode::from(1);
    }
    let cli = Cli::parse();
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
