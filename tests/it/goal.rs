//! Lesson goals: the grammar's errors mark the part at fault, and a goal's
//! verdict follows closed forms of the quantities it names (not the code's own
//! numbers): the steady error A·|1 − q(jω)|·|G1(jω)| (eq. 35), q/G2's
//! high-frequency gain 1/τ, the largest |Q(jω)| of 2/(s+1) on a grid from 0.1 rad/s.

use ftc_playground::design::Design;
use ftc_playground::goal::Goal;
use ftc_playground::scenario::Scenario;
use ftc_playground::simulate::simulate;

fn run(sets: &[(&str, &str)], goal: &str) -> ftc_playground::goal::GoalStatus {
    let mut sc = Scenario::default();
    for (k, v) in sets {
        sc.set(k, v).unwrap();
    }
    let d = Design::build(&sc).unwrap();
    let out = simulate(&d).unwrap().with_frequency(&d);
    Goal::parse(goal).unwrap().check(&out, &d)
}

/// A·|1 − q(jω)|·|G1(jω)| for the paper's G1, r1 = sin(0.4πt) and q = 1/(τs+1)^n.
fn steady_error(tau: f64, n: i32) -> f64 {
    let w = 0.4 * std::f64::consts::PI;
    let c = |re: f64, im: f64| (re, im);
    let mul = |a: (f64, f64), b: (f64, f64)| c(a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: (f64, f64), b: (f64, f64)| {
        let d = b.0 * b.0 + b.1 * b.1;
        c((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let mut q = c(1.0, 0.0);
    for _ in 0..n {
        q = div(q, c(1.0, tau * w));
    }
    let one_minus_q = c(1.0 - q.0, -q.1);
    let g1 = div(c(3.0, w), mul(c(1.0, w), c(2.0, w)));
    let v = mul(one_minus_q, g1);
    (v.0 * v.0 + v.1 * v.1).sqrt()
}

check! {
    fn goal_errors_mark_the_part_at_fault() {
        for (text, part, says) in [
            ("max_eror < 0.05", "max_eror", "unknown quantity"),
            ("max_error < 0.05 and peak_u2 <= x", "x", "not a finite number"),
            ("max_error = 0.05", "max_error = 0.05", "compares nothing"),
            ("max_error < 0.05 and", "", "empty comparison"),
            ("peak_u2 < 1e999", "1e999", "not a finite number"),
        ] {
            let e = Goal::parse(text).unwrap_err();
            assert_eq!(e.field, "goal");
            assert!(e.message.contains(says), "{text}: {}", e.message);
            if !part.is_empty() {
                let (a, b) = e.span.unwrap();
                assert_eq!(&text[a..b], part, "{text}");
            }
        }
        // `and` inside a name is not a separator; `&&` is one.
        assert!(Goal::parse("max_error < 1 && peak_u2 < 2").is_ok());
        assert!(Goal::parse("randomness < 1").unwrap_err().message.contains("'randomness'"));
    }
}

check! {
    fn goals_follow_closed_forms() {
        // Exercise 3: the paper's q jumps u2 to about 68; 1/(0.02s+1)^2 meets both bounds.
        let goal = "steady_error < 0.05 and peak_u2 <= 20";
        let paper = run(&[], goal);
        assert!(!paper.met && paper.clauses[0].met && !paper.clauses[1].met);
        let e = paper.clauses[0].value.unwrap();
        assert!((e / steady_error(0.01, 1) - 1.0).abs() < 1e-6, "{e}");
        let fixed = run(&[("q", "1/(0.02s+1)^2")], goal);
        assert!(fixed.met, "{fixed:?}");
        assert!((fixed.clauses[0].value.unwrap() / steady_error(0.02, 2) - 1.0).abs() < 1e-6);
        // Exercise 4: |q/G2(j∞)| = 1/τ for a first-order q, 0 for a second-order one.
        let hf = run(&[("q", "1/(0.2s+1)")], "compensator_hf_gain < 10");
        assert!((hf.clauses[0].value.unwrap() - 5.0).abs() < 1e-12 && hf.met);
        let hf = run(&[("q", "1/(0.05s+1)")], "compensator_hf_gain < 10");
        assert!((hf.clauses[0].value.unwrap() - 20.0).abs() < 1e-12 && !hf.met);
        // Exercises 1 and 2: Q ≠ 0 keeps Figure 2 at zero but not Figure 3's equality.
        let q = run(&[("Q", "2/(s+1)")], "Q_peak > 0.01 and max_d_hat_normal < 1e-9 and max_estimate_error < 1e-9");
        assert!(q.clauses[0].met && q.clauses[1].met && !q.clauses[2].met);
        assert!((q.clauses[0].value.unwrap() - 2.0 / 1.01f64.sqrt()).abs() < 1e-9);
        // A quantity the run does not measure is not met (no noise here).
        let n = run(&[], "noise_rms_u2 < 1");
        assert!(!n.met && n.clauses[0].value.is_none());
    }
}

check! {
    fn an_invalid_design_meets_no_goal() {
        // Theorem 3.1's goal (d̂ reads zero while the plant is normal) holds trivially
        // for an estimator that is identically zero, or one with an unstable Q.
        let goal = "max_d_hat_normal < 1e-9";
        assert!(run(&[], goal).met);
        for (q, why) in [("-1", "identically zero"), ("1/(s-1)", "Q is unstable")] {
            let g = run(&[("Q", q)], goal);
            assert!(g.clauses.iter().all(|c| c.met), "Q = {q}: the clause itself holds");
            assert!(!g.met, "Q = {q} met the goal");
            assert!(g.invalid.iter().any(|w| w.contains(why)), "Q = {q}: {:?}", g.invalid);
        }
        // The real plant counts too: an unstable real G1 makes the loop's signals grow.
        let g = run(&[("plant_g1", "(s+3)/((s+1)(s-0.01))")], "max_error < 10");
        assert!(!g.met && g.invalid.iter().any(|w| w.contains("real G1")), "{:?}", g.invalid);
        let g = run(&[("g2", "(s-6)/((s+4)(s+5))")], goal);
        assert!(!g.met && g.invalid.iter().any(|w| w.contains("minimum phase")), "{:?}", g.invalid);
    }
}
