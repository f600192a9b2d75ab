//! Roots come back within 1e-10 (relative) of the roots we multiplied out.

use ftc_playground::poly::{Poly, C64};

fn assert_roots(known: &[C64]) {
    let p = Poly::from_roots(known);
    let got = p.roots();
    assert_eq!(got.len(), known.len(), "root count for {known:?}");
    let mut used = vec![false; got.len()];
    for r in known {
        let (i, d) = got
            .iter()
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .map(|(i, g)| (i, (g - r).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a root left");
        used[i] = true;
        assert!(
            d <= 1e-10 * r.norm().max(1.0),
            "root {r} found as {} (error {d:e}) in {known:?}",
            got[i]
        );
    }
}

fn re(v: &[f64]) -> Vec<C64> {
    v.iter().map(|&x| C64::new(x, 0.0)).collect()
}

check! {
    fn real_roots_up_to_degree_ten() {
        assert_roots(&re(&[-1.0, -2.0]));
        assert_roots(&re(&[-4.0, -5.0, -6.0]));
        assert_roots(&re(&[-100.0, -0.5, 3.0]));
        assert_roots(&re(&[-1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.0]));
        assert_roots(&re(&[0.5, -1.5, 2.5, -3.5, 4.5, -5.5, 6.5, -7.5, 8.5, -9.5]));
        assert_roots(&re(&[-0.01, -0.1, -1.0, -10.0, -100.0]));
    }
}

check! {
    fn complex_pairs() {
        let pair = |a: f64, b: f64| [C64::new(a, b), C64::new(a, -b)];
        let mut v = Vec::new();
        v.extend(pair(-1.0, 2.0));
        v.extend(pair(-0.2, 5.0));
        v.push(C64::new(-3.0, 0.0));
        assert_roots(&v);
        let mut w = Vec::new();
        for k in 1..=5 {
            w.extend(pair(-(k as f64) * 0.3, k as f64));
        }
        assert_roots(&w);
    }
}

check! {
    fn zero_roots_are_exact_and_pairs_conjugate() {
        let p = Poly::from_desc(&[1.0, 2.0, 5.0, 0.0, 0.0]); // s^2 (s^2 + 2s + 5)
        let r = p.roots();
        assert_eq!(r.iter().filter(|z| z.re == 0.0 && z.im == 0.0).count(), 2);
        let upper: Vec<_> = r.iter().filter(|z| z.im > 0.0).collect();
        let lower: Vec<_> = r.iter().filter(|z| z.im < 0.0).collect();
        assert_eq!(upper.len(), 1);
        assert_eq!(*upper[0], lower[0].conj());
        assert!((upper[0] - C64::new(-1.0, 2.0)).norm() < 1e-12);
    }
}

check! {
    fn repeated_roots_come_out_as_their_mean() {
        // (s + 2)^3: computed roots form a ring of radius ~1e-5; the mean is accurate.
        let p = Poly::from_desc(&[1.0, 6.0, 12.0, 8.0]);
        for z in p.roots() {
            assert!((z - C64::new(-2.0, 0.0)).norm() < 1e-9, "{z}");
        }
    }
}
