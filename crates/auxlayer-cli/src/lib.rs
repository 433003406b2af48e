//! The commands of the `auxlayer` binary. Each command is a thin layer over the library:
//! it reads arguments, calls `auxlayer`, and formats what comes back.
pub mod calibrate;
pub mod check;
pub mod cli;
pub mod common;
pub mod compare;
#[cfg(feature = "foxglove")]
pub mod foxglove;
pub mod mcap;
#[cfg(feature = "net")]
pub mod net;
#[cfg(feature = "net")]
pub mod net_common;
#[cfg(feature = "net")]
pub mod net_single;
pub mod reproduce;
pub mod run;

use anyhow::Result;
use std::process::ExitCode;

/// A command line whose flags do not go together, or a flag's value that is not of its
/// form, found after clap's own checks: the binary exits with status 2 and clap's hint,
/// as for clap's usage errors (README, "Output streams and exit status").
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Returns early with a [`UsageError`] of the formatted message.
#[macro_export]
macro_rules! usage {
    ($($arg:tt)*) => {
        return Err($crate::UsageError(format!($($arg)*)).into())
    };
}

/// The scenario's `[network]` section checked by the networked runtime's own parser, as
/// `net` and `node` read it: with the runtime built in (feature `net`), an unknown key or
/// a bad value there is an error for `run` and `check` too. Without it the section is
/// kept as written, unread.
pub fn check_network(
    sc: &auxlayer::Scenario,
    file: &std::path::Path,
    overrides: &[String],
) -> Result<(), String> {
    #[cfg(feature = "net")]
    {
        use auxlayer_net::config::{parse_network, set_noted};
        let section = sc.network.clone().map(toml::Value::Table);
        parse_network(section.as_ref())
            .map(|_| ())
            .map_err(|e| format!("{}: {}", file.display(), set_noted(e, overrides)))
    }
    #[cfg(not(feature = "net"))]
    {
        let _ = (sc, file, overrides);
        Ok(())
    }
}

/// Runs a parsed command line; returns the exit code.
pub fn execute(cli: cli::Cli) -> Result<ExitCode> {
    match cli.command {
        cli::Command::Run(a) => run::run(&a),
        cli::Command::Check(a) => check::check(&a),
        cli::Command::Reproduce(a) => reproduce::reproduce(&a),
        cli::Command::Calibrate(a) => calibrate::calibrate(&a),
        cli::Command::Compare(a) => compare::compare(&a),
        #[cfg(feature = "net")]
        cli::Command::Net(a) => net::net(&a),
        #[cfg(feature = "net")]
        cli::Command::Node(a) => net::node(&a),
        #[cfg(feature = "net")]
        cli::Command::Watch(a) => net::watch(&a),
        #[cfg(feature = "net")]
        cli::Command::Merge(a) => net::merge(&a),
        #[cfg(feature = "net")]
        cli::Command::Keygen => net::keygen(),
    }
}

/// A closed stdout (`auxlayer run ... | head -1`) ends the process as it ends other Unix
/// tools: by SIGPIPE, whose default action Rust's runtime replaces by "ignore" (so that
/// every print after it would panic). Files already written stay as they are (README,
/// "Output streams and exit status"). zenoh's TCP links are unaffected: they write with
/// Rust's `TcpStream::write`, which passes `MSG_NOSIGNAL` (a closed peer is an error).
/// A command that serves WebSockets (`--foxglove`) calls it once its server has stopped.
#[cfg(unix)]
pub fn restore_sigpipe() {
    // SAFETY: `signal` with `SIG_DFL` installs no handler code; changing a signal's
    // disposition is safe from any thread.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
pub fn restore_sigpipe() {}
