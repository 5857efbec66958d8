//! The errors of dembreak, typed by who is at fault.
//!
//! - [`InvalidValue`]: a parameter outside what is allowed, with its field, its value and what
//!   is allowed. The code that checks a parameter struct names the field as it knows it
//!   (`dt_safety`); a caller that knows the section the struct sits in adds it with
//!   [`InvalidValue::in_section`] (`numerics.dt_safety`), and the campaign reader adds the
//!   file and the campaign key path ([`crate::campaign::SpecError`]).
//! - [`Error`]: what a command returns. Its [`Error::kind`] says whether the input was bad
//!   (exit status 2) or a simulation failed (exit status 1); the command line maps the kind to
//!   the exit status and nothing else does.
//! - [`IoError`]: a file or folder that cannot be read or written, with its path and the
//!   system's reason (`runs/q/x.h5: No such file or directory (os error 2)`).
//! - [`CheckpointError`]: a checkpoint that cannot be written or read (an older layout, a
//!   body that does not decode).
//!
//! Messages are the sentences users read: each names the file, field or flag at fault, the
//! value found and what is allowed or what to do.

use crate::campaign::SpecError;
use crate::pipeline::StepError;
use std::fmt::Display;
use std::path::{Path, PathBuf};

/// A command-line option with a value outside what is allowed. Displayed as
/// `--flag value: allowed`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{flag} {value}: {allowed}")]
pub struct InvalidFlag {
    /// The option, as typed (`--cpus-per-task`).
    pub flag: &'static str,
    /// The value as written in messages (strings quoted).
    pub value: String,
    /// What is allowed (`must be >= 1`, or a description of the accepted form).
    pub allowed: String,
}

impl InvalidFlag {
    /// `flag value: allowed`.
    pub fn new(flag: &'static str, value: impl Display, allowed: impl Into<String>) -> Self {
        Self {
            flag,
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// A file or folder that cannot be read or written. Displayed as `path: reason`.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct IoError {
    /// The file or folder.
    pub path: PathBuf,
    /// The system's reason.
    #[source]
    pub source: std::io::Error,
}

impl IoError {
    /// The error of `source` at `path`.
    pub fn new(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Self {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }

    /// A closure for `map_err` that gives the error at `path`.
    pub fn at(path: &Path) -> impl Fn(std::io::Error) -> Self + '_ {
        move |e| Self::new(path, e)
    }
}

/// Why a checkpoint cannot be written or read (the caller adds the file).
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file of a layout no longer read; `layout` says which and what changed since.
    #[error(
        "checkpoint of {layout}; finish that run with the binary that wrote it, or start it again"
    )]
    OldLayout {
        /// The layout, as a phrase (`layout 3, written by an earlier dembreak (...)`).
        layout: &'static str,
    },
    /// A layout-6 or layout-5 body that postcard cannot decode (truncated or damaged).
    #[error("{0}")]
    Decode(postcard::Error),
    /// A layout-4 body that bincode cannot decode (truncated or damaged).
    #[error("{0}")]
    DecodeLayout4(bincode::Error),
    /// Bytes left after a complete layout-6 or layout-5 body.
    #[error("{0} bytes after the end of the checkpoint (not a file written by dembreak)")]
    Trailing(usize),
    /// The state could not be encoded.
    #[error("cannot encode the checkpoint: {0}")]
    Encode(postcard::Error),
}

/// A value outside what is allowed. Displayed as `field = value: allowed`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field} = {value}: {allowed}")]
pub struct InvalidValue {
    /// Dotted key path of the field, as far as the code that found it knows it (`dt_safety`,
    /// or `numerics.dt_safety` once the section is added).
    pub field: String,
    /// The value as written in messages.
    pub value: String,
    /// What is allowed, as a sentence starting with a verb (`must lie in (0, 1]`).
    pub allowed: String,
}

