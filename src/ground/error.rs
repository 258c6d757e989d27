//! Errors of the physics core. Every error names the field it is about (a JSON-pointer-like
//! path such as `legs[3].min_length_m`) so that the HTTP layer and the CLI can report it as is.

use serde::Serialize;
use utoipa::ToSchema;

/// One problem with one input field.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct FieldError {
    /// Path of the offending field, e.g. `platform.legs[2].max_length_m`.
    pub field: String,
    /// What is wrong with it, in plain words.
    pub reason: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The same error with `prefix.` put in front of its field path.
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = join_path(prefix, &self.field);
        self
    }
}

/// `a` + `b` as a field path (`a.b`, or `a[0]` when `b` starts with an index).
pub(crate) fn join_path(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ if b.starts_with('[') => format!("{a}{b}"),
        _ => format!("{a}.{b}"),
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field, self.reason)
    }
}

/// What can go wrong in a library call.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input is well formed but not acceptable (HTTP 422, CLI exit 2).
    #[error("invalid input: {}", list(.0))]
    Invalid(Vec<FieldError>),
    /// The input cannot be read at all: not text, no line breaks, not the format it claims
    /// (HTTP 400, CLI exit 2).
    #[error("malformed input: {0}")]
    Malformed(FieldError),
    /// The input is larger than the configured limits (HTTP 413, CLI exit 2).
    #[error("input too large: {0}")]
    TooLarge(FieldError),
    /// A named thing (a preset) does not exist (HTTP 404).
    #[error("not found: {0}")]
    NotFound(FieldError),
    /// The computation ran past its deadline and was abandoned (HTTP 503).
    #[error(
        "the computation did not finish within its time limit of {budget_s} s and was stopped; \
         send a shorter trajectory or retry later"
    )]
    DeadlineExceeded { budget_s: f64 },
    /// The caller stopped waiting (its request timed out or its connection closed), so the
    /// computation was abandoned (HTTP 503 if anyone still listens).
    #[error("the computation was cancelled: nobody waits for its answer any more")]
    Cancelled,
    /// The work would not finish within what is left of its time budget, as the recent
    /// pace of such work says: refused before it started (HTTP 503, retry later).
    #[error(
        "the service is busy: this work takes about {needed_s:.2} s and {left_s:.2} s of the \
         request's time budget are left; retry later, or submit a check as a job \
         (POST /v1/checks)"
    )]
    Unaffordable { needed_s: f64, left_s: f64 },
    /// The request conflicts with what is stored (a read-only preset, a finished job; HTTP
    /// 409).
    #[error("conflict: {0}")]
    Conflict(FieldError),
    /// The database could not be read or written (HTTP 503): nothing was decided.
    #[error("storage unavailable: {0}")]
    Storage(String),
    /// A chart could not be drawn (HTTP 500): a defect, never the caller's input.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// A computation stopped on a defect (a panic caught at its boundary; HTTP 500).
    #[error("internal error: {0}")]
    Internal(String),
}

