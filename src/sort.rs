//! One small stable sort for the crate's few sorts. The standard library's is
//! instantiated for each element type and comparator, about 5 KB of wasm each,
//! and the page's wasm has a budget (README, "Performance"); these sorts hold
//! at most a few thousand elements. And `clamp` of an f64, whose standard
//! version asserts its bounds with f64's Debug, which would bring core's float
//! formatting into the page (`decimal`).

use std::cmp::Ordering;

/// `x.clamp(lo, hi)` without its panic: NaN stays NaN, as with `f64::clamp`;
/// bounds in the wrong order give one of them where `clamp` would panic.
pub fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// Sorts `v` by `cmp`, keeping equal elements in their order: insertion sort
/// on runs of 8, then a bottom-up merge, O(n log n) comparisons and one buffer.
pub fn sort_by<T: Clone>(v: &mut [T], mut cmp: impl FnMut(&T, &T) -> Ordering) {
    const RUN: usize = 8;
    let n = v.len();
    for start in (0..n).step_by(RUN) {
        for i in start + 1..(start + RUN).min(n) {
            let mut j = i;
            while j > start && cmp(&v[j - 1], &v[j]) == Ordering::Greater {
                v.swap(j - 1, j);
                j -= 1;
            }
        }
    }
    let mut buf = v.to_vec();
    let mut width = RUN;
    while width < n {
        for lo in (0..n).step_by(2 * width) {
            let mid = (lo + width).min(n);
            let hi = (lo + 2 * width).min(n);
            let (mut a, mut b) = (lo, mid);
            for slot in &mut buf[lo..hi] {
                // The left run's element goes first unless the right one is smaller.
                let left = a < mid && (b >= hi || cmp(&v[b], &v[a]) != Ordering::Less);
                let k = if left { &mut a } else { &mut b };
                *slot = v[*k].clone();
                *k += 1;
            }
        }
        v.clone_from_slice(&buf);
        width *= 2;
    }
}
