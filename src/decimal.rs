//! Decimal text to f64 and back, the one place the crate reads or writes a number.
//!
//! Reading: correctly rounded, with Rust's grammar for `f64::from_str`. In the
//! page's wasm the digits go to JavaScript's `parseFloat`, which rounds
//! correctly too: core's own parser (its tables and its big-number fallback) is
//! then not in the module, which has a size budget. The grammar is checked here
//! first, so both targets accept and refuse the same texts.
//!
//! Writing: [`num`], [`debug`], [`exp`], [`fixed`] and [`exp_fixed`] are `{}`,
//! `{:?}`, `{:e}`, `{:.N}` and `{:.Ne}` of an f64, to the byte. Natively they are
//! those formats. In wasm the shortest digits are ryu's (its small tables), laid
//! out as core lays them out; `{:.N}` and `{:.Ne}` are JavaScript's toFixed and
//! toExponential, which round exactly but with ties away from zero, made
//! half-even where the tie is exact. So core's float formatting (Grisu, Dragon,
//! their tables: about 6 KB gzipped) is not in the page either. Every f64 the
//! crate writes goes through them: formatting an f64 directly would bring
//! core's back (`.ci/x build` fails then).
//!
//! One difference remains: where an f64 lies exactly halfway between two
//! shortest texts, ryu takes the even last digit and core's Grisu may take the
//! other (165793407361858.125: ...858.12 against ...858.13). Both read back
//! as the same f64, with as many digits.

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
        let s = exp_fixed(x, digits - 1).to_string();
        if let Ok(v) = parse_f64(&s) {
            if (v - x).abs() <= 4.0 * f64::EPSILON * x.abs() {
                let plain = num(v).to_string();
                return if plain.len() <= s.len() + 2 { plain } else { s };
            }
        }
    }
    num(x).to_string()
}

/// An f64 as `format!` writes it, in one of its styles; `Display` pads like a number.
#[derive(Clone, Copy, Debug)]
pub struct Num {
    x: f64,
    style: Style,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Style {
    /// `{}`: the shortest digits that read back, never an exponent.
    Plain,
    /// `{:?}`: `{}` with `.0` on whole numbers, an exponent below 1e-4 and from 1e16.
    Debug,
    /// `{:e}`: the shortest digits with an exponent.
    Exp,
    /// `{:.N}`: N decimals, rounded half to even.
    Fixed(usize),
    /// `{:.Ne}`: N decimals after the first digit, with an exponent.
    ExpFixed(usize),
}

/// `format!("{}", x)`.
pub fn num(x: f64) -> Num {
    Num { x, style: Style::Plain }
}
/// `format!("{:?}", x)`.
pub fn debug(x: f64) -> Num {
    Num { x, style: Style::Debug }
}
/// `format!("{:e}", x)`.
pub fn exp(x: f64) -> Num {
    Num { x, style: Style::Exp }
}
/// `format!("{:.decimals$}", x)`, for at most 100 decimals (JavaScript's
/// limit; more are written as 100 on both targets).
pub fn fixed(x: f64, decimals: usize) -> Num {
    Num { x, style: Style::Fixed(decimals.min(MAX_DECIMALS)) }
}
/// `format!("{:.decimals$e}", x)`, for at most 100 decimals.
pub fn exp_fixed(x: f64, decimals: usize) -> Num {
    Num { x, style: Style::ExpFixed(decimals.min(MAX_DECIMALS)) }
}

/// The most decimals toFixed and toExponential write.
const MAX_DECIMALS: usize = 100;

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // A precision in the format asks what it asks of an f64: `{:.2}` of num(x) is fixed(x, 2).
        let style = match (f.precision(), self.style) {
            (Some(p), Style::Plain | Style::Debug) => Style::Fixed(p.min(MAX_DECIMALS)),
            (Some(p), Style::Exp) => Style::ExpFixed(p.min(MAX_DECIMALS)),
            (_, style) => style,
        };
        if self.x.is_nan() {
            // No sign, even with `+`: padded by hand, right-aligned as a number is,
            // and with zeros for `0` (core's pad_formatted_parts).
            let pad = f.width().unwrap_or(0).saturating_sub(3);
            let (fill, before) = if f.sign_aware_zero_pad() {
                ('0', pad)
            } else {
                let before = match f.align() {
                    Some(std::fmt::Alignment::Left) => 0,
                    Some(std::fmt::Alignment::Center) => pad / 2,
                    _ => pad,
                };
                (f.fill(), before)
            };
            let fill = |n: usize| std::iter::repeat_n(fill, n).collect::<String>();
            return write!(f, "{}NaN{}", fill(before), fill(pad - before));
        }
        // The shortest forms straight into the output when nothing pads them
        // (a CSV writes millions); padded, they go through `magnitude`'s String.
        #[cfg(target_arch = "wasm32")]
        if self.x.is_finite() && f.width().is_none() && !f.sign_plus() && matches!(style, Style::Plain | Style::Debug | Style::Exp) {
            if self.x.is_sign_negative() {
                f.write_str("-")?;
            }
            return write_shortest(&shortest_digits(ryu::Buffer::new().format_finite(self.x.abs())), style, f);
        }
        let text = if self.x.is_infinite() {
            "inf".to_string()
        } else {
            magnitude(self.x.abs(), style)
        };
        // A sign, a width and `+` as core pads a number (right-aligned by default).
        f.pad_integral(self.x.is_sign_positive(), "", &text)
    }
}

