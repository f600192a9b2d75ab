//! Reference signals: the closed form of each, its generator, and the errors.

use ftc_playground::signal::parse;

check! {
    fn forms_and_values() {
        let pi = std::f64::consts::PI;
        let cases: &[(&str, &dyn Fn(f64) -> f64)] = &[
            ("sin(0.4*pi*t)", &|t| (0.4 * pi * t).sin()),
            ("r1(t) = 0.5*step(t-3) + cos(2t)", &|t| 0.5 * ((t >= 3.0) as u8 as f64) + (2.0 * t).cos()),
            ("2 - t/4", &|t| 2.0 - t / 4.0),
            ("3exp(-0.5t) + sin(t + pi/3)", &|t| 3.0 * (-0.5 * t).exp() + (t + pi / 3.0).sin()),
            ("step(2t - 4)", &|t| (t >= 2.0) as u8 as f64),
            ("step(4 - 2t)", &|t| 1.0 - (t >= 2.0) as u8 as f64),
            ("1", &|_| 1.0),
            ("-(sin(t) - cos(t))/2", &|t| -(t.sin() - t.cos()) / 2.0),
        ];
        for (text, f) in cases {
            let s = parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            for t in [0.0, 0.7, 1.999, 2.0, 3.0, 5.5, 12.25] {
                assert!((s.eval(t) - f(t)).abs() < 1e-13, "{text} at {t}: {} vs {}", s.eval(t), f(t));
            }
        }
    }
}

check! {
    fn generators_produce_the_signal() {
        // z(t) = e^{A t} z0 by the matrix exponential, then c·z, against the closed form.
        for text in ["sin(0.4*pi*t)", "0.5 + 2t - cos(3t + 1)", "exp(-2t) - 4exp(0.1t)"] {
            let s = parse(text).unwrap();
            let g = s.generator();
            for t in [0.0, 0.5, 3.3, 9.0] {
                let z = (&g.a * t).exp() * &g.z0;
                let v = g.c.dot(&z);
                assert!((v - s.eval(t)).abs() < 1e-12 * s.eval(t).abs().max(1.0), "{text} at {t}");
            }
        }
        assert_eq!(parse("step(t-2) + step(t-5)").unwrap().generator().jumps.len(), 2);
    }
}

check! {
    fn bad_references() {
        let cases = [
            ("sin(t)*cos(t)", "product of two time functions"),
            ("t^2", "powers of t"),
            ("sin(t^2)", "powers of t"),
            ("sin(exp(t))", "w*t + c"),
            ("log(t)", "unknown function"),
            ("sin(s)", "function of time t"),
            ("1/t", "only division by a number"),
            ("sin(", "never closed"),
            ("", "empty"),
            ("2/0", "division by zero"),
        ];
        for (text, phrase) in cases {
            let e = parse(text).err().unwrap_or_else(|| panic!("{text} was accepted"));
            assert!(e.message.contains(phrase), "{text}: {}", e.message);
            assert!(e.span.is_some(), "{text}");
        }
    }
}
