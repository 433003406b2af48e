//! `--mcap FILE` and `[output] mcap`: a run as an MCAP recording of ROS 2 messages
//! (crate `auxlayer-ros`; topics in `docs/VIEWING.md`).
use anyhow::{Context, Result};
use auxlayer::{Run, Scenario};
use auxlayer_ros::record::NumberedEvent;
use auxlayer_ros::{LogClock, RunMessages};
use std::path::{Path, PathBuf};

/// The recording to write: `--mcap FILE` as given (relative to the working directory),
/// else `[output] mcap` (relative to the output directory unless absolute), else none.
pub fn target(flag: Option<&Path>, sc: &Scenario, out: &Path) -> Option<PathBuf> {
    match (flag, &sc.output.mcap) {
        (Some(p), _) => Some(p.to_path_buf()),
        (None, Some(p)) => Some(out.join(p)),
        (None, None) => None,
    }
}

/// Writes the recording; returns its path.
pub fn write(
    path: &Path,
    sc: &Scenario,
    run: &Run,
    events: &[NumberedEvent],
    clock: LogClock,
) -> Result<PathBuf> {
    auxlayer_ros::write_run(path, sc, run, RunMessages { events, clock })
        .with_context(|| format!("writing the MCAP recording {}", path.display()))?;
    Ok(path.to_path_buf())
}
