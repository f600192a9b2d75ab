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
