//! Live mode on the page (issue 9): a running clock, "Break plant 1 now" and
//! "Repair" at the clock's time, plots scrolling over the last seconds. The
//! worker carries the loop (simulate::Live); each animation frame asks it for
//! the samples up to the clock's time, unless the last frame is still being
//! drawn (a missed frame, counted). "Stop" turns the run into the scenario
//! with the actions' times, which the page then runs as a batch and links.

use super::*;
use super::protocol::{Action, LiveKind, LiveOp};

/// The live bar's controls.
pub(super) struct LiveBar {
    toggle: Element,
    pause: Element,
    reset: Element,
    speed: HtmlSelectElement,
    window: HtmlInputElement,
    brk: Element,
    repair: Element,
    readout: Element,
}

/// A running live clock.
pub(super) struct LiveClock {
    running: bool,
    speed: f64,
    /// The clock's simulated time, seconds.
    t: f64,
    last_ts: Option<f64>,
    window: f64,
    in_flight: bool,
    started: bool,
    stopping: bool,
    actions: Vec<(Action, f64)>,
    broken: bool,
    repaired: bool,
    /// Which loop of animation frames is current: an older one stops.
    generation: u32,
    answered: u32,
    missed: u32,
    /// The clock time of the last frame asked for: a paused clock asks again
    /// only when something happens.
    sent_t: f64,
    /// What the status line last said of the actions.
    said: String,
    /// The last sample time the worker reported: the clock keeps within a
    /// fraction of a second of it, so it cannot run ahead of the simulation.
    worker_now: f64,
}

