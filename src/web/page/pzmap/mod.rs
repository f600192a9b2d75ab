//! Pole-zero maps you can drag (issue 9): one s-plane map per block (G1, G2,
//! q, Q) as SVG, each pole (×) and zero (○) a focusable marker with an
//! accessible name. A drag or an arrow key moves a root, its conjugate with
//! it, a real root along the axis; a double real root splits into a pair when
//! moved off the axis, a pair that reaches the axis merges into one. Each step
//! rewrites the field in factored form with the gain kept, as an edit of that
//! field (so the worker answers with a preview, then the full run).

use super::*;
use crate::poly::C64;
use std::cell::{Cell, RefCell};

mod svg;
use svg::{attrs, draw, nice_half, svg_el};

const SVG: &str = "http://www.w3.org/2000/svg";
/// The map's size in CSS pixels.
const SIZE: f64 = 180.0;

/// What a map shows: the roots the worker read from its field's text
/// (`BlockRoots`), then moved by drags.
#[derive(Clone, Default)]
struct Roots {
    gain: f64,
    zeros: Vec<C64>,
    poles: Vec<C64>,
    /// Half the width of the view: fixed while a drag lasts.
    half: f64,
    /// The text the roots were read from (or written to).
    text: String,
    /// Why the text gives no roots to drag (the markers stay the last ones read).
    unreadable: Option<String>,
}

pub(super) struct PzMap {
    field: &'static str,
    name: &'static str,
    svg: Element,
    note: Element,
    roots: RefCell<Roots>,
    /// The marker being dragged: is a pole, index, the pointer's start
    /// (client px) and the root's start.
    drag: Cell<Option<(bool, usize, (f64, f64), C64)>>,
    /// The roots when the drag began: a cancelled drag puts them back.
    before: RefCell<Roots>,
    /// The marker to focus again after a redraw (keyboard moves).
    focus: Cell<Option<(bool, usize)>>,
}

/// The maps' section and its maps.
pub(super) fn build(doc: &Document, id: usize) -> (Element, Vec<Rc<PzMap>>) {
    let section = el(doc, "details", "ftc-pzmaps");
    section.set_attribute("open", "").ok();
    append(&section, &text(doc, "summary", "", "Pole-zero maps: drag a pole (×) or zero (○), or select it with Tab and move it with the arrow keys"));
    let row = el(doc, "div", "ftc-pzrow");
    let mut maps = Vec::new();
    for (k, &(field, name)) in protocol::PZ_BLOCKS.iter().enumerate() {
        let fig = el(doc, "figure", "ftc-pzmap");
        let svg = svg_el("svg");
        attrs(
            &svg,
            &[
                ("viewBox", format!("0 0 {0} {0}", crate::decimal::num(SIZE))),
                ("width", crate::decimal::num(SIZE).to_string()),
                ("height", crate::decimal::num(SIZE).to_string()),
                ("role", "group".into()),
                ("aria-label", format!("Pole-zero map of {name}")),
            ],
        );
        append(&fig, &svg);
        append(&fig, &text(doc, "figcaption", "", name));
        let note = text(doc, "p", "ftc-pznote", "");
        note.set_attribute("role", "status").ok();
        append(&fig, &note);
        append(&row, &fig);
        let map = Rc::new(PzMap {
            field,
            name,
            svg: svg.clone(),
            note,
            roots: RefCell::new(Roots::default()),
            drag: Cell::new(None),
            before: RefCell::new(Roots::default()),
            focus: Cell::new(None),
        });
        // One set of listeners per map (the markers are redrawn at every step):
        // the marker under an event is found from its target.
        listen(&svg, "pointerdown", move |e| pointer_down(id, k, &e));
        listen(&svg, "pointermove", move |e| {
            pointer(id, k, &e, Phase::Move)
        });
        listen(&svg, "pointerup", move |e| pointer(id, k, &e, Phase::Up));
        listen(&svg, "pointercancel", move |e| {
            pointer(id, k, &e, Phase::Cancel)
        });
        listen(&svg, "keydown", move |e| {
            if let Some((pole, i)) = marker_of(&e) {
                key(id, k, pole, i, &e);
            }
        });
        maps.push(map);
    }
    append(&section, &row);
    (section, maps)
}

