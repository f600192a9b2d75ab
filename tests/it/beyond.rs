//! Beyond the ideal loop (issue 11): fault kinds, repair, conditional trigger,
//! actuator limit, detection and noise, each against an independent reference
//! (closed forms here; solve_ivp with events in tests/peers).

use ftc_playground::design::Design;
use ftc_playground::scenario::{FaultMode, Scenario};
use ftc_playground::simulate::{simulate, ALL_COLUMNS};

fn run(sc: &Scenario) -> ftc_playground::Outcome {
    let d = Design::build(sc).unwrap_or_else(|e| panic!("{e:?}"));
    simulate(&d).unwrap_or_else(|e| panic!("{e}"))
}

/// FNV-1a over the bits of every trace, column after column.
fn bits_hash(out: &ftc_playground::Outcome) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    // The columns of today's main (issue 11 adds u2_applied after them).
    for name in &ALL_COLUMNS[..14] {
        for v in out.traces.column(name).unwrap() {
            for b in v.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

check! {
    fn the_paper_example_is_unchanged_to_the_last_bit() {
        // Hashes of every trace as the main before issue 11 computed them (commit
        // 0b2e0a5; taken again when the stepping went by blocks of 8 samples, which
        // moves the last bits, within the closed-form tests' bounds, and again when the
        // kernel's output map was summed row by row, so that a signal's values do
        // not depend on which others a run records, and again when e^{Mτ} stopped
        // scaling the loop's badly scaled matrices by their norm, which made the
        // step matrices up to 80 times more accurate: src/expm.rs; the wasm pair again
        // when the page's kernel took every loop over 8 states by blocks, where it had
        // stepped them one sample at a time: this example's 11- and 13-state loops,
        // which natively go by blocks up to 12 states), for the paper's
        // example and for one with mismatch, Q ≠ 0 and actuator loss: the new fields
        // at their defaults change nothing.
        let paper = run(&Scenario::default());
        let mut sc = Scenario::default();
        sc.set("plant_g1", "(s+3.3)/((s+1.1)(s+2))").unwrap();
        sc.set("Q", "0.5/(s+2)").unwrap();
        sc.fault_mode = FaultMode::ActuatorLoss;
        sc.severity = 0.7;
        sc.fault_time = 4.3;
        let other = run(&sc);
        // Native and wasm differ in the last bits of sin (the platform's libm
        // against Rust's), so each target has its own pair.
        let expected: (u64, u64) = if cfg!(target_arch = "wasm32") {
            (5733879944506560516, 4810511504390825751)
        } else {
            (15513057023854758306, 2814698403110889178)
        };
        assert_eq!((bits_hash(&paper), bits_hash(&other)), expected);
    }
}

/// Index of the first sample strictly after t.
fn after(dt: f64, t: f64) -> usize {
    ftc_playground::simulate::last_sample_at_or_before(t, dt) + 1
}

fn with(fields: &[(&str, &str)]) -> Scenario {
    let mut sc = Scenario::default();
    for (k, v) in fields {
        sc.set(k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    sc
}

check! {
    fn bias_and_drift_against_their_closed_forms() {
        // Model = plant: d̂ = −(offset) exactly, and y − y_nominal is the offset
        // filtered by 1 − q, q = 1/(0.01s+1): V e^{−100τ} for a bias (τ = t − t_f),
        // 0.01 V (1 − e^{−100τ}) for a drift of V per second. A fault between samples.
        let tf = 7.3456;
        for (mode, v) in [("bias", 0.8), ("drift", -0.35)] {
            let sc = with(&[("fault_mode", mode), ("fault_value", &v.to_string()), ("fault_time", &tf.to_string())]);
            let out = run(&sc);
            let tr = &out.traces;
            let mut worst = 0.0f64;
            for k in 0..tr.t.len() {
                let t = tr.t[k];
                let tau = t - tf;
                let (offset, err) = if t <= tf {
                    (0.0, 0.0)
                } else if mode == "bias" {
                    (v, v * (-100.0 * tau).exp())
                } else {
                    (v * tau, 0.01 * v * (1.0 - (-100.0 * tau).exp()))
                };
                worst = worst.max((tr.d_hat[k] + offset).abs()).max((tr.lost[k] + offset).abs());
                worst = worst.max((tr.y[k] - tr.y_nominal[k] - err).abs());
                // The uncompensated loop keeps the whole offset.
                worst = worst.max((tr.y_uncompensated[k] - tr.y_nominal[k] - offset).abs());
            }
            assert!(worst < 1e-11, "{mode}: worst error {worst:e}");
        }
    }
}

check! {
    fn stuck_output_holds_plant_1_at_the_fault() {
        // y = G1u1(t_f) + G2u2 after the fault, and d̂ = lost = G1u1(t) − G1u1(t_f),
        // with G1u1 the paper's closed form.
        let tf = 4.1234;
        let out = run(&with(&[("fault_mode", "stuck"), ("fault_time", &tf.to_string())]));
        let tr = &out.traces;
        let held = crate::closed_form::Paper::g1u1(tf);
        for k in after(0.001, tf)..tr.t.len() {
            let lost = crate::closed_form::Paper::g1u1(tr.t[k]) - held;
            assert!((tr.d_hat[k] - lost).abs() < 1e-10, "d̂ at {}", tr.t[k]);
            assert!((tr.lost[k] - lost).abs() < 1e-10, "lost at {}", tr.t[k]);
            assert!((tr.y[k] - held - tr.g2u2[k]).abs() < 1e-10, "y at {}", tr.t[k]);
        }
        // Figure 3 (broken from t = 0): held at plant 1's output at rest, 0.
        for k in 0..tr.t.len() {
            let g = crate::closed_form::Paper::g1u1(tr.t[k]);
            assert!((tr.d_hat_broken[k] - g).abs() < 1e-10);
        }
    }
}

check! {
    fn a_repaired_bias_is_the_difference_of_two_steps() {
        // Offset V (step(t_f) − step(T)): by linearity y − y_nominal =
        // V (e^{−100(t−t_f)} − e^{−100(t−T)}) after T, with d̂ back at 0.
        let (tf, rt, v) = (5.0005, 9.87654, 1.5);
        let sc = with(&[
            ("fault_mode", "bias"),
            ("fault_value", &v.to_string()),
            ("fault_time", &tf.to_string()),
            ("repair_time", &rt.to_string()),
        ]);
        let out = run(&sc);
        let tr = &out.traces;
        for k in 0..tr.t.len() {
            let t = tr.t[k];
            let e = |t0: f64| if t > t0 { (-100.0 * (t - t0)).exp() } else { 0.0 };
            let step = |t0: f64| if t > t0 { 1.0 } else { 0.0 };
            let want = v * (e(tf) - e(rt));
            assert!((tr.y[k] - tr.y_nominal[k] - want).abs() < 1e-11, "y at {t}");
            assert!((tr.d_hat[k] + v * (step(tf) - step(rt))).abs() < 1e-12, "d̂ at {t}");
        }
        // The output loss repaired: after T plant 1's output is back, and the
        // error decays as the compensator's own transient, to nothing.
        let sc = with(&[("fault_time", "6"), ("repair_time", "8")]);
        let tr = run(&sc).traces;
        assert!(tr.d_hat[after(0.001, 8.0)..].iter().all(|v| v.abs() < 1e-12));
        let tail = (tr.y[tr.t.len() - 1] - tr.y_nominal[tr.t.len() - 1]).abs();
        assert!(tail < 1e-12, "{tail:e}");
    }
}

check! {
    fn the_trigger_fires_where_the_closed_form_crosses() {
        // y > 0.9 on the paper's example: y_nominal = G1u1 + G2r2 in closed form
        // crosses 0.9 first near 1.196 s; the found time is that root to 1e-12.
        let out = run(&with(&[("fault_when", "y > 0.9")]));
        let t = out.metrics.triggered_fault_time.expect("the condition holds at 1.196 s");
        let y = crate::closed_form::Paper::y_nominal;
        assert!((y(t) - 0.9).abs() < 1e-11, "y(t*) − 0.9 = {:e}", y(t) - 0.9);
        // The first crossing: below the level on a fine grid before it.
        assert!((0..11950).all(|k| y(k as f64 * 1e-4) < 0.9));
        // A time condition is the fixed fault time: the hybrid and the linear runs
        // (two stepping paths) give the same traces.
        let a = run(&with(&[("fault_when", "t > 5.5")]));
        let b = run(&with(&[("fault_time", "5.5")]));
        assert_eq!(a.metrics.triggered_fault_time, Some(5.5));
        let worst = a.traces.y.iter().zip(&b.traces.y).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-11, "{worst:e}");
        // Never true: no fault, and a warning on the field.
        let c = run(&with(&[("fault_when", "y > 5")]));
        assert_eq!(c.metrics.triggered_fault_time, None);
        assert!(c.warnings.iter().any(|w| w.field == "fault_when"));
        assert!(c.traces.d_hat.iter().all(|v| v.abs() < 1e-12));
    }
}

check! {
    fn comparisons_joined_by_and_fire_when_the_last_of_them_comes_to_hold() {
        // On the paper's example before the fault: y = y_nominal and u2 = r2 = sin(0.4πt),
        // both in closed form. The first time found by a 1e-4 grid on the closed
        // form, then bisection: the comparisons' order does not matter.
        let y = crate::closed_form::Paper::y_nominal;
        let first = |holds: &dyn Fn(f64) -> bool, from: f64| {
            let mut k = 0;
            while !holds(from + k as f64 * 1e-4) {
                k += 1;
            }
            let (mut lo, mut hi) = (from + (k.max(1) - 1) as f64 * 1e-4, from + k as f64 * 1e-4);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if holds(mid) { hi = mid } else { lo = mid }
            }
            hi
        };
        let r2 = |t: f64| (0.4 * std::f64::consts::PI * t).sin();
        let cases: [(&str, &dyn Fn(f64) -> bool, f64); 4] = [
            // |y| first reaches 0.9 after t = 5 on the falling half-wave.
            ("t > 5 and abs(y) > 0.9", &|t| t > 5.0 && y(t).abs() > 0.9, 1e-10),
            ("abs(y) > 0.9 && t > 5", &|t| t > 5.0 && y(t).abs() > 0.9, 1e-10),
            // y > 0.5 already holds when u2 turns negative at t = 2.5.
            ("y > 0.5 and u2 < 0", &|t| y(t) > 0.5 && r2(t) < 0.0, 1e-10),
            // Entering the band |y| < 0.1 after t = 3 (|y(3)| is above it).
            ("abs(y) < 0.1 and t > 3", &|t| t > 3.0 && y(t).abs() < 0.1, 1e-10),
        ];
        for (cond, holds, tol) in cases {
            let got = run(&with(&[("fault_when", cond)])).metrics.triggered_fault_time.expect(cond);
            let want = first(holds, 0.0);
            assert!((got - want).abs() < tol, "{cond}: {got} vs {want}");
        }
        // A comparison that held, stopped, and holds again while the other holds:
        // y > 0.8 holds near 1.2 s and 6.2 s; with t > 4 it fires on the second rise.
        let got = run(&with(&[("fault_when", "y > 0.8 and t > 4")])).metrics.triggered_fault_time.unwrap();
        let want = first(&|t| t > 4.0 && y(t) > 0.8, 0.0);
        assert!((got - want).abs() < 1e-10 && got > 5.0, "{got} vs {want}");
        // Each part's error marks its own text.
        let errs = Design::build(&with(&[("fault_when", "y > 0.9 and x < 1")])).err().expect("an error");
        assert_eq!(errs[0].span, Some((12, 13)), "{errs:?}");
    }
}

check! {
    fn a_trigger_on_a_magnitude_fires_on_either_side() {
        // abs(y) > 0.9 with the references negated: y = −y_nominal of the paper's
        // example, which first reaches −0.9 where y_nominal first reaches 0.9
        // (y > 0.9 alone waits for the next, positive, swing).
        let neg = [("r1", "-sin(0.4*pi*t)"), ("r2", "-sin(0.4*pi*t)")];
        let y = crate::closed_form::Paper::y_nominal;
        let fires = |cond: &str| {
            let mut sets = neg.to_vec();
            sets.push(("fault_when", cond));
            run(&with(&sets)).metrics.triggered_fault_time
        };
        let t = fires("abs(y) > 0.9").expect("|y| reaches 0.9");
        assert!((y(t) - 0.9).abs() < 1e-11, "y_nominal(t*) − 0.9 = {:e}", y(t) - 0.9);
        assert!((0..11950).all(|k| y(k as f64 * 1e-4).abs() < 0.9));
        assert!(fires("y > 0.9").unwrap() > t + 2.0, "the positive swing comes a half period later");
        // Into a band from outside: |cos(0.4πt)| < 0.1 first at acos(0.1)/(0.4π).
        let band = run(&with(&[("r1", "cos(0.4*pi*t)"), ("fault_when", "abs(r1) < 0.1")]));
        let want = 0.1f64.acos() / (0.4 * std::f64::consts::PI);
        let got = band.metrics.triggered_fault_time.unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        // A magnitude below a negative level never holds: said at the level.
        let e = ftc_playground::condition::Condition::parse("abs(y) < -1").unwrap_err();
        assert!(e.message.contains("never negative"), "{}", e.message);
        let e = ftc_playground::condition::Condition::parse("abs(x) > 1").unwrap_err();
        assert_eq!(e.span, Some((4, 5)), "{e:?}");
    }
}

check! {
    fn a_limit_never_reached_is_the_linear_loop() {
        let a = run(&with(&[("u2_limit", "1000"), ("fault_time", "7.77")]));
        let b = run(&with(&[("fault_time", "7.77")]));
        for (p, q) in [(&a.traces.y, &b.traces.y), (&a.traces.u2, &b.traces.u2), (&a.traces.u2_applied, &b.traces.u2)] {
            let worst = p.iter().zip(q).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-10, "{worst:e}");
        }
        assert_eq!(a.metrics.saturated_time, Some(0.0));
        // A limit that is reached: the applied u2 never leaves ±U, and equals the
        // command wherever the command is inside.
        let s = run(&with(&[("u2_limit", "8")]));
        assert!(s.metrics.saturated_time.unwrap() > 0.0);
        for (c, a) in s.traces.u2.iter().zip(&s.traces.u2_applied) {
            assert!(a.abs() <= 8.0 + 1e-9);
            if c.abs() < 8.0 - 1e-9 {
                assert!((c - a).abs() < 1e-9, "command {c} applied {a}");
            }
        }
    }
}

/// FNV-1a over the bits of a sequence.
fn seq_hash(v: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in v {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

check! {
    fn the_noise_is_the_same_bits_natively_and_in_wasm() {
        // One constant for both targets: the generator uses + − × ÷ √ only.
        let v = ftc_playground::noise::gaussian(42, 10_000, 1.0);
        assert_eq!(seq_hash(&v), NOISE_HASH);
        // And it is Gaussian-like: mean ≈ 0, variance ≈ 1, a fourth moment ≈ 3.
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let kurt = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n / (var * var);
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.04 && (kurt - 3.0).abs() < 0.2, "{mean} {var} {kurt}");
        // The portable ln against the platform's, where both are exact enough.
        for x in [1e-300, 1e-10, 0.1, 0.5, 0.7071, 0.99999, 1.0] {
            let (a, b) = (ftc_playground::noise::portable_ln(x), x.ln());
            assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0), "ln {x}: {a} vs {b}");
        }
    }
}
const NOISE_HASH: u64 = 12320730236528881094;

