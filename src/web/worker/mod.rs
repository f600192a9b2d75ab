//! The engine's side of the worker protocol: it runs in a dedicated Worker
//! (www/worker.js loads this same wasm), designs and simulates each request,
//! and draws the plots that changed: on the page's canvases where their control
//! was transferred here (the browser then shows them without the page's main
//! thread), else on its own OffscreenCanvases, sent back as ImageBitmaps. The
//! page's main thread never simulates and never rasterises a plot; a frozen
//! computation freezes only this worker, which the page's watchdog replaces.
//!
//! The messages are `protocol`'s: a [`Request`] in, with the handle's canvases
//! transferred here as its targets; a [`Reply`] out, with the pictures drawn
//! here as bitmaps (each a plot's whole picture) and a CSV file as a blob.

mod canvas;
mod layers;
mod live;
mod sweep;

use layers::{draw, Layers};

use super::protocol::{self, Attached, PanelView, Payload, Reply, Request, ScriptFormat, Texts, PZ_BLOCKS};
use crate::design::Design;

use crate::plot::{self, Figure};
use crate::scenario::Scenario;
use crate::simulate::{simulate, Outcome};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::DedicatedWorkerGlobalScope;

#[derive(Default)]
struct Handle {
    /// The last scenario that simulated, and its outcome: redrawn marked stale
    /// while the inputs have an error.
    last: Option<(Outcome, Scenario)>,
    layers: Layers,
    /// The design fields of the last answer's block table.
    design_key: String,
    /// The fields of the last outcome's frequency view.
    frequency_key: String,
    /// The live run, with its window in seconds.
    live: Option<(crate::simulate::Live, f64)>,
    /// Whether the last texts had an error: a redraw without a run (a resize)
    /// keeps the plots marked stale.
    stale: bool,
}

/// The fields the design panel's block table shows.
/// `params` is among them: a parameter's value changes every field that names it.
const DESIGN_FIELDS: [&str; 9] = [
    "params",
    "g1",
    "g2",
    "q",
    "Q",
    "plant_g1",
    "plant_g2",
    "fault_mode",
    "severity",
];

/// The handles' states by id: a few, found by a linear search (a hash map
/// costs the page's wasm its own copy of the table's code).
struct Handles(Vec<(u32, Handle)>);

impl Handles {
    fn get(&self, id: &u32) -> Option<&Handle> {
        self.0.iter().find(|(k, _)| k == id).map(|(_, h)| h)
    }
    /// The handle's state, made when it is new.
    fn slot(&mut self, id: u32) -> &mut Handle {
        let i = match self.0.iter().position(|(k, _)| *k == id) {
            Some(i) => i,
            None => {
                self.0.push((id, Handle::default()));
                self.0.len() - 1
            }
        };
        &mut self.0[i].1
    }
}

thread_local! {
    static HANDLES: RefCell<Handles> = const { RefCell::new(Handles(Vec::new())) };
    /// Replies waiting for their pictures to be shown (with their transfer lists), oldest first.
    static WAITING: RefCell<Vec<(JsValue, js_sys::Array)>> = const { RefCell::new(Vec::new()) };
    /// Messages that came while a reply waited, oldest first.
    static INBOX: RefCell<std::collections::VecDeque<JsValue>> = const { RefCell::new(std::collections::VecDeque::new()) };
    static WAIT: std::cell::Cell<Wait> = const { std::cell::Cell::new(Wait { serial: 0, began: 0.0, frames: 0, zero: 0 }) };
    /// The task after the frame: posts the replies of the wait it was set for.
    static FLUSH: Closure<dyn FnMut()> = Closure::new(|| {
        let w = WAIT.with(|w| w.get());
        if w.zero == w.serial {
            flush_replies();
        }
    });
    /// The fallback: posts the replies of a wait that began 100 ms ago or more.
    static LATE: Closure<dyn FnMut()> = Closure::new(|| {
        if now() - WAIT.with(|w| w.get()).began >= 99.0 {
            flush_replies();
        }
    });
    /// Run in the worker's animation frame: the replies go in the task after it,
    /// once the canvases have committed. Frames asked for by an earlier wait run
    /// in the same animation frame as the current one's: only the last acts.
    static AFTER_FRAME: Closure<dyn FnMut()> = Closure::new(|| {
        let mut w = WAIT.with(|w| w.get());
        w.frames = w.frames.saturating_sub(1);
        w.zero = if w.frames == 0 { w.serial } else { 0 };
        WAIT.with(|c| c.set(w));
        if w.frames == 0 {
            after(&FLUSH, 0);
        }
    });
}

