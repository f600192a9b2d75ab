//! Drawing: decimation keeps every peak; the native SVG and PNG files are written
//! by the same code as the page's canvases (text needs a browser on wasm, so the
//! file checks run natively and the canvas checks in tests/browser).

use ftc_playground::plot::{decimate, Figure};

check! {
    fn decimation_keeps_extremes_and_bounds_the_point_count() {
        let n = 200_001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-4).collect();
        // A slow sine with one narrow spike at t = 12.3456 that a stride would miss.
        let y: Vec<f64> = t.iter().map(|&x| (0.4 * x).sin() + if (x - 12.3456).abs() < 5e-5 { 5.0 } else { 0.0 }).collect();
        let pts = decimate(&t, &y, 600);
        assert!(pts.len() <= 2 * 600 + 1, "{}", pts.len());
        let max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let true_max = y.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(max, true_max);
        let min = pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(min, y.iter().copied().fold(f64::MAX, f64::min));
        // Points stay in time order, from the first sample to the last.
        assert!(pts.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(pts.last().unwrap().0, t[n - 1]);
        // Short traces are drawn as they are.
        assert_eq!(decimate(&t[..50], &y[..50], 600).len(), 50);
    }
}

check! {
    fn figure_names() {
        assert_eq!(Figure::from_number(2), Some(Figure::EstimatorNormal));
        assert_eq!(Figure::from_number(4), Some(Figure::Output));
        assert_eq!(Figure::from_number(6), Some(Figure::Effort));
        assert_eq!(Figure::from_number(7), Some(Figure::Bode));
        assert_eq!(Figure::from_number(8), None);
        assert_eq!(Figure::from_number(0), None);
        assert_eq!(Figure::from_key("recovery"), Some(Figure::Recovery));
    }
}

#[cfg(not(target_arch = "wasm32"))]
check! {
    fn svg_and_png_files() {
        use ftc_playground::{design::Design, scenario::Scenario, simulate::simulate};
        let sc = Scenario { t_end: 4.0, fault_time: 2.0, ..Scenario::default() };
        let out = simulate(&Design::build(&sc).unwrap()).unwrap();
        let dir = std::env::temp_dir();
        let svg = dir.join(format!("ftc-test-{}.svg", std::process::id()));
        ftc_playground::plot::write_file(&out, &sc, 4, "svg", svg.to_str().unwrap()).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg") && text.contains("Fig. 4") && text.contains("<polyline"));
        let png = dir.join(format!("ftc-test-{}.png", std::process::id()));
        ftc_playground::plot::write_file(&out, &sc, 5, "png", png.to_str().unwrap()).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(ftc_playground::plot::write_file(&out, &sc, 9, "svg", svg.to_str().unwrap()).is_err());
        assert!(ftc_playground::plot::write_file(&out, &sc, 4, "gif", svg.to_str().unwrap()).is_err());
        let _ = std::fs::remove_file(svg);
        let _ = std::fs::remove_file(png);
    }
}

/// The page keeps Figures 2 and 3 when a field they do not depend on changes
/// (`Figure::depends_on`). The claim is checked against the runs themselves:
/// where it says "independent", the figures' traces do not move; where a G2
/// mismatch lets u2 into d̂ (eq. 10), it says "depends" and they do move.
fn estimator_traces(sets: &[(&str, &str)]) -> (ftc_playground::scenario::Scenario, Vec<Vec<f64>>) {
    use ftc_playground::{design::Design, scenario::Scenario, simulate::simulate};
    let mut sc = Scenario::default();
    for (k, v) in sets {
        sc.set(k, v).unwrap();
    }
    let o = simulate(&Design::build(&sc).unwrap()).unwrap();
    let tr = o.traces;
    (sc, vec![tr.d_hat_normal, tr.d_hat_broken, tr.g1u1])
}

