//! A table of tricky transfer functions typed as text. Every expected root,
//! gain and DC gain comes from a closed form written here (Butterworth poles
//! e^{jπ(2k+n−1)/(2n)}, roots of products we typed factor by factor) or from
//! mpmath, pasted as literals; none from the crate. Rows the code once got
//! wrong are in `fixed_rows`, with what they used to give.
//!
//! Tolerances are relative to each root's size (a root at 0 must be exactly
//! 0): 1e-10 for simple well-separated roots, 1e-6 for multiple roots (up to
//! 8-fold; a k-fold root of a polynomial with rounded coefficients is only
//! determined to eps^(1/k) unless it is recognised as multiple), and κ·u
//! times a margin where the roots' condition number κ (Σ|a_i||r|^i / |r p'(r)|,
//! computed with sympy) forces more.

use ftc_playground::analysis::analyze;
use ftc_playground::tf::parse;
use nalgebra::Complex;
use std::f64::consts::PI;

type C = Complex<f64>;

struct Row {
    text: String,
    poles: Vec<C>,
    zeros: Vec<C>,
    /// |got − want| ≤ tol·|want| for every root.
    tol: f64,
    gain: f64,
    /// `None`: the DC gain follows from gain and roots; `Some(v)`: stated.
    dc: Option<Option<f64>>,
    dc_tol: f64,
    cancelled: usize,
    hidden: usize,
    near: usize,
    /// parse + analyze must take less than this natively.
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    budget_ms: u64,
    gain_tol: f64,
}

fn row(text: impl Into<String>, poles: Vec<C>, zeros: Vec<C>, tol: f64) -> Row {
    Row {
        text: text.into(),
        poles,
        zeros,
        tol,
        gain: 1.0,
        dc: None,
        dc_tol: 1e-12,
        cancelled: 0,
        hidden: 0,
        near: 0,
        // A bound that catches a runaway, not a slow machine (the analysis takes about a millisecond).
        budget_ms: 1000,
        gain_tol: 1e-12,
    }
}

impl Row {
    fn gain(mut self, k: f64) -> Row {
        self.gain = k;
        self
    }
    /// The zpk gain to a tolerance (a cancellation within tolerance moves it).
    fn gain_within(mut self, k: f64, tol: f64) -> Row {
        self.gain = k;
        self.gain_tol = tol;
        self
    }
    fn dc(mut self, v: Option<f64>, tol: f64) -> Row {
        self.dc = Some(v);
        self.dc_tol = tol;
        self
    }
    fn cancelled(mut self, n: usize) -> Row {
        self.cancelled = n;
        self
    }
    fn hidden(mut self, n: usize) -> Row {
        self.hidden = n;
        self
    }
    fn near(mut self, n: usize) -> Row {
        self.near = n;
        self
    }
    fn slow(mut self) -> Row {
        if cfg!(debug_assertions) {
            self.budget_ms = 10_000;
        }
        self
    }
    /// G(0) = k Π(−z)/Π(−p), infinite with a pole at 0.
    fn expected_dc(&self) -> Option<f64> {
        if let Some(v) = self.dc {
            return v;
        }
        if self.poles.iter().any(|p| p.norm() == 0.0) {
            return None;
        }
        let num: C = self.zeros.iter().map(|z| -z).product();
        let den: C = self.poles.iter().map(|p| -p).product();
        Some(self.gain * (num / den).re)
    }
}

fn re(x: f64) -> C {
    C::new(x, 0.0)
}
fn pair(a: f64, b: f64) -> Vec<C> {
    vec![C::new(a, b), C::new(a, -b)]
}
fn rep(r: C, m: usize) -> Vec<C> {
    vec![r; m]
}
fn reals(v: &[f64]) -> Vec<C> {
    v.iter().map(|&x| re(x)).collect()
}
fn cat(parts: &[Vec<C>]) -> Vec<C> {
    parts.concat()
}
/// Roots of s^n = −1: e^{jπ(2k+1)/n}.
fn roots_of_minus_one(n: usize) -> Vec<C> {
    (0..n)
        .map(|k| C::from_polar(1.0, PI * (2 * k + 1) as f64 / n as f64))
        .collect()
}
/// Butterworth poles e^{jπ(2k+n−1)/(2n)}, k = 1..n.
fn butterworth_poles(n: usize) -> Vec<C> {
    (1..=n)
        .map(|k| C::from_polar(1.0, PI * (2 * k + n - 1) as f64 / (2 * n) as f64))
        .collect()
}
/// The Butterworth denominator as typed by hand: one quadratic
/// s² − 2cos(θ_k)s + 1 per pair, θ_k from the same closed form, and (s+1) for odd n.
fn butterworth_text(n: usize) -> String {
    let mut t = String::from("1/(");
    for k in 1..=n / 2 {
        let theta = PI * (2 * k + n - 1) as f64 / (2 * n) as f64;
        t.push_str(&format!("(s^2+{}s+1)", -2.0 * theta.cos()));
    }
    if n % 2 == 1 {
        t.push_str("(s+1)");
    }
    t.push(')');
    t
}
/// (s+1)(s+2)…(s+k): integer coefficients, exact in f64 up to k = 17.
fn wilkinson_text(k: usize) -> String {
    (1..=k).map(|i| format!("(s+{i})")).collect()
}

