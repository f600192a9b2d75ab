//! Exact simulation of the loop of FIGURE1.md.
//!
//! Plant, model copies, estimator, compensator and reference generators form
//! one autonomous linear system `z' = M z` per mode (healthy or faulted,
//! compensation on or off). Between events the state is carried by the matrix
//! exponential `e^{M dt}`, so every sample is the continuous-time solution up
//! to rounding; the fault time and the references' step times are events taken
//! exactly, wherever they fall between samples. The fault acts for t > t_f:
//! the sample at t_f shows the left limit.

use crate::design::{Design, Warning};
use crate::error::{Error, ErrorKind, Result};
use crate::poly::C64;
use crate::scenario::FaultMode;
use crate::ss::{Diagram, Lti, Sig, Ss};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mode {
    pub faulted: bool,
    pub compensate: bool,
}

impl Mode {
    fn index(self) -> usize {
        self.faulted as usize * 2 + self.compensate as usize
    }
    pub const HEALTHY: Mode = Mode {
        faulted: false,
        compensate: true,
    };
    pub const FAULTED: Mode = Mode {
        faulted: true,
        compensate: true,
    };
    /// The uncompensated runs: F̂ = 0.
    pub const HEALTHY_UNCOMPENSATED: Mode = Mode {
        faulted: false,
        compensate: false,
    };
    pub const FAULTED_UNCOMPENSATED: Mode = Mode {
        faulted: true,
        compensate: false,
    };
}

/// The named signals of the loop.
#[derive(Clone, Copy, Debug)]
pub struct Wires {
    pub r1: Sig,
    pub r2: Sig,
    pub u1: Sig,
    pub u2: Sig,
    pub y: Sig,
    pub d_hat: Sig,
    /// Output of the model of G1 driven by u1: L⁻¹[G1 u1].
    pub g1u1: Sig,
    /// Output of the real plant 2: L⁻¹[G2 u2].
    pub g2u2: Sig,
    /// What the fault removes from y: unbroken plant-1 output minus what still arrives.
    pub lost: Sig,
}

impl Wires {
    /// The signals of the run with the fault, in the order of [`Traces::fault_run`].
    fn fault_run(&self) -> [Sig; 8] {
        [
            self.r1, self.r2, self.y, self.d_hat, self.g1u1, self.g2u2, self.u2, self.lost,
        ]
    }
}

/// The loop compiled for its four modes; the state layout is the same in all
/// of them, so a state carries over when the mode changes.
#[derive(Clone, Debug)]
pub struct System {
    modes: Vec<Lti>,
    pub wires: Wires,
    /// (time, state index): the state steps up by one (reference steps), sorted.
    jumps: Vec<(f64, usize)>,
    /// States of the reference generators, which are not part of the loop's dynamics.
    exo: Vec<usize>,
}

fn generator_block(
    d: &mut Diagram,
    g: &crate::signal::Generator,
    jumps: &mut Vec<(f64, usize)>,
    exo: &mut Vec<usize>,
) -> Sig {
    let n = g.a.nrows();
    let ss = Ss {
        a: g.a.clone(),
        b: DVector::zeros(n),
        c: g.c.clone(),
        d: 0.0,
    };
    let (sig, off) = d.block(ss, g.z0.clone(), Vec::new());
    jumps.extend(g.jumps.iter().map(|&(t, i)| (t, off + i)));
    exo.extend(off..off + n);
    sig
}