check! {
    fn noisy_traces_agree_natively_and_in_wasm() {
        // No sinusoid (whose last bits differ between the platforms' libm): a
        // step reference, noise of RMS 0.05 held over 5 samples, a fault at 2.
        let sc = with(&[
            ("r1", "step(t-0.5)"), ("r2", "0.3"), ("noise_rms", "0.05"), ("noise_seed", "2026"),
            ("noise_dt", "0.005"), ("fault_time", "2"), ("t_end", "4"),
        ]);
        let tr = run(&sc).traces;
        let at = |k: usize| (tr.y[k], tr.u2[k], tr.d_hat[k]);
        for (k, want) in NOISY {
            let got = at(k);
            for (g, w) in [(got.0, want.0), (got.1, want.1), (got.2, want.2)] {
                assert!((g - w).abs() <= 1e-12 * w.abs().max(1.0), "sample {k}: {g} vs {w}");
            }
        }
    }
}
/// (sample, (y, u2, d̂)) as the native build computed them (commit of issue 11's
/// noise): the wasm build must agree to 1e-12.
const NOISY: [(usize, (f64, f64, f64)); 9] = [
    (0, (0.0, -5.4382857771837845, -0.05738285777183784)),
    (
        1,
        (
            -0.005161150556081175,
            -4.908603329816553,
            -0.05738285777183784,
        ),
    ),
    (
        100,
        (
            -0.029074849174564443,
            3.330300459645566,
            -0.02296578811326076,
        ),
    ),
    (
        1999,
        (1.1946897415654738, -1.830515509566991, 0.004389827199534036),
    ),
    (
        2000,
        (1.192982423955928, 0.21481910847506153, 0.022801704076223454),
    ),
    (
        2001,
        (0.21686229845035465, 98.17416492599024, 1.1018312179133),
    ),
    (
        2500,
        (1.3344363362641731, 5.352742066380102, 1.253861424099704),
    ),
    (
        3333,
        (1.4714232904492368, 11.080083986333563, 1.4432259453855405),
    ),
    (
        4000,
        (1.5277934726541917, 9.670011818784076, 1.4836071610524972),
    ),
];

