//! The page's panel as text: the design table's rows, the loop's line, the
//! metrics' rows and the goal's line. They are formatted where the numbers
//! are, in the worker. The page receives text and writes it, so it decodes no
//! numeric type and holds no formatting rule of its own.

use crate::design::BlockFacts;
use crate::goal::GoalStatus;
use crate::simulate::{LoopPoles, Metrics};
use serde::{Deserialize, Serialize};

/// The block table: one row per block (its field, then block, transfer
/// function, poles, zeros, stable, proper, minimum phase), and the loop's line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignTable {
    pub rows: Vec<(String, [String; 7])>,
    pub loop_line: String,
}

/// The lesson's goal on a run: met, and the line that says it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GoalLine {
    pub met: bool,
    pub text: String,
}

/// A number as the panel writes it: four decimals in [1e-3, 1e4), else
/// scientific with three.
pub fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        crate::decimal::fixed(v, 4).to_string()
    } else {
        crate::decimal::exp_fixed(v, 3).to_string()
    }
}

/// Roots as `re ± im j`, comma separated; "none" for none.
pub fn roots_text(r: &[[f64; 2]]) -> String {
    if r.is_empty() {
        return "none".into();
    }
    r.iter()
        .map(|z| {
            if z[1] == 0.0 {
                fmt(z[0])
            } else {
                let sign = if z[1] < 0.0 { "−" } else { "+" };
                format!("{} {sign} {}j", fmt(z[0]), fmt(z[1].abs()))
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}

pub fn design_table(blocks: &[BlockFacts], poles: &LoopPoles, states: usize) -> DesignTable {
    let rows = blocks
        .iter()
        .map(|b| {
            let cells = [
                b.name.clone(),
                b.text.clone(),
                roots_text(&b.facts.poles),
                roots_text(&b.facts.zeros),
                yes(b.facts.stable),
                yes(b.facts.proper),
                yes(b.facts.minimum_phase),
            ];
            (b.field.clone(), cells)
        })
        .collect();
    let loop_line = format!(
        "Loop poles (reference generators excluded) before the fault: {}; after: {}. {states} states in the simulated loop.",
        roots_text(&poles.healthy),
        roots_text(&poles.faulted),
    );
    DesignTable { rows, loop_line }
}

/// What the metrics' labels depend on besides the numbers: a u2 limit makes
/// u2's figures the command's, a trigger adds the time it fired.
#[derive(Clone, Copy, Debug, Default)]
pub struct MetricsContext {
    pub limited: bool,
    pub triggered: bool,
}

impl MetricsContext {
    pub fn of(sc: &crate::scenario::Scenario) -> MetricsContext {
        let filled = |k: &str| !sc.get(k).trim().is_empty();
        MetricsContext { limited: filled("u2_limit"), triggered: filled("fault_when") }
    }
}

/// The metrics panel's rows, (label, value), in the order the page shows them.
///
/// Long because it is one row a metric, in the page's order.
pub fn metric_rows(mm: &Metrics, cx: MetricsContext) -> Vec<(String, String)> {
    let mut rows: Vec<(String, String)> = Vec::new();
    let mut row = |k: &str, v: String| rows.push((k.to_string(), v));
    let both = |a: f64, b: f64| format!("{} compensated, {} uncompensated", fmt(a), fmt(b));
    // A supremum over continuous time, with what the samples alone show beside it when less.
    let beside = |sup: f64, sampled: f64| {
        if sup > sampled && fmt(sup) != fmt(sampled) {
            format!(" ({} at the samples)", fmt(sampled))
        } else {
            String::new()
        }
    };
    row(
        "max |y − y_nominal| after the fault",
        format!(
            "{}{} compensated, {}{} uncompensated",
            fmt(mm.max_error_compensated),
            beside(mm.max_error_compensated, mm.max_error_compensated_sampled),
            fmt(mm.max_error_uncompensated),
            beside(mm.max_error_uncompensated, mm.max_error_uncompensated_sampled)
        ),
    );
    row(
        "RMS of y − y_nominal after the fault",
        both(mm.rms_error_compensated, mm.rms_error_uncompensated),
    );
    let note = mm.prediction_note.as_deref().unwrap_or("");
    row(
        "steady-state error amplitude",
        match (mm.predicted_error_amplitude, mm.measured_error_amplitude) {
            (Some(p), Some(me)) => format!(
                "predicted {} (A·severity·|q(1+Q) − 1|·|G1| at ω), measured {} over the last period",
                fmt(p),
                fmt(me)
            ),
            (Some(p), None) => format!("predicted {}; the horizon ends less than a period after the fault", fmt(p)),
            (None, Some(me)) => format!("measured {} over the last period; no prediction: {note}", fmt(me)),
            (None, None) => format!("no prediction: {note}"),
        },
    );
    row(
        "max |d̂ − lost output| after the fault",
        format!("{}{}", fmt(mm.max_estimate_error), beside(mm.max_estimate_error, mm.max_estimate_error_sampled)),
    );
    // The command, before any limit: the plant receives the clamped value.
    let commanded = if cx.limited { " (commanded)" } else { "" };
    row(
        &format!("peak |u2|{commanded}"),
        format!("{} at t = {} s{}", fmt(mm.peak_u2), fmt(mm.peak_u2_time), beside(mm.peak_u2, mm.peak_u2_sampled)),
    );
    if let Some(note) = &mm.maxima_note {
        row("maxima", note.clone());
    }
    if let Some(u) = mm.u2_after_fault {
        // Rounding (a fault that adds no jump, e.g. a drift from 0) reads 0, not -1.1e-15.
        let u = if u.abs() <= 1e-12 * mm.peak_u2.max(1.0) { 0.0 } else { u };
        row(&format!("u2 just after the fault, u2(t_f+){commanded}"), fmt(u));
    }
    if cx.triggered {
        row(
            "fault triggered at",
            match mm.triggered_fault_time {
                Some(t) => format!("t = {} s", fmt(t)),
                None => "never (the condition did not hold)".into(),
            },
        );
    }
    if let Some(f) = &mm.frequency {
        let mut parts = Vec::new();
        if let Some((w, m)) = f.peak_g1 {
            parts.push(format!("peak |G1| {} at ω = {} rad/s", fmt(m), fmt(w)));
        }
        if let Some((w, m)) = f.peak_compensator {
            parts.push(format!("largest |q/G2| {} (the noise gain) at ω = {} rad/s", fmt(m), fmt(w)));
        }
        if let Some((u, e)) = f.unrecovered_at_r1 {
            parts.push(format!("at r1's ω: |1 − q(1+Q)| = {}, times |G1|: {}", fmt(u), fmt(e)));
        }
        parts.extend(f.notes.iter().cloned());
        row("frequency view", parts.join("; "));
    }
    if let Some(d) = &mm.detection {
        row(
            "detection",
            match (d.detection_time, d.detection_delay) {
                (Some(t), Some(delay)) => format!(
                    "declared at t_d = {} s, {} s after the fault; {} false alarm(s) before it",
                    fmt(t),
                    fmt(delay),
                    d.false_alarms
                ),
                _ => format!("the fault was not declared; {} false alarm(s)", d.false_alarms),
            },
        );
        row(
            "largest |y − y_nominal|",
            format!(
                "{} compensating always, {} compensating on detection",
                fmt(d.max_error_always),
                fmt(d.max_error_on_detection)
            ),
        );
    }
    if let Some(n) = &mm.noise {
        let pred = |p: Option<f64>| {
            p.map_or("no prediction (the loop saturates or is unstable)".to_string(), |p| {
                format!("predicted {}", fmt(p))
            })
        };
        row(
            "noise's share after the fault, RMS",
            format!(
                "u2: measured {}, {}; y: measured {}, {}",
                fmt(n.rms_u2_measured),
                pred(n.rms_u2_predicted),
                fmt(n.rms_y_measured),
                pred(n.rms_y_predicted)
            ),
        );
    }
    if let Some(t) = mm.saturated_time {
        row("time with u2 at its limit", format!("{} s", fmt(t)));
    }
    rows
}

/// The goal's line: met or not, then each comparison with its value.
pub fn goal_line(g: &GoalStatus) -> GoalLine {
    let parts: Vec<String> = g
        .clauses
        .iter()
        .map(|c| {
            let v = c.value.map_or("not measured".to_string(), fmt);
            let mark = if c.met { "✓" } else { "✗" };
            format!("{mark} {} ({} = {v})", c.text, c.meaning)
        })
        .collect();
    let head = if g.met {
        "Goal met".to_string()
    } else if !g.invalid.is_empty() {
        format!("Goal not met: the design is not valid for the method ({})", g.invalid.join("; "))
    } else {
        "Goal not met yet".to_string()
    };
    GoalLine { met: g.met, text: format!("{head}: {}", parts.join("; ")) }
}

/// The blocks with a pole-zero map on the page: field key and name.
pub const PZ_BLOCKS: [(&str, &str); 4] = [("g1", "G1"), ("g2", "G2"), ("q", "q"), ("Q", "Q")];

/// A block's roots as the worker read them from its text: the page draws
/// them and finds none itself (the main thread runs no numerics).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockRoots {
    pub text: String,
    pub gain: f64,
    /// re, im, re, im, …
    pub zeros: Vec<f64>,
    pub poles: Vec<f64>,
    /// Why the text gives no roots to drag (none when it reads).
    pub unreadable: Option<String>,
}

/// A block's roots for its pole-zero map. The map reads numbers only: a
/// drag rewrites the text in factored form, which would drop a parameter's
/// name (its slider moves it instead).
pub fn block_roots(texts: &std::collections::HashMap<String, String>, &(field, name): &(&str, &str)) -> BlockRoots {
    let text = texts.get(field).cloned().unwrap_or_default();
    let flat = |zs: Vec<crate::poly::C64>| zs.into_iter().flat_map(|z| [z.re, z.im]).collect();
    let mut b = BlockRoots { text, gain: 0.0, zeros: Vec::new(), poles: Vec::new(), unreadable: None };
    match crate::tf::parse(&b.text) {
        Ok(g) => (b.gain, b.zeros, b.poles) = (g.gain(), flat(g.zeros()), flat(g.poles())),
        Err(_) => {
            let params = crate::param::Params::parse(texts.get("params").map_or("", |p| p.as_str()));
            let named = params.is_ok_and(|p| crate::tf::parse_with(&b.text, &p, &mut Vec::new()).is_ok());
            b.unreadable = Some(if named {
                format!("{name}: its text names parameters; move them with their sliders, or type numbers to drag")
            } else {
                format!("{name}: fix the field first, then drag")
            });
        }
    }
    b
}
