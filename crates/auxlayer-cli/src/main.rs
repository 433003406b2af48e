//! `auxlayer`: the command line over the `auxlayer` library.
use auxlayer_cli::{cli::Cli, execute};
use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    restore_sigpipe();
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

/// A closed stdout (`auxlayer run ... | head -1`) ends the process as it ends other Unix
/// tools: by SIGPIPE, whose default action Rust's runtime replaces by "ignore" (so that
/// every print after it would panic). Files already written stay as they are (README,
/// "Output streams and exit status"). zenoh's TCP links are unaffected: they write with
/// Rust's `TcpStream::write`, which passes `MSG_NOSIGNAL` (a closed peer is an error).
#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: called first in `main`, before any other thread exists; `signal` with
    // `SIG_DFL` installs no handler code.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn restore_sigpipe() {}