check! {
    fn the_noise_share_matches_the_lyapunov_prediction() {
        // 200 s of held white noise on the paper's example: the measured RMS of
        // the noise's share in u2 and y within 5 % of the discrete Lyapunov
        // prediction (q/G2's high-frequency gain of 100 makes u2's share large).
        for (every, seed) in [("", "1"), ("0.01", "9")] {
            let sc = with(&[("noise_rms", "0.01"), ("noise_seed", seed), ("noise_dt", every), ("t_end", "200")]);
            let m = run(&sc).metrics.noise.expect("noise stats");
            let (pu, py) = (m.rms_u2_predicted.unwrap(), m.rms_y_predicted.unwrap());
            assert!((m.rms_u2_measured / pu - 1.0).abs() < 0.05, "u2 {} vs {pu}", m.rms_u2_measured);
            assert!((m.rms_y_measured / py - 1.0).abs() < 0.05, "y {} vs {py}", m.rms_y_measured);
            // Held white noise through a gain of about 100.
            assert!(pu > 50.0 * 0.01 && pu < 150.0 * 0.01, "{pu}");
        }
    }
}

check! {
    fn events_between_pieces_of_a_sample_act() {
        // A lightly damped q (ω = 100) at dt = 0.02 cuts each sample interval into
        // pieces; a fault and a repair inside one (10.01, 11.01) must act in the
        // hybrid run exactly as in the linear one (found by review: they did not).
        let base = [
            ("q", "1/(0.0001s^2+0.002s+1)"), ("dt", "0.02"), ("t_end", "12"),
            ("fault_time", "10.01"), ("repair_time", "11.01"),
        ];
        let linear = run(&with(&base));
        let mut limited = base.to_vec();
        limited.push(("u2_limit", "1e6"));
        let hybrid = run(&with(&limited));
        let worst = linear.traces.y.iter().zip(&hybrid.traces.y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{worst:e}");
        assert!(linear.metrics.max_error_uncompensated > 0.5);
    }
}

check! {
    fn a_watching_detector_over_the_linear_run_declares_what_the_hybrid_run_does() {
        // The same loop through the hybrid runs, forced by a limit u2 never
        // reaches: every crossing there is a root found on its own path. The
        // linear run's pass must find the same declarations, and its traces
        // (the noise an input of the kernel) the same samples. (The page's
        // wasm takes the hybrid path for both: there the check is of the
        // scenarios' own calibration only.)
        let cases: &[&[(&str, &str)]] = &[
            // Noise at every sample, the threshold at 1.5σ: episode after episode.
            &[("t_end", "3"), ("fault_time", "1.5"), ("noise_rms", "0.02"), ("noise_seed", "7"),
              ("detect_threshold", "0.03"), ("detect_dwell", "0.002")],
            // Held over 10 samples, no dwell, a reference step, a repair.
            &[("t_end", "3"), ("r1", "step(t-0.5)"), ("fault_time", "1.2345"), ("repair_time", "2.1"),
              ("noise_rms", "0.02"), ("noise_dt", "0.01"), ("detect_threshold", "0.03"), ("detect_dwell", "0")],
            // No noise: a mismatched G1 makes d̂ a sinusoid through the threshold.
            &[("t_end", "4"), ("r1", "sin(5*t)"), ("plant_g1", "1.3*(s+3)/((s+1)(s+2))"), ("fault_time", "2.5"),
              ("detect_threshold", "0.1"), ("detect_dwell", "0.05")],
            // A bias: d̂ jumps at the fault.
            &[("t_end", "2"), ("fault_mode", "bias"), ("fault_time", "1"), ("noise_rms", "0.01"),
              ("detect_threshold", "0.05"), ("detect_dwell", "0.02")],
            // A dwell that ends at a sample, where 1002·0.001 + 0.001 rounds below 1003·0.001.
            &[("t_end", "1.05"), ("fault_mode", "bias"), ("fault_value", "1"), ("fault_time", "1"),
              ("detect_threshold", "0.5"), ("detect_dwell", "0.003")],
            // Dwell and noise step alike, 5 samples: dwells end at noise steps, where the step acts first.
            &[("t_end", "10"), ("noise_rms", "0.02"), ("noise_seed", "11"), ("noise_dt", "0.005"), ("fault_time", "5"),
              ("detect_threshold", "0.04"), ("detect_dwell", "0.005")],
            // d̂(0) is not zero without noise (a biproper mismatch): the first noise value counts from t = 0.
            &[("t_end", "0.5"), ("plant_g1", "(s+3)/(s+2)"), ("r1", "1"), ("noise_rms", "1"), ("noise_seed", "3"),
              ("detect_threshold", "0.9"), ("detect_dwell", "0")],
        ];
        for case in cases {
            let linear = run(&with(case));
            let mut forced = case.to_vec();
            forced.push(("u2_limit", "1e9"));
            let hybrid = run(&with(&forced));
            let (a, b) = (linear.metrics.detection.clone().unwrap(), hybrid.metrics.detection.clone().unwrap());
            assert!(a.declarations.len() >= 2 || case.iter().any(|f| f.0 == "fault_mode"), "{case:?}: {:?}", a.declarations);
            assert_eq!(a.declarations.len(), b.declarations.len(), "{case:?}: {:?} vs {:?}", a.declarations, b.declarations);
            for (x, y) in a.declarations.iter().zip(&b.declarations) {
                assert!((x - y).abs() <= 1e-9, "{case:?}: declared at {x} vs {y}");
            }
            assert_eq!(a.false_alarms, b.false_alarms, "{case:?}");
            for name in ["y", "d_hat", "u2", "y_nominal"] {
                let (p, q) = (linear.traces.column(name).unwrap(), hybrid.traces.column(name).unwrap());
                let peak = q.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                let worst = p.iter().zip(q).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                assert!(worst <= 1e-11 * peak, "{case:?}: {name} differs by {worst:e}");
            }
        }
    }
}
