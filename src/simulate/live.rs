//! Live mode (issue 9): the loop advanced as a clock runs, the fault and its
//! repair injected when the user asks. The three runs of the batch (fault,
//! nominal, uncompensated) are carried side by side, each sample exact; a
//! break or repair happens at a time on the sample grid that is written into
//! the scenario as text and read back, so the batch run of that scenario takes
//! the same events at the same times (tests/it/live.rs compares the two).

use super::grid::last_sample_at_or_before;
use super::{Mode, Stepper, System, Traces};
use crate::design::Design;
use crate::error::{Error, ErrorKind, Result};
use crate::scenario::Scenario;
use nalgebra::{DMatrix, DVector};

/// Most samples one call may advance (a frame at ×10 takes about 170 at 1 ms).
const MAX_ADVANCE: usize = 20_000;
/// Most samples of a live run: the page's budget, so that its replay runs.
pub const MAX_LIVE_SAMPLES: usize = crate::scenario::PAGE_MAX_SAMPLES;
/// Most samples kept for the scrolling window.
pub const MAX_WINDOW_SAMPLES: usize = 600_000;

/// The columns a live run records, in one order (u1 is r1: open loop).
fn recorded(tr: &mut Traces) -> [&mut Vec<f64>; 13] {
    [
        &mut tr.t,
        &mut tr.r1,
        &mut tr.r2,
        &mut tr.u1,
        &mut tr.u2,
        &mut tr.y,
        &mut tr.y_nominal,
        &mut tr.y_uncompensated,
        &mut tr.d_hat,
        &mut tr.g1u1,
        &mut tr.g2u2,
        &mut tr.lost,
        &mut tr.d_hat_normal,
    ]
}

/// One run's state between frames (a [`Stepper`] without its borrow).
#[derive(Clone)]
struct Saved {
    mode: Mode,
    z: DVector<f64>,
    t: f64,
    next_jump: usize,
}

pub struct Live {
    sys: System,
    scenario: Scenario,
    /// Fault run, nominal run, uncompensated run.
    runs: [Saved; 3],
    /// The uncompensated run shares the nominal loop until the fault (no
    /// mismatch), as in the batch run.
    shared: bool,
    /// The next sample to record, k·dt.
    next: usize,
    keep: usize,
    /// The window's traces (t, r1, r2, u1, u2, y, y_nominal, y_uncompensated,
    /// d_hat, g1u1, g2u2, lost, d_hat_normal).
    pub traces: Traces,
    /// e^{M dt} per mode index, computed once.
    steps: Vec<(Mode, DMatrix<f64>)>,
    pub fault_time: Option<f64>,
    pub repair_time: Option<f64>,
}

impl Live {
    /// A live run of the design's loop from t = 0, keeping `window` seconds.
    /// Only the linear loop runs live: a limit, trigger, detector or noise is an error.
    pub fn new(design: &Design, window: f64) -> Result<Live> {
        let sc = &design.scenario;
        if super::choice::decides_between_samples(design) || sc.compensate != crate::scenario::Compensate::Always {
            return Err(Error::new(
                ErrorKind::Unsupported,
                "live mode runs the linear loop: clear the actuator limit, trigger, detector and noise first",
            ));
        }
        if !(window.is_finite() && window > 0.0) {
            return Err(Error::new(
                ErrorKind::Limit,
                "the live window must be a positive number of seconds",
            ));
        }
        // In f64 first: on wasm32 a usize cast of a huge count would saturate, then wrap.
        let keep = ((window / sc.dt).ceil() + 1.0).min(MAX_WINDOW_SAMPLES as f64) as usize;
        // The loop without the form's horizon (a step after it acts live) nor its
        // fault and repair (live makes its own).
        let mut open = design.clone();
        open.scenario.t_end = f64::MAX;
        open.scenario.repair_time = None;
        let sys = System::new(&open)?;
        let mut scenario = sc.clone();
        scenario.repair_time = None;
        let start = |mode: Mode| {
            let s = Stepper::new(&sys, mode);
            Saved {
                mode,
                z: s.z,
                t: 0.0,
                next_jump: 0,
            }
        };
        let shared = !design.mismatch_g1() && !design.mismatch_g2();
        let u_mode = if shared {
            Mode::HEALTHY
        } else {
            Mode::HEALTHY_UNCOMPENSATED
        };
        let runs = [start(Mode::HEALTHY), start(Mode::HEALTHY), start(u_mode)];
        Ok(Live {
            sys,
            scenario,
            runs,
            shared,
            next: 0,
            keep,
            traces: Traces::default(),
            steps: Vec::new(),
            fault_time: None,
            repair_time: None,
        })
    }

