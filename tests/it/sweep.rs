//! Named parameters and sweeps. A parameter is checked against the same
//! expression with its value typed in; a sweep point against the single run
//! of its scenario, to the bit, metric by metric (each metric alone, so the
//! runs it declares it needs are the runs it reads); the Monte Carlo summary
//! against the closed form of the false-alarm probability: with model = plant
//! and Q = 0, d̂ = −noise before the fault, so a threshold H with no dwell
//! raises an alarm on N held values with probability 1 − (1 − erfc(H/(σ√2)))^N.

use ftc_playground::design::Design;
use ftc_playground::goal::QUANTITIES;
use ftc_playground::param::Params;
use ftc_playground::scenario::Scenario;
use ftc_playground::simulate::simulate;
use ftc_playground::sweep::{Axis, Cache, Summary, Sweep};
use ftc_playground::{signal, tf};

fn scenario(sets: &[(&str, &str)]) -> Scenario {
    let mut sc = Scenario::default();
    for (k, v) in sets {
        sc.set(k, v).unwrap();
    }
    sc
}

fn axes(sc: &Scenario, specs: &[&str]) -> Vec<Axis> {
    specs.iter().map(|s| Axis::parse(s, sc).unwrap()).collect()
}

check! {
    fn a_parameter_is_its_value_typed_in() {
        let p = Params::parse("k=1.2, tau=0.0125; w = 3").unwrap();
        let mut used = Vec::new();
        for (with, typed) in [
            ("k*(s+3)/((s+1)(s+2))", "1.2*(s+3)/((s+1)(s+2))"),
            ("k(s+3)/((s+1)(s+2))", "1.2(s+3)/((s+1)(s+2))"),
            ("1/(tau s+1)", "1/(0.0125 s+1)"),
            ("1/(tau*s+1)^2", "1/(0.0125*s+1)^2"),
        ] {
            assert_eq!(tf::parse_with(with, &p, &mut used).unwrap(), tf::parse(typed).unwrap(), "{with}");
        }
        assert_eq!(used, ["k", "tau"]);
        let s = signal::parse_with("sin(w*t) + k*step(t-tau)", &p, &mut used).unwrap();
        assert_eq!(s, signal::parse("sin(3*t) + 1.2*step(t-0.0125)").unwrap());
        assert_eq!(used, ["k", "tau", "w"]);
    }
}

check! {
    fn parameter_errors_name_the_field_and_mark_the_name() {
        let mut sc = scenario(&[("params", "k=1.2"), ("plant_g1", "kk*(s+3)/((s+1)(s+2))")]);
        let e = Design::build(&sc).unwrap_err().remove(0);
        assert_eq!((e.field.as_str(), e.span), ("plant_g1", Some((0, 2))));
        assert!(e.message.contains("the parameters defined are k"), "{}", e.message);
        sc.params = "k=1.2, s=3".into();
        let e = Design::build(&sc).unwrap_err().remove(0);
        assert_eq!((e.field.as_str(), e.span), ("params", Some((6, 10))));
        assert!(e.message.contains("reserved"), "{}", e.message);
        for (bad, at) in [("k", (0, 1)), ("k=abc", (0, 5)), ("2k=1", (0, 4)), ("k=1, k=2", (4, 8)), ("k=inf", (0, 5))] {
            let e = Params::parse(bad).unwrap_err();
            assert_eq!(e.span, Some(at), "{bad}: {}", e.message);
        }
        // Defined, used nowhere: a warning on params, and the run goes on.
        let d = Design::build(&scenario(&[("params", "k=1, unused=2"), ("q", "k/(0.01s+1)")])).unwrap();
        let w: Vec<_> = d.warnings.iter().filter(|w| w.field == "params").collect();
        assert_eq!(w.len(), 1);
        assert!(w[0].message.starts_with("unused is defined"), "{}", w[0].message);
    }
}