/// The diagram for one mode. Copies that provably carry the same signal (a
/// model equal to its plant, fed the same input in every mode) are one block,
/// so model-minus-plant terms cancel exactly and their states are not doubled.
fn diagram(design: &Design, mode: Mode) -> Result<(Diagram, Wires, Vec<(f64, usize)>, Vec<usize>)> {
    let sc = &design.scenario;
    let ss = |g: &crate::tf::Tf, field: &str| {
        g.to_ss()
            .map(|s| s.balanced())
            .map_err(|e| e.in_field(field))
    };
    let zeros = |g: &Ss| DVector::zeros(g.order());
    let mut d = Diagram::new();
    let mut jumps = Vec::new();
    let mut exo = Vec::new();
    let r1 = generator_block(&mut d, &design.r1.generator(), &mut jumps, &mut exo);
    let r2 = if design.r2 == design.r1 {
        r1
    } else {
        generator_block(&mut d, &design.r2.generator(), &mut jumps, &mut exo)
    };
    let u1 = d.sum(vec![(1.0, r1)]);
    let sev = sc.severity;
    let actuator = if mode.faulted && sc.fault_mode == FaultMode::ActuatorLoss {
        1.0 - sev
    } else {
        1.0
    };
    let output = if mode.faulted && sc.fault_mode == FaultMode::OutputLoss {
        1.0 - sev
    } else {
        1.0
    };

    let p1 = ss(&design.plant_g1, "plant_g1")?;
    let (shadow, _) = d.block(p1.clone(), zeros(&p1), vec![(1.0, u1)]);
    let actual = if sc.fault_mode == FaultMode::ActuatorLoss && sev != 0.0 {
        d.block(p1.clone(), zeros(&p1), vec![(actuator, u1)]).0
    } else {
        shadow
    };
    let g1m = if design.mismatch_g1() {
        let m1 = ss(&design.g1, "g1")?;
        d.block(m1.clone(), zeros(&m1), vec![(1.0, u1)]).0
    } else {
        shadow
    };
    let u2 = d.pending();
    let p2 = ss(&design.plant_g2, "plant_g2")?;
    let (g2p, _) = d.block(p2.clone(), zeros(&p2), vec![(1.0, u2)]);
    let g2m = if design.mismatch_g2() {
        let m2 = ss(&design.g2, "g2")?;
        d.block(m2.clone(), zeros(&m2), vec![(1.0, u2)]).0
    } else {
        g2p
    };
    let y = d.sum(vec![(output, actual), (1.0, g2p)]);
    // eq. (1) with Theorem 3.1's F1, F2: d̂ = (1+Q)(G1 u1 + G2 u2 - y)
    let e = d.sum(vec![(1.0, g1m), (1.0, g2m), (-1.0, y)]);
    let d_hat = if design.q_est.is_zero() {
        e
    } else {
        let qs = ss(&design.q_est, "Q")?;
        let (qe, _) = d.block(qs.clone(), zeros(&qs), vec![(1.0, e)]);
        d.sum(vec![(1.0, e), (1.0, qe)])
    };
    // eq. (35): u2 = r2 + (q/G2) d̂, switched off in the uncompensated runs
    let gate = if mode.compensate { 1.0 } else { 0.0 };
    let ks = ss(&design.compensator, "q")?;
    let (k, _) = d.block(ks.clone(), zeros(&ks), vec![(gate, d_hat)]);
    d.define(u2, vec![(1.0, r2), (gate, k)]);
    let lost = d.sum(vec![(1.0, shadow), (-output, actual)]);
    let wires = Wires {
        r1,
        r2,
        u1,
        u2,
        y,
        d_hat,
        g1u1: g1m,
        g2u2: g2p,
        lost,
    };
    jumps.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((d, wires, jumps, exo))
}

impl System {
    pub fn new(design: &Design) -> Result<System> {
        let mut modes = Vec::with_capacity(4);
        let mut wires = None;
        let mut jumps = Vec::new();
        let mut exo = Vec::new();
        // An ill-posed loop runs through q's and the plants' direct feedthroughs.
        let field = if design.mismatch_g2() {
            "plant_g2"
        } else {
            "q"
        };
        for i in 0..4 {
            let mode = Mode {
                faulted: i >= 2,
                compensate: i % 2 == 1,
            };
            let (d, w, j, x) = diagram(design, mode)?;
            modes.push(d.compile().map_err(|e| e.in_field(field))?);
            wires = Some(w);
            jumps = j;
            exo = x;
        }
        let wires = wires.expect("four modes were built");
        Ok(System {
            modes,
            wires,
            jumps,
            exo,
        })
    }

