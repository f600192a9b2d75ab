//! Transfer functions: rational functions of s in a normal form (monic
//! denominator, common factors cancelled), their analysis and realisation.

use crate::error::{Error, ErrorKind, Result};
use crate::expr::{self, Expr, Node};
use crate::param::Params;
use crate::poly::{Poly, C64};
use crate::ss::Ss;

/// Highest degree a typed transfer function may reach; beyond it roots and
/// realisations lose all accuracy in double precision.
pub const MAX_DEGREE: usize = 40;

/// Two roots closer than this, relative to their own size, are taken as one
/// common factor (MATLAB's minreal uses sqrt(eps) in the same role, absolutely).
const CANCEL_TOL: f64 = 1e-7;
/// Closer than this, relative, but not cancelled: reported as a near-cancellation.
const NEAR_TOL: f64 = 1e-3;

/// Points on the imaginary axis at the scale of the roots, away from all of
/// them, where a cancellation must leave the value unchanged; s = 0 too
/// (the DC gain) unless a root is near it.
fn test_points(roots: &[C64]) -> Vec<C64> {
    let mut sizes: Vec<f64> = roots
        .iter()
        .map(|r| r.norm())
        .filter(|&m| m > 0.0)
        .collect();
    sizes.push(1.0);
    let far = |s: C64| {
        roots
            .iter()
            .all(|r| (r - s).norm() > 1e-3 * r.norm().max(s.norm()))
    };
    let mut pts: Vec<C64> = sizes
        .iter()
        .flat_map(|&m| [0.37 * m, 1.9 * m])
        .map(|w| C64::new(0.0, w))
        .filter(|&s| far(s))
        .collect();
    pts.truncate(6);
    if far(C64::new(0.0, 0.0)) {
        pts.push(C64::new(0.0, 0.0));
    }
    pts
}

#[derive(Clone, Debug)]
pub struct Tf {
    num: Poly,
    den: Poly,
    /// Roots removed from numerator and denominator together by normalisation.
    cancelled: Vec<C64>,
    /// (zero, pole) pairs close enough to look common but not cancelled.
    near: Vec<(C64, C64)>,
    /// The zeros and poles as the text's factors give them, where it is a
    /// product of factors: each factor's roots are as well conditioned as
    /// that factor, where the expanded polynomial's may be far worse
    /// ((s+1)(s+2)…(s+20) expanded cannot tell −13…−15 apart). None: the
    /// polynomial's own roots.
    known_zeros: Option<Vec<C64>>,
    known_poles: Option<Vec<C64>>,
}

/// Equal as functions: the same normal form (the root lists only describe it).
impl PartialEq for Tf {
    fn eq(&self, o: &Tf) -> bool {
        self.num == o.num && self.den == o.den && self.cancelled == o.cancelled && self.near == o.near
    }
}

/// A numerator and denominator as an expression builds them, with their
/// roots where its factors tell them.
struct Part {
    num: Poly,
    den: Poly,
    zeros: Option<Vec<C64>>,
    poles: Option<Vec<C64>>,
}

impl Part {
    fn poly(num: Poly) -> Part {
        Part { num, den: Poly::constant(1.0), zeros: None, poles: Some(Vec::new()) }
    }
    /// The zeros and poles, found from the polynomials where no factor told them.
    fn roots(&mut self) -> (Vec<C64>, Vec<C64>) {
        let zeros = self.zeros.get_or_insert_with(|| if self.num.is_zero() { Vec::new() } else { self.num.roots() });
        let poles = self.poles.get_or_insert_with(|| self.den.roots());
        (zeros.clone(), poles.clone())
    }
}

fn sorted(r: &[C64]) -> Vec<C64> {
    let mut r = r.to_vec();
    crate::poly::sort_roots(&mut r);
    r
}

fn joined(a: &[C64], b: &[C64]) -> Vec<C64> {
    a.iter().chain(b).copied().collect()
}

/// Removes the member nearest `r` from a known list (a cancelled factor).
fn remove_nearest(list: &mut Option<Vec<C64>>, r: C64) {
    if let Some(l) = list {
        if let Some((i, _)) = l.iter().enumerate().min_by(|a, b| (a.1 - r).norm().total_cmp(&(b.1 - r).norm())) {
            l.remove(i);
        }
    }
}

