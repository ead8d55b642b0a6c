//! The one error type of the client.

use std::fmt;

use crate::types::ErrorBody;

/// Why an operation produced no reply.
///
/// [`Error::code`] gives the code of the error JSON: the service's own one for
/// [`Error::Service`], a client-side one otherwise.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The service answered with an error reply (`reply_err`): the payload as a whole cannot be
    /// served. Deterministic: never retried.
    Service(ErrorBody),
    /// No reply within the timeout, after every retry.
    Timeout(String),
    /// No service answered (no queryable matched the key), after every retry.
    NoService(String),
    /// Zenoh failed (cannot open the session, connect, or send).
    Transport(String),
    /// A reply that is not the JSON the contract promises.
    BadReply(String),
    /// A bad argument from the caller: a key that is not a key expression, an endpoint that is
    /// not one, a request that does not serialise. Never retried.
    InvalidArgument(String),
}

impl Error {
    /// The code of the error JSON: the service's own code for `Service`, otherwise a client-side
    /// code (`timeout`, `no_service`, `transport`, `bad_reply`, `invalid_argument`) that the
    /// service never sends.
    #[must_use]
    pub fn code(&self) -> &'static str {
        match self {
            Error::Service(body) => body.code.as_str(),
            Error::Timeout(_) => "timeout",
            Error::NoService(_) => "no_service",
            Error::Transport(_) => "transport",
            Error::BadReply(_) => "bad_reply",
            Error::InvalidArgument(_) => "invalid_argument",
        }
    }

    /// The human-readable part.
    #[must_use]
    pub fn message(&self) -> &str {
        match self {
            Error::Service(body) => &body.message,
            Error::Timeout(m)
            | Error::NoService(m)
            | Error::Transport(m)
            | Error::BadReply(m)
            | Error::InvalidArgument(m) => m,
        }
    }

    /// `{"error": {"code", "message", ...}}`: the service's error JSON, or one in the same shape.
    #[must_use]
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Error::Service(body) => serde_json::json!({ "error": body }),
            _ => serde_json::json!({"error": {"code": self.code(), "message": self.message()}}),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Service(body) => write!(f, "service error {}: {}", body.code, body.message),
            _ => write!(f, "{}: {}", self.code().replace('_', " "), self.message()),
        }
    }
}

impl std::error::Error for Error {}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
