//! Reference signals typed as text, and the linear generators (exosystems)
//! that produce them exactly inside the simulated loop.
//!
//! A signal is a finite sum of constant multiples of `1`, `t`, `step(t - t0)`,
//! `sin(w t + phi)` and `exp(a t)` (`cos` is a shifted `sin`). Each basis
//! function is the output of a small autonomous linear system, so the loop and
//! its references form one linear system (FIGURE1.md: r1, r2).

use crate::error::{Error, ErrorKind, Result};
use crate::expr::{self, Expr, Node};
use nalgebra::{DMatrix, DVector};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Basis {
    One,
    Ramp,
    /// Unit step at t0, right-continuous: 1 for t ≥ t0.
    Step(f64),
    /// sin(w t + phi).
    Sin(f64, f64),
    /// exp(a t).
    Exp(f64),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    pub terms: Vec<(f64, Basis)>,
}

/// The generator of a signal: `z' = a z`, value `c·z`, `z(0) = z0`, and
/// `jumps` (time, state index, amount): the state steps by that amount then.
/// All steps of a signal share one state, so the loop's size does not grow
/// with their number.
#[derive(Clone, Debug)]
pub struct Generator {
    pub a: DMatrix<f64>,
    pub c: DVector<f64>,
    pub z0: DVector<f64>,
    pub jumps: Vec<(f64, usize, f64)>,
}

const EXPECTED: &str = "a number, t, sin(...), cos(...), exp(...), step(...) or '('";

/// Most terms a reference may have after like terms are merged: each
/// sinusoid or exponential adds states to the loop.
pub const MAX_TERMS: usize = 64;
/// Most distinct steps a reference may have: each is an event of the run.
pub const MAX_STEPS: usize = 10_000;
/// The fastest rate (1/s) of an exponential or sinusoid a reference may have:
/// beyond it one exact step of the loop mixes time scales too far apart for
/// double precision (ARCHITECTURE.md, "Numerical guarantees").
pub const MAX_RATE: f64 = 1e9;

/// Reads text such as `sin(0.4*pi*t)` or `r1(t) = 0.5 step(t-3) + cos(2t)`.
pub fn parse(text: &str) -> Result<Signal> {
    parse_with(text, &crate::param::Params::default(), &mut Vec::new())
}

/// [`parse`] with named parameters, each replaced by its value; `used`
/// collects the names the text uses.
pub fn parse_with(text: &str, params: &crate::param::Params, used: &mut Vec<String>) -> Result<Signal> {
    let (offset, body) = expr::strip_label(text, "t");
    let mut vars = vec!["t", "pi"];
    vars.extend(params.names());
    let e = expr::parse(body, &vars, EXPECTED).map_err(|e| e.shifted(offset))?;
    let e = params.substitute(e, used);
    let s = eval(&e).map_err(|e| params.explain(e).shifted(offset))?;
    let whole = (offset, text.len());
    let finite = s.terms.iter().all(|(k, b)| {
        k.is_finite()
            && match *b {
                Basis::One | Basis::Ramp => true,
                Basis::Step(t0) => t0.is_finite(),
                Basis::Sin(w, p) => w.is_finite() && p.is_finite(),
                Basis::Exp(a) => a.is_finite(),
            }
    });
    if !finite {
        return Err(Error::at(
            ErrorKind::Math,
            whole,
            "a number in this reference overflows double precision: use smaller numbers",
        ));
    }
    let fastest = s
        .terms
        .iter()
        .map(|(_, b)| match *b {
            Basis::Sin(w, _) => w.abs(),
            Basis::Exp(a) => a.abs(),
            _ => 0.0,
        })
        .fold(0.0, f64::max);
    if fastest > MAX_RATE {
        return Err(Error::at(
            ErrorKind::Limit,
            whole,
            format!(
                "a rate of {} per second is faster than the simulation resolves (at most {}): \
                 use a slower exponential or sinusoid",
                crate::tf::fmt_num(fastest),
                crate::decimal::exp(MAX_RATE)
            ),
        ));
    }
    let steps = s
        .terms
        .iter()
        .filter(|(_, b)| matches!(b, Basis::Step(_)))
        .count();
    let others = s.terms.len() - steps;
    if others > MAX_TERMS || steps > MAX_STEPS {
        return Err(Error::at(
            ErrorKind::Limit,
            whole,
            format!(
                "this reference has {others} terms and {steps} steps: at most {MAX_TERMS} terms besides steps and \
                 {MAX_STEPS} steps are allowed; merge or drop some"
            ),
        ));
    }
    Ok(s)
}

