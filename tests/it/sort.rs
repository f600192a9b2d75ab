//! The crate's small stable sort against the standard library's stable sort,
//! on every length up to 70 and a few long ones, with many equal keys (so the
//! order of equals is checked) and with NaNs under `total_cmp`.

use ftc_playground::sort::sort_by;

/// A fixed pseudo-random sequence (an LCG): the same cases on every target.
fn numbers(seed: u64, n: usize, keys: u64) -> Vec<(u64, usize)> {
    let mut x = seed;
    (0..n)
        .map(|i| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 33) % keys, i)
        })
        .collect()
}

check! {
    fn sorts_as_std_does_and_keeps_equal_keys_in_order() {
        let lengths = (0..=70).chain([255, 256, 257, 1000, 4099]);
        for n in lengths {
            for keys in [1, 3, 1 << 20] {
                let mut ours = numbers(n as u64 * 7 + keys, n, keys);
                let mut theirs = ours.clone();
                sort_by(&mut ours, |a, b| a.0.cmp(&b.0));
                theirs.sort_by(|a, b| a.0.cmp(&b.0));
                assert_eq!(ours, theirs, "length {n}, {keys} keys");
            }
        }
        // Descending input, and floats with NaN and signed zeros under total_cmp.
        let mut down: Vec<u32> = (0..300).rev().collect();
        sort_by(&mut down, |a, b| a.cmp(b));
        assert_eq!(down, (0..300).collect::<Vec<u32>>());
        let mut f = vec![3.0, f64::NAN, -0.0, 0.0, -1.0, f64::INFINITY, 2.0, -f64::NAN, 0.0];
        let mut g = f.clone();
        sort_by(&mut f, f64::total_cmp);
        g.sort_by(f64::total_cmp);
        assert_eq!(f.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), g.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }
}

check! {
    fn clamp_is_the_standard_librarys_without_its_panic() {
        use ftc_playground::sort::clamp;
        let xs = [f64::NAN, f64::NEG_INFINITY, -2.0, -0.0, 0.0, 0.5, 1.0, 3.0, f64::INFINITY, 1e-300];
        for &x in &xs {
            for (lo, hi) in [(0.0, 1.0), (-1.0, 1.0), (-400.0, 400.0), (1.0, 1.0), (f64::NEG_INFINITY, 0.0)] {
                let (ours, std) = (clamp(x, lo, hi), x.clamp(lo, hi));
                assert!(ours.to_bits() == std.to_bits() || (ours.is_nan() && std.is_nan()), "{x:?} in [{lo}, {hi}]: {ours} against {std}");
            }
            let wrong = clamp(x, 1.0, 0.0);
            assert!(wrong == 1.0 || wrong == 0.0 || x.is_nan(), "{x:?} in [1, 0]: {wrong}");
        }
    }
}