fn rows() -> Vec<Row> {
    let j = |b: f64| pair(0.0, b);
    let mut v = vec![
        // s^4 = −1: four simple roots 90° apart on the unit circle, two in the RHP.
        row("1/(s^4+1)", roots_of_minus_one(4), vec![], 1e-10),
        row("1/((s^2+1)(s^2+4))", cat(&[j(1.0), j(2.0)]), vec![], 1e-10),
        row("1/(s^6+1)", roots_of_minus_one(6), vec![], 1e-10),
        // Six of seven equal factors cancel; what is left is a simple root.
        row("(s+1)^6/(s+1)^7", vec![re(-1.0)], vec![], 1e-10).cancelled(6),
        row("1/(s+1)^6", rep(re(-1.0), 6), vec![], 1e-6),
        // Zeros −0.01 ± j√2.5e-15 = −0.01 ± 5e-8j, 5e-6 (relative) from the pole:
        // near, not cancelled. fl(0.01)² carries an error of ~2e-20, which moves
        // the imaginary part by ~5e-14 (mpmath on the rounded coefficients:
        // 4.99999466e-8): 5e-12 of |z|, so 1e-9. DC (1e-4+2.5e-15)/0.01.
        row(
            "((s+0.01)^2+2.5e-15)/((s+0.01)(s+1))",
            reals(&[-0.01, -1.0]),
            pair(-0.01, 5e-8),
            1e-9,
        )
        .dc(Some(0.01000000000025), 1e-12)
        .near(1),
        // A RHP zero 2e-8 from a LHP pole: never cancelled; DC −1e-8/1e-8.
        row(
            "(s-1e-8)/((s+1e-8)(s+1))",
            reals(&[-1e-8, -1.0]),
            reals(&[1e-8]),
            1e-10,
        ),
        // (1e-8 s + 1)²; monic s² + 2e8 s + 1e16, exactly (s+1e8)² in f64 (mpmath).
        row(
            "1/(1e-16s^2+2e-8s+1)",
            rep(re(-1e8), 2),
            vec![],
            1e-6,
        )
        .gain(1e16),
        // Butterworth typed expanded, coefficients from mpmath (20 digits) of Π(s − p_k).
        row(
            "1/(s^4 + 2.6131259297527530557s^3 + 3.4142135623730950488s^2 + 2.6131259297527530557s + 1)",
            butterworth_poles(4),
            vec![],
            1e-10,
        ),
        row(
            "1/(s^5 + 3.2360679774997896964s^4 + 5.2360679774997896964s^3 + 5.2360679774997896964s^2 + 3.2360679774997896964s + 1)",
            butterworth_poles(5),
            vec![],
            1e-10,
        ),
        row(
            "1/(s^8 + 5.1258308954830123576s^7 + 13.137071184544090178s^6 + 21.846150969207626746s^5 \
             + 25.688355931461275404s^4 + 21.846150969207626746s^3 + 13.137071184544090178s^2 \
             + 5.1258308954830123576s + 1)",
            butterworth_poles(8),
            vec![],
            1e-10,
        ),
    ];
    // Simple roots at least π/10 apart on the unit circle: well conditioned.
    for n in 4..=10 {
        v.push(row(
            butterworth_text(n),
            butterworth_poles(n),
            vec![],
            1e-10,
        ));
    }
    for k in 2..=8 {
        for c in [1.0, 0.3, 3.7] {
            let text = format!("1/(s+{c})^{k}");
            let dc = 1.0 / f64::powi(c, k as i32);
            v.push(row(text, rep(re(-c), k), vec![], 1e-6).dc(Some(dc), 1e-12));
        }
    }
    v.extend([
        // Sixteen decades: each coefficient is dominated by one product, so every
        // root is determined to a few ulps of itself.
        row(
            "1/((s+1e-8)(s+1e-4)(s+1)(s+1e4)(s+1e8))",
            reals(&[-1e-8, -1e-4, -1.0, -1e4, -1e8]),
            vec![],
            1e-10,
        ),
        row(
            "(s+1e-6)(s+1e6)/((s+1e-3)(s+1)(s+1e3))",
            reals(&[-1e-3, -1.0, -1e3]),
            reals(&[-1e-6, -1e6]),
            1e-10,
        ),
        // 1e-3 apart: κ = 8.0e6, κu = 9e-10; 1e-7 leaves a margin of 100.
        row(
            "1/((s+1)(s+1.001)(s+1.002))",
            reals(&[-1.0, -1.001, -1.002]),
            vec![],
            1e-7,
        ),
        // 0.5 % apart: κ = 6.6e7, κu = 7e-9; 1e-6.
        row(
            "1/((s+2)(s+2.01)(s+2.02)(s+2.03))",
            reals(&[-2.0, -2.01, -2.02, -2.03]),
            vec![],
            1e-6,
        ),
        // ζ = 0.005: −0.005 ± j√(1 − 0.005²), simple roots 2 apart.
        row(
            "1/(s^2+0.01s+1)",
            pair(-0.005, (1.0f64 - 0.005 * 0.005).sqrt()),
            vec![],
            1e-10,
        ),
        // Zeros on the axis: not minimum phase; 0.5 % from the poles, not near.
        row(
            "(s^2+1)/(s^2+0.01s+1)",
            pair(-0.005, (1.0f64 - 0.005 * 0.005).sqrt()),
            j(1.0),
            1e-10,
        ),
        // Damping 1e-13: still stable, the real part must not be rounded to 0.
        row("1/(s^2+2e-13s+1)", pair(-1e-13, 1.0), vec![], 1e-10),
        row(
            "(s+1)/(s(s^2+9))",
            cat(&[vec![re(0.0)], j(3.0)]),
            reals(&[-1.0]),
            1e-10,
        ),
    ]);
    // Exact integer coefficients, so only the root finder's arithmetic counts:
    // κ (sympy) = 1.4e2, 3.2e3, 8.4e4, 2.3e6, 6.5e7, 1.1e10 for k = 4, 6, 8, 10, 12, 15;
    // tolerance ≥ 10 κu, at least 1e-10.
    for (k, tol) in [
        (4, 1e-10),
        (6, 1e-10),
        (8, 1e-10),
        (10, 3e-9),
        (12, 1e-7),
        (15, 1e-5),
    ] {
        let poles: Vec<C> = (1..=k).map(|i| re(-(i as f64))).collect();
        v.push(row(
            format!("1/({})", wilkinson_text(k)),
            poles,
            vec![],
            tol,
        ));
    }
    v.extend([
        row(
            format!("(s+1.5)(s+2.5)/({})", wilkinson_text(8)),
            (1..=8).map(|i| re(-(i as f64))).collect(),
            reals(&[-1.5, -2.5]),
            1e-10,
        ),
        // Roots at 0 are split off exactly.
        row(
            "(s+2)/(s^3(s+1))",
            reals(&[0.0, 0.0, 0.0, -1.0]),
            reals(&[-2.0]),
            1e-10,
        ),
        row(
            "s^3/((s+1)(s+2)(s+3))",
            reals(&[-1.0, -2.0, -3.0]),
            reals(&[0.0, 0.0, 0.0]),
            1e-10,
        ),
        row(
            "s^2(s+5)/(s+1)^3",
            rep(re(-1.0), 3),
            reals(&[0.0, 0.0, -5.0]),
            1e-6,
        ),
        // Double complex pair and a simple pole: DC 1/(5²·3).
        row(
            "1/(((s+2)^2+1)^2(s+3))",
            cat(&[pair(-2.0, 1.0), pair(-2.0, 1.0), vec![re(-3.0)]]),
            vec![],
            1e-6,
        ),
        // Four-fold undamped pair: not stable.
        row(
            "1/(s^2+1)^4",
            cat(&[j(1.0), j(1.0), j(1.0), j(1.0)]),
            vec![],
            1e-6,
        ),
        row(
            "(s+0.5)^4/((s+1)(s+2)(s+3)(s+4)(s+5))",
            reals(&[-1.0, -2.0, -3.0, -4.0, -5.0]),
            rep(re(-0.5), 4),
            1e-6,
        ),
        // Cancellations.
        row(
            "(s^2+2s+5)/((s^2+2s+5)(s+1))",
            vec![re(-1.0)],
            vec![],
            1e-10,
        )
        .cancelled(2),
        row("(s-2)/((s-2)(s+5))", vec![re(-5.0)], vec![], 1e-10)
            .cancelled(1)
            .hidden(1),
        row(
            "(s^2-2s+5)/((s^2-2s+5)(s+1))",
            vec![re(-1.0)],
            vec![],
            1e-10,
        )
        .cancelled(2)
        .hidden(2),
        // A cancelled integrator is hidden and not asymptotically stable (Re ≥ 0).
        row("s/(s(s+1))", vec![re(-1.0)], vec![], 1e-10)
            .cancelled(1)
            .hidden(1),
        // Three of five: what is left is still a double root.
        row(
            "(s+2)^3/((s+2)^5(s+1))",
            cat(&[rep(re(-2.0), 2), vec![re(-1.0)]]),
            vec![],
            1e-6,
        )
        .cancelled(3),
        // 0.3 is inexact, so both triple and 4-fold roots are rings until
        // recognised; the remainder inherits the multiple roots' accuracy.
        row("(s+0.3)^3/(s+0.3)^4", vec![re(-0.3)], vec![], 1e-6).cancelled(3),
        row("(s+1)^2(s+2)/(s+1)", vec![], reals(&[-1.0, -2.0]), 1e-10).cancelled(1),
        // 1e-8 apart is inside the documented 1e-7 cancellation tolerance: the
        // pair goes. The DC gain is the unreduced function's, 1.00000001/3, to
        // 1e-9, and the remaining pole the typed -3 (the denominator is rebuilt
        // from the factors' roots; tf_engine checks its coefficients).
        row("(s+1.00000001)/((s+1)(s+3))", vec![re(-3.0)], vec![], 1e-12)
            .gain_within(1.0, 5e-8)
            .cancelled(1)
            .dc(Some(1.00000001 / 3.0), 1e-9),
        // 1e-6 and 5e-4 apart: kept, reported as near.
        row(
            "(s+1.000001)/((s+1)(s+3))",
            reals(&[-1.0, -3.0]),
            reals(&[-1.000001]),
            1e-10,
        )
        .near(1),
        row(
            "(s+1.0005)/((s+1)(s+3))",
            reals(&[-1.0, -3.0]),
            reals(&[-1.0005]),
            1e-10,
        )
        .near(1),
        // Constant, zero, improper, polynomial, biproper.
        row("5", vec![], vec![], 1e-10).gain(5.0),
        row("0", vec![], vec![], 1e-10).gain(0.0),
        row("s^2/(s+1)", vec![re(-1.0)], reals(&[0.0, 0.0]), 1e-10),
        row("(s+1)^3", vec![], rep(re(-1.0), 3), 1e-6),
        row("-3(s-1)/(s+1)", vec![re(-1.0)], reals(&[1.0]), 1e-10).gain(-3.0),
        row("(2s+1)/(s+3)", vec![re(-3.0)], reals(&[-0.5]), 1e-10).gain(2.0),
        // Extreme gains.
        row("1e-12/(s+1e-6)", vec![re(-1e-6)], vec![], 1e-10).gain(1e-12),
        row(
            "(1e6 s + 1)/(1e-6 s + 1)",
            vec![re(-1e6)],
            reals(&[-1e-6]),
            1e-10,
        )
        .gain(1e12),
        row("1e300/(s+1)", vec![re(-1.0)], vec![], 1e-10).gain(1e300),
        // A tiny but real leading coefficient stays: a zero at −1e20.
        row("(1e-20s+1)/(s+1)", vec![re(-1.0)], reals(&[-1e20]), 1e-10).gain(1e-20),
    ]);
    // s^n = ±1 on the unit circle: simple roots 2π/n apart.
    for n in [3, 5, 8, 10, 12] {
        v.push(row(
            format!("1/(s^{n}+1)"),
            roots_of_minus_one(n),
            vec![],
            1e-10,
        ));
    }
    let unity: Vec<C> = (0..7)
        .map(|k| C::from_polar(1.0, 2.0 * PI * k as f64 / 7.0))
        .collect();
    v.push(row("1/(s^7-1)", unity, vec![], 1e-10));
    // s^4 + 4 = (s² + 2s + 2)(s² − 2s + 2).
    v.push(row(
        "1/(s^4+4)",
        cat(&[pair(-1.0, 1.0), pair(1.0, 1.0)]),
        vec![],
        1e-10,
    ));
    v.extend([
        // More multiple roots, all at 1e-6: complex, unstable, at extreme
        // scales, two at once, and past 8-fold where the code claims to
        // recognise them still (unrecognised, a 12-fold root is a ring of
        // radius eps^(1/12) ≈ 5 %).
        row(
            "1/((s+0.3)^2+0.49)^4",
            cat(&[rep(C::new(-0.3, 0.7), 4), rep(C::new(-0.3, -0.7), 4)]),
            vec![],
            1e-6,
        ),
        // 0.3² + 0.7² = 0.58.
        row(
            "1/((s^2+0.6s+0.58)^5)",
            cat(&[rep(C::new(-0.3, 0.7), 5), rep(C::new(-0.3, -0.7), 5)]),
            vec![],
            1e-6,
        ),
        row(
            "1/(s^2+0.2s+1)^3",
            cat(&[
                rep(C::new(-0.1, 0.99f64.sqrt()), 3),
                rep(C::new(-0.1, -0.99f64.sqrt()), 3),
            ]),
            vec![],
            1e-6,
        ),
        // Damping 5e-11 on a double pair: stable.
        row(
            "1/(s^2+1e-10s+1)^2",
            cat(&[rep(C::new(-5e-11, 1.0), 2), rep(C::new(-5e-11, -1.0), 2)]),
            vec![],
            1e-6,
        ),
        row(
            "1/((s^2+1)^2(s^2+4)^2)",
            cat(&[j(1.0), j(1.0), j(2.0), j(2.0)]),
            vec![],
            1e-6,
        ),
        row("1/(s-0.3)^5", rep(re(0.3), 5), vec![], 1e-6),
        row("1/(s+0.1)^8", rep(re(-0.1), 8), vec![], 1e-6),
        row("1/(s+7.3)^8", rep(re(-7.3), 8), vec![], 1e-6),
        row(
            "1/((s+0.3)^4(s+3.7)^4)",
            cat(&[rep(re(-0.3), 4), rep(re(-3.7), 4)]),
            vec![],
            1e-6,
        ),
        row(
            "1/((s+1)^4(s+2)^4)",
            cat(&[rep(re(-1.0), 4), rep(re(-2.0), 4)]),
            vec![],
            1e-6,
        ),
        row("1/(s+1e-8)^2", rep(re(-1e-8), 2), vec![], 1e-6),
        row("1/(s^2+2e-9s+1e-18)", rep(re(-1e-9), 2), vec![], 1e-6),
        row("1/(s+1e8)^3", rep(re(-1e8), 3), vec![], 1e-6),
        row(
            "1/((s+1e-3)^3(s+1e3)^3)",
            cat(&[rep(re(-1e-3), 3), rep(re(-1e3), 3)]),
            vec![],
            1e-6,
        ),
        row("1/(s+0.3)^12", rep(re(-0.3), 12), vec![], 1e-6),
        row("1/(s+1)^16", rep(re(-1.0), 16), vec![], 1e-6),
        // The degree limit, 40: ~10 ms optimised but ~90 ms unoptimised, too
        // near 100 ms for a stable check under `cargo test`, so 1 s there.
        row("1/(s+1)^40", rep(re(-1.0), 40), vec![], 1e-6).slow(),
        row("(s+1)^40/(s+1)^40", vec![], vec![], 1e-10)
            .cancelled(40)
            .slow(),
        row(
            "(s^2+2s+2)^3/(s+1)^7",
            rep(re(-1.0), 7),
            cat(&[rep(C::new(-1.0, 1.0), 3), rep(C::new(-1.0, -1.0), 3)]),
            1e-6,
        ),
        // All-pass: zeros mirror the poles, not minimum phase, |G| = 1, DC 1.
        row(
            "(s-0.3)^4/(s+0.3)^4",
            rep(re(-0.3), 4),
            rep(re(0.3), 4),
            1e-6,
        ),
        // A simple root 1e-3 from a triple one: κ = Σ|a_i||r|^i/|r p'(r)| =
        // 16/1e-9 = 1.6e10, κu = 1.8e-6 (mpmath on the rounded coefficients:
        // −1.00099955), so 1e-5.
        row(
            "1/((s+1)^3(s+1.001))",
            cat(&[rep(re(-1.0), 3), vec![re(-1.001)]]),
            vec![],
            1e-5,
        ),
        // 1e-7 apart: κ ≈ 12/1e-7, κu = 1.3e-8 (mpmath on the rounded
        // coefficients: −1.0000001043 and −0.9999999957), so 1e-7.
        row(
            "1/((s+1)(s+1.0000001)(s+2))",
            reals(&[-1.0, -1.0000001, -2.0]),
            vec![],
            1e-7,
        ),
        // Wilkinson's 10 scaled by 0.1 (κ as for k = 10, 2.3e6) with rounded
        // coefficients: κu = 2.6e-10, so 3e-9.
        row(
            "1/((s+0.1)(s+0.2)(s+0.3)(s+0.4)(s+0.5)(s+0.6)(s+0.7)(s+0.8)(s+0.9)(s+1))",
            (1..=10).map(|i| re(-0.1 * i as f64)).collect(),
            vec![],
            3e-9,
        ),
        // More cancellations: multiple, complex multiple, at 0, RHP, on the axis.
        row("(s+0.3)^7/(s+0.3)^8", vec![re(-0.3)], vec![], 1e-6).cancelled(7),
        row("(s+1)^8/((s+1)^8(s+2))", vec![re(-2.0)], vec![], 1e-6).cancelled(8),
        row("(s+3)^5/(s+3)^5", vec![], vec![], 1e-10).cancelled(5),
        row("(s+2)^10/(s+2)^12", rep(re(-2.0), 2), vec![], 1e-6).cancelled(10),
        row("(s^2+2s+5)^2/(s^2+2s+5)^3", pair(-1.0, 2.0), vec![], 1e-6).cancelled(4),
        row("(s+1e-8)/(s+1e-8)", vec![], vec![], 1e-10).cancelled(1),
        row("s^2/s", vec![], reals(&[0.0]), 1e-10)
            .cancelled(1)
            .hidden(1),
        row("s/(s^2)", vec![re(0.0)], vec![], 1e-10)
            .cancelled(1)
            .hidden(1),
        row("s^3/s^5", reals(&[0.0, 0.0]), vec![], 1e-10)
            .cancelled(3)
            .hidden(3),
        row("(s^2-1)/(s-1)", vec![], reals(&[-1.0]), 1e-10)
            .cancelled(1)
            .hidden(1),
        row("(s-1)^3/((s-1)^3(s+1))", vec![re(-1.0)], vec![], 1e-6)
            .cancelled(3)
            .hidden(3),
        // An undamped pair cancelled is hidden (Re = 0) ...
        row("(s^2+1)/((s^2+1)(s+1))", vec![re(-1.0)], vec![], 1e-10)
            .cancelled(2)
            .hidden(2),
        // ... and one of two kept: zeros on the axis, not minimum phase.
        row("(s^2+1)^2/((s^2+1)(s+1)^3)", rep(re(-1.0), 3), j(1.0), 1e-6)
            .cancelled(2)
            .hidden(2),
        // One factor of −0.3 cancels; the other zero is 3.3e-7 from −0.3000001:
        // kept and near. The denominator's roots 1e-7 apart have κu ≈ 1.3e-9
        // (relative), so 1e-8. DC 0.3/0.3000001 from the roots.
        row(
            "(s+0.3)^2/((s+0.3)(s+0.3000001))",
            vec![re(-0.3000001)],
            vec![re(-0.3)],
            1e-8,
        )
        .cancelled(1)
        .near(1),
        // Algebra in the text.
        row("1/(s+1) - 1/(s+1)", vec![], vec![], 1e-10).gain(0.0),
        row("1/(1/(s+1))", vec![], reals(&[-1.0]), 1e-10),
        // 1/(s+1) + 1/(s+2) = (2s+3)/((s+1)(s+2)).
        row(
            "1/(s+1)+1/(s+2)",
            reals(&[-1.0, -2.0]),
            reals(&[-1.5]),
            1e-10,
        )
        .gain(2.0),
        // 0.1 + 0.2 − 0.3 is 5.6e-17 in f64: rounding noise of a cancellation, dropped.
        row("(0.1s+0.2s-0.3s+1)/(s+1)", vec![re(-1.0)], vec![], 1e-10),
        row("(s+1)^2-(s^2+2s)", vec![], vec![], 1e-10),
    ]);
    v.extend(fixed_rows());
    v
}