    pub fn states(&self) -> usize {
        self.modes[0].m.nrows()
    }

    pub fn lti(&self, mode: Mode) -> &Lti {
        &self.modes[mode.index()]
    }

    /// Eigenvalues of the loop (reference generators left out) in a mode;
    /// `None` when the capped eigenvalue iteration gave up.
    pub fn loop_poles(&self, mode: Mode) -> Option<Vec<C64>> {
        let m = &self.lti(mode).m;
        let keep: Vec<usize> = (0..m.nrows()).filter(|i| !self.exo.contains(i)).collect();
        if keep.is_empty() {
            return Some(Vec::new());
        }
        let sub = DMatrix::from_fn(keep.len(), keep.len(), |i, j| m[(keep[i], keep[j])]);
        let mut p = crate::roots::eigenvalues(sub)?;
        crate::poly::sort_roots(&mut p);
        Some(p)
    }
}

/// The live simulator under the batch run: advance to any time, change the
/// mode (inject the fault) now, read any signal.
#[derive(Clone, Debug)]
pub struct Stepper<'a> {
    sys: &'a System,
    mode: Mode,
    z: DVector<f64>,
    t: f64,
    next_jump: usize,
}

/// A time step carried exactly: e^{M τ}.
fn expm(m: &DMatrix<f64>, tau: f64) -> DMatrix<f64> {
    if m.nrows() == 0 {
        return m.clone();
    }
    (m * tau).exp()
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
    /// The value of a signal now.
    pub fn value(&self, sig: Sig) -> f64 {
        self.sys
            .lti(self.mode)
            .s
            .row(sig.0)
            .dot(&self.z.transpose())
    }

    /// Carries the state to time `t` (not before now), stepping each reference
    /// step at its own time.
    pub fn advance_to(&mut self, t: f64) {
        while let Some(&(tj, idx)) = self.sys.jumps.get(self.next_jump) {
            if tj > t {
                break;
            }
            self.propagate(tj);
            self.z[idx] += 1.0;
            self.next_jump += 1;
        }
        self.propagate(t);
    }

    fn propagate(&mut self, t: f64) {
        if t > self.t {
            self.z = expm(&self.sys.lti(self.mode).m, t - self.t) * &self.z;
            self.t = t;
        }
    }

    /// States that are not identically zero from now on: nonzero now, stepped
    /// by a reference, or driven by such a state.
    fn live_states(&self) -> Vec<bool> {
        let m = &self.sys.lti(self.mode).m;
        let n = m.nrows();
        let mut live: Vec<bool> = (0..n).map(|i| self.z[i] != 0.0).collect();
        for &(_, i) in &self.sys.jumps[self.next_jump..] {
            live[i] = true;
        }
        grow(&mut live, |i, j| m[(i, j)] != 0.0, None);
        live
    }

    /// Records `sigs` at the samples `k0..=k1` (t = k dt), leaving the state at
    /// t = k1 dt. With `keep_all` false only the states the signals need are
    /// carried, and the others are left NaN so that later use shows.
    pub(crate) fn record(
        &mut self,
        k0: usize,
        k1: usize,
        dt: f64,
        sigs: &[Sig],
        keep_all: bool,
        out: &mut [&mut Vec<f64>],
    ) {
        debug_assert!(
            sigs.len() <= MAX_SIGS && out.len() == sigs.len(),
            "record takes at most {MAX_SIGS} signals"
        );
        let mut k = k0;
        while k <= k1 {
            let tk = k as f64 * dt;
            // The last sample before the next reference step, and no further than k1.
            let mut kend = k1;
            if let Some(&(tj, _)) = self.sys.jumps.get(self.next_jump) {
                if tj <= tk {
                    self.advance_to(tj);
                    continue;
                }
                // The step applies from tj on, so a sample exactly at tj comes after it.
                let b = last_sample_at_or_before(tj, dt);
                let b = if b as f64 * dt >= tj {
                    b.saturating_sub(1)
                } else {
                    b
                };
                kend = kend.min(b.max(k));
            }
            self.advance_to(tk);
            self.run_uniform(k, kend, dt, sigs, keep_all, out);
            k = kend + 1;
        }
    }

    /// Samples k..=kend with one e^{M dt} on the states that matter.
    fn run_uniform(
        &mut self,
        k: usize,
        kend: usize,
        dt: f64,
        sigs: &[Sig],
        keep_all: bool,
        out: &mut [&mut Vec<f64>],
    ) {
        let lti = self.sys.lti(self.mode);
        let live = self.live_states();
        let active: Vec<usize> = if keep_all {
            (0..live.len()).filter(|&i| live[i]).collect()
        } else {
            let mut need: Vec<bool> = vec![false; live.len()];
            for s in sigs {
                for j in 0..live.len() {
                    if live[j] && lti.s[(s.0, j)] != 0.0 {
                        need[j] = true;
                    }
                }
            }
            grow(&mut need, |i, j| lti.m[(i, j)] != 0.0, Some(&live));
            (0..need.len()).filter(|&i| need[i]).collect()
        };
        let na = active.len();
        let sub = DMatrix::from_fn(na, na, |i, j| lti.m[(active[i], active[j])]);
        let e = expm(&sub, dt);
        let o = DMatrix::from_fn(sigs.len(), na, |i, j| lti.s[(sigs[i].0, active[j])]);
        let z0: Vec<f64> = active.iter().map(|&j| self.z[j]).collect();
        let count = kend - k + 1;
        // Rounding grows with the number of products applied: every ANCHOR samples
        // the state restarts from e^{M·ANCHOR·dt} applied to the previous anchor,
        // so no sample is more than a few hundred products from the exact solution.
        const ANCHOR: usize = 256;
        let mut z = z0;
        if count > ANCHOR {
            let jump = expm(&sub, ANCHOR as f64 * dt);
            let mut anchor = DVector::from_column_slice(&z);
            let mut done = 0;
            while count - done > ANCHOR {
                step_many(&e, &o, anchor.as_slice(), ANCHOR, out);
                anchor = &jump * &anchor;
                done += ANCHOR;
            }
            z = step_many(&e, &o, anchor.as_slice(), count - done, out);
        } else {
            z = step_many(&e, &o, &z, count, out);
        }
        for (i, &j) in active.iter().enumerate() {
            self.z[j] = z[i];
        }
        if !keep_all {
            for j in 0..live.len() {
                if live[j] && !active.contains(&j) {
                    self.z[j] = f64::NAN;
                }
            }
        }
        self.t = kend as f64 * dt;
    }
}

