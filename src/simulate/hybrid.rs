//! Runs whose mode depends on the state: the actuator limit (saturation entry
//! and exit) and the conditional trigger (`fault_when`). Between switches the
//! state advances by e^{M τ} exactly as in the linear runs; each switching time
//! is a root of a signal's level crossing on that exact trajectory, found by
//! bracketing on e^{M τ} z to 1e-13 relative in time, and the state is carried
//! to just past it (the side where the switch holds).
//!
//! A crossing inside a sample interval is found when the guard changes sign
//! over it, or when its derivative does and the extremum between crosses: one
//! extremum per interval is resolved, which holds for every signal whose
//! fastest oscillation is slower than the sample step.

use super::stepper::expm;
use super::{Mode, Stepper, System};
use crate::condition::{Condition, Watched};
use crate::error::{Error, ErrorKind, Result};
use crate::ss::Sig;
use nalgebra::{DMatrix, DVector};

/// Most mode switches one run may take: beyond, the actuator chatters at its
/// limit (a sliding mode), which the run reports instead of crawling on.
const MAX_SWITCHES: usize = 100_000;

/// When a run's fault happens.
#[derive(Clone, Copy, Debug)]
pub(super) enum FaultAt {
    Never,
    /// Broken from the start, before the first sample (Figure 3).
    FromStart,
    /// At a fixed time (the fault acts for t > t_f; 0 is from the start).
    Time(f64),
    /// The first time the condition holds.
    When(Condition),
}

#[derive(Clone, Copy, Debug)]
pub(super) struct Policy {
    pub fault: FaultAt,
    pub repair: Option<f64>,
    pub limit: Option<f64>,
    /// The detector: (threshold H, dwell D), a declaration when |d̂| > H has held for D.
    pub detect: Option<(f64, f64)>,
    /// F̂ off until the first declaration, then on (else as the start mode says).
    pub on_detection: bool,
}

/// What a run found.
#[derive(Clone, Debug, Default)]
pub(super) struct Found {
    /// When the fault happened, if it did within the horizon.
    pub fault_time: Option<f64>,
    /// u2 just after the fault (its right limit).
    pub u2_after_fault: Option<f64>,
    /// Saturation intervals (entry, exit), the exit at the horizon if still saturated.
    pub saturated: Vec<(f64, f64)>,
    /// Every declaration of the detector, in time order.
    pub declarations: Vec<f64>,
}

/// A level crossing: g = sign·(signal − level) going from ≤ 0 to > 0.
#[derive(Clone, Copy, Debug)]
struct Guard {
    sig: Option<Sig>,
    sign: f64,
    level: f64,
    then: Switch,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Switch {
    Saturate(i8),
    Fault,
    /// |d̂| rises above the threshold (on the side given) or falls back below it.
    Above(i8),
    Below,
}

struct Run<'s, 'a> {
    st: &'s mut Stepper<'a>,
    policy: Policy,
    /// e^{M dt} per mode index, computed when a mode is first stepped.
    steps: Vec<Option<DMatrix<f64>>>,
    dt: f64,
    faulted_at: Option<f64>,
    repaired: bool,
    switches: usize,
    found: Found,
    sat_since: Option<f64>,
    /// |d̂| > H since then, on that side of zero (+1: d̂ > H, −1: d̂ < −H),
    /// and whether this episode has been declared already.
    above: Option<(f64, i8, bool)>,
}

fn watched_sig(sys: &System, w: Watched) -> Option<Sig> {
    let x = &sys.wires;
    Some(match w {
        Watched::Y => x.y,
        Watched::U1 => x.u1,
        Watched::U2 => x.u2,
        Watched::R1 => x.r1,
        Watched::R2 => x.r2,
        Watched::DHat => x.d_hat,
        Watched::T => return None,
    })
}

/// Records `sigs` at every sample 0..n of a run from t = 0 under `policy`.
pub(super) fn run(
    sys: &System,
    start: Mode,
    policy: Policy,
    n: usize,
    dt: f64,
    sigs: &[Sig],
    out: &mut [&mut Vec<f64>],
) -> Result<Found> {
    let mut st = Stepper::new(sys, start);
    let mut r = Run {
        st: &mut st,
        policy,
        steps: vec![None; 18],
        dt,
        faulted_at: None,
        repaired: false,
        switches: 0,
        found: Found::default(),
        sat_since: None,
        above: None,
    };
    r.st.advance_to(0.0);
    if let FaultAt::FromStart = policy.fault {
        r.fault_now();
    }
    r.settle()?;
    for k in 0..n {
        let tk = k as f64 * dt;
        for (o, s) in out.iter_mut().zip(sigs) {
            o.push(r.st.value(*s));
        }
        // A fault or repair exactly at a sample acts after it (the sample shows the left limit).
        r.scheduled_at(tk)?;
        if k + 1 < n {
            r.advance((k + 1) as f64 * dt, tk)?;
        }
    }
    if let Some(t0) = r.sat_since.take() {
        r.found.saturated.push((t0, (n.max(1) - 1) as f64 * dt));
    }
    Ok(r.found)
}

impl<'s, 'a> Run<'s, 'a> {
    fn fault_pending(&self) -> bool {
        self.faulted_at.is_none() && !matches!(self.policy.fault, FaultAt::Never)
    }

