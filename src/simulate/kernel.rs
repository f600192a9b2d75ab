//! The stepping loops: `z ← E z` with the outputs recorded, in fixed sizes
//! the compiler unrolls and vectorises.

use nalgebra::{DMatrix, DVector};

/// Most signals one record call may ask for: the output map is a fixed 8-row block.
pub(super) const MAX_SIGS: usize = 8;

/// `count` samples of `z ← E z`, recording `O z` before each step. Small
/// systems get a kernel of fixed size, which the compiler unrolls and
/// vectorises: that is most of the speed of a re-simulation.
pub(super) fn step_many(
    e: &DMatrix<f64>,
    o: &DMatrix<f64>,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    // Two output widths (2 and 8) keep the number of compiled kernels, and the wasm, small.
    macro_rules! fixed {
        ($p:literal; $($n:literal)*) => {
            match z0.len() {
                $($n => step_fixed::<$n, $p>(e, o, z0, count, out),)*
                _ => step_dyn(e, o, z0, count, out),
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
    if o.nrows() <= 2 {
        fixed!(2; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    } else {
        fixed!(8; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    }
}

/// Copies interleaved samples out to one vector per signal.
fn deinterleave<const P: usize>(buf: &[[f64; P]], out: &mut [&mut Vec<f64>]) {
    for (o, v) in out.iter_mut().enumerate() {
        v.extend(buf.iter().map(|row| row[o]));
    }
}

fn step_fixed<const N: usize, const P: usize>(
    e: &DMatrix<f64>,
    o: &DMatrix<f64>,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    // Column-major copies: each product is a sum of columns scaled by the state.
    let mut cols = [[0.0f64; N]; N];
    let mut ocols = [[0.0f64; P]; N];
    for j in 0..N {
        for i in 0..N {
            cols[j][i] = e[(i, j)];
        }
        for i in 0..o.nrows() {
            ocols[j][i] = o[(i, j)];
        }
    }
    let mut z = [0.0f64; N];
    z.copy_from_slice(z0);
    // Samples go through a small interleaved buffer, so memory stays flat for long runs.
    const CHUNK: usize = 2048;
    let mut buf: Vec<[f64; P]> = Vec::with_capacity(CHUNK.min(count));
    for step in 0..count {
        let mut y = [0.0f64; P];
        for j in 0..N {
            for i in 0..P {
                y[i] += ocols[j][i] * z[j];
            }
        }
        buf.push(y);
        if buf.len() == CHUNK {
            deinterleave(&buf, out);
            buf.clear();
        }
        if step + 1 < count {
            let mut next = [0.0f64; N];
            for j in 0..N {
                let zj = z[j];
                for i in 0..N {
                    next[i] += cols[j][i] * zj;
                }
            }
            z = next;
        }
    }
    deinterleave(&buf, out);
    z.to_vec()
}

fn step_dyn(
    e: &DMatrix<f64>,
    o: &DMatrix<f64>,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    let mut z = DVector::from_column_slice(z0);
    for step in 0..count {
        let y = o * &z;
        for (i, v) in out.iter_mut().enumerate() {
            v.push(y[i]);
        }
        if step + 1 < count {
            z = e * &z;
        }
    }
    z.as_slice().to_vec()
}
