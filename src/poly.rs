//! Real polynomials in s and their roots.
//!
//! Stored lowest power first (`c[i]` multiplies `s^i`) because the algebra is
//! simpler that way; everything public speaks python-control's order, highest
//! power first ([`Poly::from_desc`], [`Poly::desc`]).



pub use crate::roots::C64;

#[derive(Clone, Debug, PartialEq)]
pub struct Poly {
    /// Lowest power first, no trailing (highest-power) zeros; the zero
    /// polynomial is the empty vector.
    c: Vec<f64>,
}

impl Poly {
    pub fn zero() -> Poly {
        Poly { c: Vec::new() }
    }
    pub fn constant(k: f64) -> Poly {
        Poly::from_asc(vec![k])
    }
    /// The polynomial `s`.
    pub fn s() -> Poly {
        Poly::from_asc(vec![0.0, 1.0])
    }
    pub fn from_asc(mut c: Vec<f64>) -> Poly {
        while c.last() == Some(&0.0) {
            c.pop();
        }
        Poly { c }
    }
    /// From coefficients highest power first, as python-control and MATLAB write them.
    pub fn from_desc(desc: &[f64]) -> Poly {
        Poly::from_asc(desc.iter().rev().copied().collect())
    }
    /// The monic polynomial with these roots (complex ones must come in conjugate pairs).
    pub fn from_roots(roots: &[C64]) -> Poly {
        let mut p = vec![C64::new(1.0, 0.0)];
        for r in roots {
            let mut next = vec![C64::new(0.0, 0.0); p.len() + 1];
            for (i, a) in p.iter().enumerate() {
                next[i + 1] += a;
                next[i] -= a * r;
            }
            p = next;
        }
        Poly::from_asc(p.iter().map(|z| z.re).collect())
    }
    pub fn asc(&self) -> &[f64] {
        &self.c
    }
    /// Coefficients highest power first; `[0.0]` for the zero polynomial.
    pub fn desc(&self) -> Vec<f64> {
        if self.c.is_empty() {
            return vec![0.0];
        }
        self.c.iter().rev().copied().collect()
    }
    pub fn is_zero(&self) -> bool {
        self.c.is_empty()
    }
    /// Degree; the zero polynomial has degree 0 here (callers test `is_zero` first).
    pub fn degree(&self) -> usize {
        self.c.len().saturating_sub(1)
    }
    /// The same polynomial with its leading coefficient exactly 1 (for one
    /// that is 1 up to rounding).
    pub fn with_lead_one(mut self) -> Poly {
        if let Some(l) = self.c.last_mut() {
            *l = 1.0;
        }
        self
    }
    pub fn lead(&self) -> f64 {
        self.c.last().copied().unwrap_or(0.0)
    }
    pub fn is_finite(&self) -> bool {
        self.c.iter().all(|x| x.is_finite())
    }

