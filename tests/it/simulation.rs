//! The loop of FIGURE1.md against closed forms derived by partial fractions
//! (closed_form.rs), the paper's three figures, the metrics, and the limits.

use crate::closed_form::{self, Paper, W};
use ftc_playground::design::Design;
use ftc_playground::scenario::{FaultMode, Scenario};
use ftc_playground::simulate::{simulate, Mode, Stepper, System};

fn run(sc: &Scenario) -> ftc_playground::Outcome {
    let d = Design::build(sc).unwrap_or_else(|e| panic!("{e:?}"));
    simulate(&d).unwrap_or_else(|e| panic!("{e}"))
}

/// Value of a trace at time t (t must be on the grid).
fn at(tr: &[f64], dt: f64, t: f64) -> f64 {
    tr[(t / dt).round() as usize]
}

check! {
    fn figure_2_and_3_estimator_normal_and_broken() {
        let out = run(&Scenario::default());
        let tr = &out.traces;
        // Figure 2: plant normal throughout, d̂ = 0 at every instant (eq. 8).
        assert!(tr.d_hat_normal.iter().all(|v| v.abs() <= 1e-12));
        // Figure 3: plant broken throughout, d̂ = G1u1 (eq. 9), against the closed form at every sample.
        for (k, &t) in tr.t.iter().enumerate() {
            assert!((tr.d_hat_broken[k] - Paper::g1u1(t)).abs() <= 1e-12, "d̂ broken at {t}");
        }
        // And G1u1 itself is the closed form.
        for t in [0.5, 3.0, 10.0, 17.25] {
            assert!((at(&tr.g1u1, 0.001, t) - Paper::g1u1(t)).abs() < 1e-12, "g1u1 at {t}");
        }
    }
}

check! {
    fn the_literal_diagram_agrees_when_models_are_separate_blocks() {
        // A real plant typed out equal-in-value but as a different expression keeps the
        // model copies as separate blocks: d̂ is then a difference of two states.
        let mut sc = Scenario::default();
        sc.plant_g1 = "(s+3)/(s^2+3s+2) * (s+7)/(s+7.000000001)".into();
        let out = run(&sc);
        assert!(out.traces.d_hat_normal.iter().all(|v| v.abs() <= 1e-7));
    }
}

check! {
    fn figure_4_fault_at_10_against_the_closed_form() {
        let out = run(&Scenario::default());
        let tr = &out.traces;
        for t in [0.25, 5.0, 9.999, 10.0, 10.001, 10.01, 10.5, 12.0, 15.0, 20.0] {
            let want = Paper::y_ftc(t, 10.0);
            let got = at(&tr.y, 0.001, t);
            assert!((got - want).abs() < 1e-12, "y at {t}: {got} vs {want}");
            let nom = at(&tr.y_nominal, 0.001, t);
            assert!((nom - Paper::y_nominal(t)).abs() < 1e-12, "y_nominal at {t}");
            let unc = at(&tr.y_uncompensated, 0.001, t);
            let want_unc = if t <= 10.0 { Paper::y_nominal(t) } else { Paper::g2r2(t) };
            assert!((unc - want_unc).abs() < 1e-12, "y_uncompensated at {t}");
        }
        // The sample at t_f is the left limit: d̂ is still 0 there, G1u1 just after.
        let kf = out.fault_index;
        assert_eq!(kf, 10_000);
        assert_eq!(tr.d_hat[kf], 0.0);
        assert!((tr.d_hat[kf + 1] - Paper::g1u1(10.001)).abs() < 1e-12);
        // Figure 4: after the fault G2u2 carries the whole output, against the closed form.
        for k in (kf + 1..tr.t.len()).step_by(7) {
            assert!((tr.g2u2[k] - Paper::y_ftc(tr.t[k], 10.0)).abs() <= 1e-12, "G2u2 at {}", tr.t[k]);
        }
    }
}

