//! A linear f64 axis whose tick labels are written by `decimal`, not core.
//!
//! plotters' `RangedCoordf64` labels its ticks with `FloatPrettyPrinter`, which
//! formats through core's float formatting; its mesh keeps that default
//! formatter reachable even where every chart sets its own. The page's wasm
//! has a size budget that core's formatting does not fit in (`decimal`), so
//! charts are built on [`Linear`]: the same mapping and ticks, our labels.

use crate::decimal::{exp, fixed};
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use std::ops::Range;

/// `a..b` as a chart axis: `build_cartesian_2d(Linear::new(a..b), …)`.
#[derive(Clone)]
pub struct Linear(RangedCoordf64);

impl Linear {
    pub fn new(r: Range<f64>) -> Linear {
        Linear(r.into())
    }
}

impl Ranged for Linear {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.0.map(value, limit)
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        self.0.key_points(hint)
    }
    fn range(&self) -> Range<f64> {
        self.0.range()
    }
}

impl ValueFormatter<f64> for Linear {
    fn format(value: &f64) -> String {
        tick_label(value)
    }
}

/// A tick's label: plotters' own, but zero without a sign (a tick computed as
/// -1e-17 printed "-0.0"), and one past 7 characters in the shortest exponent
/// form that tells it apart, which a label area of 56 px holds ("-2e4", not
/// "-20000.0"; "1.0001e4" beside "1e4").
pub fn tick_label(v: &f64) -> String {
    let s = pretty(*v);
    if s.len() > 7 && v.abs() >= 1.0 {
        return exp(*v).to_string();
    }
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.into(),
        _ => s,
    }
}

/// plotters 0.3.7's label of an f64 (`RangedCoordf64`'s `ValueFormatter`:
/// `FloatPrettyPrinter` with no exponent, 1 to 5 decimals), step for step.
fn pretty(n: f64) -> String {
    let (tn, p) = minimal_repr(n, 1e-5);
    float_to_string(tn, p, 1)
}

/// plotters' `find_minimal_repr`: the fewest decimals that hold `n` within `eps`.
fn minimal_repr(n: f64, eps: f64) -> (f64, usize) {
    if eps >= 1.0 {
        return (n, 0);
    }
    if n - n.floor() < eps {
        (n.floor(), 0)
    } else if n.ceil() - n < eps {
        (n.ceil(), 0)
    } else {
        let (rem, pre) = minimal_repr((n - n.floor()) * 10.0, eps * 10.0);
        (n.floor() + rem / 10.0, pre + 1)
    }
}

/// plotters' `float_to_string`: `n` with `max_precision` decimals, trailing
/// zeros dropped, at least `min_decimal` kept.
fn float_to_string(n: f64, max_precision: usize, min_decimal: usize) -> String {
    let (sign, n) = if n < 0.0 { ("-", -n) } else { ("", n) };
    let int_part = n.floor();
    let dec_part = ((n.abs() - int_part.abs()) * 10f64.powi(max_precision as i32)).round() as u64;
    let (mut result, mut count) = if dec_part == 0 || max_precision == 0 {
        (format!("{sign}{}", fixed(int_part, 0)), 0)
    } else {
        let digits = dec_part.to_string();
        let leading = "0".repeat(max_precision.saturating_sub(digits.len()));
        let digits = digits.trim_end_matches('0');
        (format!("{sign}{}.{leading}{digits}", fixed(int_part, 0)), leading.len() + digits.len())
    };
    if count == 0 && min_decimal > 0 {
        result.push('.');
    }
    while count < min_decimal {
        result.push('0');
        count += 1;
    }
    result
}
