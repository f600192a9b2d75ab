//! Inputs that must fail with a clear message at the right place. None may panic.

use ftc_playground::error::ErrorKind;
use ftc_playground::tf::parse;

/// (input, kind, the span the message points at, a phrase the message contains)
const TABLE: &[(&str, ErrorKind, (usize, usize), &str)] = &[
    ("", ErrorKind::Syntax, (0, 0), "empty"),
    ("   ", ErrorKind::Syntax, (0, 3), "empty"),
    ("1/(s+1", ErrorKind::Syntax, (2, 3), "never closed"),
    ("((s+1)", ErrorKind::Syntax, (0, 1), "never closed"),
    ("s+1)", ErrorKind::Syntax, (3, 4), "no matching '('"),
    ("x+1", ErrorKind::Syntax, (0, 1), "only s and pi are known"),
    ("1/(t+1)", ErrorKind::Syntax, (3, 4), "written in s"),
    ("s2+1", ErrorKind::Syntax, (0, 2), "s^2"),
    ("exp(-0.1s)/(s+1)", ErrorKind::Unsupported, (0, 10), "delay"),
    (
        "sin(s)",
        ErrorKind::Unsupported,
        (0, 6),
        "ratio of polynomials",
    ),
    ("1/0", ErrorKind::Math, (2, 3), "division by zero"),
    ("1/(s-s)", ErrorKind::Math, (2, 7), "division by zero"),
    (
        "s^0.5",
        ErrorKind::Unsupported,
        (2, 5),
        "not a whole number",
    ),
    ("s^s", ErrorKind::Unsupported, (2, 3), "not depend on s"),
    ("s^", ErrorKind::Syntax, (1, 2), "exponent"),
    ("s^1000", ErrorKind::Limit, (2, 6), "too large"),
    ("1 +", ErrorKind::Syntax, (2, 3), "ends too early"),
    ("* s", ErrorKind::Syntax, (0, 1), "not an operator"),
    ("s + * 2", ErrorKind::Syntax, (4, 5), "not an operator"),
    ("()", ErrorKind::Syntax, (0, 2), "empty parentheses"),
    ("1.2.3", ErrorKind::Syntax, (0, 5), "not a number"),
    ("1e999", ErrorKind::Syntax, (0, 5), "too large"),
    (
        "s @ 2",
        ErrorKind::Syntax,
        (2, 3),
        "not part of an expression",
    ),
    (
        "s; 1",
        ErrorKind::Syntax,
        (1, 2),
        "not part of an expression",
    ),
    ("1,5", ErrorKind::Syntax, (1, 2), "comma"),
    ("tf([1 3] [1 3 2])", ErrorKind::Syntax, (9, 10), "apart by commas"),
    ("tf([1 3], [])", ErrorKind::Syntax, (10, 12), "denominator is empty"),
    ("tf([1], [1 1], [2])", ErrorKind::Syntax, (13, 14), "two arguments"),
    ("zpk([-3], [-1 -2])", ErrorKind::Syntax, (17, 18), "apart by commas"),
    ("zpk([], [-1+2j], 5)", ErrorKind::Unsupported, (9, 14), "no conjugate -1-2j"),
    ("zpk([], [-1+2j, -1+2j], 5)", ErrorKind::Unsupported, (9, 14), "no conjugate -1-2j"),
    ("zpk([], [-a+2j, -a-2j], 5)", ErrorKind::Unsupported, (9, 14), "(s+a)^2+b^2"),
    ("zpk([], [1/(0j), -1], 5)", ErrorKind::Unsupported, (9, 15), "numbers, pi and j only"),
    ("zpk([], [(-1+2j)^0.5], 5)", ErrorKind::Unsupported, (9, 20), "numbers, pi and j only"),
    ("tf([1j], [1 1])", ErrorKind::Syntax, (5, 6), "zpk's roots"),
    ("zpk([], [1e200j, -1e200j], 1)", ErrorKind::Math, (9, 24), "overflows double precision"),
    ("zpk([], [1e308+1e308j, 1e308-1e308j], 1)", ErrorKind::Math, (9, 35), "overflows double precision"),
    ("tf([1 3, [1 2])", ErrorKind::Syntax, (3, 4), "never closed"),
    ("e^(-0.5s)", ErrorKind::Unsupported, (0, 9), "Padé"),
    ("tf([1,,3],[1 1])", ErrorKind::Syntax, (5, 7), "two commas"),
    ("(s+1]", ErrorKind::Syntax, (4, 5), "close it with ')'"),
    ("(s+1)/(s, 2)", ErrorKind::Syntax, (8, 9), "comma"),
    (
        "(s+1)/(s+2))",
        ErrorKind::Syntax,
        (11, 12),
        "no matching '('",
    ),
    ("s(", ErrorKind::Syntax, (1, 2), "never closed"),
    (
        "foo(s)",
        ErrorKind::Unsupported,
        (0, 6),
        "ratio of polynomials",
    ),
    ("j*s", ErrorKind::Syntax, (0, 1), "complex"),
    ("0^-1", ErrorKind::Math, (0, 1), "division by zero"),
    (
        "G1(s) = 1/(s+",
        ErrorKind::Syntax,
        (12, 13),
        "ends too early",
    ),
    ("G1(s) = ", ErrorKind::Syntax, (7, 8), "empty"),
    (
        "s^(1/2)",
        ErrorKind::Unsupported,
        (2, 7),
        "not a whole number",
    ),
    ("(s+1)^41", ErrorKind::Limit, (6, 8), "too large"),
    ("(s+1)^20 (s+2)^21", ErrorKind::Limit, (0, 17), "degree"),
    ("1e308 s^2 * 1e308", ErrorKind::Math, (0, 17), "overflowed"),
];

