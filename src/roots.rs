//! Roots of real polynomials, with a bounded cost on every input.
//!
//! Aberth–Ehrlich iteration (Bini, "Numerical computation of polynomial zeros
//! by means of Aberth's method", 1996, the method of MPSolve): all roots at
//! once, started on circles read off the Newton polygon so magnitudes from
//! 1e-8 to 1e8 start close, evaluated through the reversed polynomial outside
//! the unit disc so nothing overflows. Symmetric spectra (s^4 + 1, undamped
//! pairs) need no exceptional shifts, which is where shifted QR on a companion
//! matrix stalls. A root stops when it is the exact root of a polynomial
//! within rounding of the given one; every sweep costs O(n²) and there are at
//! most [`MAX_SWEEPS`].
//!
//! Multiple roots come out of any method as a ring of radius about
//! eps^(1/m). A ring is found by overlapping inclusion discs and accepted as
//! one m-fold root at its mean only if the polynomial is within rounding of one
//! with that m-fold root (its first m Taylor coefficients there vanish to
//! rounding); otherwise its members stay separate.

/// A complex number in double precision, the type of every root.
pub type C64 = nalgebra::Complex<f64>;

/// Sweeps of the iteration at most: a simple root needs a handful, an 8-fold
/// one (linear convergence) about 300.
pub const MAX_SWEEPS: usize = 600;

/// A value is at rounding level when it is below this many units of
/// roundoff times the size of the terms that made it: Higham's bound for
/// Horner's rule, 2n. Measured on true multiple roots the Taylor test stays
/// under 0.4 units; false ones (a triple root beside a simple one 1e-3 away,
/// Wilkinson's polynomial) start at 20, which a looser bound would accept.
fn rounding_tol(n: usize) -> f64 {
    2.0 * (n as f64 + 1.0) * f64::EPSILON
}

/// p(z), p'(z)/p(z) information at one point: the Newton correction p/p' and
/// the backward error |p(z)| / Σ|a_i||z|^i.
struct Probe {
    p: C64,
    dp: C64,
    backward: f64,
}

/// Evaluates p and p' at z; outside the unit disc through the reversed
/// polynomial, with both scaled by z^-n (the ratio p/p' is what matters).
fn probe(asc: &[f64], z: C64) -> Probe {
    let n = asc.len() - 1;
    let zero = C64::new(0.0, 0.0);
    if z.norm() <= 1.0 {
        let (mut p, mut dp, mut s) = (zero, zero, 0.0);
        let r = z.norm();
        for &a in asc.iter().rev() {
            dp = dp * z + p;
            p = p * z + a;
            s = s * r + a.abs();
        }
        Probe {
            p,
            dp,
            backward: p.norm() / s.max(f64::MIN_POSITIVE),
        }
    } else {
        // q(w) = w^n p(1/w) = Σ a_i w^(n-i); p/p' = z q / (n q - w q').
        let w = C64::new(1.0, 0.0) / z;
        let r = w.norm();
        let (mut q, mut dq, mut s) = (zero, zero, 0.0);
        for &a in asc.iter() {
            dq = dq * w + q;
            q = q * w + a;
            s = s * r + a.abs();
        }
        // Scaled so that p/p' = (z q)/(n q − w q') holds for the pair returned.
        Probe {
            p: z * q,
            dp: q * n as f64 - w * dq,
            backward: q.norm() / s.max(f64::MIN_POSITIVE),
        }
    }
}

