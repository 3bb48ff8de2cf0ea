//! The one error type of the crate: a kind the C ABI maps to a status, and a message for the user.

use std::fmt;

/// What went wrong, coarsely; the C ABI maps each kind to a `SpumeStatus`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A value was out of range, not finite, or inconsistent with another.
    InvalidArgument,
    /// An id that names nothing in this simulation.
    NotFound,
    /// A budget (particle count, memory) would be exceeded.
    CapacityExceeded,
    /// Reading or writing a file failed.
    Io,
    /// A step produced a non-finite value or a speed above the stated bound; it was undone.
    Numerical,
}

/// An error with a message that says what to do about it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    pub kind: ErrorKind,
    pub message: String,
}

impl Error {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            message: message.into(),
        }
    }
    /// An `InvalidArgument` error.
    pub fn invalid(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidArgument, message)
    }
    /// A `NotFound` error.
    pub fn not_found(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::NotFound, message)
    }
    /// A `Numerical` error (a refused step).
    pub fn numerical(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Numerical, message)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Error {}

/// `Result` with the crate's error.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every component is finite; `what` names the argument in the message.
pub(crate) fn check_finite(what: &str, values: &[f32]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::invalid(format!(
            "{what} must be finite, got {values:?}"
        )))
    }
}