/// Takes the roots the worker read before a full run for each map whose field still holds
/// the text they were read from and is not being dragged: an answer to an
/// older text (typing, or keys held down, went on meanwhile) is left for the
/// next one.
pub(super) fn refresh(dom: &Dom, st: &State, roots: &[BlockRoots]) {
    for (k, (map, b)) in dom.maps.iter().zip(roots).enumerate() {
        let current = st.texts.get(map.field).map_or("", |t| t.as_str());
        if map.drag.get().is_some() || b.text != current || map.roots.borrow().text == b.text {
            continue;
        }
        let mut r = map.roots.borrow_mut();
        r.text = b.text.clone();
        r.unreadable = b.unreadable.clone();
        match &b.unreadable {
            None => {
                let c = |v: &[f64]| v.chunks_exact(2).map(|p| C64::new(p[0], p[1])).collect();
                (r.gain, r.zeros, r.poles) = (b.gain, c(&b.zeros), c(&b.poles));
                r.half = nice_half(&r);
                drop(r);
                draw(dom, k);
            }
            Some(why) => {
                drop(r);
                say(map, why);
            }
        }
    }
}

/// Whether map `k` may be moved now (a drag or a key): its roots are those of
/// its field's text. A text the worker has not read yet waits for its answer;
/// one that gives no roots says why (a redraw would write over that note).
fn ready(dom: &Dom, st: &State, k: usize) -> bool {
    let map = &dom.maps[k];
    let r = map.roots.borrow();
    let current = st.texts.get(map.field).map_or("", |t| t.as_str());
    if r.text != current {
        say(map, &format!("{}: the simulator has not read this text yet; drag again in a moment", map.name));
        return false;
    }
    match &r.unreadable {
        Some(why) => {
            say(map, why);
            false
        }
        None => true,
    }
}

/// Writes a map's note only when it changes (it is a live region).
fn say(map: &PzMap, note: &str) {
    if map.note.text_content().unwrap_or_default() != note {
        map.note.set_text_content(Some(note));
    }
}

/// The marker (is a pole, index) an event's target belongs to.
fn marker_of(e: &web_sys::Event) -> Option<(bool, usize)> {
    let t: Element = e.target()?.dyn_into().ok()?;
    let m = t.closest(".ftc-pz-marker").ok()??;
    let pole = m.get_attribute("data-kind")? == "pole";
    Some((pole, m.get_attribute("data-index")?.parse().ok()?))
}

fn pointer_down(id: usize, k: usize, e: &web_sys::Event) {
    let Some((pole, idx)) = marker_of(e) else {
        return;
    };
    e.prevent_default();
    with_instance(id, |dom, st, _| {
        let map = &dom.maps[k];
        let Some(pe) = e.dyn_ref::<web_sys::PointerEvent>() else {
            return;
        };
        if !ready(dom, st, k) {
            return;
        }
        let z = {
            let r = map.roots.borrow();
            let list = if pole { &r.poles } else { &r.zeros };
            list.get(idx).copied()
        };
        if let Some(z) = z {
            map.drag.set(Some((
                pole,
                idx,
                (pe.client_x() as f64, pe.client_y() as f64),
                z,
            )));
            *map.before.borrow_mut() = map.roots.borrow().clone();
            // The map receives the moves even when the pointer leaves it.
            let _ = map.svg.set_pointer_capture(pe.pointer_id());
        }
    });
}

/// Moves root `i` (a pole or a zero) of `r` to `to`, with its conjugate; keeps
/// a real root on the axis unless it is double (then it splits); a pair brought
/// within `snap` of the axis merges into a double real root.
fn move_root(list: &mut [C64], i: usize, to: C64, snap: f64) {
    let z = list[i];
    let partner = |list: &[C64], z: C64| {
        list.iter()
            .enumerate()
            .filter(|&(j, w)| j != i && (w - z.conj()).norm() <= 1e-9 * z.norm().max(1.0))
            .map(|(j, _)| j)
            .next()
    };
    if z.im == 0.0 {
        let twin = partner(list, z);
        match twin {
            Some(j) if to.im.abs() > snap => {
                list[i] = C64::new(to.re, to.im.abs());
                list[j] = C64::new(to.re, -to.im.abs());
            }
            _ => list[i] = C64::new(to.re, 0.0),
        }
        return;
    }
    let Some(j) = partner(list, z) else {
        return;
    };
    if to.im.abs() <= snap {
        list[i] = C64::new(to.re, 0.0);
        list[j] = C64::new(to.re, 0.0);
    } else {
        let im = if z.im > 0.0 {
            to.im.abs()
        } else {
            -to.im.abs()
        };
        list[i] = C64::new(to.re, im);
        list[j] = C64::new(to.re, -im);
    }
}

