//! Maxima over continuous time (issue 22, item 2). Every sample is exact, so a
//! maximum can be too: between events a signal is c·e^{Mτ}z, whose Taylor
//! series in τ is summed here (the products M^j z, on pieces short enough that
//! ‖M‖τ ≤ 1, where 24 terms reach rounding) and maximised in absolute value.
//!
//! The windows searched are the one that opens at a segment's start (the right
//! limit at the fault, where y, d̂ and u2 jump) and the two sample intervals
//! around each of the highest sampled peaks. A peak that the samples show at
//! less than half its height needs a sample step beyond the loop's time
//! constants, which `dt`'s warning reports (`run::SAMPLED_MAXIMA`).

use super::Stepper;
use crate::ss::Sig;
use nalgebra::{DMatrix, DVector};

/// Taylor terms per piece: with ‖M‖τ ≤ 1 the remainder is below 1/25!.
const TERMS: usize = 24;
/// Sampled peaks whose neighbourhood is searched, highest first.
const PEAKS: usize = 3;
/// Most pieces one window is cut into (a very coarse dt over a fast loop).
const MAX_PIECES: usize = 256;
/// Critical points are bracketed on this many sub-intervals of a piece.
const BRACKETS: usize = 8;
/// Most multiply-adds one window's series may take (pieces × terms × n²):
/// beyond, a loop with many states is too fast for its sample step, and the
/// maxima stay those of the samples (a note says so).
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

fn balanced(sys: &super::System, mode: super::Mode) -> &Balanced {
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

/// The supremum of |e| over [t0, t1] and where it is, with e = Σ sign·signal
/// over `terms`, given its samples `e(k)` at k·dt for k in `ks` (all within
/// [t0, t1]). Peaks are searched within half of the larger of the sampled
/// maximum and `elsewhere` (what the same quantity reaches outside [t0, t1]).
/// `None` when a window's series would pass its budget.
pub(super) fn sup_abs(
    terms: &[Term],
    (t0, t1): (f64, f64),
    ks: std::ops::Range<usize>,
    e: impl Fn(usize) -> f64,
    dt: f64,
    elsewhere: f64,
) -> Option<(f64, f64)> {
    let mut best = (0.0f64, t0);
    for k in ks.clone() {
        if e(k).abs() > best.0 {
            best = (e(k).abs(), k as f64 * dt);
        }
    }
    if t1 <= t0 {
        return Some(best);
    }
    let floor = 0.5 * best.0.max(elsewhere);
    let first = if ks.is_empty() { t1 } else { (ks.start as f64 * dt).min(t1) };
    let mut windows = vec![(t0, if first > t0 { first } else { (t0 + dt).min(t1) })];
    // The highest sampled local maxima of |e| within half of the highest.
    let at = |k: usize| e(k).abs();
    let is_peak = |k: usize| {
        let v = at(k);
        v >= floor && (k == ks.start || at(k - 1) <= v) && (k + 1 == ks.end || at(k + 1) <= v)
    };
    // One pass, keeping the PEAKS highest (highest first).
    let mut top: Vec<(f64, usize)> = Vec::with_capacity(PEAKS + 1);
    for k in ks.clone().filter(|&k| is_peak(k)) {
        let v = at(k);
        let i = top.iter().position(|p| p.0 < v).unwrap_or(top.len());
        if i < PEAKS {
            top.insert(i, (v, k));
            top.truncate(PEAKS);
        }
    }
    for &(_, k) in &top {
        let tk = k as f64 * dt;
        windows.push(((tk - dt).max(t0), (tk + dt).min(t1)));
    }
    // Overlapping windows searched once (by start: a few, inserted in order).
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for w in windows {
        let i = merged.iter().position(|m| m.0 > w.0).unwrap_or(merged.len());
        merged.insert(i, w);
    }
    let mut i = 1;
    while i < merged.len() {
        if merged[i].0 <= merged[i - 1].1 {
            merged[i - 1].1 = merged[i - 1].1.max(merged[i].1);
            merged.remove(i);
        } else {
            i += 1;
        }
    }
    for (a, b) in merged {
        let w = window_sup(terms, a, b)?;
        if w.0 > best.0 {
            best = w;
        }
    }
    Some(best)
}

/// The supremum of |e| over [a, b], cut at every jump of a term's run.
fn window_sup(terms: &[Term], a: f64, b: f64) -> Option<(f64, f64)> {
    let mut inside = Vec::new();
    for (traj, _, _) in terms {
        traj.breaks(a, b, &mut inside);
    }
    // A few times, in order.
    let mut cuts = vec![a, b];
    for t in inside {
        let i = cuts.iter().position(|&c| c > t).unwrap_or(cuts.len());
        cuts.insert(i, t);
    }
    let mut best = (0.0f64, a);
    for span in cuts.windows(2) {
        if span[1] > span[0] {
            let w = smooth_sup(terms, span[0], span[1])?;
            if w.0 > best.0 {
                best = w;
            }
        }
    }
    Some(best)
}

/// The supremum of |e| over [a, b], where no term's run jumps inside.
fn smooth_sup(terms: &[Term], a: f64, b: f64) -> Option<(f64, f64)> {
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
    let h = b - a;
    let norm = runs.iter().map(|r| r.0.norm).fold(0.0, f64::max);
    let pieces = (norm * h).ceil();
    let pieces = if pieces.is_finite() && pieces >= 1.0 { (pieces as usize).min(MAX_PIECES) } else { 1 };
    let states = runs.first().map_or(0, |r| r.2.len());
    if pieces * TERMS * states * states * runs.len() > WINDOW_BUDGET {
        return None;
    }
    let hp = h / pieces as f64;
    let mut best = (0.0f64, a);
    let mut v = vec![DVector::zeros(0); TERMS];
    for piece in 0..pieces {
        // coef[j] = e^{(j)}(start) hp^j / j!: e on the piece is Σ coef[j] x^j, x ∈ [0, 1].
        let mut coef = [0.0; TERMS];
        for (bal, row, z, sign) in runs.iter_mut() {
            v[0] = z.clone();
            for j in 0..TERMS {
                if j > 0 {
                    v[j] = &bal.b * &v[j - 1] * (hp / j as f64);
                }
                coef[j] += *sign * row.iter().zip(v[j].iter()).map(|(c, x)| c * x).sum::<f64>();
            }
            // The state at the piece's end: Σ v[j], the same series.
            let mut end = v[TERMS - 1].clone();
            for j in (0..TERMS - 1).rev() {
                end += &v[j];
            }
            *z = end;
        }
        let (value, x) = poly_sup(&coef);
        if value > best.0 {
            best = (value, a + (piece as f64 + x) * hp);
        }
    }
    Some(best)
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
