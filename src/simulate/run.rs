//! The batch run of a scenario: the one place where the four runs (fault
//! compensated, nominal, fault uncompensated, broken throughout) share work.

use super::metrics::{metrics, Metrics};
use super::grid::last_sample_at_or_before;
use super::kernel::LINEAR_NOISE;
use super::stepper::{HeldNoise, Watch};
use super::supremum::{largest_abs, sup_abs, Samples, Trajectory};
use super::{Mode, Stepper, System, Traces};
use crate::design::{Design, Warning};
use crate::error::{Error, ErrorKind, Result};
use crate::poly::C64;
use serde::Serialize;

/// How the warning that maxima read off the samples miss the peaks between
/// them begins: a coarse preview (which shows no metrics) may carry it.
const SAMPLED_MAXIMA: &str = "the sample step";

/// Whether `w` is only that warning about maxima read off the samples.
pub fn warns_of_sampled_maxima(w: &Warning) -> bool {
    w.field == "dt" && w.message.starts_with(SAMPLED_MAXIMA) && w.message.contains("fastest time constant")
}

#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct LoopPoles {
    pub healthy: Vec<[f64; 2]>,
    pub faulted: Vec<[f64; 2]>,
}

/// Which of a scenario's runs to take. The page, `ftc simulate` and
/// `ftc report` take them all ([`Plan::FULL`]); a sweep point takes only
/// those its metrics read (`goal::Quantity::needs`). The runs taken are the
/// same computation either way, so what they produce is the same to the bit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The nominal run after the fault (y_nominal, d̂ of Figure 2).
    pub nominal: bool,
    /// The fault run without compensation.
    pub uncompensated: bool,
    /// Figure 3's run, broken from t = 0.
    pub broken: bool,
    /// With a detector, the fault run under the other compensation policy.
    pub other_policy: bool,
    /// With noise, the fault run again without it (the noise's share).
    pub noise_share: bool,
    /// The loop's poles before and after the fault (and the stiffness warning).
    pub poles: bool,
    /// The derived traces a display or a file shows (u1, u2 applied without a
    /// limit, zero noise), copies of others that no metric reads.
    pub copies: bool,
    /// Which signals of the fault run a linear run records, by bit in the
    /// order of `Traces::fault_run` (r1 r2 y d̂ g1u1 g2u2 u2 lost); y and u2
    /// always, since an overflow shows there first. The states carried are
    /// those of all eight either way.
    pub signals: u8,
}

/// Bits of [`Plan::signals`].
#[allow(dead_code)]
pub mod signal_bits {
    pub const R1: u8 = 1;
    pub const R2: u8 = 2;
    pub const Y: u8 = 4;
    pub const D_HAT: u8 = 8;
    pub const G1U1: u8 = 16;
    pub const G2U2: u8 = 32;
    pub const U2: u8 = 64;
    pub const LOST: u8 = 128;
}

impl Plan {
    pub const FULL: Plan = Plan {
        nominal: true,
        uncompensated: true,
        broken: true,
        other_policy: true,
        noise_share: true,
        poles: true,
        copies: true,
        signals: 0xff,
    };
    /// The fault run alone.
    pub const FAULT_RUN: Plan = Plan {
        nominal: false,
        uncompensated: false,
        broken: false,
        other_policy: false,
        noise_share: false,
        poles: false,
        copies: false,
        signals: signal_bits::Y | signal_bits::U2,
    };
    pub const fn with_signals(self, bits: u8) -> Plan {
        Plan {
            signals: self.signals | bits,
            ..self
        }
    }
    pub const fn with_nominal(self) -> Plan {
        Plan { nominal: true, ..self }
    }
    pub const fn union(self, o: Plan) -> Plan {
        Plan {
            nominal: self.nominal || o.nominal,
            uncompensated: self.uncompensated || o.uncompensated,
            broken: self.broken || o.broken,
            other_policy: self.other_policy || o.other_policy,
            noise_share: self.noise_share || o.noise_share,
            poles: self.poles || o.poles,
            copies: self.copies || o.copies,
            signals: self.signals | o.signals,
        }
    }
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
    /// Intervals (entry, exit) with the actuator at its limit, in the run with the fault.
    pub saturated: Vec<(f64, f64)>,
    /// When the fault happened within the horizon (the fixed time or the trigger's).
    pub fault_time: Option<f64>,
    /// The actuator has a limit.
    pub limited: bool,
    /// The measured y carries noise.
    pub noisy: bool,
    /// The frequency view of the design: empty until [`Outcome::with_frequency`]
    /// adds it (it depends on the blocks, not on the run, so the page computes it
    /// only when the design changes).
    pub bode: crate::freq::Bode,
    /// 1, or k for a preview: the run took every k-th sample of the scenario's
    /// dt (still exact at those times, every event kept). The plots say so.
    pub stride: usize,
    /// The time axis when it is not 0 to the last sample: a live window, whose
    /// times are seconds before now (so its axes stay put while the curves scroll).
    pub span: Option<(f64, f64)>,
}