    pub fn eval(&self, s: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &a| acc * s + a)
    }
    pub fn eval_c(&self, s: C64) -> C64 {
        self.c
            .iter()
            .rev()
            .fold(C64::new(0.0, 0.0), |acc, &a| acc * s + a)
    }

    /// The sum; a leading coefficient that is rounding noise of a cancellation
    /// (`(s+1) - s` in floating point) is dropped, judged against its own two
    /// terms, so a small but real one (`1e-16 s^2`) stays.
    pub fn add(&self, o: &Poly) -> Poly {
        let n = self.c.len().max(o.c.len());
        let term = |p: &Poly, i: usize| p.c.get(i).copied().unwrap_or(0.0);
        let mut c: Vec<f64> = (0..n).map(|i| term(self, i) + term(o, i)).collect();
        while let Some(i) = c.len().checked_sub(1) {
            let scale = term(self, i).abs() + term(o, i).abs();
            if c[i] != 0.0 && c[i].abs() > 4.0 * f64::EPSILON * scale {
                break;
            }
            c.pop();
        }
        Poly::from_asc(c)
    }
    pub fn sub(&self, o: &Poly) -> Poly {
        self.add(&o.scale(-1.0))
    }
    pub fn scale(&self, k: f64) -> Poly {
        Poly::from_asc(self.c.iter().map(|a| a * k).collect())
    }
    pub fn mul(&self, o: &Poly) -> Poly {
        if self.is_zero() || o.is_zero() {
            return Poly::zero();
        }
        let mut c = vec![0.0; self.c.len() + o.c.len() - 1];
        for (i, a) in self.c.iter().enumerate() {
            for (j, b) in o.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::from_asc(c)
    }
    pub fn pow(&self, n: u32) -> Poly {
        (0..n).fold(Poly::constant(1.0), |acc, _| acc.mul(self))
    }
    /// The quotient by a factor known to divide (a common root found by
    /// normalisation), computed in the stable direction: from the highest power
    /// down when the factor's roots are small, from the constant term up (by
    /// dividing the reversed polynomials) when they are large, so the rounding
    /// does not grow by |root| at each coefficient.
    pub fn deflate(&self, f: &Poly) -> Option<Poly> {
        if f.is_zero() || self.is_zero() || f.c.len() > self.c.len() {
            return None;
        }
        if f.c[0].abs() <= f.lead().abs() {
            return self.div_rem(f).map(|(q, _)| q);
        }
        // Roots at zero stay where they are: s^z p(s) / f(s) = s^z (p / f).
        let z = self.c.iter().take_while(|&&a| a == 0.0).count();
        let body = &self.c[z..];
        if body.len() < f.c.len() {
            return None;
        }
        let rev = |c: &[f64]| Poly {
            c: c.iter().rev().copied().collect(),
        };
        let (q, _) = rev(body).div_rem(&rev(&f.c))?;
        let len = body.len() - f.c.len() + 1;
        let mut out = vec![0.0; z];
        out.extend((0..len).map(|i| q.c.get(len - 1 - i).copied().unwrap_or(0.0)));
        Some(Poly::from_asc(out))
    }

    /// Quotient and remainder; `None` when dividing by the zero polynomial.
    pub fn div_rem(&self, d: &Poly) -> Option<(Poly, Poly)> {
        if d.is_zero() {
            return None;
        }
        if self.c.len() < d.c.len() {
            return Some((Poly::zero(), self.clone()));
        }
        let mut r = self.c.clone();
        let dn = d.c.len();
        let mut q = vec![0.0; r.len() - dn + 1];
        for k in (0..q.len()).rev() {
            let f = r[k + dn - 1] / d.lead();
            q[k] = f;
            for (j, b) in d.c.iter().enumerate() {
                r[k + j] -= f * b;
            }
            r[k + dn - 1] = 0.0;
        }
        r.truncate(dn - 1);
        Some((Poly::from_asc(q), Poly::from_asc(r)))
    }
    pub fn derivative(&self) -> Poly {
        Poly::from_asc(
            self.c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, a)| a * i as f64)
                .collect(),
        )
    }
    pub fn norm1(&self) -> f64 {
        self.c.iter().map(|a| a.abs()).sum()
    }

    /// All roots, with multiplicity: complex pairs exactly conjugate, real roots
    /// with zero imaginary part, sorted by real part then imaginary part (upper first).
    pub fn roots(&self) -> Vec<C64> {
        let mut c = self.c.clone();
        let mut roots = Vec::new();
        // Exact zero roots are split off first so they come out as exactly 0.
        let zeros = c.iter().take_while(|&&a| a == 0.0).count();
        c.drain(..zeros);
        roots.extend(std::iter::repeat(C64::new(0.0, 0.0)).take(zeros));
        let p = Poly::from_asc(c);
        if !p.is_zero() && p.degree() > 0 {
            roots.extend(crate::roots::find(&p.c));
        }
        sort_roots(&mut roots);
        roots
    }
}

/// Roots as `[re, im]` pairs, as JSON and the page carry them.
pub fn roots_json(r: &[C64]) -> Vec<[f64; 2]> {
    r.iter().map(|z| [z.re, z.im]).collect()
}

pub fn sort_roots(r: &mut [C64]) {
    crate::sort::sort_by(r, |a, b| a.re.total_cmp(&b.re).then(b.im.total_cmp(&a.im)));
}

