//! The edit loop of a handle: an edit becomes a request to the engine's
//! worker, the answer becomes pixels and panel; the watchdog's outcomes.

use super::*;
use crate::edit_loop::Effect;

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
            s.set_max(&end.to_string());
        }
    }
    let end = crate::decimal::parse_f64(&s.max()).unwrap_or(f64::INFINITY);
    if let Some(tf) = number("fault_time").map(|v| v.clamp(0.0, end)) {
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

pub(super) fn parent_width(canvas: &HtmlCanvasElement) -> f64 {
    canvas
        .parent_element()
        .map(|p| p.client_width())
        .unwrap_or(600)
        .max(200) as f64
}

/// A plot's height in CSS px (widget.css gives `.ftc-layers` the same).
fn plot_css_height(dom: &Dom) -> f64 {
    if dom.opts.compact {
        200.0
    } else {
        260.0
    }
}

/// The device-pixel size a canvas is drawn at: its container's width (as the
/// resize observer last saw it), a fixed height.
pub(super) fn canvas_size(dom: &Dom, st: &State, i: usize, dpr: f64) -> (u32, u32) {
    let parent_w = match st.widths.get(i) {
        Some(&w) => w,
        None => parent_width(&dom.canvases[i].1.shown()),
    };
    let css_h = plot_css_height(dom);
    (
        (parent_w * dpr).round() as u32,
        (css_h * dpr).round() as u32,
    )
}

/// A canvas that the browser cannot transfer: the page draws it, always.
pub(super) const PAGE_DRAWS: u32 = u32::MAX;

/// Sends a request of the handle's that may draw, with its canvases where the
/// worker does not hold them yet ([`attach`]); returns its sequence number.
pub(super) fn post_with_canvases(dom: &Dom, msg: &Request) -> Option<u32> {
    let targets = attach(dom);
    engine::post_with(msg, Attached { targets, ..Attached::default() })
}

/// Transfers the handle's canvases to the current worker where they are not
/// its own yet: the request's targets, by plot index. A canvas already transferred to an
/// earlier (terminated) worker keeps showing its last picture, stale; a new
/// canvas, hidden until the worker first draws it ([`placed`]), is transferred
/// instead. Where the browser has no `transferControlToOffscreen`, the canvas
/// keeps drawing the worker's bitmaps ([`blit`]).
fn attach(dom: &Dom) -> Vec<(u32, web_sys::OffscreenCanvas)> {
    let mut targets = Vec::new();
    let generation = engine::generation();
    if generation == 0 {
        return targets;
    }
    for (i, (_, plot)) in dom.canvases.iter().enumerate() {
        let owner = plot.worker.get();
        if owner == generation || owner == PAGE_DRAWS {
            continue;
        }
        let canvas = if owner == 0 {
            plot.shown()
        } else {
            if let Some(old) = plot.pending.borrow_mut().take() {
                old.remove();
            }
            let c: HtmlCanvasElement = el(&document(), "canvas", "").unchecked_into();
            c.set_attribute("aria-hidden", "true").ok();
            let _ = c.style().set_property("display", "none");
            let _ = plot.shown().after_with_node_1(&c);
            *plot.pending.borrow_mut() = Some(c.clone());
            c
        };
        match canvas.transfer_control_to_offscreen() {
            Ok(off) => {
                targets.push((i as u32, off));
                plot.worker.set(generation);
            }
            Err(_) => {
                // The page draws this plot from now on, on a canvas of its own.
                show_pending(plot);
                plot.worker.set(PAGE_DRAWS);
            }
        }
    }
    targets
}

/// The plot's pending canvas, if any, takes the place of the one on the page.
/// (The viewport observer watches the plot's container, not the canvas.)
fn show_pending(plot: &PlotCanvas) {
    let Some(new) = plot.pending.borrow_mut().take() else {
        return;
    };
    let _ = new.style().remove_property("display");
    plot.shown().remove();
    *plot.canvas.borrow_mut() = new;
}

/// The plots the worker drew on their canvases (`[index, …]`): a new canvas
/// takes the place of the old one. Their CSS size is widget.css's (the
/// container's width, the plots' height), which the worker draws at: nothing
/// is written per answer.
pub(super) fn placed(dom: &Dom, drawn: &[u32]) {
    for &i in drawn {
        if let Some((_, plot)) = dom.canvases.get(i as usize) {
            show_pending(plot);
        }
    }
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
        Reply::Hover { handle, text } => on_hover_reply(handle as usize, &text),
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
            .set_attribute("data-worker-ms", &format!("{work_ms:.2}"))
            .ok();
        dom.host
            .set_attribute("data-simulate-ms", &format!("{simulate_ms:.2}"))
            .ok();
        dom.host
            .set_attribute("data-frame-ms", &format!("{:.2}", end - start))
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

/// The device-pixel ratio plots are drawn at (at least 1).
pub(super) fn device_pixel_ratio() -> f64 {
    web_sys::window()
        .map(|w| w.device_pixel_ratio())
        .unwrap_or(1.0)
        .max(1.0)
}

/// The share of a plot's area in the viewport from which a preview draws it.
pub(super) const IN_VIEW: f64 = 0.1;

/// The plots a request asks the worker for: `[[figure key, width, height,
/// hidden]]`, sizes in device pixels; hidden, for a preview, under a tenth in
/// the viewport, for a live frame, out of it.
pub(super) fn plot_request(dom: &Dom, st: &State, dpr: f64) -> Vec<PlotAsk> {
    let mut plots = Vec::new();
    for (i, (fig, _)) in dom.canvases.iter().enumerate() {
        let (w, h) = canvas_size(dom, st, i, dpr);
        let share = st.in_view.get(i).copied().unwrap_or(1.0);
        let hidden = if st.live.is_some() {
            share <= 0.0
        } else {
            share < IN_VIEW
        };
        let view = st.views.get(i).copied().unwrap_or(crate::figure::WHOLE);
        plots.push(PlotAsk { key: fig.key().to_string(), w, h, hidden, view });
    }
    plots
}

/// Frees the bitmaps of an answer that is not shown (a bitmap holds its pixels
/// until it is closed or collected).
pub(super) fn close_bitmaps(bitmaps: Vec<(u32, web_sys::ImageBitmap)>) {
    for (_, b) in bitmaps {
        b.close();
    }
}

/// Puts an answer's bitmaps (by plot index) on the plots.
pub(super) fn show_bitmaps(dom: &Dom, bitmaps: Vec<(u32, web_sys::ImageBitmap)>) {
    let dpr = device_pixel_ratio();
    for (i, bitmap) in bitmaps {
        match dom.canvases.get(i as usize) {
            // A transferred canvas is drawn by its worker only.
            Some((_, plot)) if matches!(plot.worker.get(), 0 | PAGE_DRAWS) => {
                blit(dom, &plot.shown(), &bitmap, dpr)
            }
            _ => bitmap.close(),
        }
    }
}

/// Hands a bitmap from the worker to a canvas of the page, resizing the
/// canvas to it, and frees the bitmap. The canvas holds an opaque "2d"
/// context, so that anyone can read its pixels as a plot's are usually read
/// (`getContext("2d").getImageData`: measurements from outside, extensions,
/// tests); a "bitmaprenderer" context would save one copy of the bitmap, but
/// `getContext("2d")` on it is null.
pub(super) fn blit(dom: &Dom, canvas: &HtmlCanvasElement, bitmap: &web_sys::ImageBitmap, dpr: f64) {
    let (w, h) = (bitmap.width(), bitmap.height());
    if canvas.width() != w || canvas.height() != h {
        canvas.set_width(w);
        canvas.set_height(h);
        let style = canvas.style();
        let _ = style.set_property("width", &format!("{}px", (w as f64 / dpr).round()));
        let css_h = plot_css_height(dom);
        let _ = style.set_property("height", &format!("{css_h}px"));
    }
    let opts = super::protocol::opaque_context_options();
    let ctx = canvas
        .get_context_with_context_options("2d", &opts)
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into::<web_sys::CanvasRenderingContext2d>().ok());
    if let Some(ctx) = ctx {
        let _ = ctx.draw_image_with_image_bitmap(bitmap, 0.0, 0.0);
    }
    bitmap.close();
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

/// The values of the frequency view at the pointer's ω: the plot's left edge is
/// its margin and label area (8 + 56 CSS px), its right edge 8 px from the side,
/// ω logarithmic between (as draw_bode lays it out). The worker holds the view's
/// data and answers with the lines to show; one question is in flight at a time.
pub(super) fn on_plot_hover(id: usize, fig: Figure, index: usize, x: f64, width: f64, tip: &Element) {
    with_instance(id, |_, st, id| {
        // The plotting area's edges in CSS px: the margin and label area on the
        // left (8 + 56), the margin on the right (8 for the frequency view, 18 for
        // a time plot, whose last label is centred on the axis's end).
        let right_margin = if fig == Figure::Bode { 8.0 } else { TIME_RIGHT };
        let (left, right) = (PLOT_LEFT, width - right_margin);
        if !(right > left) || x < left || x > right {
            st.hover = None;
            tip.set_attribute("hidden", "").ok();
            return;
        }
        let frac = (x - left) / (right - left);
        let busy = st.hover.as_ref().is_some_and(|h| h.in_flight);
        st.hover = Some(Hover {
            tip: tip.clone(),
            fig,
            index,
            frac,
            in_flight: true,
            owed: busy,
        });
        if !busy {
            post_hover(id, st);
        }
    });
}

/// What the pointer, the wheel or a key does to a time plot's view, in shares of what it shows.
pub(super) enum ViewChange {
    /// By `factor` (below 1: in) about the share `at` of the plotting area.
    Zoom { at: f64, factor: f64 },
    /// By `by` widths of the view (above 0: later times).
    Pan { by: f64 },
    Whole,
    /// A drag begins at x (CSS px), moves to x in a plot `width` wide, ends.
    Grab(f64),
    Drag { x: f64, width: f64 },
    Release,
}

/// Where a plotting area begins, in CSS px from a plot's left edge (margin and labels).
const PLOT_LEFT: f64 = 64.0;
/// Where a time plot's plotting area ends, in CSS px from its right edge.
const TIME_RIGHT: f64 = 18.0;

/// The width of a time plot's plotting area, for the plot's `width` (CSS px).
fn time_area(width: f64) -> f64 {
    (width - PLOT_LEFT - TIME_RIGHT).max(1.0)
}

/// A time plot's share of the pointer's x (as on_plot_hover reads it).
pub(super) fn plot_share(x: f64, width: f64) -> f64 {
    ((x - PLOT_LEFT) / time_area(width)).clamp(0.0, 1.0)
}

/// Zooms or pans time plot `i` and redraws it (no run: the samples are there).
/// Live mode's window scrolls on its own and keeps no zoom.
pub(super) fn on_view(id: usize, i: usize, change: ViewChange) {
    with_instance(id, |_, st, id| change_view(st, id, i, change));
}

fn change_view(st: &mut State, id: usize, i: usize, change: ViewChange) {
    let change = match change {
        ViewChange::Grab(x) => return st.drag = Some((i, x)),
        ViewChange::Release => return st.drag = None,
        // A drag pans by the pointer's move.
        ViewChange::Drag { x, width } => match &mut st.drag {
            Some((j, last)) if *j == i => {
                let by = (*last - x) / time_area(width);
                *last = x;
                ViewChange::Pan { by }
            }
            _ => return,
        },
        c => c,
    };
    if st.live.is_some() {
        return;
    }
    if st.views.len() <= i {
        st.views.resize(i + 1, crate::figure::WHOLE);
    }
    let (a, b) = st.views[i];
    let w = b - a;
    let next = crate::figure::clamp_view(match change {
        ViewChange::Zoom { at, factor } => {
            let w2 = (w * factor).clamp(crate::figure::NARROWEST, 1.0);
            let from = a + at * (w - w2);
            (from, from + w2)
        }
        ViewChange::Pan { by } => (a + by * w, b + by * w),
        _ => crate::figure::WHOLE,
    });
    if next != st.views[i] {
        st.views[i] = next;
        schedule(st, id, false);
        // The readout under a still pointer follows the view.
        if let Some(h) = st.hover.as_mut().filter(|h| h.index == i) {
            if h.in_flight {
                h.owed = true;
            } else {
                h.in_flight = true;
                post_hover(id, st);
            }
        }
    }
}


/// The pointer left the frequency view.
pub(super) fn on_plot_leave(id: usize, tip: &Element) {
    with_instance(id, |_, st, _| st.hover = None);
    tip.set_attribute("hidden", "").ok();
}

/// Asks the worker for the values under the pointer (`st.hover`), in the plot's view.
fn post_hover(id: usize, st: &State) {
    let Some(h) = &st.hover else { return };
    let view = st.views.get(h.index).copied().unwrap_or(crate::figure::WHOLE);
    engine::post(&Request::Hover { handle: id as u32, plot: h.fig.key().to_string(), frac: h.frac, view });
}

/// The worker's lines for the pointer's ω.
fn on_hover_reply(id: usize, text: &str) {
    with_instance(id, |_, st, id| {
        let Some(h) = &mut st.hover else { return };
        if text.is_empty() {
            h.tip.set_attribute("hidden", "").ok();
        } else {
            h.tip.set_text_content(Some(text));
            h.tip.remove_attribute("hidden").ok();
        }
        h.in_flight = std::mem::take(&mut h.owed);
        if h.in_flight {
            post_hover(id, st);
        }
    });
}
