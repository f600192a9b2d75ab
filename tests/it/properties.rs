//! Property-based tests (proptest, native only) over random transfer
//! functions built from random real roots and complex pairs and a random gain.
//! Every expected value comes from the product form k Π(s − z)/Π(s − p),
//! evaluated here, not from the crate.
//!
//! Roots are well separated by construction: the magnitudes 0.1..10 are cut
//! into twelve bins of 1/6 decade, each root takes its own bin and keeps to the
//! bin's middle 80 %, so any two roots differ by at least 7 % of the larger;
//! pairs sit 18°..162° from the positive real axis, so a pair's members are far
//! apart too. Nothing cancels or nearly cancels unless a test puts it there.

use ftc_playground::tf::{parse, tf, Tf};
use nalgebra::{Complex, DMatrix, DVector};
use proptest::prelude::*;
use std::f64::consts::PI;

type C = Complex<f64>;

const BINS: usize = 12;

#[derive(Clone, Debug)]
enum Root {
    Real(f64),
    /// re ± j·im, im > 0.
    Pair(f64, f64),
}

impl Root {
    fn degree(&self) -> usize {
        match self {
            Root::Real(_) => 1,
            Root::Pair(..) => 2,
        }
    }
    fn roots(&self) -> Vec<C> {
        match *self {
            Root::Real(r) => vec![C::new(r, 0.0)],
            Root::Pair(a, b) => vec![C::new(a, b), C::new(a, -b)],
        }
    }
    /// The factor's coefficients, highest power first.
    fn coeffs(&self) -> Vec<f64> {
        match *self {
            Root::Real(r) => vec![1.0, -r],
            Root::Pair(a, b) => vec![1.0, -2.0 * a, a * a + b * b],
        }
    }
    fn text(&self) -> String {
        let c = self.coeffs();
        let term = |x: f64| {
            if x < 0.0 {
                format!(" - {}", -x)
            } else {
                format!(" + {x}")
            }
        };
        match c.len() {
            2 => format!("(s{})", term(c[1])),
            _ => format!("(s^2{}*s{})", term(c[1]), term(c[2])),
        }
    }
}

/// Numerator factors, denominator factors and gain.
#[derive(Clone, Debug)]
struct Rational {
    num: Vec<Root>,
    den: Vec<Root>,
    k: f64,
}

fn polymul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

fn product(f: &[Root]) -> Vec<f64> {
    f.iter().fold(vec![1.0], |p, r| polymul(&p, &r.coeffs()))
}

fn degree(f: &[Root]) -> usize {
    f.iter().map(Root::degree).sum()
}

impl Rational {
    /// The crate's Tf from coefficients expanded here.
    fn tf(&self) -> Tf {
        let num: Vec<f64> = product(&self.num).iter().map(|c| c * self.k).collect();
        tf(&num, &product(&self.den)).expect("a valid rational function")
    }
    /// k Π(s − z)/Π(s − p), straight from the roots.
    fn value(&self, s: C) -> C {
        let n: C = self
            .num
            .iter()
            .flat_map(Root::roots)
            .map(|z| s - z)
            .product();
        let d: C = self
            .den
            .iter()
            .flat_map(Root::roots)
            .map(|p| s - p)
            .product();
        n * self.k / d
    }
    fn roots(&self) -> Vec<C> {
        self.num
            .iter()
            .chain(&self.den)
            .flat_map(Root::roots)
            .collect()
    }
    /// s is at least 2 % (of its size) from every root, so relative errors of
    /// values there are amplified at most 50 times.
    fn far_from_roots(&self, s: C) -> bool {
        self.roots()
            .iter()
            .all(|r| (s - r).norm() > 0.02 * s.norm().max(r.norm()))
    }
}

/// Twelve bins, each unused or given to one of `lists` lists, with the root's
/// place inside its bin, its angle (pairs) or half plane (real roots).
fn binned(lists: usize) -> impl Strategy<Value = Vec<(usize, Root)>> {
    prop::collection::vec(
        (
            0..=lists,
            0.1f64..0.9,
            0.0f64..1.0,
            any::<bool>(),
            any::<bool>(),
        ),
        BINS,
    )
    .prop_map(|v| {
        v.into_iter()
            .enumerate()
            .filter(|(_, b)| b.0 > 0)
            .map(|(i, (list, place, angle, is_pair, lhp))| {
                let m = 10f64.powf(-1.0 + 2.0 * (i as f64 + place) / BINS as f64);
                let root = if is_pair {
                    let th = PI * (0.1 + 0.8 * angle);
                    Root::Pair(m * th.cos(), m * th.sin())
                } else if lhp {
                    Root::Real(-m)
                } else {
                    Root::Real(m)
                };
                (list - 1, root)
            })
            .collect()
    })
}

