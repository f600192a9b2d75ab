//! Named parameters: `k=1.2, tau=0.01` in the scenario's `params` field, used
//! by name in any expression field (`k*(s+3)/((s+1)(s+2))`, `1/(tau*s+1)`,
//! `sin(w*t)`). A parameter is replaced by its number in the parsed tree, so
//! an expression with `k` is exactly the expression with k's value typed in.

use crate::error::{Error, ErrorKind, Result};
use crate::expr::{Expr, Node};

/// Names an expression gives a meaning of its own: never a parameter.
pub const RESERVED: [&str; 13] = [
    "s", "t", "pi", "e", "j", "i", "step", "sin", "cos", "exp", "tf", "zpk", "inf",
];

/// Most parameters a scenario may define (each is a slider on the page).
pub const MAX_PARAMS: usize = 32;

/// The parameters of a scenario, in the order they are written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Params {
    pub values: Vec<(String, f64)>,
}

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Params {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| n == name).map(|p| p.1)
    }

    pub fn names(&self) -> Vec<&str> {
        self.values.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// Sets `name` to `value`, adding it at the end when it is new.
    pub fn set(&mut self, name: &str, value: f64) {
        match self.values.iter_mut().find(|(n, _)| n == name) {
            Some(p) => p.1 = value,
            None => self.values.push((name.to_string(), value)),
        }
    }

    /// Reads `k=1.2, tau=0.01` (commas, semicolons or new lines between
    /// definitions); every error has its span in the text.
    pub fn parse(text: &str) -> Result<Params> {
        Ok(Params {
            values: definitions(text)?.into_iter().map(|d| (d.name, d.value)).collect(),
        })
    }

    /// The text [`Params::parse`] reads back to the same values (shortest
    /// round-trip numbers).
    pub fn to_text(&self) -> String {
        self.values
            .iter()
            .map(|(n, v)| format!("{n}={}", crate::decimal::num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The tree with each parameter replaced by its value: `k` becomes the
    /// number, `k(s+1)` (parsed as a call) the product. `used` collects the
    /// names replaced.
    pub fn substitute(&self, e: Expr, used: &mut Vec<String>) -> Expr {
        let span = e.span;
        if let Node::Name(n) | Node::Call(n, _) = &e.node {
            if self.get(n).is_some() {
                note(used, n);
            }
        }
        let mut sub = |x: Box<Expr>| Box::new(self.substitute(*x, used));
        let node = match e.node {
            Node::Name(n) => match self.get(&n) {
                Some(v) => Node::Num(v),
                None => Node::Name(n),
            },
            Node::Call(n, arg) => match self.get(&n) {
                Some(v) => {
                    let head = Expr {
                        node: Node::Num(v),
                        span: (span.0, span.0 + n.len()),
                    };
                    Node::Mul(Box::new(head), sub(arg))
                }
                None => Node::Call(n, sub(arg)),
            },
            Node::Num(v) => Node::Num(v),
            Node::Neg(a) => Node::Neg(sub(a)),
            Node::Add(a, b) => Node::Add(sub(a), sub(b)),
            Node::Sub(a, b) => Node::Sub(sub(a), sub(b)),
            Node::Mul(a, b) => Node::Mul(sub(a), sub(b)),
            Node::Div(a, b) => Node::Div(sub(a), sub(b)),
            Node::Pow(a, b) => Node::Pow(sub(a), sub(b)),
        };
        Expr { node, span }
    }

    /// An unknown-name error, told which parameters exist.
    pub fn explain(&self, e: Error) -> Error {
        if !e.message.starts_with("unknown name") {
            return e;
        }
        // A reserved name (j, e, t) cannot be a parameter: its own hint stands alone.
        let name = e.message.split('\'').nth(1).unwrap_or_default();
        if RESERVED.contains(&name) {
            return e;
        }
        let tail = if self.values.is_empty() {
            "; no parameters are defined: define one in the parameters (params), e.g. k=1.2".to_string()
        } else {
            format!("; the parameters defined are {}", self.names().join(", "))
        };
        Error {
            message: format!("{}{tail}", e.message),
            ..e
        }
    }
}

fn note(used: &mut Vec<String>, name: &str) {
    if !used.iter().any(|u| u == name) {
        used.push(name.to_string());
    }
}

/// One definition of the `params` text, `name=value`, with an optional
/// range for the page's slider, `k=1.2 in 0.5..2`.
#[derive(Clone, Debug, PartialEq)]
pub struct Definition {
    pub name: String,
    pub value: f64,
    /// Where the value is written (bytes): what a slider rewrites.
    pub value_span: (usize, usize),
    pub range: Option<(f64, f64)>,
}

/// The definitions of a `params` text in order; every error has its span.
pub fn definitions(text: &str) -> Result<Vec<Definition>> {
    let mut out: Vec<Definition> = Vec::new();
    let mut start = 0;
    for part in text.split([',', ';', '\n']) {
        let span = (start, start + part.len());
        start += part.len() + 1;
        if part.trim().is_empty() {
            continue;
        }
        let at = |msg: String| Error::at(ErrorKind::Syntax, span, msg);
        let Some((name, value)) = part.split_once('=') else {
            return Err(at(format!(
                "'{}' is not a definition: write NAME=VALUE, e.g. k=1.2",
                part.trim()
            )));
        };
        let name = name.trim();
        if !is_identifier(name) {
            return Err(at(format!(
                "'{name}' is not a name: a parameter starts with a letter and holds letters, digits and _"
            )));
        }
        if RESERVED.contains(&name) {
            return Err(at(format!(
                "'{name}' is reserved in expressions: the reserved names are {}; pick another name",
                RESERVED.join(", ")
            )));
        }
        if out.iter().any(|d| d.name == name) {
            return Err(at(format!("'{name}' is defined twice: keep one definition")));
        }
        let (value, range) = match value.split_once(" in ") {
            Some((v, r)) => (v, Some(r)),
            None => (value, None),
        };
        let v: f64 = crate::decimal::parse_f64(value.trim()).map_err(|_| {
            at(format!(
                "the value of '{name}' must be a number such as 1.2 or 1e-3, not '{}'",
                value.trim()
            ))
        })?;
        if !v.is_finite() {
            return Err(at(format!("the value of '{name}' must be finite, not {}", crate::decimal::num(v))));
        }
        let range = match range {
            None => None,
            Some(r) => {
                let bounds = r.split_once("..").and_then(|(lo, hi)| {
                    let (lo, hi) = (crate::decimal::parse_f64(lo.trim()).ok()?, crate::decimal::parse_f64(hi.trim()).ok()?);
                    (lo.is_finite() && hi.is_finite() && lo < hi).then_some((lo, hi))
                });
                Some(bounds.ok_or_else(|| {
                    at(format!(
                        "the range of '{name}' must be two numbers LOW..HIGH with LOW below HIGH, e.g. {name}=1.2 in 0.5..2, not '{}'",
                        r.trim()
                    ))
                })?)
            }
        };
        if out.len() == MAX_PARAMS {
            return Err(at(format!("at most {MAX_PARAMS} parameters may be defined")));
        }
        let value_start = span.0 + part.find('=').map_or(0, |i| i + 1);
        let lead = value.len() - value.trim_start().len();
        let value_span = (value_start + lead, value_start + lead + value.trim().len());
        out.push(Definition {
            name: name.to_string(),
            value: v,
            value_span,
            range,
        });
    }
    Ok(out)
}
