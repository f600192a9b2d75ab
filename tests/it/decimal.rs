//! `decimal::parse_f64`: under wasm it is JavaScript's `parseFloat` behind our
//! check of Rust's grammar, and is held here to the standard library's parser
//! (which the test binary keeps) bit for bit; natively it is that parser, and
//! the literals below hold it to rustc's reading of the same digits.

use ftc_playground::decimal::parse_f64;

fn same(s: &str) {
    let ours = parse_f64(s);
    let std = s.parse::<f64>().map_err(|_| ());
    match (ours, std) {
        (Ok(a), Ok(b)) => assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{s}: {a:e} against {b:e}"),
        (a, b) => assert_eq!(a.is_ok(), b.is_ok(), "{s}: accepted by one parser only"),
    }
}

check! {
    fn hard_cases_round_as_rustc_reads_them() {
        let cases: [(&str, f64); 12] = [
            ("0.1", 0.1),
            ("2.2250738585072011e-308", 2.2250738585072011e-308),
            ("2.2250738585072012e-308", 2.2250738585072012e-308),
            ("4.9e-324", 4.9e-324),
            ("2.4703282292062328e-324", 5e-324),
            ("1.7976931348623157e308", 1.7976931348623157e308),
            ("9007199254740993", 9007199254740993.0),
            ("0.30000000000000001665334536937734810635447502136230468750", 0.30000000000000001665334536937734810635447502136230468750),
            ("123456789012345678901234567890", 123456789012345678901234567890.0),
            ("1.00000000000000011102230246251565404236316680908203125", 1.00000000000000011102230246251565404236316680908203125),
            ("-0", -0.0),
            (".5e1", 5.0),
        ];
        for (s, v) in cases {
            assert_eq!(parse_f64(s).map(f64::to_bits), Ok(v.to_bits()), "{s}");
            same(s);
        }
        assert_eq!(parse_f64("1e400"), Ok(f64::INFINITY));
        assert_eq!(parse_f64("-inf"), Ok(f64::NEG_INFINITY));
        assert!(parse_f64("NaN").is_ok_and(f64::is_nan));
    }
}

check! {
    fn the_same_texts_are_refused_and_the_same_values_read() {
        for s in ["", ".", "+", "-", "e5", "1e", "1e+", "1.5.2", " 1", "1 ", "1,5", "0x10", "1_0", "--1", ".e1",
            "Infinity", "infinity", "+INF", "nan", "-nan", "in", "1e5.0", "1.", "+.5", "00012", "1E-0"] {
            same(s);
        }
        // Random digit strings: up to 25 digits, a point anywhere, an exponent near the ends of the range.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = |n: u64| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 33) % n
        };
        for _ in 0..3000 {
            let len = 1 + next(25) as usize;
            let mut s: String = (0..len).map(|_| char::from(b'0' + next(10) as u8)).collect();
            if next(2) == 0 {
                s.insert(next(len as u64 + 1) as usize, '.');
            }
            if next(3) > 0 {
                s.push_str(&format!("e{}", next(660) as i64 - 340));
            }
            if next(4) == 0 {
                s.insert(0, '-');
            }
            same(&s);
        }
    }
}

/// Each of `decimal`'s writers against `format!` of the same f64, byte for byte:
/// under wasm ryu's digits and JavaScript's toFixed and toExponential against
/// core's float formatting, natively the padding, the sign and -0.0 around core's.
fn writes_as_core(x: f64) {
    use ftc_playground::decimal::{debug, exp, exp_fixed, fixed, num};
    shortest_as_core(num(x).to_string(), format!("{x}"), x);
    shortest_as_core(debug(x).to_string(), format!("{x:?}"), x);
    shortest_as_core(exp(x).to_string(), format!("{x:e}"), x);
    for n in [0, 1, 2, 3, 4, 5, 8, 16] {
        assert_eq!(fixed(x, n).to_string(), format!("{x:.n$}"), "{{:.{n}}} of {x:e}");
        assert_eq!(exp_fixed(x, n).to_string(), format!("{x:.n$e}"), "{{:.{n}e}} of {x:e}");
    }
    assert_eq!(format!("{:>12}|{:<9}|{:+}|{:^7}", fixed(x, 2), fixed(x, 3), exp_fixed(x, 1), exp_fixed(x, 0)), format!("{x:>12.2}|{x:<9.3}|{x:+.1e}|{x:^7.0e}"), "padding of {x:e}");
    // Zeros for `0`; a precision in the format rounds as it does for an f64.
    assert_eq!(format!("{:08}|{:+09}|{:.2}|{:.3}|{:.1}", fixed(x, 1), exp_fixed(x, 2), num(x), debug(x), exp(x)), format!("{x:08.1}|{x:+09.2e}|{x:.2}|{x:.3?}|{x:.1e}"), "flags of {x:e}");
}