/// python-control's constructor name: numerator and denominator highest power first.
pub fn tf(num: &[f64], den: &[f64]) -> Result<Tf> {
    Tf::new(Poly::from_desc(num), Poly::from_desc(den))
}

/// Reads text such as `(s+3)/((s+1)(s+2))` or `G1(s) = 1/(0.01s+1)`.
pub fn parse(text: &str) -> Result<Tf> {
    parse_with(text, &Params::default(), &mut Vec::new())
}

/// [`parse`] with named parameters, each replaced by its value; `used`
/// collects the names the text uses.
pub fn parse_with(text: &str, params: &Params, used: &mut Vec<String>) -> Result<Tf> {
    let (offset, body) = expr::strip_label(text, "s");
    let mut vars = vec!["s", "pi"];
    vars.extend(params.names());
    let e = expr::parse(body, &vars, "a number, s or '('").map_err(|e| e.shifted(offset))?;
    let e = params.substitute(e, used);
    let part = eval(&e).map_err(|e| params.explain(e).shifted(offset))?;
    let (num, den) = (&part.num, &part.den);
    if num.degree().max(den.degree()) > MAX_DEGREE {
        return Err(Error::at(
            ErrorKind::Limit,
            (offset, text.len()),
            format!(
                "the degree exceeds {MAX_DEGREE}: double precision cannot represent it faithfully"
            ),
        ));
    }
    Tf::with_roots(part.num, part.den, part.zeros, part.poles).map_err(|e| Error {
        span: Some((offset, text.len())),
        ..e
    })
}

/// For `exp(-T s)` and `e^(-T s)` alike.
const DELAY_HINT: &str = "a time delay exp(-T s) is not a rational function: replace it by a Padé \
                          approximation such as (1 - T/2 s)/(1 + T/2 s)";

