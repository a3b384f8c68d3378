//! The core's one error type.

use thiserror::Error;

/// Everything that can go wrong in the core: a document or scenario that cannot be used, or a
/// run that diverged.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A scenario value outside its allowed range (or not finite).
    #[error("{field} = {value} is not allowed: {allowed}")]
    InvalidParameter {
        /// Path of the field in the scenario, e.g. `controller.smc.lambda[0]`.
        field: String,
        /// The offending value, as text.
        value: String,
        /// The allowed range or rule, in words.
        allowed: String,
    },
    /// A document (scenario or sweep spec) states a format version this build does not read.
    #[error("{document} version {found} is not supported: this build reads version {supported}")]
    UnsupportedVersion {
        /// What the document is: "scenario", "sweep spec", …
        document: &'static str,
        /// The version the document states.
        found: u32,
        /// The only version this build reads.
        supported: u32,
    },
    /// A document longer than its kind may be.
    #[error("the {document} is {bytes} bytes, more than the {limit} allowed")]
    InputTooLarge {
        /// What the text was read as: "scenario", "sweep spec", …
        document: &'static str,
        /// Length of the text, bytes.
        bytes: usize,
        /// Most bytes allowed for this kind of document.
        limit: usize,
    },
    /// A document that is not valid JSON of its kind.
    #[error("{document} JSON is invalid{}: {message}", at(path))]
    Json {
        /// What the text was read as: "scenario", "sweep spec", …
        document: &'static str,
        /// Path of the offending field, empty for the document as a whole.
        path: String,
        /// What is wrong, in words (the JSON parser's message).
        message: String,
    },
    /// A required field is missing from a document.
    #[error(
        "{document} JSON has no `{field}` field (every {document} states its format version, e.g. \"version\": 1)"
    )]
    MissingField {
        /// What the text was read as: "scenario", "sweep spec", …
        document: &'static str,
        /// Name of the missing field, e.g. `version`.
        field: &'static str,
    },
    /// No preset has the name asked for.
    #[error("unknown preset `{name}`; known presets: {known}")]
    UnknownPreset {
        /// The name asked for (its first 64 characters).
        name: String,
        /// Names of all presets, comma-separated.
        known: String,
    },
    /// The simulation left the range where it means anything.
    #[error("the simulation diverged at t = {t_secs:.3} s: {cause}")]
    Diverged {
        /// Time of the first state out of range (the end of the failing step), s.
        t_secs: f64,
        /// Which state (plant or estimate) and which coordinate left its range, in words.
        cause: String,
    },
}

fn at(path: &str) -> String {
    if path.is_empty() || path == "." {
        String::new()
    } else {
        format!(" at `{path}`")
    }
}

/// A number as messages show it: plain when short, in scientific form when it would print
/// many digits (1e308, 1e-300).
pub fn format_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A value as an error message shows it: numbers through [`format_value`] (1e308, never 309
/// digits), everything else as it prints.
pub trait Shown {
    /// The value's text.
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        format_value(*self)
    }
}

impl Shown for f32 {
    fn shown(&self) -> String {
        format_value(f64::from(*self))
    }
}

macro_rules! shown_as_printed {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_printed!(u8, u16, u32, u64, usize, i32, i64, bool, str, String);

impl<T: Shown + ?Sized> Shown for &T {
    fn shown(&self) -> String {
        (**self).shown()
    }
}

impl SimError {
    /// [`SimError::InvalidParameter`]: `field` has `value`, which is not `allowed`.
    pub fn invalid(
        field: impl Into<String>,
        value: impl Shown,
        allowed: impl Into<String>,
    ) -> Self {
        Self::InvalidParameter {
            field: field.into(),
            value: value.shown(),
            allowed: allowed.into(),
        }
    }

    /// The scenario field this error is about, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            SimError::InvalidParameter { field, .. } => Some(field),
            SimError::Json { path, .. } if !path.is_empty() => Some(path),
            SimError::MissingField { field, .. } => Some(field),
            _ => None,
        }
    }
}
