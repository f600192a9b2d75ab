//! The stepping loops: `z ← E z` with the outputs recorded. Natively in
//! fixed sizes the compiler unrolls and vectorises; in the page's wasm
//! (opt-level z, which does neither) one loop of any size, its multiply-adds
//! written two lanes wide.
//!
//! A sample's state depends on the one before, so stepping one sample at a
//! time waits on a chain of dependent multiply-adds. The loops go by blocks
//! of [`BLOCK`] samples instead: every output of a block comes from the
//! block's first state, `y_{k+b} = (O E^b) z_k`, and only `z_{k+B} = E^B z_k`
//! waits on the one before. Same products, in a different order: each sample
//! is still a few hundred products from the exact solution (the caller
//! re-anchors), so the rounding is of the same size.

use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, Mutex};

/// Most signals one record call may ask for: the output map is a fixed 8-row block.
pub(super) const MAX_SIGS: usize = 8;

/// Samples per block.
pub(super) const BLOCK: usize = 8;

/// What a stretch of uniform samples is stepped with: `E = e^{M dt}` and the
/// output map `O`, with `E^B` and `O E^b` (b < B) computed once.
pub(super) struct Kernel {
    step: DMatrix<f64>,
    out: DMatrix<f64>,
    block: DMatrix<f64>,
    /// Rows `b·p .. (b+1)·p` hold `O E^b`, p the rows of `O`.
    outs: DMatrix<f64>,
}

impl Kernel {
    pub(super) fn new(step: DMatrix<f64>, out: DMatrix<f64>) -> Kernel {
        let (p, n) = out.shape();
        let mut outs = DMatrix::zeros(BLOCK * p, n);
        let mut power = DMatrix::identity(n, n);
        for b in 0..BLOCK {
            // Row by row, each entry summed in one order: a signal's map does
            // not depend on which other signals are recorded with it.
            for i in 0..p {
                for c in 0..n {
                    let mut acc = 0.0;
                    for k in 0..n {
                        acc += out[(i, k)] * power[(k, c)];
                    }
                    outs[(b * p + i, c)] = acc;
                }
            }
            power = &step * &power;
        }
        Kernel {
            step,
            out,
            block: power,
            outs,
        }
    }
}

/// `count` samples of `z ← E z`, recording `O z` at each; returns the state
/// at the last one. Small systems get a kernel of fixed size: that is most
/// of the speed of a re-simulation.
pub(super) fn step_many(
    k: &Kernel,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    // Wider vectors where the processor has them: the same multiplies and adds
    // in the same order (no fused multiply-add), so the same bits.
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked just above.
            return unsafe { step_many_avx512(k, z0, count, out) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { step_many_avx2(k, z0, count, out) };
        }
    }
    #[cfg(target_arch = "wasm32")]
    return step_wasm(k, z0, count, out);
    #[cfg(not(target_arch = "wasm32"))]
    dispatch(k, z0, count, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn step_many_avx512(k: &Kernel, z0: &[f64], count: usize, out: &mut [&mut Vec<f64>]) -> Vec<f64> {
    dispatch(k, z0, count, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_many_avx2(k: &Kernel, z0: &[f64], count: usize, out: &mut [&mut Vec<f64>]) -> Vec<f64> {
    dispatch(k, z0, count, out)
}

/// The kernel of the loop's size; inlined into each of the callers above, so
/// each is compiled for its own instruction set.
#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn dispatch(k: &Kernel, z0: &[f64], count: usize, out: &mut [&mut Vec<f64>]) -> Vec<f64> {
    // Two output widths (2 and 8) keep the number of compiled kernels, and the wasm, small.
    macro_rules! fixed {
        ($p:literal; $($n:literal)*) => {
            match z0.len() {
                $($n => step_fixed::<$n, $p>(k, z0, count, out),)*
                _ => step_dyn(k, z0, count, out),
            }
        };
    }
    if k.out.nrows() <= 2 {
        fixed!(2; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    } else {
        fixed!(8; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    }
}

/// Copies interleaved samples out to one vector per signal.
#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn deinterleave<const P: usize>(buf: &[[f64; P]], out: &mut [&mut Vec<f64>]) {
    for (o, v) in out.iter_mut().enumerate() {
        v.extend(buf.iter().map(|row| row[o]));
    }
}

/// `a z` for a square matrix stored by columns.
#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn times<const N: usize>(cols: &[[f64; N]; N], z: &[f64; N]) -> [f64; N] {
    let mut next = [0.0f64; N];
    for j in 0..N {
        for i in 0..N {
            next[i] += cols[j][i] * z[j];
        }
    }
    next
}

#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn step_fixed<const N: usize, const P: usize>(
    k: &Kernel,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    // Column-major copies: each product is a sum of columns scaled by the state.
    let mut step = [[0.0f64; N]; N];
    let mut block = [[0.0f64; N]; N];
    let mut outs = [[[0.0f64; P]; BLOCK]; N];
    let p = k.out.nrows();
    for j in 0..N {
        for i in 0..N {
            step[j][i] = k.step[(i, j)];
            block[j][i] = k.block[(i, j)];
        }
        for (b, row) in outs[j].iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate().take(p) {
                *v = k.outs[(b * p + i, j)];
            }
        }
    }
    let mut z = [0.0f64; N];
    z.copy_from_slice(z0);
    // Samples go through a small interleaved buffer, so memory stays flat for long runs.
    const CHUNK: usize = 2048;
    let mut buf: Vec<[f64; P]> = Vec::with_capacity(CHUNK.min(count) + BLOCK);
    let mut done = 0;
    while done < count {
        let m = (count - done).min(BLOCK);
        let mut y = [[0.0f64; P]; BLOCK];
        for j in 0..N {
            let zj = z[j];
            for b in 0..BLOCK {
                for i in 0..P {
                    y[b][i] += outs[j][b][i] * zj;
                }
            }
        }
        buf.extend_from_slice(&y[..m]);
        if buf.len() >= CHUNK {
            deinterleave(&buf, out);
            buf.clear();
        }
        done += m;
        if done < count {
            z = times(&block, &z);
        } else {
            // The state at the last sample, m - 1 steps into the block.
            for _ in 1..m {
                z = times(&step, &z);
            }
        }
    }
    deinterleave(&buf, out);
    z.to_vec()
}