check! {
    fn fault_between_samples_and_an_odd_step() {
        for (dt, tf) in [(0.001, 10.00037), (0.0037, 10.0), (0.0037, 7.123456)] {
            let sc = Scenario { dt, fault_time: tf, t_end: 14.0, ..Scenario::default() };
            let out = run(&sc);
            let tr = &out.traces;
            for k in (0..tr.t.len()).step_by(97).chain([out.fault_index, out.fault_index + 1, tr.t.len() - 1]) {
                let t = tr.t[k];
                let want = Paper::y_ftc(t, tf);
                assert!((tr.y[k] - want).abs() < 1e-12, "dt {dt}, tf {tf}, t {t}: {} vs {want}", tr.y[k]);
            }
            assert!(tr.t[out.fault_index] <= tf && tr.t[out.fault_index + 1] > tf);
        }
    }
}

check! {
    fn steady_state_error_matches_the_prediction() {
        // (q − 1) G1 r1 (FIGURE1.md): A |1 − q(jω)| |G1(jω)|
        let out = run(&Scenario::default());
        let m = &out.metrics;
        let (gr, gi) = closed_form::h_jw(1.0, &[-3.0], &[-1.0, -2.0], W, );
        let q = (1.0 / (1.0 + 1e-4 * W * W), -0.01 * W / (1.0 + 1e-4 * W * W));
        let hand = ((q.0 - 1.0).powi(2) + q.1.powi(2)).sqrt() * (gr * gr + gi * gi).sqrt();
        let predicted = m.predicted_error_amplitude.unwrap();
        assert!((predicted - hand).abs() < 1e-14);
        let measured = m.measured_error_amplitude.unwrap();
        assert!((measured - predicted).abs() <= 1e-6 * predicted, "{measured} vs {predicted}");
        // The compensation helps: far smaller error than without it.
        assert!(m.rms_error_compensated < 0.05 * m.rms_error_uncompensated);
        assert!(m.max_estimate_error <= 1e-12);
        // u2 jumps just after the fault (q/G2 has a direct gain of 100):
        // u2(t_f+) = r2(t_f) + 100·d̂(t_f+) = sin(4π) + 100·G1u1(10).
        assert!(m.peak_u2_sampled > 50.0);
        let want = (0.4 * std::f64::consts::PI * 10.0).sin() + 100.0 * Paper::g1u1(10.0);
        let got = m.u2_after_fault.unwrap();
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        // No sample shows the right limit, the largest |u2| there is: the peak is it, at t_f.
        assert!(m.peak_u2_sampled < got.abs());
        assert_eq!((m.peak_u2, m.peak_u2_time), (got.abs(), 10.0));
        assert!((got + 74.9).abs() < 0.05, "{got}"); // shared/bench's README: about −74.9
    }
}

check! {
    fn a_slow_q_leaves_the_predicted_larger_error() {
        // The q pole at −2 needs a longer horizon to leave the last period in steady state.
        let sc = Scenario { q: "1/(0.5s+1)".into(), t_end: 40.0, ..Scenario::default() };
        let m = run(&sc).metrics;
        let (p, me) = (m.predicted_error_amplitude.unwrap(), m.measured_error_amplitude.unwrap());
        assert!((p - me).abs() <= 1e-6 * p, "{p} vs {me}");
        assert!(p > 0.3);
    }
}

check! {
    fn nonzero_q_gives_one_plus_q_times_g1u1() {
        // Theorem 3.1/3.2: Q = 0.5/(s+10) keeps d̂ = 0 while normal, gives (1+Q)G1u1 when broken.
        // (1+Q)G1 = (s+10.5)(s+3)/((s+10)(s+1)(s+2)).
        let sc = Scenario { q_est: "0.5/(s+10)".into(), ..Scenario::default() };
        let d = Design::build(&sc).unwrap();
        assert!(d.warnings.iter().any(|w| w.field == "Q" && w.message.contains("(1+Q)")));
        let out = simulate(&d).unwrap();
        let tr = &out.traces;
        assert!(tr.d_hat_normal.iter().all(|v| v.abs() <= 1e-12));
        for t in [0.1, 1.0, 4.0, 11.0, 19.5] {
            let want = closed_form::sine(1.0, &[-10.5, -3.0], &[-10.0, -1.0, -2.0], W, t);
            assert!((at(&tr.d_hat_broken, 0.001, t) - want).abs() < 1e-12, "at {t}");
        }
    }
}

