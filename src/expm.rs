//! The matrix exponential e^{Mτ}, every time step's matrix.
//!
//! Scaling and squaring with Padé approximants (Al-Mohy and Higham 2009, as
//! scipy's `expm` and nalgebra's `exp`, whose degree choice this follows
//! step for step), on column-major buffers: the loop's matrices are small
//! (ten states for the paper's example), where a general matrix product's
//! packing and an allocation per operation cost more than the arithmetic.

use nalgebra::DMatrix;

/// The degree and the squarings are chosen from the norms of A's powers up to
/// the tenth and of |A|'s up to the nineteenth, which stay finite below this
/// norm; above it the argument is scaled first and squared back here, at
/// most 1100 times (2^1100 exceeds any finite norm). The threshold is that
/// high because scaling by the norm squares more than the powers ask for: on
/// the paper's loop, whose companion blocks are badly scaled (entries from
/// 1e-3 to 1.6e7), a threshold of 1e3 made e^{M·0.256} 80 times less accurate.
const EXPM_NORM: f64 = 1e15;

/// e^{Mτ}. A NaN or infinite entry gives NaN entries, which the runs' finite
/// checks report; nothing panics.
pub fn expm(m: &DMatrix<f64>, tau: f64) -> DMatrix<f64> {
    let n = m.nrows();
    if n == 0 {
        return m.clone();
    }
    let a: Vec<f64> = m.iter().map(|v| v * tau).collect();
    let norm = one_norm(&a, n);
    let k = if !(norm > EXPM_NORM) {
        // Small, or NaN (which no scaling mends; the finite check reports it).
        0
    } else if norm.is_finite() {
        ((norm / EXPM_NORM).log2().ceil() as u32).min(1100)
    } else {
        1100
    };
    let a = if k == 0 { a } else { a.iter().map(|v| v * 0.5f64.powi(k as i32)).collect() };
    // The approximant's own squarings, then those of the scaling above.
    let (e, s) = pade_exp(a, n);
    DMatrix::from_vec(n, n, squared(e, n, s + k as u64))
}

/// `e` squared `times` times.
fn squared(mut e: Vec<f64>, n: usize, times: u64) -> Vec<f64> {
    let mut tmp = vec![0.0; n * n];
    for _ in 0..times {
        mul_into(&e, &e, n, &mut tmp);
        std::mem::swap(&mut e, &mut tmp);
    }
    e
}

/// The 1-norm: the largest column sum of |a|.
fn one_norm(a: &[f64], n: usize) -> f64 {
    a.chunks_exact(n).map(|c| c.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
}

/// c = a·b, all n × n, column-major.
fn mul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut c = vec![0.0; b.len()];
    mul_into(a, b, n, &mut c);
    c
}

