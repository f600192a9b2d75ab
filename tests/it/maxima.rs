//! Maxima over continuous time (issue 22, item 2) against closed forms: the
//! right limit at the fault, and a peak between samples, whatever the sample step.

use crate::closed_form::{Paper, W};
use ftc_playground::design::Design;
use ftc_playground::scenario::Scenario;
use ftc_playground::simulate::simulate;

fn run(sc: &Scenario) -> ftc_playground::Outcome {
    let d = Design::build(sc).unwrap_or_else(|e| panic!("{e:?}"));
    simulate(&d).unwrap_or_else(|e| panic!("{e}"))
}

/// sup |f| over [a, b] found by the test itself: a grid of 20,000 points, then
/// golden-section search on the best cell (f smooth there).
fn sup_of(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 20_000;
    let h = (b - a) / n as f64;
    let best = (0..=n).max_by(|&i, &j| f(a + i as f64 * h).abs().total_cmp(&f(a + j as f64 * h).abs())).unwrap();
    let (mut lo, mut hi) = ((a + (best as f64 - 1.0) * h).max(a), (a + (best as f64 + 1.0) * h).min(b));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(x1).abs() < f(x2).abs() {
            lo = x1;
        } else {
            hi = x2;
        }
    }
    f(0.5 * (lo + hi)).abs().max(f(a).abs()).max(f(b).abs())
}

check! {
    fn the_largest_errors_after_the_fault_do_not_depend_on_the_sample_step() {
        // y jumps at the fault by the lost G1u1(t_f) (FIGURE1.md: y = G2u2 at once),
        // then q brings it back within 0.01 s: the supremum is the right limit,
        // which no sample shows. u2 jumps by q/G2's direct gain (100) times it.
        let lost = Paper::g1u1(10.0);
        let u2_right = (W * 10.0).sin() + 100.0 * lost;
        // Without compensation the error is −G1u1 from the fault on.
        let uncompensated = sup_of(Paper::g1u1, 10.0, 20.0);
        for dt in [0.5, 0.1, 0.01, 0.001] {
            let m = run(&Scenario { dt, ..Scenario::default() }).metrics;
            assert_eq!(m.maxima_note, None);
            let rel = |got: f64, want: f64| (got - want.abs()).abs() / want.abs();
            assert!(rel(m.max_error_compensated, lost) < 5e-14, "dt {dt}: {} vs {lost}", m.max_error_compensated);
            assert!(rel(m.peak_u2, u2_right) < 5e-14, "dt {dt}: {} vs {u2_right}", m.peak_u2);
            assert_eq!(m.peak_u2_time, 10.0);
            assert!(rel(m.max_error_uncompensated, uncompensated) < 2e-13, "dt {dt}: {} vs {uncompensated}", m.max_error_uncompensated);
            // Read off the samples, the same maximum depends on dt (0.0106 at 0.5 s).
            assert!(m.max_error_compensated_sampled < m.max_error_compensated);
            if dt == 0.5 {
                assert!(m.max_error_compensated_sampled < 0.02, "{}", m.max_error_compensated_sampled);
            }
        }
    }
}

check! {
    fn a_peak_between_two_samples_is_found_at_its_height() {
        // G1 = 1/(s+1), r1 a unit step at the fault (t = 2), q = 1/(τs+1), model = plant:
        // e = (q − 1)G1 r1 = −τ/((τs+1)(s+1)) on the step, so e(2 + t) = −τ/(1−τ)(e^{−t} − e^{−t/τ}),
        // whose peak is at t* = τ ln(1/τ)/(1 − τ).
        let tau: f64 = 0.1;
        let t_star = tau * (1.0 / tau).ln() / (1.0 - tau);
        let want = tau / (1.0 - tau) * ((-t_star).exp() - (-t_star / tau).exp());
        for dt in [0.1, 0.05, 0.013] {
            let sc = Scenario {
                g1: "1/(s+1)".into(),
                g2: "1/(s+1)".into(),
                q: "1/(0.1s+1)".into(),
                r1: "step(t-2)".into(),
                r2: "0".into(),
                fault_time: 2.0,
                t_end: 5.0,
                dt,
                ..Scenario::default()
            };
            let m = run(&sc).metrics;
            let got = m.max_error_compensated;
            assert!((got - want).abs() < 5e-15 * want, "dt {dt}: {got} vs {want}");
            assert!(m.max_error_compensated_sampled < want - 1e-6, "dt {dt}: the samples miss the peak");
        }
    }
}