check! {
    fn mismatch_in_plant_1_against_the_closed_form() {
        // Real G1 = 2/(s+1), model as the paper. G2 model = plant, so no loop:
        // healthy d̂ = (G1m − G1p) r1 and y = G1p r1 + G2 r2 + q (G1m − G1p) r1.
        let sc = Scenario { plant_g1: "2/(s+1)".into(), ..Scenario::default() };
        let out = run(&sc);
        let tr = &out.traces;
        let s = |k, z: &[f64], p: &[f64], t| closed_form::sine(k, z, p, W, t);
        for t in [0.5, 2.0, 6.0, 9.5] {
            let d = s(1.0, &[-3.0], &[-1.0, -2.0], t) - s(2.0, &[], &[-1.0], t);
            assert!((at(&tr.d_hat_normal, 0.001, t) - d).abs() < 1e-12, "d̂ at {t}");
            let y = s(2.0, &[], &[-1.0], t) + Paper::g2r2(t) + s(100.0, &[-3.0], &[-100.0, -1.0, -2.0], t)
                - s(200.0, &[], &[-100.0, -1.0], t);
            assert!((at(&tr.y_nominal, 0.001, t) - y).abs() < 1e-12, "y_nominal at {t}");
        }
    }
}

check! {
    fn mismatch_in_plant_2_can_destabilise_the_loop() {
        // Loop gain q(1 − G2real/G2model): a real G2 of the wrong sign gives 1 − L = 1 − 2q,
        // a closed-loop pole at s = +100.
        let sc = Scenario { plant_g2: "-(s+6)/((s+4)(s+5))".into(), t_end: 2.0, fault_time: 1.0, ..Scenario::default() };
        let d = Design::build(&sc).unwrap();
        let out = simulate(&d).unwrap();
        assert!(out.warnings.iter().any(|w| w.field == "plant_g2" && w.message.contains("unstable")));
        assert!(out.loop_poles.faulted.iter().any(|p| p[0] > 0.0));
        // A real G2 close to the model keeps it stable and the warning away.
        let ok = Scenario { plant_g2: "1.1(s+6)/((s+4)(s+5))".into(), ..Scenario::default() };
        let out = run(&ok);
        assert!(!out.warnings.iter().any(|w| w.message.contains("unstable")));
    }
}

check! {
    fn a_step_reference_between_samples() {
        // r1 = 0.5 step(t − 3.0004), r2 = 0, no fault in the horizon's first part:
        // y = 0.5 G1 step = 0.5 (1.5 − 2 e^{−τ} + 0.5 e^{−2τ}).
        let sc = Scenario { r1: "0.5*step(t-3.0004)".into(), r2: "0".into(), fault_time: 8.0, t_end: 8.0, ..Scenario::default() };
        let out = run(&sc);
        for k in [0, 2999, 3000, 3001, 3500, 7000, 8000] {
            let t = out.traces.t[k];
            let want = 0.5 * closed_form::step(1.0, &[-3.0], &[-1.0, -2.0], t - 3.0004);
            assert!((out.traces.y[k] - want).abs() < 1e-12, "t {t}: {} vs {want}", out.traces.y[k]);
        }
        // The step is right-continuous on the grid: r1 is 0 before, 0.5 from the first sample after.
        assert_eq!(out.traces.r1[3000], 0.0);
        assert_eq!(out.traces.r1[3001], 0.5);
    }
}

