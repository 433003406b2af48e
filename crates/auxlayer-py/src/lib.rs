//! `auxlayer._native`: the extension module under the Python package `auxlayer`
//! (`python/auxlayer/`). It is deliberately low level: the Python wrapper builds the
//! user-facing `Scenario`, `Result`, `check`, `sweep` and `reproduce` on it.
//!
//! Every call into the library lives in [`library`]; this file only converts between
//! Python and the plain types found there, and releases the GIL around the work.
#![warn(missing_docs)]

pub mod library;

use library::{Failure, KeptRun, Loaded, Reproduced, RunData, Source};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::PyByteArray;
use std::path::PathBuf;

/// Raises a failure as the Python exception of `auxlayer._errors` it maps to.
fn raise(py: Python<'_>, f: Failure) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let errors = py.import("auxlayer._errors")?;
        let exc = match f.clone() {
            Failure::Scenario {
                message,
                key,
                value,
                expected,
            } => errors
                .getattr("ScenarioError")?
                .call1((message, key, value, expected))?,
            Failure::Design { message } => errors.getattr("DesignError")?.call1((message,))?,
            Failure::Io { message } => return Ok(PyOSError::new_err(message)),
            Failure::Other { message } => errors.getattr("AuxlayerError")?.call1((message,))?,
        };
        Ok(PyErr::from_value(exc))
    };
    build().unwrap_or_else(|e| e)
}

/// A validated scenario with where it came from.
#[pyclass(module = "auxlayer._native", frozen)]
pub struct NativeScenario {
    source: Source,
    loaded: Loaded,
}

impl NativeScenario {
    fn load(py: Python<'_>, source: Source) -> PyResult<Self> {
        let loaded = source.load().map_err(|f| raise(py, f))?;
        Ok(NativeScenario { source, loaded })
    }
}

#[pymethods]
impl NativeScenario {
    /// Reads, overrides and validates a scenario file.
    #[staticmethod]
    fn from_path(py: Python<'_>, path: PathBuf, overrides: Vec<String>) -> PyResult<Self> {
        let source = Source::from_path(&path)
            .map_err(|f| raise(py, f))?
            .with_overrides(&overrides);
        Self::load(py, source)
    }

    /// Parses, overrides and validates scenario text; `origin` is the path named in
    /// messages, `name` the name when the text has none.
    #[staticmethod]
    fn from_toml(
        py: Python<'_>,
        text: String,
        name: String,
        origin: String,
        overrides: Vec<String>,
    ) -> PyResult<Self> {
        Self::load(
            py,
            Source {
                text,
                origin: origin.into(),
                default_name: name,
                overrides,
            },
        )
    }

    /// The same source with more overrides (`key=value`, TOML values), validated again.
    fn with_overrides(&self, py: Python<'_>, overrides: Vec<String>) -> PyResult<Self> {
        Self::load(py, self.source.with_overrides(&overrides))
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.loaded.name().to_string()
    }

    /// Agents per layer.
    #[getter]
    fn agents(&self) -> usize {
        self.loaded.agents()
    }

    /// The overrides applied, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.source.overrides.clone()
    }

    /// The path named in messages.
    #[getter]
    fn origin(&self) -> String {
        self.source.origin.display().to_string()
    }

    /// The effective scenario as TOML.
    fn to_toml(&self) -> String {
        self.loaded.to_toml()
    }

    /// `auxlayer check --json`'s content (JSON text).
    fn check(&self) -> String {
        self.loaded.check_json()
    }

    /// Simulates, with the GIL released.
    fn run(&self, py: Python<'_>) -> NativeRun {
        let loaded = &self.loaded;
        let (data, kept) = py.detach(|| loaded.run_kept());
        NativeRun { data, kept }
    }

    /// Writes `run` (a run of this scenario) as an MCAP recording, with the GIL released.
    fn write_mcap(&self, py: Python<'_>, run: &NativeRun, path: PathBuf) -> PyResult<()> {
        let loaded = &self.loaded;
        py.detach(|| loaded.write_mcap(&run.kept, &path))
            .map_err(|f| raise(py, f))
    }
}

