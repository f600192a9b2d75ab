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
