//! The scenario in the URL fragment and the browser's history: links restore
//! it, Back and Forward step through committed edits; presets load scenarios.

use super::*;

/// Writes the URL now when an edit starts (a new history entry) or once the
/// committed edit's answer is in (closing the entry, so the next edit opens
/// another), and otherwise once typing or dragging pauses: a history write
/// costs the main thread more than the rest of a frame's work.
pub(super) fn url_soon(st: &mut State, id: usize) {
    let Some(w) = web_sys::window() else { return };
    if let Some(t) = st.url_timer.take() {
        w.clear_timeout_with_handle(t);
    }
    // The answer to the committed edit itself (nothing newer asked or waiting).
    let committed = st.commit_pending && st.edit.in_flight.is_none() && !st.edit.dirty && !st.edit.frame_pending;
    // Only an answer that simulated the inputs as they are now is written: one
    // for older texts (a Back that overtook a request) would push a stale entry,
    // and inputs with an error have no link. A committed edit still closes the entry.
    if st.good_texts != st.texts {
        if committed {
            st.entry_open = false;
            st.commit_pending = false;
        }
        return;
    }
    if !st.entry_open {
        // An edit's first answer opens a new entry, if the URL changes at all.
        st.entry_open = push_url(st, true);
    } else if committed {
        push_url(st, false);
    } else {
        let cb = super::once(move || {
            with_instance(id, |_, st, _| {
                st.url_timer = None;
                push_url(st, false);
            })
        });
        st.url_timer = w
            .set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), 300)
            .ok();
    }
    if committed {
        st.entry_open = false;
        st.commit_pending = false;
    }
}

/// Writes the scenario into the URL: a new history entry, or over the current one.
/// Returns whether it wrote: the texts of the last answer that simulated are
/// the link, never a text that did not parse.
pub(super) fn push_url(st: &State, push: bool) -> bool {
    fragment(&st.good_texts).is_some_and(|f| push_fragment(f, push))
}

/// The scenario's part of the link, for texts that read (one copy of the parse).
#[inline(never)]
fn fragment(texts: &HashMap<String, String>) -> Option<String> {
    Scenario::from_texts(texts).ok().map(|sc| sc.to_fragment())
}

/// An edit begins. A committed edit whose answer has not come yet (typing went
/// on at once) gets its entry now, closed, so each committed edit stays one
/// Back step (issue 22, item 15).
pub(super) fn begin_edit(st: &mut State) {
    if st.commit_pending {
        if let Some(f) = st.committed_link.take() {
            push_fragment(f, !st.entry_open);
        }
        st.entry_open = false;
        st.commit_pending = false;
    }
}

/// An edit is committed: its answer writes its link and closes its entry.
pub(super) fn mark_commit(st: &mut State) {
    st.commit_pending = true;
    st.committed_link = fragment(&st.texts);
}

fn push_fragment(scenario: String, push: bool) -> bool {
    // The sweep view's fields ride along: the link reopens the map too.
    let frag = [scenario, super::sweep::link_part()]
        .into_iter()
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("&");
    let Some(win) = web_sys::window() else {
        return false;
    };
    let current = win.location().hash().unwrap_or_default();
    let want = if frag.is_empty() {
        String::new()
    } else {
        format!("#{frag}")
    };
    if current.trim_start_matches('#') == want.trim_start_matches('#') {
        return false;
    }
    let url = if want.is_empty() {
        win.location().pathname().unwrap_or_default()
    } else {
        want
    };
    let Ok(h) = win.history() else { return false };
    let done = if push {
        h.push_state_with_url(&JsValue::NULL, "", Some(&url))
    } else {
        h.replace_state_with_url(&JsValue::NULL, "", Some(&url))
    };
    done.is_ok()
}

/// The link's scenario as the page's texts: the paper's example with each field
/// the link sets, parsed or not (its error shows under it, and the address keeps
/// the link until an edit makes it valid), and a sentence on what it could not
/// read, if anything.
pub(super) fn texts_from_url() -> (HashMap<String, String>, Option<String>) {
    let hash = web_sys::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    let mut texts = scenario_texts(&Scenario::default());
    let (hash, _) = crate::sweep::view::split_fragment(&hash);
    let (set, odd) = Scenario::fragment_texts(&hash);
    texts.extend(set.into_iter().map(|(k, v)| (k.to_string(), v)));
    let note = (!odd.is_empty()).then(|| format!("The link has what the page cannot read ({}): left out.", odd.join("; ")));
    (texts, note)
}

