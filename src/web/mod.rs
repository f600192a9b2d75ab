//! The only module that touches the DOM. It mounts any number of independent
//! playground handles on one page: the full playground (`mount_playground`)
//! and embedded widgets (`mount_widget`). An edit sends the handle's texts to
//! the engine's worker (`engine.rs`, `worker.rs`), which simulates and draws;
//! the answer's bitmaps are copied onto the handle's canvases and its panel
//! data written into the page. The main thread never simulates.
//!
//! Text from users, attributes and the URL only ever reaches the page through
//! `textContent` and input values, never as markup.

mod canvas;
mod engine;
mod worker;

pub use engine::{set_worker_factory, set_worker_url};
pub use worker::worker_message;

use crate::error::Error;
use crate::plot::{self, Figure};
use crate::scenario::{FaultMode, Scenario, FIELDS};
use std::cell::RefCell;
use worker::{scenario_from, PanelData, Payload};
use std::collections::HashMap;
use std::rc::Rc;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{
    Document, Element, HtmlCanvasElement, HtmlElement, HtmlInputElement, HtmlSelectElement,
};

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
}

/// Labels that are also the inputs' accessible names.
fn label(field: &str) -> &'static str {
    match field {
        "g1" => "G1(s)",
        "g2" => "G2(s)",
        "q" => "q(s)",
        "Q" => "Q(s)",
        "r1" => "r1(t)",
        "r2" => "r2(t)",
        "fault_time" => "Fault time",
        "fault_mode" => "Fault mode",
        "severity" => "Severity",
        "t_end" => "Horizon",
        "dt" => "Sample step",
        "plant_g1" => "Real G1(s)",
        "plant_g2" => "Real G2(s)",
        _ => "",
    }
}

fn unit(field: &str) -> &'static str {
    match field {
        "fault_time" | "t_end" | "dt" => "s",
        "severity" => "1 = total loss",
        _ => "",
    }
}

/// Element handles; fixed once mounted.
struct Dom {
    root: Element,
    /// The element the page placed: the widget's custom element (whose shadow
    /// root holds `root`), or `root` itself for the full page. It carries the
    /// handle's data-* figures (frames, timings) for tests and benchmarks.
    host: Element,
    resize: RefCell<Option<web_sys::ResizeObserver>>,
    inputs: HashMap<&'static str, Element>,
    messages: HashMap<&'static str, Element>,
    slider: Option<HtmlInputElement>,
    canvases: Vec<(Figure, HtmlCanvasElement)>,
    status: Element,
    panel: Option<Element>,
    metrics: Option<Element>,
    warnings: Element,
    link: Option<HtmlInputElement>,
    opts: Options,
}

/// What changes as the user edits.
#[derive(Default)]
struct State {
    texts: HashMap<String, String>,
    /// A scenario has simulated: there are plots to keep (marked stale) on an error.
    simulated: bool,
    stale: bool,
    /// The request the engine is working on for this handle, and when it was sent.
    in_flight: Option<(u32, f64)>,
    /// Edits arrived while a request was in flight: send again when it answers.
    dirty: bool,
    /// The field edited last: a request that takes too long is reported there.
    last_field: Option<&'static str>,
    /// The texts of the request in flight, and those the watchdog gave up on.
    sent_texts: String,
    gave_up: Option<String>,
    /// A committed edit (change event) waits for its answer to close the history entry.
    commit_pending: bool,
    /// A CSV export waits for this request's answer.
    csv_wanted: Option<u32>,
    /// What the messages and warnings were last written from.
    notes_key: String,
    /// CSS widths of the canvases' containers, from the resize observer.
    widths: Vec<f64>,
    /// The URL is written when an edit is committed, or once typing pauses.
    url_timer: Option<i32>,
    /// The metrics last shown, row by row.
    metric_rows: Vec<(String, String)>,
    frame_pending: bool,
    resimulate: bool,
    edit_time: Option<f64>,
    /// The history entry of the edit in progress exists: typing replaces it,
    /// and a committed edit (change event) closes it, so Back undoes one edit.
    entry_open: bool,
}

struct Entry {
    dom: Rc<Dom>,
    state: Rc<RefCell<State>>,
}