check! {
    fn partial_and_actuator_faults() {
        // 40 % output loss: y − y_nominal = 0.4 (q − 1) G1 r1 in steady state.
        let part = run(&Scenario { severity: 0.4, ..Scenario::default() });
        let (p, m) = (part.metrics.predicted_error_amplitude.unwrap(), part.metrics.measured_error_amplitude.unwrap());
        assert!((p - m).abs() <= 1e-6 * p);
        assert!(part.metrics.max_estimate_error <= 1e-12);
        // Actuator loss: plant 1's output decays by itself; d̂ still tracks what is lost.
        // Plant 1's free decay (pole at −1) must be gone from the last period: a longer horizon.
        let act = run(&Scenario { fault_mode: FaultMode::ActuatorLoss, t_end: 40.0, ..Scenario::default() });
        assert!(act.metrics.max_estimate_error <= 1e-10);
        let (p, m) = (act.metrics.predicted_error_amplitude.unwrap(), act.metrics.measured_error_amplitude.unwrap());
        assert!((p - m).abs() <= 1e-6 * p, "{p} vs {m}");
        // Lost output for actuator loss: G1 driven by r1 minus its free decay from
        // t_f, which is G1's zero-state response to r1 = Im e^{jωt} switched on at
        // t_f: Im(e^{jω t_f} [G1(jω) e^{jωτ} + Σ r_i e^{p_i τ}/(p_i − jω)]), τ = t − t_f,
        // with G1's residues 2 at −1 and −1 at −2.
        type C = nalgebra::Complex<f64>;
        let jw = C::new(0.0, W);
        let g1 = (jw + 3.0) / ((jw + 1.0) * (jw + 2.0));
        let lost = |t: f64| {
            let tau = t - 10.0;
            let modes: C = [(2.0, -1.0), (-1.0, -2.0)]
                .iter()
                .map(|&(r, p): &(f64, f64)| C::new(r * (p * tau).exp(), 0.0) / (C::new(p, 0.0) - jw))
                .sum();
            ((C::new(0.0, W * 10.0)).exp() * (g1 * (jw * tau).exp() + modes)).im
        };
        let tr = &act.traces;
        for k in [10_001, 10_500, 12_000, 20_000, 40_000] {
            let t = tr.t[k];
            assert!((tr.lost[k] - lost(t)).abs() <= 1e-12, "lost at {t}: {} vs {}", tr.lost[k], lost(t));
        }
        assert_eq!(tr.lost[10_000], 0.0, "nothing is lost at t_f itself");
    }
}

check! {
    fn the_stepper_injects_a_fault_now() {
        let d = Design::build(&Scenario::default()).unwrap();
        let sys = System::new(&d).unwrap();
        let mut st = Stepper::new(&sys, Mode::HEALTHY);
        st.advance_to(6.5);
        st.set_mode(Mode::FAULTED);
        st.advance_to(7.25);
        let y = st.value(sys.wires.y);
        assert!((y - Paper::y_ftc(7.25, 6.5)).abs() < 1e-12, "{y}");
    }
}

check! {
    fn limits_are_errors_with_their_field() {
        let cases = [
            (Scenario { dt: 1e-9, ..Scenario::default() }, "dt", "at most 5000000"),
            (Scenario { dt: 0.0, ..Scenario::default() }, "dt", "positive"),
            (Scenario { dt: -1.0, ..Scenario::default() }, "dt", "positive"),
            (Scenario { t_end: 0.0, ..Scenario::default() }, "t_end", "positive"),
            (Scenario { t_end: f64::NAN, ..Scenario::default() }, "t_end", "positive"),
            (Scenario { fault_time: -1.0, ..Scenario::default() }, "fault_time", "0 or more"),
            (Scenario { severity: 1.5, ..Scenario::default() }, "severity", "[0, 1]"),
        ];
        for (sc, field, phrase) in cases {
            let errs = Design::build(&sc).unwrap_err();
            assert!(errs.iter().any(|e| e.field == field && e.message.contains(phrase)), "{field}: {errs:?}");
        }
    }
}

