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
/// Long because it lays the handle's pieces out in the page's order, then registers the handle and its listeners; each piece is built by a function of its own (`fields::build`, `toolbar`, `plots`, `observe`, the bar, the maps, the sweep view).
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
    let super::fields::Fields { form, inputs, messages, echoes, slider } =
        super::fields::build(&doc, id, &opts, &texts);
    let (toolbar, link) = if opts.full {
        let (t, l) = toolbar(&doc, id);
        (Some(t), Some(l))
    } else {
        (None, None)
    };

    let (live_bar, live) = if opts.full {
        let (bar, controls) = super::clock::build_bar(&doc, id);
        (Some(bar), Some(controls))
    } else {
        (None, None)
    };
    let (plots, canvases) = plots(&doc, id, &opts);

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
    if let Some(t) = &toolbar {
        append(&root, t);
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
    observe(&dom, &root);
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

/// The full page's toolbar: presets, exports, the link; and the link's field.
fn toolbar(doc: &Document, id: usize) -> (Element, HtmlInputElement) {
    let toolbar = el(doc, "div", "ftc-toolbar");
    let presets = el(doc, "select", "ftc-presets");
    presets.set_id(&format!("ftc{id}-preset"));
    let lab = text(doc, "label", "", "Preset");
    lab.set_attribute("for", &format!("ftc{id}-preset")).ok();
    append(&toolbar, &lab);
    let blank = text(doc, "option", "", "choose a preset…");
    blank.set_attribute("value", "").ok();
    append(&presets, &blank);
    for (i, (name, _)) in PRESETS.iter().enumerate() {
        let o = text(doc, "option", "", name);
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
        let b = text(doc, "button", "", name);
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
    let refusal = el(doc, "span", "ftc-export-note");
    refusal.set_attribute("role", "status").ok();
    append(&toolbar, &refusal);
    let l = el(doc, "input", "ftc-link");
    l.set_attribute("readonly", "").ok();
    l.set_attribute("aria-label", "Link to this scenario").ok();
    let l: HtmlInputElement = l.unchecked_into();
    append(&toolbar, &l);
    (toolbar, l)
}

/// A handle's plots, each a canvas in its figure with its PNG button (the full
/// page), its readout under the pointer and, for a time plot, zoom and pan.
fn plots(doc: &Document, id: usize, opts: &Options) -> (Element, Vec<(Figure, PlotCanvas)>) {
    let plots = el(doc, "div", "ftc-plots");
    let mut canvases = Vec::new();
    for &fig in &opts.plots {
        let fig_el = el(doc, "figure", "ftc-plot");
        fig_el.set_attribute("data-plot", fig.key()).ok();
        // One canvas per plot, one layer for the compositor: the worker keeps
        // the static layer (axes, grid, labels) and draws each picture whole on
        // it (or sends it as a bitmap where the canvas cannot be transferred).
        let layers = el(doc, "div", "ftc-layers");
        layers.set_attribute("role", "img").ok();
        layers.set_attribute("aria-label", fig.title()).ok();
        let c = el(doc, "canvas", "");
        c.set_attribute("aria-hidden", "true").ok();
        append(&layers, &c);
        let plot = PlotCanvas::new(c.unchecked_into());
        append(&fig_el, &layers);
        if opts.full {
            let b = text(doc, "button", "ftc-png", "PNG");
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
            let tip = el(doc, "div", "ftc-tip");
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
    (plots, canvases)
}

/// Redraws the plots when their width changes, and follows how much of each is
/// in the viewport; both observers are the handle's, disconnected on unmount.
fn observe(dom: &Rc<Dom>, root: &Element) {
    let id = dom.id;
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
}
