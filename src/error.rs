//! The one error type of the crate.
//!
//! Every failure a user can cause is a value of [`Error`]: it names the field,
//! carries the byte range of the offending text where there is one, and says
//! in a sentence what to do. Nothing in the crate panics on user input.

use std::fmt;

/// What went wrong, coarsely: callers branch on these through the predicates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
            self.span = Some((a.saturating_add(offset), b.saturating_add(offset)));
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
    ///
    /// Any span is accepted: it is ordered, clamped to the text, and widened to
    /// whole characters (a span inside a character marks that character). A text
    /// longer than [`MARK_WIDTH`] characters is cut to a window around the span,
    /// with `…` on each cut side. Columns count characters, not bytes.
    pub fn marked(&self, text: &str) -> Option<String> {
        let (a, b) = self.span?;
        let (a, b) = (a.min(b), a.max(b));
        // Character indices: `ca` floors `a`, `cb` ceils `b`.
        let ca = text
            .char_indices()
            .take_while(|&(i, c)| i + c.len_utf8() <= a)
            .count();
        let cb = text.char_indices().take_while(|&(i, _)| i < b).count();
        // A tab or newline would move the carets off their characters.
        let chars: Vec<char> = text
            .chars()
            .map(|c| if c.is_control() { ' ' } else { c })
            .collect();
        let n = chars.len();
        let (start, end) = if n <= MARK_WIDTH {
            (0, n)
        } else {
            // Room for the two ellipses; centre the span, or show its start when it is wide.
            let w = MARK_WIDTH - 2;
            let len = cb - ca;
            let start = if len + 2 * MARK_CONTEXT <= w {
                ca.saturating_sub((w - len) / 2)
            } else {
                ca.saturating_sub(MARK_CONTEXT)
            };
            let start = start.min(n - w);
            (start, start + w)
        };
        let lo = ca.clamp(start, end);
        let hi = cb.clamp(lo, end);
        let cut_left = start > 0;
        let mut line = String::new();
        if cut_left {
            line.push('…');
        }
        line.extend(&chars[start..end]);
        if end < n {
            line.push('…');
        }
        let pad = usize::from(cut_left) + (lo - start);
        let width = (hi - lo).max(1);
        Some(format!("{line}\n{}{}", " ".repeat(pad), "^".repeat(width)))
    }
}

/// Texts up to this many characters are shown whole by [`Error::marked`];
/// longer ones are cut to a window this wide, ellipses included.
pub const MARK_WIDTH: usize = 80;
/// Characters kept before a span too wide to centre in the window.
const MARK_CONTEXT: usize = 10;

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