/// c = a·b for a of n × n and b of n × (len / n), column-major. Wider vectors
/// where the processor has them: the same multiplies and adds in the same
/// order (no fused multiply-add), so the same bits, as the step kernel's.
fn mul_into(a: &[f64], b: &[f64], n: usize, c: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { mul_avx2(a, b, n, c) };
        }
    }
    mul_body(a, b, n, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn mul_avx2(a: &[f64], b: &[f64], n: usize, c: &mut [f64]) {
    mul_body(a, b, n, c)
}

#[inline(always)]
fn mul_body(a: &[f64], b: &[f64], n: usize, c: &mut [f64]) {
    let cols = b.len() / n;
    let mut j = 0;
    while j + 4 <= cols {
        mul_block::<4>(a, b, n, c, j);
        j += 4;
    }
    for j in j..cols {
        mul_block::<1>(a, b, n, c, j);
    }
}

/// Columns j0..j0+J of c = a·b: each c_ij = Σ_k a_ik b_kj summed in the order
/// of k from 0, four rows by J columns at a time in registers, so the sums
/// are independent chains instead of one column stored and reloaded per k.
#[inline(always)]
fn mul_block<const J: usize>(a: &[f64], b: &[f64], n: usize, c: &mut [f64], j0: usize) {
    const ROWS: usize = 4;
    let bcol = |jj: usize| &b[(j0 + jj) * n..(j0 + jj + 1) * n];
    let mut i0 = 0;
    while i0 + ROWS <= n {
        let mut acc = [[0.0f64; ROWS]; J];
        for k in 0..n {
            let mut col = [0.0f64; ROWS];
            col.copy_from_slice(&a[k * n + i0..k * n + i0 + ROWS]);
            for (jj, acc) in acc.iter_mut().enumerate() {
                let bkj = bcol(jj)[k];
                for r in 0..ROWS {
                    acc[r] += col[r] * bkj;
                }
            }
        }
        for (jj, acc) in acc.iter().enumerate() {
            c[(j0 + jj) * n + i0..(j0 + jj) * n + i0 + ROWS].copy_from_slice(acc);
        }
        i0 += ROWS;
    }
    for i in i0..n {
        let mut acc = [0.0f64; J];
        for k in 0..n {
            let aik = a[k * n + i];
            for (jj, s) in acc.iter_mut().enumerate() {
                *s += aik * bcol(jj)[k];
            }
        }
        for (jj, s) in acc.iter().enumerate() {
            c[(j0 + jj) * n + i] = *s;
        }
    }
}

/// Σ cᵢ·Xᵢ plus c₀·I.
fn combine(n: usize, identity: f64, terms: &[(f64, &[f64])]) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for &(c, x) in terms {
        for (o, v) in out.iter_mut().zip(x) {
            *o += c * v;
        }
    }
    for i in 0..n {
        out[i * n + i] += identity;
    }
    out
}

const fn factorial(n: u32) -> u128 {
    let mut f = 1u128;
    let mut i = 2;
    while i <= n {
        f *= i as u128;
        i += 1;
    }
    f
}

/// How many more squarings the degree-m approximant needs for its backward
/// error to stay below unit roundoff (Al-Mohy and Higham 2009, eq. 5.3, as
/// scipy's `_ell`): ‖|A|^{2m+1}‖₁ / ‖A‖₁ against the Padé error's coefficient.
/// The vectors (|A|ᵀ)^p·1 are kept, so each degree tried adds only its own.
/// They are kept as a vector times 2^e: |A|'s powers may pass the largest
/// float where A's do not (a sum that cancels, as in [[c, c], [−c, −c]]),
/// and an infinite power would ask for unbounded squarings.
struct Ell {
    n: usize,
    abs_t: Vec<f64>,
    norm: f64,
    /// (|A|ᵀ)^p·1 = v·2^e for p = 0, 1, …
    v: Vec<(Vec<f64>, i32)>,
}

/// A power vector past this is scaled down by it (a power of two: exact).
const ELL_RESCALE: f64 = 1e250;

impl Ell {
    fn new(a: &[f64], n: usize) -> Ell {
        // |A|ᵀ, column-major: its column i is row i of |A|.
        let abs_t = (0..n * n).map(|k| a[(k / n) + (k % n) * n].abs()).collect();
        Ell { n, abs_t, norm: one_norm(a, n), v: vec![(vec![1.0; n], 0)] }
    }

    fn of(&mut self, m: u32) -> u64 {
        let p = (2 * m + 1) as usize;
        while self.v.len() <= p {
            let (last, e) = self.v.last().map_or((&[][..], 0), |(v, e)| (&v[..], *e));
            let mut next = mul(&self.abs_t, last, self.n);
            let mut e = e;
            if next.iter().any(|&x| x > ELL_RESCALE) {
                next.iter_mut().for_each(|x| *x *= 2f64.powi(-830));
                e += 830;
            }
            self.v.push((next, e));
        }
        // max of (|A|ᵀ)^p·1 is ‖|A|^p‖₁.
        let (v, e) = &self.v[p];
        let power = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if power == 0.0 {
            return 0;
        }
        let mf = factorial(m);
        let coefficient = (factorial(2 * m) / (mf * mf)) as f64 * factorial(2 * m + 1) as f64;
        let alpha = power / self.norm / coefficient;
        // log2(α/u), with the power's 2^e added in the exponent (none as a rule).
        let log2 = (alpha / 2f64.powi(-53)).log2() + *e as f64;
        let value = (log2 / (2.0 * m as f64)).ceil();
        // NaN (a NaN argument) asks for none; at most 1100 (any finite norm).
        if value > 0.0 {
            value.min(1100.0) as u64
        } else {
            0
        }
    }
}