/// Most signals one record call may ask for: the output map is a fixed 8-row block.
const MAX_SIGS: usize = 8;

/// `count` samples of `z ← E z`, recording `O z` before each step. Small
/// systems get a kernel of fixed size, which the compiler unrolls and
/// vectorises: that is most of the speed of a re-simulation.
fn step_many(
    e: &DMatrix<f64>,
    o: &DMatrix<f64>,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    // Two output widths (2 and 8) keep the number of compiled kernels, and the wasm, small.
    macro_rules! fixed {
        ($p:literal; $($n:literal)*) => {
            match z0.len() {
                $($n => step_fixed::<$n, $p>(e, o, z0, count, out),)*
                _ => step_dyn(e, o, z0, count, out),
            }
        };
    }
    if o.nrows() <= 2 {
        fixed!(2; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    } else {
        fixed!(8; 0 1 2 3 4 5 6 7 8 9 10 11 12)
    }
}

/// Copies interleaved samples out to one vector per signal.
fn deinterleave<const P: usize>(buf: &[[f64; P]], out: &mut [&mut Vec<f64>]) {
    for (o, v) in out.iter_mut().enumerate() {
        v.extend(buf.iter().map(|row| row[o]));
    }
}

fn step_fixed<const N: usize, const P: usize>(
    e: &DMatrix<f64>,
    o: &DMatrix<f64>,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    // Column-major copies: each product is a sum of columns scaled by the state.
    let mut cols = [[0.0f64; N]; N];
    let mut ocols = [[0.0f64; P]; N];
    for j in 0..N {
        for i in 0..N {
            cols[j][i] = e[(i, j)];
        }
        for i in 0..o.nrows() {
            ocols[j][i] = o[(i, j)];
        }
    }
    let mut z = [0.0f64; N];
    z.copy_from_slice(z0);
    // Samples go through a small interleaved buffer, so memory stays flat for long runs.
    const CHUNK: usize = 2048;
    let mut buf: Vec<[f64; P]> = Vec::with_capacity(CHUNK.min(count));
    for step in 0..count {
        let mut y = [0.0f64; P];
        for j in 0..N {
            for i in 0..P {
                y[i] += ocols[j][i] * z[j];
            }
        }
        buf.push(y);
        if buf.len() == CHUNK {
            deinterleave(&buf, out);
            buf.clear();
        }
        if step + 1 < count {
            let mut next = [0.0f64; N];
            for j in 0..N {
                let zj = z[j];
                for i in 0..N {
                    next[i] += cols[j][i] * zj;
                }
            }
            z = next;
        }
    }
    deinterleave(&buf, out);
    z.to_vec()
}

fn step_dyn(
    e: &DMatrix<f64>,
    o: &DMatrix<f64>,
    z0: &[f64],
    count: usize,
    out: &mut [&mut Vec<f64>],
) -> Vec<f64> {
    let mut z = DVector::from_column_slice(z0);
    for step in 0..count {
        let y = o * &z;
        for (i, v) in out.iter_mut().enumerate() {
            v.push(y[i]);
        }
        if step + 1 < count {
            z = e * &z;
        }
    }
    z.as_slice().to_vec()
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

/// Every trace of the playground, sampled at t = k dt.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Traces {
    pub t: Vec<f64>,
    pub r1: Vec<f64>,
    pub r2: Vec<f64>,
    pub u1: Vec<f64>,
    pub u2: Vec<f64>,
    pub y: Vec<f64>,
    pub y_nominal: Vec<f64>,
    pub y_uncompensated: Vec<f64>,
    pub d_hat: Vec<f64>,
    pub g1u1: Vec<f64>,
    pub g2u2: Vec<f64>,
    /// What the fault removes from y (run with the fault at t_f).
    pub lost: Vec<f64>,
    /// d̂ with the plant normal throughout (the paper's Figure 2).
    pub d_hat_normal: Vec<f64>,
    /// d̂ with the plant broken from t = 0 (the paper's Figure 3).
    pub d_hat_broken: Vec<f64>,
}

/// The CSV columns of `ftc simulate`, in order.
pub const CSV_COLUMNS: [&str; 11] = [
    "t",
    "r1",
    "r2",
    "u1",
    "u2",
    "y",
    "y_nominal",
    "y_uncompensated",
    "d_hat",
    "g1u1",
    "g2u2",
];

impl Traces {
    /// The traces the run with the fault fills, in the order of [`Wires::fault_run`].
    fn fault_run(&mut self) -> [&mut Vec<f64>; 8] {
        [
            &mut self.r1,
            &mut self.r2,
            &mut self.y,
            &mut self.d_hat,
            &mut self.g1u1,
            &mut self.g2u2,
            &mut self.u2,
            &mut self.lost,
        ]
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        Some(match name {
            "t" => &self.t,
            "r1" => &self.r1,
            "r2" => &self.r2,
            "u1" => &self.u1,
            "u2" => &self.u2,
            "y" => &self.y,
            "y_nominal" => &self.y_nominal,
            "y_uncompensated" => &self.y_uncompensated,
            "d_hat" => &self.d_hat,
            "g1u1" => &self.g1u1,
            "g2u2" => &self.g2u2,
            "lost" => &self.lost,
            "d_hat_normal" => &self.d_hat_normal,
            "d_hat_broken" => &self.d_hat_broken,
            _ => return None,
        })
    }

    /// CSV with the header [`CSV_COLUMNS`]; every value in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let cols: Vec<&[f64]> = CSV_COLUMNS
            .iter()
            .map(|c| self.column(c).unwrap_or(&[]))
            .collect();
        let mut s = String::with_capacity(self.t.len() * 200);
        s.push_str(&CSV_COLUMNS.join(","));
        s.push('\n');
        for k in 0..self.t.len() {
            for (i, c) in cols.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                s.push_str(&format!("{:?}", c[k]));
            }
            s.push('\n');
        }
        s
    }
}