/// The page's kernel. It is built at opt-level z (the wasm's size budget),
/// which neither unrolls nor inlines: one copy for every size, reading the
/// matrices where they are, the multiply-adds two lanes wide (WebAssembly
/// SIMD) and written out, not called. Each sum runs over the state in the
/// same order as `step_fixed`'s, a multiply then an add, so the samples are
/// the same to the bit.
#[cfg(target_arch = "wasm32")]
#[target_feature(enable = "simd128")]
fn step_wasm(k: &Kernel, z0: &[f64], count: usize, out: &mut [&mut Vec<f64>]) -> Vec<f64> {
    use core::arch::wasm32::{f64x2_add, f64x2_mul, f64x2_splat, v128, v128_load, v128_store};
    let n = z0.len();
    let rows = k.outs.nrows();
    let p = k.out.nrows();
    let (step, block, outs) = (k.step.as_slice(), k.block.as_slice(), k.outs.as_slice());
    assert!(step.len() == n * n && block.len() == n * n && outs.len() == n * rows && rows == BLOCK * p);
    // `y[..len] += c[i0..i0 + len] s`, all inside the slices (asserted above).
    macro_rules! axpy {
        ($y:expr, $c:expr, $i0:expr, $s:expr, $len:expr) => {{
            let (y, c, i0, len): (&mut [f64], &[f64], usize, usize) = ($y, $c, $i0, $len);
            let sv = f64x2_splat($s);
            let mut i = 0;
            while i + 1 < len {
                // SAFETY: i + 1 < len ≤ y.len() and i0 + len ≤ c.len();
                // v128_load and v128_store take any alignment.
                unsafe {
                    let yp = y.as_mut_ptr().add(i) as *mut v128;
                    let cp = c.as_ptr().add(i0 + i) as *const v128;
                    v128_store(yp, f64x2_add(v128_load(yp), f64x2_mul(v128_load(cp), sv)));
                }
                i += 2;
            }
            if i < len {
                y[i] += c[i0 + i] * $s;
            }
        }};
    }
    let mut buf = vec![0.0f64; 2 * n + rows];
    let (mut z, rest) = buf.split_at_mut(n);
    let (mut next, y) = rest.split_at_mut(n);
    z.copy_from_slice(z0);
    // Each signal's samples are written in place.
    let mut dsts: Vec<&mut [f64]> = out
        .iter_mut()
        .map(|v| {
            let start = v.len();
            v.resize(start + count, 0.0);
            &mut v[start..]
        })
        .collect();
    assert!(dsts.len() <= p);
    let mut done = 0;
    while done < count {
        let m = (count - done).min(BLOCK);
        y.fill(0.0);
        for j in 0..n {
            axpy!(&mut *y, outs, j * rows, z[j], rows);
        }
        for (i, d) in dsts.iter_mut().enumerate() {
            let d: &mut [f64] = &mut d[done..done + m];
            for b in 0..m {
                d[b] = y[b * p + i];
            }
        }
        done += m;
        // E^B to the next block, or E up to the last sample, m - 1 steps in.
        let (e, times) = if done < count { (block, 1) } else { (step, m - 1) };
        for _ in 0..times {
            next.fill(0.0);
            for j in 0..n {
                axpy!(&mut *next, e, j * n, z[j], n);
            }
            (z, next) = (next, z);
        }
    }
    z.to_vec()
}

