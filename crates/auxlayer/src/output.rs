//! Writing results: `trajectory.csv`, `events.csv`, `summary.json` and the effective
//! scenario (after overrides) as `scenario.toml`.

use crate::error::{Error, Result};
use crate::metrics::Summary;
use crate::scenario::Scenario;
use crate::sim::Run;
use std::path::{Path, PathBuf};

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |cause| Error::Io {
        path: path.to_path_buf(),
        cause,
    }
}

pub(crate) fn csv_err(path: &Path) -> impl Fn(csv::Error) -> Error + '_ {
    move |e| Error::Io {
        path: path.to_path_buf(),
        cause: std::io::Error::other(e.to_string()),
    }
}

/// Column names of `trajectory.csv`: `t, x1..xN, z1..zN, eta, nu, [extra...], d_norm`.
pub fn trajectory_header(n: usize, extra: &[String]) -> Vec<String> {
    let mut h = vec!["t".to_string()];
    h.extend((1..=n).map(|i| format!("x{i}")));
    h.extend((1..=n).map(|i| format!("z{i}")));
    h.push("eta".into());
    h.push("nu".into());
    h.extend(extra.iter().cloned());
    h.push("d_norm".into());
    h
}

/// Column names of the recorded rows of `run` (what `trajectory.csv` holds): `t`, `x<i>`
/// and `z<i>` of the recorded agents (1-based), the internal variables (`eta, nu` for a
/// layer-wide rule, `eta<i>, nu<i>` for a per-agent one, none for rules without them),
/// the extra states and `d_norm`. The second value says which entries of a row are kept.
pub fn trajectory_columns(sc: &Scenario, run: &Run) -> (Vec<String>, Vec<usize>) {
    let c = &run.trajectory.columns;
    let mut h = vec!["t".to_string()];
    let mut keep = Vec::new();
    let ids: Vec<usize> = c.agents.iter().map(|i| i + 1).collect();
    h.extend(ids.iter().map(|i| format!("x{i}")));
    h.extend(ids.iter().map(|i| format!("z{i}")));
    keep.extend(0..2 * c.n());
    if crate::trigger::EventRule::has_internal(&sc.trigger) {
        if c.internal == 1 {
            h.push("eta".into());
            h.push("nu".into());
        } else {
            h.extend(ids.iter().map(|i| format!("eta{i}")));
            h.extend(ids.iter().map(|i| format!("nu{i}")));
        }
        keep.extend(c.eta()..c.extra_start());
    }
    h.extend(sc.dynamics.extra_names());
    keep.extend(c.extra_start()..c.extra_start() + c.extra);
    h.push("d_norm".into());
    (h, keep)
}

/// How times are written: on the Euler grid, `k * dt` with the decimals of `dt` (so
/// `0.01143`, not `0.011430000000000001`); otherwise (or off the grid, at a breakpoint
/// the Euler step was cut at) the shortest text that reads back as the same number.
#[derive(Debug, Clone, Copy)]
pub struct TimeText {
    /// The Euler step and its number of decimals.
    grid: Option<(f64, usize)>,
}

impl TimeText {
    /// The time format of a scenario's runs.
    pub fn of(sc: &Scenario) -> TimeText {
        let grid = match sc.solver.method {
            crate::sim::Method::Euler { dt } => decimals(dt).map(|d| (dt, d)),
            crate::sim::Method::Adaptive { .. } => None,
        };
        TimeText { grid }
    }

    /// `t` as text.
    pub fn format(&self, t: f64) -> String {
        if let Some((dt, d)) = self.grid {
            let k = (t / dt).round();
            if (t - k * dt).abs() <= 1e-6 * dt {
                let s = format!("{t:.d$}");
                return if s.contains('.') {
                    s.trim_end_matches('0').trim_end_matches('.').to_string()
                } else {
                    s
                };
            }
        }
        format!("{t}")
    }
}

/// The number of decimals of `dt`'s shortest decimal text (`1e-5` -> 5, `0.0025` -> 4),
/// or `None` when it has more than 15 (no grid worth rounding to).
fn decimals(dt: f64) -> Option<usize> {
    let s = format!("{dt}");
    let d = s.split_once('.').map_or(0, |(_, frac)| frac.len());
    (d <= 15 && !s.contains('e')).then_some(d)
}