thread_local! {
    /// Every handle by id; a removed widget leaves `None`.
    static REGISTRY: RefCell<Vec<Option<Entry>>> = const { RefCell::new(Vec::new()) };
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

/// Runs `f` on handle `id`. A state left borrowed by an earlier trap is
/// replaced by a fresh one, so the next edit works after a crash.
fn with_instance(id: usize, f: impl FnOnce(&Rc<Dom>, &mut State, usize)) {
    let found = REGISTRY.with(|r| {
        r.try_borrow()
            .ok()
            .and_then(|v| v.get(id).and_then(|e| e.as_ref()).map(|e| (e.dom.clone(), e.state.clone())))
    });
    let Some((dom, state)) = found else { return };
    let poisoned = state.try_borrow_mut().is_err();
    let state = match poisoned {
        false => state,
        true => {
            let fresh = Rc::new(RefCell::new(State {
                texts: read_texts(&dom),
                ..State::default()
            }));
            REGISTRY.with(|r| {
                if let Ok(mut v) = r.try_borrow_mut() {
                    if let Some(Some(e)) = v.get_mut(id) {
                        e.state = fresh.clone();
                    }
                }
            });
            fresh
        }
    };
    let Ok(mut s) = state.try_borrow_mut() else {
        return;
    };
    f(&dom, &mut s, id);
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

fn listen(target: &Element, event: &str, f: impl FnMut(web_sys::Event) + 'static) {
    let c = Closure::<dyn FnMut(web_sys::Event)>::new(f);
    let _ = target.add_event_listener_with_callback(event, c.as_ref().unchecked_ref());
    c.forget(); // the handle lives as long as the page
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

/// The full playground into `root`: every input, every plot, the design
/// panel, presets, exports and the scenario in the URL fragment.
#[wasm_bindgen]
pub fn mount_playground(root: Element) -> Result<(), JsValue> {
    let opts = Options {
        plots: plot::ALL.to_vec(),
        inputs: FIELDS.to_vec(),
        compact: false,
        readonly: false,
        full: true,
    };
    let hash = web_sys::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    let (sc, err) = match Scenario::from_fragment(&hash) {
        Ok(s) => (s, None),
        Err(e) => (Scenario::default(), Some(e)),
    };
    let id = mount(root.clone(), root, opts, scenario_texts(&sc));
    if let Some(e) = err {
        note(
            id,
            &format!("The link's scenario was not valid ({e}); showing the paper's example."),
        );
    }
    let win = web_sys::window().ok_or("no window")?;
    let on_pop = Closure::<dyn FnMut(web_sys::Event)>::new(move |_| restore_from_url(id));
    win.add_event_listener_with_callback("popstate", on_pop.as_ref().unchecked_ref())?;
    win.add_event_listener_with_callback("hashchange", on_pop.as_ref().unchecked_ref())?;
    on_pop.forget();
    Ok(())
}

/// A message that stays until the page reloads (the status line is rewritten every frame).
fn note(id: usize, msg: &str) {
    with_instance(id, |dom, _, _| {
        let n = text(&document(), "p", "ftc-status ftc-note", msg);
        let _ = dom.root.prepend_with_node_1(&n);
    });
}

fn scenario_texts(sc: &Scenario) -> HashMap<String, String> {
    FIELDS.iter().map(|f| (f.to_string(), sc.get(f))).collect()
}

/// An embedded widget into `root` (inside the custom element's shadow root):
/// the scenario and what to show come from the attributes of `host`, the
/// custom element (g1, g2, q, estimator-q, r1, r2, fault-time, mode,
/// severity, plant-g1, plant-g2, t-end, dt; plots, inputs, compact, readonly).
/// Returns the handle, for [`unmount_widget`].
#[wasm_bindgen]
pub fn mount_widget(host: Element, root: Element) -> Result<u32, JsValue> {
    let attr = |n: &str| host.get_attribute(n);
    let mut texts = scenario_texts(&Scenario::default());
    for (a, f) in [
        ("g1", "g1"),
        ("g2", "g2"),
        ("q", "q"),
        ("estimator-q", "Q"),
        ("r1", "r1"),
        ("r2", "r2"),
        ("fault-time", "fault_time"),
        ("mode", "fault_mode"),
        ("severity", "severity"),
        ("plant-g1", "plant_g1"),
        ("plant-g2", "plant_g2"),
        ("t-end", "t_end"),
        ("dt", "dt"),
    ] {
        if let Some(v) = attr(a) {
            texts.insert(f.to_string(), v);
        }
    }
    let mut unknown = Vec::new();
    let plots: Vec<Figure> = match attr("plots") {
        Some(p) => p
            .split(',')
            .filter(|k| !k.trim().is_empty())
            .filter_map(|k| {
                let f = Figure::from_key(k);
                if f.is_none() {
                    unknown.push(format!(
                        "plots: unknown plot '{}' (use fig2, fig3, fig4, recovery, effort)",
                        k.trim()
                    ));
                }
                f
            })
            .collect(),
        None => vec![Figure::Output, Figure::Recovery],
    };
    let inputs: Vec<&'static str> = match attr("inputs") {
        Some(p) => p
            .split(',')
            .filter(|k| !k.trim().is_empty())
            .filter_map(|k| {
                let k = k.trim();
                let k = match k {
                    "estimator-q" => "Q",
                    "fault-time" => "fault_time",
                    "mode" => "fault_mode",
                    "t-end" => "t_end",
                    "plant-g1" => "plant_g1",
                    "plant-g2" => "plant_g2",
                    other => other,
                };
                let f = FIELDS.iter().copied().find(|f| *f == k);
                if f.is_none() {
                    unknown.push(format!("inputs: unknown input '{k}'"));
                }
                f
            })
            .collect(),
        None => vec!["fault_time"],
    };
    let opts = Options {
        plots,
        inputs,
        compact: attr("compact").is_some(),
        readonly: attr("readonly").is_some(),
        full: false,
    };
    let id = mount(host, root, opts, texts);
    if !unknown.is_empty() {
        note(id, &unknown.join("; "));
    }
    Ok(id as u32)
}

/// A widget removed from its page: its elements (and with them every listener
/// on them) go, its resize observer is disconnected, and the worker forgets
/// its canvases and outcome.
#[wasm_bindgen]
pub fn unmount_widget(id: u32) {
    let id = id as usize;
    let entry = REGISTRY.with(|r| r.try_borrow_mut().ok().and_then(|mut v| v.get_mut(id).and_then(Option::take)));
    if let Some(e) = entry {
        if let Some(ro) = e.dom.resize.borrow_mut().take() {
            ro.disconnect();
        }
        e.dom.root.set_text_content(None);
        engine::release(id);
    }
}

/// How many handles are mounted now (for the tests of widget removal).
#[wasm_bindgen]
pub fn mounted_handles() -> u32 {
    REGISTRY.with(|r| r.borrow().iter().filter(|e| e.is_some()).count() as u32)
}

/// Builds the handle's DOM and registers it; returns its id.
fn mount(host: Element, root: Element, opts: Options, texts: HashMap<String, String>) -> usize {
    install_panic_hook();
    let doc = document();
    let id = REGISTRY.with(|r| r.borrow().len());
    root.set_text_content(None);
    root.class_list().add_1("ftc").ok();
    if opts.compact {
        root.class_list().add_1("ftc-compact").ok();
    }
    let status = text(&doc, "p", "ftc-status", "");
    status.set_attribute("role", "status").ok();
    let form = el(&doc, "div", "ftc-inputs");
    let mut inputs = HashMap::new();
    let mut messages = HashMap::new();
    let mut slider = None;
    let mut advanced: Option<Element> = None;
    for &field in &opts.inputs {
        let container = if field.starts_with("plant_") && opts.full {
            advanced
                .get_or_insert_with(|| {
                    let d = el(&doc, "details", "ftc-advanced");
                    append(
                        &d,
                        &text(
                            &doc,
                            "summary",
                            "",
                            "Real plant differing from the model (mismatch)",
                        ),
                    );
                    d
                })
                .clone()
        } else {
            form.clone()
        };
        let wrap = el(&doc, "div", "ftc-field");
        wrap.set_attribute("data-field", field).ok();
        let input_id = format!("ftc{id}-{field}");
        let lab = text(&doc, "label", "", label(field));
        lab.set_attribute("for", &input_id).ok();
        append(&wrap, &lab);
        let value = texts.get(field).cloned().unwrap_or_default();
        let input: Element = if field == "fault_mode" {
            let s = el(&doc, "select", "");
            for m in [FaultMode::OutputLoss, FaultMode::ActuatorLoss] {
                let o = text(
                    &doc,
                    "option",
                    "",
                    match m {
                        FaultMode::OutputLoss => "output loss (plant 1's output lost)",
                        FaultMode::ActuatorLoss => "actuator loss (u1 lost)",
                    },
                );
                o.set_attribute("value", m.name()).ok();
                append(&s, &o);
            }
            s
        } else {
            let i = el(&doc, "input", "");
            let numeric = matches!(field, "fault_time" | "severity" | "t_end" | "dt");
            i.set_attribute("type", if numeric { "number" } else { "text" })
                .ok();
            i.set_attribute("spellcheck", "false").ok();
            i.set_attribute("autocomplete", "off").ok();
            if field == "severity" {
                i.set_attribute("step", "0.05").ok();
                i.set_attribute("min", "0").ok();
                i.set_attribute("max", "1").ok();
            }
            if field == "fault_time" || field == "t_end" {
                i.set_attribute("step", "any").ok();
            }
            if field == "dt" {
                i.set_attribute("step", "any").ok();
            }
            if field.starts_with("plant_") {
                i.set_attribute("placeholder", "same as the model").ok();
            }
            i
        };
        input.set_id(&input_id);
        input
            .set_attribute("aria-describedby", &format!("{input_id}-msg"))
            .ok();
        if opts.readonly {
            input.set_attribute("disabled", "").ok();
        }
        set_input_value(&input, &value);
        append(&wrap, &input);
        let u = unit(field);
        if !u.is_empty() {
            append(&wrap, &text(&doc, "span", "ftc-unit", u));
        }
        if field == "fault_time" {
            let s = el(&doc, "input", "ftc-slider");
            s.set_attribute("type", "range").ok();
            s.set_attribute("min", "0").ok();
            s.set_attribute("step", "any").ok();
            s.set_attribute("aria-label", "Fault time (slider)").ok();
            if opts.readonly {
                s.set_attribute("disabled", "").ok();
            }
            let s: HtmlInputElement = s.unchecked_into();
            s.set_max(texts.get("t_end").map(String::as_str).unwrap_or("20"));
            s.set_value(&value);
            append(&wrap, &s);
            slider = Some(s);
        }
        let msg = el(&doc, "div", "ftc-msg");
        msg.set_id(&format!("{input_id}-msg"));
        msg.set_attribute("aria-live", "polite").ok();
        append(&wrap, &msg);
        append(&container, &wrap);
        inputs.insert(field, input);
        messages.insert(field, msg);
    }

    // The mismatch section goes last, whatever the order of the fields.
    if let Some(d) = &advanced {
        append(&form, d);
    }
    let mut link = None;
    let toolbar = el(&doc, "div", "ftc-toolbar");
    if opts.full {
        let presets = el(&doc, "select", "ftc-presets");
        presets.set_id(&format!("ftc{id}-preset"));
        let lab = text(&doc, "label", "", "Preset");
        lab.set_attribute("for", &format!("ftc{id}-preset")).ok();
        append(&toolbar, &lab);
        let blank = text(&doc, "option", "", "choose a preset…");
        blank.set_attribute("value", "").ok();
        append(&presets, &blank);
        for (i, (name, _)) in PRESETS.iter().enumerate() {
            let o = text(&doc, "option", "", name);
            o.set_attribute("value", &i.to_string()).ok();
            append(&presets, &o);
        }
        append(&toolbar, &presets);
        listen(&presets, "change", move |ev| {
            let v = ev
                .target()
                .and_then(|t| t.dyn_into::<HtmlSelectElement>().ok())
                .map(|s| s.value())
                .unwrap_or_default();
            if let Ok(i) = v.parse::<usize>() {
                apply_preset(id, i);
            }
        });
        for (name, what) in [
            ("Download CSV", "csv"),
            ("Download scenario JSON", "json"),
            ("Copy link", "link"),
        ] {
            let b = text(&doc, "button", "", name);
            b.set_attribute("type", "button").ok();
            let what = what.to_string();
            listen(&b, "click", move |_| export(id, &what));
            append(&toolbar, &b);
        }
        let l = el(&doc, "input", "ftc-link");
        l.set_attribute("readonly", "").ok();
        l.set_attribute("aria-label", "Link to this scenario").ok();
        let l: HtmlInputElement = l.unchecked_into();
        append(&toolbar, &l);
        link = Some(l);
    }

    let plots = el(&doc, "div", "ftc-plots");
    let mut canvases = Vec::new();
    for &fig in &opts.plots {
        let fig_el = el(&doc, "figure", "ftc-plot");
        fig_el.set_attribute("data-plot", fig.key()).ok();
        let c = el(&doc, "canvas", "");
        c.set_attribute("role", "img").ok();
        c.set_attribute("aria-label", fig.title()).ok();
        let c: HtmlCanvasElement = c.unchecked_into();
        append(&fig_el, &c);
        if opts.full {
            let b = text(&doc, "button", "ftc-png", "PNG");
            b.set_attribute("type", "button").ok();
            b.set_attribute("aria-label", &format!("Download {} as PNG", fig.title()))
                .ok();
            let cc = c.clone();
            let key = fig.key();
            listen(&b, "click", move |_| {
                if let Ok(url) = cc.to_data_url() {
                    download_url(&url, &format!("ftc-{key}.png"));
                }
            });
            append(&fig_el, &b);
        }
        append(&plots, &fig_el);
        canvases.push((fig, c));
    }

    let warnings = el(&doc, "ul", "ftc-warnings");
    let (panel, metrics) = if opts.full {
        let p = el(&doc, "section", "ftc-panel");
        append(&p, &text(&doc, "h2", "", "Design"));
        let m = el(&doc, "div", "ftc-metrics");
        (Some(p), Some(m))
    } else {
        (None, None)
    };

    append(&root, &status);
    append(&root, &form);
    if opts.full {
        append(&root, &toolbar);
    }
    append(&root, &warnings);
    append(&root, &plots);
    if let (Some(p), Some(m)) = (&panel, &metrics) {
        append(&root, m);
        append(&root, p);
    }

    let dom = Rc::new(Dom {
        root: root.clone(),
        host,
        resize: RefCell::new(None),
        inputs,
        messages,
        slider,
        canvases,
        status,
        panel,
        metrics,
        warnings,
        link,
        opts,
    });
    let state = Rc::new(RefCell::new(State {
        texts,
        resimulate: true,
        ..State::default()
    }));
    REGISTRY.with(|r| {
        r.borrow_mut().push(Some(Entry {
            dom: dom.clone(),
            state,
        }))
    });

    for (&field, input) in &dom.inputs {
        listen(input, "input", move |_| on_edit(id, field, false));
        listen(input, "change", move |_| on_edit(id, field, true));
    }
    if let Some(s) = &dom.slider {
        let s2 = s.clone();
        listen(s, "input", move |_| on_slider(id, &s2.value(), false));
        let s3 = s.clone();
        listen(s, "change", move |_| on_slider(id, &s3.value(), true));
    }
    // Redraw (without re-simulating) when the handle's width changes.
    // The widths are read here, where layout is fresh, and not in the frame,
    // where reading them would force a layout after every edit.
    let on_resize = Closure::<dyn FnMut(js_sys::Array)>::new(move |_| {
        with_instance(id, |dom, st, id| {
            st.widths = dom.canvases.iter().map(|(_, c)| parent_width(c)).collect();
            schedule(st, id, false)
        });
    });
    if let Ok(ro) = web_sys::ResizeObserver::new(on_resize.as_ref().unchecked_ref()) {
        ro.observe(&root);
        *dom.resize.borrow_mut() = Some(ro);
    }
    on_resize.forget();
    with_instance(id, |dom, st, id| {
        if let Ok(sc) = scenario_from(&st.texts) {
            open_mismatch_if_set(dom, &sc);
        }
        schedule(st, id, true)
    });
    id
}

fn on_edit(id: usize, field: &'static str, commit: bool) {
    with_instance(id, |dom, st, id| {
        st.edit_time = Some(perf_now());
        st.last_field = Some(field);
        if let Some(e) = dom.inputs.get(field) {
            let v = input_value(e);
            if field == "fault_time" {
                if let Some(s) = &dom.slider {
                    s.set_value(&v);
                }
            }
            if field == "t_end" {
                if let Some(s) = &dom.slider {
                    s.set_max(&v);
                }
            }
            st.texts.insert(field.to_string(), v);
        }
        schedule(st, id, true);
        if commit {
            st.commit_pending = true;
        }
    });
}

fn on_slider(id: usize, value: &str, commit: bool) {
    with_instance(id, |dom, st, id| {
        st.edit_time = Some(perf_now());
        st.last_field = Some("fault_time");
        if let Some(e) = dom.inputs.get("fault_time") {
            set_input_value(e, value);
        }
        st.texts.insert("fault_time".into(), value.to_string());
        schedule(st, id, true);
        if commit {
            st.commit_pending = true;
        }
    });
}

/// Coalesces the edits of one event task into one request, sent as soon as
/// the task ends (a microtask, not the next animation frame: the worker
/// starts a frame earlier, and the page's frame does no work of ours).
fn schedule(st: &mut State, id: usize, resimulate: bool) {
    st.resimulate |= resimulate;
    if st.frame_pending {
        return;
    }
    st.frame_pending = true;
    let cb = Closure::once_into_js(move || frame(id));
    if let Some(w) = web_sys::window() {
        w.queue_microtask(cb.unchecked_ref());
    }
}

/// Sends the handle's texts to the engine, or marks them to be sent when the
/// request in flight answers.
fn frame(id: usize) {
    with_instance(id, |dom, st, id| {
        st.frame_pending = false;
        if st.in_flight.is_some() {
            st.dirty = true;
            return;
        }
        let t0 = perf_now();
        let dpr = web_sys::window()
            .map(|w| w.device_pixel_ratio())
            .unwrap_or(1.0)
            .max(1.0);
        let plots = js_sys::Array::new();
        for (i, (fig, _)) in dom.canvases.iter().enumerate() {
            let (w, h) = canvas_size(dom, st, i, dpr);
            plots.push(&js_sys::Array::of3(&fig.key().into(), &w.into(), &h.into()));
        }
        let texts = serde_json::to_string(&st.texts).unwrap_or_default();
        // The texts the watchdog gave up on are not sent again: an edit must change them.
        if st.gave_up.as_deref() == Some(texts.as_str()) {
            dom.host.set_attribute("data-busy", "0").ok();
            return;
        }
        let msg = js_sys::Object::new();
        let put = |k: &str, v: &JsValue| {
            let _ = js_sys::Reflect::set(&msg, &k.into(), v);
        };
        put("kind", &"run".into());
        put("handle", &(id as u32).into());
        put("texts", &texts.as_str().into());
        st.sent_texts = texts;
        put("plots", &plots);
        put("dpr", &dpr.into());
        put("resimulate", &st.resimulate.into());
        st.resimulate = false;
        match engine::post(&msg) {
            Some(seq) => {
                st.in_flight = Some((seq, perf_now()));
                dom.host.set_attribute("data-busy", "1").ok();
                engine::watch(id, seq);
            }
            None => {
                dom.status.set_text_content(Some(
                    "The simulator could not start: this browser may not run module workers.",
                ));
            }
        }
        dom.host
            .set_attribute("data-send-ms", &format!("{:.2}", perf_now() - t0))
            .ok();
    });
}

fn parent_width(canvas: &HtmlCanvasElement) -> f64 {
    canvas.parent_element().map(|p| p.client_width()).unwrap_or(600).max(200) as f64
}

/// The device-pixel size a canvas is drawn at: its container's width (as the
/// resize observer last saw it), a fixed height.
fn canvas_size(dom: &Dom, st: &State, i: usize, dpr: f64) -> (u32, u32) {
    let parent_w = match st.widths.get(i) {
        Some(&w) => w,
        None => parent_width(&dom.canvases[i].1),
    };
    let css_h = if dom.opts.compact { 200.0 } else { 260.0 };
    ((parent_w * dpr).round() as u32, (css_h * dpr).round() as u32)
}

fn get(o: &JsValue, k: &str) -> JsValue {
    js_sys::Reflect::get(o, &JsValue::from_str(k)).unwrap_or(JsValue::UNDEFINED)
}

/// A message from the engine's worker.
fn on_reply(data: JsValue) {
    let kind = get(&data, "kind").as_string().unwrap_or_default();
    let id = get(&data, "handle").as_f64().unwrap_or(-1.0);
    let seq = get(&data, "seq").as_f64().unwrap_or(-1.0) as u32;
    match kind.as_str() {
        "result" if id >= 0.0 => on_result(id as usize, seq, &data),
        "csv" if id >= 0.0 => with_instance(id as usize, |_, st, _| {
            if st.csv_wanted.take().is_some() {
                let text = get(&data, "text").as_string().unwrap_or_default();
                download_text(&text, "text/csv", "ftc-traces.csv");
            }
        }),
        "panic" => {
            let msg = get(&data, "message").as_string().unwrap_or_default();
            engine::restart();
            show_status_everywhere(&format!(
                "Something went wrong inside the simulator ({msg}). Edit any field to try again."
            ));
        }
        _ => {}
    }
}

fn on_result(id: usize, seq: u32, data: &JsValue) {
    with_instance(id, |dom, st, id| {
        if st.in_flight.map(|(s, _)| s) != Some(seq) {
            return; // an answer to an abandoned request
        }
        let start = perf_now();
        let sent_at = st.in_flight.take().map(|(_, t)| t).unwrap_or(start);
        let dpr = web_sys::window()
            .map(|w| w.device_pixel_ratio())
            .unwrap_or(1.0)
            .max(1.0);
        if let Some(p) = get(data, "payload").as_string() {
            // Messages and warnings are rewritten only when they change: a drag of
            // the fault time changes the plots and metrics, not the notes.
            let notes = match serde_json::from_str::<Payload>(&p) {
                Ok(Payload::Ok(panel)) => Some((serde_json::to_string(&panel.warnings).unwrap_or_default(), Payload::Ok(panel))),
                Ok(errs) => Some((format!("{:?}|{}", st.texts, p), errs)),
                Err(_) => None,
            };
            let Some((notes_key, payload)) = notes else { return };
            let rewrite = notes_key != st.notes_key;
            if rewrite {
                clear_messages(dom);
                st.notes_key = notes_key;
            }
            match Ok::<Payload, ()>(payload) {
                Ok(Payload::Ok(panel)) => {
                    st.stale = false;
                    st.simulated = true;
                    show_design(dom, st, &panel, rewrite);
                    if dom.opts.full {
                        url_soon(st, id);
                    }
                }
                Ok(Payload::Errors(errs)) => {
                    st.stale = true;
                    if rewrite {
                        show_errors(dom, st, &errs);
                    }
                }
                Err(()) => {}
            }
        }
        for pair in js_sys::Array::from(&get(data, "bitmaps")).iter() {
            let pair = js_sys::Array::from(&pair);
            let i = pair.get(0).as_f64().unwrap_or(-1.0);
            let Ok(bitmap) = pair.get(1).dyn_into::<web_sys::ImageBitmap>() else {
                continue;
            };
            if let Some((_, canvas)) = (i >= 0.0).then(|| dom.canvases.get(i as usize)).flatten() {
                blit(dom, canvas, &bitmap, dpr);
            }
            bitmap.close();
        }
        dom.root.class_list().toggle_with_force("ftc-stale", st.stale).ok();
        let end = perf_now();
        let work = get(data, "work_ms").as_f64().unwrap_or(0.0);
        dom.host.set_attribute("data-worker-ms", &format!("{work:.2}")).ok();
        let sim = get(data, "simulate_ms").as_f64().unwrap_or(0.0);
        dom.host.set_attribute("data-simulate-ms", &format!("{sim:.2}")).ok();
        dom.host.set_attribute("data-round-trip-ms", &format!("{:.2}", end - sent_at)).ok();
        dom.host.set_attribute("data-frame-ms", &format!("{:.2}", end - start)).ok();
        if let Some(t) = st.edit_time.take() {
            dom.host.set_attribute("data-edit-to-pixels-ms", &format!("{:.2}", end - t)).ok();
        }
        let n = dom.host.get_attribute("data-frames")
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0);
        dom.host.set_attribute("data-frames", &(n + 1).to_string()).ok();
        if st.dirty {
            st.dirty = false;
            schedule(st, id, false);
        }
        // 0 once nothing more is asked or on its way: tests wait for it.
        let busy = st.in_flight.is_some() || st.frame_pending;
        dom.host.set_attribute("data-busy", if busy { "1" } else { "0" }).ok();
    });
}

/// Copies a bitmap from the worker onto a canvas of the page, resizing the
/// canvas to it; the page's canvases stay readable (PNG export, tests).
fn blit(dom: &Dom, canvas: &HtmlCanvasElement, bitmap: &web_sys::ImageBitmap, dpr: f64) {
    let (w, h) = (bitmap.width(), bitmap.height());
    if canvas.width() != w || canvas.height() != h {
        canvas.set_width(w);
        canvas.set_height(h);
        let style = canvas.style();
        let _ = style.set_property("width", &format!("{}px", (w as f64 / dpr).round()));
        let css_h = if dom.opts.compact { 200.0 } else { 260.0 };
        let _ = style.set_property("height", &format!("{css_h}px"));
    }
    let Ok(Some(ctx)) = canvas.get_context("2d") else { return };
    let Ok(ctx) = ctx.dyn_into::<web_sys::CanvasRenderingContext2d>() else { return };
    ctx.clear_rect(0.0, 0.0, w as f64, h as f64);
    let _ = ctx.draw_image_with_image_bitmap(bitmap, 0.0, 0.0);
}

/// Whether handle `id` still waits for request `seq` (the watchdog asks).
fn still_waiting(id: usize, seq: u32) -> bool {
    let mut waiting = false;
    with_instance(id, |_, st, _| waiting = st.in_flight.map(|(s, _)| s) == Some(seq));
    waiting
}

/// The worker is gone, and with it every request it held: each handle that
/// was waiting, or had edits pending, asks the next worker again.
fn on_worker_lost(why: &str) {
    let n = REGISTRY.with(|r| r.borrow().len());
    for id in 0..n {
        with_instance(id, |dom, st, id| {
            let lost = st.in_flight.take().is_some();
            if lost && !why.is_empty() {
                dom.status.set_text_content(Some(&format!("{why}; edit any field to try again.")));
                st.notes_key.clear();
                return;
            }
            if lost || st.dirty {
                st.dirty = false;
                schedule(st, id, true);
            }
        });
    }
}

/// The request of handle `id` took longer than the budget: its plots stay,
/// marked stale, and the field edited last says so.
fn on_timeout(id: usize) {
    with_instance(id, |dom, st, id| {
        st.stale = true;
        st.resimulate = true;
        st.in_flight = None;
        st.notes_key.clear();
        st.gave_up = Some(std::mem::take(&mut st.sent_texts));
        dom.host.set_attribute("data-busy", "0").ok();
        // Edits made while it ran are new texts: they are sent to the next worker.
        if std::mem::take(&mut st.dirty) {
            schedule(st, id, true);
        }
        dom.root.class_list().toggle_with_force("ftc-stale", true).ok();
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
            None => dom.status.set_text_content(Some(&format!("The simulation {msg}."))),
        }
        let n = dom.host.get_attribute("data-frames").and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
        dom.host.set_attribute("data-frames", &(n + 1).to_string()).ok();
    });
}

