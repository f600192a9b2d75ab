//! The stepping loops: `z ← E z` with the outputs recorded, in fixed sizes
//! the compiler unrolls and vectorises.
//!
//! A sample's state depends on the one before, so stepping one sample at a
//! time waits on a chain of dependent multiply-adds. The loops go by blocks
//! of [`BLOCK`] samples instead: every output of a block comes from the
//! block's first state, `y_{k+b} = (O E^b) z_k`, and only `z_{k+B} = E^B z_k`
//! waits on the one before. Same products, in a different order: each sample
//! is still a few hundred products from the exact solution (the caller
//! re-anchors), so the rounding is of the same size.

use nalgebra::{DMatrix, DVector};

/// Most signals one record call may ask for: the output map is a fixed 8-row block.
pub(super) const MAX_SIGS: usize = 8;

/// Samples per block.
const BLOCK: usize = 8;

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
#[cfg_attr(not(target_arch = "wasm32"), inline(always))]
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
    // The page's wasm has a size budget (300 KiB): there one set of sizes
    // serves both, up to the paper's loop (8 states); larger loops take the
    // general path.
    #[cfg(target_arch = "wasm32")]
    {
        fixed!(8; 0 1 2 3 4 5 6 7 8)
    }
    #[cfg(not(target_arch = "wasm32"))]
    if k.out.nrows() <= 2 {
        fixed!(2; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    } else {
        fixed!(8; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    }
}

/// Copies interleaved samples out to one vector per signal.
#[cfg_attr(not(target_arch = "wasm32"), inline(always))]
fn deinterleave<const P: usize>(buf: &[[f64; P]], out: &mut [&mut Vec<f64>]) {
    for (o, v) in out.iter_mut().enumerate() {
        v.extend(buf.iter().map(|row| row[o]));
    }
}

/// `a z` for a square matrix stored by columns.
#[cfg_attr(not(target_arch = "wasm32"), inline(always))]
fn times<const N: usize>(cols: &[[f64; N]; N], z: &[f64; N]) -> [f64; N] {
    let mut next = [0.0f64; N];
    for j in 0..N {
        for i in 0..N {
            next[i] += cols[j][i] * z[j];
        }
    }
    next
}

#[cfg_attr(not(target_arch = "wasm32"), inline(always))]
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
