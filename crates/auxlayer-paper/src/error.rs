//! The error of the paper's reproduction and calibration, with the context each step adds
//! (the file being written, the scenario being run), as a chain of sources.
use std::fmt::Display;

/// What went wrong while reproducing or calibrating.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario did not parse or validate.
    #[error(transparent)]
    Scenario(#[from] auxlayer::Error),
    /// Reading or writing a file.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Drawing a figure.
    #[error(transparent)]
    Plot(#[from] auxlayer_plot::PlotError),
    /// Reading or writing JSON (`calibration.json`).
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// Writing a scenario as TOML.
    #[error(transparent)]
    Toml(#[from] toml::ser::Error),
    /// Rendering `report.html` from its template.
    #[error(transparent)]
    Template(#[from] minijinja::Error),
    /// An input that is out of range or not of the expected form, said in words.
    #[error("{0}")]
    Invalid(String),
    /// An error with what was being done when it happened.
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// The error itself.
        #[source]
        source: Box<Error>,
    },
}

/// The result of this crate's functions.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Adds what was being done to an error, as `anyhow::Context` does.
pub trait Context<T> {
    /// Wraps the error with `context`.
    fn context<C: Display>(self, context: C) -> Result<T>;
    /// Wraps the error with the context `f` returns, computed only on an error.
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.map_err(|e| Error::Context {
            context: context.to_string(),
            source: Box::new(e.into()),
        })
    }

    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| Error::Context {
            context: f().to_string(),
            source: Box::new(e.into()),
        })
    }
}

impl<T> Context<T> for Option<T> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.ok_or_else(|| Error::Invalid(context.to_string()))
    }

    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.ok_or_else(|| Error::Invalid(f().to_string()))
    }
}

/// Returns early with [`Error::Invalid`] and a formatted message.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::Error::Invalid(format!($($arg)*)))
    };
}
pub(crate) use bail;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_context_comes_first_and_the_cause_is_its_source() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = Err::<(), _>(io).context("reading x.toml").unwrap_err();
        assert_eq!(e.to_string(), "reading x.toml");
        let source = std::error::Error::source(&e).expect("a source");
        assert_eq!(source.to_string(), "no such file");
    }

    #[test]
    fn a_missing_value_is_an_invalid_input_with_the_message() {
        let e = None::<f64>
            .context("the paper scenario gives omega")
            .unwrap_err();
        assert!(matches!(e, Error::Invalid(ref m) if m == "the paper scenario gives omega"));
    }
}
