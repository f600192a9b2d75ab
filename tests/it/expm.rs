//! `expm::expm`, every step's matrix, against closed forms: rotations,
//! diagonal and Jordan blocks, badly scaled triangular blocks like the loop's
//! companion forms; identities of the exponential on random matrices; and
//! inputs that must end in bounded time (NaN, infinite, huge norms).

use ftc_playground::expm::expm;
use nalgebra::DMatrix;

/// Largest |a − b| over the largest column sum of |b|.
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let norm = b.column_iter().map(|c| c.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
    (a - b).amax() / norm
}

/// A fixed pseudo-random sequence (no dependency in the wasm build).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

check! {
    fn rotation_and_diagonal_and_jordan_blocks() {
        for &(w, tau) in &[(1.2566370614359172f64, 1e-3f64), (3.0, 0.7), (50.0, 2.0), (1e4, 1e-3)] {
            let m = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
            let (c, s) = ((w * tau).cos(), (w * tau).sin());
            let want = DMatrix::from_row_slice(2, 2, &[c, s, -s, c]);
            assert!(rel(&expm(&m, tau), &want) < 1e-14 * (1.0 + w * tau), "rotation w={w} tau={tau}");
        }
        let d = [-1000.0f64, -3.0, 0.0, 2.5, -1e-6];
        let m = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&d));
        let want = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(5, d.iter().map(|x| (x * 0.3).exp())));
        // Seven squarings for the −300: each doubles the rounding of e^{0.75}.
        assert!(rel(&expm(&m, 0.3), &want) < 1e-13);
        // A Jordan block: e^{Jτ} has e^{λτ} τ^k / k! on its k-th superdiagonal.
        let (lambda, tau, n) = (-2.0f64, 1.7f64, 6);
        let j = DMatrix::from_fn(n, n, |r, c| if r == c { lambda } else if c == r + 1 { 1.0 } else { 0.0 });
        let fact = |k: usize| (1..=k).map(|i| i as f64).product::<f64>();
        let want = DMatrix::from_fn(n, n, |r, c| if c >= r { (lambda * tau).exp() * tau.powi((c - r) as i32) / fact(c - r) } else { 0.0 });
        assert!(rel(&expm(&j, tau), &want) < 1e-14);
        assert_eq!(expm(&DMatrix::zeros(0, 0), 1.0).nrows(), 0);
        assert_eq!(expm(&DMatrix::from_element(1, 1, -2.0), 0.5)[(0, 0)], (-1.0f64).exp());
    }
}

check! {
    fn badly_scaled_triangular_blocks_keep_full_accuracy() {
        // [[a, b], [0, c]]: the corner is b (e^{aτ} − e^{cτ}) / (a − c). Entries
        // from 1e-3 to 1.6e7, as the loop's companion blocks have: a scaling by
        // the norm would square far more than the powers ask for.
        for &(a, b, c, tau) in &[(-1.0f64, 1.6e7, -1000.0, 1e-3), (-1.0, 1.6e7, -1000.0, 0.256), (-9.0, -1.5952e7, -1006.0, 0.01), (-0.5, 1e9, -3.0, 1.0)] {
            let m = DMatrix::from_row_slice(2, 2, &[a, b, 0.0, c]);
            let corner = b * ((a * tau).exp() - (c * tau).exp()) / (a - c);
            let want = DMatrix::from_row_slice(2, 2, &[(a * tau).exp(), corner, 0.0, (c * tau).exp()]);
            let e = expm(&m, tau);
            assert!((e[(0, 1)] - corner).abs() <= 1e-14 * corner.abs(), "a={a} b={b} c={c} tau={tau}: {} against {corner}", e[(0, 1)]);
            assert!(rel(&e, &want) < 1e-14);
        }
        // Three distinct eigenvalues: the corner is the divided difference
        // b₁b₂ f[a, c, d] of f = e^{xτ}.
        let (a, c, d, b1, b2, tau) = (-1.0f64, -50.0, -1000.0, 3e4, 2e3, 0.01);
        let f = |x: f64| (x * tau).exp();
        let dd = ((f(a) - f(c)) / (a - c) - (f(c) - f(d)) / (c - d)) / (a - d);
        let m = DMatrix::from_row_slice(3, 3, &[a, b1, 0.0, 0.0, c, b2, 0.0, 0.0, d]);
        let e = expm(&m, tau);
        assert!((e[(0, 2)] - b1 * b2 * dd).abs() <= 1e-13 * (b1 * b2 * dd).abs(), "{} against {}", e[(0, 2)], b1 * b2 * dd);
    }
}

