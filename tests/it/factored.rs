//! The factored form the pole-zero maps write: it parses back to the roots
//! and gain it was written from (exactly for short decimals, to the five
//! significant digits it keeps otherwise).

use ftc_playground::factored::{factored, short};
use ftc_playground::poly::C64;
use ftc_playground::tf;

fn c(re: f64, im: f64) -> C64 {
    C64::new(re, im)
}

fn same_roots(mut a: Vec<C64>, mut b: Vec<C64>, tol: f64) {
    let key = |z: &C64| (z.re * 1e6).round() as i64 * 1_000_000_000 + (z.im * 1e3).round() as i64;
    a.sort_by_key(key);
    b.sort_by_key(key);
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).norm() <= tol * y.norm().max(1.0), "{a:?} vs {b:?}");
    }
}

check! {
    fn factored_text_parses_back_to_its_roots_and_gain() {
        assert_eq!(factored(1.0, &[c(-3.0, 0.0)], &[c(-1.0, 0.0), c(-2.0, 0.0)]), "(s+3)/((s+1)(s+2))");
        assert_eq!(factored(2.5, &[], &[c(-1.0, 2.0), c(-1.0, -2.0)]), "2.5/((s+1)^2+4)");
        assert_eq!(factored(-1.0, &[c(0.0, 0.0)], &[c(-1.0, 0.0), c(-1.0, 0.0), c(4.0, 0.0)]), "-(s)/((s-4)(s+1)^2)");
        assert_eq!(factored(1.0, &[c(0.0, 1.0), c(0.0, -1.0)], &[c(-0.5, 0.0)]), "(s^2+1)/(s+0.5)");
        assert_eq!(factored(3.0, &[], &[]), "3");
        for (k, zeros, poles) in [
            (1.0, vec![c(-3.0, 0.0)], vec![c(-1.0, 0.0), c(-2.0, 0.0)]),
            (0.37, vec![c(1.25, 0.0)], vec![c(-0.3, 4.1), c(-0.3, -4.1), c(-7.0, 0.0)]),
            (-12.0, vec![c(-0.001, 0.5), c(-0.001, -0.5)], vec![c(-2.0, 0.0), c(-2.0, 0.0), c(-2.0, 0.0)]),
            (1.0 / 3.0, vec![], vec![c(-1.0 / 7.0, 0.0), c(-123.456789, 0.0)]),
            // A pair close to the axis stays a pair.
            (1.0, vec![], vec![c(-1.0, 0.002), c(-1.0, -0.002), c(-5.0, 0.02), c(-5.0, -0.02)]),
        ] {
            let text = factored(k, &zeros, &poles);
            let g = tf::parse(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert!((g.gain() - k).abs() <= 1e-4 * k.abs(), "{text}: gain {}", g.gain());
            same_roots(g.zeros(), zeros.clone(), 1e-4);
            same_roots(g.poles(), poles.clone(), 1e-4);
        }
        for (x, s) in [(3.0, "3"), (0.001234, "0.001234"), (-2.5, "-2.5"), (123456.0, "123456"), (1.0 / 3.0, "0.33333")] {
            assert_eq!(short(x), s);
        }
    }
}
