//! The messages between the page's thread and the engine's worker, typed.
//!
//! A message is an envelope `{body, seq, targets, bitmaps, blob}`: `body` is a
//! [`Request`] or a [`Reply`] encoded by serde-wasm-bindgen (a structured
//! clone, no JSON text on either side); `seq` numbers a request and its
//! answer; the transferable objects travel beside the body, listed in the
//! transfer list where they move. This is the only file that knows the
//! envelope's keys or touches `Reflect`, and it imports neither side: the page
//! (`frame`, `clock`, `export`, `engine`) and the worker (`worker`) both
//! import it.

use crate::design::{BlockFacts, Warning};
use crate::error::Error;
use crate::simulate::{LoopPoles, Metrics};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{Blob, ImageBitmap, OffscreenCanvas};

/// A handle's field texts by key (`scenario::FIELD_TABLE`'s keys).
pub type Texts = HashMap<String, String>;

/// A plot a request asks for: the figure's key, its size in device pixels,
/// and whether it is out of the viewport (a preview or live frame leaves it).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlotAsk {
    pub key: String,
    pub w: u32,
    pub h: u32,
    pub hidden: bool,
}

/// A live-mode button press, at the clock's time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Action {
    Break,
    Repair,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ScriptFormat {
    Python,
    Matlab,
}

#[derive(Debug, Serialize, Deserialize)]
pub enum LiveOp {
    Start { texts: Texts, window: f64 },
    /// The clock's time, the actions since the last frame, the plots.
    Frame { t: f64, actions: Vec<(Action, f64)>, plots: Vec<PlotAsk>, dpr: f64 },
    /// Ends the run; the reply carries the texts of the scenario that replays it.
    Stop { actions: Vec<(Action, f64)> },
    Cancel,
}

