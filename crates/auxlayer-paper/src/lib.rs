//! The paper's simulation section as a library: the paper's numbers and scenarios
//! (`paper`), the calibration of the values it does not give (`calibrate`), the jobs of
//! `reproduce` and their outputs (`reproduce`), the figures of a run (`figures`,
//! `robots`), the checks of the paper's claims, the tables and `report.html` (`report`),
//! and the comparison with W-MSR the report has a section on (`against`).
//!
//! The `auxlayer` binary and the Python module both call it; neither progress bars nor
//! printing live here: a long call reports its steps through [`Progress`] and returns the
//! lines a terminal shows.
pub mod against;
pub mod calibrate;
pub mod check_text;
mod error;
pub mod figures;
pub mod paper;
pub mod report;
pub mod reproduce;
pub mod robots;
pub mod runs;

pub use error::{Context, Error, Result};

/// Where a long call (`reproduce`, `calibrate`) reports how far it is. Called from
/// several threads at once.
pub trait Progress: Sync {
    /// The number of steps the call will take (said again, with the steps it takes in
    /// the end, once it knows them: a search may stop before its budget).
    fn begin(&self, _total: u64) {}
    /// What the call does now.
    fn message(&self, _what: &str) {}
    /// `steps` more steps are done.
    fn advance(&self, _steps: u64) {}
}

/// Reports nothing.
pub struct Silent;

impl Progress for Silent {}
