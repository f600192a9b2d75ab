//! Responses derived by partial fractions, independent of the crate's state
//! space and matrix exponential: a rational H = k·Π(s − z)/Π(s − p) with
//! simple real poles, driven from rest.

/// Residue factor H(s)(s − p_i) at s = p_i.
fn residue(k: f64, zeros: &[f64], poles: &[f64], i: usize) -> f64 {
    let p = poles[i];
    let num: f64 = zeros.iter().map(|z| p - z).product();
    let den: f64 = poles
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != i)
        .map(|(_, q)| p - q)
        .product();
    k * num / den
}

/// H(jω) as (re, im).
pub fn h_jw(k: f64, zeros: &[f64], poles: &[f64], w: f64) -> (f64, f64) {
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: (f64, f64), b: (f64, f64)| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let mut h = (k, 0.0);
    for z in zeros {
        h = mul(h, (-z, w));
    }
    for p in poles {
        h = div(h, (-p, w));
    }
    h
}

/// y(t) for the input sin(ω t) applied at t = 0:
/// Σ_i Res_i e^{p_i t} + Im(H(jω) e^{jωt}), Res_i = H_i(p_i)·ω/(p_i² + ω²).
pub fn sine(k: f64, zeros: &[f64], poles: &[f64], w: f64, t: f64) -> f64 {
    let mut y = 0.0;
    for (i, &p) in poles.iter().enumerate() {
        y += residue(k, zeros, poles, i) * w / (p * p + w * w) * (p * t).exp();
    }
    let (re, im) = h_jw(k, zeros, poles, w);
    y + re * (w * t).sin() + im * (w * t).cos()
}

/// y at time τ after a unit step applied from rest: H(0) + Σ Res_i/p_i e^{p_i τ}.
pub fn step(k: f64, zeros: &[f64], poles: &[f64], tau: f64) -> f64 {
    if tau < 0.0 {
        return 0.0;
    }
    let h0 =
        k * zeros.iter().map(|z| -z).product::<f64>() / poles.iter().map(|p| -p).product::<f64>();
    let mut y = h0;
    for (i, &p) in poles.iter().enumerate() {
        y += residue(k, zeros, poles, i) / p * (p * tau).exp();
    }
    y
}

/// The paper's example, written out (FIGURE1.md):
/// G1 = (s+3)/((s+1)(s+2)), G2 = (s+6)/((s+4)(s+5)), q = 100/(s+100), r = sin(0.4πt).
pub struct Paper;

pub const W: f64 = 0.4 * std::f64::consts::PI;

impl Paper {
    pub fn g1u1(t: f64) -> f64 {
        sine(1.0, &[-3.0], &[-1.0, -2.0], W, t)
    }
    pub fn g2r2(t: f64) -> f64 {
        sine(1.0, &[-6.0], &[-4.0, -5.0], W, t)
    }
    pub fn y_nominal(t: f64) -> f64 {
        Paper::g1u1(t) + Paper::g2r2(t)
    }
    /// y after the fault at tf: G2 r2 + q·(g1u1 switched on at tf), where
    /// a/(s+a) driven by c e^{λt} from tf gives c·a/(λ+a)(e^{λt} − e^{λ tf} e^{−a(t−tf)}).
    pub fn y_ftc(t: f64, tf: f64) -> f64 {
        if t <= tf {
            return Paper::y_nominal(t);
        }
        let a = 100.0;
        // g1u1 = Σ c_i e^{λ_i t}: the two real modes and the sinusoid as a conjugate pair.
        let r_m1 = residue(1.0, &[-3.0], &[-1.0, -2.0], 0) * W / (1.0 + W * W);
        let r_m2 = residue(1.0, &[-3.0], &[-1.0, -2.0], 1) * W / (4.0 + W * W);
        let mut y = Paper::g2r2(t);
        for (c, lam) in [(r_m1, -1.0), (r_m2, -2.0)] {
            y += c * a / (lam + a) * ((lam * t).exp() - (lam * tf).exp() * (-a * (t - tf)).exp());
        }
        // Im(H e^{jωt}) = Re(H/(j) e^{jωt}) ... taken as 2 Re(c e^{jωt}) with c = H/(2j).
        let (hr, hi) = h_jw(1.0, &[-3.0], &[-1.0, -2.0], W);
        let c = (hi / 2.0, -hr / 2.0); // H/(2j)
                                       // a/(jω + a)
        let d = a * a + W * W;
        let g = (a * a / d, -a * W / d);
        let cg = (c.0 * g.0 - c.1 * g.1, c.0 * g.1 + c.1 * g.0);
        let e = |tt: f64| ((W * tt).cos(), (W * tt).sin());
        let (et, ef) = (e(t), e(tf));
        let decay = (-a * (t - tf)).exp();
        let z = (et.0 - ef.0 * decay, et.1 - ef.1 * decay);
        y += 2.0 * (cg.0 * z.0 - cg.1 * z.1);
        y
    }
}
