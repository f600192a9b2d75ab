//! Transfer functions typed as text: normal form, cancellation, analysis and
//! realisation, each against values worked out by hand.

use ftc_playground::analysis::analyze;
use ftc_playground::tf::{parse, tf};
use nalgebra::{DMatrix, DVector};

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-12 * y.abs().max(1.0))
}

#[track_caller]
fn same(text: &str, num: &[f64], den: &[f64]) {
    let g = parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    assert!(
        close(&g.num(), num) && close(&g.den(), den),
        "{text}: got {:?}/{:?}, want {num:?}/{den:?}",
        g.num(),
        g.den()
    );
}

check! {
    fn the_papers_blocks_in_normal_form() {
        same("(s+3)/((s+1)(s+2))", &[1.0, 3.0], &[1.0, 3.0, 2.0]);
        same("G2(s) = (s+6)/((s+4)(s+5))", &[1.0, 6.0], &[1.0, 9.0, 20.0]);
        // q = 1/(0.01s + 1) with a monic denominator: 100/(s + 100)
        same("q(s)=1/(0.01s+1)", &[100.0], &[1.0, 100.0]);
    }
}

check! {
    fn implicit_multiplication_powers_and_constants() {
        same("2s", &[2.0, 0.0], &[1.0]);
        same("3(s+1)", &[3.0, 3.0], &[1.0]);
        same("s(s+1)", &[1.0, 1.0, 0.0], &[1.0]);
        same("(s+1)^2", &[1.0, 2.0, 1.0], &[1.0]);
        same("s^-1", &[1.0], &[1.0, 0.0]);
        same("1/(s+1)^-2", &[1.0, 2.0, 1.0], &[1.0]);
        same("1e-3s + 1", &[1e-3, 1.0], &[1.0]);
        same("2*pi/(s + pi)", &[2.0 * std::f64::consts::PI], &[1.0, std::f64::consts::PI]);
        same("s**2 + 1", &[1.0, 0.0, 1.0], &[1.0]);
        same("−s + 1", &[-1.0, 1.0], &[1.0]); // U+2212, as pasted from a paper
        same("1/s - 1/(s+1)", &[1.0], &[1.0, 1.0, 0.0]);
        same("  4  ", &[4.0], &[1.0]);
        same("2/(4 s + 8)", &[0.5], &[1.0, 2.0]);
    }
}

check! {
    fn common_factors_cancel_and_are_recorded() {
        let g = parse("(s+1)(s+2)/((s+1)(s+3))").expect("parses");
        assert!(close(&g.num(), &[1.0, 2.0]) && close(&g.den(), &[1.0, 3.0]));
        assert_eq!(g.cancelled().len(), 1);
        assert!((g.cancelled()[0].re + 1.0).abs() < 1e-12);
        assert!(g.hidden_unstable().is_empty());
        // A cancelled unstable factor is a hidden unstable mode.
        let h = parse("(s-2)/((s-2)(s+5))").expect("parses");
        assert!(close(&h.num(), &[1.0]) && close(&h.den(), &[1.0, 5.0]));
        assert_eq!(h.hidden_unstable().len(), 1);
        assert!((h.hidden_unstable()[0].re - 2.0).abs() < 1e-12);
        // A complex pair cancels as one quadratic.
        let c = parse("(s^2+2s+5)/((s^2+2s+5)(s+1))").expect("parses");
        assert!(close(&c.num(), &[1.0]) && close(&c.den(), &[1.0, 1.0]), "{c}");
        assert_eq!(c.cancelled().len(), 2);
        // A pair within tolerance cancels and the other factors stay as typed:
        // the pole at -2 (not -1.9999998), the DC gain the unreduced one (1.0000001/2;
        // 5.0000001·3/(5·4·3) = 1.00000002/4).
        same("(s+1.0000001)/((s+1)(s+2))", &[1.0000001], &[1.0, 2.0]);
        same("(s^2+2s+5.0000001)(s+3)/((s^2+2s+5)(s+4)(s+3))", &[5.0000001 / 5.0], &[1.0, 4.0]);
    }
}

check! {
    fn analysis_of_the_papers_g1() {
        let a = analyze(&parse("(s+3)/((s+1)(s+2))").unwrap());
        assert_eq!(a.poles.len(), 2);
        assert!((a.poles[0][0] + 2.0).abs() < 1e-12 && (a.poles[1][0] + 1.0).abs() < 1e-12);
        assert!((a.zeros[0][0] + 3.0).abs() < 1e-12);
        assert_eq!(a.gain, 1.0);
        assert_eq!(a.relative_degree, 1);
        assert!(a.proper && a.strictly_proper && a.stable && a.minimum_phase);
        assert!((a.dc_gain.unwrap() - 1.5).abs() < 1e-15); // 3/2
    }
}