/// Rows that once failed, each with what it used to give: stable deflation of
/// large common roots, a monic denominator, near-cancellations across the axis.
fn fixed_rows() -> Vec<Row> {
    // Chains of distinct real poles typed factor by factor: the roots come from
    // the factors, exact, where the expanded polynomial's rounding merged some
    // into a false multiple root (issue 22, item 5).
    let chain = |roots: Vec<f64>| {
        let text: String = roots.iter().map(|r| format!("(s+{r})")).collect();
        row(format!("1/({text})"), roots.iter().map(|&r| re(-r)).collect(), vec![], 1e-15)
    };
    let mut fixed = vec![
        // Got a 4-fold pole at −13.708 for −12, −13, −14, −15.
        chain((1..=20).map(f64::from).collect()),
        // Got a 3-fold pole at −148.8 for −130, −140, −150.
        chain((0..15).map(|i| 100.0 + 10.0 * f64::from(i)).collect()),
        // Got −1.05 and −1.1 merged into one double pole.
        chain([1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.35, 1.4, 1.45, 1.5, 1.55].to_vec()),
        // Factors of a sum keep the sum's own roots; a power repeats its base's.
        row("(s^2+2s+5)^3/((s+1)(s+2)^2)", reals(&[-1.0, -2.0, -2.0]), cat(&[pair(-1.0, 2.0), pair(-1.0, 2.0), pair(-1.0, 2.0)]), 1e-15),
    ];
    fixed.extend(vec![
        // A common factor is divided out from the highest power down (forward
        // deflation), unstable for a root larger than those that stay: rounding
        // grows by 100/0.1 per coefficient. Want 1/(s+0.1)^3; got the constant
        // term 0.000999999971 (DC 1000.0000289) and poles −0.10015 ± 0.00027j,
        // −0.09969 (3e-3 off).
        row("(s+100)/((s+100)(s+0.1)^3)", rep(re(-0.1), 3), vec![], 1e-6).cancelled(1),
        // The same at 1000: the division moves the value by more than 1e-6, so
        // the guard refuses it: got (s + 1000)/(s^4 + 1000.6 s^3 + …), the pair
        // reported as a near-cancellation (−1000, −1000), nothing cancelled.
        row(
            "(s+1000)/((s+1000)(s+0.1)(s+0.2)(s+0.3))",
            reals(&[-0.1, -0.2, -0.3]),
            vec![],
            1e-10,
        )
        .cancelled(1),
        // The denominator is documented monic, but normalisation multiplies by
        // 1/lead, and 49·fl(1/49) = 0.9999999999999999: den [0.9999999999999999,
        // 0.0204…], printed "0.0204…/(1 s + 0.0204…)".
        row("1/(49s+1)", vec![re(-1.0 / 49.0)], vec![], 1e-10).gain(1.0 / 49.0),
        // The field's contract: "[zero, pole] pairs within 0.1 % of each other
        // that were not cancelled". Zero j against pole −0.0005 + 0.99999987j
        // (5e-4 apart) is not reported: a zero on or right of the axis is never
        // compared with a LHP pole, for near-cancellation either.
        row(
            "(s^2+1)/((s^2+0.001s+1)(s+2))",
            cat(&[
                pair(-0.0005, (1.0f64 - 0.0005 * 0.0005).sqrt()),
                vec![re(-2.0)],
            ]),
            pair(0.0, 1.0),
            1e-10,
        )
        .near(1),
        // A lightly damped non-minimum-phase pair mirrored on a stable one,
        // 1e-4 apart (relative).
        row(
            "(s^2-0.0001s+1)/((s^2+0.0001s+1)(s+1))",
            cat(&[
                pair(-0.00005, (1.0f64 - 0.00005 * 0.00005).sqrt()),
                vec![re(-1.0)],
            ]),
            pair(0.00005, (1.0f64 - 0.00005 * 0.00005).sqrt()),
            1e-10,
        )
        .near(1),
    ]);
    fixed
}

