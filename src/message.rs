//! The messages between the page's thread and the engine's worker, typed:
//! what the page asks ([`Request`]) and what the worker answers ([`Reply`]).
//! A body travels as postcard bytes (`to_bytes`, `from_bytes`), inside the
//! envelope that `web::protocol` builds. Bytes, not serde-wasm-bindgen's
//! objects: decoding a reply field by field through JavaScript cost about
//! 80 KiB of the page's wasm (ARCHITECTURE.md, "Decisions"), and one copy of
//! a byte array is cheaper on the page's thread than a walk over an object.
//! Pure data: no DOM, so native tests reach it.

use crate::design::Warning;
use crate::error::Error;
use crate::plot::sweep::Frame;
pub use crate::summary::{BlockRoots, PZ_BLOCKS};
use crate::summary::{DesignTable, GoalLine};
use crate::sweep::view::Shape;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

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
    /// The share of a time plot's axis shown, `plot::View` ((0, 1): all of it).
    pub view: (f64, f64),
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
    /// A plot's values under the pointer, at a fraction of its ω or t axis
    /// (of the `view` shown of a time plot's).
    Hover { handle: u32, plot: String, frac: f64, view: (f64, f64) },
    /// The handle is gone: its state in the worker goes too.
    Release { handle: u32 },
    /// The sweep view: check its fields; the answer is the sweep's shape.
    SweepPlan { handle: u32, ask: SweepAsk },
    /// Points `start..end` of the sweep, to one of the page's pool of workers.
    SweepPoints { ask: SweepAsk, start: u64, end: u64 },
    /// The sweep's figure at `w` × `h` pixels, with the values that have arrived.
    SweepDraw { handle: u32, ask: SweepAsk, values: Vec<Option<f64>>, w: u32, h: u32 },
    /// The texts of point `index`'s scenario, to open it.
    SweepOpen { handle: u32, ask: SweepAsk, index: u64 },
}

/// A sweep as the view's fields give it: the scenario's texts, the axes in
/// the command line's `--over` syntax (`y` may be blank), the metric's name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepAsk {
    pub texts: Texts,
    pub x: String,
    pub y: String,
    pub metric: String,
}

/// What the page shows besides the plots, as text ([`crate::summary`]).
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct PanelView {
    pub warnings: Vec<Warning>,
    /// Only when the design changed since the handle's last answer: a drag of
    /// the fault time does not resend (nor make the page rebuild) the table.
    pub design: Option<DesignTable>,
    /// The metrics' rows; none for a preview, whose samples would miss what
    /// happens between them (the last full run's stay, dimmed).
    pub metrics: Vec<(String, String)>,
    /// The lesson's goal on this run, when the widget has one (full runs only).
    pub goal: Option<GoalLine>,
}

#[derive(Debug, Serialize, Deserialize)]
pub enum Payload {
    Ok(PanelView),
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
    /// [`PZ_BLOCKS`]' roots, in order, sent before a full run simulates: a
    /// run that times out or fails still leaves its maps draggable.
    Roots { handle: u32, roots: Vec<BlockRoots> },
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
    SweepPlan { handle: u32, shape: Result<Shape, Vec<Error>> },
    /// Points `start..` in order: each value, or the point's error.
    SweepPoints { start: u64, values: Vec<Result<Option<f64>, String>> },
    /// The figure travels as the envelope's bitmap; `frame` says where its
    /// data went, for clicks (none when it could not be drawn, with `error`).
    SweepDraw { handle: u32, frame: Option<Frame>, error: Option<String> },
    SweepOpen { handle: u32, texts: Option<Texts> },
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
            | Request::Release { handle }
            | Request::SweepPlan { handle, .. }
            | Request::SweepDraw { handle, .. }
            | Request::SweepOpen { handle, .. } => *handle,
            // A pool worker keeps no handle's state.
            Request::SweepPoints { .. } => u32::MAX,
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
            | Reply::Hover { handle, .. }
            | Reply::SweepPlan { handle, .. }
            | Reply::SweepDraw { handle, .. }
            | Reply::SweepOpen { handle, .. } => Some(*handle),
            // Roots go ahead of their run's answer, which the watchdog waits for.
            Reply::Panic { .. } | Reply::SweepPoints { .. } | Reply::Roots { .. } => None,
        }
    }
}

/// A body's bytes.
pub fn to_bytes<T: Serialize>(body: &T) -> Vec<u8> {
    // Every type here has a known length and no skipped field: the encoding
    // cannot fail. An empty body decodes to nothing, which the receiver drops.
    postcard::to_allocvec(body).unwrap_or_default()
}

/// A body from its bytes; `None` when they do not decode (a message from
/// another version of the page, say).
pub fn from_bytes<T: DeserializeOwned>(bytes: &[u8]) -> Option<T> {
    postcard::from_bytes(bytes).ok()
}

/// The body's variant, named in the envelope for a reader of the messages
/// (devtools, the browser tests) who does not decode postcard.
pub trait Kind {
    fn kind(&self) -> &'static str;
}

impl Kind for Request {
    fn kind(&self) -> &'static str {
        match self {
            Request::Run { .. } => "Run",
            Request::Live { .. } => "Live",
            Request::Csv { .. } => "Csv",
            Request::Script { .. } => "Script",
            Request::Hover { .. } => "Hover",
            Request::Release { .. } => "Release",
            Request::SweepPlan { .. } => "SweepPlan",
            Request::SweepPoints { .. } => "SweepPoints",
            Request::SweepDraw { .. } => "SweepDraw",
            Request::SweepOpen { .. } => "SweepOpen",
        }
    }
}

impl Kind for Reply {
    fn kind(&self) -> &'static str {
        match self {
            Reply::Result { .. } => "Result",
            Reply::Roots { .. } => "Roots",
            Reply::Live { .. } => "Live",
            Reply::Csv { .. } => "Csv",
            Reply::Script { .. } => "Script",
            Reply::Hover { .. } => "Hover",
            Reply::Panic { .. } => "Panic",
            Reply::SweepPlan { .. } => "SweepPlan",
            Reply::SweepPoints { .. } => "SweepPoints",
            Reply::SweepDraw { .. } => "SweepDraw",
            Reply::SweepOpen { .. } => "SweepOpen",
        }
    }
}