/// The shortest digits are core's, except where `x` lies exactly halfway
/// between two shortest texts: ryu then takes the even last digit, and
/// core's Grisu may take the other (165793407361858.125 is ...858.12 in one,
/// ...858.13 in the other). Both read back as `x`, with as many digits.
fn shortest_as_core(ours: String, core: String, x: f64) {
    if ours == core || x.is_nan() {
        assert_eq!(ours, core, "{x:e}");
        return;
    }
    let back = |s: &str| s.parse::<f64>().map(f64::to_bits);
    assert_eq!(back(&ours), Ok(x.to_bits()), "{ours} (core: {core}) does not read back as {x:e}");
    assert_eq!(back(&core), Ok(x.to_bits()), "{core}");
    let digits = |s: &str| s.split('e').next().unwrap().bytes().filter(u8::is_ascii_digit).collect::<Vec<u8>>();
    let (a, b) = (digits(&ours), digits(&core));
    let trim = |d: &[u8]| d.iter().skip_while(|&&c| c == b'0').copied().collect::<Vec<u8>>();
    let (a, b) = (trim(&a), trim(&b));
    assert_eq!(a.len(), b.len(), "{ours} against core's {core}");
    assert!(a[..a.len() - 1] == b[..b.len() - 1] && a[a.len() - 1].abs_diff(b[b.len() - 1]) == 1, "{ours} against core's {core}");
    assert_eq!((a[a.len() - 1] - b'0') % 2, 0, "{ours}: ryu takes the even one of two equally near");
    // Exactly halfway: x's exact expansion ends in a 5 just past the last digit both write.
    let exact = format!("{x:.1100e}");
    let mantissa = exact.split('e').next().unwrap().trim_end_matches('0');
    assert!(mantissa.ends_with('5') && mantissa.len() == a.len() + 2, "{ours} against core's {core}, and {x:e} is no tie: {mantissa}");
}

check! {
    fn numbers_are_written_as_core_writes_them() {
        let edges = [
            0.0, -0.0, 1.0, -1.0, 0.1, 0.5, 1.5, 2.5, -2.5, 0.25, 0.125, 0.375, 1.005, 9.5, 99.5, 0.95, 1e-4, 9.9e-5, 1e-5, 1e15,
            1e16, 9999999999999998.0, 1e21, 1e22, 1.5e21, 123456789012345680000.0, 1234567890123456.5, 2.5e-7, 1e-7, 5e-324,
            2.2250738585072014e-308, f64::MAX, f64::MIN_POSITIVE, 0.1 + 0.2, 1.0 / 3.0, 2.0 / 3.0, 1e300, 4.35, 0.015, 1e23,
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 12345.678, 5e-5, 0.00015, 8.5, 0.0625, 1.25e-3, 6.02214076e23,
        ];
        for x in edges {
            writes_as_core(x);
        }
        // Random bit patterns, and dyadic values: the exact ties of every precision.
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for _ in 0..1500 {
            let bits = next();
            let x = f64::from_bits(bits);
            if x.is_finite() {
                writes_as_core(x);
            }
            let k = (next() % 4000) as f64 - 2000.0;
            writes_as_core(k / 2f64.powi((next() % 12) as i32));
            writes_as_core(((next() % 2001) as f64 - 1000.0) * 10f64.powi((next() % 40) as i32 - 20));
        }
    }
}