/// Error-free transformations (Ogita, Rump, Oishi): a + b and a·b as a
/// rounded result plus its exact error.
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Σ a_i z^i by the compensated Horner scheme (Graillat, Ménissier-Morain,
/// complex version): as accurate as Horner in twice the working precision.
fn horner_compensated(coeffs_desc: impl Iterator<Item = f64>, z: C64) -> C64 {
    let (x, y) = (z.re, z.im);
    let (mut rx, mut ry, mut ex, mut ey) = (0.0, 0.0, 0.0, 0.0);
    for a in coeffs_desc {
        let (p1, e1) = two_prod(rx, x);
        let (p2, e2) = two_prod(-ry, y);
        let (s1, e3) = two_sum(p1, p2);
        let (s2, e4) = two_sum(s1, a);
        let (q1, f1) = two_prod(rx, y);
        let (q2, f2) = two_prod(ry, x);
        let (t1, f3) = two_sum(q1, q2);
        let nex = ex * x - ey * y + (e1 + e2 + e3 + e4);
        let ney = ex * y + ey * x + (f1 + f2 + f3);
        (rx, ry, ex, ey) = (s2, t1, nex, ney);
    }
    C64::new(rx + ex, ry + ey)
}

/// [`probe`] with p and p' evaluated compensated: near a multiple root plain
/// evaluation leaves only rounding in both.
fn probe_compensated(asc: &[f64], z: C64) -> Probe {
    let n = asc.len() - 1;
    let mut pr = probe(asc, z);
    // i·a_i: the derivative's coefficients (of z^(i−1)).
    let d = |i: usize| i as f64 * asc[i];
    if z.norm() <= 1.0 {
        pr.p = horner_compensated(asc.iter().rev().copied(), z);
        pr.dp = horner_compensated((1..=n).rev().map(d), z);
    } else {
        // p/p' = z q(w) / Σ i a_i w^(n−i), w = 1/z (see `probe`).
        let w = C64::new(1.0, 0.0) / z;
        pr.p = z * horner_compensated(asc.iter().copied(), w);
        pr.dp = horner_compensated((0..=n).map(d), w);
    }
    pr
}

/// Sweeps of [`find`]'s iteration after the first phase stops, with p
/// evaluated compensated: where plain evaluation is all rounding (Wilkinson's
/// polynomial between its roots) the roots still move to their true places.
const REFINE_SWEEPS: usize = 60;

fn refine(asc: &[f64], z: &mut [C64]) {
    let n = z.len();
    let mut done = vec![false; n];
    for _ in 0..REFINE_SWEEPS {
        let mut all = true;
        for i in 0..n {
            if done[i] {
                continue;
            }
            let pr = probe_compensated(asc, z[i]);
            let sum: C64 = (0..n)
                .filter(|&j| j != i && z[j] != z[i])
                .map(|j| C64::new(1.0, 0.0) / (z[i] - z[j]))
                .sum();
            let step = pr.p / (pr.dp - pr.p * sum);
            if !(step.re.is_finite() && step.im.is_finite()) || pr.p == C64::new(0.0, 0.0) {
                done[i] = true;
                continue;
            }
            z[i] -= step;
            if step.norm() <= 4.0 * f64::EPSILON * z[i].norm() {
                done[i] = true;
            } else {
                all = false;
            }
        }
        if all {
            break;
        }
    }
}

/// Starting points: for each edge of the upper convex hull of (i, ln|a_i|),
/// a circle of the radius that edge predicts, with as many points as the
/// edge is long, turned so no two circles or conjugates line up.
fn initial(asc: &[f64]) -> Vec<C64> {
    let n = asc.len() - 1;
    let pts: Vec<(f64, f64)> = asc
        .iter()
        .enumerate()
        .filter(|(_, a)| **a != 0.0)
        .map(|(i, a)| (i as f64, a.abs().ln()))
        .collect();
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for &c in &pts {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            let cross = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(c);
    }
    let mut z = Vec::with_capacity(n);
    for e in hull.windows(2) {
        let (i, j) = (e[0].0, e[1].0);
        let k = (j - i) as usize;
        let radius = ((e[0].1 - e[1].1) / (j - i)).exp();
        for m in 0..k {
            let angle = std::f64::consts::TAU * (m as f64 / k as f64 + i / n as f64) + 0.4;
            z.push(C64::from_polar(radius, angle));
        }
    }
    z
}

/// The roots of `asc` (lowest power first, a_0 ≠ 0, a_n ≠ 0, degree ≥ 1),
/// unsorted, complex pairs exact conjugates.
pub fn find(asc: &[f64]) -> Vec<C64> {
    let n = asc.len() - 1;
    // An exact power-of-two scale keeps the largest coefficient near 1.
    let big = asc.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let mut scale = 2f64.powi(-(big.log2().round() as i32));
    // Unless that would underflow the end coefficients (1e-200 s^2 + 1e200).
    if !(asc[0] * scale != 0.0 && asc[n] * scale != 0.0 && scale.is_finite()) {
        scale = 1.0;
    }
    let asc: Vec<f64> = asc.iter().map(|a| a * scale).collect();
    if n == 1 {
        return vec![C64::new(-asc[0] / asc[1], 0.0)];
    }
    let tol = rounding_tol(n);
    let mut z = initial(&asc);
    // The hull has n points whenever a_0 and a_n are nonzero; any shortfall is
    // filled on the unit circle, so no root goes missing.
    while z.len() < n {
        let k = z.len() as f64;
        z.push(C64::from_polar(1.0, 0.7 + 2.1 * k));
    }
    let mut done = vec![false; n];
    let mut last = vec![f64::INFINITY; n];
    for _ in 0..MAX_SWEEPS {
        let mut all = true;
        for i in 0..n {
            if done[i] {
                continue;
            }
            let pr = probe(&asc, z[i]);
            // Done at rounding level once the iteration stops improving it: an
            // ill-conditioned simple root keeps gaining digits below the bound,
            // a multiple root's ring does not.
            let stalled = pr.backward <= tol && pr.backward > 0.25 * last[i];
            if pr.backward <= f64::EPSILON || stalled || pr.p == C64::new(0.0, 0.0) {
                done[i] = true;
                continue;
            }
            last[i] = pr.backward;
            all = false;
            let mut sum = C64::new(0.0, 0.0);
            for j in 0..n {
                if j != i {
                    let d = z[i] - z[j];
                    if d != C64::new(0.0, 0.0) {
                        sum += C64::new(1.0, 0.0) / d;
                    }
                }
            }
            // Aberth's correction: N / (1 − N Σ 1/(z_i − z_j)) with N = p/p'.
            let denom = pr.dp - pr.p * sum;
            let step = pr.p / denom;
            if step.re.is_finite() && step.im.is_finite() {
                z[i] -= step;
            } else {
                // p' − p Σ vanished: nudge off the degenerate point.
                z[i] *= C64::new(1.0 + 1e-7, 1e-7);
            }
        }
        if all {
            break;
        }
    }
    let mut out = settle(&asc, z, tol);
    conjugate_pairs(&asc, &mut out, tol);
    out
}

/// Groups rings into multiple roots where the polynomial allows it and
/// sharpens the simple roots with guarded Newton steps.
fn settle(asc: &[f64], z: Vec<C64>, tol: f64) -> Vec<C64> {
    let n = z.len();
    // Inclusion discs: a root of p lies within n |p/p'| of z. Doubled, since a
    // ring's members stop anywhere on it and their discs may only touch; a
    // false group is refused by the test for multiplicity.
    let radius: Vec<f64> = z
        .iter()
        .map(|&zi| {
            let pr = probe(asc, zi);
            let r = 2.0 * n as f64 * (pr.p / pr.dp).norm();
            let floor = 4.0 * n as f64 * f64::EPSILON * zi.norm();
            if r.is_finite() {
                r.max(floor)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let mut group = vec![usize::MAX; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..n {
        if group[i] != usize::MAX {
            continue;
        }
        let g = groups.len();
        group[i] = g;
        let mut members = vec![i];
        let mut k = 0;
        while k < members.len() {
            let a = members[k];
            for j in 0..n {
                if group[j] == usize::MAX
                    && radius[a].is_finite()
                    && (z[a] - z[j]).norm() <= radius[a] + radius[j]
                {
                    group[j] = g;
                    members.push(j);
                }
            }
            k += 1;
        }
        groups.push(members);
    }
    let mut refined = z.clone();
    refine(asc, &mut refined);
    let mut out = refined.clone();
    for members in &groups {
        // The largest sub-ring (members nearest its mean) that is a multiple root.
        let mut ring = members.clone();
        let mut multiple = None;
        while ring.len() >= 2 {
            let k = ring.len();
            let mean = ring.iter().map(|&i| z[i]).sum::<C64>() / k as f64;
            let c = center(asc, mean, k);
            // A true k-fold root leaves its members on a ring of the radius rounding
            // predicts; ill-conditioned simple roots (Wilkinson's) lie much farther apart.
            // The ring stays a ring when its members are refined as simple roots
            // in compensated arithmetic; Wilkinson's roots separate instead.
            let spread = |at: &[C64]| ring.iter().map(|&i| (at[i] - c).norm()).fold(0.0, f64::max);
            if let Some(ring_radius) = multiple_root_ring(asc, c, k, tol) {
                if spread(&z) <= 2.0 * ring_radius && spread(&refined) <= 2.0 * ring_radius {
                    multiple = Some(c);
                    break;
                }
            }
            crate::sort::sort_by(&mut ring, |&a, &b| {
                (z[a] - mean).norm().total_cmp(&(z[b] - mean).norm())
            });
            ring.pop();
        }
        if let Some(c) = multiple {
            for &i in &ring {
                out[i] = c;
            }
        }
    }
    out
}

/// A k-fold root c is a simple root of p^(k−1): Newton on that derivative
/// from the ring's mean finds c to full accuracy, where the members, stopped
/// anywhere on their ring of radius eps^(1/k), do not.
fn center(asc: &[f64], mean: C64, k: usize) -> C64 {
    let mut d = asc.to_vec();
    for _ in 1..k {
        d = d
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, a)| a * i as f64)
            .collect();
    }
    if d.len() < 2 {
        return mean;
    }
    let mut z = mean;
    for _ in 0..20 {
        let pr = probe(&d, z);
        let step = pr.p / pr.dp;
        if !(step.re.is_finite() && step.im.is_finite()) {
            break;
        }
        z -= step;
        if step.norm() <= f64::EPSILON * z.norm() {
            break;
        }
    }
    z
}

/// Whether p is within rounding of a polynomial with a k-fold root at c: its
/// Taylor coefficients p^(j)(c)/j!, j < k, are at rounding level relative to
/// the terms that form them (repeated synthetic division). Returns the radius
/// of the ring that rounding spreads such a root into, (tol·s₀/|t_k|)^(1/k).
pub fn multiple_root_ring(asc: &[f64], c: C64, k: usize, tol: f64) -> Option<f64> {
    let n = asc.len() - 1;
    if k > n {
        return None;
    }
    let mut t: Vec<C64> = asc.iter().map(|&a| C64::new(a, 0.0)).collect();
    let mut s: Vec<f64> = asc.iter().map(|a| a.abs()).collect();
    let r = c.norm();
    for j in 0..k {
        for i in (j..n).rev() {
            t[i] = t[i] + c * t[i + 1];
            s[i] += r * s[i + 1];
        }
        if t[j].norm() > tol * s[j] {
            return None;
        }
    }
    // After k divisions t[k] is p^(k)(c)/k! up to the rounding of the last pass.
    for i in (k..n).rev() {
        t[i] = t[i] + c * t[i + 1];
    }
    Some((tol * s[0] / t[k].norm()).powf(1.0 / k as f64))
}

/// A real polynomial's complex roots come in conjugate pairs: a root near
/// the axis whose real part alone is a root to rounding is real; the others are paired with
/// their nearest partner below the axis and made exact conjugates.
fn conjugate_pairs(asc: &[f64], z: &mut [C64], tol: f64) {
    for zi in z.iter_mut() {
        if zi.im != 0.0 {
            let real = C64::new(zi.re, 0.0);
            // Only a small imaginary part can be rounding: -1 ± 2j has a real root's
            // real part too, in (s+1)(s²+2s+5).
            let small = zi.im.abs() <= 1e-6 * zi.norm();
            if zi.im.abs() <= 1e-12 * zi.norm() || (small && probe(asc, real).backward <= tol) {
                zi.im = 0.0;
            }
        }
        // Likewise an undamped pair's real part that is rounding only.
        if zi.re != 0.0 && zi.re.abs() <= 1e-12 * zi.norm() {
            let imag = C64::new(0.0, zi.im);
            if probe(asc, imag).backward <= tol {
                zi.re = 0.0;
            }
        }
    }
    let n = z.len();
    let mut used = vec![false; n];
    for i in 0..n {
        if used[i] || z[i].im <= 0.0 {
            continue;
        }
        let best = (0..n)
            .filter(|&j| !used[j] && z[j].im < 0.0)
            .min_by(|&a, &b| {
                let da = (z[a] - z[i].conj()).norm();
                let db = (z[b] - z[i].conj()).norm();
                da.total_cmp(&db)
            });
        if let Some(j) = best {
            let re = 0.5 * (z[i].re + z[j].re);
            let im = 0.5 * (z[i].im - z[j].im);
            z[i] = C64::new(re, im);
            z[j] = C64::new(re, -im);
            used[i] = true;
            used[j] = true;
        }
    }
    // Whatever found no partner is a real root whose imaginary part is noise.
    for i in 0..n {
        if !used[i] {
            z[i].im = 0.0;
        }
    }
}

/// Eigenvalues of a real matrix by shifted QR with a cap on its iterations
/// (nalgebra's uncapped `complex_eigenvalues` never returns on some spectra,
/// the companion matrix of s^4 + 1 among them). A stalled attempt is retried
/// after an orthogonal similarity by a fixed Householder reflection, which
/// keeps the spectrum and breaks the symmetry the shifts stalled on; after
/// three attempts there is no answer, and no caller waits for ever.
pub fn eigenvalues(m: nalgebra::DMatrix<f64>) -> Option<Vec<C64>> {
    let n = m.nrows();
    if n == 0 {
        return Some(Vec::new());
    }
    let mut a = m;
    balance(&mut a);
    for attempt in 0..3 {
        if let Some(schur) = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 100 * n.max(10)) {
            let e: Vec<C64> = schur.complex_eigenvalues().iter().copied().collect();
            if e.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
                return Some(e);
            }
        }
        // H = I − 2vvᵀ/vᵀv with v from a fixed sequence: H A H has A's eigenvalues.
        let v = nalgebra::DVector::from_fn(n, |i, _| {
            ((i + 1) as f64 * (0.7 + attempt as f64)).sin() + 0.3
        });
        let h = nalgebra::DMatrix::identity(n, n) - (&v * v.transpose()) * (2.0 / v.dot(&v));
        a = &h * a * &h;
    }
    None
}

/// Balancing by powers of two (Parlett and Reinsch) so the eigenvalues of a
/// badly scaled companion matrix are computed as accurately as its data allow.
/// Returns the diagonal d of the similarity: the result is D⁻¹ M D, exactly,
/// since every factor is a power of two.
pub fn balance(m: &mut nalgebra::DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut d = vec![1.0; n];
    let radix = 2.0f64;
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let g0 = r / radix;
            let mut cc = c;
            while cc < g0 {
                f *= radix;
                cc *= radix * radix;
            }
            let g1 = r * radix;
            while cc > g1 {
                f /= radix;
                cc /= radix * radix;
            }
            if (cc + r) / f < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    m[(i, j)] /= f;
                }
                for j in 0..n {
                    m[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}