/// Numbers that summarise the recovery after the fault.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Metrics {
    pub max_error_compensated: f64,
    pub rms_error_compensated: f64,
    pub max_error_uncompensated: f64,
    pub rms_error_uncompensated: f64,
    /// A·s·|q(jω)(1+Q(jω)) − 1|·|G1(jω)| for r1 = A sin(ωt+φ) with model = plant
    /// (with Q = 0 and s = 1 the paper's (q − 1)G1r1); `None` otherwise.
    pub predicted_error_amplitude: Option<f64>,
    /// Amplitude at ω of y − y_nominal, fitted over the last period of r1.
    pub measured_error_amplitude: Option<f64>,
    /// max |d̂ − lost output| after the fault.
    pub max_estimate_error: f64,
    pub peak_u2: f64,
    pub peak_u2_time: f64,
    /// u2 just after the fault, u2(t_f+): the right limit, where q/G2's direct gain
    /// makes it jump; no sample shows it. `None` when the fault is at the horizon's end.
    pub u2_after_fault: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct LoopPoles {
    pub healthy: Vec<[f64; 2]>,
    pub faulted: Vec<[f64; 2]>,
}

/// A finished simulation.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    pub traces: Traces,
    pub metrics: Metrics,
    /// Design warnings plus what the simulation found (an unstable loop).
    pub warnings: Vec<Warning>,
    pub loop_poles: LoopPoles,
    /// Index of the last sample at or before the fault time.
    pub fault_index: usize,
    pub states: usize,
}