/// Deals the binned roots to their lists, dropping a root that would take its
/// list past degree `cap`.
fn deal(v: Vec<(usize, Root)>, lists: usize, cap: usize) -> Vec<Vec<Root>> {
    let mut out = vec![Vec::new(); lists];
    for (l, r) in v {
        if degree(&out[l]) + r.degree() <= cap {
            out[l].push(r);
        }
    }
    out
}

fn gain() -> impl Strategy<Value = f64> {
    (any::<bool>(), -1.0f64..1.0).prop_map(|(neg, e)| if neg { -1.0 } else { 1.0 } * 10f64.powf(e))
}

fn rational(cap: usize) -> impl Strategy<Value = Rational> {
    (binned(2), gain()).prop_map(move |(v, k)| {
        let mut l = deal(v, 2, cap);
        let den = l.pop().unwrap();
        let num = l.pop().unwrap();
        Rational { num, den, k }
    })
}

/// Proper: the numerator's degree does not exceed the denominator's.
fn proper(cap: usize) -> impl Strategy<Value = Rational> {
    rational(cap).prop_map(|mut r| {
        if degree(&r.num) > degree(&r.den) {
            std::mem::swap(&mut r.num, &mut r.den);
        }
        r
    })
}

/// Coefficientwise within `tol` of each coefficient's own size.
fn close_each(got: &[f64], want: &[f64], tol: f64) -> bool {
    got.len() == want.len()
        && got
            .iter()
            .zip(want)
            .all(|(g, w)| (g - w).abs() <= tol * w.abs())
}

/// Coefficientwise within `tol` of the polynomial's 1-norm.
fn close_norm(got: &[f64], want: &[f64], tol: f64) -> bool {
    let norm: f64 = want.iter().map(|w| w.abs()).sum();
    got.len() == want.len()
        && got
            .iter()
            .zip(want)
            .all(|(g, w)| (g - w).abs() <= tol * norm)
}

fn tf_value(g: &Tf, s: C) -> C {
    g.num_poly().eval_c(s) / g.den_poly().eval_c(s)
}

fn rel(got: C, want: C) -> f64 {
    (got - want).norm() / want.norm()
}

