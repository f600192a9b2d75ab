//! Exact simulation of the loop of FIGURE1.md.
//!
//! Plant, model copies, estimator, compensator and reference generators form
//! one autonomous linear system `z' = M z` per mode (healthy or faulted,
//! compensation on or off). Between events the state is carried by the matrix
//! exponential `e^{M dt}`, so every sample is the continuous-time solution up
//! to rounding; the fault time and the references' step times are events taken
//! exactly, wherever they fall between samples. The fault acts for t > t_f:
//! the sample at t_f shows the left limit.

//!
//! Code map: `mod.rs` builds the loop per mode ([`System`]); `stepper.rs`
//! carries a state through time and events; `kernel.rs` holds the fixed-size
//! stepping loops; `choice.rs` decides which runs a scenario takes (linear or
//! hybrid, and whether a coarser preview may stand in); `run.rs` is the one
//! place where the four runs share work;
//! `traces.rs` and `metrics.rs` are what comes out.

mod choice;
mod grid;
mod hybrid;
mod kernel;
mod live;
pub mod metrics;
mod noise_response;
mod run;
mod stepper;
mod supremum;
mod traces;

pub use live::{Live, MAX_LIVE_SAMPLES};
pub use metrics::{fit_amplitude, Metrics};
pub use choice::simulate_preview;
pub use grid::last_sample_at_or_before;
pub use run::{warns_of_sampled_maxima, simulate, simulate_planned, simulate_with, LoopPoles, Outcome, Plan, signal_bits};
pub use stepper::Stepper;
pub use traces::{Traces, ALL_COLUMNS, CSV_COLUMNS};

use crate::design::Design;
use crate::error::Result;
use crate::poly::C64;
use crate::scenario::{EstimatorInput, FaultMode};
use crate::ss::{Diagram, Lti, Sig, Ss};
use nalgebra::{DMatrix, DVector};

/// Row `i` of `s` times `z`, summed in order: no temporary (a signal's value
/// is read at every sample of a hybrid run).
#[inline]
pub(crate) fn row_dot(s: &DMatrix<f64>, i: usize, z: &DVector<f64>) -> f64 {
    let mut acc = 0.0;
    for (j, zj) in z.iter().enumerate() {
        acc += s[(i, j)] * zj;
    }
    acc
}