/// Index of the last grid point k dt ≤ t.
pub fn last_sample_at_or_before(t: f64, dt: f64) -> usize {
    let mut k = (t / dt).floor().max(0.0) as usize;
    while k > 0 && k as f64 * dt > t {
        k -= 1;
    }
    while ((k + 1) as f64) * dt <= t {
        k += 1;
    }
    k
}

/// The three runs of a scenario (fault compensated, nominal, fault
/// uncompensated) plus the plant broken throughout, with every trace.
pub fn simulate(design: &Design) -> Result<Outcome> {
    let sys = System::new(design)?;
    simulate_with(design, &sys)
}

pub fn simulate_with(design: &Design, sys: &System) -> Result<Outcome> {
    let sc = &design.scenario;
    if let Some(e) = sc.check_numbers().into_iter().next() {
        return Err(e);
    }
    let n = sc.samples();
    let dt = sc.dt;
    let tf = sc.fault_time;
    let kf = last_sample_at_or_before(tf, dt).min(n - 1);
    let w = sys.wires;

    // Nominal run up to the fault: the fault run shares it, and so does the
    // uncompensated run when d̂ is identically zero before the fault.
    let mut tr = Traces::default();
    for v in tr.fault_run() {
        v.reserve_exact(n);
    }
    let mut nominal = Stepper::new(sys, Mode::HEALTHY);
    nominal.record(0, kf, dt, &w.fault_run(), true, &mut tr.fault_run());
    nominal.advance_to(tf.max(nominal.time()));
    let at_fault = nominal.clone();
    let u2_after_fault = {
        let mut right = at_fault.clone();
        right.set_mode(Mode::FAULTED);
        (tf < sc.t_end).then(|| right.value(w.u2))
    };
    let (k0, k1) = (kf + 1, n - 1);
    let has_suffix = k0 <= k1;
    let with_prefix = |v: &Vec<f64>| {
        let mut c = Vec::with_capacity(n);
        c.extend_from_slice(v);
        c
    };
    tr.y_nominal = with_prefix(&tr.y);
    tr.d_hat_normal = with_prefix(&tr.d_hat);
    let shared = !design.mismatch_g1() && !design.mismatch_g2();
    let mut u_run = if shared {
        tr.y_uncompensated = with_prefix(&tr.y);
        at_fault.clone()
    } else {
        let mut u = Stepper::new(sys, Mode::HEALTHY_UNCOMPENSATED);
        u.record(0, kf, dt, &[w.y], true, &mut [&mut tr.y_uncompensated]);
        u.advance_to(tf.max(u.time()));
        u
    };
    if has_suffix {
        nominal.record(
            k0,
            k1,
            dt,
            &[w.y, w.d_hat],
            false,
            &mut [&mut tr.y_nominal, &mut tr.d_hat_normal],
        );
        let mut faulty = at_fault;
        faulty.set_mode(Mode::FAULTED);
        faulty.record(k0, k1, dt, &w.fault_run(), false, &mut tr.fault_run());
        u_run.set_mode(Mode::FAULTED_UNCOMPENSATED);
        u_run.record(k0, k1, dt, &[w.y], false, &mut [&mut tr.y_uncompensated]);
    }
    let mut broken = Stepper::new(sys, Mode::FAULTED);
    broken.record(0, n - 1, dt, &[w.d_hat], false, &mut [&mut tr.d_hat_broken]);
    tr.t = (0..n).map(|k| k as f64 * dt).collect();
    tr.u1 = tr.r1.clone();
    let traces = tr;
    if traces.y.iter().chain(&traces.u2).any(|v| !v.is_finite()) {
        return Err(Error::new(
            ErrorKind::Math,
            "the simulation overflowed: some signal grows beyond double precision (an unstable block or loop); \
             shorten the horizon or fix the unstable part",
        )
        .in_field("t_end"));
    }
    let metrics = metrics(design, &traces, kf, u2_after_fault);
    let mut warnings = design.warnings.clone();
    let mut poles = |mode: Mode, name: &str| {
        sys.loop_poles(mode).unwrap_or_else(|| {
            warnings.push(Warning {
                field: String::new(),
                message: format!("the loop's poles {name} the fault could not be computed (the eigenvalue iteration did not converge); the traces are unaffected"),
            });
            Vec::new()
        })
    };
    let healthy_poles = poles(Mode::HEALTHY, "before");
    let faulted_poles = poles(Mode::FAULTED, "after");
    if design.mismatch_g1() || design.mismatch_g2() {
        for (name, poles) in [("before", &healthy_poles), ("after", &faulted_poles)] {
            let bad: Vec<C64> = poles.iter().copied().filter(|p| p.re >= 0.0).collect();
            if !bad.is_empty() {
                warnings.push(Warning {
                    field: if design.mismatch_g2() { "plant_g2" } else { "plant_g1" }.into(),
                    message: format!(
                        "with the real plant differing from the model, the u2–d̂ loop (loop gain q(1+Q)(1 − G2real/G2model)) \
                         is unstable {name} the fault: poles at {}",
                        crate::design::list(&bad)
                    ),
                });
            }
        }
    }
    Ok(Outcome {
        traces,
        metrics,
        warnings,
        loop_poles: LoopPoles {
            healthy: crate::design::roots_json(&healthy_poles),
            faulted: crate::design::roots_json(&faulted_poles),
        },
        fault_index: kf,
        states: sys.states(),
    })
}