/// The wait in progress for a reply's pictures.
#[derive(Clone, Copy)]
struct Wait {
    /// Counts the waits (never 0).
    serial: u32,
    /// When it began (the worker's clock, ms).
    began: f64,
    /// Animation frames asked for and not yet run, this wait's and earlier ones'.
    frames: u32,
    /// The wait the queued zero timeout is for (0: none).
    zero: u32,
}

/// Runs one of this module's callbacks after `ms` milliseconds.
fn after(cb: &'static std::thread::LocalKey<Closure<dyn FnMut()>>, ms: i32) {
    cb.with(|f| {
        let _ = scope()
            .set_timeout_with_callback_and_timeout_and_arguments_0(f.as_ref().unchecked_ref(), ms);
    });
}

/// Posts every reply still waiting for its pictures, oldest first, then
/// handles the messages that came meanwhile, until one leaves a reply waiting.
fn flush_replies() {
    for (o, t) in WAITING.with(|w| std::mem::take(&mut *w.borrow_mut())) {
        let _ = scope().post_message_with_transfer(&o, &t);
    }
    while WAITING.with(|w| w.borrow().is_empty()) {
        let Some(msg) = INBOX.with(|i| i.borrow_mut().pop_front()) else {
            break;
        };
        handle_message(msg);
    }
}

fn scope() -> DedicatedWorkerGlobalScope {
    js_sys::global().unchecked_into()
}

/// Posts a reply at once, moving what it carries.
fn post(reply: &Reply, seq: u32, att: Attached) {
    let (msg, transfer) = protocol::encode(reply, seq, att);
    let _ = scope().post_message_with_transfer(&msg, &transfer);
}

fn now() -> f64 {
    scope().performance().map(|p| p.now()).unwrap_or(0.0)
}

fn install_panic_hook() {
    use std::sync::Once;
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            post(&Reply::Panic { message: info.to_string() }, 0, Attached::default());
        }));
    });
}


/// A plot a request asks for, its figure known.
pub(super) struct PlotAsk {
    fig: Figure,
    /// Width and height in device pixels.
    w: u32,
    h: u32,
    /// Out of the viewport: a preview or a live frame leaves it for the full run
    /// (or for the redraw the page asks for when it scrolls into view).
    hidden: bool,
    /// The share of the time axis shown (a zoom).
    view: plot::View,
}

/// The plots a request asks for whose figures this build knows.
fn plot_list(plots: &[protocol::PlotAsk]) -> Vec<PlotAsk> {
    plots
        .iter()
        .filter_map(|p| {
            Some(PlotAsk {
                fig: Figure::from_key(&p.key)?,
                w: p.w,
                h: p.h,
                hidden: p.hidden,
                view: plot::clamp_view(p.view),
            })
        })
        .collect()
}

/// The frequency view's values at the fraction `frac` of its ω axis
/// (logarithmic): ω and each block's magnitude and phase at the nearest grid point.
fn bode_lines(b: &crate::freq::Bode, frac: f64) -> String {
    let (Some(&w0), Some(&w1)) = (b.w.first(), b.w.last()) else {
        return String::new();
    };
    let w = w0 * (w1 / w0).powf(crate::sort::clamp(frac, 0.0, 1.0));
    let i = b.w.partition_point(|&v| v < w).min(b.w.len() - 1);
    let i = if i > 0 && (b.w[i - 1] - w).abs() < (b.w[i] - w).abs() {
        i - 1
    } else {
        i
    };
    let fmt = crate::summary::fmt;
    let mut lines = vec![format!("ω = {} rad/s", fmt(b.w[i]))];
    for c in &b.curves {
        lines.push(format!(
            "{}: {} dB, {}°",
            c.label,
            fmt(c.mag_db[i]),
            fmt(c.phase_deg[i])
        ));
    }
    lines.join("\n")
}