/// The text of a finite `a >= 0` (a -0.0 comes as 0.0; the sign is added after).
#[cfg(not(target_arch = "wasm32"))]
fn magnitude(a: f64, style: Style) -> String {
    match style {
        Style::Plain => format!("{a}"),
        Style::Debug => format!("{a:?}"),
        Style::Exp => format!("{a:e}"),
        Style::Fixed(n) => format!("{a:.n$}"),
        Style::ExpFixed(n) => format!("{a:.n$e}"),
    }
}

#[cfg(target_arch = "wasm32")]
fn magnitude(a: f64, style: Style) -> String {
    let number = js_sys::Number::from(a);
    let js = |r: Result<js_sys::JsString, wasm_bindgen::JsValue>| r.map(String::from).unwrap_or_default();
    match style {
        // Padded shortest forms (Num's Display writes the others straight out).
        Style::Plain | Style::Debug | Style::Exp => {
            let mut s = String::new();
            let _ = write_shortest(&shortest_digits(ryu::Buffer::new().format_finite(a)), style, &mut s);
            s
        }
        Style::Fixed(n) if a >= 1e21 => {
            // Whole numbers with more digits than toFixed writes out: BigInt's are exact.
            let whole = js_sys::BigInt::new(&wasm_bindgen::JsValue::from_f64(a)).ok().and_then(|b| b.to_string(10).ok());
            let mut s = whole.map(String::from).unwrap_or_default();
            if n > 0 {
                s.push('.');
                s.extend(std::iter::repeat_n('0', n));
            }
            s
        }
        Style::Fixed(n) => {
            let s = js(number.to_fixed(n as u8));
            half_even(s, a, n as i32)
        }
        Style::ExpFixed(n) => {
            let s = js(number.to_exponential(n as u8));
            let (mantissa, power) = s.split_once('e').unwrap_or((&s, "0"));
            let power: i32 = power.trim_start_matches('+').parse().unwrap_or(0);
            let mantissa = half_even(mantissa.to_string(), a, n as i32 - power);
            format!("{mantissa}e{power}")
        }
    }
}

/// The significant digits of a shortest text, and the place of the decimal
/// point: the value is 0.DIGITS × 10^point. Zero has no digits. On the stack:
/// a CSV writes millions of these.
#[cfg(any(target_arch = "wasm32", test))]
struct Digits {
    buf: [u8; 24],
    len: usize,
    point: i32,
}

/// The digits of a shortest text of `a >= 0` (ryu's "123.45", "1e-7", "1.5e21",
/// "0.0001", "100.0", or JavaScript's "1.5e+21") without leading or trailing zeros.
#[cfg(any(target_arch = "wasm32", test))]
fn shortest_digits(text: &str) -> Digits {
    // One pass over the bytes: the page's wasm is built for size, where
    // str's generic searches and parse cost more than the digits do.
    let b = text.as_bytes();
    let mut d = Digits { buf: [0; 24], len: 0, point: 0 };
    let (mut whole, mut leading, mut after_point, mut i) = (0i32, 0i32, false, 0);
    while i < b.len() {
        match b[i] {
            c @ b'0'..=b'9' => {
                whole += i32::from(!after_point);
                if d.len == 0 && c == b'0' {
                    leading += 1;
                } else if d.len < d.buf.len() {
                    d.buf[d.len] = c;
                    d.len += 1;
                }
            }
            b'.' => after_point = true,
            b'e' | b'E' => break,
            _ => {}
        }
        i += 1;
    }
    let (mut power, mut negative) = (0i32, false);
    for &c in b.get(i + 1..).unwrap_or(&[]) {
        match c {
            b'-' => negative = true,
            b'0'..=b'9' => power = power * 10 + i32::from(c - b'0'),
            _ => {}
        }
    }
    while d.len > 0 && d.buf[d.len - 1] == b'0' {
        d.len -= 1;
    }
    if d.len > 0 {
        d.point = whole - leading + if negative { -power } else { power };
    }
    d
}

