//! The page's thread: the handles (the full playground, `mount_playground`,
//! and embedded widgets, `mount_widget`), their DOM and their edit loops. An
//! edit sends the handle's texts to the engine's worker (`engine.rs`, and
//! `web/worker/` on the other side), which simulates and draws on the
//! handle's canvases, transferred to it (or, where the browser cannot
//! transfer a canvas, sends bitmaps the page draws); the answer's panel data
//! is written into the page. This thread never simulates or rasterises.
//!
//! Text from users, attributes and the URL only ever reaches the page through
//! `textContent` and input values, never as markup.

mod canvases;
mod clock;
mod engine;
mod export;
mod fields;
mod frame;
mod history;
mod mount;
mod panel;
mod pointer;
mod pzmap;
mod sweep;

use export::{download_blob, download_text, download_url, export};
use canvases::{parent_width, IN_VIEW};
use frame::{on_edit, on_reply, on_slider, on_timeout, on_worker_lost, schedule, still_waiting, sync_slider};
use pointer::{listen_zoom, on_plot_hover, on_plot_leave};
use history::{apply_preset, open_mismatch_if_set, restore_from_url, url_soon, PRESETS};
pub use mount::{
    mount_playground, mount_widget, mounted_handles, set_widget_attribute, unmount_widget,
};
use mount::{note, scenario_texts};
use panel::{clear_messages, show_design, show_errors};

pub use engine::set_worker_factory;

use crate::error::Error;
use crate::figure::{self, Figure};
use crate::scenario::{Scenario, Section, FIELDS};
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{
    Document, Element, HtmlCanvasElement, HtmlElement, HtmlInputElement, HtmlSelectElement,
};
use super::protocol;
use protocol::{Attached, BlockRoots, PanelView, Payload, PlotAsk, Reply, Request, ScriptFormat};

#[wasm_bindgen]
extern "C" {
    #[wasm_bindgen(js_namespace = performance, js_name = now)]
    fn perf_now() -> f64;
}

/// What a handle shows.
#[derive(Clone, Debug)]
struct Options {
    plots: Vec<Figure>,
    /// Fields with a visible input, in order.
    inputs: Vec<&'static str>,
    compact: bool,
    readonly: bool,
    /// The full page: URL fragment, presets, exports, design panel.
    full: bool,
    /// A lesson's goal (the widget's `goal` attribute), checked on every full run.
    goal: Option<String>,
}

/// The fields that hold a transfer function, each echoed under its input.
const TF_FIELDS: [&str; 6] = ["g1", "g2", "q", "Q", "plant_g1", "plant_g2"];

/// Labels that are also the inputs' accessible names.
fn label(field: &str) -> &'static str {
    crate::scenario::find_field(field)
        .map(|f| f.label)
        .unwrap_or("")
}

fn unit(field: &str) -> &'static str {
    crate::scenario::find_field(field)
        .map(|f| f.unit)
        .unwrap_or("")
}

