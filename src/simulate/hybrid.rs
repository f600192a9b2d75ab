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

use super::grid::last_sample_at_or_before;
use super::stepper::{HeldNoise, Watch};
use crate::expm::expm;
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
    /// Every declaration of the detector, in time order, with whether the
    /// fault had happened by then (a declaration at the sample t_f, before the
    /// fault acts, is a false alarm).
    pub declarations: Vec<(f64, bool)>,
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
    /// Pieces per sample interval (see `pieces_for`).
    pieces: usize,
    /// The trigger may fire: not before the first sample is recorded.
    armed: bool,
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

/// Most pieces a sample interval is cut into: beyond, the sample step is far
/// too coarse for the loop's oscillations, which the run reports.
const MAX_PIECES: usize = 64;

/// Pieces per sample interval so that no signal of the loop has two extrema
/// in one: a mode e^{(σ ± iω)t} turns every π/ω, so pieces of at most π/(2ω)
/// over the fastest ω of any mode (reference generators included).
pub(super) fn pieces_for(sys: &System, dt: f64) -> usize {
    let w = *sys.fastest_turn.get_or_init(|| {
        let mut w: f64 = 0.0;
        for i in 0..sys.mode_count() {
            let m = &sys.lti(Mode::from_index(i)).m;
            match crate::roots::eigenvalues(m.clone()) {
                Some(ev) => w = ev.iter().fold(w, |a, l| a.max(l.im.abs())),
                // No eigenvalues: the norm bounds every |λ|.
                None => w = w.max(m.norm()),
            }
        }
        w
    });
    let p = (2.0 * dt * w / std::f64::consts::PI).ceil();
    if p.is_finite() && p >= 1.0 {
        (p as usize).min(MAX_PIECES)
    } else {
        1
    }
}

/// Records `sigs` at every sample 0..n of a run from t = 0 under `policy`.
/// Measurement noise for a run: the held values and how many samples each holds.
#[derive(Clone, Copy)]
pub(super) struct Noise<'v> {
    pub values: &'v [f64],
    pub every: usize,
}