#[cfg(not(target_arch = "wasm32"))]
fn step_dyn(k: &Kernel, z0: &[f64], count: usize, out: &mut [&mut Vec<f64>]) -> Vec<f64> {
    let mut z = DVector::from_column_slice(z0);
    for step in 0..count {
        let y = &k.out * &z;
        for (i, v) in out.iter_mut().enumerate() {
            v.push(y[i]);
        }
        if step + 1 < count {
            z = &k.step * &z;
        }
    }
    z.as_slice().to_vec()
}

/// Noise as an input of the linear runs, and the detector as a pass over
/// them: natively. The page's wasm keeps one path for both (its size
/// budget, 300 KiB): the hybrid run, which sets the noise in its state at
/// each sample and locates the detector's crossings as it steps. The two
/// agree to about 1e-12 (tests/it/beyond.rs).
pub(super) const LINEAR_NOISE: bool = cfg!(not(target_arch = "wasm32"));

/// The stepping of a stretch with a held input (the measurement noise, one
/// value per sample) and any number of outputs: `z_{k+1} = E z_k + Γ w_k`,
/// `y_k = O z_k + D w_k`, `E` and `Γ` from one exponential of the loop with
/// the noise's hold state appended. Sizes are known only at run time: one
/// compiled copy serves every loop, the native build and the page's wasm.
pub(super) struct InputKernel {
    n: usize,
    p: usize,
    /// `E`, by columns.
    step: Vec<f64>,
    /// `Γ`.
    gamma: Vec<f64>,
    /// `E^B`, by columns.
    block: Vec<f64>,
    /// For state j, `(O E^b)[i, j]` at `j·B·p + b·p + i`.
    outs: Vec<f64>,
    /// The response of output i, `lag` samples after an input: `D` at lag 0,
    /// `O E^{lag−1} Γ` after; at `lag·p + i`.
    markov: Vec<f64>,
    /// `E^m Γ` at `m·n + i`, m < B: how an input in a block reaches its end.
    gains: Vec<f64>,
}

impl InputKernel {
    /// From `E_aug = e^{M_aug dt}` of the carried states with the input's
    /// state last, and the output rows over the same states.
    pub(super) fn new(step_aug: &DMatrix<f64>, out_aug: &DMatrix<f64>) -> InputKernel {
        let n = step_aug.nrows() - 1;
        let p = out_aug.nrows();
        let e = step_aug.view((0, 0), (n, n)).into_owned();
        let gamma: Vec<f64> = (0..n).map(|i| step_aug[(i, n)]).collect();
        let o = out_aug.view((0, 0), (p, n)).into_owned();
        let mut outs = vec![0.0; n * BLOCK * p];
        let mut markov = vec![0.0; BLOCK * p];
        let mut gains = vec![0.0; BLOCK * n];
        for i in 0..p {
            markov[i] = out_aug[(i, n)];
        }
        let mut power = DMatrix::identity(n, n);
        let mut g = DVector::from_column_slice(&gamma);
        // Row by row, each entry summed in one order (as `Kernel::new`): a
        // signal's map does not depend on which others are recorded with it
        // (nalgebra's product takes another path, with fused multiply-adds,
        // for larger matrices), so a sweep point has the single run's bits.
        let row_times = |i: usize, col: &dyn Fn(usize) -> f64| (0..n).fold(0.0, |acc, k| acc + o[(i, k)] * col(k));
        for b in 0..BLOCK {
            for j in 0..n {
                for i in 0..p {
                    outs[j * BLOCK * p + b * p + i] = row_times(i, &|k| power[(k, j)]);
                }
            }
            gains[b * n..(b + 1) * n].copy_from_slice(g.as_slice());
            if b + 1 < BLOCK {
                for i in 0..p {
                    markov[(b + 1) * p + i] = row_times(i, &|k| g[k]);
                }
            }
            power = &e * &power;
            g = &e * &g;
        }
        InputKernel {
            n,
            p,
            step: e.as_slice().to_vec(),
            gamma,
            block: power.as_slice().to_vec(),
            outs,
            markov,
            gains,
        }
    }
}