impl InvalidValue {
    /// `field = value: allowed`.
    pub fn new(field: impl Into<String>, value: impl Display, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// The same error with `section.` put before the field: the caller that knows which
    /// section of a scene the checked struct is (`material`, `numerics`) adds it.
    pub fn in_section(mut self, section: &str) -> Self {
        self.field = format!("{section}.{}", self.field);
        self
    }

    /// Ok when `v` is a finite number > 0, else `must be a finite number > 0{unit}`.
    pub fn check_positive(field: &str, v: f64, unit: &str) -> Result<(), Self> {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(Self::new(
                field,
                v,
                format!("must be a finite number > 0{unit}"),
            ))
        }
    }
}

/// Whether an error is the user's input or a simulation that failed; it chooses the exit
/// status of the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A campaign or scene file, a flag or a folder that cannot be used: exit status 2.
    BadInput,
    /// A simulation stopped on an error while stepping (non-finite values, an escaped
    /// particle, a stage that could not be run): exit status 1.
    Failed,
}

impl ErrorKind {
    /// The exit status of the command line: 2 for bad input, 1 for a failed simulation.
    pub fn exit_status(self) -> u8 {
        match self {
            ErrorKind::BadInput => 2,
            ErrorKind::Failed => 1,
        }
    }
}

/// An error of a dembreak command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A campaign or scene file with a bad key or value (boxed: it is large).
    #[error(transparent)]
    Spec(Box<SpecError>),
    /// A parameter outside what is allowed (not read from a file; boxed: it is large).
    #[error(transparent)]
    Invalid(Box<InvalidValue>),
    /// Other bad input: a flag, a folder, a file that cannot be used.
    #[error("{0}")]
    Input(String),
    /// A command-line option with a bad value.
    #[error(transparent)]
    Flag(#[from] InvalidFlag),
    /// A file or folder that cannot be read or written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// An HDF5 or ParaView file that cannot be written or read.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
    /// A checkpoint file that cannot be written or read.
    #[error("{}: {source}", path.display())]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// Why.
        source: CheckpointError,
    },
    /// A step failed.
    #[error(transparent)]
    Step(#[from] StepError),
    /// A simulation failed in another way (a stage that could not be run).
    #[error("{0}")]
    Failed(String),
}

impl Error {
    /// Bad input or a failed simulation.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Spec(_)
            | Error::Invalid(_)
            | Error::Input(_)
            | Error::Flag(_)
            | Error::Io(_)
            | Error::Output(_)
            | Error::Checkpoint { .. } => ErrorKind::BadInput,
            Error::Step(_) | Error::Failed(_) => ErrorKind::Failed,
        }
    }

    /// Bad input described by `message` (a flag, a folder, a file's content).
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }

    /// A failed simulation described by `message`.
    pub fn failed(message: impl Into<String>) -> Self {
        Error::Failed(message.into())
    }

    /// The error of `source` at `path` (bad input).
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io(IoError::new(path, source))
    }

    /// The same error with `context: ` put before its message, of the same kind.
    pub fn context(self, context: impl Display) -> Self {
        match self.kind() {
            ErrorKind::BadInput => Error::Input(format!("{context}: {self}")),
            ErrorKind::Failed => Error::Failed(format!("{context}: {self}")),
        }
    }
}

impl From<SpecError> for Error {
    fn from(e: SpecError) -> Self {
        Error::Spec(Box::new(e))
    }
}

impl From<InvalidValue> for Error {
    fn from(e: InvalidValue) -> Self {
        Error::Invalid(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_value_names_its_field_with_the_section_the_caller_adds() {
        let e = InvalidValue::new("dt_safety", 2.0, "must lie in (0, 1]").in_section("numerics");
        assert_eq!(e.to_string(), "numerics.dt_safety = 2: must lie in (0, 1]");
    }

    #[test]
    fn bad_input_exits_with_2_and_a_failed_step_with_1() {
        let bad: Error = InvalidValue::new("x", 1, "must be 0").into();
        assert_eq!(bad.kind().exit_status(), 2);
        let failed: Error = StepError::Escaped {
            id: 1,
            step: 2,
            wall: 0,
        }
        .into();
        assert_eq!(failed.kind().exit_status(), 1);
        assert_eq!(failed.context("bench").kind(), ErrorKind::Failed);
    }
}
