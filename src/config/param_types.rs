//! The leaves of the configuration: the error every check gives, and the small enums that
//! both the parameter struct and the value parsers name.

use thiserror::Error;

/// A bad parameter: which one, and what it accepts.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("parameter '{name}': {message}")]
pub struct ParamError {
    pub name: String,
    pub message: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QosInput {
    #[default]
    SensorData,
    Reliable,
}

/// What the output writer keeps for repairs (`qos.output_history`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputHistory {
    /// The newest `qos.output_depth` frames; a newer frame replaces the oldest, acknowledged
    /// or not (a slow subscriber loses frames, the others do not).
    #[default]
    KeepLast,
    /// Every frame until each reliable subscriber acknowledged it, up to
    /// `qos.output_depth` outstanding; beyond that a frame is not published (counted).
    KeepAll,
}

/// The message of a name the table does not have.
pub const NO_SUCH_PARAMETER: &str = "no such parameter";

/// A `ParamError` for parameter `name`.
pub(crate) fn err(name: &str, message: impl Into<String>) -> ParamError {
    ParamError {
        name: name.to_string(),
        message: message.into(),
    }
}