/// Row `i` of `s` times `m z`: a signal's rate of change, with no temporary.
#[inline]
pub(crate) fn row_dot_mz(s: &DMatrix<f64>, i: usize, m: &DMatrix<f64>, z: &DVector<f64>) -> f64 {
    let mut acc = 0.0;
    for j in 0..m.nrows() {
        let sj = s[(i, j)];
        if sj != 0.0 {
            acc += sj * row_dot(m, j, z);
        }
    }
    acc
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mode {
    pub faulted: bool,
    pub compensate: bool,
    /// With `compensate` off: the compensator q/G2 runs on d̂ but its output is
    /// not added to u2 (compensation on detection, before the declaration);
    /// without it the compensator is at rest (the uncompensated runs).
    pub standby: bool,
    /// The actuator of plant 2 (`u2_limit`): 0 linear, +1 held at +U, −1 at −U.
    pub sat: i8,
}

/// Linear modes per actuator state: faulted or not × off, on, standby.
const PER_SAT: usize = 6;

impl Mode {
    fn index(self) -> usize {
        let slot = match (self.compensate, self.standby) {
            (false, false) => 0,
            (true, _) => 1,
            (false, true) => 2,
        };
        let sat = match self.sat {
            0 => 0,
            s if s > 0 => 1,
            _ => 2,
        };
        sat * PER_SAT + self.faulted as usize * 3 + slot
    }
    fn from_index(i: usize) -> Mode {
        let slot = i % 3;
        Mode {
            faulted: (i % PER_SAT) / 3 == 1,
            compensate: slot == 1,
            standby: slot == 2,
            sat: [0, 1, -1][i / PER_SAT],
        }
    }
    pub const HEALTHY: Mode = Mode {
        faulted: false,
        compensate: true,
        standby: false,
        sat: 0,
    };
    pub const FAULTED: Mode = Mode {
        faulted: true,
        compensate: true,
        standby: false,
        sat: 0,
    };
    /// The uncompensated runs: F̂ = 0.
    pub const HEALTHY_UNCOMPENSATED: Mode = Mode {
        faulted: false,
        compensate: false,
        standby: false,
        sat: 0,
    };
    pub const FAULTED_UNCOMPENSATED: Mode = Mode {
        faulted: true,
        compensate: false,
        standby: false,
        sat: 0,
    };
    /// Compensation on detection, before the declaration: q/G2 runs, unused.
    pub const HEALTHY_STANDBY: Mode = Mode {
        faulted: false,
        compensate: false,
        standby: true,
        sat: 0,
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
    /// The u2 plant 2 receives: clamp(u2, −U, U) with a limit, else u2.
    pub u2_applied: Sig,
    /// The measurement noise added to y before the estimator, with noise.
    pub noise: Option<Sig>,
}

impl Wires {
    /// The signals of the run with the fault, in the order of [`Traces::fault_run`].
    pub(super) fn fault_run(&self) -> [Sig; 8] {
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
    /// (time, state index, amount): reference steps within the horizon, sorted.
    jumps: Vec<(f64, usize, f64)>,
    /// States of the reference generators, which are not part of the loop's dynamics.
    exo: Vec<usize>,
    /// What the fault does to the state at its instant (stuck, bias, drift).
    on_fault: Vec<(usize, FaultAction)>,
    /// Saturated modes whose loop is ill-posed (their slots hold a linear mode).
    ill_posed: Vec<usize>,
    /// The fastest ω of any mode's eigenvalues, found when a run first needs it.
    fastest_turn: std::sync::OnceLock<f64>,
    /// Each mode's M balanced (`supremum`), when a search first needs it.
    balanced: Vec<std::sync::OnceLock<supremum::Balanced>>,
    /// The kernels of the runs with an input, kept for the next run of the
    /// same system (a Monte Carlo point changes only the noise).
    kernels: kernel::Cache,
    /// e^{M dt} and e^{M·ANCHOR·dt} on a set of carried states, by (mode,
    /// states, dt's bits): the fault run's prefix and the nominal run's
    /// suffix step the same states of the same mode.
    steps: kernel::Cache<(usize, Vec<usize>, u64), stepper::StepMatrices>,
}

/// A state set when the fault begins.
#[derive(Clone, Copy, Debug)]
pub enum FaultAction {
    /// To a number (a bias's offset, a drift's slope; a drift's ramp to 0).
    Set(f64),
    /// To a signal's value at the instant (a stuck output holds plant 1's).
    Hold(Sig),
}

fn generator_block(
    d: &mut Diagram,
    g: &crate::signal::Generator,
    jumps: &mut Vec<(f64, usize, f64)>,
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
    jumps.extend(g.jumps.iter().map(|&(t, i, k)| (t, off + i, k)));
    exo.extend(off..off + n);
    sig
}

/// The diagram for one mode. Copies that provably carry the same signal (a
/// model equal to its plant, fed the same input in every mode) are one block,
/// so model-minus-plant terms cancel exactly and their states are not doubled.
type Compiled = (
    Diagram,
    Wires,
    Vec<(f64, usize, f64)>,
    Vec<usize>,
    Vec<(usize, FaultAction)>,
);

/// A block of `n` states with no input: z' = a z, output c z, starting at 0.
fn free_block(d: &mut Diagram, a: DMatrix<f64>, c: DVector<f64>) -> (Sig, usize) {
    let n = a.nrows();
    let ss = Ss {
        a,
        b: DVector::zeros(n),
        c,
        d: 0.0,
    };
    d.block(ss, DVector::zeros(n), Vec::new())
}

/// The loop of FIGURE1.md for one mode, wire by wire: long because it is the figure written out, one connection a line.
fn diagram(design: &Design, mode: Mode) -> Result<Compiled> {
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
    // With a limit, plant 2 receives ±U (a constant state, 1 throughout) while
    // saturated; the estimator's copy of G2 reads the applied or the commanded u2.
    let applied = match (sc.u2_limit, mode.sat) {
        (Some(lim), s) if s != 0 => {
            let ss1 = Ss {
                a: DMatrix::zeros(1, 1),
                b: DVector::zeros(1),
                c: DVector::from_element(1, 1.0),
                d: 0.0,
            };
            let (one, off) = d.block(ss1, DVector::from_element(1, 1.0), Vec::new());
            exo.push(off);
            d.sum(vec![(s as f64 * lim, one)])
        }
        (Some(_), _) => {
            // The same state layout in every mode: the constant state exists, unused.
            let ss1 = Ss {
                a: DMatrix::zeros(1, 1),
                b: DVector::zeros(1),
                c: DVector::from_element(1, 1.0),
                d: 0.0,
            };
            let (_, off) = d.block(ss1, DVector::from_element(1, 1.0), Vec::new());
            exo.push(off);
            d.sum(vec![(1.0, u2)])
        }
        (None, _) => u2,
    };
    let commanded = sc.u2_limit.is_some() && sc.estimator_input == EstimatorInput::Commanded;
    let estimator_u2 = if commanded { u2 } else { applied };
    let p2 = ss(&design.plant_g2, "plant_g2")?;
    let (g2p, _) = d.block(p2.clone(), zeros(&p2), vec![(1.0, applied)]);
    let g2m = if design.mismatch_g2() || commanded {
        let m2 = ss(&design.g2, "g2")?;
        d.block(m2.clone(), zeros(&m2), vec![(1.0, estimator_u2)]).0
    } else {
        g2p
    };
    // Stuck, bias and drift: a state that holds plant 1's output, or an offset
    // generator, set by the fault's actions at its instant (System::on_fault).
    let mut on_fault = Vec::new();
    let arriving = match sc.fault_mode {
        FaultMode::Stuck => {
            let (h, off) = free_block(&mut d, DMatrix::zeros(1, 1), DVector::from_element(1, 1.0));
            on_fault.push((off, FaultAction::Hold(actual)));
            exo.push(off);
            mode.faulted.then(|| vec![(1.0, h)])
        }
        FaultMode::Bias => {
            let (o, off) = free_block(&mut d, DMatrix::zeros(1, 1), DVector::from_element(1, 1.0));
            on_fault.push((off, FaultAction::Set(sc.fault_value)));
            exo.push(off);
            mode.faulted.then(|| vec![(1.0, actual), (1.0, o)])
        }
        FaultMode::Drift => {
            // (slope, ramp): ramp' = slope, both set at the fault: V and 0.
            let a = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 0.0]);
            let (o, off) = free_block(&mut d, a, DVector::from_column_slice(&[0.0, 1.0]));
            on_fault.push((off, FaultAction::Set(sc.fault_value)));
            on_fault.push((off + 1, FaultAction::Set(0.0)));
            exo.extend([off, off + 1]);
            mode.faulted.then(|| vec![(1.0, actual), (1.0, o)])
        }
        FaultMode::OutputLoss | FaultMode::ActuatorLoss => None,
    };
    let (y, lost) = match arriving {
        Some(terms) => {
            let mut y = terms.clone();
            y.push((1.0, g2p));
            let mut lost: Vec<(f64, Sig)> = terms.into_iter().map(|(k, s)| (-k, s)).collect();
            lost.push((1.0, shadow));
            (d.sum(y), Some(lost))
        }
        None => (d.sum(vec![(output, actual), (1.0, g2p)]), None),
    };
    // eq. (1) with Theorem 3.1's F1, F2: d̂ = (1+Q)(G1 u1 + G2 u2 - y)
    // Measurement noise: a state held between samples, set at each noise step
    // by the run (hybrid::run); the estimator reads y plus it.
    let noise = (sc.noise_rms > 0.0).then(|| {
        let (n, off) = free_block(&mut d, DMatrix::zeros(1, 1), DVector::from_element(1, 1.0));
        exo.push(off);
        n
    });
    let mut e_terms = vec![(1.0, g1m), (1.0, g2m), (-1.0, y)];
    e_terms.extend(noise.map(|n| (-1.0, n)));
    let e = d.sum(e_terms);
    let d_hat = if design.q_est.is_zero() {
        e
    } else {
        let qs = ss(&design.q_est, "Q")?;
        let (qe, _) = d.block(qs.clone(), zeros(&qs), vec![(1.0, e)]);
        d.sum(vec![(1.0, e), (1.0, qe)])
    };
    // eq. (35): u2 = r2 + (q/G2) d̂, switched off in the uncompensated runs
    // (the compensator at rest) and before a declaration (running, unused).
    let gate = if mode.compensate { 1.0 } else { 0.0 };
    let feed = if mode.compensate || mode.standby {
        1.0
    } else {
        0.0
    };
    let ks = ss(&design.compensator, "q")?;
    let (k, _) = d.block(ks.clone(), zeros(&ks), vec![(feed, d_hat)]);
    d.define(u2, vec![(1.0, r2), (gate, k)]);
    let lost = d.sum(lost.unwrap_or_else(|| vec![(1.0, shadow), (-output, actual)]));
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
        u2_applied: applied,
        noise,
    };
    // A step after the horizon never acts: dropped here, at no cost per sample.
    jumps.retain(|j| j.0 <= sc.t_end);
    crate::sort::sort_by(&mut jumps, |a, b| a.0.total_cmp(&b.0));
    Ok((d, wires, jumps, exo, on_fault))
}