fn rel(got: C, want: C) -> f64 {
    let d = (got - want).norm();
    if want.norm() == 0.0 {
        if d == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        d / want.norm()
    }
}

/// Matches expected to computed roots one to one, closest pairs first.
fn match_roots(what: &str, got: &[[f64; 2]], want: &[C], tol: f64, errs: &mut Vec<String>) {
    let got: Vec<C> = got.iter().map(|r| C::new(r[0], r[1])).collect();
    if got.len() != want.len() {
        errs.push(format!(
            "{} {what}, want {}: {got:?}",
            got.len(),
            want.len()
        ));
        return;
    }
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, w) in want.iter().enumerate() {
        for (k, g) in got.iter().enumerate() {
            pairs.push((rel(*g, *w), i, k));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut wi, mut gk) = (vec![false; want.len()], vec![false; got.len()]);
    for (d, i, k) in pairs {
        if wi[i] || gk[k] {
            continue;
        }
        wi[i] = true;
        gk[k] = true;
        if !(d <= tol) {
            errs.push(format!(
                "{what}: {} found as {} (relative error {d:e} > {tol:e})",
                want[i], got[k]
            ));
        }
        // A real polynomial's real root comes back real, not with noise.
        if want[i].im == 0.0 && got[k].im != 0.0 {
            errs.push(format!("{what}: real {} found as {}", want[i], got[k]));
        }
    }
    // Complex roots come in exact conjugate pairs.
    let mut up: Vec<C> = got.iter().filter(|r| r.im > 0.0).copied().collect();
    let mut down: Vec<C> = got
        .iter()
        .filter(|r| r.im < 0.0)
        .map(|r| r.conj())
        .collect();
    let key = |a: &C, b: &C| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im));
    up.sort_by(key);
    down.sort_by(key);
    if up != down {
        errs.push(format!("{what} not in exact conjugate pairs: {got:?}"));
    }
}

