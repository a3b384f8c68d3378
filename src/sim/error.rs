//! The core's one error type.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scenario value outside its allowed range (or not finite).
    #[error("{field} = {value} is not allowed: {allowed}")]
    InvalidParameter {
        /// Path of the field in the scenario, e.g. `controller.smc.lambda[0]`.
        field: String,
        value: String,
        /// The allowed range or rule, in words.
        allowed: String,
    },
    #[error("scenario version {found} is not supported: this build reads version {supported}")]
    UnsupportedVersion { found: u32, supported: u32 },
    #[error("scenario text is {bytes} bytes, more than the {limit} allowed")]
    InputTooLarge { bytes: usize, limit: usize },
    #[error("scenario JSON is invalid at `{path}`: {message}")]
    Json { path: String, message: String },
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset { name: String, known: String },
    /// The simulation left the range where it means anything.
    #[error("the simulation diverged at t = {t_secs:.3} s: {cause}")]
    Diverged { t_secs: f64, cause: String },
}

impl SimError {
    /// The scenario field this error is about, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            SimError::InvalidParameter { field, .. } => Some(field),
            SimError::Json { path, .. } => Some(path),
            _ => None,
        }
    }
}