/// Elements by field key. A few dozen, found by a linear search: a hash map
/// per value type costs the page's wasm its own copy of the table's code.
struct FieldMap<T>(Vec<(&'static str, T)>);

impl<T> FieldMap<T> {
    fn new() -> FieldMap<T> {
        FieldMap(Vec::new())
    }
    fn insert(&mut self, key: &'static str, value: T) {
        self.0.retain(|(k, _)| *k != key);
        self.0.push((key, value));
    }
    fn get(&self, key: &str) -> Option<&T> {
        self.0.iter().find(|(k, _)| *k == key).map(|(_, v)| v)
    }
    fn contains_key(&self, key: &str) -> bool {
        self.get(key).is_some()
    }
    fn values(&self) -> impl Iterator<Item = &T> {
        self.0.iter().map(|(_, v)| v)
    }
}

impl<'a, T> IntoIterator for &'a FieldMap<T> {
    type Item = (&'a &'static str, &'a T);
    type IntoIter = std::iter::Map<std::slice::Iter<'a, (&'static str, T)>, fn(&'a (&'static str, T)) -> (&'a &'static str, &'a T)>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter().map(|(k, v)| (k, v))
    }
}

/// Element handles; fixed once mounted.
struct Dom {
    /// The handle's id in the registry.
    id: usize,
    root: Element,
    /// The element the page placed: the widget's custom element (whose shadow
    /// root holds `root`), or `root` itself for the full page. It carries the
    /// handle's data-* figures (frames, timings) for tests and benchmarks.
    host: Element,
    resize: RefCell<Option<web_sys::ResizeObserver>>,
    /// Tells which plots are in the viewport (a moving picture draws only those).
    sight: RefCell<Option<web_sys::IntersectionObserver>>,
    inputs: FieldMap<Element>,
    messages: FieldMap<Element>,
    /// Under each transfer-function field, the function as it was read.
    echoes: FieldMap<Element>,
    slider: Option<HtmlInputElement>,
    canvases: Vec<(Figure, PlotCanvas)>,
    status: Element,
    panel: Option<Element>,
    metrics: Option<Element>,
    warnings: Element,
    link: Option<HtmlInputElement>,
    /// The goal's line: met or not, and each comparison's value.
    goal: Option<Element>,
    /// Live mode's controls (the full page).
    live: Option<clock::LiveBar>,
    /// The pole-zero maps of G1, G2, q and Q (the full page).
    maps: Vec<Rc<pzmap::PzMap>>,
    opts: Options,
}

/// A plot's canvas. Where the browser allows it, its control is transferred to
/// the engine's worker, which draws each picture on it and commits it to the
/// compositor without the main thread (`canvases::attach`). Otherwise it holds an
/// opaque "2d" context and draws the bitmap the worker sends (`canvases::blit`).
/// A transferred canvas belongs to one worker: after a restart the next one
/// draws on a new canvas, kept hidden until its first picture replaces the old,
/// which shows the last picture meanwhile.
#[derive(Clone)]
struct PlotCanvas {
    canvas: Rc<RefCell<HtmlCanvasElement>>,
    /// The new canvas, transferred to the current worker, not drawn yet.
    pending: Rc<RefCell<Option<HtmlCanvasElement>>>,
    /// The worker (`engine::generation`) the canvas (or the pending one) is
    /// transferred to: 0 before the first request, `canvases::PAGE_DRAWS` where
    /// the browser cannot transfer it.
    worker: Rc<std::cell::Cell<u32>>,
}

impl PlotCanvas {
    fn new(canvas: HtmlCanvasElement) -> PlotCanvas {
        PlotCanvas {
            canvas: Rc::new(RefCell::new(canvas)),
            pending: Rc::default(),
            worker: Rc::default(),
        }
    }

    /// The canvas on the page.
    fn shown(&self) -> HtmlCanvasElement {
        self.canvas.borrow().clone()
    }

    /// The plot as one PNG (a data URL); a transferred canvas gives its last picture.
    fn png(&self) -> Option<String> {
        self.shown().to_data_url().ok()
    }
}

/// What changes as the user edits.
#[derive(Default)]
struct State {
    texts: HashMap<String, String>,
    /// The pointer over the frequency view: its tooltip, a question in flight
    /// to the worker, the next one.
    hover: Option<Hover>,
    /// A scenario has simulated: there are plots to keep (marked stale) on an error.
    simulated: bool,
    stale: bool,
    /// The edit loop: the request in flight, edits made meanwhile, a preview's
    /// full run owed, the texts sent and those the watchdog gave up on.
    edit: crate::edit_loop::EditLoop<HashMap<String, String>>,
    /// The field edited last: a request that takes too long is reported there.
    last_field: Option<&'static str>,
    /// The texts of the last answer that simulated: what the URL and links hold.
    good_texts: HashMap<String, String>,
    /// A committed edit (change event) waits for its answer to close the history entry.
    commit_pending: bool,
    /// A CSV export waits for this request's answer.
    csv_wanted: Option<u32>,
    /// What the messages and warnings were last written from.
    notes_key: String,
    /// CSS widths of the canvases' containers, from the resize observer.
    widths: Vec<f64>,
    /// The share of each plot's area in the viewport, from the intersection
    /// observer (0 when it does not intersect at all; 1 until it reports).
    in_view: Vec<f64>,
    /// The URL is written when an edit is committed, or once typing pauses.
    url_timer: Option<i32>,
    /// The metrics last shown, row by row.
    metric_rows: Vec<(String, String)>,
    /// The live clock, while live mode runs.
    live: Option<clock::LiveClock>,
    /// The history entry of the edit in progress exists: typing replaces it,
    /// and a committed edit (change event) closes it, so Back undoes one edit.
    entry_open: bool,
    /// The link of the last committed edit, until its answer writes it.
    committed_link: Option<String>,
    /// The share of each time plot's axis shown (a zoom), by plot; none: all.
    views: Vec<crate::figure::View>,
    /// A drag that pans a plot: its index and the pointer's last x.
    drag: Option<(usize, f64)>,
}

struct Hover {
    tip: Element,
    /// The plot under the pointer, and its index among the handle's plots.
    fig: Figure,
    index: usize,
    /// The pointer's share of the plotting area: asked again once the question
    /// in flight answers (`owed`), when the pointer or the view moved meanwhile.
    frac: f64,
    in_flight: bool,
    owed: bool,
}

struct Entry {
    dom: Rc<Dom>,
    state: Rc<RefCell<State>>,
    /// The handle's listeners and observers' closures: dropped with the entry
    /// when the widget is removed, so nothing keeps its elements reachable.
    owned: Vec<Box<dyn std::any::Any>>,
    /// Found still borrowed once the task that borrowed it had ended: a trap
    /// (a panic, or any abort) left it mid-change.
    crashed: std::cell::Cell<bool>,
}

thread_local! {
    /// Every handle by id; a removed widget leaves `None`.
    static REGISTRY: RefCell<Vec<Option<Entry>>> = const { RefCell::new(Vec::new()) };
    /// While a handle mounts, the closures it creates, which its entry then
    /// owns; outside a mount a closure lives as long as the page.
    static MOUNTING: RefCell<Option<Vec<Box<dyn std::any::Any>>>> = const { RefCell::new(None) };
    /// A check of the handles' borrows is queued for the end of this task.
    static CHECK_QUEUED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Keeps a closure as long as what it serves: the handle being mounted, else the page.
fn keep<T: ?Sized + wasm_bindgen::closure::WasmClosure + 'static>(c: Closure<T>) {
    MOUNTING.with(|m| match m.borrow_mut().as_mut() {
        Some(v) => v.push(Box::new(c)),
        None => c.forget(),
    });
}


fn document() -> Document {
    web_sys::window()
        .and_then(|w| w.document())
        .expect("a page has a document")
}

fn el(doc: &Document, tag: &str, class: &str) -> Element {
    let e = doc.create_element(tag).expect("valid tag");
    if !class.is_empty() {
        e.set_class_name(class);
    }
    e
}

fn text(doc: &Document, tag: &str, class: &str, t: &str) -> Element {
    let e = el(doc, tag, class);
    e.set_text_content(Some(t));
    e
}

fn append(parent: &Element, child: &Element) {
    let _ = parent.append_child(child);
}

/// Runs `f` on handle `id`. A state found borrowed is one of two things:
/// left mid-change by a trap (a panic or any abort: the call never
/// returned), which a check at the end of the task that borrowed it finds,
/// then it is replaced by a fresh one so the next edit works; or in use by a
/// call further up this stack (an event the browser fires inside it, as
/// `focus()` fires a text field's change), then this call is dropped and
/// said on the console, never run on a state another call is changing.
/// An event that must not be lost goes through [`with_instance_soon`].
fn with_instance(id: usize, f: impl FnOnce(&Rc<Dom>, &mut State, usize)) {
    if try_instance(id, f).is_some() {
        dropped(id);
    }
}

#[inline(never)]
fn dropped(id: usize) {
    web_sys::console::error_1(&format!("handle {id}: a call inside another on the same handle was dropped").into());
}

/// [`with_instance`] for an event: one that arrives inside another call on
/// the handle runs once that call is done (a microtask), not dropped.
fn with_instance_soon(id: usize, f: impl FnOnce(&Rc<Dom>, &mut State, usize) + 'static) {
    if let Some(f) = try_instance(id, f) {
        let later = once(move || with_instance(id, f));
        if let Some(w) = web_sys::window() {
            w.queue_microtask(later.unchecked_ref());
        }
    }
}

/// Runs `f` on handle `id`, or gives it back when another call on the
/// handle is under way (see [`with_instance`]); a removed handle drops it.
fn try_instance<F: FnOnce(&Rc<Dom>, &mut State, usize)>(id: usize, f: F) -> Option<F> {
    match find_instance(id) {
        Found::Gone => None,
        Found::Busy => Some(f),
        Found::Ready(dom, state) => {
            if let Ok(mut s) = state.try_borrow_mut() {
                check_borrows_after_this_task();
                f(&dom, &mut s, id);
            }
            None
        }
    }
}

/// Queues, once per task, a check for the end of it: no call on a handle is
/// under way between tasks, so a state still borrowed then was left by a
/// call that never returned (a trap).
fn check_borrows_after_this_task() {
    if CHECK_QUEUED.with(|q| q.replace(true)) {
        return;
    }
    let check = once(|| {
        CHECK_QUEUED.with(|q| q.set(false));
        REGISTRY.with(|r| {
            if let Ok(v) = r.try_borrow() {
                for e in v.iter().flatten() {
                    if e.state.try_borrow_mut().is_err() {
                        e.crashed.set(true);
                    }
                }
            }
        });
    });
    if let Some(w) = web_sys::window() {
        w.queue_microtask(check.unchecked_ref());
    }
}

enum Found {
    Gone,
    Busy,
    Ready(Rc<Dom>, Rc<RefCell<State>>),
}

/// Handle `id`'s parts, its state replaced when a trap left it borrowed.
/// Not generic: one copy, whatever the closures that call it.
#[inline(never)]
fn find_instance(id: usize) -> Found {
    let found = REGISTRY.with(|r| {
        r.try_borrow().ok().and_then(|v| {
            v.get(id)
                .and_then(|e| e.as_ref())
                .map(|e| (e.dom.clone(), e.state.clone(), e.crashed.get()))
        })
    });
    let Some((dom, state, crashed)) = found else { return Found::Gone };
    if state.try_borrow_mut().is_ok() {
        return Found::Ready(dom, state);
    }
    if !crashed {
        return Found::Busy;
    }
    // A trap (a panic, or any abort) left the state mid-change. After a panic
    // the hook has told the user, on every status line, to edit a field; the
    // handle starts afresh from its inputs, its first request a full run.
    let fresh = Rc::new(RefCell::new(State {
        texts: read_texts(&dom),
        edit: crate::edit_loop::EditLoop::new(),
        ..State::default()
    }));
    REGISTRY.with(|r| {
        if let Ok(mut v) = r.try_borrow_mut() {
            if let Some(Some(e)) = v.get_mut(id) {
                e.state = fresh.clone();
                e.crashed.set(false);
            }
        }
    });
    Found::Ready(dom, fresh)
}

fn input_value(e: &Element) -> String {
    if let Some(i) = e.dyn_ref::<HtmlInputElement>() {
        i.value()
    } else if let Some(s) = e.dyn_ref::<HtmlSelectElement>() {
        s.value()
    } else {
        String::new()
    }
}

fn set_input_value(e: &Element, v: &str) {
    if let Some(i) = e.dyn_ref::<HtmlInputElement>() {
        i.set_value(v);
    } else if let Some(s) = e.dyn_ref::<HtmlSelectElement>() {
        s.set_value(v);
    }
}

fn read_texts(dom: &Dom) -> HashMap<String, String> {
    let mut t: HashMap<String, String> = FIELDS
        .iter()
        .map(|f| (f.to_string(), Scenario::default().get(f)))
        .collect();
    for (f, e) in &dom.inputs {
        t.insert(f.to_string(), input_value(e));
    }
    t
}

/// A callback the browser calls once. Every one-shot closure goes through this
/// wrapper, so the wasm holds one copy of wasm-bindgen's glue for them all
/// (one per closure type otherwise, about 500 B each).
pub(crate) fn once(f: impl FnOnce() + 'static) -> wasm_bindgen::JsValue {
    let f: Box<dyn FnOnce()> = Box::new(f);
    Closure::once_into_js(move || f())
}

fn listen(target: &Element, event: &str, f: impl FnMut(web_sys::Event) + 'static) {
    let c = Closure::<dyn FnMut(web_sys::Event)>::new(f);
    let _ = target.add_event_listener_with_callback(event, c.as_ref().unchecked_ref());
    keep(c);
}

fn install_panic_hook() {
    use std::sync::Once;
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let msg = format!(
                "Something went wrong inside the simulator ({info}). Edit any field to try again."
            );
            web_sys::console::error_1(&msg.clone().into());
            if let Ok(list) = document().query_selector_all(".ftc-status") {
                for i in 0..list.length() {
                    if let Some(n) = list.item(i) {
                        n.set_text_content(Some(&msg));
                    }
                }
            }
        }));
    });
}

/// The wasm twin of `ftc bench`, for node: the paper's scenario re-simulated
/// `reps` times; JSON with median and min milliseconds. Only in the build for
/// node (`--features node-bench`, `bash .ci/x bench`): the page does not carry it.
#[cfg(feature = "node-bench")]
#[wasm_bindgen]
pub fn bench_json(reps: usize) -> String {
    match crate::bench::run_with(&Scenario::default(), reps.max(1), perf_now) {
        Ok(s) => protocol::pretty_json(&s).unwrap_or_default(),
        Err(e) => format!("{{\"error\":{:?}}}", e.to_string()),
    }
}

/// For the browser tests of the crash path: panics on purpose.
#[wasm_bindgen]
pub fn debug_panic() {
    with_instance(0, |_, _, _| panic!("a deliberate panic from debug_panic()"));
}
