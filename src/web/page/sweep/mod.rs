//! The sweep view of the full page: a map of one metric over one or two axes
//! of the scenario, typed as `ftc sweep --over` takes them. The engine's
//! worker checks the fields and draws the figure; the points run in a pool
//! of workers of their own (`navigator.hardwareConcurrency`, at most 8), a
//! chunk of points at a time, and the figure fills in as they arrive. Each
//! point has the engine's budget: one that runs past it fails with that
//! reason, its worker is replaced and the sweep goes on. Clicking a point
//! opens its scenario; the link carries the view's fields.

use super::protocol::{self, Attached, Reply, Request, SweepAsk};
use super::*;
use crate::sweep::view::Frame;
use crate::sweep::view::{self, Shape};
use web_sys::{MessageEvent, Worker};

mod map;
mod pool;
use map::{on_drawn, open_point, point_under, request_draw, say_point};
use pool::{hand_out, new_slot, Slot, CHUNK};

const MAX_WORKERS: usize = 8;

struct View {
    id: usize,
    section: Element,
    x: HtmlInputElement,
    y: HtmlInputElement,
    metric: HtmlSelectElement,
    messages: FieldMap<Element>,
    run: Element,
    cancel: Element,
    progress: Element,
    status: Element,
    readout: Element,
    canvas: HtmlCanvasElement,
}

/// A sweep that runs, or the last one that did.
struct Run {
    ask: SweepAsk,
    shape: Shape,
    values: Vec<Option<f64>>,
    failed: Vec<(u64, String)>,
    done: u64,
    /// Points not handed out yet, as ranges.
    todo: Vec<(u64, u64)>,
    slots: Vec<Slot>,
    started: f64,
    running: bool,
    draw_in_flight: bool,
    /// Points arrived since the figure in flight was asked for.
    draw_owed: bool,
    /// A redraw waits for its turn (`DRAW_EVERY_MS` after the last).
    draw_waiting: bool,
    last_draw: f64,
    /// The points done when the figure in flight was asked for.
    drawn_done: u64,
    /// How long the last figure took to come back.
    draw_ms: f64,
    /// The engine's sequence numbers of the check and of the figure in
    /// flight: an answer to another (an earlier Run's) is dropped.
    plan_seq: u32,
    draw_seq: u32,
    /// Started by a link (or Back): the URL already holds it.
    from_link: bool,
    frame: Option<Frame>,
}

/// The figure is redrawn at most this often while points arrive: the engine's
/// worker draws it on a core that the pool's workers would use.
const DRAW_EVERY_MS: f64 = 300.0;

const NOTHING_YET: &str = "Nothing to draw yet: ";