/// Rows per chunk of a CSV file: about 2 MB of text in wasm at a time.
const CSV_CHUNK_ROWS: usize = 10_000;

/// The traces as a CSV file, built chunk by chunk into a Blob here in the
/// worker: the page receives a handle to the file, never its text, and wasm
/// never holds more than one chunk (500,000 samples are about 100 MB of text).
fn csv_blob(traces: &crate::simulate::Traces, extra: &[&str]) -> Option<web_sys::Blob> {
    let parts = js_sys::Array::new();
    parts.push(&traces.csv_header(extra).into());
    let n = traces.t.len();
    for start in (0..n).step_by(CSV_CHUNK_ROWS) {
        parts.push(&traces.csv_rows(extra, start..start + CSV_CHUNK_ROWS).into());
    }
    let opts = web_sys::BlobPropertyBag::new();
    opts.set_type("text/csv");
    web_sys::Blob::new_with_str_sequence_and_options(&parts, &opts).ok()
}

/// One message from the page. While a reply waits for its pictures, messages
/// wait behind it ([`flush_replies`] takes them up), so the page always sees
/// an answer before the next request runs.
#[wasm_bindgen]
pub fn worker_message(msg: JsValue) {
    install_panic_hook();
    if WAITING.with(|w| !w.borrow().is_empty()) {
        INBOX.with(|i| i.borrow_mut().push_back(msg));
        return;
    }
    handle_message(msg);
}

fn handle_message(msg: JsValue) {
    let Some((request, seq, att)) = protocol::decode::<Request>(&msg) else {
        return;
    };
    let targets = att.targets;
    let handle = request.handle();
    if !targets.is_empty() {
        HANDLES.with(|h| h.borrow_mut().slot(handle).layers.attach(targets));
    }
    match request {
        Request::Run { texts, plots, dpr, resimulate, preview, goal, .. } => {
            run(handle, seq, &texts, &plot_list(&plots), dpr.max(1.0), resimulate, preview, goal)
        }
        Request::Csv { .. } => {
            let file = HANDLES.with(|h| {
                let h = h.borrow();
                let s = h.get(&handle)?;
                // During a live run the file holds its window.
                if let Some((l, _)) = &s.live {
                    return csv_blob(&l.traces, &[]);
                }
                let (o, sc) = s.last.as_ref()?;
                if o.stride == 1 {
                    return csv_blob(&o.traces, o.csv_extra());
                }
                // The plots show a preview: the file holds the full run.
                let full = simulate(&Design::build(sc).ok()?).ok()?;
                csv_blob(&full.traces, full.csv_extra())
            });
            post(&Reply::Csv { handle }, seq, Attached { blob: file, ..Attached::default() });
        }
        Request::Script { format, texts, .. } => {
            let text = Scenario::from_texts(&texts)
                .and_then(|sc| Design::build(&sc))
                .map_err(|errs| errs.first().map(|e| e.to_string()).unwrap_or_default())
                .and_then(|d| {
                    match format {
                        ScriptFormat::Matlab => crate::export::matlab(&d),
                        ScriptFormat::Python => crate::export::python(&d),
                    }
                    // Said by the field's visible label, as the page shows it.
                    .map_err(|e| match crate::scenario::find_field(&e.field) {
                        Some(f) => format!("{}: {}", f.label, e.message),
                        None => e.message,
                    })
                });
            post(&Reply::Script { handle, format, text }, seq, Attached::default());
        }
        Request::Live { op, .. } => live::live(handle, seq, op),
        Request::Hover { plot, frac, view, .. } => {
            let fig = Figure::from_key(&plot);
            let text = HANDLES.with(|h| {
                let h = h.borrow();
                let s = h.get(&handle)?;
                // While live, the live frames own the plots: no readout of the last batch run.
                if s.live.is_some() {
                    return None;
                }
                let (o, sc) = s.last.as_ref()?;
                match fig? {
                    Figure::Bode => Some(bode_lines(&o.bode, frac)),
                    f => Some(plot::readout(f, o, sc, frac, view)),
                }
            });
            post(&Reply::Hover { handle, text: text.unwrap_or_default() }, seq, Attached::default());
        }
        Request::Release { .. } => {
            HANDLES.with(|h| h.borrow_mut().0.retain(|(k, _)| *k != handle));
        }
        Request::SweepPlan { ask, .. } => post(&sweep::plan(handle, &ask), seq, Attached::default()),
        Request::SweepPoints { ask, start, end } => sweep::points(&ask, start, end, |r| post(&r, seq, Attached::default())),
        Request::SweepDraw { ask, values, w, h, .. } => {
            let (reply, att) = sweep::draw(handle, &ask, &values, w, h);
            post(&reply, seq, att)
        }
        Request::SweepOpen { ask, index, .. } => post(&sweep::open(handle, &ask, index), seq, Attached::default()),
    }
}