/// Native only: the best of three runs, so a loaded machine does not fail a
/// row that is fast on its own.
#[cfg(not(target_arch = "wasm32"))]
fn timing(r: &Row) -> Option<String> {
    let budget = std::time::Duration::from_millis(r.budget_ms);
    let mut best = std::time::Duration::MAX;
    for _ in 0..3 {
        let start = std::time::Instant::now();
        let _ = parse(&r.text).map(|g| analyze(&g));
        best = best.min(start.elapsed());
        if best < budget {
            return None;
        }
    }
    Some(format!("took {best:?}, more than {budget:?}"))
}

fn check_row(r: &Row) -> Result<(), String> {
    let g = parse(&r.text).map_err(|e| format!("does not parse: {e}"))?;
    let a = analyze(&g);
    let mut errs = Vec::new();
    #[cfg(not(target_arch = "wasm32"))]
    errs.extend(timing(r));
    match_roots("poles", &a.poles, &r.poles, r.tol, &mut errs);
    match_roots("zeros", &a.zeros, &r.zeros, r.tol, &mut errs);
    if a.den.len() != r.poles.len() + 1 || a.den[0] != 1.0 {
        errs.push(format!(
            "denominator {:?}: want monic of degree {}",
            a.den,
            r.poles.len()
        ));
    }
    if a.num.len() != r.zeros.len() + 1 {
        errs.push(format!(
            "numerator {:?}: want degree {}",
            a.num,
            r.zeros.len()
        ));
    }
    let rd = if r.gain == 0.0 {
        0
    } else {
        r.poles.len() as i64 - r.zeros.len() as i64
    };
    if a.relative_degree != rd {
        errs.push(format!("relative degree {}, want {rd}", a.relative_degree));
    }
    let stable = r.poles.iter().all(|p| p.re < 0.0);
    if a.stable != stable {
        errs.push(format!("stable {}, want {stable}", a.stable));
    }
    let mp = r.zeros.iter().all(|z| z.re < 0.0);
    if a.minimum_phase != mp {
        errs.push(format!("minimum_phase {}, want {mp}", a.minimum_phase));
    }
    if !((a.gain - r.gain).abs() <= r.gain_tol * r.gain.abs()) {
        errs.push(format!("gain {}, want {}", a.gain, r.gain));
    }
    let dc_ok = match (a.dc_gain, r.expected_dc()) {
        (None, None) => true,
        (Some(x), Some(y)) => (x - y).abs() <= r.dc_tol * y.abs(),
        _ => false,
    };
    if !dc_ok {
        errs.push(format!(
            "dc_gain {:?}, want {:?}",
            a.dc_gain,
            r.expected_dc()
        ));
    }
    if a.cancelled.len() != r.cancelled {
        errs.push(format!("cancelled {:?}, want {}", a.cancelled, r.cancelled));
    }
    if a.hidden_unstable.len() != r.hidden {
        errs.push(format!(
            "hidden_unstable {:?}, want {}",
            a.hidden_unstable, r.hidden
        ));
    }
    if a.near_cancellations.len() != r.near {
        errs.push(format!(
            "near_cancellations {:?}, want {}",
            a.near_cancellations, r.near
        ));
    }
    if errs.is_empty() {
        Ok(())
    } else {
        Err(errs.join("; "))
    }
}