thread_local! {
    static VIEW: RefCell<Option<Rc<View>>> = const { RefCell::new(None) };
    static RUN: RefCell<Option<Run>> = const { RefCell::new(None) };
    /// Numbers runs: a reply of a cancelled run's worker is dropped.
    static RUN_ID: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

fn view() -> Option<Rc<View>> {
    VIEW.with(|v| v.borrow().clone())
}

fn input(doc: &Document, wrap: &Element, id: &str, label_text: &str, placeholder: &str) -> HtmlInputElement {
    let lab = text(doc, "label", "", label_text);
    lab.set_attribute("for", id).ok();
    append(wrap, &lab);
    let i = el(doc, "input", "");
    i.set_id(id);
    for (k, v) in [("type", "text"), ("spellcheck", "false"), ("autocomplete", "off"), ("placeholder", placeholder)] {
        i.set_attribute(k, v).ok();
    }
    append(wrap, &i);
    i.unchecked_into()
}

/// The view's section, closed until opened (or a link carries a sweep).
pub(super) fn build(doc: &Document, id: usize) -> Element {
    let section = el(doc, "details", "ftc-sweep");
    append(&section, &text(doc, "summary", "", "Sweep: a metric over one or two axes"));
    append(
        &section,
        &text(
            doc,
            "p",
            "ftc-hint",
            "A parameter or a numeric field, as ftc sweep --over takes it: k=0.5:1.5:41, tau=1e-3:1e-1:25:log, k=0.8,1,1.2. \
             Each point is the exact run of its scenario; click one to open it.",
        ),
    );
    let form = el(doc, "div", "ftc-inputs");
    let mut messages = FieldMap::new();
    let mut field = |key: &'static str, label_text: &str, placeholder: &str| {
        // A form per field, as the handle's fields are (fields.rs says why).
        let wrap = el(doc, "form", "ftc-field");
        wrap.set_attribute("method", "dialog").ok();
        wrap.set_attribute("data-field", key).ok();
        let i = input(doc, &wrap, &format!("ftc{id}-{key}"), label_text, placeholder);
        let msg = el(doc, "div", "ftc-msg");
        msg.set_attribute("aria-live", "polite").ok();
        append(&wrap, &msg);
        append(&form, &wrap);
        messages.insert(key, msg);
        i
    };
    let x = field("sweep_x", "First axis", "e.g. fault_time=1:19:37");
    let y = field("sweep_y", "Second axis (optional)", "e.g. severity=0:1:11");
    let wrap = el(doc, "form", "ftc-field");
    wrap.set_attribute("method", "dialog").ok();
    wrap.set_attribute("data-field", "sweep_metric").ok();
    let lab = text(doc, "label", "", "Metric");
    lab.set_attribute("for", &format!("ftc{id}-sweep_metric")).ok();
    append(&wrap, &lab);
    let metric: HtmlSelectElement = el(doc, "select", "").unchecked_into();
    metric.set_id(&format!("ftc{id}-sweep_metric"));
    for (name, meaning) in view::metric_names() {
        let o = text(doc, "option", "", &format!("{name}: {meaning}"));
        o.set_attribute("value", name).ok();
        append(&metric, &o);
    }
    append(&wrap, &metric);
    let msg = el(doc, "div", "ftc-msg");
    append(&wrap, &msg);
    messages.insert("sweep_metric", msg);
    append(&form, &wrap);
    append(&section, &form);
    // Enter in an axis starts the sweep, as the button does.
    listen(&form, "submit", move |e| {
        e.prevent_default();
        start(id, false);
    });

    let bar = el(doc, "div", "ftc-toolbar");
    let run = text(doc, "button", "", "Run sweep");
    let cancel = text(doc, "button", "", "Cancel");
    for b in [&run, &cancel] {
        b.set_attribute("type", "button").ok();
        append(&bar, b);
    }
    cancel.set_attribute("disabled", "").ok();
    let progress = el(doc, "progress", "");
    progress.set_attribute("max", "1").ok();
    progress.set_attribute("value", "0").ok();
    progress.set_attribute("aria-label", "Sweep progress").ok();
    append(&bar, &progress);
    let status = el(doc, "span", "ftc-sweep-status");
    status.set_attribute("role", "status").ok();
    append(&bar, &status);
    append(&section, &bar);
    let figure = el(doc, "figure", "ftc-sweep-plot");
    let canvas: HtmlCanvasElement = el(doc, "canvas", "").unchecked_into();
    canvas.set_attribute("role", "img").ok();
    canvas.set_attribute("aria-label", "The sweep's figure").ok();
    append(&figure, &canvas);
    let readout = el(doc, "p", "ftc-sweep-readout");
    readout.set_attribute("role", "status").ok();
    append(&figure, &readout);
    append(&section, &figure);

    let v = Rc::new(View {
        id,
        section: section.clone(),
        x,
        y,
        metric,
        messages,
        run: run.clone(),
        cancel: cancel.clone(),
        progress,
        status,
        readout,
        canvas: canvas.clone(),
    });
    VIEW.with(|slot| *slot.borrow_mut() = Some(v));
    listen(&run, "click", move |_| start(id, false));
    listen(&cancel, "click", |_| stop("Cancelled."));
    listen(&canvas, "pointermove", |e| {
        if let Some(i) = e.dyn_ref::<web_sys::MouseEvent>().and_then(point_under) {
            say_point(i, "");
        }
    });
    listen(&canvas, "click", |e| {
        if let Some(i) = e.dyn_ref::<web_sys::MouseEvent>().and_then(point_under) {
            open_point(i);
        }
    });
    section
}

/// The view's fields, for the link.
pub(super) fn link_part() -> String {
    // The sweep that ran (or runs), not the fields as they are being typed.
    RUN.with(|r| r.borrow().as_ref().map(|run| view::to_fragment(&run.ask.x, &run.ask.y, &run.ask.metric)))
        .unwrap_or_default()
}

