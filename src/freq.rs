//! The frequency view: Bode magnitude and phase of G1, G2, q, the compensator
//! q/G2 (the noise gain) and 1 − q(1+Q), the share of the lost output that is
//! not recovered (eq. 35 with Theorem 3.1: y − y_nominal = (q(1+Q) − 1) G1 u1).
//!
//! The grid is adaptive: logarithmic over the blocks' corner frequencies, and
//! dense around every lightly damped pole or zero, with its resonance
//! frequency ω_n √(1 − 2ζ²) on the grid itself, so a peak is never missed
//! however sharp (python-control's issue 49).

use crate::design::Design;
use crate::tf::Tf;
use serde::{Deserialize, Serialize};

/// Base points per decade of the logarithmic grid (fewer beyond 10 decades).
const PER_DECADE: f64 = 60.0;
/// Most decades a view spans (corners further apart are cut from below).
pub const MAX_DECADES: f64 = 16.0;

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Bode {
    /// Frequencies, rad/s, increasing.
    pub w: Vec<f64>,
    pub curves: Vec<BodeCurve>,
    /// r1's frequency when r1 is a sinusoid.
    pub r1_w: Option<f64>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct BodeCurve {
    pub label: String,
    pub mag_db: Vec<f64>,
    /// Unwrapped, degrees.
    pub phase_deg: Vec<f64>,
}

/// What the panel reads off the view.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct FrequencySummary {
    /// (ω, |G1|) at G1's largest magnitude on the grid.
    pub peak_g1: Option<(f64, f64)>,
    /// (ω, |q/G2|) at the compensator's largest magnitude: the noise gain.
    pub peak_compensator: Option<(f64, f64)>,
    /// |1 − q(1+Q)| and |1 − q(1+Q)|·|G1| at r1's frequency.
    pub unrecovered_at_r1: Option<(f64, f64)>,
    /// What qualifies the numbers: an unbounded peak (a pole on the imaginary
    /// axis), a largest value at the view's edge, decades cut.
    pub notes: Vec<String>,
}

fn roots_of(g: &Tf) -> Vec<crate::poly::C64> {
    let mut r = g.poles();
    r.extend(g.zeros());
    r
}

/// The adaptive grid for a set of blocks.
pub fn grid(blocks: &[&Tf], extra: &[f64]) -> Vec<f64> {
    let mut corners: Vec<f64> = blocks
        .iter()
        .flat_map(|g| roots_of(g))
        .map(|p| p.norm())
        .filter(|m| m.is_finite() && *m > 0.0)
        .chain(extra.iter().copied().filter(|w| w.is_finite() && *w > 0.0))
        .collect();
    crate::sort::sort_by(&mut corners, f64::total_cmp);
    let (lo, hi) = match (corners.first(), corners.last()) {
        (Some(&a), Some(&b)) => (a / 10.0, b * 10.0),
        _ => (0.01, 100.0),
    };
    let mut lo = lo.log10().floor();
    let hi = hi.log10().ceil().max(lo + 1.0);
    lo = lo.max(hi - MAX_DECADES);
    let per = if hi - lo > 10.0 {
        PER_DECADE * 10.0 / (hi - lo)
    } else {
        PER_DECADE
    };
    let n = ((hi - lo) * per) as usize;
    let mut w: Vec<f64> = (0..=n)
        .map(|i| 10f64.powf(lo + (hi - lo) * i as f64 / n as f64))
        .collect();
    // Around each lightly damped root: 8 points per half-power bandwidth over
    // ±10 bandwidths, and the resonance itself.
    for g in blocks {
        for p in roots_of(g) {
            let wn = p.norm();
            if !(wn > 0.0 && wn.is_finite()) {
                continue;
            }
            let zeta = (-p.re / wn).abs();
            if zeta >= 0.5 || p.im == 0.0 {
                continue;
            }
            let zeta = zeta.max(1e-9);
            for k in -80..=80 {
                w.push(wn * (1.0 + zeta * k as f64 / 8.0).max(1e-3));
            }
            w.push(wn * (1.0 - 2.0 * zeta * zeta).max(0.0).sqrt());
        }
    }
    let (wlo, whi) = (10f64.powf(lo), 10f64.powf(hi));
    w.retain(|v| v.is_finite() && *v >= wlo && *v <= whi);
    crate::sort::sort_by(&mut w, f64::total_cmp);
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    w
}