impl Outcome {
    /// This outcome with the design's frequency view and what the panel reads off it.
    pub fn with_frequency(mut self, design: &Design) -> Outcome {
        let (bode, summary) = crate::freq::bode(design);
        self.bode = bode;
        self.metrics.frequency = Some(summary);
        self
    }

    /// The CSV columns beyond the standard ones this run has: the applied u2
    /// when the actuator has a limit.
    pub fn csv_extra(&self) -> &'static [&'static str] {
        match (self.limited, self.noisy) {
            (true, true) => &["u2_applied", "noise"],
            (true, false) => &["u2_applied"],
            (false, true) => &["noise"],
            (false, false) => &[],
        }
    }
}


/// Records a faulted run over samples k0..=k1, repaired at `repair` if that
/// comes before the last sample: the sample at the repair time still shows the
/// fault (its left limit), as the sample at the fault time shows the plant normal.
#[allow(clippy::too_many_arguments)]
fn faulted_until_repair(
    mut run: Stepper,
    repair: Option<f64>,
    k0: usize,
    k1: usize,
    dt: f64,
    carry: &[crate::ss::Sig],
    sigs: &[crate::ss::Sig],
    out: &mut [&mut Vec<f64>],
) -> Option<Box<Watch>> {
    match repair.filter(|&r| r < k1 as f64 * dt) {
        Some(r) => {
            let kr = last_sample_at_or_before(r, dt).clamp(k0.saturating_sub(1), k1);
            if kr >= k0 {
                run.record(k0, kr, dt, sigs, out);
            }
            run.advance_to(r.max(run.time()));
            run.repair();
            run.record_last_carrying(carry, kr + 1, k1, dt, sigs, out)
        }
        None => run.record_last_carrying(carry, k0, k1, dt, sigs, out),
    }
}

/// The fault run's traces that `bits` (of [`Plan::signals`]) select.
fn fault_outs(tr: &mut Traces, bits: u8) -> Vec<&mut Vec<f64>> {
    tr.fault_run()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| bits & (1 << i) != 0)
        .map(|(_, v)| v)
        .collect()
}

/// The three runs of a scenario (fault compensated, nominal, fault
/// uncompensated) plus the plant broken throughout, with every trace.
pub fn simulate(design: &Design) -> Result<Outcome> {
    let sys = System::new(design)?;
    simulate_with(design, &sys)
}

/// What the runs of a scenario produce, before the checks and metrics.
struct Runs<'s> {
    traces: Traces,
    kf: usize,
    u2_after_fault: Option<f64>,
    /// When the fault happened within the horizon.
    fault_time: Option<f64>,
    /// Intervals with the actuator at its limit (fault run).
    saturated: Vec<(f64, f64)>,
    /// The detector's declarations (fault run), with whether the fault had happened.
    declarations: Vec<(f64, bool)>,
    /// y of the fault run under the other compensation policy (with a detector).
    other: Option<Vec<f64>>,
    /// RMS after the fault of the noise's share of u2 and of y, measured.
    noise_share: Option<(f64, f64)>,
    /// The runs as trajectories in continuous time, for the maxima between
    /// samples; `None` when a run's mode depends on its state or noise drives it.
    continuum: Option<Continuum<'s>>,
}

/// The linear runs from their starts: the healthy loop (from t = 0 and from
/// the fault on: y_nominal), the fault run and the uncompensated run from the
/// fault's right limit, each repaired where the scenario repairs it.
struct Continuum<'s> {
    healthy: Trajectory<'s>,
    fault: Option<Trajectory<'s>>,
    uncompensated: Option<Trajectory<'s>>,
}

