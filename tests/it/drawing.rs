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

/// How often an axis held by a preview's [`moving_axis`] changes over a sequence of wanted ranges.
fn axis_changes(wanted: impl IntoIterator<Item = (f64, f64)>) -> usize {
    use ftc_playground::plot::{moving_axis, PREVIEW_SHARE};
    let mut held: Option<(f64, f64)> = None;
    let mut changes = 0;
    for w in wanted {
        let next = moving_axis(held, w, PREVIEW_SHARE);
        changes += usize::from(held != Some(next));
        held = Some(next);
    }
    changes
}

fn simulate_with(fields: &[(&str, String)]) -> (ftc_playground::simulate::Outcome, ftc_playground::scenario::Scenario) {
    let mut sc = ftc_playground::scenario::Scenario::default();
    for (k, v) in fields {
        sc.set(k, v).unwrap();
    }
    let d = ftc_playground::design::Design::build(&sc).unwrap();
    (ftc_playground::simulate::simulate(&d).unwrap(), sc)
}

check! {
    fn a_moving_picture_keeps_its_axis_while_the_data_fits() {
        use ftc_playground::plot::{moving_axis, y_range};
        // Typing q's time constant up and down, as the page's previews see it: each
        // figure holds its axis (and the cached drawing of it) through most edits.
        let taus: Vec<f64> = (0..30).map(|i| 0.005 + 0.01 * i as f64).chain((0..30).rev().map(|i| 0.005 + 0.01 * i as f64)).collect();
        for fig in [Figure::EstimatorNormal, Figure::Output, Figure::Recovery, Figure::Effort] {
            let changes = axis_changes(taus.iter().map(|&tau| {
                let (out, sc) = simulate_with(&[("q", format!("1/({tau}s+1)"))]);
                y_range(fig, &out, &sc, ftc_playground::plot::WHOLE)
            }));
            assert!(changes <= taus.len() / 3, "{fig:?}: the axis changed at {changes} of {} edits", taus.len());
        }
        // The rule's edges: data inside, over a quarter of the span, keeps it; data
        // past an end grows it to take the data with its headroom (a tenth of its
        // span each side; the other end stays) while the data spans a quarter of
        // that; data well inside, or far off, takes its own. A live frame lets go
        // under 60 %.
        use ftc_playground::plot::{LIVE_SHARE, PREVIEW_SHARE};
        let axis = |held, wanted| moving_axis(held, wanted, PREVIEW_SHARE);
        let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert_eq!(axis(Some((0.0, 1.0)), (0.3, 0.6)), (0.0, 1.0));
        assert_eq!(axis(Some((0.0, 1.0)), (0.0, 1.0)), (0.0, 1.0));
        assert!(near(axis(Some((0.0, 1.0)), (0.5, 1.5)), (0.0, 1.6)), "{:?}", axis(Some((0.0, 1.0)), (0.5, 1.5)));
        assert!(near(axis(Some((0.0, 1.0)), (0.4, 0.6)), (0.38, 0.62)));
        assert!(near(axis(Some((0.0, 1.0)), (5.0, 6.0)), (4.9, 6.1)));
        assert!(near(moving_axis(Some((0.0, 1.0)), (0.3, 0.6), LIVE_SHARE), (0.27, 0.63)));
        // Growing step by step pads the moving end only: the other stays at the
        // data's own headroom, however often the axis grows.
        let mut held = Some((-0.1, 1.1));
        for top in [1.15, 1.3, 1.5] {
            held = Some(axis(held, (0.0, top)));
        }
        assert!(near(held.unwrap(), (-0.15, 1.65)), "{held:?}");
        assert_eq!(axis(None, (0.0, 10.0)), (-1.0, 11.0));
        assert_eq!(axis(Some((f64::NAN, 1.0)), (0.0, 10.0)), (-1.0, 11.0), "a held axis that is not a number is let go");
        assert_eq!(axis(Some((1.0, 1.0)), (0.0, 10.0)), (-1.0, 11.0), "as is one of no span");
    }
}

