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

/// ln c for the centres c = 1 + (2i + 1)/64 of 32 equal pieces of [1, 2)
/// (correctly rounded decimal literals: the same bits on every platform).
const LN_CENTRE: [f64; 32] = [
    0.015504186535965254,
    0.0458095360312942,
    0.07522342123758753,
    0.10379679368164356,
    0.13157635778871926,
    0.15860503017663857,
    0.184922338494012,
    0.21056476910734964,
    0.2355660713127669,
    0.25995752443692605,
    0.2837681731306446,
    0.3070250352949119,
    0.329753286372468,
    0.3519764231571782,
    0.37371640979358406,
    0.394993808240869,
    0.415827895143711,
    0.43623676677491807,
    0.4562374334815876,
    0.4758459048699639,
    0.4950772667978515,
    0.5139457511022343,
    0.5324647988694718,
    0.5506471179526623,
    0.5685047353526688,
    0.5860490450035782,
    0.6032908514380843,
    0.6202404097518576,
    0.6369074622370692,
    0.6533012720127457,
    0.6694306539426292,
    0.6853040030989194,
];

/// ln x for x in (0, 1], in arithmetic alone: x = m 2^e with m in [1, 2),
/// m in the piece of centre c (its top five bits), ln m = ln c + 2
/// atanh((m − c)/(m + c)) by four terms of its series (|f| ≤ 1/128: the
/// next term is below 1e-19), ln 2 in two parts so e ln 2 keeps its digits.
/// Four dependent steps instead of a long series: a noise value is drawn
/// for every sample of every Monte Carlo run.
#[inline]
pub fn portable_ln(x: f64) -> f64 {
    if !(x > 0.0) {
        return f64::NEG_INFINITY;
    }
    let bits = x.to_bits();
    if bits >> 52 == 0 {
        // Subnormal: scale up by 2^54 first (exact).
        return ln_bits((x * (1u64 << 54) as f64).to_bits(), -54);
    }
    ln_bits(bits, 0)
}

/// ln of the positive normal number of these bits, times 2^extra.
#[inline(always)]
fn ln_bits(bits: u64, extra: i32) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238_2e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let e = (((bits >> 52) & 0x7ff) as i32 - 1023 + extra) as f64;
    let m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    let i = ((bits >> 47) & 31) as usize;
    let c = 1.0 + (2 * i + 1) as f64 / 64.0;
    let f = (m - c) / (m + c);
    let f2 = f * f;
    let series = 1.0 + f2 * (1.0 / 3.0 + f2 * (1.0 / 5.0 + f2 * (1.0 / 7.0)));
    let ln_m = LN_CENTRE[i] + 2.0 * f * series;
    e * LN2_HI + (e * LN2_LO + ln_m)
}

/// `count` independent N(0, rms²) values from `seed` (Marsaglia's polar method).
///
/// Pairs are drawn in batches: the candidates' squares, then every
/// candidate's factor, then the accepted pairs kept in order, without a branch
/// on the acceptance (one pair in five is rejected, at random: a branch on it
/// mispredicts), so the factors' divisions and square roots go four at a time
/// where the processor has the vectors. Each value is the same sequence of
/// IEEE operations on the same draws as one pair at a time: the same bits on
/// every platform and instruction set.
pub fn gaussian(seed: u64, count: usize, rms: f64) -> Vec<f64> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { gaussian_avx2(seed, count, rms) };
        }
    }
    gaussian_body(seed, count, rms)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn gaussian_avx2(seed: u64, count: usize, rms: f64) -> Vec<f64> {
    gaussian_body(seed, count, rms)
}

#[inline(always)]
fn gaussian_body(seed: u64, count: usize, rms: f64) -> Vec<f64> {
    const BATCH: usize = 32;
    let mut g = SplitMix(seed);
    let mut out = Vec::with_capacity(count + 2 * BATCH);
    let (mut u, mut v, mut s) = ([0.0f64; BATCH], [0.0f64; BATCH], [0.0f64; BATCH]);
    let mut k = [0.0f64; BATCH];
    let mut kept = [0.0f64; 2 * BATCH];
    while out.len() < count {
        for i in 0..BATCH {
            u[i] = g.symmetric();
            v[i] = g.symmetric();
            s[i] = u[i] * u[i] + v[i] * v[i];
        }
        // A rejected candidate's factor (of s = 0 or s ≥ 1) is computed and dropped.
        for i in 0..BATCH {
            k[i] = (-2.0 * ln_normal(s[i]) / s[i]).sqrt();
        }
        let mut j = 0;
        for i in 0..BATCH {
            let accept = s[i] < 1.0 && s[i] != 0.0;
            kept[j] = rms * u[i] * k[i];
            kept[j + 1] = rms * v[i] * k[i];
            j += 2 * accept as usize;
        }
        out.extend_from_slice(&kept[..j]);
    }
    out.truncate(count);
    out
}

/// [`portable_ln`] without its branches, for a normal positive x (the polar
/// method's s: a sum of squares of multiples of 2^-53, at least 2^-106):
/// the same operations, so the same bits. Other inputs give a finite or
/// infinite value that the caller drops.
#[inline(always)]
fn ln_normal(x: f64) -> f64 {
    ln_bits(x.to_bits(), 0)
}