check! {
    fn analysis_flags() {
        let integ = analyze(&parse("1/(s(s+1))").unwrap());
        assert_eq!(integ.dc_gain, None); // a pole at 0: infinite DC gain
        assert!(!integ.stable);
        let nmp = analyze(&parse("(s-1)/((s+2)(s+3))").unwrap());
        assert!(!nmp.minimum_phase && nmp.stable);
        assert!((nmp.dc_gain.unwrap() + 1.0 / 6.0).abs() < 1e-15);
        let bip = analyze(&parse("(2s+1)/(s+3)").unwrap());
        assert!(bip.proper && !bip.strictly_proper);
        assert_eq!(bip.gain, 2.0);
        let imp = analyze(&parse("s^2/(s+1)").unwrap());
        assert!(!imp.proper);
        assert_eq!(imp.relative_degree, -1);
        let osc = analyze(&parse("1/(s^2+4)").unwrap());
        assert!(!osc.stable); // poles on the axis are not in the open left half plane
        assert!((osc.poles[0][1].abs() - 2.0).abs() < 1e-12);
    }
}

check! {
    fn frequency_response_matches_hand_values() {
        // G1(j1) = (3 + j)/((1 + j)(2 + j)) = (3 + j)/(1 + 3j) = (3 + j)(1 − 3j)/10 = (6 − 8j)/10
        let g = parse("(s+3)/((s+1)(s+2))").unwrap();
        let h = g.freq_response(1.0);
        assert!((h.re - 0.6).abs() < 1e-15 && (h.im + 0.8).abs() < 1e-15, "{h}");
    }
}

/// C (sI − A)⁻¹ B + D at a real s, by a linear solve: independent of the
/// canonical-form construction.
fn ss_value(ss: &ftc_playground::ss::Ss, s: f64) -> f64 {
    let n = ss.order();
    if n == 0 {
        return ss.d;
    }
    let m = DMatrix::identity(n, n) * s - &ss.a;
    let x: DVector<f64> = m.lu().solve(&ss.b).expect("s is not a pole");
    ss.c.dot(&x) + ss.d
}

check! {
    fn realisation_reproduces_the_function() {
        for text in ["(s+3)/((s+1)(s+2))", "(2s+1)/(s+3)", "5", "(s^2+0.5s+7)/(s^3+2s^2+3s+4)", "1/(0.01s+1)^3"] {
            let g = parse(text).unwrap();
            let ss = g.to_ss().unwrap();
            assert_eq!(ss.order(), g.den().len() - 1, "{text}: minimal order");
            for s in [0.3, 1.7, 4.2, -0.77] {
                let want = g.num_poly().eval(s) / g.den_poly().eval(s);
                let got = ss_value(&ss, s);
                assert!((got - want).abs() <= 1e-10 * want.abs().max(1.0), "{text} at {s}: {got} vs {want}");
            }
        }
    }
}

check! {
    fn improper_realisation_says_by_how_much() {
        let e = parse("s^3/(s+1)").unwrap().to_ss().unwrap_err();
        assert!(e.is_math());
        assert!(e.message.contains("improper by 2 degrees"), "{}", e.message);
    }
}

check! {
    fn algebra_and_display() {
        let g1 = tf(&[1.0, 3.0], &[1.0, 3.0, 2.0]).unwrap();
        let g2 = tf(&[1.0, 6.0], &[1.0, 9.0, 20.0]).unwrap();
        let sum = g1.add(&g2).unwrap();
        // (s+3)(s+4)(s+5) + (s+6)(s+1)(s+2) = 2s^3 + 21s^2 + 67s + 72
        assert!(close(&sum.num(), &[2.0, 21.0, 67.0, 72.0]), "{:?}", sum.num());
        assert!(close(&sum.den(), &[1.0, 12.0, 49.0, 78.0, 40.0]), "{:?}", sum.den());
        let q = parse("1/(0.01s+1)").unwrap();
        let k = q.div(&g2).unwrap(); // q/G2 = 100 (s+4)(s+5)/((s+100)(s+6))
        assert!(close(&k.num(), &[100.0, 900.0, 2000.0]) && close(&k.den(), &[1.0, 106.0, 600.0]));
        assert_eq!(g1.to_string(), "(s + 3)/(s^2 + 3 s + 2)");
        assert_eq!(g1.sub(&g1).unwrap().to_string(), "0");
        assert_eq!(parse("-2/(s-1)").unwrap().to_string(), "-2/(s - 1)");
    }
}