/// The linear runs: the fault at a fixed time, the mode known in advance; the
/// four runs share the healthy prefix.
///
/// Long because the four runs share the healthy prefix and its step matrices: the sharing is the point, and split up the prefix's state would be handed around.
fn linear_runs<'s>(design: &Design, sys: &'s System, plan: &Plan) -> Result<Runs<'s>> {
    let sc = &design.scenario;
    let n = sc.samples();
    let dt = sc.dt;
    // One noise sequence for every run, held in its state: an input of the
    // linear loop. With a detector, the fault run records what it reads.
    let values = noise_values(sc, n);
    let held = sys.noise_state().filter(|_| LINEAR_NOISE && !values.is_empty()).map(|state| HeldNoise {
        state,
        values: &values,
        every: sc.noise_every(),
    });
    let detect = sc.detect_threshold.filter(|_| LINEAR_NOISE).map(|h| (h, sc.detect_dwell));
    // A fault after the horizon never acts: the runs stop at the horizon.
    let tf = sc.fault_time.min(sc.t_end);
    let kf = last_sample_at_or_before(tf, dt).min(n - 1);
    let w = sys.wires;

    // Nominal run up to the fault: the fault run shares it, and so does the
    // uncompensated run when d̂ is identically zero before the fault.
    let mut tr = Traces::default();
    let bits = plan.signals | signal_bits::Y | signal_bits::U2;
    let all_sigs = w.fault_run();
    let sigs: Vec<crate::ss::Sig> = (0..8).filter(|i| bits & (1 << i) != 0).map(|i| all_sigs[i]).collect();
    for v in fault_outs(&mut tr, bits) {
        v.reserve_exact(n);
    }
    let mut nominal = Stepper::new(sys, Mode::HEALTHY).with_noise(held);
    nominal.watch = detect.map(|_| Box::new(Watch::new(w.d_hat)));
    nominal.record(0, kf, dt, &sigs, &mut fault_outs(&mut tr, bits));
    nominal.advance_to(tf.max(nominal.time()));
    // The detector's recording goes on in the fault run only.
    let mut watch = nominal.watch.take();
    let at_fault = nominal.clone();
    // Noise changes the held input at its steps, which a trajectory does not take.
    let repair_at = sc.repair_time.filter(|&r| r > tf && r < sc.t_end);
    let continuous = held.is_none();
    let mut continuum = continuous.then(|| Continuum {
        healthy: Trajectory::from(sys, &Stepper::new(sys, Mode::HEALTHY)).with(&at_fault),
        fault: None,
        uncompensated: None,
    });
    let from_fault = |st: &Stepper| {
        let mut f = st.clone();
        f.watch = None;
        f.inject_fault();
        let t = Trajectory::from(sys, &f);
        match repair_at {
            Some(r) => t.repaired_at(r),
            None => t,
        }
    };
    let u2_after_fault = {
        let mut right = at_fault.clone();
        right.inject_fault();
        (tf < sc.t_end).then(|| right.value(w.u2))
    };
    let (k0, k1) = (kf + 1, n - 1);
    let has_suffix = k0 <= k1;
    let with_prefix = |v: &Vec<f64>| {
        let mut c = Vec::with_capacity(n);
        c.extend_from_slice(v);
        c
    };
    // Figure 2's d̂ continues the fault run's prefix, when that has it.
    let d_hat_normal = plan.nominal && bits & signal_bits::D_HAT != 0;
    if plan.nominal {
        tr.y_nominal = with_prefix(&tr.y);
    }
    if d_hat_normal {
        tr.d_hat_normal = with_prefix(&tr.d_hat);
    }
    // Noise reaches d̂, so then the compensation acts before the fault too.
    let shared = !design.mismatch_g1() && !design.mismatch_g2() && held.is_none();
    let u_run = if !plan.uncompensated {
        None
    } else if shared {
        tr.y_uncompensated = with_prefix(&tr.y);
        Some(at_fault.clone())
    } else {
        let mut u = Stepper::new(sys, Mode::HEALTHY_UNCOMPENSATED).with_noise(held);
        tr.y_uncompensated.reserve_exact(n);
        u.record(0, kf, dt, &[w.y], &mut [&mut tr.y_uncompensated]);
        u.advance_to(tf.max(u.time()));
        Some(u)
    };
    // The fault run from its right limit, even when no sample follows the fault.
    if let (Some(c), true) = (continuum.as_mut(), tf < sc.t_end) {
        c.fault = Some(from_fault(&at_fault));
    }
    if has_suffix {
        // The states of y and d̂ either way, so y_nominal has the same bits.
        if d_hat_normal {
            nominal.record_last(k0, k1, dt, &[w.y, w.d_hat], &mut [&mut tr.y_nominal, &mut tr.d_hat_normal]);
        } else if plan.nominal {
            nominal.record_last_carrying(&[w.y, w.d_hat], k0, k1, dt, &[w.y], &mut [&mut tr.y_nominal]);
        }
        let mut faulty = at_fault;
        faulty.watch = watch.take();
        faulty.inject_fault();
        let repair = sc.repair_time.filter(|&r| r > tf);
        watch = faulted_until_repair(faulty, repair, k0, k1, dt, &all_sigs, &sigs, &mut fault_outs(&mut tr, bits));
        if let Some(mut u_run) = u_run {
            u_run.set_mode(Mode::HEALTHY_UNCOMPENSATED);
            if let Some(c) = continuum.as_mut() {
                c.uncompensated = Some(from_fault(&u_run));
            }
            u_run.inject_fault();
            faulted_until_repair(u_run, repair, k0, k1, dt, &[w.y], &[w.y], &mut [&mut tr.y_uncompensated]);
        }
    }
    // Figure 3: the plant broken from t = 0 (and never repaired).
    if plan.broken {
        let mut broken = Stepper::new(sys, Mode::HEALTHY).with_noise(held);
        broken.inject_fault();
        tr.d_hat_broken.reserve_exact(n);
        broken.record_last(0, n - 1, dt, &[w.d_hat], &mut [&mut tr.d_hat_broken]);
    }
    let fault_time = (tf < sc.t_end).then_some(tf);
    let repair = sc.repair_time.filter(|&r| r > tf && fault_time.is_some());
    let declarations = match (detect, watch) {
        (Some(detect), Some(watch)) => {
            super::hybrid::detect_over(sys, &watch, held, n, dt, detect, fault_time, repair)?
        }
        _ => Vec::new(),
    };
    // The detector's other policy switches the loop: a hybrid run.
    let other = match detect.filter(|_| plan.other_policy) {
        Some(detect) => {
            use super::hybrid::{run, FaultAt, Noise, Policy};
            let policy = Policy {
                fault: fault_time.map_or(FaultAt::Never, FaultAt::Time),
                repair: sc.repair_time,
                limit: None,
                detect: Some(detect),
                on_detection: true,
            };
            let noise = held.map(|h| Noise { values: h.values, every: h.every });
            let mut y = Vec::with_capacity(n);
            run(sys, Mode::HEALTHY_STANDBY, policy, noise, n, dt, &[w.y], &mut [&mut y])?;
            Some(y)
        }
        None => None,
    };
    // The noise's own share: the fault run again without it.
    let noise_share = match held.filter(|_| plan.noise_share) {
        Some(_) => {
            let (mut y, mut u2) = (Vec::with_capacity(n), Vec::with_capacity(n));
            let mut plain = Stepper::new(sys, Mode::HEALTHY);
            plain.record(0, kf, dt, &[w.y, w.u2], &mut [&mut y, &mut u2]);
            if has_suffix {
                plain.advance_to(tf.max(plain.time()));
                plain.inject_fault();
                let carry = [w.y, w.u2];
                faulted_until_repair(plain, repair, k0, k1, dt, &carry, &carry, &mut [&mut y, &mut u2]);
            }
            Some((rms_after(&tr.u2, &u2, kf), rms_after(&tr.y, &y, kf)))
        }
        None => None,
    };
    if let Some(h) = held {
        tr.noise = (0..n).map(|k| h.at(k)).collect();
    }
    Ok(Runs {
        traces: tr,
        kf,
        u2_after_fault,
        fault_time,
        saturated: Vec::new(),
        declarations,
        other,
        noise_share,
        continuum,
    })
}