check! {
    fn every_row_of_the_table_holds() {
        let rows = rows();
        let fails: Vec<String> = rows
            .iter()
            .filter_map(|r| check_row(r).err().map(|e| format!("{}: {e}", r.text)))
            .collect();
        assert!(fails.is_empty(), "{} of {} rows fail:\n{}", fails.len(), rows.len(), fails.join("\n"));
    }
}

check! {
    fn the_table_is_large() {
        assert!(rows().len() >= 45);
    }
}

check! {
    fn the_checker_rejects_wrong_answers() {
        // The regime must be able to fail: a root off by 1e-4, a missing root,
        // a wrong stability, DC gain or cancellation count are each caught.
        let wrong = [
            row("1/(s+1)", vec![re(-1.0001)], vec![], 1e-10),
            row("1/(s+1)^2", vec![re(-1.0)], vec![], 1e-6),
            row("1/(s^2+1)", pair(-1e-9, 1.0), vec![], 1e-6),
            row("2/(s+1)", vec![re(-1.0)], vec![], 1e-10),
            row("(s+1)/((s+1)(s+2))", vec![re(-2.0)], vec![], 1e-10),
            row("(s+1)/(s+2)", vec![re(-2.0)], reals(&[-1.0]), 1e-10).dc(Some(0.5001), 1e-12),
        ];
        for r in wrong {
            assert!(check_row(&r).is_err(), "{} accepted a wrong answer", r.text);
        }
    }
}
