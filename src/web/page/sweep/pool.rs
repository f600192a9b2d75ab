//! The sweep's pool of workers: each holds a chunk of points, has the
//! engine's budget per point (five times that for its first, which loads the
//! module), and is replaced when a point runs past it.

use super::*;

/// Points a pool worker is given at once: few enough that a cancelled sweep
/// or a slow point holds little work, many enough that messages cost little.
pub(super) const CHUNK: u64 = 8;
/// One pool worker and the points it holds: `next` is the one it runs now.
pub(super) struct Slot {
    pub(super) worker: Worker,
    held: Option<(u64, u64)>,
    /// Which arming of its watchdog is current.
    armed: u32,
    /// It has answered: its module is loaded and its sweep built.
    warm: bool,
    /// Its message handler, dropped with it.
    _on_message: Closure<dyn FnMut(MessageEvent)>,
}

/// Pool worker `k` of run `run_id`, with its handler.
pub(super) fn new_slot(k: usize, run_id: u32) -> Option<Slot> {
    let worker = engine::new_worker()?;
    let on_message = Closure::<dyn FnMut(MessageEvent)>::new(move |e: MessageEvent| on_points(run_id, k, e.data()));
    worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
    // A worker that cannot load (or traps) would fail each point after its
    // budget: the sweep stops at once instead.
    let on_error = super::once(move || {
        if RUN_ID.with(|n| n.get()) == run_id {
            stop("The sweep stopped: one of its workers failed to start or stopped unexpectedly.");
        }
    });
    worker.set_onerror(Some(on_error.unchecked_ref()));
    Some(Slot { worker, held: None, armed: 0, warm: false, _on_message: on_message })
}

/// Gives worker `k` its next chunk, if any is left.
pub(super) fn hand_out(run: &mut Run, k: usize, run_id: u32) {
    let Some(&(a, b)) = run.todo.first() else {
        run.slots[k].held = None;
        return;
    };
    let end = (a + CHUNK).min(b);
    if end == b {
        run.todo.remove(0);
    } else {
        run.todo[0].0 = end;
    }
    let (msg, transfer) = protocol::encode(&Request::SweepPoints { ask: run.ask.clone(), start: a, end }, run_id, Attached::default());
    let slot = &mut run.slots[k];
    slot.held = Some((a, end));
    let _ = slot.worker.post_message_with_transfer(&msg, &transfer);
    arm(slot, k, run_id);
}

/// The budget of the point a worker runs: the engine's, five times that for
/// a fresh worker's first point, which also loads and compiles the module.
fn budget_ms(slot: &Slot) -> i32 {
    engine::BUDGET_MS * if slot.warm { 1 } else { 5 }
}

/// The point a worker runs has its budget from its start.
fn arm(slot: &mut Slot, k: usize, run_id: u32) {
    slot.armed += 1;
    let armed = slot.armed;
    let budget = budget_ms(slot);
    let cb = super::once(move || on_timeout(run_id, k, armed));
    if let Some(w) = web_sys::window() {
        let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), budget);
    }
}

fn on_timeout(run_id: u32, k: usize, armed: u32) {
    if RUN_ID.with(|n| n.get()) != run_id {
        return;
    }
    RUN.with(|r| {
        let mut r = r.borrow_mut();
        let Some(run) = r.as_mut() else { return };
        let Some(slot) = run.slots.get_mut(k) else { return };
        let Some((a, b)) = slot.held.filter(|_| slot.armed == armed) else { return };
        // The point at `a` ran past its budget: it fails, the rest of the chunk
        // goes back to the queue, and a fresh worker takes the slot.
        slot.worker.terminate();
        let secs = budget_ms(slot) as f64 / 1000.0;
        record(run, a, Err(format!("the point took longer than {} s: the page gave up on it", crate::decimal::num(secs))));
        if a + 1 < b {
            run.todo.insert(0, (a + 1, b));
        }
        match new_slot(k, run_id) {
            Some(s) => {
                run.slots[k] = s;
                hand_out(run, k, run_id);
            }
            None => run.slots[k].held = None,
        }
    });
    after_progress();
}

fn record(run: &mut Run, i: u64, v: Result<Option<f64>, String>) {
    let Some(slot) = run.values.get_mut(i as usize) else { return };
    match v {
        Ok(x) => *slot = x,
        Err(e) => run.failed.push((i, e)),
    }
    run.done += 1;
}

/// A pool worker's points.
fn on_points(run_id: u32, k: usize, data: JsValue) {
    if RUN_ID.with(|n| n.get()) != run_id {
        return;
    }
    let (start, values) = match protocol::decode::<Reply>(&data) {
        Some((Reply::SweepPoints { start, values }, _, _)) => (start, values),
        Some((Reply::Panic { message }, _, _)) => return stop(&format!("The sweep stopped: a worker failed ({message}).")),
        _ => return,
    };
    RUN.with(|r| {
        let mut r = r.borrow_mut();
        let Some(run) = r.as_mut() else { return };
        let count = values.len() as u64;
        for (j, v) in values.into_iter().enumerate() {
            record(run, start + j as u64, v);
        }
        let Some(slot) = run.slots.get_mut(k) else { return };
        slot.warm = true;
        match slot.held {
            Some((a, b)) if a == start => {
                let next = start + count;
                if next >= b {
                    hand_out(run, k, run_id);
                } else {
                    slot.held = Some((next, b));
                    arm(slot, k, run_id);
                }
            }
            _ => {}
        }
    });
    after_progress();
}