check! {
    fn every_bad_input_has_a_clear_message_at_its_place() {
        assert!(TABLE.len() >= 30);
        for &(text, kind, span, phrase) in TABLE {
            let e = match parse(text) {
                Ok(g) => panic!("{text:?} was accepted as {g}"),
                Err(e) => e,
            };
            assert_eq!(e.kind, kind, "{text:?}: {e}");
            assert_eq!(e.span, Some(span), "{text:?}: {e}");
            assert!(e.message.contains(phrase), "{text:?}: message {:?} lacks {phrase:?}", e.message);
            assert!(e.marked(text).is_some());
        }
    }
}

check! {
    fn deep_nesting_and_long_text_are_errors_not_crashes() {
        let deep = format!("{}s{}", "(".repeat(5000), ")".repeat(5000));
        assert!(parse(&deep).unwrap_err().is_limit());
        let minus = format!("{}s", "-".repeat(3000));
        assert!(parse(&minus).is_err());
        let long = "s+".repeat(3000) + "1";
        assert!(parse(&long).unwrap_err().is_limit());
    }
}

check! {
    fn arbitrary_bytes_never_panic() {
        // A small deterministic fuzz: every string over this alphabet up to length 4,
        // plus pseudo-random longer ones.
        let alphabet: Vec<char> = "s1.+-*/^()e πx ".chars().collect();
        // (accepted, refused): the fuzz must reach both, or it tests one path only.
        let mut count = (0usize, 0usize);
        let mut buf = String::new();
        fn rec(buf: &mut String, alphabet: &[char], depth: usize, count: &mut (usize, usize)) {
            match parse(buf) {
                Ok(_) => count.0 += 1,
                Err(e) => {
                    count.1 += 1;
                    // A refusal is an error value that marks its place in the text.
                    assert!(e.span.is_none_or(|(a, b)| a <= b && b <= buf.len()), "{buf:?}: {e:?}");
                }
            }
            let _ = ftc_playground::signal::parse(buf);
            if depth == 0 {
                return;
            }
            for &c in alphabet {
                buf.push(c);
                rec(buf, alphabet, depth - 1, count);
                buf.pop();
            }
        }
        rec(&mut buf, &alphabet, 3, &mut count);
        let mut x: u64 = 0x9e3779b97f4a7c15;
        for _ in 0..2000 {
            let mut s = String::new();
            for _ in 0..(x % 24) {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                s.push(alphabet[(x % alphabet.len() as u64) as usize]);
            }
            let _ = parse(&s);
            let _ = ftc_playground::signal::parse(&s);
        }
        // "1", "s+1", "(s)", "πs" parse; "+", "s^", "()" do not.
        assert!(count.0 > 100 && count.1 > 100, "accepted {}, refused {}", count.0, count.1);
    }
}

check! {
    fn errors_in_multibyte_text_mark_their_place_without_panic() {
        // Every string up to length 3 over characters of one to four bytes.
        let alphabet: Vec<char> = "s1(+^é✓😀−\t".chars().collect();
        let mut texts = vec![String::new()];
        for _ in 0..3 {
            let longer: Vec<String> = texts
                .iter()
                .flat_map(|t| alphabet.iter().map(move |&c| format!("{t}{c}")))
                .collect();
            texts.extend(longer);
            texts.dedup();
        }
        let mut marked = 0;
        for text in &texts {
            for e in [parse(text).err(), ftc_playground::signal::parse(text).err()]
                .into_iter()
                .flatten()
            {
                if let Some(m) = e.marked(text) {
                    let (line, carets) = m.split_once('\n').expect("two lines");
                    assert_eq!(line.chars().count(), text.chars().count(), "{text:?}");
                    assert!(carets.trim_start().starts_with('^'), "{text:?}: {m}");
                    marked += 1;
                }
            }
        }
        assert!(marked > 500, "{marked}");
    }
}