check! {
    fn identities_on_random_matrices() {
        let mut seed = 7;
        for &(n, scale) in &[(2, 0.01), (3, 0.3), (5, 1.0), (8, 4.0), (10, 20.0), (13, 100.0), (20, 3.0)] {
            let m = DMatrix::from_fn(n, n, |_, _| lcg(&mut seed) * scale / (n as f64).sqrt());
            let e = expm(&m, 1.0);
            // e^{A} e^{−A} = I, and e^{2A} = (e^{A})².
            let id = &e * expm(&m, -1.0);
            let grow = e.amax() * expm(&m, -1.0).amax() * n as f64;
            assert!((id - DMatrix::identity(n, n)).amax() < 1e-14 * grow, "n={n} scale={scale}");
            assert!(rel(&(&e * &e), &expm(&m, 2.0)) < 1e-13 * (1.0 + scale), "n={n} scale={scale}");
            // nalgebra's exp, a separate implementation of the same method.
            assert!(rel(&e, &m.exp()) < 1e-13 * (1.0 + scale), "n={n} scale={scale}");
        }
    }
}

check! {
    fn non_finite_and_huge_arguments_end_in_bounded_time() {
        let mut m = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        m[(0, 1)] = f64::NAN;
        assert!(expm(&m, 1.0).iter().all(|v| v.is_nan()));
        m[(0, 1)] = f64::INFINITY;
        assert!(expm(&m, 1.0).iter().any(|v| !v.is_finite()));
        // A stiff block: e^{−big} underflows to 0, the other mode is e^{−1},
        // whose rounding the log2(big) squarings double each (the method's
        // known limit, as scipy's and MATLAB's expm have it).
        for big in [1e6, 1e10, 1e14] {
            let m = DMatrix::from_row_slice(2, 2, &[-big, 0.0, 1.0, -1.0]);
            let e = expm(&m, 1.0);
            let err = (e[(1, 1)] - (-1.0f64).exp()).abs() / (-1.0f64).exp();
            assert!(e[(0, 0)] == 0.0 && err < 1e-16 * big, "{big}: {e}");
        }
        // Norms past the powers' range: scaled first, at most 1100 squarings;
        // the result may lose accuracy there, but it ends, finite or NaN.
        for big in [1e16, 1e100, 1e300, f64::MAX] {
            let m = DMatrix::from_row_slice(2, 2, &[-big, 0.0, 1.0, -1.0]);
            let e = expm(&m, 1.0);
            assert!(e.iter().all(|v| v.is_finite() || v.is_nan()), "{big}: {e}");
        }
        // A nilpotent block whose |A| is not: [[c, c], [−c, −c]]² = 0, so e^A = I + A,
        // while |A|'s 27th power passes the largest float. It asked for unbounded
        // squarings (an overflow), and 1100 of them turned the answer into I, a
        // finite wrong one. Scaling and squaring cannot serve such a block (the
        // squarings |A| asks for amplify the rounding: scipy's expm fails alike):
        // the answer is NaN, which a run reports as an error, never I.
        for c in [2e11, 1e13, 4e14] {
            let m = DMatrix::from_row_slice(3, 3, &[c, c, 0.0, -c, -c, 0.0, 0.0, 0.0, 1.0]);
            let e = expm(&m, 1.0);
            let want = DMatrix::from_row_slice(3, 3, &[1.0 + c, c, 0.0, -c, 1.0 - c, 0.0, 0.0, 0.0, 1f64.exp()]);
            assert!(e.iter().any(|v| v.is_nan()) || rel(&e, &want) < 1e-12, "{c}: {e}");
        }
        let m = DMatrix::from_row_slice(3, 3, &[1e13, 1e13, 0.0, -1e13, -1e13, 0.0, 0.0, 0.0, 100.0]);
        let e = expm(&m, 1.0);
        assert!(e.iter().all(|v| v.is_nan()) || (e[(2, 2)] / 100f64.exp() - 1.0).abs() < 1e-13, "{e}");
        // Far from normal with a nilpotent A: every power above the first is 0.
        let m = DMatrix::from_row_slice(2, 2, &[0.0, 1e14, 0.0, 0.0]);
        let e = expm(&m, 1.0);
        assert_eq!((e[(0, 0)], e[(0, 1)], e[(1, 0)], e[(1, 1)]), (1.0, 1e14, 0.0, 1.0));
    }
}
