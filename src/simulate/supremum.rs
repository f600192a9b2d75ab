//! Maxima over continuous time (issue 22, item 2). Every sample is exact, so a
//! maximum can be too: between events a signal is c·e^{Mτ}z, whose Taylor
//! series in τ is summed here (the products B^j z in the mode's balanced
//! coordinates, on pieces short enough that ‖B‖τ ≤ 1, where 18 terms reach
//! rounding) and maximised in absolute value.
//!
//! The windows searched (see `sup_abs`) are those that open at a jump (the right
//! limit at the fault, where y, d̂ and u2 jump; a repair; a reference step) and
//! the two sample intervals around each sampled peak that may hide more than
//! the supremum found. A search cut short (too many candidates, a loop too fast
//! for its series) says so: the metrics' `maxima_note`.

use super::Stepper;
use crate::ss::Sig;
use nalgebra::{DMatrix, DVector};

/// Taylor terms per piece: with ‖B‖τ ≤ 1 the remainder is below 1/19! ≈ 8e-18.
const TERMS: usize = 18;
/// Most sampled peaks searched, the likeliest first; more that may hide a
/// higher value leave the search not whole.
const PEAK_WINDOWS: usize = 12;
/// Most jumps (right limits) searched in one range.
const EVENT_WINDOWS: usize = 64;
/// Most pieces one window is cut into (‖B‖τ ≤ 1 each): beyond, the loop is far
/// faster than the sample step, and the search is not whole.
const MAX_PIECES: usize = 256;
/// Critical points are bracketed on this many sub-intervals of a piece.
const BRACKETS: usize = 8;
/// Most multiply-adds one window's series may take (pieces × terms × n²):
/// beyond, a loop with many states is too fast for its sample step, and only
/// the window's right limit is read (a note says so).
const WINDOW_BUDGET: usize = 1 << 22;

/// A mode's M balanced by powers of two (`roots::balance`): B = D⁻¹ M D, whose
/// norm is near the spectral radius where M's (a companion block's large
/// coefficients) is not, so the series needs pieces by the loop's speed.
#[derive(Clone, Debug)]
pub(crate) struct Balanced {
    b: DMatrix<f64>,
    d: Vec<f64>,
    norm: f64,
}

impl Balanced {
    /// e^{Mτ} z by its Taylor series in balanced coordinates, where ‖B‖τ ≤ 1 (terms
    /// until they vanish against z); `None` beyond, where e^{Mτ} is to be formed.
    pub(super) fn exp_times(&self, z: &DVector<f64>, tau: f64) -> Option<DVector<f64>> {
        if !(self.norm * tau <= 1.0) {
            return None;
        }
        let mut term = DVector::from_iterator(z.len(), z.iter().zip(&self.d).map(|(z, d)| z / d));
        let scale = term.amax();
        let mut sum = term.clone();
        let mut next = term.clone();
        for k in 1..40 {
            next.gemv(tau / k as f64, &self.b, &term, 0.0);
            std::mem::swap(&mut term, &mut next);
            sum += &term;
            if term.amax() <= 1e-17 * scale {
                break;
            }
        }
        for (v, d) in sum.iter_mut().zip(&self.d) {
            *v *= d;
        }
        Some(sum)
    }
}

pub(super) fn balanced(sys: &super::System, mode: super::Mode) -> &Balanced {
    sys.balanced[mode.index()].get_or_init(|| {
        let mut b = sys.lti(mode).m.clone();
        let d = crate::roots::balance(&mut b);
        let norm = b.column_iter().map(|c| c.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
        Balanced { b, d, norm }
    })
}

/// A run from its start on: each piece a stepper at the time it begins
/// (a repair starts one), in time order.
#[derive(Clone)]
pub(super) struct Trajectory<'a> {
    pieces: Vec<Stepper<'a>>,
}

/// `st`'s state on `sys` (the same system), without its noise or watch.
fn bare<'a>(sys: &'a super::System, st: &Stepper) -> Stepper<'a> {
    Stepper::at(sys, st.mode, st.z.clone(), st.t, st.next_jump)
}