check! {
    fn params_round_trip_through_json_and_links() {
        let sc = scenario(&[("params", "k=1.2, tau=0.01"), ("q", "1/(tau s+1)")]);
        let json = sc.to_json();
        assert!(json.contains("\"params\": {"), "{json}");
        assert_eq!(Scenario::from_json(&json).unwrap().params, "k=1.2, tau=0.01");
        let back = Scenario::from_json(r#"{"params": "k=2"}"#).unwrap();
        assert_eq!(back.params, "k=2");
        let link = sc.to_fragment();
        assert_eq!(Scenario::from_fragment(&link).unwrap(), sc);
    }
}

/// Every metric, asked for alone, equals the single run's value to the bit.
fn each_metric_equals_the_single_run(base: Scenario, specs: &[&str]) {
    let ax = axes(&base, specs);
    for (qi, q) in QUANTITIES.iter().enumerate() {
        let s = Sweep::new(base.clone(), ax.clone(), &[q.name.to_string()], None).unwrap();
        let mut cache = Cache::default();
        for i in 0..s.points() {
            let row = s.run_point(i, &mut cache);
            let sc = s.scenario(i).unwrap();
            let single = Design::build(&sc)
                .map_err(|mut e| e.remove(0))
                .and_then(|d| {
                    let o = simulate(&d)?;
                    let o = if q.frequency { o.with_frequency(&d) } else { o };
                    Ok(QUANTITIES[qi].read(&o, &d))
                });
            match single {
                Ok(v) => {
                    assert!(row.error.is_none(), "{} at {i}: {:?}", q.name, row.error);
                    assert_eq!(row.values[0].map(f64::to_bits), v.map(f64::to_bits), "{} at point {i}", q.name);
                }
                Err(e) => assert_eq!(row.error.as_ref(), Some(&e), "{} at point {i}", q.name),
            }
        }
    }
}

check! {
    fn a_sweep_point_is_the_single_run_bit_for_bit() {
        // Model mismatch × q's time constant (the design changes at every point).
        let base = scenario(&[
            ("params", "k=1, tau=0.01"),
            ("plant_g1", "k*(s+3)/((s+1)(s+2))"),
            ("q", "1/(tau*s+1)"),
            ("t_end", "6"),
            ("dt", "0.01"),
            ("fault_time", "3.05"),
        ]);
        each_metric_equals_the_single_run(base, &["k=0.5:1.5:3", "tau=1e-3:1e-1:2:log"]);
    }
}

check! {
    fn a_sweep_point_is_the_single_run_with_noise_detection_and_a_limit() {
        // Seeds and thresholds reuse the design; the limit is a new loop.
        let base = scenario(&[
            ("t_end", "3"),
            ("dt", "0.01"),
            ("fault_time", "1.5"),
            ("noise_rms", "0.05"),
            ("detect_threshold", "0.1"),
            ("detect_dwell", "0.02"),
            ("compensate", "on-detection"),
        ]);
        each_metric_equals_the_single_run(base, &["noise_seed=1:2", "detect_threshold=0.1,0.3"]);
        let base = scenario(&[("t_end", "4"), ("dt", "0.01"), ("fault_time", "2")]);
        each_metric_equals_the_single_run(base, &["u2_limit=5,50"]);
    }
}

check! {
    fn a_failing_point_is_a_row_with_its_error_and_the_sweep_goes_on() {
        // G1 = 1/(s - a): unstable for a > 0, overflowing on a long horizon.
        let base = scenario(&[("params", "a=-1"), ("g1", "1/(s-a)"), ("t_end", "1000"), ("dt", "0.5"), ("fault_time", "500")]);
        let s = Sweep::new(base, axes(&scenario(&[("params", "a=-1")]), &["a=-1,800,-2"]), &["max_error".into()], None).unwrap();
        let mut cache = Cache::default();
        let rows: Vec<_> = (0..3).map(|i| s.run_point(i, &mut cache)).collect();
        assert!(rows[0].error.is_none() && rows[2].error.is_none());
        let e = rows[1].error.as_ref().expect("the unstable point fails");
        assert_eq!(e.field, "g1", "{}", e.message);
        assert!(e.message.contains("overflowed"), "{}", e.message);
        assert_eq!(rows[1].values, vec![None]);
    }
}

check! {
    fn bad_axes_are_errors_on_the_flag() {
        let base = scenario(&[("params", "k=1")]);
        for (spec, words) in [
            ("k=1:2:0", "empty"),
            ("k=2:1", "empty"),
            ("k=-1:1:5:log", "log axis"),
            ("k=0:1:5:log", "log axis"),
            ("nope=1:2:3", "neither a parameter nor a numeric field"),
            ("g1=1:2:3", "neither a parameter nor a numeric field"),
            ("k=1:2:3:cubic", "not a spacing"),
            ("k=1.5:3", "give a count"),
            ("k=1:2:x", "count"),
            ("noise_seed=0.5,1", "whole numbers"),
            ("k", "not an axis"),
        ] {
            let e = Axis::parse(spec, &base).unwrap_err();
            assert_eq!(e.field, "over", "{spec}");
            assert!(e.message.contains(words), "{spec}: {}", e.message);
            assert!(e.span.is_some(), "{spec}");
        }
        let a = Axis::parse("k=1e-3:1e-1:3:log", &base).unwrap();
        assert_eq!(a.values, vec![1e-3, 1e-3 * 100f64.powf(0.5), 1e-1]);
        assert_eq!(Axis::parse("noise_seed=3:5", &base).unwrap().values, vec![3.0, 4.0, 5.0]);
        let e = Sweep::new(base.clone(), axes(&base, &["k=1,2"]), &["max_eror".into()], None).unwrap_err();
        assert!(e.message.contains("unknown metric 'max_eror'"), "{}", e.message);
    }
}

/// erfc by its continued fraction / series (Numerical Recipes' erfcc, 1.2e-7 relative).
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t * (-z * z - 1.26551223
        + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (-0.18628806 + t * (0.27886807
        + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
        .exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

check! {
    fn a_sweep_point_is_the_single_run_with_noise_and_a_watching_detector() {
        // Compensation always: the linear runs, the noise an input of the kernel
        // and the detector a pass over them. A point records fewer signals than
        // the single run: each must have the same bits all the same.
        let noisy = scenario(&[("t_end", "3"), ("dt", "0.01"), ("fault_time", "1.5"), ("noise_rms", "0.05")]);
        each_metric_equals_the_single_run(noisy.clone(), &["noise_seed=1:2"]);
        let mut watching = noisy;
        watching.set("detect_threshold", "0.1").unwrap();
        watching.set("detect_dwell", "0.02").unwrap();
        each_metric_equals_the_single_run(watching, &["noise_seed=1:2", "fault_time=1.5,1.55"]);
    }
}

check! {
    fn monte_carlo_false_alarms_follow_the_closed_form() {
        // 11 held values (from t = 0, 0.1, …, 1.0) before the fault at 1.05.
        let (sigma, n_held) = (0.1, 11);
        let base = scenario(&[
            ("t_end", "1.5"),
            ("dt", "0.01"),
            ("fault_time", "1.05"),
            ("noise_rms", "0.1"),
            ("noise_dt", "0.1"),
            ("detect_threshold", "0.2"),
        ]);
        let seeds = 1000;
        let metrics: Vec<String> = ["false_alarms", "detected", "detection_delay"].map(String::from).to_vec();
        let s = Sweep::new(base.clone(), axes(&base, &["detect_threshold=0.15,0.2,0.3", "noise_seed=1:1000"]), &metrics, None).unwrap();
        let mut sum = Summary::new(&s, "noise_seed").unwrap();
        let mut rows = Vec::new();
        s.run_serial(|r| {
            rows.extend(sum.add(&s, &r));
            true
        });
        assert_eq!(rows.len(), 3);
        for (row, h) in rows.iter().zip([0.15, 0.2, 0.3]) {
            let p = erfc(h / (sigma * std::f64::consts::SQRT_2));
            let pfa = 1.0 - (1.0 - p).powi(n_held);
            let sd = (pfa * (1.0 - pfa) / seeds as f64).sqrt();
            let d = row.detection.expect("a detector's summary");
            assert_eq!(row.runs, seeds);
            assert!((d.false_alarm_probability - pfa).abs() < 4.0 * sd, "H = {h}: {} against {pfa} ± {sd}", d.false_alarm_probability);
            // After the fault d̂ = G1u1 − noise stays above H: the fault goes
            // undetected only when an alarm's episode is still on at t_f (it
            // is the same episode), which a value held there starts with
            // probability at most p.
            let pd = d.detection_probability.expect("the fault happens");
            let sd_d = (p * (1.0 - p) / seeds as f64).sqrt();
            assert!(pd >= 1.0 - p - 4.0 * sd_d, "H = {h}: P(detect) {pd}, p {p}");
        }
        // More threshold, fewer alarms: the ROC's order.
        assert!(rows[0].detection.unwrap().false_alarm_probability > rows[2].detection.unwrap().false_alarm_probability);
    }
}

check! {
    fn summary_statistics_against_hand_values() {
        use ftc_playground::sweep::summary::{quantile, stats};
        let v = [4.0, 1.0, 3.0, 2.0, 5.0];
        let s = stats(&v).unwrap();
        assert_eq!((s.count, s.mean, s.q50), (5, 3.0, 3.0));
        assert_eq!(s.std, 2.5f64.sqrt());
        // numpy.quantile([1,2,3,4,5], 0.05) = 1.2, 0.95 -> 4.8
        assert!((s.q05 - 1.2).abs() < 1e-15 && (s.q95 - 4.8).abs() < 1e-15);
        assert_eq!(quantile(&[7.0], 0.95), 7.0);
        assert!(stats(&[]).is_none());
    }
}

#[cfg(not(target_arch = "wasm32"))]
#[test]
fn the_rows_do_not_depend_on_the_thread_count() {
    use std::sync::atomic::AtomicBool;
    let base = scenario(&[("params", "k=1, tau=0.01"), ("plant_g1", "k*(s+3)/((s+1)(s+2))"), ("q", "1/(tau*s+1)"), ("t_end", "4"), ("dt", "0.01"), ("fault_time", "2")]);
    let s = Sweep::new(base.clone(), axes(&base, &["k=0.5:1.5:7", "tau=1e-3:1e-1:5:log"]), &["max_error".into(), "peak_u2".into(), "steady_error".into()], Some("max_error < 0.5")).unwrap();
    let collect = |threads| {
        let mut rows = Vec::new();
        let stop = AtomicBool::new(false);
        let n = ftc_playground::sweep::run_parallel(&s, 0..s.points(), threads, &stop, &mut (), |r| {
            rows.push(r);
            true
        });
        assert_eq!(n, 35);
        rows
    };
    let one = collect(1);
    assert!(one.iter().enumerate().all(|(i, r)| r.index == i as u64));
    assert!(one.iter().any(|r| r.met == Some(true)) && one.iter().any(|r| r.met == Some(false)));
    for threads in [2, 3, 8] {
        assert_eq!(collect(threads), one, "{threads} threads");
    }
    let mut serial = Vec::new();
    s.run_serial(|r| {
        serial.push(r);
        true
    });
    assert_eq!(serial, one);
}

check! {
    fn a_parameter_may_carry_its_slider_range() {
        let text = "k = 1.2 in 0.5..2, tau=0.01";
        let d = ftc_playground::param::definitions(text).unwrap();
        assert_eq!(d[0].range, Some((0.5, 2.0)));
        assert_eq!(&text[d[0].value_span.0..d[0].value_span.1], "1.2");
        assert_eq!((d[1].range, &text[d[1].value_span.0..d[1].value_span.1]), (None, "0.01"));
        // The range is the slider's: the value is the same as without it.
        assert_eq!(Params::parse(text).unwrap(), Params::parse("k=1.2, tau=0.01").unwrap());
        for (bad, at) in [("k=1 in 2..1", (0, 11)), ("k=1 in 0.5", (0, 10)), ("k=1 in a..2", (0, 11)), ("k=1 in 0..inf", (0, 13))] {
            let e = Params::parse(bad).unwrap_err();
            assert_eq!(e.span, Some(at), "{bad}: {}", e.message);
            assert!(e.message.contains("LOW..HIGH"), "{bad}: {}", e.message);
        }
        // A scenario file keeps the range: the text, not the object of numbers.
        let sc = scenario(&[("params", text), ("q", "1/(tau s+1)")]);
        let json = sc.to_json();
        assert!(json.contains("\"params\": \"k = 1.2 in 0.5..2, tau=0.01\""), "{json}");
        assert_eq!(Scenario::from_json(&json).unwrap().params, text);
    }
}
