//! A lesson's goal: a predicate over what a run measured, declared as a
//! widget's attribute, e.g. `goal="max_error < 0.05 and peak_u2 <= 20"`.
//! The widget checks it on every full run and marks it met; no code per page.

use crate::design::Design;
use crate::error::{Error, ErrorKind, Result};
use crate::simulate::Outcome;
use serde::{Deserialize, Serialize};

/// A quantity a goal may name: its name, what it is (shown beside the value),
/// and how it is read off a run.
pub struct Quantity {
    pub name: &'static str,
    pub meaning: &'static str,
    read: fn(&Outcome, &Design) -> Option<f64>,
}

/// A number measured after the fault: not measured when no fault acts in the run.
fn after_fault(o: &Outcome, v: f64) -> Option<f64> {
    o.fault_time.map(|_| v)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// |H(j∞)| of a proper H: its zpk gain when biproper, else 0.
fn high_frequency_gain(g: &crate::tf::Tf) -> f64 {
    if g.relative_degree() == 0 && !g.is_zero() {
        g.gain().abs()
    } else {
        0.0
    }
}

pub const QUANTITIES: [Quantity; 12] = [
    Quantity {
        name: "max_error",
        meaning: "max |y − y_nominal| after the fault",
        read: |o, _| after_fault(o, o.metrics.max_error_compensated),
    },
    Quantity {
        name: "rms_error",
        meaning: "RMS of y − y_nominal after the fault",
        read: |o, _| after_fault(o, o.metrics.rms_error_compensated),
    },
    Quantity {
        name: "max_error_uncompensated",
        meaning: "max |y − y_nominal| after the fault, no compensator",
        read: |o, _| after_fault(o, o.metrics.max_error_uncompensated),
    },
    Quantity {
        name: "steady_error",
        meaning: "measured steady amplitude of y − y_nominal",
        read: |o, _| o.metrics.measured_error_amplitude,
    },
    Quantity {
        name: "predicted_error",
        meaning: "predicted steady amplitude of y − y_nominal",
        read: |o, _| o.metrics.predicted_error_amplitude,
    },
    Quantity {
        name: "max_estimate_error",
        meaning: "max |d̂ − lost output| after the fault",
        read: |o, _| after_fault(o, o.metrics.max_estimate_error),
    },
    Quantity {
        name: "max_d_hat_normal",
        meaning: "max |d̂| with the plant normal (Figure 2)",
        read: |o, _| Some(max_abs(&o.traces.d_hat_normal)),
    },
    Quantity {
        name: "peak_u2",
        meaning: "max |u2|",
        read: |o, _| Some(o.metrics.peak_u2.abs()),
    },
    Quantity {
        name: "compensator_hf_gain",
        meaning: "|q/G2| at high frequency",
        read: |_, d| Some(high_frequency_gain(&d.compensator)),
    },
    Quantity {
        name: "compensator_peak",
        meaning: "largest |q/G2(jω)|",
        read: |o, _| o.metrics.frequency.as_ref()?.peak_compensator.map(|p| p.1),
    },
    Quantity {
        name: "Q_peak",
        meaning: "largest |Q(jω)|",
        read: |o, d| {
            let w = &o.bode.w;
            (!w.is_empty()).then(|| {
                w.iter()
                    .fold(0.0, |m: f64, &x| m.max(d.q_est.freq_response(x).norm()))
            })
        },
    },
    Quantity {
        name: "noise_rms_u2",
        meaning: "RMS of the noise's share of u2 after the fault",
        read: |o, _| o.metrics.noise.as_ref().map(|n| n.rms_u2_measured),
    },
];

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Op {
    Lt,
    Le,
    Gt,
    Ge,
}

impl Op {
    fn symbol(self) -> &'static str {
        match self {
            Op::Lt => "<",
            Op::Le => "≤",
            Op::Gt => ">",
            Op::Ge => "≥",
        }
    }

    fn holds(self, v: f64, level: f64) -> bool {
        match self {
            Op::Lt => v < level,
            Op::Le => v <= level,
            Op::Gt => v > level,
            Op::Ge => v >= level,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Clause {
    quantity: usize,
    op: Op,
    level: f64,
}

/// A conjunction of comparisons `QUANTITY OP NUMBER` joined by `and` (or `&&`).
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    clauses: Vec<Clause>,
}

/// What a run made of a goal, clause by clause.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct GoalStatus {
    pub met: bool,
    pub clauses: Vec<ClauseStatus>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct ClauseStatus {
    /// `max_error < 0.05`, as written back.
    pub text: String,
    pub meaning: String,
    /// `None` when the run does not measure it (no sinusoid, no noise).
    pub value: Option<f64>,
    pub met: bool,
}

const MAX_CLAUSES: usize = 16;

impl Goal {
    /// Reads a goal; an error marks the clause at fault and lists the names.
    pub fn parse(text: &str) -> Result<Goal> {
        let err = |start: usize, end: usize, msg: String| {
            Error::at(ErrorKind::Syntax, (start, end), msg).in_field("goal")
        };
        if text.len() > 1000 {
            return Err(err(
                0,
                text.len(),
                "a goal is at most 1000 characters".into(),
            ));
        }
        let mut clauses = Vec::new();
        for part in split_and(text) {
            let (offset, part) = part;
            let trimmed = part.trim();
            let lead = part.len() - part.trim_start().len();
            let (a, b) = (offset + lead, offset + lead + trimmed.len());
            if trimmed.is_empty() {
                return Err(err(
                    a,
                    b.max(a + 1).min(text.len().max(a)),
                    "an empty comparison: write e.g. max_error < 0.05".into(),
                ));
            }
            let Some(at) = trimmed.find(['<', '>', '≤', '≥']) else {
                return Err(err(a, b, format!("'{trimmed}' compares nothing: write QUANTITY < NUMBER or QUANTITY > NUMBER")));
            };
            let name = trimmed[..at].trim();
            let rest = &trimmed[at..];
            // ≤ and ≥ too: the status line writes them so, and they read back.
            let (op, len) = if rest.starts_with('≤') {
                (Op::Le, '≤'.len_utf8())
            } else if rest.starts_with('≥') {
                (Op::Ge, '≥'.len_utf8())
            } else {
                match (rest.as_bytes()[0], rest.as_bytes().get(1)) {
                    (b'<', Some(b'=')) => (Op::Le, 2),
                    (b'<', _) => (Op::Lt, 1),
                    (b'>', Some(b'=')) => (Op::Ge, 2),
                    _ => (Op::Gt, 1),
                }
            };
            let Some(q) = QUANTITIES.iter().position(|q| q.name == name) else {
                let names: Vec<&str> = QUANTITIES.iter().map(|q| q.name).collect();
                return Err(err(
                    a,
                    a + name.len().max(1),
                    format!("unknown quantity '{name}': use one of {}", names.join(", ")),
                ));
            };
            let num = rest[len..].trim();
            let level: f64 = match num.parse() {
                Ok(v) if f64::is_finite(v) => v,
                _ => {
                    let n0 = a + at + len + (rest[len..].len() - rest[len..].trim_start().len());
                    return Err(err(
                        n0,
                        (n0 + num.len()).max(n0 + 1).min(text.len()),
                        format!("'{num}' is not a finite number"),
                    ));
                }
            };
            clauses.push(Clause {
                quantity: q,
                op,
                level,
            });
            if clauses.len() > MAX_CLAUSES {
                return Err(err(
                    a,
                    b,
                    format!("a goal has at most {MAX_CLAUSES} comparisons"),
                ));
            }
        }
        Ok(Goal { clauses })
    }

    /// The goal on one run.
    pub fn check(&self, o: &Outcome, d: &Design) -> GoalStatus {
        let clauses: Vec<ClauseStatus> = self
            .clauses
            .iter()
            .map(|c| {
                let q = &QUANTITIES[c.quantity];
                let value = (q.read)(o, d).filter(|v| v.is_finite());
                ClauseStatus {
                    text: format!(
                        "{} {} {}",
                        q.name,
                        c.op.symbol(),
                        crate::tf::fmt_num(c.level)
                    ),
                    meaning: q.meaning.into(),
                    value,
                    met: value.is_some_and(|v| c.op.holds(v, c.level)),
                }
            })
            .collect();
        GoalStatus {
            met: clauses.iter().all(|c| c.met),
            clauses,
        }
    }
}

/// The comparisons of a goal with their byte offsets: split at `and` (a word)
/// and `&&`.
fn split_and(text: &str) -> Vec<(usize, &str)> {
    let mut parts = Vec::new();
    let bytes = text.as_bytes();
    let (mut from, mut i) = (0, 0);
    while i < bytes.len() {
        let word = |j: usize| {
            bytes
                .get(j)
                .is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_')
        };
        let and = bytes[i..].starts_with(b"and") && (i == 0 || !word(i - 1)) && !word(i + 3);
        if bytes[i..].starts_with(b"&&") || and {
            parts.push((from, &text[from..i]));
            i += if and { 3 } else { 2 };
            from = i;
        } else {
            i += 1;
        }
    }
    parts.push((from, &text[from..]));
    parts
}