/// Why the maxima are read off the samples, when they are.
const NOISE_SAMPLED: &str = "maxima over the samples: the noise steps at every noise sample, between which the run is not searched";
const TOO_FAST: &str = "maxima partly over the samples: the search between them was cut short (a loop far faster than the sample \
                        step, or many peaks of nearly one height); a shorter dt reads them closer";
const SWITCHED_SAMPLED: &str =
    "maxima over the samples: the run takes the switching path (a limit, a trigger or a detector), between whose samples it is not searched";

/// The maxima over continuous time (`supremum`): after the fault for the
/// errors, over the whole run for u2; each sampled maximum kept beside it.
fn between_samples(m: &mut Metrics, tr: &Traces, c: &Continuum, sys: &System, kf: usize, tf: Option<f64>, sc: &crate::scenario::Scenario) {
    let n = tr.y.len();
    let (w, dt) = (sys.wires, sc.dt);
    // The run's horizon, which may lie past its last sample.
    let t_end = sc.t_end;
    let full = |v: &Vec<f64>| v.len() == n;
    // A search cut short leaves that maximum partly as the samples show it.
    let mut whole = true;
    let mut keep = |found: (f64, f64, bool), into: &mut f64| {
        whole &= found.2;
        *into = into.max(found.0);
    };
    if let (Some(tf), Some(fault)) = (tf, &c.fault) {
        let after = kf + 1..n;
        if full(&tr.y_nominal) {
            let scale = largest_abs(&tr.y_nominal);
            let e = Samples { a: &tr.y, b: Some(&tr.y_nominal) };
            let terms = [(fault, w.y, 1.0), (&c.healthy, w.y, -1.0)];
            keep(sup_abs(&terms, (tf, t_end), after.clone(), e, dt, 0.0, scale), &mut m.max_error_compensated);
            if let (Some(unc), true) = (&c.uncompensated, full(&tr.y_uncompensated)) {
                let e = Samples { a: &tr.y_uncompensated, b: Some(&tr.y_nominal) };
                let terms = [(unc, w.y, 1.0), (&c.healthy, w.y, -1.0)];
                keep(sup_abs(&terms, (tf, t_end), after.clone(), e, dt, 0.0, scale), &mut m.max_error_uncompensated);
            }
        }
        if full(&tr.d_hat) && full(&tr.lost) {
            let e = Samples { a: &tr.d_hat, b: Some(&tr.lost) };
            let terms = [(fault, w.d_hat, 1.0), (fault, w.lost, -1.0)];
            let scale = largest_abs(&tr.lost);
            keep(sup_abs(&terms, (tf, t_end), after.clone(), e, dt, 0.0, scale), &mut m.max_estimate_error);
        }
        let found = sup_abs(&[(fault, w.u2, 1.0)], (tf, t_end), after, Samples { a: &tr.u2, b: None }, dt, 0.0, 0.0);
        peak_into(m, found, &mut whole);
    }
    // Before the fault: a peak that may pass what the run reached (the samples
    // and the fault run's supremum, both in peak_u2 by now) is searched.
    let samples = 0..(kf + 1).min(n);
    let found = sup_abs(&[(&c.healthy, w.u2, 1.0)], (0.0, tf.unwrap_or(t_end)), samples, Samples { a: &tr.u2, b: None }, dt, m.peak_u2, 0.0);
    peak_into(m, found, &mut whole);
    if !whole {
        m.maxima_note = Some(TOO_FAST.into());
    }
}

