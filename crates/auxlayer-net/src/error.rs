//! The errors of the networked runtime: one enum, a variant per kind of trouble, each
//! with what was being done and what was expected.

use std::path::PathBuf;

/// What went wrong in a networked run.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// A `[network]` key, a command-line option, or a scenario the network cannot run:
    /// the message names the key or option, the value and what was expected.
    #[error("{0}")]
    Config(String),
    /// The scenario itself did not load or validate.
    #[error(transparent)]
    Scenario(#[from] auxlayer::Error),
    /// A file could not be read or written.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done: "create", "write", "open", "read".
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A file of a run, a message or a key did not parse.
    #[error("{0}")]
    Format(String),
    /// zenoh refused an operation (its source locations removed from the message).
    #[error("{what}: {message}")]
    Zenoh {
        /// What was being done.
        what: String,
        /// zenoh's message.
        message: String,
    },
    /// The nodes of a run did not meet: nothing subscribed to a key, no start time, or
    /// every answer refused.
    #[error("{0}")]
    Meeting(String),
    /// A node ran, but what it ran cannot be trusted: the nodes' keys differ, or it
    /// heard nothing of the other layer.
    #[error("{node}: {reason}")]
    Untrusted {
        /// The node.
        node: String,
        /// What it saw.
        reason: String,
    },
    /// An external robot (`--robots external`) did not report, or stopped reporting:
    /// the message names the robot and what was refused.
    #[error("{0}")]
    Robots(String),
    /// The run was abandoned before it ended (a node failed first, or the run was
    /// interrupted).
    #[error("{0}")]
    Abandoned(String),
    /// A thread of the run panicked: a bug; which thread.
    #[error("{0} panicked (a bug)")]
    Panicked(String),
}

impl NetError {
    /// An I/O error on `path` while doing `action`.
    pub fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| NetError::Io {
            action,
            path,
            source,
        }
    }

    /// A zenoh error while doing `what`.
    pub fn zenoh(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> Self {
        let what = what.into();
        move |e| NetError::Zenoh {
            what,
            message: without_source_paths(&e.to_string()),
        }
    }
}

/// A message without the source locations zenoh appends to its errors (` at
/// /home/u/.cargo/registry/src/.../tcp.rs:61.`): they name files of the build machine,
/// not anything the user can act on.
pub fn without_source_paths(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find(" at ") {
        let after = &rest[i + 4..];
        let end = after
            .find(|c: char| c.is_whitespace() || c == ']' || c == ')')
            .unwrap_or(after.len());
        let token = &after[..end];
        let located = token
            .trim_end_matches('.')
            .rsplit_once(':')
            .is_some_and(|(file, line)| {
                file.ends_with(".rs")
                    && !line.is_empty()
                    && line.bytes().all(|b| b.is_ascii_digit())
            });
        if located || token.contains(".cargo/registry") {
            out.push_str(&rest[..i]);
            rest = &after[end..];
        } else {
            out.push_str(&rest[..i + 4]);
            rest = after;
        }
    }
    out.push_str(rest);
    without_debug_endpoints(&out)
}

/// zenoh writes the endpoints it could not reach in Rust's debug form
/// (`Unable to connect to any of [Single(tcp/127.0.0.1:1)]! `): the endpoints alone.
fn without_debug_endpoints(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find("Single(") {
        let after = &rest[i + "Single(".len()..];
        let Some(end) = after.find(')') else { break };
        out.push_str(&rest[..i]);
        out.push_str(&after[..end]);
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    out.replace("]! ", "]").trim_end().to_string()
}

/// The result of the networked runtime.
pub type Result<T, E = NetError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::without_source_paths;

    #[test]
    fn an_unreachable_endpoint_reads_as_the_endpoint() {
        assert_eq!(
            without_source_paths("Unable to connect to any of [Single(tcp/127.0.0.1:1)]! "),
            "Unable to connect to any of [tcp/127.0.0.1:1]"
        );
        assert_eq!(
            without_source_paths(
                "x at /root/.cargo/registry/src/i/zenoh-1.10.2/src/net/runtime/orchestrator.rs:123."
            ),
            "x"
        );
    }
}
