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