/// Writes `trajectory.csv`.
pub fn write_trajectory(path: &Path, sc: &Scenario, run: &Run) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(csv_err(path))?;
    let (header, keep) = trajectory_columns(sc, run);
    w.write_record(&header).map_err(csv_err(path))?;
    let tr = &run.trajectory;
    let time = TimeText::of(sc);
    let mut row = Vec::new();
    for ((t, y), d) in tr.t.iter().zip(&tr.y).zip(&tr.d_norm) {
        row.clear();
        row.push(time.format(*t));
        row.extend(keep.iter().map(|&k| format!("{}", y[k])));
        row.push(format!("{d}"));
        w.write_record(&row).map_err(csv_err(path))?;
    }
    w.flush().map_err(io(path))
}

/// Writes `events.csv` (`t, layer, agent`; `agent` is empty for a layer-wide sample).
pub fn write_events(path: &Path, sc: &Scenario, run: &Run) -> Result<()> {
    let time = TimeText::of(sc);
    let mut w = csv::Writer::from_path(path).map_err(csv_err(path))?;
    w.write_record(["t", "layer", "agent"])
        .map_err(csv_err(path))?;
    for e in &run.events {
        w.write_record([
            time.format(e.t),
            e.layer.name().to_string(),
            e.agent.map_or(String::new(), |a| a.to_string()),
        ])
        .map_err(csv_err(path))?;
    }
    w.flush().map_err(io(path))
}

/// Estimated size of `trajectory.csv` for the `record_dt` grid alone, bytes (rows at
/// events come on top unless `[output] record_events = false`).
pub fn estimated_trajectory_bytes(sc: &Scenario) -> u64 {
    let n = sc.output.agents.as_ref().map_or(sc.agents(), Vec::len) as u64;
    let internal = if sc.trigger.is_per_agent() { 2 * n } else { 2 };
    let cols = 2 + 2 * n + internal + sc.dynamics.extra_dim() as u64;
    let rows = (sc.t_end / sc.solver.record_dt).ceil() as u64 + 2;
    rows * cols * 20
}

/// Writes everything into `dir` (created if needed); returns the files written. Every
/// file is written under a temporary name first and renamed when all are complete, so
/// a failure part-way never leaves this run's files beside an earlier run's. With
/// `[output] events = false` no `events.csv` is written (an old one is removed).
pub fn write_run(dir: &Path, sc: &Scenario, run: &Run, summary: &Summary) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let tmp = |name: &str| dir.join(format!(".{name}.partial"));
    let mut files = Vec::new();
    write_trajectory(&tmp("trajectory.csv"), sc, run)?;
    files.push("trajectory.csv");
    if sc.output.events {
        write_events(&tmp("events.csv"), sc, run)?;
        files.push("events.csv");
    }
    let json = serde_json::to_string_pretty(summary).expect("summary serializes");
    let sum = tmp("summary.json");
    std::fs::write(&sum, json + "\n").map_err(io(&sum))?;
    files.push("summary.json");
    let scen = tmp("scenario.toml");
    let text = toml::to_string(&sc.file).map_err(|e| Error::Io {
        path: scen.clone(),
        cause: std::io::Error::other(e.to_string()),
    })?;
    std::fs::write(&scen, text).map_err(io(&scen))?;
    files.push("scenario.toml");
    if !sc.output.events {
        let old = dir.join("events.csv");
        if old.exists() {
            std::fs::remove_file(&old).map_err(io(&old))?;
        }
    }
    let mut out = Vec::new();
    for name in files {
        let fin = dir.join(name);
        std::fs::rename(tmp(name), &fin).map_err(io(&fin))?;
        out.push(fin);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_times_are_written_as_multiples_of_the_step() {
        let on = TimeText {
            grid: Some((1e-5, decimals(1e-5).unwrap())),
        };
        let t = 1143.0 * 1e-5;
        assert_eq!(format!("{t}"), "0.011430000000000001");
        assert_eq!(on.format(t), "0.01143");
        assert_eq!(on.format(0.0), "0");
        assert_eq!(on.format(20.0), "20");
        assert_eq!(on.format(1_999_999.0 * 1e-5), "19.99999");
        // Off the grid (a step cut at a breakpoint): the exact value.
        assert_eq!(on.format(0.0114312345), "0.0114312345");
        let quarter = TimeText {
            grid: Some((0.0025, decimals(0.0025).unwrap())),
        };
        assert_eq!(quarter.format(7.0 * 0.0025), "0.0175");
        assert_eq!(decimals(1e-20), None);
        let adaptive = TimeText { grid: None };
        assert_eq!(adaptive.format(t), "0.011430000000000001");
    }
}