/// `a z` for an n×n matrix stored by columns, into `out`.
fn times_dyn(a: &[f64], z: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for (j, &zj) in z.iter().enumerate() {
        for (o, &aij) in out.iter_mut().zip(&a[j * z.len()..(j + 1) * z.len()]) {
            *o += aij * zj;
        }
    }
}

/// The samples of a stretch with the input `w` (one value per sample), each
/// output into its vector; the state at every block's first sample into
/// `checkpoints` (n values each); returns the state at the last sample.
pub(super) fn step_input(
    k: &InputKernel,
    z0: &[f64],
    w: &[f64],
    out: &mut [&mut Vec<f64>],
    checkpoints: Option<&mut Vec<f64>>,
) -> Vec<f64> {
    // Wider vectors where the processor has them, as `step_many` takes them.
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { step_input_avx2(k, z0, w, out, checkpoints) };
        }
    }
    step_input_sized(k, z0, w, out, checkpoints)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_input_avx2(
    k: &InputKernel,
    z0: &[f64],
    w: &[f64],
    out: &mut [&mut Vec<f64>],
    checkpoints: Option<&mut Vec<f64>>,
) -> Vec<f64> {
    step_input_sized(k, z0, w, out, checkpoints)
}

#[cfg_attr(not(target_arch = "wasm32"), inline(always))]
fn step_input_sized(
    k: &InputKernel,
    z0: &[f64],
    w: &[f64],
    out: &mut [&mut Vec<f64>],
    checkpoints: Option<&mut Vec<f64>>,
) -> Vec<f64> {
    // Natively, the loop's size known to the compiler (the same products in
    // the same order as the general code below, so the same bits).
    #[cfg(not(target_arch = "wasm32"))]
    {
        macro_rules! fixed {
            ($($n:literal)*) => {
                match (k.n, k.p) {
                    $(($n, 1..=2) => return input_fixed::<$n, 2>(k, z0, w, out, checkpoints),
                      ($n, 3..=4) => return input_fixed::<$n, 4>(k, z0, w, out, checkpoints),
                      ($n, 5..=8) => return input_fixed::<$n, 8>(k, z0, w, out, checkpoints),)*
                    _ => {}
                }
            };
        }
        fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
    }
    input_dyn(k, z0, w, out, checkpoints)
}

/// [`step_input`] for a loop of N states and at most P outputs.
#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn input_fixed<const N: usize, const P: usize>(
    k: &InputKernel,
    z0: &[f64],
    w: &[f64],
    out: &mut [&mut Vec<f64>],
    mut checkpoints: Option<&mut Vec<f64>>,
) -> Vec<f64> {
    let p = k.p;
    let mut step = [[0.0f64; N]; N];
    let mut block = [[0.0f64; N]; N];
    let mut outs = [[[0.0f64; P]; BLOCK]; N];
    let mut markov = [[0.0f64; P]; BLOCK];
    let mut gains = [[0.0f64; N]; BLOCK];
    let mut gamma = [0.0f64; N];
    for j in 0..N {
        for i in 0..N {
            step[j][i] = k.step[j * N + i];
            block[j][i] = k.block[j * N + i];
        }
        for b in 0..BLOCK {
            outs[j][b][..p].copy_from_slice(&k.outs[j * BLOCK * p + b * p..j * BLOCK * p + (b + 1) * p]);
        }
        gamma[j] = k.gamma[j];
    }
    for b in 0..BLOCK {
        markov[b][..p].copy_from_slice(&k.markov[b * p..(b + 1) * p]);
        gains[b].copy_from_slice(&k.gains[b * N..(b + 1) * N]);
    }
    let count = w.len();
    let mut z = [0.0f64; N];
    z.copy_from_slice(z0);
    let mut done = 0;
    while done < count {
        let m = (count - done).min(BLOCK);
        let wb = &w[done..done + m];
        if let Some(c) = checkpoints.as_deref_mut() {
            c.extend_from_slice(&z);
        }
        let mut y = [[0.0f64; P]; BLOCK];
        for j in 0..N {
            let zj = z[j];
            for b in 0..BLOCK {
                for i in 0..P {
                    y[b][i] += outs[j][b][i] * zj;
                }
            }
        }
        for b in 0..m {
            for (i, &wi) in wb[..=b].iter().enumerate() {
                for r in 0..P {
                    y[b][r] += markov[b - i][r] * wi;
                }
            }
        }
        for (r, o) in out.iter_mut().enumerate() {
            o.extend(y[..m].iter().map(|row| row[r]));
        }
        done += m;
        if done < count {
            let mut next = times(&block, &z);
            for (i, &wi) in wb.iter().enumerate() {
                for (v, &gi) in next.iter_mut().zip(&gains[BLOCK - 1 - i]) {
                    *v += gi * wi;
                }
            }
            z = next;
        } else {
            for &wi in &wb[..m - 1] {
                let mut next = times(&step, &z);
                for (v, &gi) in next.iter_mut().zip(&gamma) {
                    *v += gi * wi;
                }
                z = next;
            }
        }
    }
    z.to_vec()
}

