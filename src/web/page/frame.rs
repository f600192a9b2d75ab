//! The edit loop of a handle: an edit becomes a request to the engine's
//! worker, the answer becomes pixels and panel; the watchdog's outcomes.

use super::*;
use crate::edit_loop::Effect;
use super::canvases::{close_bitmaps, device_pixel_ratio, placed, plot_request, post_with_canvases, show_bitmaps};

pub(super) fn on_edit(id: usize, field: &'static str, commit: bool) {
    // A text field's change fires inside whatever moves the focus away from
    // it, a call on this handle included: it runs once that call is done.
    with_instance_soon(id, move |dom, st, id| {
        super::clock::cancel(dom, st);
        super::history::begin_edit(st);
        st.last_field = Some(field);
        if let Some(e) = dom.inputs.get(field) {
            st.texts.insert(field.to_string(), input_value(e));
        }
        // The slider follows typing once the edit is committed or its full run
        // answers (on_result): moving it relays out and repaints its field, which
        // cost each keystroke about a millisecond of the main thread.
        if commit {
            sync_slider(dom, st);
        }
        let more = st.edit.edit(commit);
        queue(id, &more);
        if commit {
            super::history::mark_commit(st);
            // The scenario is the user's own now: the menu no longer names a preset.
            if let Ok(Some(menu)) = dom.root.query_selector(".ftc-presets") {
                if let Ok(menu) = menu.dyn_into::<HtmlSelectElement>() {
                    menu.set_value("");
                }
            }
        }
    });
}

pub(super) fn on_slider(id: usize, value: &str, commit: bool) {
    let value = value.to_string();
    with_instance_soon(id, move |dom, st, id| edit_text(dom, st, id, "fault_time", &value, commit));
}

/// A control other than the field's input (a slider) sets its text: an edit
/// of the field, a preview while it moves and the full run once committed.
pub(super) fn edit_text(dom: &Dom, st: &mut State, id: usize, field: &'static str, value: &str, commit: bool) {
    super::clock::cancel(dom, st);
    super::history::begin_edit(st);
    st.last_field = Some(field);
    if let Some(e) = dom.inputs.get(field) {
        set_input_value(e, value);
    }
    st.texts.insert(field.into(), value.to_string());
    let more = st.edit.edit(commit);
    if commit {
        super::history::mark_commit(st);
    }
    queue(id, &more);
}

/// Puts the fault-time slider at the texts' fault time, within their horizon,
/// where it is not there already. Numbers, not texts: the scenario reads " 5",
/// "5." and "1e1" as the slider cannot, and the slider holds a fault after the
/// horizon at its end.
pub(super) fn sync_slider(dom: &Dom, st: &State) {
    let Some(s) = &dom.slider else { return };
    let number = |f: &str| {
        st.texts
            .get(f)
            .and_then(|t| crate::decimal::parse_f64(t.trim()).ok())
            .filter(|v| v.is_finite())
    };
    if let Some(end) = number("t_end").filter(|&v| v > 0.0) {
        if crate::decimal::parse_f64(&s.max()).ok() != Some(end) {
            s.set_max(&crate::decimal::num(end).to_string());
        }
    }
    let end = crate::decimal::parse_f64(&s.max()).unwrap_or(f64::INFINITY);
    if let Some(tf) = number("fault_time").map(|v| crate::sort::clamp(v, 0.0, end)) {
        if s.value_as_number() != tf {
            s.set_value_as_number(tf);
        }
    }
}

/// Coalesces the edits of one event task into one request, sent as soon as
/// the task ends (a microtask, not the next animation frame: the worker
/// starts a frame earlier, and the page's frame does no work of ours).
pub(super) fn schedule(st: &mut State, id: usize, resimulate: bool) {
    let more = st.edit.schedule(resimulate);
    queue(id, &more);
}

/// Queues the frame the edit loop asks for, if it asks (the only effect of
/// scheduling, which needs no DOM).
pub(super) fn queue(id: usize, effects: &[Effect<HashMap<String, String>>]) {
    if effects.contains(&Effect::QueueFrame) {
        queue_frame(id);
    }
}

fn queue_frame(id: usize) {
    let cb = super::once(move || frame(id));
    if let Some(w) = web_sys::window() {
        w.queue_microtask(cb.unchecked_ref());
    }
}