impl<'a> Trajectory<'a> {
    pub fn from(sys: &'a super::System, st: &Stepper) -> Trajectory<'a> {
        Trajectory { pieces: vec![bare(sys, st)] }
    }

    /// The same run, with a later stepper it may start from (a checkpoint).
    pub fn with(mut self, st: &Stepper) -> Trajectory<'a> {
        let sys = self.pieces[0].sys;
        self.pieces.push(bare(sys, st));
        self
    }

    /// The same run, repaired at `t` (the state continuous).
    pub fn repaired_at(mut self, t: f64) -> Trajectory<'a> {
        let mut r = self.at(t);
        r.repair();
        self.pieces.push(r);
        self
    }

    /// The stepper at `t`, from the last piece that starts at or before it:
    /// the right limit at a repair or a reference step.
    fn at(&self, t: f64) -> Stepper<'a> {
        let p = self.pieces.iter().rev().find(|p| p.time() <= t).unwrap_or(&self.pieces[0]);
        let mut s = p.clone();
        s.advance_to(t.max(s.time()));
        s
    }

    /// Times inside (a, b) where the run's state or mode jumps.
    fn breaks(&self, a: f64, b: f64, out: &mut Vec<f64>) {
        let inside = |t: f64| t > a && t < b;
        out.extend(self.pieces.iter().skip(1).map(|p| p.time()).filter(|&t| inside(t)));
        out.extend(self.pieces[0].sys.jumps.iter().map(|j| j.0).filter(|&t| inside(t)));
    }
}

/// One run's signal with a sign: y − y_nominal is `[(fault, y, 1), (nominal, y, −1)]`.
pub(super) type Term<'r, 'a> = (&'r Trajectory<'a>, Sig, f64);

/// A difference's samples, `a[k] − b[k]`, or one signal's, `a[k]`.
#[derive(Clone, Copy)]
pub(super) struct Samples<'s> {
    pub a: &'s [f64],
    pub b: Option<&'s [f64]>,
}

impl Samples<'_> {
    // Inlined even at the page's opt-level z: it is read at every sample.
    #[inline(always)]
    fn at(&self, k: usize) -> f64 {
        match self.b {
            Some(b) => self.a[k] - b[k],
            None => self.a[k],
        }
    }
}

/// The largest |v|, 0 for none (NaN skipped), in a plain loop: `fold` with
/// `f64::max` is a call a sample in the page's wasm.
pub(crate) fn largest_abs(v: &[f64]) -> f64 {
    let mut m = 0.0f64;
    for &x in v {
        if x.abs() > m {
            m = x.abs();
        }
    }
    m
}