fn unsupported(e: &Expr, msg: impl Into<String>) -> Error {
    Error::at(ErrorKind::Unsupported, e.span, msg)
}

impl Signal {
    fn constant(k: f64) -> Signal {
        Signal {
            terms: vec![(k, Basis::One)],
        }
        .cleaned()
    }
    /// Merges equal basis functions and drops zero terms.
    fn cleaned(mut self) -> Signal {
        let mut out: Vec<(f64, Basis)> = Vec::new();
        for (k, b) in self.terms.drain(..) {
            match out.iter_mut().find(|(_, ob)| *ob == b) {
                Some(t) => t.0 += k,
                None => out.push((k, b)),
            }
        }
        out.retain(|(k, _)| *k != 0.0);
        Signal { terms: out }
    }
    fn as_constant(&self) -> Option<f64> {
        match self.terms.as_slice() {
            [] => Some(0.0),
            [(k, Basis::One)] => Some(*k),
            _ => None,
        }
    }
    /// `w t + c` as (w, c), if the signal is affine in t.
    fn as_affine(&self) -> Option<(f64, f64)> {
        let mut w = 0.0;
        let mut c = 0.0;
        for (k, b) in &self.terms {
            match b {
                Basis::One => c += k,
                Basis::Ramp => w += k,
                _ => return None,
            }
        }
        Some((w, c))
    }
    fn scale(mut self, k: f64) -> Signal {
        for t in self.terms.iter_mut() {
            t.0 *= k;
        }
        self.cleaned()
    }
    fn plus(mut self, o: Signal) -> Signal {
        self.terms.extend(o.terms);
        self.cleaned()
    }

    /// The value at time t, from the closed form.
    pub fn eval(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|(k, b)| {
                k * match *b {
                    Basis::One => 1.0,
                    Basis::Ramp => t,
                    Basis::Step(t0) => (t >= t0) as u8 as f64,
                    Basis::Sin(w, p) => (w * t + p).sin(),
                    Basis::Exp(a) => (a * t).exp(),
                }
            })
            .sum()
    }

    /// When r is `A sin(w t + phi)` (alone, maybe plus a constant): (A, w).
    pub fn sinusoid(&self) -> Option<(f64, f64)> {
        let sines: Vec<_> = self
            .terms
            .iter()
            .filter(|(_, b)| matches!(b, Basis::Sin(..)))
            .collect();
        let others_const = self
            .terms
            .iter()
            .all(|(_, b)| matches!(b, Basis::Sin(..) | Basis::One));
        match sines.as_slice() {
            [(k, Basis::Sin(w, _))] if others_const && *w != 0.0 => Some((k.abs(), w.abs())),
            _ => None,
        }
    }

    /// Times at which the signal steps.
    pub fn step_times(&self) -> Vec<f64> {
        self.terms
            .iter()
            .filter_map(|(_, b)| {
                if let Basis::Step(t0) = b {
                    Some(*t0)
                } else {
                    None
                }
            })
            .collect()
    }

    pub fn generator(&self) -> Generator {
        let has_steps = self.terms.iter().any(|(_, b)| matches!(b, Basis::Step(_)));
        let n: usize = self
            .terms
            .iter()
            .map(|(_, b)| match b {
                Basis::Ramp | Basis::Sin(..) => 2,
                Basis::Step(_) => 0,
                _ => 1,
            })
            .sum::<usize>()
            + has_steps as usize;
        let mut g = Generator {
            a: DMatrix::zeros(n, n),
            c: DVector::zeros(n),
            z0: DVector::zeros(n),
            jumps: Vec::new(),
        };
        // The shared step state comes last: 1 in the output, its jumps the amounts.
        let steps = n - has_steps as usize;
        if has_steps {
            g.c[steps] = 1.0;
        }
        let mut i = 0;
        for &(k, b) in &self.terms {
            match b {
                Basis::One => {
                    g.c[i] = k;
                    g.z0[i] = 1.0;
                    i += 1;
                }
                Basis::Ramp => {
                    // z = [t, 1]
                    g.a[(i, i + 1)] = 1.0;
                    g.c[i] = k;
                    g.z0[i + 1] = 1.0;
                    i += 2;
                }
                Basis::Step(t0) => {
                    if t0 <= 0.0 {
                        g.z0[steps] += k;
                    } else {
                        g.jumps.push((t0, steps, k));
                    }
                }
                Basis::Sin(w, p) => {
                    // z = [sin(w t + p), cos(w t + p)]
                    g.a[(i, i + 1)] = w;
                    g.a[(i + 1, i)] = -w;
                    g.c[i] = k;
                    g.z0[i] = p.sin();
                    g.z0[i + 1] = p.cos();
                    i += 2;
                }
                Basis::Exp(a) => {
                    g.a[(i, i)] = a;
                    g.c[i] = k;
                    g.z0[i] = 1.0;
                    i += 1;
                }
            }
        }
        g
    }
}