impl LiveOp {
    pub fn name(&self) -> LiveKind {
        match self {
            LiveOp::Start { .. } => LiveKind::Start,
            LiveOp::Frame { .. } => LiveKind::Frame,
            LiveOp::Stop { .. } => LiveKind::Stop,
            LiveOp::Cancel => LiveKind::Cancel,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LiveKind {
    Start,
    Frame,
    Stop,
    Cancel,
}

/// What the page asks of the worker.
#[derive(Debug, Serialize, Deserialize)]
pub enum Request {
    /// Design and simulate the texts (or only redraw, `resimulate: false`), draw `plots`.
    Run {
        handle: u32,
        texts: Texts,
        plots: Vec<PlotAsk>,
        dpr: f64,
        resimulate: bool,
        /// The edit comes from an input that moves: a preview may answer.
        preview: bool,
        goal: Option<String>,
    },
    Live { handle: u32, op: LiveOp },
    /// The last run's traces as a CSV file.
    Csv { handle: u32 },
    Script { handle: u32, format: ScriptFormat, texts: Texts },
    /// A plot's values under the pointer, at a fraction of its ω or t axis.
    Hover { handle: u32, plot: String, frac: f64 },
    /// The handle is gone: its state in the worker goes too.
    Release { handle: u32 },
}

/// What the page shows besides the plots.
#[derive(Debug, Serialize, Deserialize)]
pub struct PanelData {
    pub warnings: Vec<Warning>,
    /// Only when the design changed since the handle's last answer: a drag of
    /// the fault time does not resend (nor make the page rebuild) the table.
    pub blocks: Option<Vec<BlockFacts>>,
    pub loop_poles: LoopPoles,
    pub states: usize,
    pub metrics: Metrics,
    /// The lesson's goal on this run, when the widget has one (full runs only).
    pub goal: Option<crate::goal::GoalStatus>,
}

#[derive(Debug, Serialize, Deserialize)]
pub enum Payload {
    Ok(PanelData),
    Errors(Vec<Error>),
}

/// What the worker answers.
#[derive(Debug, Serialize, Deserialize)]
pub enum Reply {
    /// A run's answer: the panel (none for a redraw), the plots drawn on the
    /// page's canvases (`drawn`), the stride of the samples shown (1: full).
    Result {
        handle: u32,
        payload: Option<Payload>,
        drawn: Vec<u32>,
        stride: u32,
        work_ms: f64,
        simulate_ms: f64,
    },
    Live {
        handle: u32,
        op: LiveKind,
        error: Option<String>,
        /// The live run ended (an overflow): why.
        fatal: Option<String>,
        full: bool,
        drawn: Vec<u32>,
        now: Option<f64>,
        fault_time: Option<f64>,
        repair_time: Option<f64>,
        work_ms: f64,
        /// After Stop: the texts of the scenario that replays the run.
        texts: Option<Texts>,
    },
    /// The file travels as the envelope's blob (none before a run).
    Csv { handle: u32 },
    Script { handle: u32, format: ScriptFormat, text: Result<String, String> },
    Hover { handle: u32, text: String },
    Panic { message: String },
}

impl Request {
    /// The handle that asks.
    pub fn handle(&self) -> u32 {
        match self {
            Request::Run { handle, .. }
            | Request::Live { handle, .. }
            | Request::Csv { handle }
            | Request::Script { handle, .. }
            | Request::Hover { handle, .. }
            | Request::Release { handle } => *handle,
        }
    }
}

impl Reply {
    /// The handle answered (none for a panic, which concerns the whole worker).
    pub fn handle(&self) -> Option<u32> {
        match self {
            Reply::Result { handle, .. }
            | Reply::Live { handle, .. }
            | Reply::Csv { handle }
            | Reply::Script { handle, .. }
            | Reply::Hover { handle, .. } => Some(*handle),
            Reply::Panic { .. } => None,
        }
    }
}

/// The transferable objects beside a body: the page's canvases handed to the
/// worker (`targets`), the pictures it sends back (`bitmaps`), a file.
#[derive(Default)]
pub struct Attached {
    pub targets: Vec<(u32, OffscreenCanvas)>,
    pub bitmaps: Vec<(u32, ImageBitmap)>,
    pub blob: Option<Blob>,
}

fn set(o: &js_sys::Object, k: &str, v: &JsValue) {
    let _ = js_sys::Reflect::set(o, &JsValue::from_str(k), v);
}

fn get(o: &JsValue, k: &str) -> JsValue {
    js_sys::Reflect::get(o, &JsValue::from_str(k)).unwrap_or(JsValue::UNDEFINED)
}

/// `[[index, object]]`, each object also pushed on the transfer list.
fn pairs<T: AsRef<JsValue>>(list: &[(u32, T)], transfer: &js_sys::Array) -> js_sys::Array {
    list.iter()
        .map(|(i, o)| {
            transfer.push(o.as_ref());
            JsValue::from(js_sys::Array::of2(&(*i).into(), o.as_ref()))
        })
        .collect()
}

fn unpairs<T: JsCast>(v: JsValue) -> Vec<(u32, T)> {
    if v.is_undefined() {
        return Vec::new();
    }
    js_sys::Array::from(&v)
        .iter()
        .filter_map(|p| {
            let p = js_sys::Array::from(&p);
            Some((p.get(0).as_f64()? as u32, p.get(1).dyn_into::<T>().ok()?))
        })
        .collect()
}

/// The envelope of `body`, and the objects it moves (for `postMessage`'s transfer list).
pub fn encode<T: Serialize>(body: &T, seq: u32, att: Attached) -> (JsValue, js_sys::Array) {
    let o = js_sys::Object::new();
    let transfer = js_sys::Array::new();
    // Maps as plain objects: a flattened struct (BlockFacts) serialises as a
    // map and must read back as the struct it is.
    let ser = serde_wasm_bindgen::Serializer::new().serialize_maps_as_objects(true);
    set(&o, "body", &body.serialize(&ser).unwrap_or(JsValue::NULL));
    set(&o, "seq", &seq.into());
    if !att.targets.is_empty() {
        set(&o, "targets", &pairs(&att.targets, &transfer));
    }
    if !att.bitmaps.is_empty() {
        set(&o, "bitmaps", &pairs(&att.bitmaps, &transfer));
    }
    if let Some(b) = &att.blob {
        // A Blob is cloned by reference, not transferred.
        set(&o, "blob", b);
    }
    (o.into(), transfer)
}

/// The sequence number of an envelope (0: none).
fn seq_of(envelope: &JsValue) -> u32 {
    get(envelope, "seq").as_f64().unwrap_or(0.0) as u32
}

/// An envelope's body, sequence number and objects; `None` when the body does
/// not decode (a message from another version of the page, say).
pub fn decode<T: DeserializeOwned>(envelope: &JsValue) -> Option<(T, u32, Attached)> {
    let body = serde_wasm_bindgen::from_value(get(envelope, "body")).ok()?;
    let att = Attached {
        targets: unpairs(get(envelope, "targets")),
        bitmaps: unpairs(get(envelope, "bitmaps")),
        blob: get(envelope, "blob").dyn_into::<Blob>().ok(),
    };
    Some((body, seq_of(envelope), att))
}

/// Text as JSON with two-space indents, by the browser's `JSON.stringify`
/// (the page carries no JSON writer of its own).
pub fn pretty_json<T: Serialize>(value: &T) -> Option<String> {
    let v = value.serialize(&serde_wasm_bindgen::Serializer::json_compatible()).ok()?;
    js_sys::JSON::stringify_with_replacer_and_space(&v, &JsValue::NULL, &JsValue::from(2))
        .ok()?
        .as_string()
}

/// `{alpha: false}`, the options of an opaque 2d context: the one other
/// object with keys that the page and the worker hand to the browser.
pub fn opaque_context_options() -> js_sys::Object {
    let o = js_sys::Object::new();
    set(&o, "alpha", &JsValue::FALSE);
    o
}
