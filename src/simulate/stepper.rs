//! The state of one run carried through time: exact steps between events,
//! reference steps at their own times, the mode switched at any instant.

use super::kernel::{step_input, step_many, InputKernel, Kernel, BLOCK, MAX_SIGS};
use super::grid::last_sample_at_or_before;
use super::{Mode, System};
use crate::expm::expm;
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
    /// The measurement noise, held between its steps: set at every sample.
    pub(super) noise: Option<HeldNoise<'a>>,
    /// What the detector's pass over this run reads, when it has one.
    pub(super) watch: Option<Box<Watch>>,
}

/// Measurement noise held in a state of the loop: `values[k / every]` from sample k on.
#[derive(Clone, Copy, Debug)]
pub(super) struct HeldNoise<'a> {
    pub state: usize,
    pub values: &'a [f64],
    pub every: usize,
}

impl<'a> HeldNoise<'a> {
    /// The value held from sample k on.
    pub(super) fn at(&self, k: usize) -> f64 {
        let i = if self.every == 1 { k } else { k / self.every };
        self.values.get(i).copied().unwrap_or(0.0)
    }

    /// The values held at samples k0..=k1 as one slice, when a new value
    /// starts at every sample and all of them are drawn.
    pub(super) fn per_sample(self, k0: usize, k1: usize) -> Option<&'a [f64]> {
        (self.every == 1 && k1 < self.values.len()).then(|| &self.values[k0..=k1])
    }

    /// Whether a new value starts at sample k.
    pub(super) fn steps_at(&self, k: usize) -> bool {
        self.every == 1 || k % self.every == 0
    }
}

/// A recording for the detector (`hybrid::detect_over`): d̂ and its rate at
/// every sample (right limits), and the whole state every few samples, from
/// which any sample's state is a few exact steps away.
#[derive(Clone, Debug)]
pub(super) struct Watch {
    pub sig: Sig,
    pub d: Vec<f64>,
    pub rate: Vec<f64>,
    /// The sample of each checkpoint, its mode, and its state (n values each, by sample).
    pub at: Vec<(usize, Mode)>,
    pub states: Vec<f64>,
}

impl Watch {
    pub(super) fn new(sig: Sig) -> Watch {
        Watch {
            sig,
            d: Vec::new(),
            rate: Vec::new(),
            at: Vec::new(),
            states: Vec::new(),
        }
    }
}

/// Rounding grows with the number of products applied: every ANCHOR samples
/// the state restarts from e^{M·ANCHOR·dt} applied to the previous anchor, so
/// no sample is more than a few hundred products from the exact solution.
const ANCHOR: usize = 256;