/// Evaluates the tree to numerator and denominator, not yet normalised, with
/// the roots of products taken from their factors (a sum's from its own
/// polynomial, once, when a product needs them).
fn eval(e: &Expr) -> Result<Part> {
    Ok(match &e.node {
        Node::Num(v) => Part { zeros: Some(Vec::new()), ..Part::poly(Poly::constant(*v)) },
        Node::Name(n) if n == "s" => Part { zeros: Some(vec![C64::new(0.0, 0.0)]), ..Part::poly(Poly::s()) },
        Node::Name(n) if n == "pi" => Part { zeros: Some(Vec::new()), ..Part::poly(Poly::constant(std::f64::consts::PI)) },
        Node::Name(n) => {
            let hint = match n.as_str() {
                "t" => " (a transfer function is written in s, not t)",
                "e" => " (e is not a known constant; a delay exp(-T s) is not rational)",
                "j" | "i" => {
                    " (complex numbers are read as zpk's roots, zpk([], [-1+2j, -1-2j], 5); elsewhere write a conjugate pair as a real quadratic, (s+1)^2+4 for the poles -1 ± 2j)"
                }
                _ if n.starts_with('s') && n[1..].chars().all(|c| c.is_ascii_digit()) => {
                    " (write s^2 for a power, 2*s for a product)"
                }
                _ => "",
            };
            return Err(Error::at(
                ErrorKind::Syntax,
                e.span,
                format!("unknown name '{n}': only s and pi are known{hint}"),
            ));
        }
        Node::Call(f, _) if f == "exp" => {
            return Err(Error::at(ErrorKind::Unsupported, e.span, DELAY_HINT))
        }
        Node::Call(f, _) => {
            return Err(Error::at(
                ErrorKind::Unsupported,
                e.span,
                format!(
                    "'{f}(...)' is not allowed: a transfer function is a ratio of polynomials in s"
                ),
            ))
        }
        Node::Neg(a) => {
            let a = eval(a)?;
            Part { num: a.num.scale(-1.0), ..a }
        }
        Node::Add(a, b) | Node::Sub(a, b) => {
            let (a, b) = (eval(a)?, eval(b)?);
            let (an, ad, bn, bd) = (a.num, a.den, b.num, b.den);
            if ad != bd {
                degree_bound(e, an.degree() + bd.degree(), ad.degree() + bd.degree())?;
                degree_bound(e, bn.degree() + ad.degree(), 0)?;
            }
            let bn = if matches!(e.node, Node::Sub(..)) {
                bn.scale(-1.0)
            } else {
                bn
            };
            // A sum's zeros are its numerator's own; its poles are the terms' together.
            if ad == bd {
                Part { num: an.add(&bn), den: ad, zeros: None, poles: a.poles }
            } else {
                let poles = match (a.poles, b.poles) {
                    (Some(p), Some(q)) => Some(joined(&p, &q)),
                    _ => None,
                };
                Part { num: an.mul(&bd).add(&bn.mul(&ad)), den: ad.mul(&bd), zeros: None, poles }
            }
        }
        Node::Mul(a, b) => {
            let (mut a, mut b) = (eval(a)?, eval(b)?);
            degree_bound(e, a.num.degree() + b.num.degree(), a.den.degree() + b.den.degree())?;
            let ((az, ap), (bz, bp)) = (a.roots(), b.roots());
            Part {
                num: a.num.mul(&b.num),
                den: a.den.mul(&b.den),
                zeros: Some(joined(&az, &bz)),
                poles: Some(joined(&ap, &bp)),
            }
        }
        Node::Div(a, b) => {
            let (mut a, mut d) = (eval(a)?, eval(b)?);
            if d.num.is_zero() {
                return Err(Error::at(
                    ErrorKind::Math,
                    b.span,
                    "division by zero: this divisor is zero",
                ));
            }
            degree_bound(e, a.num.degree() + d.den.degree(), a.den.degree() + d.num.degree())?;
            let ((az, ap), (dz, dp)) = (a.roots(), d.roots());
            Part {
                num: a.num.mul(&d.den),
                den: a.den.mul(&d.num),
                zeros: Some(joined(&az, &dp)),
                poles: Some(joined(&ap, &dz)),
            }
        }
        Node::Pow(a, _) if matches!(&a.node, Node::Name(n) if n == "e") => {
            return Err(Error::at(ErrorKind::Unsupported, e.span, DELAY_HINT))
        }
        Node::Pow(base, p) => {
            let n = integer_exponent(p)?;
            let mut a = eval(base)?;
            let k = n.unsigned_abs() as usize;
            degree_bound(e, a.num.degree() * k, a.den.degree() * k)?;
            if n < 0 && a.num.is_zero() {
                return Err(Error::at(
                    ErrorKind::Math,
                    base.span,
                    "division by zero: a zero base with a negative exponent",
                ));
            }
            let (z, q) = a.roots();
            let times = |r: &[C64]| r.iter().copied().cycle().take(r.len() * k).collect::<Vec<_>>();
            let (zk, pk) = (Some(times(&z)), Some(times(&q)));
            if n >= 0 {
                Part { num: a.num.pow(n as u32), den: a.den.pow(n as u32), zeros: zk, poles: pk }
            } else {
                Part { num: a.den.pow((-n) as u32), den: a.num.pow((-n) as u32), zeros: pk, poles: zk }
            }
        }
    })
}

/// Intermediate degrees may pass [`MAX_DEGREE`] (factors that cancel later)
/// but not this: the bound is checked before a product or power is expanded,
/// so no text costs more than a few products of this size.
const MAX_INTERMEDIATE_DEGREE: usize = 4 * MAX_DEGREE;

fn degree_bound(e: &Expr, num: usize, den: usize) -> Result<()> {
    if num.max(den) > MAX_INTERMEDIATE_DEGREE {
        return Err(Error::at(
            ErrorKind::Limit,
            e.span,
            format!(
                "this part expands to degree {}: the limit is {MAX_DEGREE}, since double precision cannot represent more faithfully",
                num.max(den)
            ),
        ));
    }
    Ok(())
}

