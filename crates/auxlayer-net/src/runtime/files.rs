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
        if append && exists {
            trim_partial_line(path)?;
        }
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

/// Cuts a log file after its last whole line: a node killed while it wrote may have left
/// half a line, which the next life's first line would otherwise be glued to.
pub(crate) fn trim_partial_line(path: &Path) -> Result<(), NetError> {
    let bytes = std::fs::read(path).map_err(NetError::io("read", path))?;
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if keep < bytes.len() {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(NetError::io("open", path))?;
        f.set_len(keep as u64)
            .map_err(NetError::io("truncate", path))?;
    }
    Ok(())
}

/// Writes `v` as pretty JSON to `path`.
pub(crate) fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<(), NetError> {
    std::fs::write(path, serde_json::to_string_pretty(v).expect("serializes"))
        .map_err(NetError::io("write", path))
}

/// Reads the JSON file `path` as a `T`; `None` when it is missing or is no `T`.
pub(crate) fn read_json_file<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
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