/// e^{M dt} and e^{M·ANCHOR·dt} on the states a recording carries.
pub(super) struct StepMatrices {
    step: DMatrix<f64>,
    anchor: DMatrix<f64>,
}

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
        Stepper::at(sys, mode, z, 0.0, 0)
    }

    /// A stepper in `mode` at state `z` and time `t`, the reference steps
    /// before `next_jump` taken.
    pub(super) fn at(sys: &'a System, mode: Mode, z: DVector<f64>, t: f64, next_jump: usize) -> Stepper<'a> {
        Stepper {
            sys,
            mode,
            z,
            t,
            next_jump,
            noise: None,
            watch: None,
        }
    }

    /// This stepper with measurement noise (every sample recorded sets it).
    pub(super) fn with_noise(mut self, noise: Option<HeldNoise<'a>>) -> Stepper<'a> {
        self.noise = noise;
        self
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
        if let Some(h) = self.noise {
            live[h.state] = true;
        }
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
    pub(super) fn record_last(
        self,
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) -> Option<Box<Watch>> {
        self.record_last_carrying(sigs, k0, k1, dt, sigs, out)
    }

    /// [`record_last`](Self::record_last) carrying the states that `carry`
    /// need (a superset of `sigs`): recording fewer signals of a run then
    /// steps the same states, and gives each signal the same values.
    pub(super) fn record_last_carrying(
        mut self,
        carry: &[Sig],
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) -> Option<Box<Watch>> {
        let lti = self.sys.lti(self.mode);
        let live = self.live_states();
        let mut need: Vec<bool> = vec![false; live.len()];
        if let Some(w) = &self.watch {
            for j in 0..live.len() {
                if live[j] && lti.s[(w.sig.0, j)] != 0.0 {
                    need[j] = true;
                }
            }
        }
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
        self.watch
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
        // Room for the samples at once: no regrowth and copy on the way.
        for v in out.iter_mut() {
            v.reserve((k1 + 1).saturating_sub(k0));
        }
        if super::kernel::LINEAR_NOISE && (self.noise.is_some() || self.watch.is_some()) {
            return self.record_with_input(states, k0, k1, dt, sigs, out);
        }
        let lti = self.sys.lti(self.mode);
        let na = states.len();
        let m = DMatrix::from_fn(na, na, |i, j| lti.m[(states[i], states[j])]);
        let key = (self.mode.index(), states.clone(), dt.to_bits());
        let steps = self.sys.steps.get_or_build(key, || StepMatrices {
            step: expm(&m, dt),
            anchor: expm(&m, ANCHOR as f64 * dt),
        });
        let c = Carried {
            kernel: Kernel::new(
                steps.step.clone(),
                DMatrix::from_fn(sigs.len(), na, |i, j| lti.s[(sigs[i].0, states[j])]),
            ),
            anchor: steps.anchor.clone(),
            m,
            states,
        };
        self.by_segments(&c.states, &c.m, k0, k1, dt, |st, k, kend| st.run_uniform(&c, k, kend, dt, out));
    }

    /// Samples k0..=k1 in stretches without a reference step inside, each
    /// recorded by `segment(self, k, kend)` from the state at sample k; the
    /// steps between are taken on `states` (whose block of M is `m`).
    fn by_segments(
        &mut self,
        states: &[usize],
        m: &DMatrix<f64>,
        k0: usize,
        k1: usize,
        dt: f64,
        mut segment: impl FnMut(&mut Self, usize, usize),
    ) {
        let mut k = k0;
        while k <= k1 {
            let tk = k as f64 * dt;
            // The last sample before the next reference step, and no further than k1.
            let mut kend = k1;
            if let Some(&(tj, _, _)) = self.sys.jumps.get(self.next_jump) {
                if tj <= tk {
                    self.advance_on(states, m, tj);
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
            self.advance_on(states, m, tk);
            segment(self, k, kend);
            k = kend + 1;
        }
    }

    /// [`record_on`](Self::record_on) with the noise as a held input, and
    /// the detector's recording when it has one (a general kernel: the
    /// outputs may number more than MAX_SIGS).
    fn record_with_input(
        &mut self,
        states: Vec<usize>,
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        out: &mut [&mut Vec<f64>],
    ) {
        let lti = self.sys.lti(self.mode);
        let held = self.noise.map(|h| h.state);
        // The carried states, the input's state last (a zero one without noise).
        let carried: Vec<usize> = states.iter().copied().filter(|&j| Some(j) != held).collect();
        let na = carried.len();
        let watched = self.watch.as_ref().map(|w| w.sig.0);
        let key = (self.mode.index(), states.clone(), sigs.iter().map(|s| s.0).collect(), watched, dt.to_bits());
        let kernel = self.sys.kernels.get_or_build(key, || {
            let col = |j: usize| if j < na { Some(carried[j]) } else { held };
            let m_aug = DMatrix::from_fn(na + 1, na + 1, |i, j| match (i < na, col(j)) {
                (true, Some(c)) => lti.m[(carried[i], c)],
                _ => 0.0,
            });
            let mut rows: Vec<DVector<f64>> = sigs.iter().map(|s| lti.s.row(s.0).transpose()).collect();
            if let Some(d) = watched {
                let d = lti.s.row(d);
                rows.push(d.transpose());
                rows.push((d * &lti.m).transpose());
            }
            let out_aug = DMatrix::from_fn(rows.len(), na + 1, |i, j| col(j).map_or(0.0, |c| rows[i][c]));
            InputKernel::new(&expm(&m_aug, dt), &out_aug)
        });
        let m = DMatrix::from_fn(states.len(), states.len(), |i, j| lti.m[(states[i], states[j])]);
        let mut watch = self.watch.take();
        if let Some(wt) = watch.as_deref_mut() {
            // Room for the whole recording at once: no regrowth and copy on the way
            // (each block of BLOCK samples adds a checkpoint of every state).
            let samples = (k1 + 1).saturating_sub(k0);
            let checkpoints = samples.div_ceil(BLOCK) + 1;
            wt.d.reserve(samples);
            wt.rate.reserve(samples);
            wt.at.reserve(checkpoints);
            wt.states.reserve(checkpoints * self.z.len());
        }
        self.by_segments(&states, &m, k0, k1, dt, |st, k, kend| {
            let w: Vec<f64> = match st.noise.and_then(|h| h.per_sample(k, kend)) {
                Some(stretch) => stretch.to_vec(),
                None => (k..=kend).map(|j| st.noise.map_or(0.0, |h| h.at(j))).collect(),
            };
            let z0: Vec<f64> = carried.iter().map(|&j| st.z[j]).collect();
            let mut cks = Vec::new();
            let watching = watch.is_some();
            let z = {
                let mut outs: Vec<&mut Vec<f64>> = out.iter_mut().map(|v| &mut **v).collect();
                if let Some(wt) = watch.as_deref_mut() {
                    outs.push(&mut wt.d);
                    outs.push(&mut wt.rate);
                }
                step_input(&kernel, &z0, &w, &mut outs, watching.then_some(&mut cks))
            };
            if let Some(wt) = watch.as_deref_mut() {
                // Each block's first state as a whole state: the states not carried as they are now.
                for b in 0..(kend - k + 1).div_ceil(BLOCK) {
                    let kc = k + b * BLOCK;
                    let mut full = st.z.clone();
                    for (i, &j) in carried.iter().enumerate() {
                        full[j] = cks[b * na + i];
                    }
                    if let Some(h) = st.noise {
                        full[h.state] = h.at(kc);
                    }
                    wt.at.push((kc, st.mode));
                    wt.states.extend_from_slice(full.as_slice());
                }
            }
            for (i, &j) in carried.iter().enumerate() {
                st.z[j] = z[i];
            }
            if let Some(h) = st.noise {
                st.z[h.state] = h.at(kend);
            }
            st.t = kend as f64 * dt;
        });
        self.watch = watch;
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