/// The exponent must be a constant integer of modest size.
pub(crate) fn integer_exponent(p: &Expr) -> Result<i32> {
    let Part { num: n, den: d, .. } = eval(p).map_err(|_| {
        Error::at(
            ErrorKind::Unsupported,
            p.span,
            "the exponent must be a whole number such as 2 or -1",
        )
    })?;
    if n.degree() > 0 || d.degree() > 0 {
        return Err(Error::at(
            ErrorKind::Unsupported,
            p.span,
            "the exponent must be a number, not depend on s",
        ));
    }
    let v = n.eval(0.0) / d.eval(0.0);
    if v.fract() != 0.0 {
        return Err(Error::at(
            ErrorKind::Unsupported,
            p.span,
            format!("the exponent {} is not a whole number: only integer powers are rational", crate::decimal::num(v)),
        ));
    }
    if v.abs() > MAX_DEGREE as f64 {
        return Err(Error::at(
            ErrorKind::Limit,
            p.span,
            format!("the exponent {} is too large: at most {MAX_DEGREE} in size", crate::decimal::num(v)),
        ));
    }
    Ok(v as i32)
}

impl Tf {
    /// Normalises `num/den`: cancels common roots (kept in [`Tf::cancelled`]) and
    /// makes the denominator monic.
    pub fn new(num: Poly, den: Poly) -> Result<Tf> {
        Tf::with_roots(num, den, None, None)
    }

    /// [`Tf::new`] with the zeros and poles where they are known from factors
    /// (they must be the roots of `num` and `den`, with multiplicity).
    fn with_roots(num: Poly, den: Poly, known_zeros: Option<Vec<C64>>, known_poles: Option<Vec<C64>>) -> Result<Tf> {
        if den.is_zero() {
            return Err(Error::new(ErrorKind::Math, "the denominator is zero"));
        }
        if !num.is_finite() || !den.is_finite() {
            return Err(Error::new(
                ErrorKind::Math,
                "a coefficient overflowed double precision: use smaller numbers or a lower degree",
            ));
        }
        // A list that does not match its polynomial's degree (a leading coefficient
        // that underflowed in a product) says nothing: the polynomial's own roots then.
        let known_zeros = known_zeros.filter(|z| num.is_zero() || z.len() == num.degree());
        let known_poles = known_poles.filter(|p| p.len() == den.degree());
        let mut tf = Tf {
            num,
            den,
            cancelled: Vec::new(),
            near: Vec::new(),
            known_zeros,
            known_poles,
        };
        if tf.num.is_zero() {
            tf.den = Poly::constant(1.0);
            tf.known_zeros = Some(Vec::new());
            tf.known_poles = Some(Vec::new());
        } else {
            tf.cancel_common_roots();
        }
        let lead = tf.den.lead();
        tf.num = tf.num.scale(1.0 / lead);
        tf.den = tf.den.scale(1.0 / lead);
        // 49·fl(1/49) is not 1: the leading coefficient is set, as the realisation assumes.
        tf.den = tf.den.with_lead_one();
        // A tiny leading coefficient (1e-320 s + 1) makes the monic form overflow,
        // or a root (bounded by Cauchy's 1 + max |a_i / a_n|) beyond double precision.
        let cauchy = |p: &Poly| {
            p.asc()
                .iter()
                .map(|a| (a / p.lead()).abs())
                .fold(0.0, f64::max)
        };
        if !tf.num.is_finite()
            || !tf.den.is_finite()
            || (!tf.num.is_zero() && !cauchy(&tf.num).is_finite())
        {
            return Err(Error::new(
                ErrorKind::Math,
                "a coefficient or a root overflows double precision (a leading coefficient is tiny beside the \
                 others): use numbers of more similar sizes",
            ));
        }
        Ok(tf)
    }

    pub fn constant(k: f64) -> Tf {
        Tf {
            num: Poly::constant(k),
            den: Poly::constant(1.0),
            cancelled: Vec::new(),
            near: Vec::new(),
            known_zeros: Some(Vec::new()),
            known_poles: Some(Vec::new()),
        }
    }