    /// The time of the last recorded sample (0 before any).
    pub fn now(&self) -> f64 {
        self.next.saturating_sub(1) as f64 * self.scenario.dt
    }

    /// The index in `steps` of e^{M dt} for `mode`, computed once.
    fn step_matrix(&mut self, mode: Mode) -> usize {
        if let Some(k) = self.steps.iter().position(|(m, _)| *m == mode) {
            return k;
        }
        let e = crate::expm::expm(&self.sys.lti(mode).m, self.scenario.dt);
        self.steps.push((mode, e));
        self.steps.len() - 1
    }

    /// Carries run `i` to `t` exactly: one cached step when it is a whole
    /// sample with no reference step inside, else the stepper's own way.
    fn carry(&mut self, i: usize, t: f64) {
        let dt = self.scenario.dt;
        let r = &self.runs[i];
        let jump_inside = self.sys.jumps.get(r.next_jump).is_some_and(|j| j.0 <= t);
        if !jump_inside && t > r.t && (t - r.t - dt).abs() <= 1e-12 * t.max(1.0) {
            let k = self.step_matrix(self.runs[i].mode);
            let r = &mut self.runs[i];
            r.z = &self.steps[k].1 * &r.z;
            r.t = t;
            return;
        }
        self.with_stepper(i, |s| s.advance_to(t.max(s.time())));
    }

    fn with_stepper(&mut self, i: usize, f: impl FnOnce(&mut Stepper)) {
        let r = &mut self.runs[i];
        let mut s = Stepper::at(&self.sys, r.mode, std::mem::take(&mut r.z), r.t, r.next_jump);
        f(&mut s);
        r.mode = s.mode;
        r.z = s.z;
        r.t = s.t;
        r.next_jump = s.next_jump;
    }

    fn value(&self, i: usize, sig: crate::ss::Sig) -> f64 {
        let r = &self.runs[i];
        let s = &self.sys.lti(r.mode).s;
        (0..r.z.len()).map(|j| s[(sig.0, j)] * r.z[j]).sum()
    }