/// Copies `values` into a new `bytearray` (native-endian f64), for `numpy.frombuffer`.
fn f64_bytes<'py>(py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyByteArray>> {
    PyByteArray::new_with(py, values.len() * 8, |buf| {
        for (chunk, v) in buf.chunks_exact_mut(8).zip(values) {
            chunk.copy_from_slice(&v.to_ne_bytes());
        }
        Ok(())
    })
}

/// One run's results.
#[pyclass(module = "auxlayer._native", frozen)]
pub struct NativeRun {
    data: RunData,
    kept: KeptRun,
}

#[pymethods]
impl NativeRun {
    /// `summary.json`'s content (JSON text).
    #[getter]
    fn summary_json(&self) -> &str {
        &self.data.summary_json
    }

    /// Trajectory column names.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.data.columns.clone()
    }

    /// Recorded rows.
    #[getter]
    fn rows(&self) -> usize {
        self.data.rows
    }

    /// Wall time of the simulation alone, seconds.
    #[getter]
    fn solve_s(&self) -> f64 {
        self.data.solve_s
    }

    /// The trajectory, row-major float64, `rows x len(columns)`.
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        f64_bytes(py, &self.data.trajectory)
    }

    /// Event times (float64).
    fn event_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        f64_bytes(py, &self.data.event_t)
    }

    /// `x_avg`, the mean of every agent's state, at each row (float64; empty for a
    /// single-layer protocol's run).
    fn x_avg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyByteArray>> {
        f64_bytes(py, &self.data.x_avg)
    }

    /// Event layers.
    fn event_layers(&self) -> Vec<&'static str> {
        self.data.event_layer.clone()
    }

    /// Event agents (1-based; 0 for a layer-wide rule).
    fn event_agents(&self) -> Vec<u32> {
        self.data.event_agent.clone()
    }
}

/// Runs `scenario` with each set of extra overrides in parallel (rayon, GIL released);
/// returns each run's summary (JSON text), in order.
#[pyfunction]
fn sweep(
    py: Python<'_>,
    scenario: &NativeScenario,
    sets: Vec<Vec<String>>,
) -> PyResult<Vec<String>> {
    let source = &scenario.source;
    py.detach(|| library::sweep(source, &sets))
        .map_err(|f| raise(py, f))
}

/// `auxlayer compare`: the scenario under each protocol, as JSON text.
#[pyfunction]
fn compare(
    py: Python<'_>,
    scenario: &NativeScenario,
    protocols: Vec<String>,
    band: f64,
) -> PyResult<String> {
    let source = &scenario.source;
    py.detach(|| library::compare(source, &protocols, band))
        .map_err(|f| raise(py, f))
}

/// `auxlayer reproduce`; returns whether every run completed.
#[pyfunction]
#[pyo3(signature = (out, sweep_points, scenarios=None))]
fn reproduce(
    py: Python<'_>,
    out: PathBuf,
    sweep_points: usize,
    scenarios: Option<PathBuf>,
) -> PyResult<bool> {
    py.detach(|| library::reproduce(&out, sweep_points, scenarios.as_deref()))
        .map(|r| r == Reproduced::Completed)
        .map_err(|f| raise(py, f))
}

/// Scenario TOML text from a JSON object.
#[pyfunction]
fn toml_from_json(py: Python<'_>, json: &str) -> PyResult<String> {
    library::toml_from_json(json).map_err(|f| raise(py, f))
}

/// The extension module.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    auxlayer::processor_supported()
        .map_err(|e| pyo3::exceptions::PyImportError::new_err(e.to_string()))?;
    m.add_class::<NativeScenario>()?;
    m.add_class::<NativeRun>()?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(toml_from_json, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