    /// Cancels each zero that matches a pole within [`CANCEL_TOL`] of the
    /// roots' own size, one factor per match, so multiplicities are kept
    /// (`(s+1)^6/(s+1)^7` is `1/(s+1)`). A pair within [`NEAR_TOL`] is not
    /// cancelled but recorded. A right-half-plane zero never meets a left-half-plane
    /// pole here, and a cancellation that would move the value at the test points
    /// (a pole or zero thrown away) is refused.
    fn cancel_common_roots(&mut self) {
        let zeros = self.zeros();
        let mut poles = self.poles();
        let all_roots: Vec<C64> = zeros.iter().chain(&poles).copied().collect();
        let mut common = Vec::new();
        for z in zeros {
            if z.im < 0.0 {
                continue; // the upper member of a pair stands for both
            }
            let rel = |p: &C64| {
                let size = p.norm().max(z.norm());
                if size == 0.0 {
                    0.0
                } else {
                    (p - z).norm() / size
                }
            };
            let same_side = |p: &C64| (p.re < 0.0) == (z.re < 0.0);
            let nearest = |side: bool| {
                poles
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p.im >= 0.0 && (!side || same_side(p)))
                    .min_by(|a, b| rel(a.1).total_cmp(&rel(b.1)))
                    .map(|(i, p)| (i, rel(p)))
            };
            // Close relative to the roots' size, and to their distance from the axis:
            // a lightly damped pair shapes the response within that distance, so
            // (s²+2e-12s+1)/(s²+1.8e-7s+1) is a notch, not 1. Equal to rounding always cancels.
            let damping = |i: usize| poles[i].re.abs().max(z.re.abs());
            let cancel = nearest(true).filter(|&(i, d)| {
                d <= CANCEL_TOL
                    && (d <= 64.0 * f64::EPSILON
                        || d * poles[i].norm().max(z.norm()) <= 1e-6 * damping(i))
            });
            let Some((i, _)) = cancel else {
                // Not cancelled; close to a pole (on either side of the axis) is worth a word.
                if let Some((i, _)) = nearest(false).filter(|&(_, d)| d <= NEAR_TOL) {
                    self.near.push((z, poles[i]));
                }
                continue;
            };
            let p = poles.remove(i);
            if p.im != 0.0 || z.im != 0.0 {
                if let Some(j) = poles.iter().position(|q| *q == p.conj()) {
                    poles.remove(j);
                }
                common.push(C64::new(
                    0.5 * (p.re + z.re),
                    0.5 * (p.im.abs() + z.im.abs()),
                ));
            } else {
                common.push(C64::new(0.5 * (p.re + z.re), 0.0));
            }
        }
        if common.is_empty() {
            return;
        }
        let probes = test_points(&all_roots);
        let before: Vec<C64> = probes
            .iter()
            .map(|&s| self.num.eval_c(s) / self.den.eval_c(s))
            .collect();
        // Whether n/d leaves the values at the test points where they were.
        let moved = |n: &Poly, d: &Poly| {
            probes.iter().zip(&before).any(|(&s, v)| {
                let w = n.eval_c(s) / d.eval_c(s);
                !((w - v).norm() <= 1e-6 * v.norm())
            })
        };
        for r in common {
            let factor = if r.im == 0.0 {
                Poly::from_asc(vec![-r.re, 1.0])
            } else {
                Poly::from_asc(vec![r.norm_sqr(), -2.0 * r.re, 1.0])
            };
            let (Some(n), Some(d)) = (self.num.deflate(&factor), self.den.deflate(&factor)) else {
                continue;
            };
            if moved(&n, &d) {
                self.near.push((r, r));
                continue;
            }
            self.num = n;
            self.den = d;
            self.cancelled.push(r);
            for c in if r.im != 0.0 { vec![r, r.conj()] } else { vec![r] } {
                remove_nearest(&mut self.known_zeros, c);
                remove_nearest(&mut self.known_poles, c);
            }
            if r.im != 0.0 {
                self.cancelled.push(r.conj());
            }
        }
        // Deflating by the pair's mean moves the roots left behind: a near pair
        // cancelled in (s+1.0000001)/((s+1)(s+2)) left s + 1.9999998. Where the
        // roots are known from the text's factors, the polynomials are rebuilt
        // from them, with the gain that keeps deflation's DC gain (the
        // unreduced function's, to rounding), if the values stay where they were.
        if let (false, Some(zs), Some(ps)) = (self.cancelled.is_empty(), &self.known_zeros, &self.known_poles) {
            let d = Poly::from_roots(ps).scale(self.den.lead());
            let n = Poly::from_roots(zs);
            let (n0, d0, kept0, kept_d0) = (n.eval(0.0), d.eval(0.0), self.num.eval(0.0), self.den.eval(0.0));
            let k = if n0 != 0.0 && d0 != 0.0 && kept0 != 0.0 && kept_d0 != 0.0 {
                kept0 / kept_d0 * d0 / n0
            } else {
                self.num.lead() * d.lead() / self.den.lead()
            };
            let n = if self.num.is_zero() { self.num.clone() } else { n.scale(k) };
            let same = n.degree() == self.num.degree()
                && d.degree() == self.den.degree()
                && n.is_finite()
                && d.is_finite()
                && !moved(&n, &d);
            if same {
                self.num = n;
                self.den = d;
            }
        }
    }

    /// Numerator, highest power first.
    pub fn num(&self) -> Vec<f64> {
        self.num.desc()
    }
    /// Denominator, highest power first, monic.
    pub fn den(&self) -> Vec<f64> {
        self.den.desc()
    }
    pub fn num_poly(&self) -> &Poly {
        &self.num
    }
    pub fn den_poly(&self) -> &Poly {
        &self.den
    }
    pub fn cancelled(&self) -> &[C64] {
        &self.cancelled
    }
    /// (zero, pole) pairs that nearly cancel but were kept: a pole-zero pair
    /// within 0.1 % of each other, or a factor whose removal would change the value.
    pub fn near_cancellations(&self) -> &[(C64, C64)] {
        &self.near
    }
    /// Cancelled roots with Re ≥ 0: modes that the input-output map hides but
    /// that still grow inside any realisation of the unsimplified expression.
    pub fn hidden_unstable(&self) -> Vec<C64> {
        self.cancelled
            .iter()
            .copied()
            .filter(|r| r.re >= 0.0)
            .collect()
    }
    pub fn is_zero(&self) -> bool {
        self.num.is_zero()
    }
    /// The poles with multiplicity, sorted as [`Poly::roots`] sorts them;
    /// from the text's factors where it has them.
    pub fn poles(&self) -> Vec<C64> {
        match &self.known_poles {
            Some(p) => sorted(p),
            None => self.den.roots(),
        }
    }
    pub fn zeros(&self) -> Vec<C64> {
        if self.num.is_zero() {
            return Vec::new();
        }
        match &self.known_zeros {
            Some(z) => sorted(z),
            None => self.num.roots(),
        }
    }
    /// The zpk gain: leading numerator over leading denominator coefficient.
    pub fn gain(&self) -> f64 {
        self.num.lead() / self.den.lead()
    }
    /// G(0); `None` when G has a pole at s = 0 (the DC gain is infinite).
    pub fn dc_gain(&self) -> Option<f64> {
        let d = self.den.eval(0.0);
        if d == 0.0 {
            return None;
        }
        Some(self.num.eval(0.0) / d)
    }
    /// deg(den) − deg(num); the zero function counts as relative degree 0.
    pub fn relative_degree(&self) -> i64 {
        if self.num.is_zero() {
            return 0;
        }
        self.den.degree() as i64 - self.num.degree() as i64
    }
    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0
    }
    pub fn is_strictly_proper(&self) -> bool {
        self.num.is_zero() || self.relative_degree() > 0
    }
    /// Every pole in the open left half plane.
    pub fn is_stable(&self) -> bool {
        self.poles().iter().all(|p| p.re < 0.0)
    }
    /// Every zero in the open left half plane.
    pub fn is_minimum_phase(&self) -> bool {
        self.zeros().iter().all(|z| z.re < 0.0)
    }
    /// G(jω).
    pub fn freq_response(&self, w: f64) -> C64 {
        let s = C64::new(0.0, w);
        self.num.eval_c(s) / self.den.eval_c(s)
    }

    pub fn add(&self, o: &Tf) -> Result<Tf> {
        if self.den == o.den {
            return Tf::new(self.num.add(&o.num), self.den.clone());
        }
        Tf::new(
            self.num.mul(&o.den).add(&o.num.mul(&self.den)),
            self.den.mul(&o.den),
        )
    }
    pub fn sub(&self, o: &Tf) -> Result<Tf> {
        self.add(&o.scale(-1.0))
    }
    pub fn mul(&self, o: &Tf) -> Result<Tf> {
        let both = |a: &Option<Vec<C64>>, b: &Option<Vec<C64>>| Some(joined(a.as_ref()?, b.as_ref()?));
        Tf::with_roots(
            self.num.mul(&o.num),
            self.den.mul(&o.den),
            both(&self.known_zeros, &o.known_zeros),
            both(&self.known_poles, &o.known_poles),
        )
    }
    pub fn div(&self, o: &Tf) -> Result<Tf> {
        if o.is_zero() {
            return Err(Error::new(
                ErrorKind::Math,
                "division by a zero transfer function",
            ));
        }
        Tf::new(self.num.mul(&o.den), self.den.mul(&o.num))
    }
    pub fn scale(&self, k: f64) -> Tf {
        Tf {
            num: self.num.scale(k),
            den: self.den.clone(),
            cancelled: self.cancelled.clone(),
            near: self.near.clone(),
            known_zeros: if k == 0.0 { Some(Vec::new()) } else { self.known_zeros.clone() },
            known_poles: self.known_poles.clone(),
        }
    }

    /// A minimal realisation in controllable canonical form (python-control's
    /// tf2ss); minimal because the normal form is coprime.
    pub fn to_ss(&self) -> Result<Ss> {
        let rd = self.relative_degree();
        if rd < 0 {
            return Err(Error::new(
                ErrorKind::Math,
                format!(
                    "it is improper by {} degree{}: the numerator's degree exceeds the denominator's, so no state-space realisation exists",
                    -rd,
                    if rd == -1 { "" } else { "s" }
                ),
            ));
        }
        let n = self.den.degree();
        let a = self.den.asc(); // monic: a[n] = 1
        let b: Vec<f64> = (0..=n)
            .map(|i| self.num.asc().get(i).copied().unwrap_or(0.0))
            .collect();
        let d = b[n];
        let mut ss = Ss::zeros(n);
        for j in 0..n {
            // x1' = -a_{n-1} x1 - ... - a_0 xn + u
            ss.a[(0, j)] = -a[n - 1 - j];
            // y = sum (b_i - d a_i) s^i terms
            ss.c[j] = b[n - 1 - j] - d * a[n - 1 - j];
        }
        for i in 1..n {
            ss.a[(i, i - 1)] = 1.0;
        }
        if n > 0 {
            ss.b[0] = 1.0;
        }
        ss.d = d;
        Ok(ss)
    }
}