/// `{}`, `{:?}` or `{:e}` of 0.DIGITS × 10^point, as core writes them.
#[cfg(any(target_arch = "wasm32", test))]
fn write_shortest(d: &Digits, style: Style, out: &mut dyn std::fmt::Write) -> std::fmt::Result {
    const ZEROS: &str = "0000000000000000000000000000000000000000000000000000000000000000";
    fn zeros(out: &mut dyn std::fmt::Write, mut n: usize) -> std::fmt::Result {
        while n > 0 {
            let k = n.min(ZEROS.len());
            out.write_str(&ZEROS[..k])?;
            n -= k;
        }
        Ok(())
    }
    let digits = std::str::from_utf8(&d.buf[..d.len]).unwrap_or("");
    if digits.is_empty() {
        return out.write_str(match style {
            Style::Debug => "0.0",
            Style::Exp => "0e0",
            _ => "0",
        });
    }
    // Debug writes an exponent below 1e-4 and from 1e16 (core's float_to_general_debug).
    let point = d.point;
    if style == Style::Exp || (style == Style::Debug && !(-3..=16).contains(&point)) {
        out.write_str(&digits[..1])?;
        if digits.len() > 1 {
            out.write_char('.')?;
            out.write_str(&digits[1..])?;
        }
        out.write_char('e')?;
        let e = point - 1;
        if e < 0 {
            out.write_char('-')?;
        }
        // At most 3 digits: |e| <= 324.
        let e = e.unsigned_abs();
        let text = [b'0' + (e / 100) as u8, b'0' + (e / 10 % 10) as u8, b'0' + (e % 10) as u8];
        let skip = if e >= 100 { 0 } else if e >= 10 { 1 } else { 2 };
        return out.write_str(std::str::from_utf8(&text[skip..]).unwrap_or("0"));
    }
    let len = d.len as i32;
    if point <= 0 {
        out.write_str("0.")?;
        zeros(out, (-point) as usize)?;
        out.write_str(digits)
    } else if point >= len {
        out.write_str(digits)?;
        zeros(out, (point - len) as usize)?;
        if style == Style::Debug {
            out.write_str(".0")?;
        }
        Ok(())
    } else {
        out.write_str(&digits[..point as usize])?;
        out.write_char('.')?;
        out.write_str(&digits[point as usize..])
    }
}

/// JavaScript rounds an exact tie away from zero, core to even: where `a`
/// lies exactly halfway at the last of `decimals` decimals and the digit
/// written is odd, the one below is the even neighbour (no carry: it is odd).
#[cfg(any(target_arch = "wasm32", test))]
fn half_even(mut text: String, a: f64, decimals: i32) -> String {
    let odd = text.bytes().last().is_some_and(|d| d.is_ascii_digit() && (d - b'0') % 2 == 1);
    if odd && is_tie(a, decimals) {
        let last = text.pop().unwrap_or('1');
        text.push((last as u8 - 1) as char);
    }
    text
}

