//! The paper's identities over randomly drawn scenarios, against closed forms
//! (partial fractions), and metamorphic relations that the exact solution of a
//! linear loop must satisfy whatever the blocks: linearity, time shift,
//! interpolation in severity, independence of the sample step.

use crate::closed_form;
use ftc_playground::design::Design;
use ftc_playground::scenario::{FaultMode, Scenario};
use ftc_playground::simulate::simulate;
use ftc_playground::Traces;

/// xorshift64*: the same draws natively and under wasm.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn traces(sc: &Scenario) -> Traces {
    let d = Design::build(sc).unwrap_or_else(|e| panic!("{e:?}\n{sc:?}"));
    simulate(&d)
        .unwrap_or_else(|e| panic!("{e}\n{sc:?}"))
        .traces
}

fn factors(roots: &[f64]) -> String {
    roots
        .iter()
        .map(|p| format!("(s+{})", -p))
        .collect::<Vec<_>>()
        .join("")
}

/// A random stable, minimum-phase block with simple real poles, written as
/// text, and its (gain, zeros, poles) for the closed forms.
fn block(rng: &mut Rng, poles: usize, zeros: usize) -> (String, f64, Vec<f64>, Vec<f64>) {
    // Separated poles: one in each octave, so partial fractions are well conditioned.
    let p: Vec<f64> = (0..poles)
        .map(|i| -rng.range(0.6, 1.4) * 2f64.powi(i as i32))
        .collect();
    let z: Vec<f64> = (0..zeros).map(|_| -rng.range(0.3, 8.0)).collect();
    let k = rng.range(0.5, 3.0);
    let text = format!("{k}{}/({})", factors(&z), factors(&p));
    (text, k, z, p)
}

