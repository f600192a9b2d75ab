//! Live mode's messages in the worker: a live run per handle, stepped to
//! the page's clock, broken and repaired at the sample times the actions ask
//! for, and stopped into the scenario that replays it.

use super::{draw, now, plot_list, post, HANDLES};
use super::protocol::{Action, Attached, LiveOp, Reply};
use crate::design::Design;
use crate::scenario::Scenario;

/// Applies a live message's actions, each at its time; returns what could not be done.
fn apply_actions(l: &mut crate::simulate::Live, actions: &[(Action, f64)]) -> Vec<String> {
    let mut notes = Vec::new();
    for &(what, at) in actions {
        let done = match what {
            Action::Break => l.break_now(at),
            Action::Repair => l.repair_now(at),
        };
        if let Err(e) = done {
            notes.push(e.message);
        }
    }
    notes
}

/// A live run's messages: start (texts, window), frame (the clock's time and
/// the actions since the last frame), stop (answers with the texts of the
/// scenario that replays it), cancel.
pub(super) fn live(handle: u32, seq: u32, op: LiveOp) {
    let start = now();
    let mut error: Option<String> = None;
    let mut fatal = None;
    let mut full = false;
    let mut drawn = Vec::new();
    let (mut at, mut fault_time, mut repair_time) = (None, None, None);
    let mut texts = None;
    let mut bitmaps = Vec::new();
    let kind = op.name();
    HANDLES.with(|h| {
        let mut h = h.borrow_mut();
        let st = h.slot(handle);
        match op {
            LiveOp::Start { texts, window } => {
                let made = Scenario::from_texts(&texts)
                    .and_then(|sc| Design::build(&sc))
                    .map_err(|e| e.first().map(|e| e.to_string()).unwrap_or_default())
                    .and_then(|d| {
                        crate::simulate::Live::new(&d, window).map_err(|e| e.to_string())
                    });
                st.layers.forget();
                match made {
                    Ok(l) => st.live = Some((l, window)),
                    Err(e) => error = Some(e),
                }
            }
            LiveOp::Frame { t, actions, plots, dpr } => {
                let Some((l, window)) = &mut st.live else {
                    error = Some("no live run".into());
                    return;
                };
                let mut notes = apply_actions(l, &actions);
                if let Err(e) = l.advance(t) {
                    // The loop overflowed: the live run ends with the reason.
                    fatal = Some(e.message);
                    st.live = None;
                    return;
                }
                if l.full() {
                    notes.push(format!(
                        "the live run holds at most {} samples: Stop to keep it as a scenario",
                        crate::simulate::MAX_LIVE_SAMPLES
                    ));
                    full = true;
                }
                let plots = plot_list(&plots);
                let out = l.outcome(*window);
                let marks = l.marks();
                bitmaps = draw(&mut st.layers, &plots, dpr.max(1.0), false, &out, &marks, Some(l.now()));
                drawn = st.layers.take_placed();
                at = Some(l.now());
                fault_time = l.fault_time;
                repair_time = l.repair_time;
                if !notes.is_empty() {
                    error = Some(notes.join("; "));
                }
            }
            LiveOp::Stop { actions } => {
                // Actions clicked just before Stop are part of the run.
                if let Some((mut l, _)) = st.live.take() {
                    let notes = apply_actions(&mut l, &actions);
                    if !notes.is_empty() {
                        error = Some(notes.join("; "));
                    }
                    match l.scenario() {
                        Ok(sc) => {
                            texts = Some(
                                ["fault_time", "repair_time", "t_end"]
                                    .iter()
                                    .map(|f| (f.to_string(), sc.get(f)))
                                    .collect(),
                            );
                        }
                        Err(e) => error = Some(e.to_string()),
                    }
                }
                // The batch run that follows redraws every plot, both layers.
                st.layers.forget();
            }
            LiveOp::Cancel => {
                st.live = None;
                st.layers.forget();
            }
        }
    });
    let reply = Reply::Live {
        handle,
        op: kind,
        error,
        fatal,
        full,
        drawn,
        now: at,
        fault_time,
        repair_time,
        work_ms: now() - start,
        texts,
    };
    // At once, not when the pictures are shown: the page's clock asks for the
    // next frame on this answer, and waiting would halve the frame rate.
    post(&reply, seq, Attached { bitmaps, ..Attached::default() });
}