    fn fault_now(&mut self) {
        let t = self.st.t;
        self.st.inject_fault();
        self.faulted_at = Some(t);
        self.found.fault_time = Some(t);
    }

    /// The scheduled events at exactly `t` that act after the sample there.
    fn scheduled_at(&mut self, t: f64) -> Result<()> {
        let mut changed = false;
        if let (FaultAt::Time(tf), true) = (self.policy.fault, self.fault_pending()) {
            if tf == t {
                self.fault_now();
                changed = true;
            }
        }
        if self.repair_due(t) {
            self.st.repair();
            self.repaired = true;
            changed = true;
        }
        if self.dwell_ends() == Some(t) {
            self.declare();
            changed = true;
        }
        if changed {
            self.settle()?;
        }
        Ok(())
    }

    /// When the current episode above the threshold will be declared, if it is pending.
    fn dwell_ends(&self) -> Option<f64> {
        match (self.above, self.policy.detect) {
            (Some((since, _, false)), Some((_, dwell))) => Some(since + dwell),
            _ => None,
        }
    }

    fn declare(&mut self) {
        if let Some(a) = self.above.as_mut() {
            a.2 = true;
        }
        self.found.declarations.push(self.st.t);
        if self.policy.on_detection {
            self.st.mode.compensate = true;
        }
    }

    fn repair_due(&self, t: f64) -> bool {
        matches!((self.policy.repair, self.faulted_at), (Some(r), Some(f)) if !self.repaired && r == t && r > f)
    }

    /// The next scheduled time after now, not after `target`.
    fn next_scheduled(&self, target: f64) -> f64 {
        let now = self.st.t;
        let mut next = target;
        if let Some(tj) = self.st.next_jump_time() {
            if tj > now {
                next = next.min(tj);
            }
        }
        if let (FaultAt::Time(tf), true) = (self.policy.fault, self.fault_pending()) {
            if tf > now {
                next = next.min(tf);
            }
        }
        if let (Some(r), Some(_), false) = (self.policy.repair, self.faulted_at, self.repaired) {
            if r > now {
                next = next.min(r);
            }
        }
        if let Some(te) = self.dwell_ends() {
            if te > now {
                next = next.min(te);
            }
        }
        next
    }

    /// The guards of the current mode.
    fn guards(&self) -> Vec<Guard> {
        let mut g = Vec::new();
        let sys = self.st.sys;
        if let Some(u) = self.policy.limit {
            let u2 = Some(sys.wires.u2);
            match self.st.mode.sat {
                0 => {
                    g.push(Guard { sig: u2, sign: 1.0, level: u, then: Switch::Saturate(1) });
                    g.push(Guard { sig: u2, sign: -1.0, level: -u, then: Switch::Saturate(-1) });
                }
                1 => g.push(Guard { sig: u2, sign: -1.0, level: u, then: Switch::Saturate(0) }),
                _ => g.push(Guard { sig: u2, sign: 1.0, level: -u, then: Switch::Saturate(0) }),
            }
        }
        if let Some((h, _)) = self.policy.detect {
            let d = Some(sys.wires.d_hat);
            match self.above {
                None => {
                    g.push(Guard { sig: d, sign: 1.0, level: h, then: Switch::Above(1) });
                    g.push(Guard { sig: d, sign: -1.0, level: -h, then: Switch::Above(-1) });
                }
                Some((_, side, _)) => g.push(Guard {
                    sig: d,
                    sign: -(side as f64),
                    level: side as f64 * h,
                    then: Switch::Below,
                }),
            }
        }
        if let (FaultAt::When(c), true) = (self.policy.fault, self.fault_pending()) {
            g.push(Guard {
                sig: watched_sig(sys, c.signal),
                sign: if c.above { 1.0 } else { -1.0 },
                level: c.level,
                then: Switch::Fault,
            });
        }
        g
    }