fn list(errors: &[FieldError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

impl Error {
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid(vec![FieldError::new(field, reason)])
    }

    pub fn malformed(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Malformed(FieldError::new(field, reason))
    }

    /// The caller's to fix (a 4xx): what may be kept as one item's refusal inside a larger
    /// request (a screening's file). Anything else is the service's (storage, time budget,
    /// a defect) and fails the whole call: nothing is stored that a retry would not redo.
    pub fn is_callers(&self) -> bool {
        matches!(
            self,
            Error::Invalid(_)
                | Error::Malformed(_)
                | Error::TooLarge(_)
                | Error::NotFound(_)
                | Error::Conflict(_)
        )
    }

    /// The same error with every field path put under `prefix`.
    pub fn within(self, prefix: &str) -> Self {
        match self {
            Error::Invalid(v) => Error::Invalid(v.into_iter().map(|e| e.within(prefix)).collect()),
            Error::Malformed(e) => Error::Malformed(e.within(prefix)),
            Error::TooLarge(e) => Error::TooLarge(e.within(prefix)),
            Error::NotFound(e) => Error::NotFound(e.within(prefix)),
            other => other,
        }
    }

    /// The same error with every field path rewritten by `f`.
    pub fn map_fields(self, f: impl Fn(&str) -> String) -> Self {
        let g = |mut e: FieldError| {
            e.field = f(&e.field);
            e
        };
        match self {
            Error::Invalid(v) => Error::Invalid(v.into_iter().map(g).collect()),
            Error::Malformed(e) => Error::Malformed(g(e)),
            Error::TooLarge(e) => Error::TooLarge(g(e)),
            Error::NotFound(e) => Error::NotFound(g(e)),
            other => other,
        }
    }

    /// The field errors this error carries (empty for a deadline).
    pub(crate) fn field_errors(&self) -> Vec<FieldError> {
        match self {
            Error::Invalid(v) => v.clone(),
            Error::Malformed(e) | Error::TooLarge(e) | Error::NotFound(e) | Error::Conflict(e) => {
                vec![e.clone()]
            }
            Error::DeadlineExceeded { .. }
            | Error::Cancelled
            | Error::Unaffordable { .. }
            | Error::Storage(_)
            | Error::Drawing(_)
            | Error::Internal(_) => Vec::new(),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

impl From<FieldError> for Error {
    fn from(e: FieldError) -> Self {
        Error::Invalid(vec![e])
    }
}

/// The reason for a value past its ceiling (`crate::ground::ceilings`).
pub(crate) fn beyond(value: f64, ceiling: f64, unit: &str) -> String {
    format!(
        "{value:e} {unit} is beyond the physical ceiling of {ceiling:e} {unit} that hexguard \
         accepts (see the README's input ceilings)"
    )
}

/// `text` cut to at most `max` characters, with an ellipsis where it was cut: for names a
/// caller sent that a message echoes.
pub(crate) fn truncate(text: &str, max: usize) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(max) {
        None => std::borrow::Cow::Borrowed(text),
        Some((i, _)) => std::borrow::Cow::Owned(format!("{}…", &text[..i])),
    }
}

/// Collects field errors during validation, so that one call reports all of them.
#[derive(Debug, Default)]
pub struct Errors(Vec<FieldError>);

impl Errors {
    pub fn push(&mut self, field: impl Into<String>, reason: impl Into<String>) {
        self.0.push(FieldError::new(field, reason));
    }

    /// Require `value` to be finite; returns whether it is.
    pub fn finite(&mut self, field: &str, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.push(field, format!("must be a finite number, got {value}"));
            false
        }
    }

    /// Require `value` finite and > 0.
    pub(crate) fn positive(&mut self, field: &str, value: f64) -> bool {
        if !self.finite(field, value) {
            return false;
        }
        if value > 0.0 {
            true
        } else {
            self.push(field, format!("must be greater than zero, got {value}"));
            false
        }
    }

    /// Require `value` finite and >= 0.
    pub(crate) fn non_negative(&mut self, field: &str, value: f64) -> bool {
        if !self.finite(field, value) {
            return false;
        }
        if value >= 0.0 {
            true
        } else {
            self.push(field, format!("must not be negative, got {value}"));
            false
        }
    }

    /// Require every component finite.
    pub(crate) fn finite3(&mut self, field: &str, v: [f64; 3]) -> bool {
        let ok = v.iter().all(|x| x.is_finite());
        if !ok {
            self.push(field, format!("every component must be finite, got {v:?}"));
        }
        ok
    }

    /// Require `value` finite with |value| <= `ceiling` (in `unit`).
    pub fn bounded(&mut self, field: &str, value: f64, ceiling: f64, unit: &str) -> bool {
        if !self.finite(field, value) {
            return false;
        }
        if value.abs() <= ceiling {
            true
        } else {
            self.push(field, beyond(value, ceiling, unit));
            false
        }
    }

    /// Require `value` finite, > 0 and <= `ceiling`.
    pub(crate) fn positive_bounded(
        &mut self,
        field: &str,
        value: f64,
        ceiling: f64,
        unit: &str,
    ) -> bool {
        self.positive(field, value) && self.bounded(field, value, ceiling, unit)
    }

    /// Require `value` finite, >= 0 and <= `ceiling`.
    pub(crate) fn non_negative_bounded(
        &mut self,
        field: &str,
        value: f64,
        ceiling: f64,
        unit: &str,
    ) -> bool {
        self.non_negative(field, value) && self.bounded(field, value, ceiling, unit)
    }

    /// Require every component finite and the vector's length <= `ceiling`.
    pub(crate) fn bounded3(&mut self, field: &str, v: [f64; 3], ceiling: f64, unit: &str) -> bool {
        if !self.finite3(field, v) {
            return false;
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm <= ceiling {
            true
        } else {
            self.push(field, beyond(norm, ceiling, unit));
            false
        }
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `Ok(value)` when nothing was pushed, else all the errors.
    pub fn finish<T>(self, value: T) -> Result<T> {
        if self.0.is_empty() {
            Ok(value)
        } else {
            Err(Error::Invalid(self.0))
        }
    }

    pub(crate) fn into_error(self) -> Option<Error> {
        (!self.0.is_empty()).then_some(Error::Invalid(self.0))
    }
}