fn show_status_everywhere(msg: &str) {
    web_sys::console::error_1(&msg.into());
    if let Ok(list) = document().query_selector_all(".ftc-status") {
        for i in 0..list.length() {
            if let Some(n) = list.item(i) {
                n.set_text_content(Some(msg));
            }
        }
    }
}

fn clear_messages(dom: &Dom) {
    for (f, m) in &dom.messages {
        m.set_text_content(None);
        if let Some(i) = dom.inputs.get(f) {
            i.remove_attribute("aria-invalid").ok();
        }
    }
    dom.status.set_text_content(None);
    dom.warnings.set_text_content(None);
}

/// The message under its field, the offending range marked; errors on fields
/// without a visible input go to the status line with the same marking.
fn show_errors(dom: &Dom, st: &State, errs: &[Error]) {
    let doc = document();
    let mut status_parts: Vec<Element> = Vec::new();
    for e in errs {
        let field = e.field.as_str();
        let value = st.texts.get(field).cloned().unwrap_or_default();
        let block = el(&doc, "div", "ftc-error");
        if dom.messages.contains_key(field) {
            append(&block, &text(&doc, "span", "", &e.message));
        } else {
            let name = if label(field).is_empty() {
                field
            } else {
                label(field)
            };
            append(
                &block,
                &text(&doc, "span", "", &format!("{name}: {}", e.message)),
            );
        }
        if let Some((a, b)) = e.span {
            let a = floor_char(&value, a);
            let b = floor_char(&value, b.max(a)).max(a);
            let code = el(&doc, "code", "ftc-excerpt");
            append(&code, &text(&doc, "span", "", &value[..a]));
            let marked = if a == b { " " } else { &value[a..b] };
            append(&code, &text(&doc, "mark", "", marked));
            append(&code, &text(&doc, "span", "", &value[b..]));
            append(&block, &code);
        }
        match dom.messages.get(field) {
            Some(m) => {
                append(m, &block);
                if let Some(i) = dom.inputs.get(field) {
                    i.set_attribute("aria-invalid", "true").ok();
                }
            }
            None => status_parts.push(block),
        }
    }
    for p in status_parts {
        append(&dom.status, &p);
    }
}