check! {
    fn coefficient_lists_as_matlab_and_python_control_write_them() {
        let want = (&[1.0, 3.0][..], &[1.0, 3.0, 2.0][..]);
        for text in [
            "tf([1 3],[1 3 2])",
            "tf([1, 3], [1, 3, 2])",
            "ct.tf([1, 3], [1, 3, 2])",
            "control.tf([1,3],[1,3,2])",
            "G1(s) = tf([2 6], [2 6 4])",
            "zpk([-3],[-1 -2],1)",
            "zpk([-3], [-1, -2], 1)",
        ] {
            same(text, want.0, want.1);
        }
        // MATLAB's rule for a sign in a list: `1 -3` is two items, `1 - 3` and `1-3` one.
        same("tf([1 -3], [1])", &[1.0, -3.0], &[1.0]);
        same("tf([1 - 3], [1])", &[-2.0], &[1.0]);
        same("tf([1-3 4], [1])", &[-2.0, 4.0], &[1.0]);
        // A scalar numerator, an empty list of zeros, items that are expressions.
        same("tf(1, [1 1])", &[1.0], &[1.0, 1.0]);
        same("zpk([], [-1 -2], 2)", &[2.0], &[1.0, 3.0, 2.0]);
        // Complex roots in conjugate pairs, as python-control (j) and MATLAB (i, j) write them:
        // (s+1)^2 + 4 = s^2 + 2s + 5; (s+4)((s+1)^2 + 4) = s^3 + 6s^2 + 13s + 20; (s^2 + 1)(s + 2).
        same("zpk([], [-1+2j, -1-2j], 5)", &[5.0], &[1.0, 2.0, 5.0]);
        same("ct.zpk([-3], [-1+2j -1-2j -4], 2)", &[2.0, 6.0], &[1.0, 6.0, 13.0, 20.0]);
        same("zpk([1i, -1i], [-2], 1)", &[1.0, 0.0, 1.0], &[1.0, 2.0]);
        same("zpk([], [-1-2*j, (-2+4j)/2, -3+0j], 1)", &[1.0], &[1.0, 5.0, 11.0, 15.0]);
        same("tf([2*pi 0], [1 (1+1)])", &[2.0 * std::f64::consts::PI, 0.0], &[1.0, 2.0]);
        // Leading zeros, as numpy arrays often carry them.
        same("tf([0 0 5], [1 5])", &[5.0], &[1.0, 5.0]);
        // A tf in a larger expression, and parameters inside its lists.
        same("tf([1], [1 1]) * (s+3)/(s+2)", &[1.0, 3.0], &[1.0, 3.0, 2.0]);
        // Without a blank a product stays one item (`2pi`); a blank separates items.
        same("tf([2pi], [1 1])", &[2.0 * std::f64::consts::PI], &[1.0, 1.0]);
        same("tf([2 pi], [1])", &[2.0, std::f64::consts::PI], &[1.0]);
        // A leading coefficient that underflows in a product: the roots follow the
        // polynomial that remains (one zero, not the factors' two).
        let g = parse("(1e-200s+1)^2/(s+1)").unwrap();
        assert_eq!(g.zeros().len(), g.num().len() - 1);
        // π as papers write it.
        same("π/(s+1)", &[std::f64::consts::PI], &[1.0, 1.0]);
    }
}

check! {
    fn a_product_after_a_division_is_said() {
        use ftc_playground::design::Design;
        use ftc_playground::scenario::Scenario;
        let warned = |g1: &str| {
            let sc = Scenario { g1: g1.into(), ..Scenario::default() };
            Design::build(&sc)
                .unwrap()
                .warnings
                .into_iter()
                .find(|w| w.field == "g1" && w.message.contains("juxtaposition"))
                .map(|w| w.message)
        };
        // 1/(2s+1)(s+3) is (s+3)/(2s+1): parsed as written, and said.
        same("1/(2s+1)(s+3)", &[0.5, 1.5], &[1.0, 0.5]);
        let m = warned("1/(2s+1)(s+3)").expect("a warning");
        assert!(m.contains("write /((2s+1)(s+3))"), "{m}");
        assert!(warned("G1(s) = 3/s(s+1)").is_some_and(|m| m.contains("/(s(s+1))")));
        for fine in ["(s+3)/((s+1)(s+2))", "1/(s+1)*(s+2)", "1/(0.01s+1)", "(s+1)/(s+2) + 1/(s+3)"] {
            assert_eq!(warned(fine), None, "{fine}");
        }
    }
}
