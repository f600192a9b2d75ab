//! Measurement noise: white Gaussian values, held over each noise step, from a
//! seed. Only IEEE operations that every platform rounds alike (+, −, ×, ÷,
//! √) make the numbers, so a seed gives the same bits natively and in wasm: no
//! platform `ln`, `sin` or `cos`.

/// SplitMix64 (Steele, Lea and Flood 2014): a 64-bit state, one multiply-xorshift per draw.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in (−1, 1), never ±1: 53 random bits, centred.
    fn symmetric(&mut self) -> f64 {
        let u = ((self.next() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64);
        2.0 * u - 1.0
    }
}

/// ln x for x in (0, 1], in arithmetic alone: x = m 2^e with m in
/// [√½, √2), ln m = 2 atanh((m−1)/(m+1)) by its series (|f| ≤ 0.172, 12
/// terms reach 1e-17), ln 2 in two parts so e ln 2 keeps its digits.
pub fn portable_ln(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238_2e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    if !(x > 0.0) {
        return f64::NEG_INFINITY;
    }
    let mut bits = x.to_bits();
    let mut e: i64 = 0;
    if bits >> 52 == 0 {
        // Subnormal: scale up by 2^54 first (exact).
        bits = (x * (1u64 << 54) as f64).to_bits();
        e -= 54;
    }
    e += ((bits >> 52) & 0x7ff) as i64 - 1023;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let f = (m - 1.0) / (m + 1.0);
    let f2 = f * f;
    let mut series = 0.0;
    for k in (0..12).rev() {
        series = series * f2 + 1.0 / (2 * k + 1) as f64;
    }
    let ln_m = 2.0 * f * series;
    let e = e as f64;
    e * LN2_HI + (e * LN2_LO + ln_m)
}

/// `count` independent N(0, rms²) values from `seed` (Marsaglia's polar method).
pub fn gaussian(seed: u64, count: usize, rms: f64) -> Vec<f64> {
    let mut g = SplitMix(seed);
    let mut out = Vec::with_capacity(count + 1);
    while out.len() < count {
        let (u, v) = (g.symmetric(), g.symmetric());
        let s = u * u + v * v;
        if s >= 1.0 || s == 0.0 {
            continue;
        }
        let k = (-2.0 * portable_ln(s) / s).sqrt();
        out.push(rms * u * k);
        out.push(rms * v * k);
    }
    out.truncate(count);
    out
}