check! {
    fn the_page_budget_counts_past_usize_on_every_target() {
        // 10^12 + 1 samples: past a wasm32 usize, where a saturating cast plus
        // one wrapped to 0 and let the page's budget pass.
        let mut sc = ftc_playground::scenario::Scenario::default();
        sc.t_end = 1e9;
        let e = sc.check_page_budget().unwrap_err();
        assert_eq!(e.field, "dt");
        assert!(e.message.starts_with("1000000000001 samples requested; the page simulates at most 500000"), "{}", e.message);
        // The step it suggests fits the budget.
        assert!(e.message.contains("at least 2100 s"), "{}", e.message);
        sc.dt = 2100.0;
        assert!(sc.check_page_budget().is_ok());
        assert_eq!(sc.samples(), 476_191);
    }
}

check! {
    fn a_step_past_the_horizon_is_an_error_and_a_fault_after_the_last_sample_a_warning() {
        use ftc_playground::scenario::Scenario;
        // dt longer than the horizon: the sample at t = 0 alone, no figure after the fault.
        let sc = Scenario { t_end: 20.0, dt: 30.0, ..Scenario::default() };
        let e = sc.check_numbers();
        assert!(e.iter().any(|e| e.field == "dt" && e.message.contains("longer than the horizon") && e.message.contains("try 0.02 s")), "{e:?}");
        // One step exactly: samples at 0 and t_end, a run.
        let sc = Scenario { t_end: 20.0, dt: 20.0, ..Scenario::default() };
        assert!(sc.check_numbers().is_empty());
        assert_eq!(sc.samples(), 2);
        // A fault after the last sample (18 s, the step 9 s) within the horizon: the
        // metrics after it hold no sample, and a warning on the step says so.
        let sc = Scenario { dt: 9.0, fault_time: 19.0, ..Scenario::default() };
        let out = ftc_playground::simulate::simulate(&ftc_playground::design::Design::build(&sc).unwrap()).unwrap();
        assert_eq!(out.traces.t.last().copied(), Some(18.0));
        assert!(out.warnings.iter().any(|w| w.field == "dt" && w.message.starts_with("no sample follows the fault")), "{:?}", out.warnings);
        // The same with an actuator limit (a hybrid run, which stops at the last sample).
        let sc = Scenario { dt: 9.0, fault_time: 19.0, u2_limit: Some(50.0), ..Scenario::default() };
        let out = ftc_playground::simulate::simulate(&ftc_playground::design::Design::build(&sc).unwrap()).unwrap();
        assert!(out.warnings.iter().any(|w| w.field == "dt" && w.message.starts_with("no sample follows the fault")), "{:?}", out.warnings);
        // A sample after the fault: no such warning.
        let sc = Scenario { dt: 9.0, fault_time: 17.0, ..Scenario::default() };
        let out = ftc_playground::simulate::simulate(&ftc_playground::design::Design::build(&sc).unwrap()).unwrap();
        assert!(!out.warnings.iter().any(|w| w.message.starts_with("no sample follows")), "{:?}", out.warnings);
        // r1 = sin(0.4πt) (period 5 s) every 10 s is 0 at every sample: a warning on
        // the step; every 1 ms (5000 samples a period), none.
        let run = |sc: &Scenario| ftc_playground::simulate::simulate(&ftc_playground::design::Design::build(sc).unwrap()).unwrap();
        let out = run(&Scenario { t_end: 1e4, dt: 10.0, ..Scenario::default() });
        assert!(out.traces.r1.iter().all(|v| v.abs() < 1e-9), "aliased to zero");
        assert!(out.warnings.iter().any(|w| w.field == "dt" && w.message.contains("period 5 s gets 0.5 samples a period")), "{:?}", out.warnings);
        assert!(!run(&Scenario::default()).warnings.iter().any(|w| w.message.contains("alias")));
        // The longest step that keeps the fastest sinusoid of the references (ω = 7)
        // sampled 4 times a period, which a preview's step keeps to: π/2 over ω.
        let d = |r1: &str, r2: &str| ftc_playground::design::Design::build(&Scenario { r1: r1.into(), r2: r2.into(), ..Scenario::default() }).unwrap();
        assert_eq!(d("sin(3t) + 2cos(5t)", "0.5*sin(7t+1)").alias_free_step(), std::f64::consts::FRAC_PI_2 / 7.0);
        assert_eq!(d("step(t-1)", "0*sin(9t)").alias_free_step(), f64::INFINITY);
    }
}

