//! Mounting handles: the full playground, widgets (into a shadow root, from
//! their attributes), their removal; the DOM each is built from.

use super::*;

/// The full playground into `root`: every input, every plot, the design
/// panel, presets, exports and the scenario in the URL fragment.
#[wasm_bindgen]
pub fn mount_playground(root: Element) -> Result<(), JsValue> {
    let opts = Options {
        plots: figure::ALL.to_vec(),
        inputs: FIELDS.to_vec(),
        compact: false,
        readonly: false,
        full: true,
        goal: None,
    };
    let (texts, odd) = super::history::texts_from_url();
    let id = mount(root.clone(), root, opts, texts);
    if let Some(n) = odd {
        note(id, &n);
    }
    super::history::sweep_from_url();
    let win = web_sys::window().ok_or("no window")?;
    let on_pop = Closure::<dyn FnMut(web_sys::Event)>::new(move |_| restore_from_url(id));
    win.add_event_listener_with_callback("popstate", on_pop.as_ref().unchecked_ref())?;
    win.add_event_listener_with_callback("hashchange", on_pop.as_ref().unchecked_ref())?;
    on_pop.forget();
    Ok(())
}

/// A message that stays until the page reloads (the status line is rewritten every frame).
pub(super) fn note(id: usize, msg: &str) {
    with_instance(id, |dom, _, _| {
        let n = text(&document(), "p", "ftc-status ftc-note", msg);
        let _ = dom.root.prepend_with_node_1(&n);
    });
}

