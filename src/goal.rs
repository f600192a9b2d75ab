//! A lesson's goal: a predicate over what a run measured, declared as a
//! widget's attribute, e.g. `goal="max_error < 0.05 and peak_u2 <= 20"`.
//! The widget checks it on every full run and marks it met; no code per page.

use crate::design::Design;
use crate::error::{Error, ErrorKind, Result};
use crate::simulate::{signal_bits as bits, Outcome, Plan};
use serde::{Deserialize, Serialize};

/// A quantity a goal may name: its name, what it is (shown beside the value),
/// and how it is read off a run.
pub struct Quantity {
    pub name: &'static str,
    pub meaning: &'static str,
    read: fn(&Outcome, &Design) -> Option<f64>,
    /// The runs it is read off besides the fault run (a sweep takes no others).
    pub needs: Plan,
    /// Read off the frequency view ([`Outcome::with_frequency`]).
    pub frequency: bool,
}

impl Quantity {
    /// Its value on a run, when the run measures it and it is finite.
    pub fn read(&self, o: &Outcome, d: &Design) -> Option<f64> {
        (self.read)(o, d).filter(|v| v.is_finite())
    }
}

const FAULT: Plan = Plan::FAULT_RUN;
const NOMINAL: Plan = Plan::FAULT_RUN.with_nominal();

const fn q(name: &'static str, meaning: &'static str, needs: Plan, read: fn(&Outcome, &Design) -> Option<f64>) -> Quantity {
    Quantity {
        name,
        meaning,
        read,
        needs,
        frequency: false,
    }
}

const fn in_frequency(q: Quantity) -> Quantity {
    Quantity { frequency: true, ..q }
}