check! {
    fn numbers_near_double_precisions_end_are_errors_that_say_so() {
        use ftc_playground::{simulate, Design, Scenario};
        let run = |sets: &[(&str, &str)]| {
            let mut sc = Scenario::default();
            for (k, v) in sets {
                sc.set(k, v).unwrap();
            }
            simulate(&Design::build(&sc).unwrap())
        };
        // A drift of 1e300 keeps every sample finite, but not the RMS of the error.
        let e = run(&[("fault_mode", "drift"), ("fault_value", "1e300")]).unwrap_err();
        assert!(e.message.contains("double precision"), "{e}");
        // A gain of 1e300 in a stable loop overflows at once: not blamed on instability alone.
        let e = run(&[("g1", "1e300/(s+1)^2")]).unwrap_err();
        assert!(e.message.contains("near double precision's end"), "{e}");
        // 'or' is not a joiner: the message says what is.
        let e = ftc_playground::condition::Condition::parse("t > 5 or y > 1").unwrap_err();
        assert!(e.message.contains("only 'and'"), "{e}");
        // A count of samples past 1e15 is written with an exponent.
        let mut sc = Scenario::default();
        sc.set("dt", "1e-300").unwrap();
        let e = sc.check_page_budget().unwrap_err();
        assert!(e.message.starts_with("2e301 samples requested"), "{e}");
        // Three digits of a huge count, and a count past double precision said as such.
        let budget = |k: &str, v: &str| {
            let mut sc = Scenario::default();
            sc.set(k, v).unwrap();
            sc.check_page_budget().unwrap_err().message
        };
        let m = budget("t_end", "1e300");
        assert!(m.starts_with("1e303 samples requested"), "{m}");
        let m = budget("dt", "5e-324");
        assert!(m.starts_with("more than 1e308 samples requested"), "{m}");
    }
}

check! {
    fn the_sample_step_advice_keeps_to_the_page_budget() {
        use ftc_playground::{simulate, Design, Scenario};
        let mut sc = Scenario::default();
        sc.set("g1", "1/(1e-6s+1)").unwrap();
        let out = simulate(&Design::build(&sc).unwrap()).unwrap();
        let w = out.warnings.iter().find(|w| w.field == "dt" && w.message.contains("try dt")).expect("a dt warning");
        assert!(w.message.contains("with a horizon of at most"), "{}", w.message);
    }
}

check! {
    fn no_steady_state_is_predicted_through_an_unstable_compensator() {
        use ftc_playground::{simulate, Design, Scenario};
        let mut sc = Scenario::default();
        sc.set("g2", "(1-s)/((s+4)(s+5))").unwrap();
        let out = simulate(&Design::build(&sc).unwrap()).unwrap();
        assert_eq!(out.metrics.predicted_error_amplitude, None);
        let note = out.metrics.prediction_note.clone().unwrap_or_default();
        assert!(note.contains("q/G2 is unstable"), "{note}");
    }
}

check! {
    fn a_complex_number_says_how_to_write_a_conjugate_pair() {
        use ftc_playground::{Design, Scenario};
        let mut sc = Scenario::default();
        sc.set("g1", "5/((s+1+2j)(s+1-2j))").unwrap();
        let errs = Design::build(&sc).unwrap_err();
        let m = &errs.iter().find(|e| e.field == "g1").expect("an error on g1").message;
        assert!(m.contains("(s+1)^2+4"), "{m}");
        // j is reserved: no advice to define it as a parameter.
        assert!(!m.contains("define one in the parameters"), "{m}");
    }
}

check! {
    fn a_fault_at_the_horizon_and_a_repair_after_it_are_said() {
        use ftc_playground::{Design, Scenario};
        let warned = |sets: &[(&str, &str)], field: &str| {
            let mut sc = Scenario::default();
            for (k, v) in sets {
                sc.set(k, v).unwrap();
            }
            Design::build(&sc).unwrap().warnings.iter().any(|w| w.field == field)
        };
        assert!(warned(&[("fault_time", "20")], "fault_time"));
        assert!(!warned(&[("fault_time", "19.999")], "fault_time"));
        assert!(warned(&[("repair_time", "30")], "repair_time"));
        assert!(!warned(&[("repair_time", "15")], "repair_time"));
    }
}