    fn g_at(&self, guard: &Guard, z: &DVector<f64>, t: f64) -> f64 {
        let v = match guard.sig {
            Some(s) => self.st.sys.lti(self.st.mode).s.row(s.0).dot(&z.transpose()),
            None => t,
        };
        guard.sign * (v - guard.level)
    }

    fn g_rate(&self, guard: &Guard, z: &DVector<f64>) -> f64 {
        match guard.sig {
            Some(s) => {
                let lti = self.st.sys.lti(self.st.mode);
                let mz = &lti.m * z;
                guard.sign * lti.s.row(s.0).dot(&mz.transpose())
            }
            None => guard.sign,
        }
    }

    fn state_after(&self, tau: f64) -> DVector<f64> {
        expm(&self.st.sys.lti(self.st.mode).m, tau) * &self.st.z
    }

    /// Carries the state from now to `target` (a sample time), taking every
    /// scheduled event and every guard crossing on the way.
    fn advance(&mut self, target: f64, t_sample: f64) -> Result<()> {
        while self.st.t < target {
            let t0 = self.st.t;
            let next = self.next_scheduled(target);
            let tau = next - t0;
            // A whole sample step from a sample: the cached e^{M dt}.
            let z1 = if t0 == t_sample && next == target {
                let i = self.st.mode.index();
                if self.steps[i].is_none() {
                    self.steps[i] = Some(expm(&self.st.sys.lti(self.st.mode).m, self.dt));
                }
                self.steps[i].as_ref().map(|e| e * &self.st.z).unwrap_or_else(|| self.st.z.clone())
            } else {
                self.state_after(tau)
            };
            // The earliest crossing of any guard in (t0, next].
            let mut first: Option<(f64, Guard)> = None;
            for g in self.guards() {
                if let Some(hit) = self.crossing(&g, &z1, tau) {
                    if first.as_ref().map_or(true, |(f, _)| hit < *f) {
                        first = Some((hit, g));
                    }
                }
            }
            match first {
                Some((hit, g)) => {
                    self.st.z = self.state_after(hit);
                    self.st.t = t0 + hit;
                    self.switch(g.then)?;
                }
                None => {
                    self.st.z = z1;
                    self.st.t = next;
                    // Reference steps at this instant act at it (right-continuous).
                    let jumped = self.apply_jumps(next);
                    let mut changed = jumped;
                    if next < target {
                        if let (FaultAt::Time(tf), true) = (self.policy.fault, self.fault_pending()) {
                            if tf == next {
                                self.fault_now();
                                changed = true;
                            }
                        }
                        if self.repair_due(next) {
                            self.st.repair();
                            self.repaired = true;
                            changed = true;
                        }
                        if self.dwell_ends() == Some(next) {
                            self.declare();
                            changed = true;
                        }
                    }
                    if changed {
                        self.settle()?;
                    }
                }
            }
        }
        Ok(())
    }

    fn apply_jumps(&mut self, t: f64) -> bool {
        let mut any = false;
        while let Some(&(tj, idx, amount)) = self.st.sys.jumps.get(self.st.next_jump) {
            if tj > t {
                break;
            }
            self.st.z[idx] += amount;
            self.st.next_jump += 1;
            any = true;
        }
        any
    }

    /// The time after now at which `g` first goes from ≤ 0 to > 0 within τ, if it does.
    fn crossing(&self, g: &Guard, z1: &DVector<f64>, tau: f64) -> Option<f64> {
        let t0 = self.st.t;
        let z0 = &self.st.z;
        let g0 = self.g_at(g, z0, t0);
        let g1 = self.g_at(g, z1, t0 + tau);
        if g0 > 0.0 {
            // Already past: a crossing the previous interval held inside two
            // extrema. The switch is taken now, late by at most that interval.
            return Some(0.0);
        }
        let tol = 1e-13 * (t0 + tau).abs().max(self.dt);
        let f = |s: f64| self.g_at(g, &self.state_after(s), t0 + s);
        if g1 > 0.0 {
            return Some(bracket(f, 0.0, tau, g0, g1, tol));
        }
        // No sign change: an extremum inside may still cross.
        let (d0, d1) = (self.g_rate(g, z0), self.g_rate(g, z1));
        if d0 > 0.0 && d1 < 0.0 {
            let rate = |s: f64| -self.g_rate(g, &self.state_after(s));
            let tm = bracket(rate, 0.0, tau, -d0, -d1, tol);
            let gm = f(tm);
            if gm > 0.0 {
                return Some(bracket(f, 0.0, tm, g0, gm, tol));
            }
        }
        None
    }

