//! The state of one run carried through time: exact steps between events,
//! reference steps at their own times, the mode switched at any instant.

use super::kernel::{step_many, Kernel, MAX_SIGS};
use super::grid::last_sample_at_or_before;
use super::{Mode, System};
use crate::ss::Sig;
use nalgebra::{DMatrix, DVector};

/// The live simulator under the batch run: advance to any time, change the
/// mode (inject the fault) now, read any signal.
#[derive(Clone, Debug)]
pub struct Stepper<'a> {
    pub(super) sys: &'a System,
    pub(super) mode: Mode,
    pub(super) z: DVector<f64>,
    pub(super) t: f64,
    pub(super) next_jump: usize,
}

/// A time step carried exactly: e^{M τ}.
/// nalgebra's Padé exponential takes a power of ‖A‖ that overflows for large
/// norms and then squares for ever: the argument is scaled below this first,
/// and the result squared back here, at most 1100 times (2^1100 exceeds any
/// finite norm).
const EXPM_NORM: f64 = 1e3;

pub(super) fn expm(m: &DMatrix<f64>, tau: f64) -> DMatrix<f64> {
    if m.nrows() == 0 {
        return m.clone();
    }
    let a = m * tau;
    let norm = a
        .column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !(norm > EXPM_NORM) {
        // Small, or NaN (which no scaling mends; the finite check reports it).
        return a.exp();
    }
    let k = if norm.is_finite() {
        (norm / EXPM_NORM).log2().ceil() as u32
    } else {
        1100
    };
    let k = k.min(1100);
    let mut e = (a * 0.5f64.powi(k as i32)).exp();
    for _ in 0..k {
        e = &e * &e;
    }
    e
}

/// Rounding grows with the number of products applied: every ANCHOR samples
/// the state restarts from e^{M·ANCHOR·dt} applied to the previous anchor, so
/// no sample is more than a few hundred products from the exact solution.
const ANCHOR: usize = 256;

/// The sub-system of the states one recording carries, with its step
/// matrices computed once for all segments between events.
struct Carried {
    states: Vec<usize>,
    m: DMatrix<f64>,
    kernel: Kernel,
    anchor: DMatrix<f64>,
}