check! {
    fn a_fault_time_drag_keeps_the_effort_axis_and_shows_u2_just_after_the_fault() {
        use ftc_playground::plot::y_range;
        let run = |tf: f64, dt: f64, t_end: f64| {
            simulate_with(&[("fault_time", tf.to_string()), ("dt", dt.to_string()), ("t_end", t_end.to_string())])
        };
        // u2 jumps at t_f (q/G2 is biproper) and decays within q's 10 ms: its right
        // limit, read off samples 10 µs apart (0.1 % of the decay), is what the
        // effort plot must show and its axis hold. At 2.0, 2.4 and 3.2 s G1u1(t_f),
        // and with it the jump, is positive, small and negative.
        for tf in [2.0, 2.4, 3.2] {
            let (fine, _) = run(tf, 1e-5, tf + 0.001);
            let kf = (tf / 1e-5f64).round() as usize;
            assert!((fine.traces.t[kf] - tf).abs() < 1e-9);
            let right_limit = fine.traces.u2[kf + 1];
            // The page's preview: every 17th sample of 1 ms.
            let (preview, sc) = run(tf, 0.017, 20.0);
            let jump = preview.metrics.u2_after_fault.unwrap();
            assert!((jump - right_limit).abs() <= 2e-3 * right_limit.abs().max(1.0), "t_f {tf}: u2(t_f+) {jump} against {right_limit}");
            let (lo, hi) = y_range(Figure::Effort, &preview, &sc, ftc_playground::plot::WHOLE);
            assert!(lo <= right_limit && right_limit <= hi, "t_f {tf}: ({lo}, {hi}) holds {right_limit}");
            if tf == 2.0 {
                assert!(right_limit.abs() > 10.0 * fine.traces.u2[kf].abs().max(1.0), "a jump: {right_limit}");
            }
        }
        // A fault within the horizon's last step, after the last sample, has no
        // sample to show it: the plot takes no point there (nor the axis its value).
        let (late, sc) = run(19.9, 0.3, 20.0);
        let jump = late.metrics.u2_after_fault.unwrap();
        let (lo, hi) = y_range(Figure::Effort, &late, &sc, ftc_playground::plot::WHOLE);
        assert!(jump.abs() > 10.0 && !(lo <= jump && jump <= hi), "({lo}, {hi}) against u2(t_f+) = {jump}");
        // A mouse's steps of 10 ms: the axis stays, where the samples alone (the
        // peak caught between 5 % and 90 % of the jump, by where t_f falls on the
        // preview's grid) changed it at most positions.
        let changes = axis_changes((0..40).map(|i| {
            let (preview, sc) = run(2.0 + 0.01 * i as f64, 0.017, 20.0);
            y_range(Figure::Effort, &preview, &sc, ftc_playground::plot::WHOLE)
        }));
        assert!(changes <= 2, "steps of 10 ms: the effort axis changed at {changes} of 40 positions");
    }
}


check! {
    fn tick_labels_have_no_negative_zero_and_fit_large_values() {
        use ftc_playground::plot::tick_label;
        let labels: Vec<String> = [0.0, -0.0, -1e-17, 90.0, -10.0, 2.5, 1.8e6, -2.3e5, -2.3e4, 100000.0, 100001.0].iter().map(tick_label).collect();
        assert!(labels[..3].iter().all(|l| !l.starts_with('-') && l.chars().all(|c| c == '0' || c == '.')), "{labels:?}");
        assert!(labels[3].starts_with("90") && labels[4].starts_with("-10") && labels[5].starts_with("2.5"), "{labels:?}");
        // Past 7 characters, the shortest exponent form: neighbours stay apart.
        assert_eq!(labels[6..], ["1.8e6", "-2.3e5", "-2.3e4", "1e5", "1.00001e5"].map(String::from)[..], "{labels:?}");
        assert!(labels.iter().all(|l| l.len() <= 9), "{labels:?}");
    }
}