/// Fills the view from a link's fields and runs the sweep they describe.
pub(super) fn restore(fields: &[(&'static str, String)]) {
    let Some(v) = view() else { return };
    if !fields.iter().any(|(f, _)| *f == "sweep_x") {
        return;
    }
    let get = |k: &str| fields.iter().find(|(f, _)| *f == k).map(|(_, v)| v.clone()).unwrap_or_default();
    // Back and Forward restore the link too: a sweep already shown is not run again.
    let metric = get("sweep_metric");
    let same = v.x.value() == get("sweep_x") && v.y.value() == get("sweep_y") && (metric.is_empty() || v.metric.value() == metric);
    if same && RUN.with(|r| r.borrow().is_some()) {
        return;
    }
    v.x.set_value(&get("sweep_x"));
    v.y.set_value(&get("sweep_y"));
    // A link without a metric (or with one this page does not know) maps the first.
    v.metric.set_value(&metric);
    if metric.is_empty() || v.metric.value() != metric {
        v.metric.set_selected_index(0);
    }
    v.section.set_attribute("open", "").ok();
    // After the scenario's own texts are in (the link set them first).
    let id = v.id;
    let cb = super::once(move || start(id, true));
    if let Some(w) = web_sys::window() {
        let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), 0);
    }
}

fn clear_messages(v: &View) {
    for m in v.messages.values() {
        m.set_text_content(None);
    }
}

/// Run: the engine's worker checks the fields first (`on_plan`).
fn start(id: usize, from_link: bool) {
    let Some(v) = view() else { return };
    stop("");
    clear_messages(&v);
    v.readout.set_text_content(None);
    v.section.remove_attribute("data-sweep-done").ok();
    // No second Run until this one is checked.
    v.run.set_attribute("disabled", "").ok();
    let mut texts = None;
    with_instance(id, |_, st, _| texts = Some(st.texts.clone()));
    let Some(texts) = texts else { return };
    let ask = SweepAsk { texts, x: v.x.value(), y: v.y.value(), metric: v.metric.value() };
    v.status.set_text_content(Some("Checking the sweep…"));
    RUN.with(|r| {
        *r.borrow_mut() = Some(Run {
            ask: ask.clone(),
            shape: Shape::default(),
            values: vec![],
            failed: vec![],
            done: 0,
            todo: vec![],
            slots: vec![],
            started: perf_now(),
            running: false,
            draw_in_flight: false,
            draw_owed: false,
            draw_waiting: false,
            last_draw: 0.0,
            drawn_done: 0,
            draw_ms: 0.0,
            plan_seq: 0,
            draw_seq: 0,
            from_link,
            frame: None,
        })
    });
    match engine::post(&Request::SweepPlan { handle: id as u32, ask }) {
        Some(seq) => RUN.with(|r| r.borrow_mut().as_mut().map(|run| run.plan_seq = seq)).unwrap_or(()),
        None => stop("The simulator could not start: this browser may not run module workers."),
    }
}

/// The engine's worker was replaced: what it held for the sweep is lost.
pub(super) fn on_engine_lost() {
    let checking = RUN.with(|r| {
        let mut r = r.borrow_mut();
        let run = r.as_mut()?;
        run.draw_in_flight = false;
        Some(run.shape.axes.is_empty())
    });
    match checking {
        Some(true) => stop("The simulator restarted before the sweep was checked: press Run sweep again."),
        Some(false) => request_draw(),
        None => {}
    }
}

/// Stops the pool (its workers are terminated: a point in progress stops too).
fn stop(why: &str) {
    RUN.with(|r| {
        if let Some(run) = r.borrow_mut().as_mut() {
            for s in run.slots.drain(..) {
                s.worker.terminate();
            }
            run.todo.clear();
            run.running = false;
        }
    });
    RUN_ID.with(|n| n.set(n.get() + 1));
    if let Some(v) = view() {
        v.cancel.set_attribute("disabled", "").ok();
        v.run.remove_attribute("disabled").ok();
        if !why.is_empty() {
            v.status.set_text_content(Some(why));
        }
    }
}

