//! The conditional trigger `--fault-when "y > 0.9"`: one signal of the loop,
//! or its magnitude (`abs(y) > 0.9`), compared with a number, or several such
//! comparisons joined by `and` (or `&&`, as in a goal). The fault happens the
//! first time all of them hold.

use crate::error::{Error, ErrorKind, Result};

/// The signals a condition may name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Watched {
    Y,
    U1,
    U2,
    R1,
    R2,
    DHat,
    T,
}

pub const WATCHED: [(&str, Watched); 7] = [
    ("y", Watched::Y),
    ("u1", Watched::U1),
    ("u2", Watched::U2),
    ("r1", Watched::R1),
    ("r2", Watched::R2),
    ("d_hat", Watched::DHat),
    ("t", Watched::T),
];

/// Most comparisons one condition joins.
pub const MAX_PARTS: usize = 4;

/// Comparisons joined by `and`: the first time all hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    parts: [Comparison; MAX_PARTS],
    count: usize,
}

/// One comparison of a condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub signal: Watched,
    /// `abs(signal)`: the magnitude is compared (two levels, ±level, for the signal).
    pub abs: bool,
    /// `>` (true: the signal above the level) or `<`.
    pub above: bool,
    pub level: f64,
}

impl Condition {
    /// Reads comparisons joined by `and` or `&&`; errors mark the part at fault.
    pub fn parse(text: &str) -> Result<Condition> {
        let mut parts = Vec::new();
        let mut start = 0;
        let bytes = text.as_bytes();
        let word = |i: usize| i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_');
        let mut i = 0;
        while i <= text.len() {
            // `&&`, or `and` standing alone as a word.
            let sep = if text[i..].starts_with("&&") {
                2
            } else if text[i..].starts_with("and") && (i == 0 || !word(i - 1)) && !word(i + 3) {
                3
            } else if i == text.len() {
                0
            } else {
                i += text[i..].chars().next().map_or(1, char::len_utf8);
                continue;
            };
            let part = &text[start..i];
            let c = Comparison::parse(part).map_err(|mut e| {
                e.span = e.span.map(|(a, b)| (a + start, b + start));
                e
            })?;
            parts.push(c);
            if sep == 0 {
                break;
            }
            i += sep;
            start = i;
        }
        if parts.len() > MAX_PARTS {
            return Err(Error::at(ErrorKind::Limit, (0, text.len()), format!("a condition joins at most {MAX_PARTS} comparisons"))
                .in_field("fault_when"));
        }
        let mut c = Condition { parts: [parts[0]; MAX_PARTS], count: parts.len() };
        c.parts[..parts.len()].copy_from_slice(&parts);
        Ok(c)
    }

    pub fn parts(&self) -> &[Comparison] {
        &self.parts[..self.count]
    }

    /// The single comparison, when the condition is one.
    pub fn single(&self) -> Option<&Comparison> {
        (self.count == 1).then(|| &self.parts[0])
    }
}

impl Comparison {
    /// Whether it holds where the signal is `v`.
    pub fn holds(&self, v: f64) -> bool {
        let v = if self.abs { v.abs() } else { v };
        (self.above && v > self.level) || (!self.above && v < self.level)
    }

    /// Reads `SIGNAL > NUMBER` or `SIGNAL < NUMBER`; errors mark the part at fault.
    pub fn parse(text: &str) -> Result<Comparison> {
        let err = |span: (usize, usize), msg: String| {
            Error::at(ErrorKind::Syntax, span, msg).in_field("fault_when")
        };
        let names = WATCHED.map(|w| w.0).join(", ");
        let Some(op_at) = text.find(['<', '>']) else {
            return Err(err(
                (0, text.len()),
                format!("a condition compares a signal with a number, as in 'y > 0.9': no '<' or '>' in '{text}'"),
            ));
        };
        let (lhs, rest) = text.split_at(op_at);
        let above = rest.starts_with('>');
        let rhs = &rest[1..];
        let rhs = rhs.strip_prefix('=').unwrap_or(rhs);
        let mut name = lhs.trim();
        let mut start = lhs.len() - lhs.trim_start().len();
        // abs(SIGNAL): the signal's magnitude.
        let abs = match name.strip_prefix("abs(").and_then(|n| n.strip_suffix(')')) {
            Some(inner) => {
                start += 4 + (inner.len() - inner.trim_start().len());
                name = inner.trim();
                true
            }
            None => false,
        };
        let signal = WATCHED
            .iter()
            .find(|w| w.0 == name)
            .map(|w| w.1)
            .ok_or_else(|| {
                let span = if name.is_empty() {
                    (op_at, op_at + 1)
                } else {
                    (start, start + name.len())
                };
                err(
                    span,
                    format!("'{name}' is not a signal a condition can watch: use one of {names}"),
                )
            })?;
        let num_at = text.len() - rhs.len();
        let level: f64 = crate::decimal::parse_f64(rhs.trim()).map_err(|_| {
            let lead = rhs.len() - rhs.trim_start().len();
            let span = (num_at + lead, (num_at + lead + rhs.trim().len()).max(num_at + lead + 1).min(text.len().max(1)));
            // `or` and `||` read as part of the number: say what joins conditions.
            let joined = [" or ", "||", " OR "].iter().any(|j| rhs.contains(j));
            let hint = if joined { "; only 'and' (or '&&') joins comparisons: every one must hold" } else { "" };
            err(span, format!("'{}' is not a number: the right side of the condition is the level, as in 'y > 0.9'{hint}", rhs.trim()))
        })?;
        if !level.is_finite() {
            return Err(err(
                (num_at, text.len()),
                "the level must be a finite number".into(),
            ));
        }
        if abs && level < 0.0 {
            return Err(err(
                (num_at, text.len()),
                format!("a magnitude is never negative: abs(...) {} {} {}", if above { ">" } else { "<" }, crate::decimal::num(level), if above { "always holds" } else { "never holds" }),
            ));
        }
        Ok(Comparison {
            signal,
            abs,
            above,
            level,
        })
    }
}