    fn switch(&mut self, to: Switch) -> Result<()> {
        self.switches += 1;
        if self.switches > MAX_SWITCHES {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "the actuator switches in and out of its limit without end (over {MAX_SWITCHES} switches by t = {} s): \
                     the loop slides along the limit; raise the u2 limit or read the applied u2 in the estimator",
                    crate::tf::fmt_num(self.st.t)
                ),
            )
            .in_field("u2_limit"));
        }
        match to {
            Switch::Saturate(s) => self.set_sat(s),
            Switch::Fault => self.fault_now(),
            Switch::Above(side) => self.rise(side),
            Switch::Below => self.above = None,
        }
        self.settle()
    }

    /// |d̂| now above the threshold: an episode starts, declared at once
    /// without a dwell.
    fn rise(&mut self, side: i8) {
        self.above = Some((self.st.t, side, false));
        if self.policy.detect.is_some_and(|(_, dwell)| dwell <= 0.0) {
            self.declare();
        }
    }

    fn set_sat(&mut self, s: i8) {
        let t = self.st.t;
        if self.st.mode.sat == 0 && s != 0 {
            self.sat_since = Some(t);
        } else if self.st.mode.sat != 0 && s == 0 {
            if let Some(t0) = self.sat_since.take() {
                self.found.saturated.push((t0, t));
            }
        }
        self.st.mode.sat = s;
    }

    /// After a discrete change (a step, the fault, a switch): the mode that
    /// holds at the right limit. The trigger fires when its condition already
    /// holds; the actuator saturates when u2 lies beyond the limit.
    fn settle(&mut self) -> Result<()> {
        let entered = self.st.mode.sat;
        let mut flips = 0;
        for _ in 0..4 {
            let mut changed = false;
            if let (FaultAt::When(c), true) = (self.policy.fault, self.fault_pending()) {
                let v = match watched_sig(self.st.sys, c.signal) {
                    Some(s) => self.st.value(s),
                    None => self.st.t,
                };
                if (c.above && v > c.level) || (!c.above && v < c.level) {
                    self.fault_now();
                    changed = true;
                }
            }
            if let Some((h, _)) = self.policy.detect {
                let v = self.st.value(self.st.sys.wires.d_hat);
                match self.above {
                    None if v.abs() > h => {
                        self.rise(if v > 0.0 { 1 } else { -1 });
                        changed = true;
                    }
                    Some((_, side, _)) if side as f64 * v <= h => {
                        self.above = None;
                        changed = true;
                    }
                    _ => {}
                }
            }
            if let Some(u) = self.policy.limit {
                let v = self.st.value(self.st.sys.wires.u2);
                let want = match self.st.mode.sat {
                    0 if v > u => 1,
                    0 if v < -u => -1,
                    1 if v < u => 0,
                    -1 if v > -u => 0,
                    s => s,
                };
                if want != self.st.mode.sat {
                    self.set_sat(want);
                    changed = true;
                    flips += 1;
                    if flips > 1 && want == entered {
                        return Err(Error::new(
                            ErrorKind::Limit,
                            format!(
                                "at t = {} s the commanded u2 moves back inside the limit as soon as the actuator saturates, and out                                  again when it does not: the loop slides along the limit, which this simulator does not follow;                                  let the estimator read the applied u2 or raise the limit",
                                crate::tf::fmt_num(self.st.t)
                            ),
                        )
                        .in_field("u2_limit"));
                    }
                }
            }
            if !changed {
                break;
            }
        }
        if self.faulted_at == Some(self.st.t) && self.found.u2_after_fault.is_none() {
            self.found.u2_after_fault = Some(self.st.value(self.st.sys.wires.u2));
        }
        Ok(())
    }
}

/// A root of f on [a, b] with f(a) ≤ 0 < f(b), to `tol`: the Illinois variant
/// of regula falsi, with bisection when it stalls; returns the end where f > 0.
fn bracket(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64, tol: f64) -> f64 {
    let mut side = 0i8;
    for i in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut c = if i % 8 == 7 || !(fb - fa).is_finite() || fb == fa {
            0.5 * (a + b)
        } else {
            (a * fb - b * fa) / (fb - fa)
        };
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if !fc.is_finite() {
            b = c;
            fb = f64::MAX;
            continue;
        }
        if fc > 0.0 {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    b
}