impl std::fmt::Display for Tf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = poly_text(&self.num);
        if self.den.degree() == 0 {
            return write!(f, "{n}");
        }
        let d = poly_text(&self.den);
        let wrap = |t: String, p: &Poly| {
            if p.asc().iter().filter(|c| **c != 0.0).count() > 1 {
                format!("({t})")
            } else {
                t
            }
        };
        write!(f, "{}/{}", wrap(n, &self.num), wrap(d, &self.den))
    }
}

/// `s^2 + 3 s + 2`, with coefficients printed shortest-exact.
pub fn poly_text(p: &Poly) -> String {
    if p.is_zero() {
        return "0".into();
    }
    let mut out = String::new();
    for (i, &c) in p.asc().iter().enumerate().rev() {
        if c == 0.0 {
            continue;
        }
        let neg = c < 0.0;
        let mag = c.abs();
        if out.is_empty() {
            if neg {
                out.push('-');
            }
        } else {
            out.push_str(if neg { " - " } else { " + " });
        }
        let coef = if mag == 1.0 && i > 0 {
            String::new()
        } else {
            format!("{}", fmt_num(mag))
        };
        let pow = match i {
            0 => String::new(),
            1 => "s".into(),
            _ => format!("s^{i}"),
        };
        let sep = if !coef.is_empty() && !pow.is_empty() {
            " "
        } else {
            ""
        };
        out.push_str(&format!("{coef}{sep}{pow}"));
    }
    out
}

pub use crate::decimal::fmt_num;