check! {
    fn design_errors_and_warnings() {
        // q = 1 makes q/G2 improper by G2's relative degree.
        let errs = Design::build(&Scenario { q: "1".into(), ..Scenario::default() }).unwrap_err();
        let e = errs.iter().find(|e| e.field == "q").expect("an error on q");
        assert!(e.is_design() && e.message.contains("relative degree at least 1") && e.message.ends_with("try q = 1/(0.01*s+1)"), "{e}");
        // A relative-degree-2 G2 needs q of degree 2.
        let errs = Design::build(&Scenario { g2: "1/((s+4)(s+5))".into(), ..Scenario::default() }).unwrap_err();
        assert!(errs.iter().any(|e| e.field == "q" && e.message.contains("at least 2") && e.message.ends_with("1/(0.01*s+1)^2")), "{errs:?}");
        // Every broken field is reported at once.
        let errs = Design::build(&Scenario { g1: "1/(s+".into(), r2: "sin(".into(), ..Scenario::default() }).unwrap_err();
        assert!(errs.iter().any(|e| e.field == "g1") && errs.iter().any(|e| e.field == "r2"));
        // A non-minimum-phase G2 warns: q/G2 is unstable.
        let d = Design::build(&Scenario { g2: "(s-6)/((s+4)(s+5))".into(), ..Scenario::default() }).unwrap();
        assert!(d.warnings.iter().any(|w| w.field == "g2" && w.message.contains("minimum phase")));
        // An unstable G1 warns.
        let d = Design::build(&Scenario { g1: "1/(s-1)".into(), t_end: 5.0, fault_time: 2.0, ..Scenario::default() }).unwrap();
        assert!(d.warnings.iter().any(|w| w.field == "g1" && w.message.contains("unstable")));
        // A loop with gain exactly 1 through D terms is ill-posed: G2 = 1, real G2 = 0, q = 1.
        let sc = Scenario { g2: "1".into(), plant_g2: "0".into(), q: "1".into(), ..Scenario::default() };
        let d = Design::build(&sc).unwrap();
        let e = simulate(&d).unwrap_err();
        assert!(e.is_design() && e.message.contains("ill-posed") && e.field == "plant_g2", "{e}");
        // Q = −1 silences the estimator: a warning, not an error.
        let d = Design::build(&Scenario { q_est: "-1".into(), ..Scenario::default() }).unwrap();
        assert!(d.warnings.iter().any(|w| w.field == "Q" && w.message.contains("identically zero")));
    }
}

check! {
    fn fault_at_the_ends_of_the_horizon() {
        let at0 = run(&Scenario { fault_time: 0.0, ..Scenario::default() });
        assert_eq!(at0.fault_index, 0);
        assert!((at0.traces.y[5000] - Paper::y_ftc(5.0, 0.0)).abs() < 1e-12);
        let at_end = run(&Scenario { fault_time: 20.0, ..Scenario::default() });
        for k in (0..at_end.traces.t.len()).step_by(13) {
            let t = at_end.traces.t[k];
            assert!((at_end.traces.y[k] - Paper::y_nominal(t)).abs() < 1e-12, "y at {t}");
        }
    }
}

check! {
    fn a_high_order_g1_against_the_closed_form() {
        // Eight spread poles: the companion realisation is badly scaled; the
        // simulation must still match the residue sum.
        let poles = [-0.5, -1.0, -2.0, -4.0, -8.0, -16.0, -32.0, -64.0];
        let g1 = "1000/((s+0.5)(s+1)(s+2)(s+4)(s+8)(s+16)(s+32)(s+64))";
        let sc = Scenario { g1: g1.into(), t_end: 12.0, fault_time: 6.0, ..Scenario::default() };
        let out = run(&sc);
        let k = 1000.0 / (0.5f64 * 1.0 * 2.0 * 4.0 * 8.0 * 16.0 * 32.0 * 64.0) * (0.5 * 1.0 * 2.0 * 4.0 * 8.0 * 16.0 * 32.0 * 64.0);
        let (hr, hi) = closed_form::h_jw(k, &[], &poles, W);
        let amplitude = (hr * hr + hi * hi).sqrt();
        for t in [0.3, 1.0, 3.7, 6.0, 9.9, 12.0] {
            let want = closed_form::sine(k, &[], &poles, W, t);
            let got = at(&out.traces.g1u1, 0.001, t);
            assert!((got - want).abs() < 1e-10 * amplitude, "t {t}: {got} vs {want} (amplitude {amplitude:e})");
        }
    }
}