/// Carries out the edit loop's effects (`crate::edit_loop`), in order. The
/// answer's own (showing it, dropping it), the watchdog's and a lost worker's
/// messages are their callers'.
fn apply(dom: &Dom, st: &mut State, id: usize, effects: Vec<Effect<HashMap<String, String>>>) {
    for e in effects {
        match e {
            Effect::QueueFrame => queue_frame(id),
            Effect::Post { texts, resimulate, preview } => {
                let dpr = device_pixel_ratio();
                let plots = plot_request(dom, st, dpr);
                let msg = Request::Run { handle: id as u32, texts, plots, dpr, resimulate, preview, goal: dom.opts.goal.clone() };
                let more = st.edit.posted(post_with_canvases(dom, &msg));
                apply(dom, st, id, more);
            }
            Effect::Watch(seq) => engine::watch(id, seq),
            Effect::Busy(b) => {
                dom.host.set_attribute("data-busy", if b { "1" } else { "0" }).ok();
            }
            Effect::ArmRest(edits) => refine_after_rest(id, edits),
            Effect::Previewed => count(dom, "data-previews"),
            Effect::Completed => count_frame(dom),
            Effect::CannotStart => {
                dom.status.set_text_content(Some("The simulator could not start: this browser may not run module workers."));
            }
            Effect::Show | Effect::Drop | Effect::TimedOut | Effect::Lost => {}
        }
    }
}

/// Sends the handle's texts to the engine, or marks them to be sent when the
/// request in flight answers.
pub(super) fn frame(id: usize) {
    with_instance(id, |dom, st, id| {
        let effects = st.edit.frame(&st.texts);
        apply(dom, st, id, effects);
    });
}

/// A message from the engine's worker.
pub(super) fn on_reply(reply: Reply, seq: u32, att: Attached) {
    match reply {
        Reply::Result { handle, payload, drawn, stride, work_ms, simulate_ms } => on_result(
            handle as usize,
            seq,
            Answer { payload, drawn, stride, work_ms, simulate_ms, bitmaps: att.bitmaps },
        ),
        Reply::Roots { handle, roots } => with_instance(handle as usize, |dom, st, _| super::pzmap::refresh(dom, st, &roots)),
        Reply::Live { handle, .. } => super::clock::on_live_reply(handle as usize, reply, att.bitmaps),
        Reply::Hover { handle, text } => super::pointer::on_hover_reply(handle as usize, &text),
        Reply::Csv { handle } => with_instance(handle as usize, |dom, st, _| {
            if st.csv_wanted.take().is_some() {
                let Some(blob) = att.blob else {
                    dom.status.set_text_content(Some(
                        "Nothing to export yet: no run has finished since the simulator restarted.",
                    ));
                    return;
                };
                download_blob(&blob, "ftc-traces.csv");
                if st.stale {
                    dom.status.set_text_content(Some(
                        "The CSV holds the last run that simulated: the inputs have changed since (the plots are stale).",
                    ));
                }
            }
        }),
        Reply::Script { handle, format, text } => with_instance(handle as usize, |dom, _, _| {
            // Beside the export buttons (the full page has them), else on the status line.
            let note = dom.root.query_selector(".ftc-export-note").ok().flatten();
            let say = |m: &str| note.as_ref().unwrap_or(&dom.status).set_text_content(Some(m));
            match text {
                Err(e) => say(&format!("No script: {e}")),
                Ok(text) => {
                    say("");
                    if format == ScriptFormat::Matlab {
                        download_text(&text, "text/plain", "ftc_loop_script.m")
                    } else {
                        download_text(&text, "text/x-python", "ftc_loop.py")
                    }
                }
            }
        }),
        Reply::SweepPlan { .. } | Reply::SweepDraw { .. } | Reply::SweepOpen { .. } => super::sweep::on_reply(reply, seq, att),
        Reply::SweepPoints { .. } => {}
        Reply::Panic { message } => {
            engine::restart();
            show_status_everywhere(&format!(
                "Something went wrong inside the simulator ({message}). Edit any field to try again."
            ));
        }
    }
}