/// Whether `a > 0` is exactly (k + 1/2) × 10^-decimals for a whole k: 2a·10^q odd.
/// For q >= 0 that is a·2^(q+1) odd, the 5^q being odd; for q = -r < 0 it is
/// a/2^(r-1) = odd × 5^r, which a 53-bit mantissa allows only while 5^r < 2^53.
/// Every operation is exact: scaling by a power of two, fmod, a division that
/// leaves a whole number.
#[cfg(any(target_arch = "wasm32", test))]
fn is_tie(a: f64, decimals: i32) -> bool {
    if decimals >= 0 {
        let y = a * 2f64.powi(decimals + 1);
        y.is_finite() && y.fract() == 0.0 && y % 2.0 == 1.0
    } else {
        let r = -decimals;
        if r > 22 {
            return false;
        }
        let z = a / 2f64.powi(r - 1);
        let five = 5f64.powi(r);
        z.fract() == 0.0 && z % five == 0.0 && (z / five) % 2.0 == 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::{half_even, is_number, is_tie, shortest_digits, write_shortest, Digits, Style};

    fn written(d: &Digits, style: Style) -> String {
        let mut s = String::new();
        write_shortest(d, style, &mut s).unwrap();
        s
    }

    /// JavaScript's toFixed as its specification reads: the exact decimal
    /// expansion (core writes it in full at 1100 decimals), rounded half up.
    fn to_fixed_half_up(a: f64, n: usize) -> String {
        let exact = format!("{a:.1100}");
        let (whole, fraction) = exact.split_once('.').unwrap();
        let mut digits: Vec<u8> = format!("{whole}{}", &fraction[..n]).into_bytes();
        if fraction.as_bytes()[n] >= b'5' {
            let mut i = digits.len();
            loop {
                if i == 0 {
                    digits.insert(0, b'1');
                    break;
                }
                i -= 1;
                if digits[i] == b'9' {
                    digits[i] = b'0';
                } else {
                    digits[i] += 1;
                    break;
                }
            }
        }
        let mut s = String::from_utf8(digits).unwrap();
        if n > 0 {
            s.insert(s.len() - n, '.');
        }
        s
    }

    fn values() -> Vec<f64> {
        let mut v = vec![0.5, 1.5, 2.5, 0.125, 0.375, 1.005, 9.5, 0.95, 4.35, 1234567890123456.5, 5e-324, 1e20, 0.1, 2.0 / 3.0];
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..400 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            v.push((x >> 40) as f64 / 2f64.powi((x % 9) as i32));
            v.push((x >> 11) as f64 * 2f64.powi((x % 97) as i32 - 80));
        }
        v
    }

    #[test]
    fn ties_are_found_where_the_exact_expansion_ends_in_a_five() {
        for a in values() {
            for n in 0..8usize {
                let exact = format!("{a:.1100}");
                let tail = &exact[exact.find('.').unwrap() + 1 + n..];
                let tie = tail.starts_with('5') && tail[1..].bytes().all(|d| d == b'0');
                assert_eq!(is_tie(a, n as i32), tie, "{a:e} at {n} decimals");
            }
        }
        // Whole numbers cut left of the point: 2a / 10^r odd.
        for a in [5u64, 15, 25, 50, 150, 250, 2500, 7500, 1_500_000, 35, 45, 105, 1250, 3, 8, 1 << 52, 5u64.pow(22) * 3] {
            for r in 1..24u32 {
                let unit = 10u128.pow(r);
                let tie = (2 * a as u128) % unit == 0 && (2 * a as u128 / unit) % 2 == 1;
                assert_eq!(is_tie(a as f64, -(r as i32)), tie, "{a} at 10^{r}");
            }
        }
    }

    #[test]
    fn javascripts_rounding_made_half_even_is_cores() {
        for a in values() {
            for n in 0..8usize {
                assert_eq!(half_even(to_fixed_half_up(a, n), a, n as i32), format!("{a:.n$}"), "{a:e} at {n} decimals");
            }
        }
    }

    #[test]
    fn shortest_digits_in_javascripts_forms_write_as_core() {
        for (text, x) in [("1e+21", 1e21), ("1.5e-7", 1.5e-7), ("0.000001", 1e-6), ("123.45", 123.45), ("5e-324", 5e-324), ("0", 0.0)] {
            let d = shortest_digits(text);
            assert_eq!(written(&d, Style::Plain), format!("{x}"), "{text}");
            assert_eq!(written(&d, Style::Debug), format!("{x:?}"), "{text}");
            assert_eq!(written(&d, Style::Exp), format!("{x:e}"), "{text}");
        }
        for x in values() {
            // Core's own two forms of the shortest digits stand in for JavaScript's.
            for text in [format!("{x}"), format!("{x:e}")] {
                let d = shortest_digits(&text);
                assert_eq!(written(&d, Style::Plain), format!("{x}"), "{text}");
                assert_eq!(written(&d, Style::Debug), format!("{x:?}"), "{text}");
                assert_eq!(written(&d, Style::Exp), format!("{x:e}"), "{text}");
            }
        }
    }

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