impl<'a> Stepper<'a> {
    pub fn new(sys: &'a System, mode: Mode) -> Stepper<'a> {
        let z = sys.lti(mode).z0.clone();
        Stepper {
            sys,
            mode,
            z,
            t: 0.0,
            next_jump: 0,
        }
    }
    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// Changes the mode from now on; the state is continuous across the change.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }
    /// The fault begins now: its actions on the state (a stuck output's hold,
    /// a bias's offset), then the faulted mode, compensation as it was.
    pub fn inject_fault(&mut self) {
        let sys = self.sys;
        for &(i, action) in &sys.on_fault {
            self.z[i] = match action {
                super::FaultAction::Set(v) => v,
                super::FaultAction::Hold(sig) => self.value(sig),
            };
        }
        self.mode.faulted = true;
    }

    /// The fault ends now: plant 1 restored, the state continuous.
    pub fn repair(&mut self) {
        self.mode.faulted = false;
    }

    /// The time of the next reference step still to come, if any.
    pub(super) fn next_jump_time(&self) -> Option<f64> {
        self.sys.jumps.get(self.next_jump).map(|j| j.0)
    }

    /// The value of a signal now.
    pub fn value(&self, sig: Sig) -> f64 {
        super::row_dot(&self.sys.lti(self.mode).s, sig.0, &self.z)
    }

    /// Carries the state to time `t` (not before now), stepping each reference
    /// step at its own time.
    pub fn advance_to(&mut self, t: f64) {
        let all: Vec<usize> = (0..self.z.len()).collect();
        // The system outlives the stepper's borrow: no copy of M is needed.
        let sys = self.sys;
        self.advance_on(&all, &sys.lti(self.mode).m, t);
    }

    /// [`advance_to`](Self::advance_to) on the states `on` only, whose block
    /// of M is `m`: exact for them when no state outside drives them.
    fn advance_on(&mut self, on: &[usize], m: &DMatrix<f64>, t: f64) {
        while let Some(&(tj, idx, amount)) = self.sys.jumps.get(self.next_jump) {
            if tj > t {
                break;
            }
            self.propagate_on(on, m, tj);
            self.z[idx] += amount;
            self.next_jump += 1;
        }
        self.propagate_on(on, m, t);
    }

    fn propagate_on(&mut self, on: &[usize], m: &DMatrix<f64>, t: f64) {
        if t > self.t {
            let e = expm(m, t - self.t);
            let z = DVector::from_iterator(on.len(), on.iter().map(|&j| self.z[j]));
            let z = e * z;
            for (i, &j) in on.iter().enumerate() {
                self.z[j] = z[i];
            }
            self.t = t;
        }
    }

    /// States that are not identically zero from now on: nonzero now, stepped
    /// by a reference, or driven by such a state.
    fn live_states(&self) -> Vec<bool> {
        let m = &self.sys.lti(self.mode).m;
        let n = m.nrows();
        let mut live: Vec<bool> = (0..n).map(|i| self.z[i] != 0.0).collect();
        for &(_, i, _) in &self.sys.jumps[self.next_jump..] {
            live[i] = true;
        }
        grow(&mut live, |i, j| m[(i, j)] != 0.0, None);
        live
    }

    /// Records `sigs` at the samples `k0..=k1` (t = k dt), carrying every live
    /// state, and leaves the stepper at t = k1 dt, ready for more.
    pub(crate) fn record(
        &mut self,
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) {
        let live = self.live_states();
        let states: Vec<usize> = (0..live.len()).filter(|&i| live[i]).collect();
        self.record_on(states, k0, k1, dt, sigs, out);
    }

    /// Like [`record`](Self::record), carrying only the states `sigs` need;
    /// it consumes the stepper, since the states it leaves behind are stale.
    pub(crate) fn record_last(
        self,
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) {
        self.record_last_carrying(sigs, k0, k1, dt, sigs, out)
    }

    /// [`record_last`](Self::record_last) carrying the states that `carry`
    /// need (a superset of `sigs`): recording fewer signals of a run then
    /// steps the same states, and gives each signal the same values.
    pub(crate) fn record_last_carrying(
        mut self,
        carry: &[Sig],
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) {
        let lti = self.sys.lti(self.mode);
        let live = self.live_states();
        let mut need: Vec<bool> = vec![false; live.len()];
        for s in carry {
            for j in 0..live.len() {
                if live[j] && lti.s[(s.0, j)] != 0.0 {
                    need[j] = true;
                }
            }
        }
        grow(&mut need, |i, j| lti.m[(i, j)] != 0.0, Some(&live));
        let states: Vec<usize> = (0..need.len()).filter(|&i| need[i]).collect();
        self.record_on(states, k0, k1, dt, sigs, out);
    }

    fn record_on(
        &mut self,
        states: Vec<usize>,
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) {
        debug_assert!(
            sigs.len() <= MAX_SIGS && out.len() == sigs.len(),
            "record takes at most {MAX_SIGS} signals"
        );
        let lti = self.sys.lti(self.mode);
        let na = states.len();
        let m = DMatrix::from_fn(na, na, |i, j| lti.m[(states[i], states[j])]);
        let c = Carried {
            kernel: Kernel::new(
                expm(&m, dt),
                DMatrix::from_fn(sigs.len(), na, |i, j| lti.s[(sigs[i].0, states[j])]),
            ),
            anchor: expm(&m, ANCHOR as f64 * dt),
            m,
            states,
        };
        let mut k = k0;
        while k <= k1 {
            let tk = k as f64 * dt;
            // The last sample before the next reference step, and no further than k1.
            let mut kend = k1;
            if let Some(&(tj, _, _)) = self.sys.jumps.get(self.next_jump) {
                if tj <= tk {
                    self.advance_on(&c.states, &c.m, tj);
                    continue;
                }
                if tj <= k1 as f64 * dt {
                    // The step applies from tj on, so a sample exactly at tj comes after it.
                    let b = last_sample_at_or_before(tj, dt);
                    let b = if b as f64 * dt >= tj {
                        b.saturating_sub(1)
                    } else {
                        b
                    };
                    kend = kend.min(b.max(k));
                }
            }
            self.advance_on(&c.states, &c.m, tk);
            self.run_uniform(&c, k, kend, dt, out);
            k = kend + 1;
        }
    }

    /// Samples k..=kend with one e^{M dt} on the carried states.
    fn run_uniform(
        &mut self,
        c: &Carried,
        k: usize,
        kend: usize,
        dt: f64,
        out: &mut [&mut Vec<f64>],
    ) {
        let z0: Vec<f64> = c.states.iter().map(|&j| self.z[j]).collect();
        let count = kend - k + 1;
        let z = if count > ANCHOR {
            let mut anchor = DVector::from_column_slice(&z0);
            let mut done = 0;
            while count - done > ANCHOR {
                step_many(&c.kernel, anchor.as_slice(), ANCHOR, out);
                anchor = &c.anchor * &anchor;
                done += ANCHOR;
            }
            step_many(&c.kernel, anchor.as_slice(), count - done, out)
        } else {
            step_many(&c.kernel, &z0, count, out)
        };
        for (i, &j) in c.states.iter().enumerate() {
            self.z[j] = z[i];
        }
        self.t = kend as f64 * dt;
    }
}

/// Closes `set` under "i depends on j" (i in set, dep(i, j) ⇒ j in set), or
/// with `within`, under "j drives i" restricted to that set when growing
/// forward. Here: forward growth (live) uses dep(i, j) as "j drives i".
fn grow(set: &mut [bool], dep: impl Fn(usize, usize) -> bool, within: Option<&[bool]>) {
    let n = set.len();
    loop {
        let mut changed = false;
        for i in 0..n {
            for j in 0..n {
                match within {
                    // Live: i becomes live when a live j drives it.
                    None => {
                        if !set[i] && set[j] && dep(i, j) {
                            set[i] = true;
                            changed = true;
                        }
                    }
                    // Needed: j is needed when a needed i depends on it and j is live.
                    Some(live) => {
                        if set[i] && !set[j] && live[j] && dep(i, j) {
                            set[j] = true;
                            changed = true;
                        }
                    }
                }
            }
        }
        if !changed {
            return;
        }
    }
}