/// A run's answer, as `on_result` reads it.
pub(super) struct Answer {
    payload: Option<Payload>,
    drawn: Vec<u32>,
    stride: u32,
    work_ms: f64,
    simulate_ms: f64,
    bitmaps: Vec<(u32, web_sys::ImageBitmap)>,
}

pub(super) fn on_result(id: usize, seq: u32, data: Answer) {
    let Answer { payload, drawn, stride, work_ms, simulate_ms, bitmaps } = data;
    with_instance(id, move |dom, st, id| {
        // The worker drew these on the page's canvases whether the answer is shown or not.
        placed(dom, &drawn);
        // A preview (every k-th sample) answers for the plots; the panel below
        // them (metrics, block table, pole-zero maps) waits for the full run.
        let preview = stride > 1;
        let effects = st.edit.answer(seq, preview);
        if effects.first() != Some(&Effect::Show) {
            close_bitmaps(bitmaps); // an answer to an abandoned request
            return;
        }
        let start = perf_now();
        if let Some(payload) = payload {
            // Messages and warnings are rewritten only when they change: a drag of
            // the fault time changes the plots and metrics, not the notes.
            // A key written by hand: Debug formatting would cost the wasm its
            // machinery (escapes, maps' and structs' builders).
            let mut notes_key = String::new();
            let mut put = |s: &str| {
                notes_key.push_str(s);
                notes_key.push('\u{1}');
            };
            match &payload {
                Payload::Ok(panel) => panel.warnings.iter().for_each(|w| {
                    put(&w.field);
                    put(&w.message);
                }),
                Payload::Errors(errs) => {
                    // The marks depend on the texts too.
                    for f in FIELDS.iter() {
                        put(st.texts.get(*f).map_or("", String::as_str));
                    }
                    for e in errs {
                        put(&e.field);
                        put(&e.message);
                        let (a, b) = e.span.unwrap_or((usize::MAX, 0));
                        put(&a.to_string());
                        put(&b.to_string());
                    }
                }
            }
            let rewrite = notes_key != st.notes_key;
            if rewrite {
                clear_messages(dom);
                st.notes_key = notes_key;
            }
            match payload {
                Payload::Ok(panel) => {
                    st.stale = false;
                    st.simulated = true;
                    st.good_texts = st.edit.sent.clone();
                    show_design(dom, st, &panel, rewrite, preview);
                    if !preview {
                        sync_slider(dom, st);
                    }
                    if let (Some(line), Some(g)) = (&dom.goal, &panel.goal) {
                        super::panel::show_goal(dom, line, g);
                    }
                }
                Payload::Errors(errs) => {
                    st.stale = true;
                    if let Some(line) = &dom.goal {
                        super::panel::goal_unchecked(dom, line, "the inputs have an error");
                    }
                    if rewrite {
                        show_errors(dom, st, &errs);
                    }
                }
            }
            super::panel::mark_echoes(dom, st);
        }
        // While live, the live frames own the plots.
        if st.live.is_none() {
            show_bitmaps(dom, bitmaps);
        } else {
            close_bitmaps(bitmaps);
        }
        dom.root
            .class_list()
            .toggle_with_force("ftc-stale", st.stale)
            .ok();
        let end = perf_now();
        dom.host
            .set_attribute("data-worker-ms", &crate::decimal::fixed(work_ms, 2).to_string())
            .ok();
        dom.host
            .set_attribute("data-simulate-ms", &crate::decimal::fixed(simulate_ms, 2).to_string())
            .ok();
        dom.host
            .set_attribute("data-frame-ms", &crate::decimal::fixed(end - start, 2).to_string())
            .ok();
        // A preview is followed by the full run once the input rests; only full
        // answers count as frames (tests and benchmarks wait on them). The
        // metrics are a full run's: behind the plots from a preview on, until a
        // full run answers (an error or a timeout in between keeps them behind).
        dom.root
            .class_list()
            .toggle_with_force("ftc-preview", preview)
            .ok();
        if preview {
            dom.root.class_list().add_1("ftc-metrics-behind").ok();
        } else if st.simulated && !st.stale {
            dom.root.class_list().remove_1("ftc-metrics-behind").ok();
        }
        // The rest timer, the counts, the edits that waited; then data-busy,
        // 0 once nothing more is asked or on its way (tests wait for it).
        for e in effects.into_iter().skip(1) {
            // Every answer, with a payload or not (a redraw after a resize), may be
            // the one that closes a committed edit's history entry.
            if matches!(e, Effect::Busy(_)) && dom.opts.full {
                url_soon(st, id);
            }
            apply(dom, st, id, vec![e]);
        }
    });
}