thread_local! {
    static GENERATION: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

const SPEEDS: [&str; 6] = ["0.25", "0.5", "1", "2", "5", "10"];

fn button(doc: &Document, label: &str, id: usize, f: impl Fn(usize) + 'static) -> Element {
    let b = text(doc, "button", "", label);
    b.set_attribute("type", "button").ok();
    listen(&b, "click", move |_| f(id));
    b
}

/// The live bar of the full page.
pub(super) fn build_bar(doc: &Document, id: usize) -> (Element, LiveBar) {
    let bar = el(doc, "div", "ftc-live-bar");
    bar.set_attribute("role", "group").ok();
    bar.set_attribute("aria-label", "Live mode").ok();
    let toggle = button(doc, "Live", id, toggle_live);
    toggle.set_attribute("aria-pressed", "false").ok();
    let pause = button(doc, "Pause", id, toggle_pause);
    let reset = button(doc, "Reset", id, reset);
    let brk = button(doc, "Break plant 1 now", id, |id| act(id, "break"));
    let repair = button(doc, "Repair", id, |id| act(id, "repair"));
    let speed: HtmlSelectElement = el(doc, "select", "ftc-live-speed").unchecked_into();
    speed.set_attribute("aria-label", "Live speed").ok();
    for s in SPEEDS {
        let o = text(doc, "option", "", &format!("×{s}"));
        o.set_attribute("value", s).ok();
        if s == "1" {
            o.set_attribute("selected", "").ok();
        }
        append(&speed, &o);
    }
    listen(&speed, "change", move |_| {
        with_instance(id, |dom, st, _| {
            if let (Some(c), Some(b)) = (&mut st.live, &dom.live) {
                c.speed = crate::decimal::parse_f64(&b.speed.value()).unwrap_or(1.0);
            }
        })
    });
    let window: HtmlInputElement = el(doc, "input", "ftc-live-window").unchecked_into();
    window.set_attribute("type", "number").ok();
    window.set_attribute("min", "1").ok();
    window.set_attribute("max", "60").ok();
    window.set_attribute("step", "1").ok();
    window.set_value("10");
    window
        .set_attribute("aria-label", "Live window, seconds")
        .ok();
    let wl = text(doc, "span", "", "window, s");
    // Rewritten every frame: not a live region (the actions are said on the status line).
    let readout = text(doc, "span", "ftc-live-readout", "");
    let speed_el: &Element = speed.unchecked_ref();
    let window_el: &Element = window.unchecked_ref();
    for e in [
        &toggle, &pause, &reset, speed_el, window_el, &wl, &brk, &repair, &readout,
    ] {
        append(&bar, e);
    }
    let controls = LiveBar {
        toggle,
        pause,
        reset,
        speed,
        window,
        brk,
        repair,
        readout,
    };
    show_controls(&controls, None);
    (bar, controls)
}

/// Which controls apply now.
fn show_controls(b: &LiveBar, c: Option<&LiveClock>) {
    let set = |e: &Element, on: bool| {
        if on {
            e.remove_attribute("disabled").ok();
        } else {
            e.set_attribute("disabled", "").ok();
        }
    };
    let live = c.is_some();
    b.toggle
        .set_text_content(Some(if live { "Stop" } else { "Live" }));
    b.toggle
        .set_attribute("aria-pressed", if live { "true" } else { "false" })
        .ok();
    set(&b.pause, live);
    set(&b.reset, live);
    set(b.window.unchecked_ref(), !live);
    set(&b.brk, c.is_some_and(|c| !c.broken && !c.stopping));
    // Disabled, it says why: a live run is one scenario, which holds one fault.
    if c.is_some_and(|c| c.broken) {
        b.brk
            .set_attribute("title", "A live run holds one fault (and one repair): Reset starts a new run to break plant 1 again")
            .ok();
    } else {
        b.brk.remove_attribute("title").ok();
    }
    set(
        &b.repair,
        c.is_some_and(|c| c.broken && !c.repaired && !c.stopping),
    );
    b.pause
        .set_text_content(Some(if c.is_some_and(|c| !c.running) {
            "Resume"
        } else {
            "Pause"
        }));
}

fn post_live(id: usize, op: LiveOp) -> Option<u32> {
    engine::post(&Request::Live { handle: id as u32, op })
}

fn post_start(id: usize, st: &State) {
    let window = st.live.as_ref().map_or(10.0, |c| c.window);
    post_live(id, LiveOp::Start { texts: st.texts.clone(), window });
}

fn toggle_live(id: usize) {
    with_instance(id, |dom, st, id| {
        let Some(bar) = &dom.live else { return };
        match &mut st.live {
            Some(c) => {
                // Stop: the worker answers with the scenario's texts.
                c.stopping = true;
                c.running = false;
                post_live(id, LiveOp::Stop { actions: std::mem::take(&mut c.actions) });
            }
            None => {
                let window = crate::decimal::parse_f64(&bar.window.value())
                    .ok()
                    .filter(|w| *w >= 1.0 && *w <= 60.0)
                    .unwrap_or(10.0);
                let generation = GENERATION.with(|g| {
                    g.set(g.get() + 1);
                    g.get()
                });
                st.live = Some(LiveClock {
                    running: true,
                    speed: crate::decimal::parse_f64(&bar.speed.value()).unwrap_or(1.0),
                    t: 0.0,
                    last_ts: None,
                    window,
                    in_flight: false,
                    started: false,
                    stopping: false,
                    actions: Vec::new(),
                    broken: false,
                    repaired: false,
                    generation,
                    answered: 0,
                    missed: 0,
                    sent_t: -1.0,
                    said: String::new(),
                    worker_now: 0.0,
                });
                dom.root.class_list().add_1("ftc-live").ok();
                post_start(id, st);
                request_frame(id, generation);
            }
        }
        show_controls(bar, st.live.as_ref());
    });
}

fn toggle_pause(id: usize) {
    with_instance(id, |dom, st, _| {
        if let (Some(c), Some(b)) = (&mut st.live, &dom.live) {
            c.running = !c.running;
            c.last_ts = None;
            show_controls(b, Some(c));
        }
    });
}

fn reset(id: usize) {
    with_instance(id, |dom, st, id| {
        if let Some(c) = &mut st.live {
            c.t = 0.0;
            c.worker_now = 0.0;
            c.last_ts = None;
            c.broken = false;
            c.repaired = false;
            c.actions.clear();
            c.started = false;
            c.sent_t = -1.0;
            post_start(id, st);
        }
        if let Some(b) = &dom.live {
            show_controls(b, st.live.as_ref());
        }
    });
}

fn act(id: usize, what: &'static str) {
    with_instance(id, |dom, st, _| {
        if let Some(c) = &mut st.live {
            match what {
                "break" if !c.broken => c.broken = true,
                "repair" if c.broken && !c.repaired => c.repaired = true,
                _ => return,
            }
            c.actions.push((if what == "break" { Action::Break } else { Action::Repair }, c.t));
            if let Some(b) = &dom.live {
                show_controls(b, Some(c));
            }
        }
    });
}

/// An edit while live ends the live run without keeping it.
pub(super) fn cancel(dom: &Dom, st: &mut State) {
    if st.live.take().is_some() {
        post_live(dom.id, LiveOp::Cancel);
        GENERATION.with(|g| g.set(g.get() + 1));
        dom.root.class_list().remove_1("ftc-live").ok();
        if let Some(b) = &dom.live {
            show_controls(b, None);
        }
    }
}

fn request_frame(id: usize, generation: u32) {
    let cb = Closure::once_into_js(move |ts: f64| tick(id, generation, ts));
    if let Some(w) = web_sys::window() {
        let _ = w.request_animation_frame(cb.unchecked_ref());
    }
}

fn tick(id: usize, generation: u32, ts: f64) {
    let mut again = false;
    with_instance(id, |dom, st, id| {
        let dpr = canvases::device_pixel_ratio();
        let plots = canvases::plot_request(dom, st, dpr);
        let Some(c) = &mut st.live else { return };
        if c.generation != generation || GENERATION.with(|g| g.get()) != generation || c.stopping {
            return;
        }
        again = true;
        if c.running {
            if let Some(last) = c.last_ts {
                // At most 100 ms of wall time per frame: a hidden tab or a stall
                // does not make the clock leap ahead of the worker.
                c.t += c.speed * crate::sort::clamp(ts - last, 0.0, 100.0) / 1000.0;
                c.t = c.t.min(c.worker_now + c.speed * 0.25);
            }
            c.last_ts = Some(ts);
        }
        if !c.started {
            return;
        }
        if c.t == c.sent_t && c.actions.is_empty() {
            return;
        }
        if c.in_flight {
            c.missed += 1;
            dom.host
                .set_attribute("data-live-missed", &c.missed.to_string())
                .ok();
            return;
        }
        c.sent_t = c.t;
        let op = LiveOp::Frame { t: c.t, actions: std::mem::take(&mut c.actions), plots, dpr };
        c.in_flight = canvases::post_with_canvases(dom, &Request::Live { handle: id as u32, op }).is_some();
    });
    if again {
        request_frame(id, generation);
    }
}

/// The worker's answer to a live message.
pub(super) fn on_live_reply(id: usize, reply: Reply, bitmaps: Vec<(u32, web_sys::ImageBitmap)>) {
    let Reply::Live { op, error, fatal, full, drawn, now, fault_time, repair_time, work_ms, texts, .. } = reply else {
        return;
    };
    let mut bitmaps = Some(bitmaps);
    with_instance(id, |dom, st, id| {
        canvases::placed(dom, &drawn);
        let Some(c) = &mut st.live else { return };
        match op {
            LiveKind::Start => match error {
                Some(e) => {
                    dom.status
                        .set_text_content(Some(&format!("Live mode: {e}")));
                    cancel(dom, st);
                    return;
                }
                None => c.started = true,
            },
            LiveKind::Frame if fatal.is_some() || error.as_deref() == Some("no live run") => {
                let why = fatal.or(error).unwrap_or_default();
                dom.status
                    .set_text_content(Some(&format!("Live mode stopped: {why}")));
                cancel(dom, st);
                return;
            }
            LiveKind::Frame => {
                c.in_flight = false;
                c.answered += 1;
                if full {
                    c.running = false;
                }
                canvases::show_bitmaps(dom, bitmaps.take().unwrap_or_default());
                let now = now.unwrap_or(0.0);
                c.worker_now = now;
                let mut line = format!("t = {} s", crate::decimal::fixed(now, 2));
                let mut said = String::new();
                if let Some(f) = fault_time {
                    said = format!("Plant 1 broken at {} s", crate::decimal::fmt_num(f));
                }
                if let Some(r) = repair_time {
                    said.push_str(&format!(", repaired at {} s", crate::decimal::fmt_num(r)));
                }
                if !said.is_empty() {
                    line.push_str(&format!(" · {}", said.to_ascii_lowercase()));
                }
                // The status line (a live region) says each action once.
                if said != c.said {
                    // A new run (Reset) has said nothing yet: no lone full stop.
                    let text = if said.is_empty() { String::new() } else { format!("{said}.") };
                    dom.status.set_text_content(Some(&text));
                    c.said = said;
                }
                if let Some(e) = error {
                    line.push_str(&format!(" · {e}"));
                }
                if let Some(b) = &dom.live {
                    b.readout.set_text_content(Some(&line));
                }
                let work = work_ms;
                for (k, v) in [
                    ("data-live-t", crate::decimal::num(now).to_string()),
                    ("data-live-frames", c.answered.to_string()),
                    ("data-live-work-ms", crate::decimal::fixed(work, 2).to_string()),
                ] {
                    dom.host.set_attribute(k, &v).ok();
                }
            }
            LiveKind::Stop if c.stopping => {
                let texts = texts.clone().unwrap_or_default();
                cancel(dom, st);
                if let Some(e) = error {
                    dom.status
                        .set_text_content(Some(&format!("Live mode: {e}")));
                    return;
                }
                // The live run becomes an ordinary scenario: its inputs, a batch run, a history entry.
                for (k, v) in &texts {
                    if let Some(&f) = FIELDS.iter().find(|f| **f == k.as_str()) {
                        if let Some(e) = dom.inputs.get(f) {
                            set_input_value(e, v);
                        }
                        st.texts.insert(f.to_string(), v.clone());
                    }
                }
                super::sync_slider(dom, st);
                super::history::begin_edit(st);
                super::history::mark_commit(st);
                // The repair time is in the section "Beyond the ideal loop": opened to show it.
                open_mismatch_if_set(dom, &st.texts);
                let more = st.edit.restore();
                super::frame::queue(id, &more);
            }
            _ => {}
        }
    });
    // Pictures of a frame that was not shown (the run ended meanwhile) are freed.
    canvases::close_bitmaps(bitmaps.take().unwrap_or_default());
}
