//! Status types split so that `?` works: [`Fmi2Res`] is the Ok side, [`Fmi2Error`] the Err side
//! (the FMI 2.0 `fmi2Status` values, §2.1.3).

use crate::ffi;

/// Successful outcomes of a call.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Fmi2Res {
    /// `fmi2OK`: all well.
    Ok,
    /// `fmi2Warning`: things are not quite right, but the computation can continue.
    Warning,
}

/// Failed outcomes of a call.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Fmi2Error {
    /// `fmi2Discard`: the step (or the query) could not be honoured; the instance stays usable.
    Discard,
    /// `fmi2Error`: the call was not honoured; the instance goes to the Terminated state.
    Error,
    /// `fmi2Fatal`: the instance is corrupted and unusable (only `fmi2FreeInstance` remains).
    Fatal,
}

/// A failure with the message that explains it (logged by the guard).
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// The status to return.
    pub status: Fmi2Error,
    /// What went wrong, in words for the user.
    pub message: String,
}

impl Failure {
    /// An `fmi2Error` with a message.
    pub fn error(message: impl Into<String>) -> Self {
        Failure { status: Fmi2Error::Error, message: message.into() }
    }
    /// An `fmi2Discard` with a message.
    pub fn discard(message: impl Into<String>) -> Self {
        Failure { status: Fmi2Error::Discard, message: message.into() }
    }
}

/// What the plumbing returns internally for every call.
pub type CallResult = Result<Fmi2Res, Failure>;

impl Fmi2Res {
    /// The C status value.
    pub fn to_c(self) -> ffi::fmi2Status {
        match self {
            Fmi2Res::Ok => ffi::fmi2OK,
            Fmi2Res::Warning => ffi::fmi2Warning,
        }
    }
}

impl Fmi2Error {
    /// The C status value.
    pub fn to_c(self) -> ffi::fmi2Status {
        match self {
            Fmi2Error::Discard => ffi::fmi2Discard,
            Fmi2Error::Error => ffi::fmi2Error,
            Fmi2Error::Fatal => ffi::fmi2Fatal,
        }
    }
}
