//! Which runs a scenario takes: the linear runs or the hybrid one, and
//! whether a coarser run may stand in for the full one while an edit is
//! under way (the page's preview). Decided here, once, for every front end.

use super::kernel::LINEAR_NOISE;
use super::{Outcome, System};
use crate::design::Design;

/// Whether the scenario's loop switches on its own state (the actuator
/// limit, a trigger, compensation switched on by the detector), so that its
/// runs go through `hybrid::run`. Noise is an input of the linear loop, and a
/// detector that only watches is a pass over the linear run, when each
/// sample interval holds at most one extremum of d̂.
pub(super) fn is_hybrid(design: &Design, sys: &System) -> bool {
    let sc = &design.scenario;
    if !LINEAR_NOISE && (sc.noise_rms > 0.0 || sc.detect_threshold.is_some()) {
        return true;
    }
    sc.u2_limit.is_some()
        || design.condition.is_some()
        || (sc.detect_threshold.is_some()
            && (sc.compensate == crate::scenario::Compensate::OnDetection
                || super::hybrid::pieces_for(sys, sc.dt) > 1))
}

/// Whether the loop decides anything by its state between samples: noise
/// (its sequence is tied to dt), an actuator limit, a detector, a trigger.
/// Neither a preview nor a live run takes such a loop.
pub(super) fn decides_between_samples(d: &Design) -> bool {
    let sc = &d.scenario;
    sc.noise_rms > 0.0 || sc.u2_limit.is_some() || sc.detect_threshold.is_some() || d.condition.is_some()
}

/// The run at display resolution while an input moves (issue 10): every k-th
/// sample of the scenario's dt, k the largest that keeps 2 samples per pixel
/// column of the widest plot. Each of those samples is exact (the same run at a
/// coarser step; every event still at its time). `None` where a preview saves
/// nothing or would differ in kind: noise (its sequence is tied to dt), a limit,
/// trigger or detector (decided between samples), a run
/// that fails or warns about its step at the coarse step (the full run decides).
pub fn simulate_preview(d: &Design, columns: u32) -> Option<Outcome> {
    let sc = &d.scenario;
    // Every reference sinusoid still sampled 4 times a period (past that the run
    // warns of aliasing on the step, which would drop the preview).
    let alias = (d.alias_free_step() / sc.dt).floor();
    let k = ((sc.samples().saturating_sub(1)) / (2 * columns.max(1) as usize))
        .min(if alias >= 1.0 { alias as usize } else { 1 });
    // The hybrid features decide by the state between samples (a trigger on a
    // brief excursion, a dwell, the limit): a preview could differ in kind.
    if k < 2 || decides_between_samples(d) {
        return None;
    }
    let mut coarse = d.clone();
    coarse.scenario.dt = sc.dt * k as f64;
    let mut out = super::simulate(&coarse).ok()?;
    // A warning of the coarse step changes what the run means; the one about
    // maxima between samples does not (a preview shows no metrics).
    if out.warnings.iter().any(|w| w.field == "dt" && !super::warns_of_sampled_maxima(w)) {
        return None;
    }
    // Said of the coarse step, which the user never typed: the full run says its own.
    out.warnings.retain(|w| !super::warns_of_sampled_maxima(w));
    out.stride = k;
    Some(out)
}