pub(super) fn restore_from_url(id: usize) {
    let (texts, odd) = texts_from_url();
    load_texts(id, texts);
    if let Some(n) = odd {
        note(id, &n);
    }
    sweep_from_url();
}

/// The link's sweep, if it has one: the view's fields filled and the sweep run.
pub(super) fn sweep_from_url() {
    let hash = web_sys::window()
        .and_then(|w| w.location().hash().ok())
        .unwrap_or_default();
    super::sweep::restore(&crate::sweep::view::split_fragment(&hash).1);
}

/// Writes the URL now, over the current entry (a sweep started: the link has it).
pub(super) fn url_now(id: usize) {
    with_instance(id, |_, st, _| {
        push_url(st, false);
    });
}

pub(super) fn load_scenario(id: usize, sc: &Scenario) {
    load_texts(id, scenario_texts(sc));
}

pub(super) fn load_texts(id: usize, texts: HashMap<String, String>) {
    with_instance(id, |dom, st, id| {
        // A loaded scenario is a committed edit: its answer closes the history entry
        // (a link or Back's own entry: the edits that waited for theirs are dropped).
        st.commit_pending = true;
        st.committed_link = None;
        st.last_field = None;
        for (f, e) in &dom.inputs {
            set_input_value(e, texts.get(*f).map(String::as_str).unwrap_or_default());
        }
        st.texts = texts;
        super::sync_slider(dom, st);
        open_mismatch_if_set(dom, &st.texts);
        let more = st.edit.restore();
        super::frame::queue(id, &more);
    });
}

/// A real plant that differs from the model should not hide in a closed section.
/// Opens each section of inputs (mismatch, beyond the ideal loop) that holds a
/// field the texts set away from its default (or to a text that does not parse),
/// compared as the scenario reads them ("0.0" is the default 0).
pub(super) fn open_mismatch_if_set(dom: &Dom, texts: &HashMap<String, String>) {
    let d = Scenario::default();
    let away = |key: &str, text: &str| {
        let mut s = d.clone();
        s.set(key, text).map_or(true, |_| s.get(key) != d.get(key))
    };
    for (name, section) in [
        ("mismatch", crate::scenario::Section::Mismatch),
        ("beyond", crate::scenario::Section::Beyond),
    ] {
        let set = crate::scenario::FIELD_TABLE
            .iter()
            .any(|f| f.section == section && texts.get(f.key).is_some_and(|t| away(f.key, t)));
        if set {
            if let Ok(Some(e)) = dom
                .root
                .query_selector(&format!(".ftc-advanced[data-section={name}]"))
            {
                e.set_attribute("open", "").ok();
            }
        }
    }
}

/// (name, changes to the paper's example)
pub(super) const PRESETS: &[(&str, &[(&str, &str)])] = &[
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
    (
        "Bias: plant 1's output offset by 0.5",
        &[("fault_mode", "bias"), ("fault_value", "0.5")],
    ),
    (
        "Drift: an offset growing at 0.1 per s",
        &[("fault_mode", "drift"), ("fault_value", "0.1")],
    ),
    (
        "Stuck output, repaired at 15 s",
        &[("fault_mode", "stuck"), ("repair_time", "15")],
    ),
    (
        "Fault when y first exceeds 0.9",
        &[("fault_when", "y > 0.9")],
    ),
    ("Saturated actuator, |u2| ≤ 3", &[("u2_limit", "3")]),
    (
        "Saturated actuator: estimator reads the command",
        &[("u2_limit", "3"), ("estimator_input", "commanded")],
    ),
    (
        "Noisy measurement: q/G2 amplifies it about 100 times",
        &[("noise_rms", "0.01")],
    ),
    (
        "Detection: compensate once |d̂| > 0.1 for 50 ms",
        &[
            ("detect_threshold", "0.1"),
            ("detect_dwell", "0.05"),
            ("compensate", "on-detection"),
        ],
    ),
];

pub(super) fn apply_preset(id: usize, i: usize) {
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