/// peak |u2| and its time from a search, where it is higher.
fn peak_into(m: &mut Metrics, (peak, at, all): (f64, f64, bool), whole: &mut bool) {
    *whole &= all;
    if peak > m.peak_u2 {
        (m.peak_u2, m.peak_u2_time) = (peak, at);
    }
}

/// RMS of a − b over the samples after kf: the noise's share of a trace.
fn rms_after(a: &[f64], b: &[f64], kf: usize) -> f64 {
    let n = a.len().min(b.len());
    let after = (kf + 1).min(n)..n;
    let cnt = after.len().max(1) as f64;
    (after.map(|k| (a[k] - b[k]).powi(2)).sum::<f64>() / cnt).sqrt()
}

/// The scenario's noise sequence, one value per noise step (empty without noise).
fn noise_values(sc: &crate::scenario::Scenario, n: usize) -> Vec<f64> {
    if sc.noise_rms > 0.0 {
        crate::noise::gaussian(sc.noise_seed, (n - 1) / sc.noise_every() + 1, sc.noise_rms)
    } else {
        Vec::new()
    }
}

/// The runs with state-dependent switches (actuator limit, conditional
/// trigger), each from t = 0 through hybrid::run.
///
/// Long for the reason `linear_runs` is: the runs share their setup.
fn hybrid_runs<'s>(design: &Design, sys: &'s System, plan: &Plan) -> Result<Runs<'s>> {
    use super::hybrid::{run, FaultAt, Noise, Policy};
    let sc = &design.scenario;
    let n = sc.samples();
    // One noise sequence for every run of the scenario.
    let every = sc.noise_every();
    let values = noise_values(sc, n);
    let noise = (sc.noise_rms > 0.0).then_some(Noise {
        values: &values,
        every,
    });
    let dt = sc.dt;
    let w = sys.wires;
    let limit = sc.u2_limit;
    let detect = sc.detect_threshold.map(|h| (h, sc.detect_dwell));
    let on_detection = sc.compensate == crate::scenario::Compensate::OnDetection;
    let start = if on_detection {
        Mode::HEALTHY_STANDBY
    } else {
        Mode::HEALTHY
    };
    let policy = |fault, repair, detect, on_detection| Policy {
        fault,
        repair,
        limit,
        detect,
        on_detection,
    };
    let fault = match design.condition {
        // A condition on time is a fixed time, exactly (the first t > level is level+).
        Some(c) if c.single().is_some_and(|c| c.signal == crate::condition::Watched::T && c.above && !c.abs) => {
            let level = c.parts()[0].level;
            if level < sc.t_end {
                FaultAt::Time(level.max(0.0))
            } else {
                FaultAt::Never
            }
        }
        Some(c) => FaultAt::When(c),
        None if sc.fault_time < sc.t_end => FaultAt::Time(sc.fault_time),
        None => FaultAt::Never,
    };
    let mut tr = Traces::default();
    let mut sigs = w.fault_run().to_vec();
    sigs.push(w.u2_applied);
    let found = {
        let [a, b, c, d, e, f, g, h] = tr.fault_run();
        let mut out = [a, b, c, d, e, f, g, h];
        let mut outs: Vec<&mut Vec<f64>> = out.iter_mut().map(|v| &mut **v).collect();
        let mut applied = Vec::with_capacity(n);
        outs.push(&mut applied);
        let found = run(
            sys,
            start,
            policy(fault, sc.repair_time, detect, on_detection),
            noise,
            n,
            dt,
            &sigs,
            &mut outs,
        )?;
        tr.u2_applied = applied;
        found
    };
    // The other compensation policy, for the comparison of the two.
    let other = match detect.filter(|_| plan.other_policy) {
        Some(_) => {
            let mut y = Vec::with_capacity(n);
            let other_start = if on_detection {
                Mode::HEALTHY
            } else {
                Mode::HEALTHY_STANDBY
            };
            run(
                sys,
                other_start,
                policy(fault, sc.repair_time, detect, !on_detection),
                noise,
                n,
                dt,
                &[w.y],
                &mut [&mut y],
            )?;
            Some(y)
        }
        None => None,
    };
    let tf = found.fault_time;
    let fixed = tf.map_or(FaultAt::Never, FaultAt::Time);
    if plan.nominal {
        run(
            sys,
            Mode::HEALTHY,
            policy(FaultAt::Never, None, None, false),
            noise,
            n,
            dt,
            &[w.y, w.d_hat],
            &mut [&mut tr.y_nominal, &mut tr.d_hat_normal],
        )?;
    }
    if plan.uncompensated {
        run(
            sys,
            Mode::HEALTHY_UNCOMPENSATED,
            policy(fixed, sc.repair_time, None, false),
            noise,
            n,
            dt,
            &[w.y],
            &mut [&mut tr.y_uncompensated],
        )?;
    }
    if plan.broken {
        run(
            sys,
            Mode::HEALTHY,
            policy(FaultAt::FromStart, None, None, false),
            noise,
            n,
            dt,
            &[w.d_hat],
            &mut [&mut tr.d_hat_broken],
        )?;
    }
    let kf = match tf {
        Some(t) => last_sample_at_or_before(t, dt).min(n - 1),
        None => n - 1,
    };
    // The noise's own share: the fault run again without it, the trigger's time fixed.
    let noise_share = match noise.filter(|_| plan.noise_share) {
        Some(_) => {
            let (mut y, mut u2) = (Vec::with_capacity(n), Vec::with_capacity(n));
            run(
                sys,
                start,
                policy(fixed, sc.repair_time, detect, on_detection),
                None,
                n,
                dt,
                &[w.y, w.u2],
                &mut [&mut y, &mut u2],
            )?;
            Some((rms_after(&tr.u2, &u2, kf), rms_after(&tr.y, &y, kf)))
        }
        None => None,
    };
    if noise.is_some() {
        tr.noise = (0..n).map(|k| values[k / every]).collect();
    }
    Ok(Runs {
        traces: tr,
        kf,
        u2_after_fault: found.u2_after_fault,
        fault_time: tf,
        saturated: found.saturated,
        declarations: found.declarations,
        other,
        noise_share,
        continuum: None,
    })
}