/// The engine's worker answered a sweep's request.
pub(super) fn on_reply(reply: Reply, seq: u32, att: Attached) {
    let current = |pick: fn(&Run) -> u32| RUN.with(|r| r.borrow().as_ref().map(pick)) == Some(seq);
    match reply {
        Reply::SweepPlan { shape, .. } if current(|r| r.plan_seq) => on_plan(shape),
        Reply::SweepDraw { frame, error, .. } if current(|r| r.draw_seq) => on_drawn(frame, error, att),
        Reply::SweepOpen { handle, texts: Some(texts), .. } => super::history::load_texts(handle as usize, texts),
        _ => {}
    }
}

fn on_plan(shape: Result<Shape, Vec<Error>>) {
    let Some(v) = view() else { return };
    let shape = match shape {
        Ok(s) => s,
        Err(errs) => {
            let mut elsewhere = Vec::new();
            for e in &errs {
                match v.messages.get(e.field.as_str()) {
                    Some(m) => {
                        let d = text(&document(), "div", "ftc-error", &e.message);
                        append(m, &d);
                    }
                    None => elsewhere.push(format!("{}: {}", label(&e.field), e.message)),
                }
            }
            let say = if elsewhere.is_empty() {
                "The sweep has an error: see its fields.".to_string()
            } else {
                format!("The scenario has an error; fix it first ({}).", elsewhere.join("; "))
            };
            RUN.with(|r| *r.borrow_mut() = None);
            stop(&say);
            return;
        }
    };
    let workers = web_sys::window()
        .map(|w| w.navigator().hardware_concurrency() as usize)
        .unwrap_or(1)
        .clamp(1, MAX_WORKERS)
        .min(shape.points().div_ceil(CHUNK) as usize);
    let run_id = RUN_ID.with(|n| n.get());
    let mut slots = Vec::new();
    for _ in 0..workers {
        slots.extend(new_slot(slots.len(), run_id));
    }
    if slots.is_empty() {
        stop("The simulator could not start: this browser may not run module workers.");
        return;
    }
    let n = shape.points();
    v.progress.set_attribute("max", &n.to_string()).ok();
    v.progress.set_attribute("value", "0").ok();
    v.cancel.remove_attribute("disabled").ok();
    let say = format!("0 of {n} points, {}…", workers_text(slots.len()));
    let mut from_link = false;
    RUN.with(|r| {
        if let Some(run) = r.borrow_mut().as_mut() {
            from_link = run.from_link;
            run.values = vec![None; n as usize];
            run.todo = vec![(0, n)];
            run.shape = shape;
            run.slots = slots;
            run.running = true;
            run.started = perf_now();
            for k in 0..run.slots.len() {
                hand_out(run, k, run_id);
            }
        }
    });
    v.status.set_text_content(Some(&say));
    // The link now carries the sweep (a link or Back that started it holds it already).
    if !from_link {
        super::history::url_now(v.id);
    }
}

fn workers_text(n: usize) -> String {
    format!("{n} worker{}", if n == 1 { "" } else { "s" })
}

/// After points arrive: the progress, the figure, and the end.
fn after_progress() {
    let Some(v) = view() else { return };
    let mut finished = None;
    RUN.with(|r| {
        let mut r = r.borrow_mut();
        let Some(run) = r.as_mut() else { return };
        v.progress.set_attribute("value", &run.done.to_string()).ok();
        let n = run.shape.points();
        if run.done >= n && run.running {
            run.running = false;
            finished = Some((n, run.failed.len(), perf_now() - run.started, run.slots.len()));
        }
        if finished.is_none() {
            v.status.set_text_content(Some(&format!("{} of {n} points, {}…", run.done, workers_text(run.slots.len()))));
        }
    });
    request_draw();
    if let Some((n, failed, ms, workers)) = finished {
        let first_error = RUN.with(|r| r.borrow().as_ref().and_then(|run| run.failed.first().cloned()));
        stop("");
        let mut say = format!("{n} point{} in {} s on {}", if n == 1 { "" } else { "s" }, crate::decimal::fixed(ms / 1000.0, 1), workers_text(workers));
        if let Some((i, e)) = first_error {
            say.push_str(&format!("; {failed} failed (the first, point {}: {e})", i + 1));
        }
        say.push('.');
        v.status.set_text_content(Some(&say));
        v.section.set_attribute("data-sweep-done", "1").ok();
        v.section.set_attribute("data-sweep-ms", &crate::decimal::fixed(ms, 0).to_string()).ok();
    }
}