fn omega() -> impl Strategy<Value = f64> {
    (-1.0f64..1.0).prop_map(|e| 10f64.powf(e))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Display prints every coefficient to within 4 ulps (`fmt_num`), parsing is
    /// exact on such text, and the denominator is already monic: 1e-9 is loose.
    #[test]
    fn printing_then_parsing_gives_the_same_function(r in rational(6)) {
        let g = r.tf();
        let text = format!("{g}");
        let h = parse(&text).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert!(
            close_each(&h.num(), &g.num(), 1e-9) && close_each(&h.den(), &g.den(), 1e-9),
            "{text}: {:?}/{:?} back as {:?}/{:?}", g.num(), g.den(), h.num(), h.den()
        );
    }

    /// Dividing out b removes its roots as approximate factors; with roots
    /// accurate to ~1e-14 the quotient's coefficients move by that times the
    /// polynomial's norm, so 1e-8 of the norm, and 1e-8 on values 2 % from roots.
    /// b takes a random subset of the roots, large ones included.
    #[test]
    fn a_times_b_over_b_is_a(
        v in binned(2),
        mask in any::<u32>(),
        ka in gain(),
        kb in gain(),
        ws in prop::collection::vec(omega(), 4),
    ) {
        // The roots whose bit is set in `mask` go to b.
        let v: Vec<(usize, Root)> = v
            .into_iter()
            .enumerate()
            .map(|(i, (l, r))| (if mask >> (i % 32) & 1 == 1 { 2 + l } else { l }, r))
            .collect();
        let mut l = deal(v, 4, 3);
        let b = Rational { den: l.pop().unwrap(), num: l.pop().unwrap(), k: kb };
        let a = Rational { den: l.pop().unwrap(), num: l.pop().unwrap(), k: ka };
        let (ga, gb) = (a.tf(), b.tf());
        let q = ga.mul(&gb).unwrap().div(&gb).unwrap();
        prop_assert!(
            close_norm(&q.num(), &ga.num(), 1e-8) && close_norm(&q.den(), &ga.den(), 1e-8),
            "{a:?} {b:?}: (a·b)/b = {q}, a = {ga}"
        );
        prop_assert_eq!(q.cancelled().len(), degree(&b.num) + degree(&b.den));
        for w in ws {
            let s = C::new(0.0, w);
            if !a.far_from_roots(s) {
                continue;
            }
            let e = rel(tf_value(&q, s), a.value(s));
            prop_assert!(e <= 1e-8, "at j{w}: relative error {e:e} in {q}");
        }
    }

    /// C(sI − A)⁻¹B + D by an LU solve at points 2 % from every root, within
    /// 1e-9 of |G| or of the terms |c_i x_i| + |D|, whichever is larger: the
    /// companion matrix of roots 0.1..10 (cond up to ~1e5) leaves that much.
    #[test]
    fn the_realisation_reproduces_the_function(
        r in proper(6),
        pts in prop::collection::vec((-1.0f64..1.0, 0.0f64..1.0), 4),
    ) {
        let g = r.tf();
        let ss = g.to_ss().unwrap();
        let n = ss.a.nrows();
        prop_assert_eq!(n, degree(&r.den));
        let cplx = |x: &f64| C::new(*x, 0.0);
        let a = ss.a.map(|x| cplx(&x));
        let b: DVector<C> = ss.b.map(|x| cplx(&x));
        let c: DVector<C> = ss.c.map(|x| cplx(&x));
        for (e, t) in pts {
            let s = C::from_polar(10f64.powf(e), 2.0 * PI * t);
            if !r.far_from_roots(s) {
                continue;
            }
            // The terms of C x + D: a biproper G near a zero is their
            // cancellation, and no evaluation beats rounding of the terms.
            let (got, terms) = if n == 0 {
                (C::new(ss.d, 0.0), ss.d.abs())
            } else {
                let m = DMatrix::<C>::identity(n, n) * s - &a;
                let x = m.lu().solve(&b).expect("s is not a pole");
                let terms: f64 = c.iter().zip(x.iter()).map(|(ci, xi)| (ci * xi).norm()).sum();
                (c.dot(&x) + ss.d, terms + ss.d.abs())
            };
            let want = r.value(s);
            let err = (got - want).norm() / want.norm().max(terms);
            prop_assert!(err <= 1e-9, "{g} at {s}: {got} vs {want} (relative {err:e})");
        }
    }

    /// A factor typed in both numerator and denominator is cancelled and
    /// changes neither the values nor the DC gain; a RHP factor is reported hidden.
    #[test]
    fn a_common_factor_changes_no_value(
        v in binned(2),
        pick in any::<usize>(),
        k in gain(),
        ws in prop::collection::vec(omega(), 4),
    ) {
        // Any root, small or large, is the common factor.
        let mut v = v;
        prop_assume!(!v.is_empty());
        let common = vec![v.remove(pick % v.len()).1];
        let mut l = deal(v, 2, 5);
        let den = l.pop().unwrap();
        let num = l.pop().unwrap();
        let r = Rational { num, den, k };
        let factors = |f: &[Root]| f.iter().map(Root::text).collect::<String>();
        let text = format!(
            "{k}*{}{}/({}{})",
            factors(&r.num),
            factors(&common),
            factors(&r.den),
            factors(&common)
        );
        let g = parse(&text).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        let cd = degree(&common);
        prop_assert_eq!(g.cancelled().len(), cd, "{}: cancelled {:?}", text, g.cancelled());
        let rhp = common.iter().flat_map(Root::roots).filter(|z| z.re >= 0.0).count();
        prop_assert_eq!(g.hidden_unstable().len(), rhp);
        prop_assert_eq!(g.num().len(), degree(&r.num) + 1);
        prop_assert_eq!(g.den().len(), degree(&r.den) + 1);
        // No root at 0 (magnitudes ≥ 0.1): the DC gain is finite.
        let dc = r.value(C::new(0.0, 0.0)).re;
        let got = g.dc_gain().expect("no pole at 0");
        prop_assert!((got - dc).abs() <= 1e-9 * dc.abs(), "{text}: DC {got} vs {dc}");
        for w in ws {
            let s = C::new(0.0, w);
            if !r.far_from_roots(s) {
                continue;
            }
            let e = rel(tf_value(&g, s), r.value(s));
            prop_assert!(e <= 1e-9, "{text} at j{w}: relative error {e:e}");
        }
    }
}