/// One request in order: the scenario, its checks, the design, the preview or the run, the panel, the pictures. Long because each step needs the handle's slot.
#[allow(clippy::too_many_arguments)]
fn run(
    handle: u32,
    seq: u32,
    texts: &Texts,
    plots: &[PlotAsk],
    dpr: f64,
    resimulate: bool,
    preview: bool,
    goal: Option<String>,
) {
    let start = now();
    // Before every full run, whether or not the texts changed: the page may
    // have passed over the last ones (it takes roots only for the text its
    // field holds when they arrive), and a later edit may bring that text back.
    if resimulate && !preview {
        let roots = PZ_BLOCKS.iter().map(|b| crate::summary::block_roots(texts, b)).collect();
        post(&Reply::Roots { handle, roots }, 0, Attached::default());
    }
    let payload = HANDLES.with(|h| {
        let mut h = h.borrow_mut();
        let st = h.slot(handle);
        let mut stale = st.stale;
        let payload = if resimulate || st.last.is_none() {
            stale = false;
            match Scenario::from_texts(texts).and_then(|sc| {
                let mut errs = sc.check_numbers();
                // With a valid horizon and step, the page's budget is the tighter
                // sample limit: its message, and the step it suggests, replace the
                // command line's (whose step would still be too many for the page).
                let valid = |f: f64| f.is_finite() && f > 0.0;
                if valid(sc.t_end) && valid(sc.dt) {
                    if let Err(page) = sc.check_page_budget() {
                        errs.retain(|e| e.field != "dt");
                        errs.push(page);
                    }
                }
                if !errs.is_empty() {
                    return Err(errs);
                }
                let d = Design::build(&sc)?;
                // The samples the widest picture shows per pixel, a zoom's included:
                // a view of a ten-thousandth of the axis takes the full run.
                let columns = plots.iter().map(|p| p.w as f64 / (p.view.1 - p.view.0)).fold(0.0, f64::max).min(u32::MAX as f64) as u32;
                let out = match preview.then(|| crate::simulate::simulate_preview(&d, columns)).flatten() {
                    Some(o) => o,
                    None => simulate(&d).map_err(|e| vec![e])?,
                };
                Ok((d, out, sc))
            }) {
                Ok((d, mut out, sc)) => {
                    let field_key = |fields: &[&str]| {
                        fields
                            .iter()
                            .map(|f| sc.get(f))
                            .collect::<Vec<_>>()
                            .join("\u{1f}")
                    };
                    // A preview leaves the panel to the full run that follows it:
                    // the block table goes with the first full answer of a design.
                    let key = field_key(&DESIGN_FIELDS);
                    let changed = key != st.design_key && out.stride == 1;
                    if out.stride == 1 {
                        st.design_key = key;
                    }
                    // The frequency view depends on the blocks and r1's frequency only:
                    // computed again when they change, else carried over.
                    let fkey = field_key(&["params", "g1", "g2", "q", "Q", "r1"]);
                    match st.last.take() {
                        Some((prev, _)) if fkey == st.frequency_key => {
                            out.bode = prev.bode;
                            out.metrics.frequency = prev.metrics.frequency;
                        }
                        _ => out = out.with_frequency(&d),
                    }
                    st.frequency_key = fkey;
                    let goal = match (&goal, out.stride) {
                        (Some(g), 1) => crate::goal::Goal::parse(g).ok().map(|g| g.check(&out, &d)),
                        _ => None,
                    };
                    let full = out.stride == 1;
                    let cx = crate::summary::MetricsContext::of(&sc);
                    let panel = PanelView {
                        warnings: out.warnings.clone(),
                        design: changed.then(|| crate::summary::design_table(&d.blocks(), &out.loop_poles, out.states)),
                        metrics: if full { crate::summary::metric_rows(&out.metrics, cx) } else { Vec::new() },
                        goal: goal.as_ref().map(crate::summary::goal_line),
                    };
                    st.last = Some((out, sc));
                    Some(Payload::Ok(panel))
                }
                Err(errs) => {
                    stale = true;
                    Some(Payload::Errors(errs))
                }
            }
        } else {
            None
        };
        st.stale = stale;
        let simulated = now();
        // While live, the live frames own the plots.
        let bitmaps = match (&st.last, &st.live) {
            (Some((out, sc)), None) => draw(&mut st.layers, plots, dpr, stale, out, sc, None),
            _ => Vec::new(),
        };
        // Stale plots are not refined: only a new edit changes them.
        let stride = if stale {
            1
        } else {
            st.last.as_ref().map_or(1, |(o, _)| o.stride)
        };
        (payload, bitmaps, simulated, stride, st.layers.take_placed())
    });
    let (payload, bitmaps, simulated, stride, drawn) = payload;
    let shown = !drawn.is_empty();
    let reply = Reply::Result {
        handle,
        payload,
        drawn,
        stride: stride as u32,
        work_ms: now() - start,
        simulate_ms: simulated - start,
    };
    let (o, transfer) = protocol::encode(&reply, seq, Attached { bitmaps, ..Attached::default() });
    post_when_shown(o, transfer, shown);
}