/// The supremum of |e| over [t0, t1], where it is, and whether the search was
/// whole; e = Σ sign·signal over `terms`, given its samples `e.at(k)` at k·dt for k
/// in `ks` (all within [t0, t1]). `elsewhere`: what the same quantity reaches
/// outside [t0, t1]; `scale`: the size of the signals, below whose 1e-12 a
/// difference is rounding.
///
/// Searched: the interval that opens at t0 and at each jump inside (the right
/// limits: the fault, a repair, a reference step), then the sampled peaks in
/// the order of what they may hide (the parabola through a peak and its
/// neighbours, its rise counted twice), until none may pass the supremum found.
#[allow(clippy::too_many_arguments)]
pub(super) fn sup_abs(
    terms: &[Term],
    (t0, t1): (f64, f64),
    ks: std::ops::Range<usize>,
    e: Samples,
    dt: f64,
    elsewhere: f64,
    scale: f64,
) -> (f64, f64, bool) {
    let at = |k: usize| e.at(k).abs();
    // One pass over the samples: the sampled maximum, and every local peak
    // (k, |e|, what the parabola through it and its neighbours may hide),
    // ranked below once the windows at the jumps have raised the floor.
    let mut best = (0.0f64, t0);
    let mut peaks: Vec<(usize, f64, f64)> = Vec::new();
    // |e| at k − 1, k, k + 1, rolled along (one evaluation a sample).
    let (mut prev, mut here) = (0.0, ks.clone().next().map_or(0.0, at));
    for k in ks.clone() {
        let (l, r) = (k > ks.start, k + 1 < ks.end);
        let next = if r { at(k + 1) } else { 0.0 };
        let (a, v, c) = (prev, here, next);
        (prev, here) = (here, next);
        if v > best.0 {
            best = (v, k as f64 * dt);
        }
        if (l && a > v) || (r && c > v) {
            continue;
        }
        let rise = match (l, r) {
            (true, true) => {
                let (d1, d2) = (0.5 * (c - a), a - 2.0 * v + c);
                if d2 < 0.0 { -d1 * d1 / (2.0 * d2) } else { (c - a).abs() }
            }
            (true, false) => v - a,
            (false, true) => v - c,
            (false, false) => v,
        };
        peaks.push((k, v, rise));
    }
    let mut whole = true;
    if t1 <= t0 {
        return (best.0, best.1, whole);
    }
    let consider = |w: (f64, f64, bool), best: &mut (f64, f64), whole: &mut bool| {
        *whole &= w.2;
        if w.0 > best.0 {
            *best = (w.0, w.1);
        }
    };
    // The right limits: t0 and each jump inside, to the next sample.
    let mut jumps = Vec::new();
    for (traj, _, _) in terms {
        traj.breaks(t0, t1, &mut jumps);
    }
    // In order, once each (the terms share the reference steps).
    let mut starts = vec![t0];
    for t in jumps {
        insert_in_order(&mut starts, t);
    }
    starts.truncate(EVENT_WINDOWS);
    for &a in &starts {
        let next = ((a / dt).floor() + 1.0) * dt;
        consider(window_sup(terms, a, next.min(t1)), &mut best, &mut whole);
    }
    if starts.len() == EVENT_WINDOWS {
        whole = false;
    }
    // The sampled peaks, each with the most it may hide, the highest first.
    let floor = best.0.max(elsewhere);
    let rounding = 1e-12 * scale.max(best.0);
    let mut top: Vec<(f64, usize)> = Vec::with_capacity(PEAK_WINDOWS + 2);
    for (k, v, rise) in peaks {
        if v <= rounding {
            continue;
        }
        let key = v + 2.0 * rise + rounding;
        if key < floor {
            continue;
        }
        let i = top.iter().position(|p| p.0 < key).unwrap_or(top.len());
        if i <= PEAK_WINDOWS {
            top.insert(i, (key, k));
            top.truncate(PEAK_WINDOWS + 1);
        }
    }
    for (i, &(key, k)) in top.iter().enumerate() {
        if key < best.0.max(elsewhere) {
            break;
        }
        if i == PEAK_WINDOWS {
            whole = false;
            break;
        }
        let tk = k as f64 * dt;
        consider(window_sup(terms, (tk - dt).max(t0), (tk + dt).min(t1)), &mut best, &mut whole);
    }
    (best.0, best.1, whole)
}

/// Puts `t` into the ordered `v` unless it is there: a few times, no sort.
fn insert_in_order(v: &mut Vec<f64>, t: f64) {
    let i = v.iter().position(|&c| c >= t).unwrap_or(v.len());
    if v.get(i) != Some(&t) {
        v.insert(i, t);
    }
}

/// The supremum of |e| over [a, b], cut at every jump of a term's run.
fn window_sup(terms: &[Term], a: f64, b: f64) -> (f64, f64, bool) {
    let mut inside = Vec::new();
    for (traj, _, _) in terms {
        traj.breaks(a, b, &mut inside);
    }
    let mut cuts = vec![a, b];
    for t in inside {
        insert_in_order(&mut cuts, t);
    }
    let mut best = (0.0f64, a, true);
    for span in cuts.windows(2) {
        if span[1] > span[0] {
            let w = smooth_sup(terms, span[0], span[1]);
            best.2 &= w.2;
            if w.0 > best.0 {
                best = (w.0, w.1, best.2);
            }
        }
    }
    best
}