/// Applies a move to map `k` and rewrites its field; returns the new text.
fn apply(dom: &Dom, st: &mut State, k: usize, pole: bool, i: usize, to: C64) -> Option<String> {
    let map = &dom.maps[k];
    let text = {
        let mut r = map.roots.borrow_mut();
        let snap = r.half / 30.0;
        let list = if pole { &mut r.poles } else { &mut r.zeros };
        if i >= list.len() {
            return None;
        }
        move_root(list, i, to, snap);
        let t = crate::factored::factored(r.gain, &r.zeros, &r.poles);
        r.text = t.clone();
        t
    };
    if let Some(e) = dom.inputs.get(map.field) {
        set_input_value(e, &text);
    }
    st.texts.insert(map.field.to_string(), text.clone());
    draw(dom, k);
    Some(text)
}

#[derive(Clone, Copy, PartialEq)]
enum Phase {
    Move,
    Up,
    Cancel,
}

fn pointer(id: usize, k: usize, e: &web_sys::Event, phase: Phase) {
    let Some(pe) = e.dyn_ref::<web_sys::PointerEvent>() else {
        return;
    };
    let mut edited = None;
    with_instance(id, |dom, st, _| {
        let map = &dom.maps[k];
        let Some((pole, i, (x0, y0), z0)) = map.drag.get() else {
            return;
        };
        if phase != Phase::Move {
            map.drag.set(None);
        }
        // The field's text changed under the drag (a preset, a link, Back): the
        // drag ends there, and neither its next move nor a cancel writes over it.
        if !holds_drag_text(st, map) {
            map.drag.set(None);
            return;
        }
        if phase == Phase::Cancel {
            // The drag did not happen: the field's text and roots as they were.
            let before = map.before.borrow().clone();
            if let Some(e) = dom.inputs.get(map.field) {
                set_input_value(e, &before.text);
            }
            st.texts.insert(map.field.to_string(), before.text.clone());
            *map.roots.borrow_mut() = before;
            draw(dom, k);
            edited = Some(map.field);
            return;
        }
        let rect = map.svg.get_bounding_client_rect();
        let (dx, dy) = (pe.client_x() as f64 - x0, pe.client_y() as f64 - y0);
        // A click that does not move leaves the root where it is.
        if rect.width() <= 0.0 || dx.abs() + dy.abs() < 1.0 {
            return;
        }
        let per_px = 2.0 * map.roots.borrow().half / rect.width();
        let to = C64::new(z0.re + dx * per_px, z0.im - dy * per_px);
        if apply(dom, st, k, pole, i, to).is_some() {
            edited = Some(map.field);
        }
        if phase == Phase::Up {
            rescale(dom, k);
        }
    });
    if let Some(field) = edited {
        on_edit(id, field, phase != Phase::Move);
    }
}

/// Whether the map's field still holds the text its roots were read from or
/// a drag last wrote.
fn holds_drag_text(st: &State, map: &PzMap) -> bool {
    st.texts.get(map.field).map(String::as_str) == Some(map.roots.borrow().text.as_str())
}

/// A root moved out of the view: the view grows to hold it (not during a drag,
/// so the map does not rescale under the pointer).
fn rescale(dom: &Dom, k: usize) {
    let map = &dom.maps[k];
    let grown = {
        let mut r = map.roots.borrow_mut();
        let want = nice_half(&r);
        let grown = want > r.half;
        if grown {
            r.half = want;
        }
        grown
    };
    if grown {
        draw(dom, k);
    }
}

fn key(id: usize, k: usize, pole: bool, i: usize, e: &web_sys::Event) {
    let Some(ke) = e.dyn_ref::<web_sys::KeyboardEvent>() else {
        return;
    };
    let (dx, dy) = match ke.key().as_str() {
        "ArrowLeft" => (-1.0, 0.0),
        "ArrowRight" => (1.0, 0.0),
        "ArrowUp" => (0.0, 1.0),
        "ArrowDown" => (0.0, -1.0),
        _ => return,
    };
    e.prevent_default();
    let mut edited = None;
    with_instance(id, |dom, st, _| {
        let map = &dom.maps[k];
        if !ready(dom, st, k) {
            return;
        }
        let (half, z) = {
            let r = map.roots.borrow();
            let list = if pole { &r.poles } else { &r.zeros };
            let Some(&z) = list.get(i) else { return };
            (r.half, z)
        };
        let step = half / if ke.shift_key() { 10.0 } else { 50.0 };
        // Up from a double real root splits it beyond the snapping distance.
        let dy = if z.im == 0.0 && dy != 0.0 {
            dy * (half / 30.0 / step + 1.0)
        } else {
            dy
        };
        map.focus.set(Some((pole, i)));
        if apply(
            dom,
            st,
            k,
            pole,
            i,
            C64::new(z.re + dx * step, z.im + dy * step),
        )
        .is_some()
        {
            edited = Some(map.field);
            map.focus.set(Some((pole, i)));
            rescale(dom, k);
        }
    });
    if let Some(field) = edited {
        on_edit(id, field, false);
    }
}