    /// Records every sample up to time `t` (at most [`MAX_ADVANCE`] per call,
    /// and never past [`MAX_LIVE_SAMPLES`]) and drops those older than the
    /// window. An overflowing loop is an error, as in the batch run.
    pub fn advance(&mut self, t: f64) -> Result<()> {
        let dt = self.scenario.dt;
        let last = last_sample_at_or_before(t.max(0.0), dt)
            .min(self.next + MAX_ADVANCE)
            .min(MAX_LIVE_SAMPLES - 1);
        let from = self.traces.t.len();
        let w = self.sys.wires;
        while self.next <= last {
            let tk = self.next as f64 * dt;
            for i in 0..3 {
                if self.next > 0 {
                    self.carry(i, tk);
                }
            }
            let r1 = self.value(0, w.r1);
            // In the order of `recorded`.
            let vals = [
                tk,
                r1,
                self.value(0, w.r2),
                r1,
                self.value(0, w.u2),
                self.value(0, w.y),
                self.value(1, w.y),
                self.value(2, w.y),
                self.value(0, w.d_hat),
                self.value(0, w.g1u1),
                self.value(0, w.g2u2),
                self.value(0, w.lost),
                self.value(1, w.d_hat),
            ];
            for (col, v) in recorded(&mut self.traces).into_iter().zip(vals) {
                col.push(v);
            }
            self.next += 1;
        }
        // The first sample any column overflowed at.
        let bad = recorded(&mut self.traces)
            .into_iter()
            .filter_map(|col| col[from..].iter().position(|v| !v.is_finite()))
            .min();
        if let Some(k) = bad {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "the live run overflowed at t = {} s (an unstable loop or reference): Stop, and fix the unstable part",
                    crate::tf::fmt_num(self.traces.t[from + k])
                ),
            ));
        }
        self.trim();
        Ok(())
    }

    /// Whether the run has reached the most samples a replay may have.
    pub fn full(&self) -> bool {
        self.next >= MAX_LIVE_SAMPLES
    }

    /// Records every sample up to `t` before an action there, however many
    /// calls that takes (bounded: a live run has at most [`MAX_LIVE_SAMPLES`]).
    fn advance_fully(&mut self, t: f64) -> Result<()> {
        let target =
            last_sample_at_or_before(t.max(0.0), self.scenario.dt).min(MAX_LIVE_SAMPLES - 1);
        while self.next <= target {
            self.advance(t)?;
        }
        Ok(())
    }

    fn trim(&mut self) {
        let n = self.traces.t.len();
        // Dropped in chunks, so the copy is amortised.
        if n > 2 * self.keep {
            let cut = n - self.keep;
            for col in recorded(&mut self.traces) {
                col.drain(..cut);
            }
        }
    }

    /// The time an action asked for at clock time `t` takes: the next sample
    /// time, written as the scenario writes it and read back, so the batch run
    /// parses the same number.
    ///
    /// Never before the last sample recorded: that sample was recorded before
    /// the action, and the batch run records a sample at or before the
    /// action's time the same way. The written time may be a few ulps below
    /// k dt (2002 dt is written 2.002): when the clock stands at a recorded
    /// sample (the page's clock waits for a lagging worker there), the next
    /// sample is taken instead.
    fn event_time(&self, field: &str, t: f64) -> Result<f64> {
        let dt = self.scenario.dt;
        let mut k = ((t.max(self.now()) / dt * (1.0 - 4.0 * f64::EPSILON)).ceil() as usize)
            .max(self.next.saturating_sub(1));
        let mut sc = self.scenario.clone();
        loop {
            // The run's last sample takes no action: a repair there would fall on
            // its fault, and the replay's horizon would hold neither.
            if k + 1 >= MAX_LIVE_SAMPLES {
                return Err(Error::new(
                    ErrorKind::Limit,
                    format!(
                        "the live run has reached its last sample ({MAX_LIVE_SAMPLES} samples): Stop to keep it, Reset to start again"
                    ),
                ));
            }
            sc.set(field, &crate::tf::fmt_num(k as f64 * dt))?;
            let at = if field == "fault_time" {
                sc.fault_time
            } else {
                sc.repair_time.unwrap_or(sc.fault_time)
            };
            // Two turns at most: (k + 1) dt is a whole step past the recorded sample.
            if at >= self.now() {
                return Ok(at);
            }
            k += 1;
        }
    }

    /// Breaks plant 1 at (the sample time at or after) clock time `t`; returns that time.
    pub fn break_now(&mut self, t: f64) -> Result<f64> {
        if self.fault_time.is_some() {
            return Err(Error::new(
                ErrorKind::Unsupported,
                "plant 1 is already broken (one fault per live run)",
            ));
        }
        let tb = self.event_time("fault_time", t)?;
        self.advance_fully(tb)?;
        for i in [0, 2] {
            self.with_stepper(i, |s| s.advance_to(tb.max(s.time())));
        }
        self.with_stepper(0, |s| s.inject_fault());
        let shared = self.shared;
        self.with_stepper(2, |s| {
            if shared {
                s.set_mode(Mode::HEALTHY_UNCOMPENSATED);
            }
            s.inject_fault();
        });
        self.fault_time = Some(tb);
        Ok(tb)
    }

    /// Repairs plant 1 at (the sample time after) clock time `t`; returns that time.
    pub fn repair_now(&mut self, t: f64) -> Result<f64> {
        let Some(tb) = self.fault_time else {
            return Err(Error::new(
                ErrorKind::Unsupported,
                "nothing to repair: plant 1 is not broken",
            ));
        };
        if self.repair_time.is_some() {
            return Err(Error::new(
                ErrorKind::Unsupported,
                "plant 1 is already repaired (one repair per live run)",
            ));
        }
        let tr = self.event_time("repair_time", t.max(tb + self.scenario.dt))?;
        if tr <= tb {
            return Err(Error::new(ErrorKind::Unsupported, "the repair must come after the fault: a sample later at least"));
        }
        self.advance_fully(tr)?;
        for i in [0, 2] {
            self.with_stepper(i, |s| {
                s.advance_to(tr.max(s.time()));
                s.repair();
            });
        }
        self.repair_time = Some(tr);
        Ok(tr)
    }

    /// The scenario that reproduces this live run in a batch: its actions'
    /// times, the horizon at the last sample (a run never broken has its
    /// fault at the horizon, where it never acts).
    ///
    /// Each time is written short (`fmt_num`) where that reads back as the
    /// run's own; else in full, which always does: a short horizon may count
    /// one sample fewer (dt = 0.003333333333333), and `fmt_num` of a time read
    /// from `fmt_num`'s text may move it by an ulp.
    pub fn scenario(&self) -> Result<Scenario> {
        let mut sc = self.scenario.clone();
        let now = self.now().max(sc.dt);
        let full = crate::decimal::num(now).to_string();
        sc.set("t_end", &full)?;
        let samples = sc.samples();
        let short = crate::tf::fmt_num(now);
        sc.set("t_end", &short)?;
        let end = if sc.samples() == samples { short } else { full };
        sc.set("t_end", &end)?;
        match self.fault_time {
            Some(t) => sc.set("fault_time", &exact_text(t))?,
            None => sc.set("fault_time", &end)?,
        }
        match self.repair_time {
            Some(r) => sc.set("repair_time", &exact_text(r))?,
            None => sc.repair_time = None,
        }
        Ok(sc)
    }
}