check! {
    fn a_zoomed_plot_scales_to_the_samples_it_shows() {
        use ftc_playground::plot::{clamp_view, y_range, NARROWEST, WHOLE};
        // The paper's example: before the fault u2 = r2 = sin(0.4πt), amplitude 1;
        // at t_f = 10 s it jumps to u2(t_f+) = 74.9 (q/G2's direct gain times G1u1).
        let (o, sc) = simulate_with(&[]);
        let jump = o.metrics.u2_after_fault.unwrap();
        assert!(jump.abs() > 50.0);
        let (lo, hi) = y_range(Figure::Effort, &o, &sc, WHOLE);
        assert!(lo <= jump && jump <= hi, "the whole run: ({lo}, {hi}) against {jump}");
        // 2.5–5 s (an eighth of the axis): |u2| ≤ 1 there, and the axis is its own.
        let (lo, hi) = y_range(Figure::Effort, &o, &sc, (0.125, 0.25));
        assert!(lo >= -1.2 && hi <= 1.2 && hi - lo >= 1.0, "2.5–5 s: ({lo}, {hi})");
        // 9.99–10.03 s: the jump is in view, so the axis holds it.
        let (lo, hi) = y_range(Figure::Effort, &o, &sc, (0.4995, 0.5015));
        assert!(lo <= jump && jump <= hi, "around t_f: ({lo}, {hi}) against {jump}");
        // An edge between t_f and the next sample: the line to it runs from the
        // jump point u2(t_f+), not from the sample before the fault (10.0005–10.0025 s:
        // u2 rises from about −71 to −59 there, all below zero).
        let (lo, hi) = y_range(Figure::Effort, &o, &sc, (0.500025, 0.500125));
        assert!(lo >= -80.0 && lo <= -71.0 && hi <= -50.0, "10.0005–10.0025 s: ({lo}, {hi})");
        // The mirror: a fault off the grid just after the view's right edge adds nothing.
        let (late, sc2) = simulate_with(&[("fault_time", "10.0005".into())]);
        let (lo, hi) = y_range(Figure::Effort, &late, &sc2, (0.4999, 0.50001));
        assert!(lo >= -2.0 && hi <= 2.0, "9.998–10.0002 s, the fault at 10.0005 s: ({lo}, {hi})");
        // Views are kept inside the axis, no narrower than NARROWEST, never NaN.
        for (v, want) in [((-0.5, 0.25), (0.0, 0.75)), ((0.9, 1.3), (0.6, 1.0)), ((0.3, 0.3), (0.3, 0.3 + NARROWEST)),
                          ((f64::NAN, 0.5), (0.0, 1.0)), ((0.2, f64::INFINITY), (0.0, 1.0))] {
            let got = clamp_view(v);
            assert!((got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12, "{v:?}: {got:?}");
        }
        // A zoomed picture differs from the whole one, and drawing a view as
        // narrow as allowed, at either end of the axis, draws the curve (native:
        // plotters measures text through a browser's canvas under wasm).
        #[cfg(not(target_arch = "wasm32"))]
        {
        use ftc_playground::plot::{draw_layer, register_font, Layer};
        register_font();
        let svg = |view| {
            let mut s = String::new();
            {
                use plotters::prelude::IntoDrawingArea;
                let area = plotters::prelude::SVGBackend::with_string(&mut s, (600, 260)).into_drawing_area();
                draw_layer(&area, Figure::Effort, &o, &sc, 1.0, false, Layer::All, None, view).unwrap();
            }
            s
        };
        let whole = svg(WHOLE);
        assert_ne!(svg((0.125, 0.25)), whole);
        for v in [(0.5, 0.5 + NARROWEST), (1.0 - NARROWEST, 1.0), (0.0, NARROWEST)] {
            assert!(svg(v).contains("<polyline"), "{v:?} draws its curve");
        }
        }
    }
}
