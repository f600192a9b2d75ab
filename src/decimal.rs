//! Decimal text to f64, correctly rounded, with Rust's grammar for `f64::from_str`.
//!
//! In the page's wasm the digits go to JavaScript's `parseFloat`, which rounds
//! correctly too: core's own parser (its tables and its big-number fallback) is
//! then not in the module, which has a size budget. The grammar is checked here
//! first, so both targets accept and refuse the same texts.

/// The value of `s`, or `Err(())` where `s.parse::<f64>()` would fail.
pub fn parse_f64(s: &str) -> Result<f64, ()> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        s.parse::<f64>().map_err(|_| ())
    }
    #[cfg(target_arch = "wasm32")]
    {
        let (negative, body) = match s.as_bytes().first() {
            Some(b'-') => (true, &s[1..]),
            Some(b'+') => (false, &s[1..]),
            _ => (false, s),
        };
        let special = if body.eq_ignore_ascii_case("inf") || body.eq_ignore_ascii_case("infinity") {
            Some(f64::INFINITY)
        } else if body.eq_ignore_ascii_case("nan") {
            Some(f64::NAN)
        } else {
            None
        };
        if let Some(v) = special {
            return Ok(if negative { -v } else { v });
        }
        if !is_number(body.as_bytes()) {
            return Err(());
        }
        Ok(js_sys::parse_float(s))
    }
}

/// `Digit+ ('.' Digit*)? | '.' Digit+`, then `[eE] [+-]? Digit+` if any.
#[cfg(any(target_arch = "wasm32", test))]
fn is_number(b: &[u8]) -> bool {
    let digits = |i: usize| b[i..].iter().take_while(|c| c.is_ascii_digit()).count();
    let whole = digits(0);
    let mut i = whole;
    let mut fraction = 0;
    if b.get(i) == Some(&b'.') {
        fraction = digits(i + 1);
        i += 1 + fraction;
    }
    if whole + fraction == 0 {
        return false;
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        if matches!(b.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        let e = digits(i);
        if e == 0 {
            return false;
        }
        i += e;
    }
    i == b.len()
}

/// Short, exact-looking numbers: 0.01 rather than 0.010000000000000002 when
/// that is within rounding.
pub fn fmt_num(x: f64) -> String {
    for digits in 1..17 {
        let s = format!("{:.*e}", digits - 1, x);
        if let Ok(v) = parse_f64(&s) {
            if (v - x).abs() <= 4.0 * f64::EPSILON * x.abs() {
                let plain = format!("{v}");
                return if plain.len() <= s.len() + 2 { plain } else { s };
            }
        }
    }
    format!("{x}")
}

#[cfg(test)]
mod tests {
    use super::is_number;

    #[test]
    fn the_grammar_is_rusts() {
        for s in ["1", "1.", ".5", "1.5e3", "1E-3", "0e+0", "007", "1.e5", "123456789012345678901234567890"] {
            assert!(is_number(s.as_bytes()) && s.parse::<f64>().is_ok(), "{s}");
        }
        for s in ["", ".", "e5", "1e", "1e+", "1.5.2", " 1", "1 ", "1,5", "0x10", "1_0", "--1", ".e1", "1e5.0"] {
            assert!(!is_number(s.as_bytes()), "{s}");
            assert!(s.parse::<f64>().is_err(), "{s}");
        }
    }
}