/// The supremum of |e| over [a, b], where no term's run jumps inside. Past the
/// budget (a loop far faster than the interval), only e(a) itself, not whole.
fn smooth_sup(terms: &[Term], a: f64, b: f64) -> (f64, f64, bool) {
    // Each term in its mode's balanced coordinates: state D⁻¹z, signal row c D.
    let mut runs: Vec<(&Balanced, Vec<f64>, DVector<f64>, f64)> = terms
        .iter()
        .map(|(traj, sig, sign)| {
            let st = traj.at(a);
            let bal = balanced(st.sys, st.mode);
            let s = &st.sys.lti(st.mode).s;
            let row: Vec<f64> = (0..bal.d.len()).map(|j| s[(sig.0, j)] * bal.d[j]).collect();
            let z = DVector::from_iterator(bal.d.len(), st.z.iter().zip(&bal.d).map(|(z, d)| z / d));
            (bal, row, z, *sign)
        })
        .collect();
    let value = |runs: &[(&Balanced, Vec<f64>, DVector<f64>, f64)]| {
        runs.iter().map(|(_, row, z, sign)| sign * row.iter().zip(z.iter()).map(|(c, x)| c * x).sum::<f64>()).sum::<f64>()
    };
    let h = b - a;
    let norm = runs.iter().map(|r| r.0.norm).fold(0.0, f64::max);
    let pieces = (norm * h).ceil();
    let states = runs.first().map_or(0, |r| r.2.len());
    if !(pieces <= MAX_PIECES as f64) || pieces as usize * TERMS * states * states * runs.len() > WINDOW_BUDGET {
        return (value(&runs).abs(), a, false);
    }
    let pieces = (pieces as usize).max(1);
    let hp = h / pieces as f64;
    let mut best = (0.0f64, a, true);
    let (mut prev, mut next) = (DVector::zeros(states), DVector::zeros(states));
    for piece in 0..pieces {
        // coef[j] = e^{(j)}(start) hp^j / j!: e on the piece is Σ coef[j] x^j, x ∈ [0, 1].
        let mut coef = [0.0; TERMS];
        for (bal, row, z, sign) in runs.iter_mut() {
            prev.copy_from(z);
            for (j, c) in coef.iter_mut().enumerate() {
                if j > 0 {
                    next.gemv(hp / j as f64, &bal.b, &prev, 0.0);
                    std::mem::swap(&mut prev, &mut next);
                    // The state at the piece's end: Σ of the same terms.
                    *z += &prev;
                }
                *c += *sign * row.iter().zip(prev.iter()).map(|(c, x)| c * x).sum::<f64>();
            }
        }
        let (v, x) = poly_sup(&coef);
        if v > best.0 {
            best = (v, a + (piece as f64 + x) * hp, true);
        }
    }
    best
}

/// max |p(x)| over x ∈ [0, 1] and where, p = Σ c[j] x^j: the ends, and each
/// root of p' bracketed on one of BRACKETS sub-intervals, found by bisection.
fn poly_sup(c: &[f64; TERMS]) -> (f64, f64) {
    let p = |x: f64| c.iter().rev().fold(0.0, |acc, &cj| acc * x + cj);
    let dp = |x: f64| (1..TERMS).rev().fold(0.0, |acc, j| acc * x + j as f64 * c[j]);
    let mut best = (p(0.0).abs(), 0.0);
    let mut consider = |x: f64| {
        let v = p(x).abs();
        if v > best.0 {
            best = (v, x);
        }
    };
    consider(1.0);
    let mut lo = 0.0;
    let mut d_lo = dp(lo);
    for i in 1..=BRACKETS {
        let hi = i as f64 / BRACKETS as f64;
        let d_hi = dp(hi);
        if (d_lo < 0.0) != (d_hi < 0.0) && d_lo != 0.0 {
            let (mut l, mut r, dl) = (lo, hi, d_lo);
            for _ in 0..60 {
                let mid = 0.5 * (l + r);
                if mid <= l || mid >= r {
                    break;
                }
                if (dp(mid) < 0.0) == (dl < 0.0) {
                    l = mid;
                } else {
                    r = mid;
                }
            }
            consider(l);
            consider(r);
        }
        lo = hi;
        d_lo = d_hi;
    }
    best
}