/// The powers A², A⁴, A⁶, A⁸, A¹⁰, each formed once, when first asked for.
struct Powers {
    n: usize,
    a: Vec<f64>,
    p: [Option<Vec<f64>>; 5],
}

impl Powers {
    fn get(&mut self, even: usize) -> &[f64] {
        let i = even / 2 - 1;
        if self.p[i].is_none() {
            let v = match even {
                2 => mul(&self.a, &self.a, self.n),
                4 => {
                    let a2 = self.get(2).to_vec();
                    mul(&a2, &a2, self.n)
                }
                _ => {
                    // A⁶ = A⁴A², A⁸ = A⁶A², A¹⁰ = A⁶A⁴, as scipy forms them.
                    let (x, y) = if even == 10 { (6, 4) } else { (even - 2, 2) };
                    let x = self.get(x).to_vec();
                    let y = self.get(y).to_vec();
                    mul(&x, &y, self.n)
                }
            };
            self.p[i] = Some(v);
        }
        self.p[i].as_deref().unwrap_or(&[])
    }

    /// ‖A^p‖₁^{1/p}, from the exact power.
    fn d(&mut self, p: usize) -> f64 {
        let n = self.n;
        one_norm(self.get(p), n).powf(1.0 / p as f64)
    }
}

/// The Padé coefficients b₀..b_m of degree m (Higham 2005, table 2.3).
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [17_297_280.0, 8_648_640.0, 1_995_840.0, 277_200.0, 25_200.0, 1_512.0, 56.0, 1.0];
const B9: [f64; 10] = [
    17_643_225_600.0,
    8_821_612_800.0,
    2_075_673_600.0,
    302_702_400.0,
    30_270_240.0,
    2_162_160.0,
    110_880.0,
    3_960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// e^A for ‖A‖₁ ≤ EXPM_NORM (or NaN), as r and s with e^A = r^(2^s): the
/// lowest Padé degree whose error bound holds, and the squarings degree 13
/// needs (none for the lower degrees).
fn pade_exp(a: Vec<f64>, n: usize) -> (Vec<f64>, u64) {
    if n == 1 {
        return (vec![a[0].exp()], 0);
    }
    let mut ell = Ell::new(&a, n);
    let mut pw = Powers { n, a, p: Default::default() };
    let (d4, d6) = (pw.d(4), pw.d(6));
    let low = |pw: &mut Powers, b: &[f64]| {
        // U = A·Σ b_{2j+1} A^{2j}, V = Σ b_{2j} A^{2j}.
        let m = b.len() - 1;
        let evens: Vec<Vec<f64>> = (1..=m / 2).map(|j| pw.get(2 * j).to_vec()).collect();
        let odd: Vec<(f64, &[f64])> = evens.iter().enumerate().map(|(j, x)| (b[2 * j + 3], &x[..])).collect();
        let even: Vec<(f64, &[f64])> = evens.iter().enumerate().map(|(j, x)| (b[2 * j + 2], &x[..])).collect();
        let u = mul(&pw.a, &combine(n, b[1], &odd), n);
        let v = combine(n, b[0], &even);
        (solve_p_q(u, v, n), 0)
    };
    let eta1 = d4.max(d6);
    if eta1 < 1.495_585_217_958_292e-2 && ell.of(3) == 0 {
        return low(&mut pw, &B3);
    }
    if eta1 < 2.539_398_330_063_23e-1 && ell.of(5) == 0 {
        return low(&mut pw, &B5);
    }
    let d8 = pw.d(8);
    let eta3 = d6.max(d8);
    if eta3 < 9.504_178_996_162_932e-1 && ell.of(7) == 0 {
        return low(&mut pw, &B7);
    }
    if eta3 < 2.097_847_961_257_068e0 && ell.of(9) == 0 {
        return low(&mut pw, &B9);
    }
    let eta4 = d8.max(pw.d(10));
    let eta5 = eta3.min(eta4);
    let mut s = if eta5 == 0.0 {
        0
    } else {
        let l2 = (eta5 / 4.25).log2().ceil();
        if l2 > 0.0 {
            l2.min(1100.0) as u64
        } else {
            0
        }
    };
    let scaled: Vec<f64> = pw.a.iter().map(|v| v * 2f64.powf(-(s as f64))).collect();
    // Bounded: an |A| far from normal can ask for more than any finite norm needs.
    s = s.saturating_add(Ell::new(&scaled, n).of(13)).min(1100);
    // Degree 13 on A/2^s: the powers scaled by 2^{-2s}, 2^{-4s}, 2^{-6s}.
    let sf = s as f64;
    let a = pw.a.iter().map(|v| v * 2f64.powf(-sf)).collect::<Vec<_>>();
    let a2: Vec<f64> = pw.get(2).iter().map(|v| v * 2f64.powf(-2.0 * sf)).collect();
    let a4: Vec<f64> = pw.get(4).iter().map(|v| v * 2f64.powf(-4.0 * sf)).collect();
    let a6: Vec<f64> = pw.get(6).iter().map(|v| v * 2f64.powf(-6.0 * sf)).collect();
    let b = &B13;
    let u_high = mul(&a6, &combine(n, 0.0, &[(b[13], &a6), (b[11], &a4), (b[9], &a2)]), n);
    let u_inner = combine(n, b[1], &[(1.0, &u_high), (b[7], &a6), (b[5], &a4), (b[3], &a2)]);
    let u = mul(&a, &u_inner, n);
    let v_high = mul(&a6, &combine(n, 0.0, &[(b[12], &a6), (b[10], &a4), (b[8], &a2)]), n);
    let v = combine(n, b[0], &[(1.0, &v_high), (b[6], &a6), (b[4], &a4), (b[2], &a2)]);
    (solve_p_q(u, v, n), s)
}

/// r = (V − U)⁻¹(V + U), the Padé approximant r_m(A), by Gaussian
/// elimination with partial pivoting; NaN entries where V − U is singular
/// (only a non-finite argument makes it so: the degree chosen bounds its
/// condition).
fn solve_p_q(u: Vec<f64>, v: Vec<f64>, n: usize) -> Vec<f64> {
    let mut x: Vec<f64> = u.iter().zip(&v).map(|(u, v)| u + v).collect();
    let mut q: Vec<f64> = u.iter().zip(&v).map(|(u, v)| v - u).collect();
    for p in 0..n {
        // The largest pivot of column p, at or below the diagonal.
        let (mut at, mut big) = (p, q[p * n + p].abs());
        for i in p + 1..n {
            let m = q[p * n + i].abs();
            if m > big {
                (at, big) = (i, m);
            }
        }
        if !(big > 0.0) || !big.is_finite() {
            return vec![f64::NAN; n * n];
        }
        if at != p {
            for j in 0..n {
                q.swap(j * n + p, j * n + at);
                x.swap(j * n + p, j * n + at);
            }
        }
        let pivot = q[p * n + p];
        for i in p + 1..n {
            let f = q[p * n + i] / pivot;
            if f == 0.0 {
                continue;
            }
            q[p * n + i] = 0.0;
            for j in p + 1..n {
                q[j * n + i] -= f * q[j * n + p];
            }
            for j in 0..n {
                x[j * n + i] -= f * x[j * n + p];
            }
        }
    }
    // Back substitution, every right-hand side (a column of x) at once.
    for p in (0..n).rev() {
        let pivot = q[p * n + p];
        for j in 0..n {
            x[j * n + p] /= pivot;
        }
        for i in 0..p {
            let f = q[p * n + i];
            if f != 0.0 {
                for j in 0..n {
                    x[j * n + i] -= f * x[j * n + p];
                }
            }
        }
    }
    x
}