check! {
    fn a_parse_error_does_not_hide_a_design_error_elsewhere() {
        // G1 does not parse and q/G2 is improper: both are reported in one pass.
        let sc = Scenario { g1: "(s+3)/((s+1)(s+2)".into(), q: "1".into(), ..Scenario::default() };
        let errs = Design::build(&sc).unwrap_err();
        assert!(errs.iter().any(|e| e.field == "g1" && e.is_syntax()), "{errs:?}");
        assert!(errs.iter().any(|e| e.field == "q" && e.is_design()), "{errs:?}");
    }
}

check! {
    fn a_fault_after_the_horizon_leaves_the_plant_normal() {
        // Shortening the horizon below the fault time is no error: nothing breaks in view.
        let sc = Scenario { t_end: 3.0, fault_time: 10.0, ..Scenario::default() };
        let d = Design::build(&sc).expect("a valid scenario");
        assert!(d.warnings.iter().any(|w| w.field == "fault_time" && w.message.contains("after the horizon")));
        let out = simulate(&d).expect("simulates");
        for (k, &t) in out.traces.t.iter().enumerate().step_by(11) {
            assert!((out.traces.y[k] - Paper::y_nominal(t)).abs() < 1e-12, "y at {t}");
        }
        assert!(out.traces.d_hat.iter().all(|v| *v == 0.0));
        assert_eq!(out.metrics.u2_after_fault, None);
    }
}

check! {
    fn every_sample_of_short_and_odd_stretches() {
        // The stepping goes by blocks of samples: stretches between events of every
        // length from 1 to 19 samples, each followed by another, must agree with the
        // closed forms at every sample (a block's tail, and the state it hands on).
        let dt = 0.01;
        for len in 1..=19usize {
            // The fault after `len` samples (between samples), the horizon 2 blocks and a bit later.
            let tf = (len as f64 - 0.5) * dt;
            let sc = Scenario { dt, fault_time: tf, t_end: tf + 0.2 + len as f64 * dt, ..Scenario::default() };
            let out = run(&sc);
            let tr = &out.traces;
            assert_eq!(out.fault_index + 1, len, "fault index");
            for k in 0..tr.t.len() {
                let t = tr.t[k];
                let (y, nominal, broken) = (Paper::y_ftc(t, tf), Paper::y_nominal(t), Paper::g1u1(t));
                assert!((tr.y[k] - y).abs() < 1e-12, "len {len}, t {t}: y {} vs {y}", tr.y[k]);
                assert!((tr.y_nominal[k] - nominal).abs() < 1e-12, "len {len}, t {t}: y_nominal");
                assert!((tr.d_hat_broken[k] - broken).abs() < 1e-12, "len {len}, t {t}: d̂ broken");
            }
        }
    }
}

check! {
    fn a_prediction_that_does_not_apply_says_why() {
        // Unstable G1: y and y_nominal grow, the difference has no steady state.
        let m = run(&Scenario { g1: "1/(s-1)".into(), ..Scenario::default() }).metrics;
        assert_eq!(m.predicted_error_amplitude, None);
        let why = m.prediction_note.unwrap();
        assert!(why.contains("G1 has a pole at 1 "), "{why}");
        // A pole at −0.005 decays with τ = 200 s: not settled 10 s after the fault.
        let m = run(&Scenario { g1: "1/(s+0.005)".into(), ..Scenario::default() }).metrics;
        assert_eq!(m.predicted_error_amplitude, None);
        let why = m.prediction_note.unwrap();
        assert!(why.contains("not settled") && why.contains("extend t_end"), "{why}");
        // The paper's example has settled: the prediction stands.
        let m = run(&Scenario::default()).metrics;
        assert!(m.predicted_error_amplitude.is_some() && m.prediction_note.is_none(), "{:?}", m.prediction_note);
        // q = 1 with a G2 of relative degree 1 recovers exactly: an error at rounding
        // level has settled (it is no error), the prediction of 0 stands.
        let m = run(&Scenario { q: "1".into(), g2: "(s+6)/(s+4)".into(), ..Scenario::default() }).metrics;
        assert!(m.prediction_note.is_none(), "{:?}", m.prediction_note);
        assert!(m.predicted_error_amplitude.unwrap() < 1e-12);
        // Not a sinusoid: the reason names r1.
        let m = run(&Scenario { r1: "step(t)".into(), ..Scenario::default() }).metrics;
        assert!(m.prediction_note.unwrap().contains("r1"));
    }
}