check! {
    fn a_loop_that_switches_says_its_maxima_are_over_the_samples() {
        let m = run(&Scenario { u2_limit: Some(20.0), ..Scenario::default() }).metrics;
        let note = m.maxima_note.expect("a note");
        assert!(note.starts_with("maxima over the samples"), "{note}");
        assert_eq!(m.max_error_compensated, m.max_error_compensated_sampled);
    }
}

check! {
    fn a_peak_among_many_of_nearly_one_height_is_found() {
        // G1 = s/(s² + 2σs + 100) with r1 a unit step and the fault at t = 0: without
        // compensation the error is −G1·(1/s), e(t) = −e^{−σt} sin(ω_d t)/ω_d, whose
        // largest magnitude is the first peak, at tan(ω_d t) = ω_d/σ. At this dt the
        // samples catch later, lower peaks closer to their tops than the first.
        let sigma: f64 = 0.002;
        let wd = (100.0 - sigma * sigma).sqrt();
        let t_star = (wd / sigma).atan() / wd;
        let want = (-sigma * t_star).exp() * (wd * t_star).sin() / wd;
        let sc = Scenario {
            g1: "s/(s^2+0.004s+100)".into(),
            q: "1/(0.1s+1)".into(),
            r1: "1".into(),
            fault_time: 0.0,
            dt: 0.018405,
            ..Scenario::default()
        };
        let m = run(&sc).metrics;
        assert_eq!(m.maxima_note, None);
        let got = m.max_error_uncompensated;
        assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
        assert!(m.max_error_uncompensated_sampled < want * (1.0 - 1e-4));
    }
}

check! {
    fn a_reference_step_between_samples_is_a_right_limit_searched() {
        // u2 = r2 with the plant normal (model = plant: d̂ = 0; the fault after the
        // horizon): a pulse of 100 between two samples, 1 ms long, that no sample sees.
        let sc = Scenario {
            r2: "100*step(t-0.50037)-100*step(t-0.50137)".into(),
            fault_time: 3.0,
            t_end: 2.0,
            dt: 0.002,
            ..Scenario::default()
        };
        let m = run(&sc).metrics;
        assert!((m.peak_u2 - 100.0).abs() < 1e-12, "{}", m.peak_u2);
        assert_eq!(m.peak_u2_time, 0.50037);
        assert_eq!(m.peak_u2_sampled, 0.0);
    }
}

check! {
    fn a_loop_far_faster_than_its_sample_step_keeps_the_right_limit_and_says_the_rest_is_sampled() {
        // q = 1/(1e-5 s + 1) at dt = 0.05: 5,000 time constants a sample. The
        // right limit at the fault is still exact; the search between samples is not whole.
        let m = run(&Scenario { q: "1/(1e-5s+1)".into(), dt: 0.05, ..Scenario::default() }).metrics;
        let lost = Paper::g1u1(10.0).abs();
        assert!((m.max_error_compensated - lost).abs() < 5e-14 * lost, "{}", m.max_error_compensated);
        assert!(m.maxima_note.expect("a note").starts_with("maxima partly over the samples"));
        assert!(m.max_error_compensated.is_finite() && m.peak_u2.is_finite());
    }
}

check! {
    fn a_compensator_whose_direct_gain_amplifies_rounding_is_warned_of() {
        // q/G2 = (s+1)³/(1e-4 s+1)³ has a direct gain of 1e12: its traces at dt = 0.01
        // are off by about 1e3 (y − y_nominal reads 3e4 where the exact error is 0.75).
        let warned = |q: &str| {
            let sc = Scenario { q: q.into(), g2: "1/(s+1)^3".into(), ..Scenario::default() };
            Design::build(&sc).unwrap().warnings.iter().any(|w| w.field == "q" && w.message.contains("direct gain"))
        };
        assert!(warned("1/(1e-4 s+1)^3"));
        // At 1e9 the traces hold (max |y − y_nominal| = |G1u1(10)| at dt 0.01 and 0.001).
        assert!(!warned("1/(1e-3 s+1)^3"));
        assert!(!Design::build(&Scenario::default()).unwrap().warnings.iter().any(|w| w.message.contains("direct gain")));
    }
}
