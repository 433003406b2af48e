//! The commands of the `auxlayer` binary. Each command is a thin layer over the library:
//! it reads arguments, calls `auxlayer`, and formats what comes back.
pub mod calibrate;
pub mod check;
pub mod cli;
pub mod figures;
#[cfg(feature = "net")]
pub mod net;
pub mod paper;
pub mod report;
pub mod reproduce;
pub mod robots;
pub mod run;

use anyhow::Result;
use std::process::ExitCode;

/// Runs a parsed command line; returns the exit code.
pub fn execute(cli: cli::Cli) -> Result<ExitCode> {
    match cli.command {
        cli::Command::Run(a) => run::run(&a),
        cli::Command::Check(a) => check::check(&a),
        cli::Command::Reproduce(a) => reproduce::reproduce(&a),
        cli::Command::Calibrate(a) => calibrate::calibrate(&a),
        #[cfg(feature = "net")]
        cli::Command::Net(a) => net::net(&a),
        #[cfg(feature = "net")]
        cli::Command::Node(a) => net::node(&a),
        #[cfg(feature = "net")]
        cli::Command::Watch(a) => net::watch(&a),
        #[cfg(feature = "net")]
        cli::Command::Keygen => net::keygen(),
    }
}