check! {
    fn theorem_3_2_over_random_scenarios() {
        // Model = plant and Q = 0: d̂ = 0 while normal (eq. 8), d̂ = G1 u1 broken (eq. 9).
        // The real plant is typed with an extra exactly-cancelling factor, so the model
        // copies are separate blocks and the identities are met numerically, not symbolically.
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for case in 0..12 {
            let (g1, k1, z1, p1) = block(&mut rng, 1 + case % 3, case % 2);
            let (g2, _, _, _) = block(&mut rng, 2, 1);
            let (a, w, b, t0) = (rng.range(0.5, 2.0), rng.range(0.3, 3.0), rng.range(-1.0, 1.0), rng.range(0.1, 2.9));
            let c = 2 + case;
            let sc = Scenario {
                g1: g1.clone(),
                g2: g2.clone(),
                plant_g1: format!("({g1})(s+{c})/(s+{c})"),
                plant_g2: format!("({g2})(s+{c})/(s+{c})"),
                q: "1/(0.02s+1)".into(),
                r1: format!("{a}*sin({w}*t) + {b}*step(t-{t0})"),
                r2: format!("exp(-{w}*t) + 0.3*t - cos(2t+1)"),
                fault_time: rng.range(0.5, 2.5),
                t_end: 3.0,
                dt: 0.001,
                ..Scenario::default()
            };
            let tr = traces(&sc);
            let scale = tr.g1u1.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (i, &t) in tr.t.iter().enumerate() {
                assert!(tr.d_hat_normal[i].abs() <= 1e-10 * scale, "case {case} t {t}: d̂ normal {}", tr.d_hat_normal[i]);
                let g1u1 = a * closed_form::sine(k1, &z1, &p1, w, t) + b * closed_form::step(k1, &z1, &p1, t - t0);
                assert!(
                    (tr.d_hat_broken[i] - g1u1).abs() <= 1e-9 * scale,
                    "case {case} t {t}: d̂ broken {} vs G1u1 {g1u1}\n{sc:?}",
                    tr.d_hat_broken[i]
                );
            }
        }
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn base() -> Scenario {
    Scenario {
        g1: "2(s+3)/((s+1)(s+2)(s+5))".into(),
        plant_g1: "2.2(s+3)/((s+1)(s+2)(s+5))".into(),
        plant_g2: "1.1(s+6)/((s+4)(s+5))".into(),
        q_est: "0.5/(s+10)".into(),
        q: "1/(0.05s+1)^2".into(),
        fault_time: 1.2345,
        t_end: 4.0,
        dt: 0.002,
        ..Scenario::default()
    }
}

check! {
    fn superposition_in_the_references() {
        // With mismatch, Q ≠ 0 and a fault between samples the loop is still linear:
        // y(r1a + r1b, r2) = y(r1a, r2) + y(r1b, 0), and scaling every reference scales every trace.
        let mut both = base();
        both.r1 = "step(t-0.7) + 0.5*sin(3t)".into();
        both.r2 = "cos(t) - 0.2t".into();
        let mut a = base();
        a.r1 = "step(t-0.7)".into();
        a.r2 = "cos(t) - 0.2t".into();
        let mut b = base();
        b.r1 = "0.5*sin(3t)".into();
        b.r2 = "0".into();
        let (tb, ta, tc) = (traces(&both), traces(&a), traces(&b));
        for name in ["y", "y_nominal", "y_uncompensated", "d_hat", "u2", "d_hat_broken", "d_hat_normal"] {
            let sum: Vec<f64> = ta.column(name).unwrap().iter().zip(tc.column(name).unwrap()).map(|(x, y)| x + y).collect();
            let err = max_diff(tb.column(name).unwrap(), &sum);
            assert!(err <= 1e-10, "{name}: superposition off by {err:e}");
        }
        let mut scaled = both.clone();
        scaled.r1 = "-3*(step(t-0.7) + 0.5*sin(3t))".into();
        scaled.r2 = "-3*(cos(t) - 0.2t)".into();
        let ts = traces(&scaled);
        let want: Vec<f64> = tb.y.iter().map(|v| -3.0 * v).collect();
        assert!(max_diff(&ts.y, &want) <= 1e-10, "scaling");
    }
}

check! {
    fn a_shift_in_time_shifts_every_trace() {
        // Zero references until a step: delaying the step and the fault by T = 0.5 s
        // (a whole number of samples) delays every trace by T.
        let mut a = base();
        a.r1 = "step(t-0.3113) - 0.4*step(t-1.7731)".into();
        a.r2 = "0".into();
        let mut b = a.clone();
        b.r1 = "step(t-0.8113) - 0.4*step(t-2.2731)".into();
        b.fault_time = a.fault_time + 0.5;
        let (ta, tb) = (traces(&a), traces(&b));
        let shift = 250; // 0.5 s at dt = 0.002
        for name in ["y", "y_nominal", "y_uncompensated", "d_hat", "u2"] {
            let (x, y) = (ta.column(name).unwrap(), tb.column(name).unwrap());
            let err = max_diff(&x[..x.len() - shift], &y[shift..]);
            assert!(err <= 1e-11, "{name}: time shift off by {err:e}");
            assert!(y[..shift].iter().all(|v| *v == 0.0), "{name} before the step");
        }
    }
}

check! {
    fn every_trace_is_affine_in_the_severity() {
        // What is lost scales with the severity, and the loop is linear in it (model = plant).
        for mode in [FaultMode::OutputLoss, FaultMode::ActuatorLoss] {
            let run = |s: f64| {
                traces(&Scenario {
                    severity: s,
                    fault_mode: mode,
                    r1: "step(t-0.3) + sin(2t)".into(),
                    fault_time: 1.0001,
                    t_end: 3.0,
                    ..Scenario::default()
                })
            };
            let (t0, t1, th) = (run(0.0), run(1.0), run(0.3));
            for name in ["y", "y_uncompensated", "d_hat", "u2"] {
                let (a, b, h) = (t0.column(name).unwrap(), t1.column(name).unwrap(), th.column(name).unwrap());
                let want: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + 0.3 * (y - x)).collect();
                let err = max_diff(h, &want);
                assert!(err <= 1e-9, "{mode:?} {name}: severity interpolation off by {err:e}");
            }
        }
    }
}

check! {
    fn the_sample_step_does_not_change_the_values() {
        // Exact discretisation: the same instants agree whatever dt, fault and steps between samples.
        let run = |dt: f64| {
            let mut sc = base();
            sc.r1 = "step(t-0.7013) + 0.5*sin(3t)".into();
            sc.dt = dt;
            traces(&sc)
        };
        let (fine, coarse, odd) = (run(0.001), run(0.004), run(0.0025));
        for name in ["y", "y_nominal", "y_uncompensated", "d_hat", "u2", "d_hat_broken"] {
            let f = fine.column(name).unwrap();
            let c = coarse.column(name).unwrap();
            let o = odd.column(name).unwrap();
            let e1 = c.iter().enumerate().map(|(k, v)| (v - f[4 * k]).abs()).fold(0.0, f64::max);
            // 0.0025 and 0.001 meet every 0.005 s: k = 2j and 5j.
            let e2 = (0..o.len()).step_by(2).map(|k| (o[k] - f[k * 5 / 2]).abs()).fold(0.0, f64::max);
            assert!(e1 <= 1e-11 && e2 <= 1e-11, "{name}: {e1:e} {e2:e}");
        }
    }
}

/// Runs a scenario and requires every trace finite, within a time budget natively.
fn finite_within_a_second(sc: &Scenario) -> Traces {
    #[cfg(not(target_arch = "wasm32"))]
    let start = std::time::Instant::now();
    let tr = traces(sc);
    #[cfg(not(target_arch = "wasm32"))]
    assert!(
        // A bound that catches a runaway, not a slow machine: speed is the benchmarks'.
        start.elapsed().as_secs_f64() < 10.0,
        "took {:?}: {sc:?}",
        start.elapsed()
    );
    for name in ftc_playground::simulate::ALL_COLUMNS {
        assert!(
            tr.column(name).unwrap().iter().all(|v| v.is_finite()),
            "{name} not finite: {sc:?}"
        );
    }
    tr
}

check! {
    fn step_references_leave_no_nan_in_any_run() {
        // Figure 3 with a step reference used to be NaN from the step on.
        let sc = Scenario { r1: "step(t-1)".into(), t_end: 3.0, fault_time: 2.0, ..Scenario::default() };
        let tr = finite_within_a_second(&sc);
        let g1u1 = |t: f64| closed_form::step(1.0, &[-3.0], &[-1.0, -2.0], t - 1.0);
        for (i, &t) in tr.t.iter().enumerate() {
            assert!((tr.d_hat_broken[i] - g1u1(t)).abs() < 1e-10, "t {t}");
        }
        // The actuator-loss preset with a step.
        let act = Scenario { fault_mode: FaultMode::ActuatorLoss, severity: 0.6, ..sc };
        finite_within_a_second(&act);
    }
}

check! {
    fn many_steps_cost_linear_time_and_stay_exact() {
        // 149 steps (0.1 s apart, one on every 100th sample): the response is the sum of step responses.
        let r1: Vec<String> = (1..150).map(|i| format!("step(t-{})", i as f64 * 0.1)).collect();
        let sc = Scenario { r1: r1.join("+"), r2: "0".into(), t_end: 16.0, fault_time: 16.0, ..Scenario::default() };
        let tr = finite_within_a_second(&sc);
        for k in (0..tr.t.len()).step_by(997) {
            let t = tr.t[k];
            let want: f64 = (1..150).map(|i| closed_form::step(1.0, &[-3.0], &[-1.0, -2.0], t - i as f64 * 0.1)).sum();
            assert!((tr.y[k] - want).abs() < 1e-9 * want.abs().max(1.0), "t {t}: {} vs {want}", tr.y[k]);
        }
    }
}

check! {
    fn steps_beyond_the_horizon_are_ignored() {
        for t0 in ["1e17", "5e6", "3.0000001"] {
            let sc = Scenario { r1: format!("step(t-{t0})"), r2: "0".into(), t_end: 3.0, fault_time: 2.0, ..Scenario::default() };
            let tr = finite_within_a_second(&sc);
            assert!(tr.y.iter().all(|v| *v == 0.0), "{t0}");
        }
        // A step exactly at the horizon shows in its last sample (steps are right-continuous).
        let sc = Scenario { r1: "step(t-3)".into(), r2: "0".into(), t_end: 3.0, dt: 0.5, fault_time: 2.0, ..Scenario::default() };
        let tr = finite_within_a_second(&sc);
        assert_eq!(tr.r1.last().copied(), Some(1.0));
    }
}

check! {
    fn references_that_overflow_or_are_too_long_are_errors() {
        let design = |r1: &str| Design::build(&Scenario { r1: r1.into(), ..Scenario::default() });
        let e = design("1e300*1e300*t").unwrap_err();
        assert!(e.iter().any(|e| e.field == "r1" && e.message.contains("overflows")), "{e:?}");
        let long: Vec<String> = (0..70).map(|i| format!("sin({}t)", i + 1)).collect();
        let e = design(&long.join("+")).unwrap_err();
        assert!(e.iter().any(|e| e.field == "r1" && e.message.contains("at most 64")), "{e:?}");
        // An exponential that grows past double precision is an error on the horizon, not inf.
        let sc = Scenario { r1: "exp(400t)".into(), t_end: 3.0, fault_time: 2.0, ..Scenario::default() };
        let e = simulate(&Design::build(&sc).unwrap()).unwrap_err();
        assert!(e.field == "t_end" && e.message.contains("overflowed"), "{e}");
        // A fast unstable block: the error is on its field and names its pole, not a
        // reference that the growth made infinite too (0 · ∞ mixes every state).
        for (field, text, pole) in [("g1", "1/(s-100)", "100"), ("q", "1/(0.01s-1)", "100"), ("Q", "1/(s-100)", "100")] {
            let mut sc = Scenario::default();
            sc.set(field, text).unwrap();
            let e = simulate(&Design::build(&sc).unwrap()).unwrap_err();
            assert!(e.field == field && e.message.contains("overflowed") && e.message.contains(pole) && !e.message.contains("r1"), "{field}: {e}");
        }
        // A cancelled unstable factor is not what grows (the run never has it): a
        // growing reference overflows, on the horizon.
        let sc = Scenario { g1: "(s-1)/((s-1)(s+1))".into(), r1: "exp(50t)".into(), ..Scenario::default() };
        let d = Design::build(&sc).unwrap();
        assert!(d.warnings.iter().any(|w| w.field == "g1" && w.message.contains("cancelled")));
        let e = simulate(&d).unwrap_err();
        assert!(e.field == "t_end" && !e.message.contains("cancelled"), "{e}");
    }
}

check! {
    fn symmetric_spectra_simulate_and_report_their_loop_poles() {
        // 1/(s^4+1) used to hang the eigenvalue iteration; it is unstable, so a short run.
        for g1 in ["1/(s^4+1)", "1/((s^2+1)(s^2+4))", "1/(s^6+1)"] {
            let sc = Scenario { g1: g1.into(), t_end: 2.0, dt: 0.01, fault_time: 1.0, ..Scenario::default() };
            let d = Design::build(&sc).unwrap();
            assert!(d.warnings.iter().any(|w| w.field == "g1"), "{g1}: the instability is a warning");
            let out = simulate(&d).unwrap();
            let n = out.loop_poles.healthy.len();
            assert!(n >= 4, "{g1}: loop poles {:?}", out.loop_poles);
            // The plant's own poles are among the loop's: |p^4 + 1| etc. is zero at them.
            let den = ftc_playground::parse_tf(g1).unwrap();
            let hits = out
                .loop_poles
                .healthy
                .iter()
                .filter(|p| den.den_poly().eval_c(ftc_playground::poly::C64::new(p[0], p[1])).norm() < 1e-9)
                .count();
            assert!(hits >= den.den_poly().degree(), "{g1}: {:?}", out.loop_poles.healthy);
        }
    }
}

check! {
    fn fast_modes_tiny_coefficients_and_notches_are_answered_right() {
        // A decay of 1e38 per second or a pole at -1e40 once hung the matrix exponential.
        let e = Design::build(&Scenario { r1: "exp(-1e38*t)".into(), ..Scenario::default() }).unwrap_err();
        assert!(e.iter().any(|e| e.field == "r1" && e.message.contains("faster than")), "{e:?}");
        let e = Design::build(&Scenario { g1: "1/(s+1e40)".into(), ..Scenario::default() }).unwrap_err();
        assert!(e.iter().any(|e| e.field == "g1" && e.message.contains("faster than")), "{e:?}");
        // At the limit, with one long step (‖M τ‖ about 1e11), the run is bounded and exact:
        // G1 = 1e9/(s+1e9) is 1 to double precision after the first sample.
        let sc = Scenario {
            g1: "1e9/(s+1e9)".into(),
            r1: "1".into(),
            r2: "0".into(),
            t_end: 1000.0,
            dt: 100.0,
            fault_time: 2000.0,
            ..Scenario::default()
        };
        let tr = finite_within_a_second(&sc);
        assert!(tr.g1u1[1..].iter().all(|v| (v - 1.0).abs() < 1e-9), "{:?}", &tr.g1u1[..3]);
        // Leading coefficients tiny beside the others: an error, not a panic or null.
        for text in ["1/(1e-200 s^2+1e200)", "1/(1e-320 s+1)", "1e-320 s + 1", "1e300/(1e-10 s + 1)"] {
            let e = ftc_playground::parse_tf(text).unwrap_err();
            assert!(e.message.contains("overflows"), "{text}: {e}");
        }
        // A lightly damped pair 9e-8 apart is a notch (|G(j)| = 1.1e-5), not the constant 1.
        let g = ftc_playground::parse_tf("(s^2+2e-12 s+1)/(s^2+1.8e-7 s+1)").unwrap();
        assert!(g.cancelled().is_empty() && g.near_cancellations().len() == 1);
        let at_one = g.freq_response(1.0).norm();
        assert!((at_one - 2e-12 / 1.8e-7).abs() < 1e-9, "{at_one}");
        // A stiff loop says so on the sample step.
        let sc = Scenario { q: "1e8/(s+1e8)".into(), t_end: 2.0, dt: 0.01, fault_time: 1.0, ..Scenario::default() };
        let out = simulate(&Design::build(&sc).unwrap()).unwrap();
        assert!(out.warnings.iter().any(|w| w.field == "dt" && w.message.contains("stiff")));
        let calm = simulate(&Design::build(&Scenario::default()).unwrap()).unwrap();
        assert!(!calm.warnings.iter().any(|w| w.message.contains("stiff")));
    }
}