fn floor_char(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

fn roots_text(r: &[[f64; 2]]) -> String {
    if r.is_empty() {
        return "none".into();
    }
    r.iter()
        .map(|z| {
            if z[1] == 0.0 {
                fmt(z[0])
            } else {
                format!(
                    "{} {} {}j",
                    fmt(z[0]),
                    if z[1] < 0.0 { "−" } else { "+" },
                    fmt(z[1].abs())
                )
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn show_design(dom: &Dom, st: &mut State, out: &PanelData, notes: bool) {
    let doc = document();
    for w in out.warnings.iter().filter(|_| notes) {
        // Under its field too, where the field has an input.
        if let Some(m) = dom.messages.get(w.field.as_str()) {
            append(m, &text(&doc, "div", "ftc-warn-inline", &w.message));
        }
        let li = el(&doc, "li", "ftc-warning");
        li.set_attribute("data-field", &w.field).ok();
        append(
            &li,
            &text(&doc, "strong", "", &format!("{}: ", label(&w.field))),
        );
        append(&li, &text(&doc, "span", "", &w.message));
        append(&dom.warnings, &li);
    }
    if let (Some(p), Some(blocks)) = (&dom.panel, &out.blocks) {
        while p.child_element_count() > 1 {
            if let Some(c) = p.last_element_child() {
                c.remove();
            }
        }
        let table = el(&doc, "table", "ftc-blocks");
        let head = el(&doc, "tr", "");
        for h in [
            "block",
            "transfer function",
            "poles",
            "zeros",
            "stable",
            "proper",
            "minimum phase",
        ] {
            append(&head, &text(&doc, "th", "", h));
        }
        append(&table, &head);
        for b in blocks {
            let tr = el(&doc, "tr", "");
            tr.set_attribute("data-field", &b.field).ok();
            for c in [
                b.name.clone(),
                b.text.clone(),
                roots_text(&b.facts.poles),
                roots_text(&b.facts.zeros),
                yes(b.facts.stable),
                yes(b.facts.proper),
                yes(b.facts.minimum_phase),
            ] {
                append(&tr, &text(&doc, "td", "", &c));
            }
            append(&table, &tr);
        }
        append(p, &table);
        let lp = text(
            &doc,
            "p",
            "",
            &format!(
                "Loop poles (reference generators excluded) before the fault: {}; after: {}. {} states in the simulated loop.",
                roots_text(&out.loop_poles.healthy),
                roots_text(&out.loop_poles.faulted),
                out.states
            ),
        );
        append(p, &lp);
    }
    if let Some(m) = &dom.metrics {
        let mm = &out.metrics;
        let mut rows: Vec<(&str, String)> = Vec::new();
        let mut row = |k: &'static str, v: String| rows.push((k, v));
        row(
            "max |y − y_nominal| after the fault",
            format!(
                "{} compensated, {} uncompensated",
                fmt(mm.max_error_compensated),
                fmt(mm.max_error_uncompensated)
            ),
        );
        row(
            "RMS of y − y_nominal after the fault",
            format!(
                "{} compensated, {} uncompensated",
                fmt(mm.rms_error_compensated),
                fmt(mm.rms_error_uncompensated)
            ),
        );
        row(
            "steady-state error amplitude",
            match (mm.predicted_error_amplitude, mm.measured_error_amplitude) {
                (Some(p), Some(me)) => format!("predicted {} (A·s·|q(1+Q) − 1|·|G1| at ω), measured {} over the last period", fmt(p), fmt(me)),
                (Some(p), None) => format!("predicted {}; the horizon ends less than a period after the fault", fmt(p)),
                _ => "no prediction: r1 is not a single sinusoid, or the plant differs from the model".into(),
            },
        );
        row(
            "max |d̂ − lost output| after the fault",
            fmt(mm.max_estimate_error),
        );
        row(
            "peak |u2| over the samples",
            format!("{} at t = {} s", fmt(mm.peak_u2), fmt(mm.peak_u2_time)),
        );
        if let Some(u) = mm.u2_after_fault {
            row("u2 just after the fault, u2(t_f+)", fmt(u));
        }
        // The same rows as last time: only the values that changed are rewritten.
        let same_rows = st.metric_rows.len() == rows.len()
            && st.metric_rows.iter().zip(&rows).all(|(a, b)| a.0 == b.0);
        let dds = m.query_selector_all("dd").ok();
        if let Some(dds) = dds.filter(|d| same_rows && d.length() as usize == rows.len()) {
            for (i, (old, new)) in st.metric_rows.iter().zip(&rows).enumerate() {
                if old.1 != new.1 {
                    if let Some(dd) = dds.item(i as u32) {
                        dd.set_text_content(Some(&new.1));
                    }
                }
            }
        } else {
            m.set_text_content(None);
            let dl = el(&doc, "dl", "");
            for (k, v) in &rows {
                append(&dl, &text(&doc, "dt", "", k));
                append(&dl, &text(&doc, "dd", "", v));
            }
            append(m, &text(&doc, "h2", "", "After the fault"));
            append(m, &dl);
        }
        st.metric_rows = rows.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
    }
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}

/// Writes the URL now when an edit starts (a new history entry) or once the
/// committed edit's answer is in (closing the entry, so the next edit opens
/// another), and otherwise once typing or dragging pauses: a history write
/// costs the main thread more than the rest of a frame's work.
fn url_soon(st: &mut State, id: usize) {
    let Some(w) = web_sys::window() else { return };
    if let Some(t) = st.url_timer.take() {
        w.clear_timeout_with_handle(t);
    }
    let committed = st.commit_pending && st.in_flight.is_none() && !st.dirty;
    if committed || !st.entry_open {
        push_url(st, !st.entry_open);
        st.entry_open = !committed;
        st.commit_pending = false;
        return;
    }
    let cb = Closure::once_into_js(move || {
        with_instance(id, |_, st, _| {
            st.url_timer = None;
            push_url(st, false);
        })
    });
    st.url_timer = w
        .set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), 300)
        .ok();
}

/// Writes the scenario into the URL: a new history entry, or over the current one.
fn push_url(st: &State, push: bool) {
    let Ok(sc) = scenario_from(&st.texts) else {
        return;
    };
    let frag = sc.to_fragment();
    let Some(win) = web_sys::window() else { return };
    let current = win.location().hash().unwrap_or_default();
    let want = if frag.is_empty() {
        String::new()
    } else {
        format!("#{frag}")
    };
    if current.trim_start_matches('#') == want.trim_start_matches('#') {
        return;
    }
    let url = if want.is_empty() {
        win.location().pathname().unwrap_or_default()
    } else {
        want
    };
    if let Ok(h) = win.history() {
        let _ = if push {
            h.push_state_with_url(&JsValue::NULL, "", Some(&url))
        } else {
            h.replace_state_with_url(&JsValue::NULL, "", Some(&url))
        };
    }
}

fn restore_from_url(id: usize) {
    let hash = web_sys::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    let (sc, err) = match Scenario::from_fragment(&hash) {
        Ok(s) => (s, None),
        Err(e) => (Scenario::default(), Some(e)),
    };
    load_scenario(id, &sc);
    if let Some(e) = err {
        note(
            id,
            &format!("The link's scenario was not valid ({e}); showing the paper's example."),
        );
    }
}

fn load_scenario(id: usize, sc: &Scenario) {
    with_instance(id, |dom, st, id| {
        // A loaded scenario is a committed edit: its answer closes the history entry.
        st.commit_pending = true;
        st.texts = scenario_texts(sc);
        for (f, e) in &dom.inputs {
            set_input_value(e, &sc.get(f));
        }
        if let Some(s) = &dom.slider {
            s.set_max(&sc.get("t_end"));
            s.set_value(&sc.get("fault_time"));
        }
        open_mismatch_if_set(dom, sc);
        st.edit_time = Some(perf_now());
        schedule(st, id, true);
    });
}

/// A real plant that differs from the model should not hide in a closed section.
fn open_mismatch_if_set(dom: &Dom, sc: &Scenario) {
    if !sc.plant_g1.trim().is_empty() || !sc.plant_g2.trim().is_empty() {
        if let Ok(Some(d)) = dom.root.query_selector(".ftc-advanced") {
            d.set_attribute("open", "").ok();
        }
    }
}

/// (name, changes to the paper's example)
const PRESETS: &[(&str, &[(&str, &str)])] = &[
    ("The paper's example (section 5)", &[]),
    ("Slow q: larger residual error", &[("q", "1/(0.5s+1)")]),
    (
        "Non-minimum-phase G2 (warning)",
        &[("g2", "(-s+6)/((s+4)(s+5))"), ("t_end", "12")],
    ),
    ("Q ≠ 0: d̂ = (1+Q)G1u1 (Theorem 3.2)", &[("Q", "0.5/(s+10)")]),
    (
        "Plant–model mismatch",
        &[
            ("plant_g1", "1.3(s+3)/((s+1)(s+2.5))"),
            ("plant_g2", "1.1(s+6)/((s+4)(s+5))"),
        ],
    ),
    ("Partial fault: 40 % output loss", &[("severity", "0.4")]),
    (
        "Actuator loss with a step reference",
        &[
            ("fault_mode", "actuator-loss"),
            ("r1", "step(t-1) + 0.3*sin(2t)"),
        ],
    ),
];

fn apply_preset(id: usize, i: usize) {
    let Some((_, changes)) = PRESETS.get(i) else {
        return;
    };
    let mut sc = Scenario::default();
    for (f, v) in changes.iter() {
        let _ = sc.set(f, v);
    }
    with_instance(id, |_, st, _| st.entry_open = false);
    load_scenario(id, &sc);
}

fn download_url(url: &str, name: &str) {
    let doc = document();
    let a = el(&doc, "a", "");
    a.set_attribute("href", url).ok();
    a.set_attribute("download", name).ok();
    if let Some(body) = doc.body() {
        let _ = body.append_child(&a);
        if let Some(h) = a.dyn_ref::<HtmlElement>() {
            h.click();
        }
        a.remove();
    }
}

fn download_text(content: &str, mime: &str, name: &str) {
    let parts = js_sys::Array::of1(&JsValue::from_str(content));
    let opts = web_sys::BlobPropertyBag::new();
    opts.set_type(mime);
    let Ok(blob) = web_sys::Blob::new_with_str_sequence_and_options(&parts, &opts) else {
        return;
    };
    let Ok(url) = web_sys::Url::create_object_url_with_blob(&blob) else {
        return;
    };
    download_url(&url, name);
    let _ = web_sys::Url::revoke_object_url(&url);
}

fn export(id: usize, what: &str) {
    with_instance(id, |dom, st, id| match what {
        "csv" => {
            if st.simulated {
                let msg = js_sys::Object::new();
                let _ = js_sys::Reflect::set(&msg, &"kind".into(), &"csv".into());
                let _ = js_sys::Reflect::set(&msg, &"handle".into(), &(id as u32).into());
                st.csv_wanted = engine::post(&msg);
            }
        }
        "json" => {
            if let Ok(sc) = scenario_from(&st.texts) {
                download_text(&sc.to_json(), "application/json", "ftc-scenario.json");
            }
        }
        "link" => {
            let href = web_sys::window()
                .and_then(|w| w.location().href().ok())
                .unwrap_or_default();
            if let Some(l) = &dom.link {
                l.set_value(&href);
                l.select();
            }
            if let Some(w) = web_sys::window() {
                let _ = w.navigator().clipboard().write_text(&href);
            }
            dom.status.set_text_content(Some(
                "Link copied (it is also in the box beside the button).",
            ));
        }
        _ => {}
    });
}

/// The wasm twin of `ftc bench`, for node: the paper's scenario re-simulated
/// `reps` times; JSON with median and min milliseconds.
#[wasm_bindgen]
pub fn bench_json(reps: usize) -> String {
    match crate::bench::run_with(&Scenario::default(), reps.max(1), perf_now) {
        Ok(s) => serde_json::to_string(&s).unwrap_or_default(),
        Err(e) => format!("{{\"error\":{:?}}}", e.to_string()),
    }
}

/// For the browser tests of the crash path: panics on purpose.
#[wasm_bindgen]
pub fn debug_panic() {
    with_instance(0, |_, _, _| panic!("a deliberate panic from debug_panic()"));
}
