//! Errors of the library. Every variant carries the facts a user needs to fix the input:
//! the field, the value and what was expected.

use std::path::PathBuf;

/// The library's error type.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario value is out of its allowed range or of the wrong shape.
    #[error("`{field}` = {value}: expected {expected}")]
    Invalid {
        /// Dotted path of the scenario key, e.g. `trigger.c1`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// What the key accepts.
        expected: String,
    },
    /// A graph edge connects an agent with itself.
    #[error(
        "`{field}`: edge [{agent}, {agent}] is a self-loop; an agent is not its own neighbour"
    )]
    SelfLoop {
        /// Scenario key of the edge list.
        field: String,
        /// The agent (numbered from 1).
        agent: usize,
    },
    /// The same undirected edge appears twice.
    #[error("`{field}`: edge [{a}, {b}] is listed twice (edges are undirected: [{a}, {b}] and [{b}, {a}] are the same edge)")]
    DuplicateEdge {
        /// Scenario key of the edge list.
        field: String,
        /// First agent.
        a: usize,
        /// Second agent.
        b: usize,
    },
    /// An edge or pinned entry names an agent that does not exist.
    #[error("`{field}`: agent {agent} is out of range: agents are numbered 1..={n}")]
    AgentOutOfRange {
        /// Scenario key.
        field: String,
        /// The agent as written.
        agent: usize,
        /// Number of agents.
        n: usize,
    },
    /// An edge names an agent beyond the number of initial values (when `agents` is not
    /// given, the initial values say how many agents there are).
    #[error("`{field}`: edge [{a}, {b}] names agent {agent}, but there are {n} agents (`{initial}` has {n} values); fix the edge, or give {agent} initial values or `{agents_key}`")]
    EdgeBeyondAgents {
        /// Scenario key of the edge list.
        field: String,
        /// First agent of the edge.
        a: usize,
        /// Second agent of the edge.
        b: usize,
        /// The agent beyond the count.
        agent: usize,
        /// Number of agents the initial values give.
        n: usize,
        /// The key of the initial values.
        initial: String,
        /// The key that sets the number of agents.
        agents_key: String,
    },
    /// The graph is not connected.
    #[error("`{field}`: the graph is disconnected: {} cannot be reached from agent 1; consensus needs a connected graph", unreachable_text(*count, unreachable))]
    Disconnected {
        /// Scenario key.
        field: String,
        /// The first agents (numbered from 1, at most [`UNREACHABLE_SHOWN`]) not reachable
        /// from agent 1.
        unreachable: Vec<usize>,
        /// How many agents are not reachable.
        count: usize,
    },
    /// No agent hears the leader.
    #[error("`{field}` is empty: at least one agent must hear the leader (b_i = 1)")]
    NoPinned {
        /// Scenario key.
        field: String,
    },
    /// A design matrix is not Hurwitz.
    #[error("design: {matrix} is not Hurwitz: it has an eigenvalue with real part {} >= 0 (eigenvalues: {eigenvalues})", crate::number::number(*.max_real))]
    NotHurwitz {
        /// Which matrix (A, H, K, G).
        matrix: String,
        /// Largest real part of its eigenvalues.
        max_real: f64,
        /// All eigenvalues, formatted.
        eigenvalues: String,
    },
    /// A design matrix is singular where an invertible one is required.
    #[error("design: {matrix} is singular (|det| = {}); it must be invertible", crate::number::number(*.det))]
    Singular {
        /// Which matrix.
        matrix: String,
        /// Its determinant.
        det: f64,
    },
    /// Lemma 1 (`K^T P_x = P_z G`) does not hold.
    #[error("design: Lemma 1 fails for auxiliary.K and auxiliary.G: ||K^T P_x - P_z G||_F = {} exceeds the tolerance {} (relative to ||K^T P_x||_F = {}); choose G = P_z^-1 K^T P_x (P_x, P_z from A and H by Zhang's construction) or use design = \"graph\"", crate::number::number(*.residual), crate::number::number(*.tolerance), crate::number::number(*.scale))]
    Lemma1 {
        /// The residual norm.
        residual: f64,
        /// The absolute tolerance applied.
        tolerance: f64,
        /// The scale the tolerance is relative to.
        scale: f64,
    },
    /// A numerical method could not decide a design property (it did not converge within
    /// its iteration cap, or the property cannot be certified on this path).
    #[error("design: could not decide {what}: {detail}")]
    Undecided {
        /// What was to be decided.
        what: String,
        /// The method, its cap and its last estimates.
        detail: String,
    },
    /// A Lyapunov matrix of the construction of Zhang et al. is not positive definite.
    #[error("design: {matrix} is not positive: {detail}")]
    NotPositive {
        /// Which matrix (P_x, P_z, Q_x, Q_z).
        matrix: String,
        /// The numbers that show it.
        detail: String,
    },
    /// The scenario file cannot be read or parsed.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Parser message, with the key path where known.
        message: String,
    },
    /// A scenario file parsed, but its values do not validate: the error, with the
    /// file it came from.
    #[error("{}: {error}{note}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong in it (not a `source`: the message already holds it).
        error: Box<Error>,
        /// ` (set on the command line with --set KEY=...)` when an override set the key
        /// at fault, else empty.
        note: String,
    },
    /// A `--set KEY=VALUE` override cannot be applied.
    #[error("override `{given}`: {problem}")]
    Override {
        /// The override as given.
        given: String,
        /// What is wrong with it.
        problem: String,
    },
    /// This processor (or its operating system) lacks an instruction set the library
    /// was compiled for.
    #[error("this build of auxlayer uses {instructions} instructions, which this processor (or its operating system) does not support: build it without them, with RUSTFLAGS=\"\" before every cargo command and before `pip install ./python` (README)")]
    Processor {
        /// The instruction set, e.g. `AVX2`.
        instructions: String,
    },
    /// Input/output failure while writing results.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
}

/// How many unreachable agents a [`Error::Disconnected`] message lists.
pub const UNREACHABLE_SHOWN: usize = 10;

fn unreachable_text(count: usize, first: &[usize]) -> String {
    if count <= first.len() {
        format!("agents {first:?}")
    } else {
        let shown: Vec<String> = first.iter().map(|a| a.to_string()).collect();
        format!(
            "{count} agents (the first {}: {}, ...)",
            first.len(),
            shown.join(", ")
        )
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// The error, naming `path` unless it already does ([`Error::Parse`] and
    /// [`Error::InFile`] carry their file), with the note that names the override when
    /// one of `overrides` set the key at fault.
    pub fn in_file(self, path: &std::path::Path, overrides: &[String]) -> Self {
        match self {
            Error::Parse { .. } | Error::InFile { .. } => self,
            other => Error::InFile {
                path: path.to_path_buf(),
                note: crate::scenario::set_note_in(&other.to_string(), overrides),
                error: Box::new(other),
            },
        }
    }

    /// The error without the file it came from: [`Error::InFile`]'s inner error, any
    /// other error itself.
    pub fn without_file(&self) -> &Error {
        match self {
            Error::InFile { error, .. } => error.without_file(),
            other => other,
        }
    }

    /// Builds [`Error::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}
