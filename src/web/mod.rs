//! The only module that touches the DOM. It mounts any number of independent
//! playground handles on one page: the full playground (`mount_playground`)
//! and embedded widgets (`mount_widget`), each re-simulating and redrawing in
//! the next animation frame after an edit.
//!
//! Text from users, attributes and the URL only ever reaches the page through
//! `textContent` and input values, never as markup.

use crate::design::Design;
use crate::error::Error;
use crate::plot::{self, Figure};
use crate::scenario::{FaultMode, Scenario, FIELDS};
use crate::simulate::{simulate, Outcome};
use plotters::prelude::IntoDrawingArea;
use plotters_canvas::CanvasBackend;
use std::cell::RefCell;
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
    last: Option<(Rc<Outcome>, Scenario)>,
    stale: bool,
    frame_pending: bool,
    resimulate: bool,
    edit_time: Option<f64>,
    /// The fields the design panel was last built from; dragging the fault
    /// time leaves them unchanged, and the table is not rebuilt.
    panel_key: String,
    /// What each canvas last showed (size, staleness, the fields it depends on):
    /// a canvas whose key is unchanged is not redrawn.
    drawn: Vec<String>,
    /// The history entry of the edit in progress exists: typing replaces it,
    /// and a committed edit (change event) closes it, so Back undoes one edit.
    entry_open: bool,
}

struct Entry {
    dom: Rc<Dom>,
    state: Rc<RefCell<State>>,
}

thread_local! {
    static REGISTRY: RefCell<Vec<Entry>> = const { RefCell::new(Vec::new()) };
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
            .and_then(|v| v.get(id).map(|e| (e.dom.clone(), e.state.clone())))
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
                    if let Some(e) = v.get_mut(id) {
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
    let id = mount(root, opts, scenario_texts(&sc));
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

/// An embedded widget: the scenario and what to show come from the element's
/// attributes (g1, g2, q, estimator-q, r1, r2, fault-time, mode, severity,
/// plant-g1, plant-g2, t-end, dt; plots, inputs, compact, readonly).
#[wasm_bindgen]
pub fn mount_widget(root: Element) -> Result<(), JsValue> {
    let attr = |n: &str| root.get_attribute(n);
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
    let id = mount(root, opts, texts);
    if !unknown.is_empty() {
        note(id, &unknown.join("; "));
    }
    Ok(())
}

/// Builds the handle's DOM and registers it; returns its id.
fn mount(root: Element, opts: Options, texts: HashMap<String, String>) -> usize {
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
        r.borrow_mut().push(Entry {
            dom: dom.clone(),
            state,
        })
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
    let on_resize = Closure::<dyn FnMut(js_sys::Array)>::new(move |_| {
        with_instance(id, |_, st, id| schedule(st, id, false));
    });
    if let Ok(ro) = web_sys::ResizeObserver::new(on_resize.as_ref().unchecked_ref()) {
        ro.observe(&root);
        std::mem::forget(ro);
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
            st.entry_open = false;
        }
    });
}

fn on_slider(id: usize, value: &str, commit: bool) {
    with_instance(id, |dom, st, id| {
        st.edit_time = Some(perf_now());
        if let Some(e) = dom.inputs.get("fault_time") {
            set_input_value(e, value);
        }
        st.texts.insert("fault_time".into(), value.to_string());
        schedule(st, id, true);
        if commit {
            st.entry_open = false;
        }
    });
}

/// Coalesces bursts of edits into one re-simulation in the next animation frame.
fn schedule(st: &mut State, id: usize, resimulate: bool) {
    st.resimulate |= resimulate;
    if st.frame_pending {
        return;
    }
    st.frame_pending = true;
    let cb = Closure::once_into_js(move || frame(id));
    if let Some(w) = web_sys::window() {
        let _ = w.request_animation_frame(cb.unchecked_ref());
    }
}

/// The scenario from the current texts, or every field error.
fn scenario_from(texts: &HashMap<String, String>) -> Result<Scenario, Vec<Error>> {
    let mut sc = Scenario::default();
    let mut errs = Vec::new();
    for f in FIELDS {
        if let Some(v) = texts.get(f) {
            if let Err(e) = sc.set(f, v) {
                errs.push(e);
            }
        }
    }
    if errs.is_empty() {
        Ok(sc)
    } else {
        Err(errs)
    }
}

fn frame(id: usize) {
    with_instance(id, |dom, st, _| {
        let start = perf_now();
        st.frame_pending = false;
        if st.resimulate {
            st.resimulate = false;
            let result = scenario_from(&st.texts).and_then(|sc| {
                let d = Design::build(&sc)?;
                let out = simulate(&d).map_err(|e| vec![e])?;
                Ok((d, out, sc))
            });
            clear_messages(dom);
            match result {
                Ok((d, out, sc)) => {
                    st.stale = false;
                    let key: String = [
                        "g1",
                        "g2",
                        "q",
                        "Q",
                        "plant_g1",
                        "plant_g2",
                        "fault_mode",
                        "severity",
                    ]
                    .iter()
                    .map(|f| sc.get(f))
                    .collect::<Vec<_>>()
                    .join("\u{1f}");
                    let rebuild_panel = key != st.panel_key;
                    st.panel_key = key;
                    show_design(dom, &d, &out, rebuild_panel);
                    st.last = Some((Rc::new(out), sc));
                    if dom.opts.full {
                        push_url(st);
                    }
                }
                Err(errs) => {
                    st.stale = true;
                    show_errors(dom, st, &errs);
                }
            }
        }
        let drawn = perf_now();
        draw_all(dom, st);
        let end = perf_now();
        dom.root
            .set_attribute("data-simulate-ms", &format!("{:.2}", drawn - start))
            .ok();
        dom.root
            .set_attribute("data-draw-ms", &format!("{:.2}", end - drawn))
            .ok();
        let work = end - start;
        let total = st.edit_time.take().map(|t| end - t);
        dom.root
            .set_attribute("data-frame-ms", &format!("{work:.2}"))
            .ok();
        if let Some(t) = total {
            dom.root
                .set_attribute("data-edit-to-pixels-ms", &format!("{t:.2}"))
                .ok();
        }
        let n = dom
            .root
            .get_attribute("data-frames")
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0);
        dom.root
            .set_attribute("data-frames", &(n + 1).to_string())
            .ok();
    });
}