impl Live {
    /// What the plots draw: the last `window` seconds, times counted from now
    /// (−window to 0), so the axes stay while the curves scroll in from the right.
    pub fn outcome(&self, window: f64) -> super::Outcome {
        let now = self.now();
        let from = (now - window).max(0.0);
        let tr = &self.traces;
        let first = tr.t.partition_point(|&t| t < from - 1e-9 * window);
        let cut = |v: &Vec<f64>| v.get(first..).map(<[f64]>::to_vec).unwrap_or_default();
        let traces = Traces {
            t: tr
                .t
                .get(first..)
                .unwrap_or_default()
                .iter()
                .map(|t| t - now)
                .collect(),
            r1: cut(&tr.r1),
            r2: cut(&tr.r2),
            u1: cut(&tr.u1),
            u2: cut(&tr.u2),
            y: cut(&tr.y),
            y_nominal: cut(&tr.y_nominal),
            y_uncompensated: cut(&tr.y_uncompensated),
            d_hat: cut(&tr.d_hat),
            g1u1: cut(&tr.g1u1),
            g2u2: cut(&tr.g2u2),
            lost: cut(&tr.lost),
            d_hat_normal: cut(&tr.d_hat_normal),
            ..Traces::default()
        };
        super::Outcome {
            traces,
            metrics: Default::default(),
            warnings: Vec::new(),
            loop_poles: super::LoopPoles {
                healthy: Vec::new(),
                faulted: Vec::new(),
            },
            fault_index: 0,
            states: self.sys.states(),
            saturated: Vec::new(),
            fault_time: self.fault_time.map(|f| f - now),
            limited: false,
            noisy: false,
            bode: Default::default(),
            stride: 1,
            span: Some((-window, 0.0)),
        }
    }

    /// The live scenario with the actions so far, for the plots' marks, in
    /// the times of [`Live::outcome`].
    pub fn marks(&self) -> Scenario {
        let mut sc = self.scenario.clone();
        let now = self.now();
        sc.repair_time = self.repair_time.map(|r| r - now);
        sc
    }
}

/// `t` as text that reads back as exactly `t`: `fmt_num`'s short form where it does.
fn exact_text(t: f64) -> String {
    let short = crate::tf::fmt_num(t);
    if crate::decimal::parse_f64(&short) == Ok(t) {
        short
    } else {
        crate::decimal::num(t).to_string()
    }
}