check! {
    fn figures_2_and_3_are_kept_only_where_their_traces_cannot_move() {
        let figs = [Figure::EstimatorNormal, Figure::EstimatorBroken];
        let bases: [&[(&str, &str)]; 5] = [
            &[("t_end", "6"), ("dt", "0.002")],
            &[("t_end", "6"), ("dt", "0.002"), ("plant_g1", "(s+3.5)/((s+1)(s+2.2))"), ("Q", "0.5/(s+2)")],
            &[("t_end", "6"), ("dt", "0.002"), ("u2_limit", "3")],
            // A detector deciding when to compensate, and a noisy sensor.
            &[("t_end", "6"), ("dt", "0.002"), ("detect_threshold", "0.05"), ("compensate", "on-detection"), ("noise_rms", "0.01")],
            &[("t_end", "6"), ("dt", "0.002"), ("fault_mode", "stuck")],
        ];
        let changes = [
            ("q", "1/(0.2s+1)"),
            ("r2", "2*sin(t)+1"),
            ("u2_limit", "5"),
            ("detect_dwell", "0.2"),
            ("compensate", "always"),
        ];
        let mut kept = 0;
        for base in bases {
            let (sc, a) = estimator_traces(base);
            for (field, value) in changes {
                if figs.iter().any(|f| f.depends_on(field, &sc)) {
                    continue;
                }
                let (_, b) = estimator_traces(&[base, &[(field, value)]].concat());
                for (x, y) in a.iter().zip(&b) {
                    let scale = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                    let gap = x.iter().zip(y).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                    assert!(gap <= 1e-9 * scale, "{base:?} + {field}={value}: moved by {gap:e}");
                }
                kept += 1;
            }
        }
        assert_eq!(kept, 25, "every change of u2 alone leaves the figures");
        // A plant G2 other than the model's: u2 reaches d̂, the rule says so, and it moves.
        let mismatch: &[(&str, &str)] = &[("t_end", "6"), ("dt", "0.002"), ("plant_g2", "(s+7)/((s+4)(s+5))")];
        let (sc, a) = estimator_traces(mismatch);
        assert!(figs.iter().all(|f| f.depends_on("q", &sc)));
        let (_, b) = estimator_traces(&[mismatch, &[("q", "1/(0.2s+1)")]].concat());
        let gap = a[1].iter().zip(&b[1]).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(gap > 1e-3, "{gap:e}");
        // The fault time never reaches them; every figure over time depends on it.
        assert!(figs.iter().all(|f| !f.depends_on("fault_time", &sc)));
        assert!(Figure::Output.depends_on("fault_time", &sc) && Figure::Effort.depends_on("q", &sc));
    }
}

check! {
    fn a_moving_picture_keeps_its_axis_while_the_data_fits() {
        use ftc_playground::plot::{keeps_axis, with_headroom, y_range};
        use ftc_playground::scenario::Scenario;
        // Typing q's time constant up and down, as the page's previews see it: each
        // figure holds its axis (and the cached drawing of it) through most edits.
        let taus: Vec<f64> = (0..30).map(|i| 0.005 + 0.01 * i as f64).chain((0..30).rev().map(|i| 0.005 + 0.01 * i as f64)).collect();
        for fig in [Figure::EstimatorNormal, Figure::Output, Figure::Recovery, Figure::Effort] {
            let mut held: Option<(f64, f64)> = None;
            let mut changes = 0;
            for &tau in &taus {
                let mut sc = Scenario::default();
                sc.set("q", &format!("1/({tau}s+1)")).unwrap();
                let d = ftc_playground::design::Design::build(&sc).unwrap();
                let out = ftc_playground::simulate::simulate(&d).unwrap();
                let wanted = y_range(fig, &out, &sc);
                held = Some(match held {
                    Some(h) if keeps_axis(h, wanted) => h,
                    _ => {
                        changes += 1;
                        with_headroom(wanted)
                    }
                });
            }
            assert!(changes <= taus.len() / 3, "{fig:?}: the axis changed at {changes} of {} edits", taus.len());
        }
        // The rule's edges: data past either end, or using under 60 % of the span, lets go.
        assert!(!keeps_axis((0.0, 1.0), (-0.1, 0.9)));
        assert!(!keeps_axis((0.0, 1.0), (0.1, 1.1)));
        assert!(!keeps_axis((0.0, 1.0), (0.2, 0.7)));
        assert!(keeps_axis((0.0, 1.0), (0.1, 0.8)));
        assert!(keeps_axis((0.0, 1.0), (0.0, 1.0)));
        assert!(!keeps_axis((1.0, 1.0), (1.0, 1.0)), "a held axis of no span is never kept");
        assert!(!keeps_axis((f64::NAN, 1.0), (0.0, 0.9)), "nor one that is not a number");
        assert_eq!(with_headroom((0.0, 10.0)), (-1.0, 11.0));
    }
}