check! {
    fn a_sample_step_past_the_fastest_time_constant_is_said() {
        // The loop's fastest pole is q's, at −100 (τ = 10 ms).
        let long = run(&Scenario { dt: 0.5, ..Scenario::default() });
        let w = long.warnings.iter().find(|w| w.message.contains("fastest time constant")).expect("a dt warning");
        assert_eq!(w.field, "dt");
        assert!(w.message.contains("0.01 s") && w.message.contains("try dt = 0.001 s"), "{}", w.message);
        let fine = run(&Scenario::default());
        assert!(fine.warnings.iter().all(|w| !w.message.contains("fastest time constant")));
    }
}

check! {
    fn every_sample_of_the_papers_example_against_the_closed_form() {
        // Issue 22, item 16: the README's accuracy (1e-13 to 1e-14) asserted at
        // every one of the 20,001 samples, not only in the bench.
        let out = run(&Scenario::default());
        let tr = &out.traces;
        let peak = tr.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut ey, mut en, mut eg, mut ed) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (k, &t) in tr.t.iter().enumerate() {
            ey = ey.max((tr.y[k] - Paper::y_ftc(t, 10.0)).abs());
            en = en.max((tr.y_nominal[k] - Paper::y_nominal(t)).abs());
            eg = eg.max((tr.g1u1[k] - Paper::g1u1(t)).abs());
            let lost = if t > 10.0 { Paper::g1u1(t) } else { 0.0 };
            ed = ed.max((tr.d_hat[k] - lost).abs());
        }
        eprintln!("max errors over the samples: y {ey:e}, y_nominal {en:e}, g1u1 {eg:e}, d_hat {ed:e} (peak |y| {peak})");
        for (what, e) in [("y", ey), ("y_nominal", en), ("g1u1", eg), ("d_hat", ed)] {
            assert!(e <= 1e-12 * peak, "{what}: {e:e} > 1e-12 × {peak}");
        }
    }
}

check! {
    fn a_preview_samples_the_exact_solution_at_its_coarser_step() {
        // The page's preview of the paper's example at 800 pixel columns: every
        // k-th sample, each on the closed form (partial fractions, Paper).
        let sc = Scenario::default();
        let d = Design::build(&sc).unwrap();
        let out = ftc_playground::simulate::simulate_preview(&d, 800).expect("the paper's example has a preview");
        let k = out.stride;
        assert!(k >= 2 && (sc.samples() - 1) / k >= 2 * 800, "k = {k}");
        let tr = &out.traces;
        assert_eq!(tr.y.len(), (sc.t_end / (sc.dt * k as f64)).floor() as usize + 1);
        for (j, (&y, &yn)) in tr.y.iter().zip(&tr.y_nominal).enumerate() {
            let t = j as f64 * k as f64 * sc.dt;
            assert!((yn - Paper::y_nominal(t)).abs() < 1e-9, "y_nominal at {t}");
            let want = if t <= sc.fault_time { Paper::y_nominal(t) } else { Paper::y_ftc(t, sc.fault_time) };
            assert!((y - want).abs() < 1e-9, "y at {t}: {y} against {want}");
        }
        // Nothing to save: two columns a sample already.
        assert!(ftc_playground::simulate::simulate_preview(&d, 10_000).is_none());
        // A loop that decides between samples has no preview.
        for (field, value) in [("u2_limit", "5"), ("noise_rms", "0.01"), ("detect_threshold", "0.1"), ("fault_when", "y > 0.9")] {
            let mut sc = Scenario::default();
            sc.set(field, value).unwrap();
            let d = Design::build(&sc).unwrap();
            assert!(ftc_playground::simulate::simulate_preview(&d, 800).is_none(), "{field}");
            // For that reason, not another: the full run works, and live mode,
            // which asks the same question, refuses the loop.
            assert!(simulate(&d).is_ok(), "{field}");
            let live = ftc_playground::simulate::Live::new(&d, 5.0).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(live.contains("live mode runs the linear loop"), "{field}: {live}");
        }
    }
}
