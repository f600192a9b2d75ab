//! The sample grid k·dt: a leaf, so the stepper and the runs both read it
//! without importing each other.

/// Index of the last grid point k dt ≤ t; saturates for t far beyond any
/// grid a run can have, so every caller's loop stays bounded.
pub fn last_sample_at_or_before(t: f64, dt: f64) -> usize {
    let q = (t / dt).floor();
    // Below 2^52 consecutive integers are exact doubles, and a quarter of
    // usize (32 bits on wasm) leaves room for the k + 1 below.
    let cap = ((1u64 << 52) as f64).min((usize::MAX / 4) as f64);
    if !(q < cap) {
        return if q.is_nan() { 0 } else { usize::MAX };
    }
    let mut k = q.max(0.0) as usize;
    while k > 0 && k as f64 * dt > t {
        k -= 1;
    }
    while ((k + 1) as f64) * dt <= t {
        k += 1;
    }
    k
}