fn draw_all(dom: &Dom, st: &mut State) {
    let Some((out, sc)) = &st.last else { return };
    let dpr = web_sys::window()
        .map(|w| w.device_pixel_ratio())
        .unwrap_or(1.0)
        .max(1.0);
    st.drawn.resize(dom.canvases.len(), String::new());
    for (i, (fig, canvas)) in dom.canvases.iter().enumerate() {
        let parent_w = canvas
            .parent_element()
            .map(|p| p.client_width())
            .unwrap_or(600)
            .max(200) as f64;
        let css_h = if dom.opts.compact { 200.0 } else { 260.0 };
        let (w, h) = (
            (parent_w * dpr).round() as u32,
            (css_h * dpr).round() as u32,
        );
        if canvas.width() != w || canvas.height() != h {
            canvas.set_width(w);
            canvas.set_height(h);
            let style = canvas.style();
            let _ = style.set_property("width", &format!("{parent_w}px"));
            let _ = style.set_property("height", &format!("{css_h}px"));
        }
        // Figures 2 and 3 (plant normal, plant broken throughout) do not depend on
        // the fault time: dragging the slider leaves them as they are.
        let independent_of_tf = matches!(fig, Figure::EstimatorNormal | Figure::EstimatorBroken);
        let fields: Vec<String> = FIELDS
            .iter()
            .filter(|f| !(independent_of_tf && **f == "fault_time"))
            .map(|f| sc.get(f))
            .collect();
        let key = format!("{w}x{h}|{}|{}", st.stale, fields.join("\u{1f}"));
        if st.drawn[i] == key {
            continue;
        }
        st.drawn[i] = key;
        let Some(backend) = MeasuredCanvas::new(canvas) else {
            continue;
        };
        let area = backend.into_drawing_area();
        let t0 = perf_now();
        if let Err(e) = plot::draw(&area, *fig, out, sc, dpr, st.stale) {
            dom.status.set_text_content(Some(&e.to_string()));
        }
        canvas
            .set_attribute("data-draw-ms", &format!("{:.2}", perf_now() - t0))
            .ok();
    }
    dom.root
        .class_list()
        .toggle_with_force("ftc-stale", st.stale)
        .ok();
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

fn show_design(dom: &Dom, d: &Design, out: &Outcome, rebuild_panel: bool) {
    let doc = document();
    for w in &out.warnings {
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
    if let Some(p) = dom.panel.as_ref().filter(|_| rebuild_panel) {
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
        for b in d.blocks() {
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
        m.set_text_content(None);
        let mm = &out.metrics;
        let dl = el(&doc, "dl", "");
        let row = |k: &str, v: String| {
            append(&dl, &text(&doc, "dt", "", k));
            append(&dl, &text(&doc, "dd", "", &v));
        };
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
        append(m, &text(&doc, "h2", "", "After the fault"));
        append(m, &dl);
    }
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}

fn push_url(st: &mut State) {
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
    let push = !st.entry_open;
    st.entry_open = true;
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
    with_instance(id, |dom, st, _| match what {
        "csv" => {
            if let Some((out, _)) = &st.last {
                download_text(&out.traces.to_csv(), "text/csv", "ftc-traces.csv");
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

/// plotters-canvas drawing, with text measured by the canvas itself (and
/// cached) instead of plotters' default, which inserts a styled span into the
/// page for every label: slow, and blocked by the Content-Security-Policy.
struct MeasuredCanvas {
    inner: CanvasBackend,
    ctx: web_sys::CanvasRenderingContext2d,
}

thread_local! {
    static TEXT_SIZES: RefCell<HashMap<(String, String), (u32, u32)>> = RefCell::new(HashMap::new());
}

impl MeasuredCanvas {
    fn new(canvas: &HtmlCanvasElement) -> Option<MeasuredCanvas> {
        let ctx = canvas.get_context("2d").ok()??.dyn_into().ok()?;
        Some(MeasuredCanvas {
            inner: CanvasBackend::with_canvas_object(canvas.clone())?,
            ctx,
        })
    }
}

use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

impl DrawingBackend for MeasuredCanvas {
    type ErrorType = <CanvasBackend as DrawingBackend>::ErrorType;
    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }
    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(p, c)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(a, b, s)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        p: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(p, s)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(c, r, s, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        v: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(v, s)
    }
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_text(text, style, pos)
    }
    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        // The same font string plotters-canvas draws with.
        let font = format!(
            "{} {}px {}",
            style.style().as_str(),
            style.size(),
            style.family().as_str()
        );
        let key = (text.to_string(), font);
        if let Some(v) = TEXT_SIZES.with(|m| m.borrow().get(&key).copied()) {
            return Ok(v);
        }
        self.ctx.set_font(&key.1);
        let width = self
            .ctx
            .measure_text(text)
            .map(|m| m.width())
            .unwrap_or(0.0);
        let v = (width.ceil() as u32, (style.size() * 1.2).ceil() as u32);
        TEXT_SIZES.with(|m| {
            let mut m = m.borrow_mut();
            if m.len() > 20_000 {
                m.clear();
            }
            m.insert(key, v);
        });
        Ok(v)
    }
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
