//! The frequency view's adaptive grid against closed-form peaks: a resonance
//! 1/(s² + 2ζs + 1) peaks at 1/(2ζ√(1−ζ²)) at ω = √(1−2ζ²), a notch has its
//! dip at the same place; no grid point may miss them by more than 1 %.

use ftc_playground::freq::grid;
use ftc_playground::tf;

fn extreme(text: &str, find_max: bool) -> (f64, f64) {
    let g = tf::parse(text).unwrap();
    let w = grid(&[&g], &[]);
    let mags: Vec<(f64, f64)> = w.iter().map(|&x| (x, g.freq_response(x).norm())).collect();
    let pick = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
    if find_max {
        *mags.iter().max_by(pick).unwrap()
    } else {
        *mags.iter().min_by(pick).unwrap()
    }
}

check! {
    fn resonance_peaks_and_notches_are_on_the_grid() {
        for zeta in [0.3f64, 0.05, 0.005, 1e-4, 1e-6] {
            let (w, m) = extreme(&format!("1/(s^2+{}s+1)", 2.0 * zeta), true);
            let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            assert!((m / peak - 1.0).abs() < 0.01, "ζ = {zeta}: {m} vs {peak}");
            assert!((w - (1.0 - 2.0 * zeta * zeta).sqrt()).abs() < 0.01, "ζ = {zeta}: at {w}");
            // A notch at 3 rad/s, its dip 2ζ/(1 + ...) relative to the passband.
            let (w, m) = extreme(&format!("(s^2+{}s+9)/(s^2+6s+9)", 2.0 * zeta * 3.0), false);
            let at = 3.0 * (1.0 - 2.0 * zeta * zeta).sqrt();
            let g = tf::parse(&format!("(s^2+{}s+9)/(s^2+6s+9)", 2.0 * zeta * 3.0)).unwrap();
            let dip = g.freq_response(at).norm();
            assert!(m <= dip * 1.01, "ζ = {zeta}: notch {m} at {w} vs {dip}");
        }
        // The grid spans the corners a decade beyond, and stays bounded in size.
        let g = tf::parse("(s+0.01)/((s+100)(s^2+0.0002s+1))").unwrap();
        let w = grid(&[&g], &[]);
        assert!(w[0] <= 1e-3 && *w.last().unwrap() >= 1e3);
        assert!(w.len() < 2000, "{} points", w.len());
    }
}

check! {
    fn poles_on_the_axis_keep_every_number_finite() {
        // 1/((s²+1)(s²+4)) puts ±∞ dB on the grid (the resonance is ω_n itself):
        // the view holds them at ±400 dB, and the summary says the peak is unbounded.
        let mut sc = ftc_playground::scenario::Scenario::default();
        sc.set("g1", "1/((s^2+1)(s^2+4))").unwrap();
        let d = ftc_playground::design::Design::build(&sc).unwrap();
        let (b, summary) = ftc_playground::freq::bode(&d);
        for c in &b.curves {
            assert!(c.mag_db.iter().chain(&c.phase_deg).all(|v| v.is_finite()), "{}", c.label);
        }
        assert!(summary.peak_g1.is_none());
        assert!(summary.notes.iter().any(|n| n.contains("unbounded")));
    }
}

check! {
    fn a_zero_g1_has_no_peak_rather_than_the_plots_floor() {
        // |G1| = 0 is -inf dB, held at the plot's -400 dB: not a peak of 1e-20.
        let mut sc = ftc_playground::scenario::Scenario::default();
        sc.set("g1", "0").unwrap();
        let d = ftc_playground::design::Design::build(&sc).unwrap();
        let (_, summary) = ftc_playground::freq::bode(&d);
        assert_eq!(summary.peak_g1, None);
        assert!(summary.notes.iter().any(|n| n == "G1 is zero: no peak"), "{:?}", summary.notes);
    }
}

check! {
    fn phase_labels_fall_on_multiples_of_45_degrees_and_are_at_least_two() {
        use plotters::coord::ranged1d::Ranged;
        use plotters::coord::types::RangedCoordf64;
        // Plotters' own choice of ticks over the span in the chosen unit: a
        // 270° span on a three-label panel once gave a step of 225° (one label, 0).
        for lo in [-30.0, -95.0, -180.0, -270.0, -370.0, -540.0, -1000.0, -5000.0] {
            for hi in [0.0, 10.0, 90.0, 95.0, 180.0] {
                for labels in 3..=10 {
                    let (u, asked) = ftc_playground::plot::phase_axis((lo, hi), labels);
                    assert!(asked <= labels);
                    let ticks = RangedCoordf64::from(lo / u..hi / u).key_points(asked);
                    let deg: Vec<f64> = ticks.iter().map(|t| t * u).collect();
                    assert!(deg.len() >= 2, "{lo}..{hi}, {labels} labels: {deg:?}");
                    // Multiples of 45° over 90° or more; of 5° below, where 45° may not show twice.
                    let step = if hi - lo >= 90.0 { 45.0 } else { 5.0 };
                    assert!(deg.iter().all(|d| (d / step - (d / step).round()).abs() < 1e-9), "{lo}..{hi}, {labels} labels: {deg:?}");
                }
            }
        }
    }
}