/// Whether handle `id` still waits for request `seq` (the watchdog asks).
pub(super) fn still_waiting(id: usize, seq: u32) -> bool {
    let mut waiting = false;
    with_instance(id, |_, st, _| waiting = st.edit.in_flight == Some(seq));
    waiting
}

/// The worker is gone, and with it every request it held: each handle that
/// was waiting, or had edits pending, asks the next worker again.
pub(super) fn on_worker_lost(why: &str) {
    super::sweep::on_engine_lost();
    let n = REGISTRY.with(|r| r.borrow().len());
    for id in 0..n {
        with_instance(id, |dom, st, id| {
            // A live run lived in the worker: it is gone, and so are hover questions.
            super::clock::cancel(dom, st);
            st.hover = None;
            dom.root.class_list().remove_1("ftc-preview").ok();
            let effects = st.edit.worker_lost(!why.is_empty());
            if effects.contains(&Effect::Lost) {
                dom.status
                    .set_text_content(Some(&format!("{why}; edit any field to try again.")));
                st.notes_key.clear();
            }
            queue(id, &effects);
        });
    }
}

/// The request of handle `id` took longer than the budget: its plots stay,
/// marked stale, and the field edited last says so.
pub(super) fn on_timeout(id: usize) {
    with_instance(id, |dom, st, id| {
        let effects = st.edit.timeout();
        if effects.is_empty() {
            return;
        }
        st.stale = true;
        // Not refining any more: the preview's note goes, the metrics stay behind.
        dom.root.class_list().remove_1("ftc-preview").ok();
        if let Some(line) = &dom.goal {
            super::panel::goal_unchecked(dom, line, "the run took too long");
        }
        st.notes_key.clear();
        // data-busy 0; edits made while it ran are new texts, sent to the next worker.
        apply(dom, st, id, effects);
        dom.root
            .class_list()
            .toggle_with_force("ftc-stale", true)
            .ok();
        clear_messages(dom);
        let msg = format!(
            "this took too long (over {} s) and was stopped: try a larger sample step, a shorter horizon or a \
             simpler expression",
            engine::BUDGET_MS / 1000
        );
        // Loaded from a link, nothing was edited: the sample step sets the cost.
        let field = st.last_field.unwrap_or("dt");
        let target = dom.messages.get(field);
        match target {
            Some(m) => {
                append(m, &text(&document(), "div", "ftc-error", &msg));
                if let Some(i) = dom.inputs.get(field) {
                    i.set_attribute("aria-invalid", "true").ok();
                }
            }
            None => dom
                .status
                .set_text_content(Some(&format!("The simulation {msg}."))),
        }
        count_frame(dom);
    });
}

pub(super) fn show_status_everywhere(msg: &str) {
    web_sys::console::error_1(&msg.into());
    if let Ok(list) = document().query_selector_all(".ftc-status") {
        for i in 0..list.length() {
            if let Some(n) = list.item(i) {
                n.set_text_content(Some(msg));
            }
        }
    }
}

/// One more answer shown (a result or the watchdog's word): tests and
/// benchmarks wait on the handle's `data-frames`.
fn count_frame(dom: &Dom) {
    count(dom, "data-frames");
}

fn count(dom: &Dom, attr: &str) {
    let n = dom
        .host
        .get_attribute(attr)
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(0);
    dom.host.set_attribute(attr, &(n + 1).to_string()).ok();
}

/// How long an input must rest before a preview is refined to the full dt.
const REST_MS: i32 = 150;

/// Asks for the full run when no edit came within [`REST_MS`] of edit `edits`.
fn refine_after_rest(id: usize, edits: u32) {
    let cb = super::once(move || {
        with_instance(id, |dom, st, id| {
            let effects = st.edit.rest(edits);
            apply(dom, st, id, effects);
        })
    });
    if let Some(w) = web_sys::window() {
        let _ =
            w.set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), REST_MS);
    }
}
