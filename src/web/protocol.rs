//! The envelope of a message between the page's thread and the engine's
//! worker: `{kind, body, seq, targets, bitmaps, blob}`. `body` is the typed
//! message ([`crate::message`]) as postcard bytes in a `Uint8Array`, whose
//! buffer moves; `kind` names its variant for a reader; `seq` numbers a
//! request and its answer; the transferable objects travel beside the body,
//! listed in the transfer list where they move. This is the only file that
//! knows the envelope's keys or touches `Reflect`, and it imports neither
//! side: the page (`frame`, `clock`, `export`, `engine`) and the worker
//! (`worker`) both import it.

pub use crate::message::*;
use serde::de::DeserializeOwned;
use serde::Serialize;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{Blob, ImageBitmap, OffscreenCanvas};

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
pub fn encode<T: Serialize + Kind>(body: &T, seq: u32, att: Attached) -> (JsValue, js_sys::Array) {
    let o = js_sys::Object::new();
    let transfer = js_sys::Array::new();
    let bytes = js_sys::Uint8Array::from(&to_bytes(body)[..]);
    transfer.push(&bytes.buffer());
    set(&o, "kind", &JsValue::from_str(body.kind()));
    set(&o, "body", &bytes);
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
    let bytes = get(envelope, "body").dyn_into::<js_sys::Uint8Array>().ok()?;
    let body = from_bytes(&bytes.to_vec())?;
    let att = Attached {
        targets: unpairs(get(envelope, "targets")),
        bitmaps: unpairs(get(envelope, "bitmaps")),
        blob: get(envelope, "blob").dyn_into::<Blob>().ok(),
    };
    Some((body, seq_of(envelope), att))
}

/// Text as JSON with two-space indents, by `JSON.stringify`: for the node
/// benchmark's figures only (the page's scenario file is `scenario_json`'s).
#[cfg(feature = "node-bench")]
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