pub(super) fn scenario_texts(sc: &Scenario) -> HashMap<String, String> {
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
    for f in &crate::scenario::FIELD_TABLE {
        if let Some(v) = attr(f.attr) {
            texts.insert(f.key.to_string(), v);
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
                        "plots: unknown plot '{}' (use fig2, fig3, fig4, recovery, effort, bode)",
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
                // A field's key or its attribute name (fault_time or fault-time).
                let f = crate::scenario::find_field(k).map(|f| f.key);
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
        goal: attr("goal"),
    };
    // An author's mistake in the goal is said at once, with the part marked.
    if let Some(g) = opts.goal.as_deref() {
        if let Err(e) = crate::goal::Goal::parse(g) {
            let part = e.span.and_then(|(a, b)| g.get(a..b)).unwrap_or(g);
            unknown.push(format!("goal: {} (at '{part}')", e.message));
        }
    }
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
    let entry = REGISTRY.with(|r| {
        r.try_borrow_mut()
            .ok()
            .and_then(|mut v| v.get_mut(id).and_then(Option::take))
    });
    if let Some(e) = entry {
        // An answer or a timer still under way for it does nothing from now on.
        if let Ok(mut st) = e.state.try_borrow_mut() {
            st.edit.remove();
        }
        if let Some(ro) = e.dom.resize.borrow_mut().take() {
            ro.disconnect();
        }
        if let Some(io) = e.dom.sight.borrow_mut().take() {
            io.disconnect();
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
///
/// Long because it builds the handle's DOM top to bottom in the page's order, each piece beside the listeners that serve it; split by section, the parts would pass a dozen shared elements between them.
pub(super) fn mount(
    host: Element,
    root: Element,
    opts: Options,
    texts: HashMap<String, String>,
) -> usize {
    install_panic_hook();
    MOUNTING.with(|m| *m.borrow_mut() = Some(Vec::new()));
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
    let mut inputs = FieldMap::new();
    let mut messages = FieldMap::new();
    let mut echoes = FieldMap::new();
    let mut slider = None;
    // Fields outside the main section go into closed <details>, one per section.
    let mut sections: Vec<(Section, Element)> = Vec::new();
    for &field in &opts.inputs {
        let section = crate::scenario::find_field(field).map_or(Section::Main, |f| f.section);
        let container = if section != Section::Main && opts.full {
            match sections.iter().find(|(s, _)| *s == section) {
                Some((_, d)) => d.clone(),
                None => {
                    let d = el(&doc, "details", "ftc-advanced");
                    d.set_attribute(
                        "data-section",
                        match section {
                            Section::Mismatch => "mismatch",
                            _ => "beyond",
                        },
                    )
                    .ok();
                    let title = match section {
                        Section::Mismatch => "Real plant differing from the model (mismatch)",
                        _ => "Beyond the ideal loop: fault kinds, repair, trigger, actuator limit",
                    };
                    append(&d, &text(&doc, "summary", "", title));
                    sections.push((section, d.clone()));
                    d
                }
            }
        } else {
            form.clone()
        };
        // Each field is a form of its own: Chromium's autofill reads the whole
        // form a typed-in field belongs to, and the page's fifty formless
        // controls made one form that cost about 100 forced layouts (3-8 ms) a
        // keystroke. The `submit` that Enter would send is cancelled below.
        let wrap = el(&doc, "form", "ftc-field");
        wrap.set_attribute("data-field", field).ok();
        let input_id = format!("ftc{id}-{field}");
        let lab = text(&doc, "label", "", label(field));
        lab.set_attribute("for", &input_id).ok();
        append(&wrap, &lab);
        let value = texts.get(field).cloned().unwrap_or_default();
        let choices = crate::scenario::find_field(field).map_or(&[][..], |f| f.choices);
        let input: Element = if !choices.is_empty() {
            let s = el(&doc, "select", "");
            for (value, name) in choices {
                let o = text(&doc, "option", "", name);
                o.set_attribute("value", value).ok();
                append(&s, &o);
            }
            s
        } else {
            let i = el(&doc, "input", "");
            let numeric = crate::scenario::find_field(field).is_some_and(|f| f.numeric);
            // A number is typed as text (the keyboard a phone shows for decimals):
            // a number input would sanitise it silently (`1,5` to 15, a pasted
            // minus sign dropped, `1e400` to an empty field); the field's own
            // parser says what is wrong instead, at its place.
            i.set_attribute("type", "text").ok();
            if numeric {
                i.set_attribute("inputmode", "decimal").ok();
            }
            i.set_attribute("spellcheck", "false").ok();
            i.set_attribute("autocomplete", "off").ok();
            if field.starts_with("plant_") {
                i.set_attribute("placeholder", "same as the model").ok();
            }
            if matches!(field, "repair_time" | "u2_limit") {
                i.set_attribute("placeholder", "none").ok();
            }
            if field == "fault_when" {
                i.set_attribute("placeholder", "off (e.g. y > 0.9)").ok();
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
        // The transfer function as the parser read it, under the field
        // (`1/(2s+1)(s+3)` reads as (s + 3)/(2 s + 1), which this shows).
        if TF_FIELDS.contains(&field) {
            let echo = el(&doc, "div", "ftc-echo");
            append(&wrap, &echo);
            echoes.insert(field, echo);
        }
        let msg = el(&doc, "div", "ftc-msg");
        msg.set_id(&format!("{input_id}-msg"));
        msg.set_attribute("aria-live", "polite").ok();
        append(&wrap, &msg);
        append(&container, &wrap);
        inputs.insert(field, input);
        messages.insert(field, msg);
    }

    // The sections go last, whatever the order of the fields.
    for (_, d) in &sections {
        append(&form, d);
    }
    listen(&form, "submit", |e| e.prevent_default());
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
            ("Export python-control script", "python"),
            ("Export MATLAB script", "matlab"),
            ("Copy link", "link"),
        ] {
            let b = text(&doc, "button", "", name);
            b.set_attribute("type", "button").ok();
            if what == "csv" {
                // The page's memory budget, said where it binds.
                b.set_attribute(
                    "title",
                    &format!(
                        "Every sample of the last run, built in chunks. The page simulates at most {} samples \
                         (horizon / step + 1); ftc simulate on the command line goes to {}.",
                        thousands(crate::scenario::PAGE_MAX_SAMPLES),
                        thousands(crate::scenario::MAX_SAMPLES)
                    ),
                )
                .ok();
            }
            let what = what.to_string();
            listen(&b, "click", move |_| export(id, &what));
            append(&toolbar, &b);
        }
        // Why an export was refused, beside the buttons that asked.
        let refusal = el(&doc, "span", "ftc-export-note");
        refusal.set_attribute("role", "status").ok();
        append(&toolbar, &refusal);
        let l = el(&doc, "input", "ftc-link");
        l.set_attribute("readonly", "").ok();
        l.set_attribute("aria-label", "Link to this scenario").ok();
        let l: HtmlInputElement = l.unchecked_into();
        append(&toolbar, &l);
        link = Some(l);
    }

    let (live_bar, live) = if opts.full {
        let (bar, controls) = super::clock::build_bar(&doc, id);
        (Some(bar), Some(controls))
    } else {
        (None, None)
    };
    let plots = el(&doc, "div", "ftc-plots");
    let mut canvases = Vec::new();
    for &fig in &opts.plots {
        let fig_el = el(&doc, "figure", "ftc-plot");
        fig_el.set_attribute("data-plot", fig.key()).ok();
        // One canvas per plot, one layer for the compositor: the worker keeps
        // the static layer (axes, grid, labels) and draws each picture whole on
        // it (or sends it as a bitmap where the canvas cannot be transferred).
        let layers = el(&doc, "div", "ftc-layers");
        layers.set_attribute("role", "img").ok();
        layers.set_attribute("aria-label", fig.title()).ok();
        let c = el(&doc, "canvas", "");
        c.set_attribute("aria-hidden", "true").ok();
        append(&layers, &c);
        let plot = PlotCanvas::new(c.unchecked_into());
        append(&fig_el, &layers);
        if opts.full {
            let b = text(&doc, "button", "ftc-png", "PNG");
            b.set_attribute("type", "button").ok();
            b.set_attribute("aria-label", &format!("Download {} as PNG", fig.title()))
                .ok();
            let pc = plot.clone();
            let key = fig.key();
            listen(&b, "click", move |_| {
                if let Some(url) = pc.png() {
                    download_url(&url, &format!("ftc-{key}.png"));
                }
            });
            append(&fig_el, &b);
        }
        {
            // The values under the pointer, from the worker, which holds the plot's data:
            // ω and each block's gain and phase, or t and each curve's value.
            let tip = el(&doc, "div", "ftc-tip");
            tip.set_attribute("hidden", "").ok();
            tip.set_attribute("role", "status").ok();
            append(&fig_el, &tip);
            let (t1, t2) = (tip.clone(), tip.clone());
            let area = layers.clone();
            let i = canvases.len();
            let time_plot = fig != Figure::Bode;
            listen(&layers, "pointermove", move |e| {
                if let Some(e) = e.dyn_ref::<web_sys::MouseEvent>() {
                    let r = area.get_bounding_client_rect();
                    on_plot_hover(id, fig, i, e.client_x() as f64 - r.left(), r.width(), &t1);
                }
            });
            listen(&layers, "pointerleave", move |_| on_plot_leave(id, &t2));
            if time_plot {
                listen_zoom(&layers, id, i);
            }
        }
        append(&plots, &fig_el);
        canvases.push((fig, plot));
    }

    let (maps_section, maps) = if opts.full {
        let (s, m) = super::pzmap::build(&doc, id);
        (Some(s), m)
    } else {
        (None, Vec::new())
    };
    let warnings = el(&doc, "ul", "ftc-warnings");
    let (panel, metrics) = if opts.full {
        let p = el(&doc, "section", "ftc-panel");
        append(&p, &text(&doc, "h2", "", "Design"));
        let m = el(&doc, "div", "ftc-metrics");
        (Some(p), Some(m))
    } else {
        (None, None)
    };

    let goal = opts.goal.as_ref().map(|g| {
        let first = match crate::goal::Goal::parse(g) {
            Ok(_) => "Goal: checking…",
            Err(_) => "Goal not checked: the goal has an error (above).",
        };
        let g = text(&doc, "p", "ftc-goal", first);
        g.set_attribute("role", "status").ok();
        g
    });
    append(&root, &status);
    if let Some(g) = &goal {
        append(&root, g);
    }
    append(&root, &form);
    if opts.full {
        append(&root, &toolbar);
    }
    if let Some(b) = &live_bar {
        append(&root, b);
    }
    append(&root, &warnings);
    append(&root, &plots);
    if let Some(m) = &maps_section {
        append(&root, m);
    }
    if let (Some(p), Some(m)) = (&panel, &metrics) {
        append(&root, m);
        append(&root, p);
    }
    if opts.full {
        append(&root, &super::sweep::build(&doc, id));
    }

    let dom = Rc::new(Dom {
        id,
        root: root.clone(),
        host,
        resize: RefCell::new(None),
        sight: RefCell::new(None),
        inputs,
        messages,
        echoes,
        slider,
        canvases,
        status,
        panel,
        metrics,
        warnings,
        link,
        goal,
        live,
        maps,
        opts,
    });
    let state = Rc::new(RefCell::new(State {
        texts,
        edit: crate::edit_loop::EditLoop::new(),
        ..State::default()
    }));
    REGISTRY.with(|r| {
        r.borrow_mut().push(Some(Entry {
            dom: dom.clone(),
            state,
            owned: Vec::new(),
            crashed: std::cell::Cell::new(false),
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
    // Redraw (without re-simulating) when the plots' width changes.
    // The widths are read here, where layout is fresh, and not in the frame,
    // where reading them would force a layout after every edit. The handle's
    // height changes with its panel after most answers: that redraws nothing.
    let on_resize = Closure::<dyn FnMut(js_sys::Array)>::new(move |_| {
        with_instance(id, |dom, st, id| {
            let widths: Vec<f64> = dom.canvases.iter().map(|(_, c)| parent_width(&c.shown())).collect();
            if widths != st.widths {
                st.widths = widths;
                schedule(st, id, false)
            }
        });
    });
    if let Ok(ro) = web_sys::ResizeObserver::new(on_resize.as_ref().unchecked_ref()) {
        ro.observe(&root);
        *dom.resize.borrow_mut() = Some(ro);
    }
    keep(on_resize);
    // How much of each plot is in the viewport: a preview draws only those with
    // a tenth of their area in view (a row of pixels at the window's edge, as the
    // effort plot at 1400 × 1000, waits for the full run), a live frame those in
    // view at all (live mode has no full run to catch up); a plot that comes into
    // view while its full run is owed is brought up to date at once.
    let on_sight = Closure::<dyn FnMut(js_sys::Array)>::new(move |entries: js_sys::Array| {
        with_instance(id, |dom, st, id| {
            st.in_view.resize(dom.canvases.len(), 1.0);
            let mut shown = false;
            for e in entries.iter() {
                let Ok(e) = e.dyn_into::<web_sys::IntersectionObserverEntry>() else {
                    continue;
                };
                let target = e.target();
                if let Some(i) = dom.canvases.iter().position(|(_, c)| {
                    c.shown()
                        .parent_node()
                        .is_some_and(|p| p.is_same_node(Some(&target)))
                }) {
                    // Touching the viewport's edge intersects with a ratio of 0.
                    let share = if e.is_intersecting() {
                        e.intersection_ratio().max(f64::MIN_POSITIVE)
                    } else {
                        0.0
                    };
                    shown |= st.in_view[i] < IN_VIEW && share >= IN_VIEW;
                    st.in_view[i] = share;
                }
            }
            if shown && st.live.is_none() {
                let more = st.edit.came_into_view();
                super::frame::queue(id, &more);
            }
        });
    });
    let sight = web_sys::IntersectionObserverInit::new();
    sight.set_threshold(&js_sys::Array::of2(&0.0.into(), &IN_VIEW.into()));
    if let Ok(io) =
        web_sys::IntersectionObserver::new_with_options(on_sight.as_ref().unchecked_ref(), &sight)
    {
        // Each plot's container: a canvas may be replaced (a worker restart).
        for (_, c) in &dom.canvases {
            if let Some(p) = c.shown().parent_element() {
                io.observe(&p);
            }
        }
        *dom.sight.borrow_mut() = Some(io);
    }
    keep(on_sight);
    with_instance(id, |dom, st, id| {
        open_mismatch_if_set(dom, &st.texts);
        schedule(st, id, true)
    });
    let owned = MOUNTING.with(|m| m.borrow_mut().take()).unwrap_or_default();
    REGISTRY.with(|r| {
        if let Some(Some(e)) = r.borrow_mut().get_mut(id) {
            e.owned = owned;
        }
    });
    id
}

/// A scenario attribute of a mounted widget changed (`el.setAttribute('q', …)`):
/// the field takes the new text and the widget answers as to an edit. Display
/// attributes (plots, inputs, compact, readonly) are read once, at mounting.
#[wasm_bindgen]
pub fn set_widget_attribute(id: u32, attr: String, value: String) {
    let Some(f) = crate::scenario::FIELD_TABLE.iter().find(|f| f.attr == attr) else {
        return;
    };
    with_instance(id as usize, |dom, st, id| {
        if let Some(e) = dom.inputs.get(f.key) {
            set_input_value(e, &value);
        }
        st.texts.insert(f.key.to_string(), value);
        st.last_field = Some(f.key);
        let more = st.edit.restore();
        super::frame::queue(id, &more);
    });
}

/// 500000 as "500,000".
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Zoom and pan on a time plot: Ctrl (or ⌘) + wheel and a trackpad's pinch
/// (which the browser sends as a wheel with Ctrl) zoom about the pointer, a
/// plain wheel scrolls the page as everywhere else; a drag pans; a double-click
/// shows the whole run; with the plot focused, + and − zoom, ← and → pan, 0
/// or Escape show the whole run. One closure for every event (a closure's glue
/// is code of its own in the page's wasm).
fn listen_zoom(layers: &Element, id: usize, i: usize) {
    layers.set_attribute("tabindex", "0").ok();
    layers
        .set_attribute("title", "Ctrl + wheel or pinch: zoom · drag: pan · double-click: all · keys + − ← → 0")
        .ok();
    let area = layers.clone();
    let on = Closure::<dyn FnMut(web_sys::Event)>::new(move |e: web_sys::Event| {
        let r = area.get_bounding_client_rect();
        let x = |m: &web_sys::MouseEvent| m.client_x() as f64 - r.left();
        let kind = e.type_();
        let change = if kind == "dblclick" {
            ViewChange::Whole
        } else if let Some(w) = e.dyn_ref::<web_sys::WheelEvent>() {
            if !(w.ctrl_key() || w.meta_key()) {
                return;
            }
            // Lines (Firefox) as pixels; a notch of 100 px zooms by about 1.2.
            let dy = w.delta_y() * if w.delta_mode() == 1 { 33.0 } else { 1.0 };
            ViewChange::Zoom { at: plot_share(x(w), r.width()), factor: (dy * 0.002).clamp(-2.0, 2.0).exp() }
        } else if let Some(k) = e.dyn_ref::<web_sys::KeyboardEvent>() {
            match k.key().as_str() {
                "+" | "=" => ViewChange::Zoom { at: 0.5, factor: 0.5 },
                "-" | "_" => ViewChange::Zoom { at: 0.5, factor: 2.0 },
                "ArrowLeft" => ViewChange::Pan { by: -0.1 },
                "ArrowRight" => ViewChange::Pan { by: 0.1 },
                "0" | "Escape" | "Home" => ViewChange::Whole,
                _ => return,
            }
        } else if let Some(p) = e.dyn_ref::<web_sys::PointerEvent>() {
            match kind.as_str() {
                "pointerdown" if p.button() == 0 => {
                    let _ = area.set_pointer_capture(p.pointer_id());
                    ViewChange::Grab(x(p))
                }
                "pointermove" => ViewChange::Drag { x: x(p), width: r.width() },
                "pointerup" | "pointercancel" => ViewChange::Release,
                _ => return,
            }
        } else {
            return;
        };
        if matches!(change, ViewChange::Zoom { .. } | ViewChange::Pan { .. }) || kind == "keydown" {
            e.prevent_default();
        }
        on_view(id, i, change);
    });
    for kind in ["wheel", "keydown", "pointerdown", "pointermove", "pointerup", "pointercancel", "dblclick"] {
        let _ = layers.add_event_listener_with_callback(kind, on.as_ref().unchecked_ref());
    }
    keep(on);
}