fn detection(o: &Outcome) -> Option<&crate::simulate::metrics::Detection> {
    o.metrics.detection.as_ref()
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

pub const QUANTITIES: [Quantity; 26] = [
    q("max_error", "max |y − y_nominal| after the fault, over continuous time", NOMINAL, |o, _| {
        after_fault(o, o.metrics.max_error_compensated)
    }),
    q("max_error_sampled", "max |y − y_nominal| after the fault, at the samples only", NOMINAL, |o, _| {
        after_fault(o, o.metrics.max_error_compensated_sampled)
    }),
    q("rms_error", "RMS of y − y_nominal after the fault", NOMINAL, |o, _| {
        after_fault(o, o.metrics.rms_error_compensated)
    }),
    q(
        "max_error_uncompensated",
        "max |y − y_nominal| after the fault, no compensator",
        Plan { uncompensated: true, ..NOMINAL },
        |o, _| after_fault(o, o.metrics.max_error_uncompensated),
    ),
    q("steady_error", "measured steady amplitude of y − y_nominal", NOMINAL, |o, _| {
        o.metrics.measured_error_amplitude
    }),
    q("predicted_error", "predicted steady amplitude of y − y_nominal", FAULT, |o, _| {
        o.metrics.predicted_error_amplitude
    }),
    q("max_estimate_error", "max |d̂ − lost output| after the fault", FAULT.with_signals(bits::D_HAT | bits::LOST), |o, _| {
        after_fault(o, o.metrics.max_estimate_error)
    }),
    q("max_d_hat_normal", "max |d̂| with the plant normal (Figure 2)", NOMINAL.with_signals(bits::D_HAT), |o, _| {
        Some(max_abs(&o.traces.d_hat_normal))
    }),
    q("peak_u2", "max |u2| (commanded) over continuous time, u2(t_f+) included", FAULT, |o, _| Some(o.metrics.peak_u2.abs())),
    q("peak_u2_sampled", "max |u2| (commanded) at the samples only", FAULT, |o, _| Some(o.metrics.peak_u2_sampled)),
    q("peak_u2_time", "when |u2| is largest", FAULT, |o, _| Some(o.metrics.peak_u2_time)),
    q("u2_after_fault", "u2 just after the fault, u2(t_f+)", FAULT, |o, _| o.metrics.u2_after_fault),
    q("compensator_hf_gain", "|q/G2| at high frequency", FAULT, |_, d| {
        Some(high_frequency_gain(&d.compensator))
    }),
    in_frequency(q("compensator_peak", "largest |q/G2(jω)|", FAULT, |o, _| {
        o.metrics.frequency.as_ref()?.peak_compensator.map(|p| p.1)
    })),
    in_frequency(q("Q_peak", "largest |Q(jω)|", FAULT, |o, d| {
        let w = &o.bode.w;
        (!w.is_empty()).then(|| {
            w.iter()
                .fold(0.0, |m: f64, &x| m.max(d.q_est.freq_response(x).norm()))
        })
    })),
    q(
        "noise_rms_u2",
        "RMS of the noise's share of u2 after the fault",
        Plan { noise_share: true, ..FAULT },
        |o, _| o.metrics.noise.as_ref().map(|n| n.rms_u2_measured),
    ),
    q(
        "noise_rms_y",
        "RMS of the noise's share of y after the fault",
        Plan { noise_share: true, ..FAULT },
        |o, _| o.metrics.noise.as_ref().map(|n| n.rms_y_measured),
    ),
    q("fault_time", "when the fault happened (fixed or triggered)", FAULT, |o, _| o.fault_time),
    q("saturated_time", "total time u2 spent at its limit", FAULT, |o, _| o.metrics.saturated_time),
    q("detection_time", "t_d, the first declaration at or after the fault", FAULT, |o, _| {
        detection(o)?.detection_time
    }),
    q("detection_delay", "t_d − t_f", FAULT, |o, _| detection(o)?.detection_delay),
    q("detected", "1 when the fault was declared, else 0", FAULT, |o, _| {
        let d = detection(o)?;
        o.fault_time.map(|_| if d.detection_time.is_some() { 1.0 } else { 0.0 })
    }),
    q("false_alarms", "declarations before the fault", FAULT, |o, _| {
        Some(detection(o)?.false_alarms as f64)
    }),
    q(
        "max_error_always",
        "max |y − y_nominal| over the run, compensating always",
        Plan { other_policy: true, ..NOMINAL },
        |o, _| Some(detection(o)?.max_error_always),
    ),
    q(
        "max_error_on_detection",
        "max |y − y_nominal| over the run, compensating on detection",
        Plan { other_policy: true, ..NOMINAL },
        |o, _| Some(detection(o)?.max_error_on_detection),
    ),
    q("states", "states of the loop's linear system", FAULT, |o, _| Some(o.states as f64)),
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
    /// Why the design cannot meet any goal, whatever its numbers: an estimator
    /// that is identically zero sees no fault, and the method's theorems hold
    /// for stable blocks and a minimum-phase G2 only. Not met while any holds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub invalid: Vec<String>,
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
            let level: f64 = match crate::decimal::parse_f64(num) {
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

    /// The quantities it reads (indices into [`QUANTITIES`]).
    pub fn quantities(&self) -> Vec<usize> {
        self.clauses.iter().map(|c| c.quantity).collect()
    }

    /// The goal on one run.
    pub fn check(&self, o: &Outcome, d: &Design) -> GoalStatus {
        let clauses: Vec<ClauseStatus> = self
            .clauses
            .iter()
            .map(|c| {
                let q = &QUANTITIES[c.quantity];
                let value = q.read(o, d);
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
        let mut invalid = invalid_design(d);
        // The loop as run (real plants included): a pole with Re ≥ 0 before or after the fault.
        let lp = &o.loop_poles;
        if lp.healthy.iter().chain(&lp.faulted).any(|p| p[0] >= 0.0) {
            invalid.push("the loop has a pole in the closed right half-plane, so its signals grow".into());
        }
        GoalStatus {
            met: clauses.iter().all(|c| c.met) && invalid.is_empty(),
            clauses,
            invalid,
        }
    }
}

/// What makes a design invalid for the paper's method (Theorems 3.1, 3.2 and
/// eq. 35), so that a goal read off its run proves nothing: `Q = -1` zeroes
/// the estimator, and an unstable block or a non-minimum-phase G2 (q/G2
/// unstable) makes the loop's signals grow.
fn invalid_design(d: &Design) -> Vec<String> {
    let mut why = Vec::new();
    if d.f2.is_zero() {
        why.push("1 + Q is zero, so the estimator d̂ is identically zero and sees no fault".to_string());
    }
    let mut blocks = vec![("G1", &d.g1), ("G2", &d.g2), ("q", &d.q), ("Q", &d.q_est)];
    if d.mismatch_g1() {
        blocks.push(("the real G1", &d.plant_g1));
    }
    if d.mismatch_g2() {
        blocks.push(("the real G2", &d.plant_g2));
    }
    for (name, g) in blocks {
        if !g.is_stable() || !g.hidden_unstable().is_empty() {
            why.push(format!("{name} is unstable"));
        }
    }
    if !d.g2.is_minimum_phase() {
        why.push("G2 is not minimum phase, so q/G2 is unstable".into());
    }
    why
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