impl System {
    pub fn new(design: &Design) -> Result<System> {
        let mut modes = Vec::with_capacity(4);
        let mut wires = None;
        let mut jumps = Vec::new();
        let mut exo = Vec::new();
        let mut on_fault = Vec::new();
        let mut ill_posed = Vec::new();
        // An ill-posed loop runs through q's and the plants' direct feedthroughs.
        let field = if design.mismatch_g2() {
            "plant_g2"
        } else {
            "q"
        };
        let count = if design.scenario.u2_limit.is_some() {
            3 * PER_SAT
        } else {
            PER_SAT
        };
        for i in 0..count {
            let mode = Mode::from_index(i);
            let (d, w, j, x, f) = diagram(design, mode)?;
            match d.compile() {
                Ok(lti) => modes.push(lti),
                // A saturated mode may be ill-posed alone (the estimator reading
                // the commanded u2 through biproper blocks): an error only if a
                // run enters it; its slot holds the linear mode, never stepped.
                Err(_) if mode.sat != 0 => {
                    ill_posed.push(i);
                    modes.push(modes[i % PER_SAT].clone());
                }
                Err(e) => return Err(e.in_field(field)),
            }
            wires = Some(w);
            jumps = j;
            exo = x;
            on_fault = f;
        }
        let wires = wires.expect("the linear modes were built");
        let modes_len = modes.len();
        Ok(System {
            modes,
            wires,
            jumps,
            exo,
            on_fault,
            ill_posed,
            fastest_turn: std::sync::OnceLock::new(),
            balanced: (0..modes_len).map(|_| std::sync::OnceLock::new()).collect(),
            kernels: kernel::Cache::default(),
            steps: kernel::Cache::default(),
        })
    }

    pub(super) fn mode_count(&self) -> usize {
        self.modes.len()
    }

    /// The state that holds the measurement noise, with noise.
    pub(super) fn noise_state(&self) -> Option<usize> {
        let sig = self.wires.noise?;
        let row = self.modes[0].s.row(sig.0);
        (0..row.len()).find(|&j| row[j] != 0.0)
    }

    /// The loop's states (reference generators, holds and the noise left out).
    pub(super) fn loop_states(&self) -> Vec<usize> {
        (0..self.states())
            .filter(|i| !self.exo.contains(i))
            .collect()
    }

    /// Whether a mode's loop has no solution (a saturated mode only).
    pub(super) fn is_ill_posed(&self, mode: Mode) -> bool {
        self.ill_posed.contains(&mode.index())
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
