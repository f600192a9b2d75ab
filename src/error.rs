//! The one error type of the crate.
//!
//! Every failure a user can cause is a value of [`Error`]: it names the field,
//! carries the byte range of the offending text where there is one, and says
//! in a sentence what to do. Nothing in the crate panics on user input.

use std::fmt;

/// What went wrong, coarsely: callers branch on these through the predicates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// The text could not be read as an expression.
    Syntax,
    /// The expression reads, but is not a rational function or an allowed signal.
    Unsupported,
    /// Algebra that has no answer: division by zero, an improper realisation.
    Math,
    /// The design cannot be built (q/G2 improper, an ill-posed loop).
    Design,
    /// A number outside what is allowed (sample count, step, horizon).
    Limit,
    /// A scenario file or URL that is not valid JSON of the expected shape.
    Format,
}

/// A user-facing error: field, byte range into that field's text, message.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Error {
    pub kind: ErrorKind,
    /// The input the error belongs to ("G1", "q", "r1", "dt", ...); empty when
    /// the error is not tied to one field (set by [`Error::in_field`]).
    pub field: String,
    /// Byte range `[start, end)` into the field's text, when the error has a place.
    pub span: Option<(usize, usize)>,
    pub message: String,
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Error {
        Error {
            kind,
            field: String::new(),
            span: None,
            message: message.into(),
        }
    }

    pub fn at(kind: ErrorKind, span: (usize, usize), message: impl Into<String>) -> Error {
        Error {
            kind,
            field: String::new(),
            span: Some(span),
            message: message.into(),
        }
    }

    /// Names the field this error belongs to, keeping a field already set.
    pub fn in_field(mut self, field: &str) -> Error {
        if self.field.is_empty() {
            self.field = field.to_string();
        }
        self
    }

    /// Moves the span right by `offset` bytes (the text had a prefix removed).
    pub fn shifted(mut self, offset: usize) -> Error {
        if let Some((a, b)) = self.span {
            self.span = Some((a + offset, b + offset));
        }
        self
    }

    pub fn is_syntax(&self) -> bool {
        self.kind == ErrorKind::Syntax
    }
    pub fn is_unsupported(&self) -> bool {
        self.kind == ErrorKind::Unsupported
    }
    pub fn is_math(&self) -> bool {
        self.kind == ErrorKind::Math
    }
    pub fn is_design(&self) -> bool {
        self.kind == ErrorKind::Design
    }
    pub fn is_limit(&self) -> bool {
        self.kind == ErrorKind::Limit
    }
    pub fn is_format(&self) -> bool {
        self.kind == ErrorKind::Format
    }

    /// Two lines for a terminal: the input, and carets under the offending range.
    pub fn marked(&self, text: &str) -> Option<String> {
        let (a, b) = self.span?;
        let a = a.min(text.len());
        let b = b.clamp(a, text.len());
        let pad = text[..a].chars().count();
        let width = text[a..b].chars().count().max(1);
        Some(format!("{text}\n{}{}", " ".repeat(pad), "^".repeat(width)))
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for Error {}