fn eval(e: &Expr) -> Result<Signal> {
    Ok(match &e.node {
        Node::Num(v) => Signal::constant(*v),
        Node::Name(n) if n == "t" => Signal {
            terms: vec![(1.0, Basis::Ramp)],
        },
        Node::Name(n) if n == "pi" => Signal::constant(std::f64::consts::PI),
        Node::Name(n) => {
            let hint = if n == "s" {
                " (a reference is a function of time t, not of s)"
            } else {
                ""
            };
            return Err(Error::at(
                ErrorKind::Syntax,
                e.span,
                format!("unknown name '{n}': only t and pi are known, with sin, cos, exp and step{hint}"),
            ));
        }
        Node::Neg(a) => eval(a)?.scale(-1.0),
        Node::Add(a, b) => eval(a)?.plus(eval(b)?),
        Node::Sub(a, b) => eval(a)?.plus(eval(b)?.scale(-1.0)),
        Node::Mul(a, b) => {
            let (x, y) = (eval(a)?, eval(b)?);
            match (x.as_constant(), y.as_constant()) {
                (Some(k), _) => y.scale(k),
                (_, Some(k)) => x.scale(k),
                _ => {
                    return Err(unsupported(
                        e,
                        "a product of two time functions is not supported: a reference is a sum of constant \
                         multiples of 1, t, step(t-t0), sin(w*t+phi), cos(w*t+phi) and exp(-a*t)",
                    ))
                }
            }
        }
        Node::Div(a, b) => {
            let (x, y) = (eval(a)?, eval(b)?);
            match y.as_constant() {
                Some(k) if k != 0.0 => x.scale(1.0 / k),
                Some(_) => return Err(Error::at(ErrorKind::Math, b.span, "division by zero")),
                None => {
                    return Err(unsupported(
                        b,
                        "only division by a number is supported in a reference",
                    ))
                }
            }
        }
        Node::Pow(a, p) => {
            let (x, y) = (eval(a)?, eval(p)?);
            match (x.as_constant(), y.as_constant()) {
                (Some(base), Some(ex)) => {
                    let v = base.powf(ex);
                    if !v.is_finite() {
                        return Err(Error::at(ErrorKind::Math, e.span, "this power is not a finite real number"));
                    }
                    Signal::constant(v)
                }
                _ if y.as_constant() == Some(1.0) => x,
                _ => {
                    return Err(unsupported(
                        e,
                        "powers of t are not supported: use t itself, or a sum of the supported functions",
                    ))
                }
            }
        }
        Node::Call(f, arg) => {
            let inner = eval(arg)?;
            let Some((w, c)) = inner.as_affine() else {
                return Err(unsupported(
                    arg,
                    format!("the argument of {f} must be of the form w*t + c"),
                ));
            };
            match f.as_str() {
                "sin" if w == 0.0 => Signal::constant(c.sin()),
                "cos" if w == 0.0 => Signal::constant(c.cos()),
                "exp" if w == 0.0 => Signal::constant(c.exp()),
                "sin" => Signal {
                    terms: vec![(1.0, Basis::Sin(w, c))],
                },
                "cos" => Signal {
                    terms: vec![(1.0, Basis::Sin(w, c + std::f64::consts::FRAC_PI_2))],
                },
                "exp" => Signal {
                    terms: vec![(c.exp(), Basis::Exp(w))],
                }
                .cleaned(),
                "step" | "heaviside" | "u" => {
                    if w == 0.0 {
                        Signal::constant((c >= 0.0) as u8 as f64)
                    } else if w > 0.0 {
                        Signal {
                            terms: vec![(1.0, Basis::Step(-c / w))],
                        }
                    } else {
                        // step(c - |w| t) = 1 - step(t - c/|w|), a falling edge
                        Signal {
                            terms: vec![(1.0, Basis::One), (-1.0, Basis::Step(-c / w))],
                        }
                        .cleaned()
                    }
                }
                _ => {
                    return Err(unsupported(
                        e,
                        format!(
                        "unknown function '{f}': the functions known are sin, cos, exp and step"
                    ),
                    ))
                }
            }
        }
    })
}
