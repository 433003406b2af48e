//! What a node writes: its log files (`events.csv`, `samples.csv`) and its live status.

use crate::error::NetError;
use crate::record::Status;
use std::io::Write;
use std::path::Path;
use zenoh::Wait;

/// Appends CSV lines to a node's log file.
pub(crate) struct Log {
    file: std::io::BufWriter<std::fs::File>,
}

impl Log {
    pub(crate) fn open(path: &Path, header: &str, append: bool) -> Result<Self, NetError> {
        let exists = path.is_file();
        let f = std::fs::OpenOptions::new()
            .create(true)
            .append(append)
            .write(true)
            .truncate(!append)
            .open(path)
            .map_err(NetError::io("open", path))?;
        let mut log = Log {
            file: std::io::BufWriter::new(f),
        };
        if !(append && exists) {
            log.line(header);
        }
        Ok(log)
    }
    pub(crate) fn line(&mut self, s: &str) {
        let _ = writeln!(self.file, "{s}");
    }
    pub(crate) fn flush(&mut self) {
        let _ = self.file.flush();
    }
}

/// The data lines of a CSV log, as numbers (lines that do not parse are skipped).
pub(crate) fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    text.lines()
        .skip(1)
        .filter_map(|l| l.split(',').map(|v| v.parse().ok()).collect())
        .collect()
}

/// The last data line of a CSV log, as numbers.
pub(crate) fn last_row(path: &Path) -> Option<Vec<f64>> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .last()?;
    line.split(',').map(|v| v.parse().ok()).collect()
}

pub(crate) fn publish_status(p: &zenoh::pubsub::Publisher<'_>, s: &Status) {
    let _ = p
        .put(serde_json::to_vec(s).expect("status serializes"))
        .wait();
}