fn metrics(design: &Design, tr: &Traces, kf: usize, u2_after_fault: Option<f64>) -> Metrics {
    let n = tr.t.len();
    let after = kf + 1..n;
    let stats = |a: &[f64], b: &[f64]| {
        let mut max = 0.0f64;
        let mut sq = 0.0;
        for k in after.clone() {
            let e = a[k] - b[k];
            max = max.max(e.abs());
            sq += e * e;
        }
        let cnt = after.len().max(1) as f64;
        (max, (sq / cnt).sqrt())
    };
    let (max_c, rms_c) = stats(&tr.y, &tr.y_nominal);
    let (max_u, rms_u) = stats(&tr.y_uncompensated, &tr.y_nominal);
    let (max_est, _) = stats(&tr.d_hat, &tr.lost);
    let (mut peak, mut peak_t) = (0.0f64, 0.0);
    for (k, v) in tr.u2.iter().enumerate() {
        if v.abs() > peak {
            peak = v.abs();
            peak_t = tr.t[k];
        }
    }
    let sc = &design.scenario;
    let sinus = design.r1.sinusoid();
    let predicted = match sinus {
        Some((a, w)) if !design.mismatch_g1() && !design.mismatch_g2() => {
            let q = design.q.freq_response(w);
            let qq = design.q_est.freq_response(w);
            let g1 = design.g1.freq_response(w);
            Some(a * sc.severity * (q * (C64::new(1.0, 0.0) + qq) - 1.0).norm() * g1.norm())
        }
        _ => None,
    };
    let measured = sinus.and_then(|(_, w)| {
        let period = 2.0 * std::f64::consts::PI / w;
        let t_end = tr.t[n - 1];
        let start = t_end - period;
        if start <= sc.fault_time || start < 0.0 {
            return None;
        }
        let ks: Vec<usize> = (0..n).filter(|&k| tr.t[k] >= start).collect();
        let err: Vec<f64> = ks.iter().map(|&k| tr.y[k] - tr.y_nominal[k]).collect();
        let ts: Vec<f64> = ks.iter().map(|&k| tr.t[k]).collect();
        fit_amplitude(&ts, &err, w)
    });
    Metrics {
        max_error_compensated: max_c,
        rms_error_compensated: rms_c,
        max_error_uncompensated: max_u,
        rms_error_uncompensated: rms_u,
        predicted_error_amplitude: predicted,
        measured_error_amplitude: measured,
        max_estimate_error: max_est,
        peak_u2: peak,
        peak_u2_time: peak_t,
        u2_after_fault,
    }
}

/// Least-squares a sin ωt + b cos ωt + c through the samples; returns √(a²+b²).
pub fn fit_amplitude(t: &[f64], v: &[f64], w: f64) -> Option<f64> {
    if t.len() < 4 {
        return None;
    }
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    // On a uniform grid sin and cos advance by one rotation per sample; the
    // rounding this accumulates over a period is far below what the fit resolves.
    let h = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
    let uniform = t
        .windows(2)
        .all(|p| ((p[1] - p[0]) - h).abs() <= 1e-9 * h.abs().max(1e-300));
    let (rs, rc) = (w * h).sin_cos();
    let (mut sn, mut cs) = (w * t[0]).sin_cos();
    for (k, (&ti, &vi)) in t.iter().zip(v).enumerate() {
        if !uniform || k % 256 == 0 {
            (sn, cs) = (w * ti).sin_cos();
        }
        let row = nalgebra::Vector3::new(sn, cs, 1.0);
        ata += row * row.transpose();
        atb += row * vi;
        (sn, cs) = (sn * rc + cs * rs, cs * rc - sn * rs);
    }
    let x = ata.lu().solve(&atb)?;
    Some((x[0] * x[0] + x[1] * x[1]).sqrt())
}