fn curve(label: &str, g: &Tf, w: &[f64]) -> BodeCurve {
    let mut phase = Vec::with_capacity(w.len());
    let mut prev: Option<f64> = None;
    let mut mag = Vec::with_capacity(w.len());
    for &x in w {
        let h = g.freq_response(x);
        // On a pole or zero on the axis the value is ±∞ dB: held at ±400 dB (the
        // plot's range), so every number stays finite (JSON has no infinity).
        let db = 20.0 * h.norm().log10();
        mag.push(if db.is_nan() {
            400.0
        } else {
            crate::sort::clamp(db, -400.0, 400.0)
        });
        let mut p = h.arg().to_degrees();
        if !p.is_finite() {
            p = prev.unwrap_or(0.0);
        }
        if let Some(q) = prev {
            while p - q > 180.0 {
                p -= 360.0;
            }
            while p - q < -180.0 {
                p += 360.0;
            }
        }
        prev = Some(p);
        phase.push(p);
    }
    BodeCurve {
        label: label.into(),
        mag_db: mag,
        phase_deg: phase,
    }
}

/// 1 − q(1+Q), the unrecovered share of the lost output.
fn unrecovered(design: &Design) -> Option<Tf> {
    let one = Tf::constant(1.0);
    let qq = design.q.mul(&one.add(&design.q_est).ok()?).ok()?;
    one.sub(&qq).ok()
}

/// The view for a design, and what the panel reads off it.
pub fn bode(design: &Design) -> (Bode, FrequencySummary) {
    let un = unrecovered(design);
    let r1_w = design.r1.sinusoid().map(|(_, w)| w);
    let mut blocks: Vec<(&str, &Tf)> = vec![
        ("G1", &design.g1),
        ("G2", &design.g2),
        ("q", &design.q),
        ("q/G2", &design.compensator),
    ];
    if let Some(u) = &un {
        blocks.push(("1 − q(1+Q)", u));
    }
    let tfs: Vec<&Tf> = blocks.iter().map(|b| b.1).collect();
    let w = grid(&tfs, r1_w.as_slice());
    let curves: Vec<BodeCurve> = blocks.iter().map(|(l, g)| curve(l, g, &w)).collect();
    let mut notes = Vec::new();
    let mut peak = |name: &str, g: &Tf, c: &BodeCurve| {
        // A pole on the imaginary axis (the origin included): no finite peak.
        if g.poles()
            .iter()
            .any(|p| p.re.abs() <= 1e-9 * p.norm().max(1.0))
        {
            notes.push(format!(
                "{name} has a pole on the imaginary axis: its peak is unbounded"
            ));
            return None;
        }
        // Zero (as G1 = 0 in a lesson): the curve sits on the plot's floor.
        if g.num_poly().is_zero() {
            notes.push(format!("{name} is zero: no peak"));
            return None;
        }
        let (i, m) = c
            .mag_db
            .iter()
            .enumerate()
            .filter(|(_, m)| m.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        if i == 0 || i + 1 == w.len() {
            notes.push(format!(
                "|{name}| is largest at the view's edge (ω = {}): no peak inside the view",
                crate::tf::fmt_num(w[i])
            ));
        }
        Some((w[i], 10f64.powf(m / 20.0)))
    };
    let peak_g1 = curves.first().and_then(|c| peak("G1", &design.g1, c));
    let peak_compensator = curves
        .get(3)
        .and_then(|c| peak("q/G2", &design.compensator, c));
    let unrecovered_at_r1 = match (r1_w, &un) {
        (Some(x), Some(u)) => {
            let a = u.freq_response(x).norm();
            let e = a * design.g1.freq_response(x).norm();
            (a.is_finite() && e.is_finite()).then_some((a, e))
        }
        _ => None,
    };
    let summary = FrequencySummary {
        peak_g1,
        peak_compensator,
        unrecovered_at_r1,
        notes,
    };
    (Bode { w, curves, r1_w }, summary)
}
