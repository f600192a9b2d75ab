//! A transfer function written in factored form from its gain, zeros and
//! poles: `2(s+3)/((s+1)(s^2+2s+5))`. The pole-zero maps rewrite a field this
//! way after each drag step; the text parses back to the same roots (to the
//! five significant digits it keeps) and the same gain.

use crate::poly::C64;

/// Roots closer to the real axis than this (relative to their size) are real.
const REAL: f64 = 1e-9;

/// Five significant digits, no trailing zeros, no exponent for ordinary sizes.
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return "0".into();
    }
    let digits = 5 - 1 - x.abs().log10().floor() as i32;
    if !(-6..=12).contains(&digits) {
        return crate::decimal::exp_fixed(x, 4).to_string();
    }
    let s = crate::decimal::fixed(x, digits.max(0) as usize).to_string();
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// `s+c` for the root −c (`s` for 0).
fn linear(root: f64) -> String {
    let c = short(-root);
    match c.as_str() {
        "0" => "s".into(),
        _ if c.starts_with('-') => format!("s{c}"),
        _ => format!("s+{c}"),
    }
}

/// `(s+a)^2+c` for the pair −a ± jω (c = ω²; `s^2+c` when a = 0): the real
/// part and ω² each keep five digits, so a pair close to the axis stays a pair
/// (as `s^2+bs+c` it would round to a double real root).
fn quadratic(r: C64) -> String {
    let c = short(r.im * r.im);
    match linear(r.re).as_str() {
        "s" => format!("s^2+{c}"),
        lin => format!("({lin})^2+{c}"),
    }
}

/// The factors of a set of roots, each with its multiplicity, real ones first.
fn factors(roots: &[C64]) -> Vec<String> {
    let mut real: Vec<f64> = Vec::new();
    let mut upper: Vec<C64> = Vec::new();
    for r in roots {
        if r.im.abs() <= REAL * r.norm().max(1.0) {
            real.push(r.re);
        } else if r.im > 0.0 {
            upper.push(*r);
        }
    }
    crate::sort::sort_by(&mut real, |a, b| b.total_cmp(a));
    crate::sort::sort_by(&mut upper, |a, b| {
        b.re.total_cmp(&a.re).then(a.im.total_cmp(&b.im))
    });
    let mut texts: Vec<String> = real.iter().map(|&r| linear(r)).collect();
    texts.extend(upper.iter().map(|&r| quadratic(r)));
    // Equal texts are one factor with a power.
    let mut out: Vec<(String, usize)> = Vec::new();
    for t in texts {
        match out.last_mut() {
            Some((last, n)) if *last == t => *n += 1,
            _ => out.push((t, 1)),
        }
    }
    out.into_iter()
        .map(|(t, n)| {
            if n == 1 {
                format!("({t})")
            } else {
                format!("({t})^{n}")
            }
        })
        .collect()
}

/// The factored text of gain·Π(s − z)/Π(s − p); conjugate roots pair into
/// quadratics (only their upper halves are read).
pub fn factored(gain: f64, zeros: &[C64], poles: &[C64]) -> String {
    let num = factors(zeros).concat();
    let den = factors(poles);
    let k = short(gain);
    let head = match (k.as_str(), num.is_empty()) {
        (_, true) => k.clone(),
        ("1", false) => num,
        ("-1", false) => format!("-{num}"),
        (_, false) => format!("{k}{num}"),
    };
    match den.len() {
        0 => head,
        1 => format!("{head}/{}", den[0]),
        _ => format!("{head}/({})", den.concat()),
    }
}
