//! The scenario as JSON and as a URL fragment.

use ftc_playground::scenario::{FaultMode, Scenario};

check! {
    fn defaults_are_the_papers_example() {
        let d = Scenario::default();
        assert_eq!((d.fault_time, d.t_end, d.dt, d.severity), (10.0, 20.0, 0.001, 1.0));
        assert_eq!(d.samples(), 20_001);
    }
}

check! {
    fn json_round_trip_and_unknown_fields() {
        let sc = Scenario { g1: "1/(s+1)".into(), fault_mode: FaultMode::ActuatorLoss, severity: 0.4, ..Scenario::default() };
        let back = Scenario::from_json(&sc.to_json()).unwrap();
        assert_eq!(back, sc);
        assert!(sc.to_json().contains("\"fault_mode\": \"actuator-loss\""));
        let partial = Scenario::from_json(r#"{"q": "1/(0.1s+1)"}"#).unwrap();
        assert_eq!(partial.q, "1/(0.1s+1)");
        assert_eq!(partial.g1, Scenario::default().g1);
        let e = Scenario::from_json(r#"{"g3": "1"}"#).unwrap_err();
        assert!(e.is_format() && e.message.contains("g3"));
    }
}

check! {
    fn fragment_round_trip() {
        let sc = Scenario {
            g1: "(s+3)/((s+1)(s+2)) & more = #".into(),
            r2: "0.5*step(t-3) + cos(2t)".into(),
            fault_time: 7.25,
            q_est: "0.5/(s+10)".into(),
            ..Scenario::default()
        };
        let f = sc.to_fragment();
        assert!(!f.contains(' ') && !f.contains('#'));
        assert_eq!(Scenario::from_fragment(&format!("#{f}")).unwrap(), sc);
        assert_eq!(Scenario::from_fragment("").unwrap(), Scenario::default());
        assert!(Scenario::from_fragment("fault_time=abc").unwrap_err().field == "fault_time");
        assert!(Scenario::from_fragment("zzz=1").is_err());
        assert!(Scenario::from_fragment("g1=%ZZ").is_err());
        // The page reads a link field by field: what parses or not stays with its
        // field (its error is the run's), what is not a field is named and left out.
        let (texts, odd) = Scenario::fragment_texts("#g1=1%2F(s%2B1)&foo=bar&fault_time=abc&q=%ZZ");
        assert_eq!(texts, vec![("g1", "1/(s+1)".to_string()), ("fault_time", "abc".to_string())]);
        assert_eq!(odd, vec!["'foo' is not a field".to_string(), "the value of 'q' is not valid percent-encoding".to_string()]);
        assert_eq!(Scenario::fragment_texts(""), (vec![], vec![]));
        // A repeated key: the last value is kept, and the link says so once.
        let (texts, odd) = Scenario::fragment_texts("g1=1%2F(s%2B1)&g1=2%2F(s%2B1)&g1=3%2F(s%2B1)");
        assert_eq!(texts, vec![("g1", "3/(s+1)".to_string())]);
        assert_eq!(odd, vec!["'g1' appears more than once: the last value is kept".to_string()]);
    }
}

check! {
    fn transfer_functions_as_coefficient_arrays_in_json() {
        let sc = Scenario::from_json(
            r#"{"g1": {"num": [1, 3], "den": [1, 3, 2]}, "g2": [[1, 6], [1, 9, 20]], "q": {"num": 100, "den": [1, 1e2]}}"#,
        )
        .unwrap();
        assert_eq!(sc.g1, "tf([1, 3], [1, 3, 2])");
        assert_eq!(sc.g2, "tf([1, 6], [1, 9, 20])");
        assert_eq!(sc.q, "tf([100], [1, 100])");
        // The same blocks as the paper's, typed as products.
        let ours = ftc_playground::design::Design::build(&sc).unwrap();
        let papers = ftc_playground::design::Design::build(&Scenario::default()).unwrap();
        for (a, b) in [(&ours.g1, &papers.g1), (&ours.g2, &papers.g2), (&ours.q, &papers.q)] {
            for (x, y) in [(a.num(), b.num()), (a.den(), b.den())] {
                assert_eq!(x.len(), y.len());
                assert!(x.iter().zip(&y).all(|(u, v)| (u - v).abs() <= 1e-14 * v.abs()), "{x:?} {y:?}");
            }
        }
        // Two numbers are not two lists (tf(1, 2) would be 0.5).
        assert!(Scenario::from_json(r#"{"g1": [1, 2]}"#).is_err());
        // A list that is not numbers is an error, not a silent default.
        assert!(Scenario::from_json(r#"{"g1": {"num": ["x"], "den": [1]}}"#).is_err());
    }
}

check! {
    fn numeric_fields_say_what_is_wrong_instead_of_sanitising() {
        // Issue 22, item 9: what a number input did silently, the field's parser says.
        let mut sc = Scenario::default();
        let e = sc.set("fault_time", "1,5").unwrap_err();
        assert_eq!((e.field.as_str(), e.span), ("fault_time", Some((1, 2))));
        assert!(e.message.contains("write 1.5"), "{}", e.message);
        sc.set("fault_value", "\u{2212}3").unwrap();
        assert_eq!(sc.fault_value, -3.0);
        let e = sc.set("t_end", "1e400").unwrap_err();
        assert!(e.message.contains("too large"), "{}", e.message);
        assert!(sc.set("dt", "nan").unwrap_err().message.contains("is not a number"));
        let e = sc.set("dt", " 1e-3x ").unwrap_err();
        assert_eq!(e.span, Some((1, 6)));
        sc.set("u2_limit", " 2.5 ").unwrap();
        assert_eq!(sc.u2_limit, Some(2.5));
        // An optional number left empty is off.
        sc.set("u2_limit", "").unwrap();
        assert_eq!(sc.u2_limit, None);
    }
}

check! {
    fn the_scenario_file_written_without_serde_reads_back_the_same() {
        use ftc_playground::scenario_json::to_json_text;
        let cases: Vec<Vec<(&str, &str)>> = vec![
            vec![],
            vec![("g1", "k*(s+3)/((s+1)(s+2))"), ("params", "k=1.2, tau=0.01"), ("q", "1/(tau s+1)")],
            vec![("params", "k=1.2 in 0.5..2, w=3")],
            vec![("r1", "step(t-1) + \"quoted\" \\ back\tslash"), ("plant_g2", "2/(s+1)")],
            vec![("fault_mode", "stuck"), ("fault_value", "0.25"), ("repair_time", "12.5"), ("u2_limit", "40")],
            vec![("fault_when", "y > 0.9"), ("estimator_input", "commanded"), ("detect_threshold", "0.05"), ("detect_dwell", "0.01")],
            vec![("compensate", "on-detection"), ("noise_rms", "1e-7"), ("noise_seed", "18446744073709551615"), ("noise_dt", "0.05")],
            vec![("t_end", "1e3"), ("dt", "0.0001"), ("severity", "0.3"), ("fault_time", "123456789.125")],
        ];
        for sets in cases {
            let mut sc = Scenario::default();
            for (k, v) in &sets {
                sc.set(k, v).unwrap_or_else(|e| panic!("{k}={v}: {e}"));
            }
            let text = to_json_text(&sc);
            let back = Scenario::from_json(&text).unwrap_or_else(|e| panic!("{text}\n{e}"));
            assert_eq!(back, sc, "{text}");
            // The same object as serde's file, key by key.
            let ours: serde_json::Value = serde_json::from_str(&text).unwrap();
            let theirs: serde_json::Value = serde_json::from_str(&sc.to_json()).unwrap();
            let num = |v: &serde_json::Value| v.as_f64().map(|x| serde_json::json!(x)).unwrap_or(v.clone());
            let norm = |v: serde_json::Value| -> Vec<(String, serde_json::Value)> {
                v.as_object().unwrap().iter().map(|(k, v)| (k.clone(), match v {
                    serde_json::Value::Object(m) => serde_json::Value::Object(m.iter().map(|(a, b)| (a.clone(), num(b))).collect()),
                    v => num(v),
                })).collect()
            };
            let (mut a, mut b) = (norm(ours), norm(theirs));
            a.sort_by(|x, y| x.0.cmp(&y.0));
            b.sort_by(|x, y| x.0.cmp(&y.0));
            assert_eq!(a, b, "{text}");
        }
    }
}