/// Posts a reply; one that drew on the page's canvases waits until the
/// browser has taken those pictures. A worker's canvas commits its picture at
/// the worker's next animation frame, so the reply goes in the task after it:
/// a page that sees the answer (a test, a benchmark, the frame count) sees the
/// pictures. A browser whose worker has no animation frames, or never runs
/// one, gets the reply after 100 ms at the latest. Messages that arrive
/// meanwhile wait ([`worker_message`]): the next request must not run while an
/// answer waits (the page's watchdog would count its time against the answered
/// one), nor reply before it.
fn post_when_shown(o: JsValue, transfer: js_sys::Array, shown: bool) {
    if !shown {
        let _ = scope().post_message_with_transfer(&o, &transfer);
        return;
    }
    WAITING.with(|w| w.borrow_mut().push((o, transfer)));
    let mut w = WAIT.with(|w| w.get());
    w.serial = w.serial.wrapping_add(1).max(1);
    w.began = now();
    // A worker without animation frames throws here (no such method).
    let asked = AFTER_FRAME.with(|f| {
        scope()
            .request_animation_frame(f.as_ref().unchecked_ref())
            .is_ok()
    });
    if asked {
        w.frames += 1;
        w.zero = 0;
    } else {
        w.zero = w.serial;
    }
    WAIT.with(|c| c.set(w));
    if asked {
        after(&LATE, 100);
    } else {
        after(&FLUSH, 0);
    }
}