fn input_dyn(
    k: &InputKernel,
    z0: &[f64],
    w: &[f64],
    out: &mut [&mut Vec<f64>],
    mut checkpoints: Option<&mut Vec<f64>>,
) -> Vec<f64> {
    let (n, p) = (k.n, k.p);
    let count = w.len();
    let mut z = z0.to_vec();
    let mut next = vec![0.0; n];
    let mut y = vec![0.0; BLOCK * p];
    let mut done = 0;
    while done < count {
        let m = (count - done).min(BLOCK);
        let wb = &w[done..done + m];
        if let Some(c) = checkpoints.as_deref_mut() {
            c.extend_from_slice(&z);
        }
        y.fill(0.0);
        for (j, &zj) in z.iter().enumerate() {
            let col = &k.outs[j * BLOCK * p..(j + 1) * BLOCK * p];
            for (v, &a) in y.iter_mut().zip(col) {
                *v += a * zj;
            }
        }
        for b in 0..m {
            for (i, &wi) in wb[..=b].iter().enumerate() {
                let lag = b - i;
                for r in 0..p {
                    y[b * p + r] += k.markov[lag * p + r] * wi;
                }
            }
        }
        for (r, o) in out.iter_mut().enumerate() {
            o.extend((0..m).map(|b| y[b * p + r]));
        }
        done += m;
        if done < count {
            times_dyn(&k.block, &z, &mut next);
            for (i, &wi) in wb.iter().enumerate() {
                let g = &k.gains[(BLOCK - 1 - i) * n..(BLOCK - i) * n];
                for (v, &gi) in next.iter_mut().zip(g) {
                    *v += gi * wi;
                }
            }
            std::mem::swap(&mut z, &mut next);
        } else {
            // The state at the last sample, m − 1 steps into the block.
            for &wi in &wb[..m - 1] {
                times_dyn(&k.step, &z, &mut next);
                for (v, &gi) in next.iter_mut().zip(&k.gamma) {
                    *v += gi * wi;
                }
                std::mem::swap(&mut z, &mut next);
            }
        }
    }
    z
}

/// What an input kernel is built for: the mode, the carried states, the
/// output rows (signals, and the detector's), and dt's bits.
pub(super) type CacheKey = (usize, Vec<usize>, Vec<usize>, Option<usize>, u64);

/// Input kernels (or step matrices) by what they are built for: a few per
/// system (a run's stretches before and after the fault, the nominal's), so
/// a short list.
pub(super) struct Cache<K = CacheKey, V = InputKernel>(Mutex<Vec<(K, Arc<V>)>>);

/// Most entries kept per system.
const CACHED: usize = 16;

impl<K: PartialEq, V> Cache<K, V> {
    pub(super) fn get_or_build(&self, key: K, build: impl FnOnce() -> V) -> Arc<V> {
        // A poisoned lock only means another run panicked mid-insert: start afresh.
        let mut list = self.0.lock().unwrap_or_else(|p| {
            let mut g = p.into_inner();
            g.clear();
            g
        });
        if let Some((_, k)) = list.iter().find(|(k, _)| *k == key) {
            return k.clone();
        }
        let k = Arc::new(build());
        if list.len() >= CACHED {
            list.remove(0);
        }
        list.push((key, k.clone()));
        k
    }
}

impl<K, V> Default for Cache<K, V> {
    fn default() -> Cache<K, V> {
        Cache(Mutex::new(Vec::new()))
    }
}

/// A copy of a system starts with an empty cache (entries are rebuilt on demand).
impl<K, V> Clone for Cache<K, V> {
    fn clone(&self) -> Cache<K, V> {
        Cache::default()
    }
}

impl<K, V> std::fmt::Debug for Cache<K, V> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("kernel::Cache")
    }
}
