//! The conditional trigger `--fault-when "y > 0.9"`: one signal of the loop,
//! or its magnitude (`abs(y) > 0.9`), compared with a number. The fault
//! happens the first time it holds.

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

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    pub signal: Watched,
    /// `abs(signal)`: the magnitude is compared (two levels, ±level, for the signal).
    pub abs: bool,
    /// `>` (true: the signal above the level) or `<`.
    pub above: bool,
    pub level: f64,
}

impl Condition {
    /// Reads `SIGNAL > NUMBER` or `SIGNAL < NUMBER`; errors mark the part at fault.
    pub fn parse(text: &str) -> Result<Condition> {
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
        let level: f64 = rhs.trim().parse().map_err(|_| {
            let lead = rhs.len() - rhs.trim_start().len();
            let span = (num_at + lead, (num_at + lead + rhs.trim().len()).max(num_at + lead + 1).min(text.len().max(1)));
            err(span, format!("'{}' is not a number: the right side of the condition is the level, as in 'y > 0.9'", rhs.trim()))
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
                format!("a magnitude is never negative: abs(...) {} {level} {}", if above { ">" } else { "<" }, if above { "always holds" } else { "never holds" }),
            ));
        }
        Ok(Condition {
            signal,
            abs,
            above,
            level,
        })
    }
}
