//! The host's typed error at its seams: a scenario file's problems, the core's refusal of a
//! model or a step, a file that cannot be read or written, the instrument stream.
//!
//! The library's seam functions return it (`experiments::build_world`, `set_time_step`,
//! [`crate::experiments::core_err`] for every core call); the experiments and the command
//! line carry it inside `anyhow` errors, from which [`Error::find`] gets it back (the
//! scenario checker reads the core's parameter name from [`Error::Model`], the command line
//! tells a scenario's problems from a failed run by [`Error::Scenario`]).
//!
//! Each variant's message is complete in itself (it has no `source()`), so `{:#}` on an
//! `anyhow` chain holding it prints it once.

use crate::scenario::ScenarioError;
use crate::streams::StreamError;
use std::path::PathBuf;

/// An error of the host library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scenario (or sweep) file has problems: each with its file, line, column and key.
    #[error("{0}")]
    Scenario(ScenarioError),
    /// The core refused a model, a setting or a step.
    #[error("{error}")]
    Model {
        /// The core's name of the parameter it refused (`Error::InvalidParameter`), if any;
        /// the scenario checker maps it to the scenario key.
        parameter: Option<&'static str>,
        /// The core's error.
        error: ringnet_core::Error,
    },
    /// A file or folder could not be read, created or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
    /// The instrument stream could not be written.
    #[error("{0}")]
    Stream(StreamError),
}

/// A result with the host's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<ringnet_core::Error> for Error {
    fn from(error: ringnet_core::Error) -> Self {
        let parameter = match error {
            ringnet_core::Error::InvalidParameter { name, .. } => Some(name),
            _ => None,
        };
        Error::Model { parameter, error }
    }
}

impl From<ScenarioError> for Error {
    fn from(e: ScenarioError) -> Self {
        Error::Scenario(e)
    }
}

impl From<StreamError> for Error {
    fn from(e: StreamError) -> Self {
        Error::Stream(e)
    }
}

impl Error {
    /// An I/O error about `path`.
    pub fn io(path: impl Into<PathBuf>, error: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error,
        }
    }

    /// The host error inside an `anyhow` error (with any context added since), if there is
    /// one.
    pub fn find(e: &anyhow::Error) -> Option<&Error> {
        e.downcast_ref::<Error>()
    }

    /// The core's error, if this is [`Error::Model`].
    pub fn core(&self) -> Option<ringnet_core::Error> {
        match self {
            Error::Model { error, .. } => Some(*error),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Error;

    /// The core's message is kept as it is, its parameter name is data, and the error is
    /// found again through `anyhow` context.
    #[test]
    fn a_core_error_keeps_its_message_and_parameter() {
        let core = ringnet_core::Error::InvalidParameter {
            name: "boulder.diameter_m",
            value: -1.0,
            constraint: "must be > 0",
        };
        let e = Error::from(core);
        assert_eq!(e.to_string(), core.to_string());
        assert!(matches!(
            e,
            Error::Model {
                parameter: Some("boulder.diameter_m"),
                ..
            }
        ));
        let wrapped = anyhow::Error::new(e).context("building the model");
        let found = Error::find(&wrapped).expect("found through the context");
        assert_eq!(found.core(), Some(core));
        assert_eq!(
            format!("{wrapped:#}"),
            format!("building the model: {core}")
        );
    }
}