pub(super) fn run(
    sys: &System,
    start: Mode,
    policy: Policy,
    noise: Option<Noise>,
    n: usize,
    dt: f64,
    sigs: &[Sig],
    out: &mut [&mut Vec<f64>],
) -> Result<Found> {
    let noise_state = sys.noise_state();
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
        pieces: pieces_for(sys, dt),
        armed: false,
        sat_since: None,
        above: None,
    };
    r.st.advance_to(0.0);
    if let FaultAt::FromStart = policy.fault {
        r.fault_now();
    }
    // The first noise value holds from t = 0: the first settle sees it (a
    // detector must not judge a d̂(0) without noise that never exists).
    if let (Some(nz), Some(noise)) = (noise_state, noise) {
        r.st.z[nz] = noise.values.first().copied().unwrap_or(0.0);
    }
    r.settle()?;
    for k in 0..n {
        let tk = k as f64 * dt;
        // The next noise value from this sample on (right-continuous, as a step).
        if let (Some(nz), Some(noise)) = (noise_state, noise) {
            if k % noise.every == 0 {
                r.st.z[nz] = noise.values.get(k / noise.every).copied().unwrap_or(0.0);
                r.settle()?;
            }
        }
        for (o, s) in out.iter_mut().zip(sigs) {
            o.push(r.st.value(*s));
        }
        if !r.armed {
            // A condition that holds at t = 0 faults at 0, acting for t > 0 as a
            // fault time of 0 does: the first sample shows the plant normal.
            r.armed = true;
            r.settle()?;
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
        if self.act_scheduled(t) {
            self.settle()?;
        }
        Ok(())
    }

    /// Takes the fault, the repair and a dwell's end due exactly at `t`;
    /// whether any acted (the caller settles the mode then).
    fn act_scheduled(&mut self, t: f64) -> bool {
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
        changed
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
        self.found
            .declarations
            .push((self.st.t, self.faulted_at.is_some()));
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
    fn trigger_armed(&self) -> bool {
        self.armed && self.fault_pending()
    }

    fn guards(&self) -> Vec<Guard> {
        let mut g = Vec::new();
        let sys = self.st.sys;
        if let Some(u) = self.policy.limit {
            let u2 = Some(sys.wires.u2);
            match self.st.mode.sat {
                0 => {
                    g.push(Guard {
                        sig: u2,
                        sign: 1.0,
                        level: u,
                        then: Switch::Saturate(1),
                    });
                    g.push(Guard {
                        sig: u2,
                        sign: -1.0,
                        level: -u,
                        then: Switch::Saturate(-1),
                    });
                }
                1 => g.push(Guard {
                    sig: u2,
                    sign: -1.0,
                    level: u,
                    then: Switch::Saturate(0),
                }),
                _ => g.push(Guard {
                    sig: u2,
                    sign: 1.0,
                    level: -u,
                    then: Switch::Saturate(0),
                }),
            }
        }
        if let Some((h, _)) = self.policy.detect {
            let d = Some(sys.wires.d_hat);
            match self.above {
                None => {
                    g.push(Guard {
                        sig: d,
                        sign: 1.0,
                        level: h,
                        then: Switch::Above(1),
                    });
                    g.push(Guard {
                        sig: d,
                        sign: -1.0,
                        level: -h,
                        then: Switch::Above(-1),
                    });
                }
                Some((_, side, _)) => g.push(Guard {
                    sig: d,
                    sign: -(side as f64),
                    level: side as f64 * h,
                    then: Switch::Below,
                }),
            }
        }
        // Each comparison's crossing into holding (or out of it); the fault when all hold then (`Switch::Fault`).
        let parts = match (self.policy.fault, self.trigger_armed()) {
            (FaultAt::When(c), true) => c,
            _ => return g,
        };
        for c in parts.parts() {
            let sig = watched_sig(sys, c.signal);
            // A comparison that holds already is watched for when it stops holding
            // (its negation's crossing): it may hold again later, when the others do.
            let now = sig.map_or(self.st.t, |s| self.st.value(s));
            let c = &if c.holds(now) { crate::condition::Comparison { above: !c.above, ..*c } } else { *c };
            let sign = if c.above { 1.0 } else { -1.0 };
            match (c.abs, c.above) {
                (false, _) => g.push(Guard { sig, sign, level: c.level, then: Switch::Fault }),
                // |v| > L: v rises above L or falls below −L, whichever comes first.
                (true, true) => {
                    g.push(Guard { sig, sign: 1.0, level: c.level, then: Switch::Fault });
                    g.push(Guard { sig, sign: -1.0, level: -c.level, then: Switch::Fault });
                }
                // |v| < L, from outside: the band's edge on the side v is on (a guard
                // already positive would fire at once); a jump across is a new piece.
                (true, false) => {
                    if now > 0.0 {
                        g.push(Guard { sig, sign: -1.0, level: c.level, then: Switch::Fault });
                    } else {
                        g.push(Guard { sig, sign: 1.0, level: -c.level, then: Switch::Fault });
                    }
                }
            }
        }
        g
    }

    /// Whether every comparison of the trigger holds now.
    fn trigger_holds(&self, c: &Condition) -> bool {
        c.parts().iter().all(|p| p.holds(watched_sig(self.st.sys, p.signal).map_or(self.st.t, |s| self.st.value(s))))
    }

    fn g_at(&self, guard: &Guard, z: &DVector<f64>, t: f64) -> f64 {
        let v = match guard.sig {
            Some(s) => super::row_dot(&self.st.sys.lti(self.st.mode).s, s.0, z),
            None => t,
        };
        guard.sign * (v - guard.level)
    }

    fn g_rate(&self, guard: &Guard, z: &DVector<f64>) -> f64 {
        match guard.sig {
            Some(s) => {
                let lti = self.st.sys.lti(self.st.mode);
                guard.sign * super::row_dot_mz(&lti.s, s.0, &lti.m, z)
            }
            None => guard.sign,
        }
    }

    /// e^{Mτ} z for the current mode: the Taylor series on the vector in the
    /// mode's balanced coordinates where ‖B‖τ ≤ 1 (every root search inside a
    /// piece of a non-stiff loop, and most of a stiff one), else e^{Mτ} formed.
    fn state_after(&self, tau: f64) -> DVector<f64> {
        let (sys, mode) = (self.st.sys, self.st.mode);
        super::supremum::balanced(sys, mode)
            .exp_times(&self.st.z, tau)
            .unwrap_or_else(|| expm(&sys.lti(mode).m, tau) * &self.st.z)
    }

    /// Carries the state from now to `target` (a sample time), taking every
    /// scheduled event and every guard crossing on the way.
    fn advance(&mut self, target: f64, t_sample: f64) -> Result<()> {
        // Pieces short enough that a guard has at most one extremum in each.
        let m = self.pieces;
        let h = self.dt / m as f64;
        for j in 0..m {
            let end = if j + 1 == m {
                target
            } else {
                t_sample + (j + 1) as f64 * h
            };
            let start = t_sample + j as f64 * h;
            // Events at the sample itself act after it is recorded (scheduled_at).
            self.advance_piece(start, end, h, j + 1 == m)?;
        }
        Ok(())
    }

    fn advance_piece(&mut self, start: f64, target: f64, h: f64, at_sample: bool) -> Result<()> {
        while self.st.t < target {
            let t0 = self.st.t;
            let next = self.next_scheduled(target);
            let tau = next - t0;
            // A whole piece from its start: the cached e^{M h}.
            let z1 = if t0 == start && next == target {
                let i = self.st.mode.index();
                if self.steps[i].is_none() {
                    self.steps[i] = Some(expm(&self.st.sys.lti(self.st.mode).m, h));
                }
                self.steps[i]
                    .as_ref()
                    .map(|e| e * &self.st.z)
                    .unwrap_or_else(|| self.st.z.clone())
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
                    let mut changed = self.apply_jumps(next);
                    // At the sample itself they act after it is recorded (scheduled_at).
                    if next < target || !at_sample {
                        changed |= self.act_scheduled(next);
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
        // A level only touched (within rounding of the signal) is not crossed:
        // sin t > 1 never fires, though a computed peak may round above 1.
        // (The hybrid steps carry no anchors: rounding in a long run is about 1e-12.)
        let touch = 1e-10 * g.level.abs().max(1.0);
        if g0 > touch {
            // Already past: a crossing the previous piece held inside two
            // extrema. The switch is taken now, late by at most that piece.
            return Some(0.0);
        }
        let tol = 1e-13 * (t0 + tau).abs().max(self.dt);
        if g1 > touch {
            return Some(newton(|s| self.taylor(g, s, 0), 0.0, tau, g0, g1, tol));
        }
        // No sign change: an extremum inside may still cross.
        let (d0, d1) = (self.g_rate(g, z0), self.g_rate(g, z1));
        // Near its one maximum in a piece the guard is concave, below its
        // tangents at both ends: when either tangent (doubled, for margin) stays
        // under the level, the maximum does too and no search is needed.
        let reach = (g0 + 2.0 * d0 * tau).min(g1 - 2.0 * d1 * tau);
        if d0 > 0.0 && d1 < 0.0 && reach > -touch {
            let tm = newton(
                |s| {
                    let (v, d) = self.taylor(g, s, 1);
                    (-v, -d)
                },
                0.0,
                tau,
                -d0,
                -d1,
                tol,
            );
            let gm = self.taylor(g, tm, 0).0;
            if gm > touch {
                return Some(newton(|s| self.taylor(g, s, 0), 0.0, tm, g0, gm, tol));
            }
        }
        None
    }

    /// The guard's `order`-th and next derivative at τ ahead, from one e^{Mτ}.
    fn taylor(&self, g: &Guard, tau: f64, order: usize) -> (f64, f64) {
        let Some(sig) = g.sig else {
            let t = self.st.t + tau;
            return if order == 0 {
                (g.sign * (t - g.level), g.sign)
            } else {
                (g.sign, 0.0)
            };
        };
        let lti = self.st.sys.lti(self.st.mode);
        let row = lti.s.row(sig.0);
        let mut z = self.state_after(tau);
        for _ in 0..order {
            z = &lti.m * z;
        }
        let mz = &lti.m * &z;
        let v = row.dot(&z.transpose());
        let level = if order == 0 { g.level } else { 0.0 };
        (g.sign * (v - level), g.sign * row.dot(&mz.transpose()))
    }

    fn switch(&mut self, to: Switch) -> Result<()> {
        self.switches += 1;
        if self.switches > MAX_SWITCHES {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "over {MAX_SWITCHES} switches (saturation entries and exits, detector crossings) by t = {} s: \
                     the run stops here; shorten the horizon, or raise the u2 limit or the detection threshold",
                    crate::tf::fmt_num(self.st.t)
                ),
            )
            .in_field(if self.policy.limit.is_some() { "u2_limit" } else { "detect_threshold" }));
        }
        match to {
            Switch::Saturate(s) => self.set_sat(s)?,
            // One comparison crossed into holding: the fault if the others hold too.
            Switch::Fault => {
                if let FaultAt::When(c) = self.policy.fault {
                    if self.trigger_holds(&c) {
                        self.fault_now();
                    }
                }
            }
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

    fn set_sat(&mut self, s: i8) -> Result<()> {
        let t = self.st.t;
        let mut next = self.st.mode;
        next.sat = s;
        if self.st.sys.is_ill_posed(next) {
            return Err(Error::new(
                ErrorKind::Design,
                format!(
                    "at t = {} s u2 reaches its limit, and with the actuator saturated the loop through the estimator's                      commanded u2 is ill-posed (q/G2 and G2 have direct terms whose product is 1); let the estimator read                      the applied u2, or make q or G2 strictly proper",
                    crate::tf::fmt_num(t)
                ),
            )
            .in_field("estimator_input"));
        }
        if self.st.mode.sat == 0 && s != 0 {
            self.sat_since = Some(t);
        } else if self.st.mode.sat != 0 && s == 0 {
            if let Some(t0) = self.sat_since.take() {
                self.found.saturated.push((t0, t));
            }
        }
        self.st.mode.sat = s;
        Ok(())
    }

    /// After a discrete change (a step, the fault, a switch): the mode that
    /// holds at the right limit. The trigger fires when its condition already
    /// holds; the actuator saturates when u2 lies beyond the limit.
    fn settle(&mut self) -> Result<()> {
        let entered = self.st.mode.sat;
        let mut flips = 0;
        for _ in 0..4 {
            let mut changed = false;
            if let (FaultAt::When(c), true) = (self.policy.fault, self.trigger_armed()) {
                if self.trigger_holds(&c) {
                    self.fault_now();
                    changed = true;
                }
            }
            if let Some((h, _)) = self.policy.detect {
                let v = self.st.value(self.st.sys.wires.d_hat);
                if let Some(jump) = detector_jump(self.above, v, h) {
                    match jump {
                        Jump::Starts(side) => self.rise(side),
                        Jump::Ends => self.above = None,
                        Jump::Flips => self.above = jump.flipped(self.above),
                    }
                    changed = true;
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
                    self.set_sat(want)?;
                    changed = true;
                    flips += 1;
                    if flips > 1 && want == entered {
                        return Err(Error::new(
                            ErrorKind::Limit,
                            format!(
                                "at t = {} s the commanded u2 moves back inside the limit as soon as the actuator saturates, and out \
                                 again when it does not: the loop slides along the limit, which this simulator does not follow; \
                                 let the estimator read the applied u2 or raise the limit",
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

/// What a jump of d̂ to `v` (a step, the fault, a noise value) does to the
/// detector's episode: `Run::settle` and the linear runs' pass take the same rule.
#[derive(Clone, Copy)]
enum Jump {
    /// |d̂| > H now, on that side: an episode starts.
    Starts(i8),
    /// |d̂| ≤ H now: the episode ends.
    Ends,
    /// Across zero, still beyond the threshold: the same episode, on the other side.
    Flips,
}

impl Jump {
    fn flipped(self, above: Option<(f64, i8, bool)>) -> Option<(f64, i8, bool)> {
        above.map(|(since, side, declared)| (since, -side, declared))
    }
}

fn detector_jump(above: Option<(f64, i8, bool)>, v: f64, h: f64) -> Option<Jump> {
    match above {
        None if v.abs() > h => Some(Jump::Starts(if v > 0.0 { 1 } else { -1 })),
        Some(_) if v.abs() <= h => Some(Jump::Ends),
        Some((_, side, _)) if side as f64 * v < 0.0 => Some(Jump::Flips),
        _ => None,
    }
}

/// A root of f on [a, b] with f(a) ≤ 0 < f(b), to `tol`: Newton's method on
/// the value and slope `f` returns, kept inside the bracket (bisection when a
/// step leaves it); returns the end where f > 0, so the switch holds there.
fn newton(
    f: impl Fn(f64) -> (f64, f64),
    mut a: f64,
    mut b: f64,
    fa: f64,
    fb: f64,
    tol: f64,
) -> f64 {
    let mut x = if fb > fa {
        a - fa * (b - a) / (fb - fa)
    } else {
        0.5 * (a + b)
    };
    if !(x > a && x < b) {
        x = 0.5 * (a + b);
    }
    for _ in 0..100 {
        if b - a <= tol {
            break;
        }
        let (fx, dx) = f(x);
        if !fx.is_finite() {
            b = x;
            x = 0.5 * (a + b);
            continue;
        }
        if fx > 0.0 {
            b = x;
        } else {
            a = x;
        }
        let mut next = x - fx / dx;
        if !(next > a && next < b) {
            next = 0.5 * (a + b);
        }
        // Converged: a probe just across the root closes the bracket.
        if (next - x).abs() < 0.5 * tol {
            next = if fx > 0.0 { x - tol } else { x + tol };
            if !(next > a && next < b) {
                next = 0.5 * (a + b);
            }
        }
        x = next;
    }
    b
}

/// The detector over a linear run, whose loop it does not switch (the
/// compensation always on): the run's samples of d̂ and its rate say in which
/// intervals |d̂| may cross H; there, and in the intervals that hold the
/// fault, the repair or a reference step, the state is rebuilt from the
/// nearest checkpoint and carried through the interval as [`run`] carries
/// it. Elsewhere the detector's state stands, and a dwell ends at its time.
/// Needs one piece per interval (`pieces_for` is 1).
///
/// Long because the search for each crossing needs the dwell and the declarations as they stand: one loop over the intervals.
#[allow(clippy::too_many_arguments)]
pub(super) fn detect_over(
    sys: &System,
    watch: &Watch,
    noise: Option<HeldNoise>,
    n: usize,
    dt: f64,
    (h, dwell): (f64, f64),
    fault: Option<f64>,
    repair: Option<f64>,
) -> Result<Vec<(f64, bool)>> {
    let interval_of_act = |t: f64| last_sample_at_or_before(t, dt);
    // A step at tj shows from the sample at tj on: it lies in the interval that ends there.
    let interval_of_step = |t: f64| {
        let b = last_sample_at_or_before(t, dt);
        if b as f64 * dt >= t {
            b.checked_sub(1)
        } else {
            Some(b)
        }
    };
    let mut events: Vec<usize> = sys.jumps.iter().filter_map(|j| interval_of_step(j.0)).collect();
    events.extend(fault.map(interval_of_act));
    events.extend(repair.filter(|&r| fault.is_some_and(|f| r > f)).map(interval_of_act));
    crate::sort::sort_by(&mut events, |a, b| a.cmp(b));
    events.dedup();
    let touch = 1e-10 * h.abs().max(1.0);
    let nstates = sys.states();
    // e^{M dt} per mode, for the rebuilt states and the intervals' runs alike.
    let mut steps: Vec<Option<DMatrix<f64>>> = vec![None; 18.max(sys.mode_count())];
    let mut feeds: Vec<Option<(f64, f64)>> = vec![None; sys.mode_count()];
    let mut above: Option<(f64, i8, bool)> = None;
    let mut declarations = Vec::new();
    let mut switches = 0;
    let (mut next_event, mut ck) = (0, 0);
    let after_fault = |t: f64| fault.is_some_and(|tf| tf <= t);
    let mut k = 0;
    while k < n {
        let tk = k as f64 * dt;
        while watch.at.get(ck + 1).is_some_and(|c| c.0 <= k) {
            ck += 1;
        }
        while events.get(next_event).is_some_and(|&e| e < k) {
            next_event += 1;
        }
        let mode = watch.at[ck].1;
        let feed = *feeds[mode.index()].get_or_insert_with(|| {
            let lti = sys.lti(mode);
            let row = lti.s.row(watch.sig.0);
            let state = noise.map_or(0, |hn| hn.state);
            (row[state], (0..row.len()).map(|j| row[j] * lti.m[(j, state)]).sum())
        });
        // A stretch of intervals far from every guard: the detector's state
        // stands through it, and a pending dwell ends at its time.
        let stretch = QUIET.min(events.get(next_event).map_or(n, |&e| e) .min(n - 1).saturating_sub(k));
        if k > 0 && stretch == QUIET && quiet(watch, noise, feed, k, k + stretch, dt, h, touch, above) {
            if let Some((since, side, false)) = above {
                let te = since + dwell;
                // The samples' own times (k dt), as the runs take them: tk + dt may round apart.
                if te >= tk && te < (k + stretch) as f64 * dt {
                    declarations.push((te, after_fault(te)));
                    above = Some((since, side, true));
                }
            }
            k += stretch;
            continue;
        }
        let event = events.get(next_event) == Some(&k);
        let noise_step = k == 0 || noise.is_some_and(|nz| nz.steps_at(k));
        if !event {
            if noise_step {
                match detector_jump(above, watch.d[k], h) {
                    // A new episode, declared at once without a dwell (as `Run::rise`).
                    Some(Jump::Starts(side)) => {
                        if dwell <= 0.0 {
                            declarations.push((tk, after_fault(tk)));
                        }
                        above = Some((tk, side, dwell <= 0.0));
                    }
                    Some(Jump::Ends) => above = None,
                    Some(jump @ Jump::Flips) => above = jump.flipped(above),
                    None => {}
                }
            }
            if k + 1 >= n || !may_cross(watch, noise, feed, k, dt, h, touch, above) {
                // No crossing in (t_k, t_{k+1}]: a dwell ending at t_k or inside ends there.
                if let Some((since, side, false)) = above {
                    let te = since + dwell;
                    if te == tk || (te > tk && te < (k + 1) as f64 * dt && k + 1 < n) {
                        declarations.push((te, after_fault(te)));
                        above = Some((since, side, true));
                    }
                }
                k += 1;
                continue;
            }
        }
        // The state at sample k, a few exact steps from its checkpoint.
        let (kc, _) = watch.at[ck];
        let mut z = DVector::from_column_slice(&watch.states[ck * nstates..(ck + 1) * nstates]);
        let e = steps[mode.index()].get_or_insert_with(|| expm(&sys.lti(mode).m, dt));
        for j in kc..k {
            z = &*e * z;
            if let Some(hn) = noise {
                z[hn.state] = hn.at(j + 1);
            }
        }
        let next_jump = sys.jumps.iter().take_while(|j| j.0 <= tk).count();
        let mut st = Stepper::at(sys, mode, z, tk, next_jump);
        let policy = Policy {
            fault: match fault {
                Some(tf) if tf >= tk => FaultAt::Time(tf),
                _ => FaultAt::Never,
            },
            repair,
            limit: None,
            detect: Some((h, dwell)),
            on_detection: false,
        };
        let faulted_at = fault.filter(|&tf| tf < tk);
        let mut r = Run {
            st: &mut st,
            policy,
            steps: std::mem::take(&mut steps),
            dt,
            faulted_at,
            repaired: repair.is_some_and(|rt| rt < tk && faulted_at.is_some_and(|f| rt > f)),
            switches,
            found: Found::default(),
            pieces: 1,
            armed: true,
            sat_since: None,
            above,
        };
        if noise_step {
            r.settle()?;
        }
        r.scheduled_at(tk)?;
        if k + 1 < n {
            r.advance((k + 1) as f64 * dt, tk)?;
        }
        above = r.above;
        switches = r.switches;
        steps = std::mem::take(&mut r.steps);
        declarations.append(&mut r.found.declarations);
        k += 1;
    }
    Ok(declarations)
}

/// d̂ and its rate at both ends of the interval after sample k: the right
/// limits at k, the left limits at k + 1 (the noise's step there undone,
/// which reaches d̂ and its rate by `feed`).
fn ends(watch: &Watch, noise: Option<HeldNoise>, (to_value, to_rate): (f64, f64), k: usize) -> (f64, f64, f64, f64) {
    let jump = noise.filter(|hn| hn.steps_at(k + 1)).map_or(0.0, |hn| hn.at(k + 1) - hn.at(k));
    (watch.d[k], watch.rate[k], watch.d[k + 1] - to_value * jump, watch.rate[k + 1] - to_rate * jump)
}

/// Intervals the detector's pass takes at once when none comes near a guard.
const QUIET: usize = 64;

/// Whether in every interval k0..k1 (each followed by a sample) |d̂| stays
/// clear of the threshold on the side `above` says, by more than the
/// tangents at both ends could make up: then `may_cross` fails in each, and
/// no noise step there moves the detector's state.
#[allow(clippy::too_many_arguments)]
fn quiet(
    watch: &Watch,
    noise: Option<HeldNoise>,
    feed: (f64, f64),
    k0: usize,
    k1: usize,
    dt: f64,
    h: f64,
    touch: f64,
    above: Option<(f64, i8, bool)>,
) -> bool {
    // The signal as the guard sees it: |d̂| below the threshold, or d̂ beyond it on `side`.
    let side = above.map_or(0.0, |a| a.1 as f64);
    // Four running maxima, one a lane, so the samples' maxima are independent
    // chains (a maximum does not depend on the order it is taken in). A plain
    // comparison serves for the maximum (one instruction where f64::max handles
    // NaN), with a NaN `near` taken as +∞: never quiet (the traces' finite
    // check comes after this pass).
    const LANES: usize = 4;
    let hi = |a: f64, b: f64| if a > b { a } else { b };
    let lo = |a: f64, b: f64| if a < b { a } else { b };
    let mut worst = [f64::NEG_INFINITY; LANES];
    let mut size = [0.0f64; LANES];
    let mut lane = |lane: usize, (v0, r0, v1, r1): (f64, f64, f64, f64)| {
        let reach0 = 2.0 * r0.abs() * dt;
        let reach1 = 2.0 * r1.abs() * dt;
        // How far each end comes towards the level, its tangent included.
        let near = if side == 0.0 {
            hi(v0.abs() + reach0, v1.abs() + reach1) - h
        } else {
            h - lo(side * v0 - reach0, side * v1 - reach1)
        };
        let near = if near.is_nan() { f64::INFINITY } else { near };
        worst[lane] = hi(worst[lane], near);
        size[lane] = hi(size[lane], hi(v0.abs(), v1.abs()));
    };
    // A new noise value at every sample, all recorded: `ends` read off slices.
    let held = match noise {
        None => Some(&[][..]),
        Some(hn) => hn.per_sample(k0, k1),
    };
    if let (Some(held), true) = (held, k1 < watch.d.len() && k1 < watch.rate.len()) {
        let (d, r) = (&watch.d[k0..=k1], &watch.rate[k0..=k1]);
        let jump = |j: usize| if held.is_empty() { 0.0 } else { held[j + 1] - held[j] };
        let at = |j: usize| (d[j], r[j], d[j + 1] - feed.0 * jump(j), r[j + 1] - feed.1 * jump(j));
        let n = k1 - k0;
        for c in 0..n / LANES {
            for l in 0..LANES {
                lane(l, at(c * LANES + l));
            }
        }
        for j in n / LANES * LANES..n {
            lane(j % LANES, at(j));
        }
    } else {
        for k in k0..k1 {
            lane((k - k0) % LANES, ends(watch, noise, feed, k));
        }
    }
    let worst = worst.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let size = size.iter().copied().fold(0.0, f64::max);
    worst < -(touch + 1e-9 * (1.0 + size + h))
}

/// Whether a guard of the detector (as `above` leaves it) may cross in the
/// interval after sample k: the test `Run::crossing` makes on the same
/// interval, from the recorded values and rates at its ends (`ends`), with a
/// margin for their rounding.
#[allow(clippy::too_many_arguments)]
fn may_cross(
    watch: &Watch,
    noise: Option<HeldNoise>,
    feed: (f64, f64),
    k: usize,
    dt: f64,
    h: f64,
    touch: f64,
    above: Option<(f64, i8, bool)>,
) -> bool {
    let (v0, r0, v1, r1) = ends(watch, noise, feed, k);
    let margin = 1e-12 * (1.0 + v0.abs() + v1.abs() + h);
    let rate_margin = 1e-12 * (r0.abs() + r1.abs()) + f64::MIN_POSITIVE;
    let guards: &[(f64, f64)] = match above {
        None => &[(1.0, h), (-1.0, -h)],
        Some((_, side, _)) => &[(-(side as f64), side as f64 * h)],
    };
    guards.iter().any(|&(sign, level)| {
        let (g0, g1) = (sign * (v0 - level), sign * (v1 - level));
        let (d0, d1) = (sign * r0, sign * r1);
        let reach = (g0 + 2.0 * d0 * dt).min(g1 - 2.0 * d1 * dt);
        g0 > touch - margin
            || g1 > touch - margin
            || (d0 > -rate_margin && d1 < rate_margin && reach > -touch - margin)
    })
}