pub fn simulate_with(design: &Design, sys: &System) -> Result<Outcome> {
    simulate_planned(design, sys, &Plan::FULL)
}

/// [`simulate_with`] taking only the runs of `plan`: the traces of the runs
/// left out are empty, and so are the metrics read off them.
///
/// Long because what follows the runs reads the same traces, system and plan: the finiteness check, the warnings on the step and the horizon, the maxima, the detector's figures, the poles; each is a paragraph.
pub fn simulate_planned(design: &Design, sys: &System, plan: &Plan) -> Result<Outcome> {
    let sc = &design.scenario;
    if let Some(e) = sc.check_numbers().into_iter().next() {
        return Err(e);
    }
    let runs = if super::choice::is_hybrid(design, sys) {
        hybrid_runs(design, sys, plan)?
    } else {
        linear_runs(design, sys, plan)?
    };
    let Runs {
        traces: mut tr,
        kf,
        u2_after_fault,
        fault_time,
        saturated,
        declarations,
        other,
        noise_share,
        continuum,
    } = runs;
    // An index loop, not an iterator: a call a sample in the page's wasm (opt-level z).
    tr.t = vec![0.0; tr.y.len()];
    for k in 0..tr.t.len() {
        tr.t[k] = k as f64 * sc.dt;
    }
    if plan.copies {
        tr.u1 = tr.r1.clone();
        if tr.u2_applied.is_empty() {
            tr.u2_applied = tr.u2.clone();
        }
        if tr.noise.is_empty() {
            tr.noise = vec![0.0; tr.y.len()];
        }
    }
    let dt = sc.dt;
    let traces = tr;
    // Every trace of every run is finite, or the run is an error. From the first
    // sample that is not, every trace is (0 · ∞ in the step mixes every state):
    // the error names the unstable block the design warned of, not a trace.
    let finite = super::traces::all_finite;
    let first_bad = super::ALL_COLUMNS
        .iter()
        .filter_map(|&name| traces.column(name).filter(|c| !finite(c)))
        .filter_map(|col| col.iter().position(|v| !v.is_finite()))
        .min();
    if let Some(k) = first_bad {
        // A block with poles in the right half plane, or G2's zeros there (the
        // compensator's poles); not a cancelled factor the run never sees.
        let unstable = design.warnings.iter().find(|w| {
            w.message.contains("unstable (poles at") || w.message.starts_with("G2 is not minimum phase")
        });
        let (field, cause) = match unstable {
            Some(w) => (w.field.as_str(), w.message.split(':').next().unwrap_or_default()),
            None => ("t_end", "an unstable loop or a growing reference"),
        };
        // No block is unstable: a growing reference, or numbers near double
        // precision's end (a gain of 1e300, a bias of 1e308) that overflow at once.
        let advice = if unstable.is_none() {
            "shorten the horizon, or scale down a coefficient or value near double precision's end (about 1.8e308)"
        } else {
            "shorten the horizon or fix the unstable part"
        };
        return Err(Error::new(
            ErrorKind::Math,
            format!("the simulation overflowed by t = {} s: {cause}; {advice}", crate::tf::fmt_num(k as f64 * dt)),
        )
        .in_field(field));
    }
    let mut warnings = design.warnings.clone();
    // The steady-state prediction needs the loop linear after the fault.
    let linear = saturated.is_empty()
        && sc.repair_time.is_none()
        && sc.compensate == crate::scenario::Compensate::Always;
    let mut metrics = metrics(design, &traces, kf, fault_time, u2_after_fault, linear);
    match &continuum {
        Some(c) => between_samples(&mut metrics, &traces, c, sys, kf, fault_time, sc),
        None => metrics.maxima_note = Some(if sc.noise_rms > 0.0 { NOISE_SAMPLED } else { SWITCHED_SAMPLED }.into()),
    }
    // Finite traces can still give sums that are not (the RMS of values near
    // 1e300): every figure is finite or the run is an error.
    let figures = [
        metrics.max_error_compensated,
        metrics.rms_error_compensated,
        metrics.max_error_uncompensated,
        metrics.rms_error_uncompensated,
        metrics.max_estimate_error,
        metrics.max_error_compensated_sampled,
        metrics.max_error_uncompensated_sampled,
        metrics.max_estimate_error_sampled,
        metrics.peak_u2,
        metrics.peak_u2_sampled,
        metrics.predicted_error_amplitude.unwrap_or(0.0),
        metrics.measured_error_amplitude.unwrap_or(0.0),
        metrics.u2_after_fault.unwrap_or(0.0),
    ];
    if figures.iter().any(|v| !v.is_finite()) {
        return Err(Error::new(
            ErrorKind::Math,
            "the run's figures passed double precision (a sum of squares of values near 1e154 or more): scale down the \
             largest coefficient or value",
        )
        .in_field("t_end"));
    }
    // A fixed fault within the horizon's last step: no sample shows it (a hybrid
    // run does not even reach it), and the metrics after it hold no sample.
    let last = traces.t.last().copied().unwrap_or(0.0);
    if design.condition.is_none() && sc.fault_time < sc.t_end && sc.fault_time >= last {
        warnings.push(Warning {
            field: "dt".into(),
            message: format!(
                "no sample follows the fault (t_f = {} s, the last sample at {} s): the figures after the fault read 0 \
                 for want of samples; make the sample step shorter or the horizon longer",
                crate::tf::fmt_num(sc.fault_time),
                crate::tf::fmt_num(last)
            ),
        });
    }
    if let (Some(r), Some(tf), true) = (sc.repair_time, fault_time, design.condition.is_some()) {
        if r <= tf {
            warnings.push(Warning {
                field: "repair_time".into(),
                message: format!(
                    "the repair time ({} s) is not after the triggered fault ({} s): the fault is never repaired",
                    crate::tf::fmt_num(r),
                    crate::tf::fmt_num(tf)
                ),
            });
        }
    }
    if design.condition.is_some() {
        metrics.triggered_fault_time = fault_time;
        if fault_time.is_none() {
            warnings.push(Warning {
                field: "fault_when".into(),
                message: format!(
                    "the condition '{}' never held before the horizon: the plant stays normal",
                    sc.fault_when.trim()
                ),
            });
        }
    }
    if sc.u2_limit.is_some() {
        metrics.saturated_time = Some(saturated.iter().fold(0.0, |s, (a, b)| s + (b - a)));
    }
    // The noise's share after the fault, with compensation always on (on
    // detection, the noise itself moves the declaration, and the share with it).
    let always = sc.compensate == crate::scenario::Compensate::Always;
    if let (Some((u2_measured, y_measured)), Some(_), true) = (noise_share, fault_time, always) {
        let predicted = saturated
            .is_empty()
            .then(|| super::noise_response::predict(sys, sc))
            .flatten();
        metrics.noise = Some(super::metrics::NoiseStats {
            rms_u2_measured: u2_measured,
            rms_y_measured: y_measured,
            rms_u2_predicted: predicted.map(|p| p.0),
            rms_y_predicted: predicted.map(|p| p.1),
        });
    }
    if sc.detect_threshold.is_some() {
        let tf = fault_time.unwrap_or(f64::INFINITY);
        // A declaration at t_f itself follows the fault's jump of d̂ (the fault
        // acts for t > t_f, the detector sees the right limit): a detection.
        let detected = declarations.iter().find(|d| d.1).map(|d| d.0);
        let largest = |y: &[f64]| {
            y.iter()
                .zip(&traces.y_nominal)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (always, on_det) = match (&other, sc.compensate) {
            (Some(o), crate::scenario::Compensate::Always) => (largest(&traces.y), largest(o)),
            (Some(o), _) => (largest(o), largest(&traces.y)),
            (None, _) => (largest(&traces.y), largest(&traces.y)),
        };
        metrics.detection = Some(super::metrics::Detection {
            detection_time: detected,
            detection_delay: detected.map(|t| t - tf),
            false_alarms: declarations.iter().filter(|d| !d.1).count(),
            declarations: declarations.iter().map(|d| d.0).collect(),
            max_error_always: always,
            max_error_on_detection: on_det,
        });
        if fault_time.is_some() && detected.is_none() {
            warnings.push(Warning {
                field: "detect_threshold".into(),
                message: "the detector never declared the fault: |d̂| stays below the threshold, or not for the dwell".into(),
            });
        }
    }
    let mut poles = |mode: Mode, name: &str| {
        sys.loop_poles(mode).unwrap_or_else(|| {
            warnings.push(Warning {
                field: String::new(),
                message: format!("the loop's poles {name} the fault could not be computed (the eigenvalue iteration did not converge); the traces are unaffected"),
            });
            Vec::new()
        })
    };
    let (healthy_poles, faulted_poles) = if plan.poles {
        (poles(Mode::HEALTHY, "before"), poles(Mode::FAULTED, "after"))
    } else {
        (Vec::new(), Vec::new())
    };
    // One exact step holds every time scale of the loop; when the fastest is far
    // beyond the sample step the slow traces lose digits (about 1e-15 times the
    // ratio, measured), so the run says so.
    let fastest = healthy_poles
        .iter()
        .chain(&faulted_poles)
        .map(|p| p.norm())
        .fold(0.0, f64::max);
    let stiffness = fastest * dt;
    if stiffness > 1e5 {
        warnings.push(Warning {
            field: "dt".into(),
            message: format!(
                "the loop is stiff: its fastest mode is about {} times the sample rate (a pole of magnitude {} per second), so the slow traces may be off \
                 by about {}; slower fast parts (q, Q, plants) keep the run exact",
                crate::tf::fmt_num(stiffness.round()),
                crate::tf::fmt_num(fastest),
                crate::tf::fmt_num((1e-15 * stiffness).max(1e-15))
            ),
        });
    }
    // Samples farther apart than a quarter of the fastest time constant: each
    // is exact, but a maximum read off them misses the peaks between them
    // (max |y − y_nominal| of the paper's example: 0.677 at 1 ms, 0.0106 at 0.5 s).
    if fastest * dt > 0.25 && stiffness <= 1e5 {
        let suggest = 10f64.powf((0.25 / fastest).log10().floor());
        // The advice keeps to the page's sample budget, or says what it costs.
        let page = crate::scenario::PAGE_MAX_SAMPLES as f64;
        let budget = if sc.t_end / suggest + 1.0 > page {
            format!(
                " with a horizon of at most {} s (the page's {} samples; ftc simulate takes {})",
                crate::factored::short(suggest * (page - 1.0)),
                crate::scenario::PAGE_MAX_SAMPLES,
                crate::scenario::MAX_SAMPLES
            )
        } else {
            String::new()
        };
        warnings.push(Warning {
            field: "dt".into(),
            message: format!(
                "{SAMPLED_MAXIMA} ({} s) is longer than a quarter of the loop's fastest time constant ({} s, a pole of \
                 magnitude {}): every sample is exact, but the maxima read off the samples miss the peaks between them; \
                 try dt = {} s{budget}",
                crate::tf::fmt_num(dt),
                crate::factored::short(1.0 / fastest),
                crate::factored::short(fastest),
                crate::tf::fmt_num(suggest)
            ),
        });
    }
    // A reference's sinusoid sampled under 4 times a period: the traces alias
    // (sin(0.4πt) every 10 s is 0 at every sample).
    let step = design.alias_free_step();
    if dt > step {
        let period = 4.0 * step;
        warnings.push(Warning {
            field: "dt".into(),
            message: format!(
                "the sample step is long for the references: a sinusoid of period {} s gets {} samples a period, under 4, \
                 so the traces alias; try {} s",
                crate::tf::fmt_num(period),
                crate::tf::fmt_num((period / dt * 10.0).floor() / 10.0),
                crate::tf::fmt_num(period / 20.0)
            ),
        });
    }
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
        saturated,
        fault_time,
        limited: sc.u2_limit.is_some(),
        noisy: sc.noise_rms > 0.0,
        bode: crate::freq::Bode::default(),
        stride: 1,
        span: None,
    })
}
