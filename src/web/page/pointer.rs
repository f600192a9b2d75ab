//! The pointer and the keys on a plot: the readout of every curve under the
//! pointer (the worker reads it), and a time plot's zoom and pan (the worker
//! redraws from the samples it holds; nothing is simulated again).

use super::*;

/// The values of the frequency view at the pointer's ω: the plot's left edge is
/// its margin and label area (8 + 56 CSS px), its right edge 8 px from the side,
/// ω logarithmic between (as draw_bode lays it out). The worker holds the view's
/// data and answers with the lines to show; one question is in flight at a time.
pub(super) fn on_plot_hover(id: usize, fig: Figure, index: usize, x: f64, width: f64, tip: &Element) {
    with_instance(id, |_, st, id| {
        // The plotting area's edges in CSS px: the margin and label area on the
        // left (8 + 56), the margin on the right (8 for the frequency view, 18 for
        // a time plot, whose last label is centred on the axis's end).
        let right_margin = if fig == Figure::Bode { 8.0 } else { TIME_RIGHT };
        let (left, right) = (PLOT_LEFT, width - right_margin);
        if !(right > left) || x < left || x > right {
            st.hover = None;
            tip.set_attribute("hidden", "").ok();
            return;
        }
        let frac = (x - left) / (right - left);
        let busy = st.hover.as_ref().is_some_and(|h| h.in_flight);
        st.hover = Some(Hover {
            tip: tip.clone(),
            fig,
            index,
            frac,
            in_flight: true,
            owed: busy,
        });
        if !busy {
            post_hover(id, st);
        }
    });
}

/// What the pointer, the wheel or a key does to a time plot's view, in shares of what it shows.
pub(super) enum ViewChange {
    /// By `factor` (below 1: in) about the share `at` of the plotting area.
    Zoom { at: f64, factor: f64 },
    /// By `by` widths of the view (above 0: later times).
    Pan { by: f64 },
    Whole,
    /// A drag begins at x (CSS px), moves to x in a plot `width` wide, ends.
    Grab(f64),
    Drag { x: f64, width: f64 },
    Release,
}

/// Where a plotting area begins, in CSS px from a plot's left edge (margin and labels).
const PLOT_LEFT: f64 = 64.0;
/// Where a time plot's plotting area ends, in CSS px from its right edge.
const TIME_RIGHT: f64 = 18.0;

/// The width of a time plot's plotting area, for the plot's `width` (CSS px).
fn time_area(width: f64) -> f64 {
    (width - PLOT_LEFT - TIME_RIGHT).max(1.0)
}

/// A time plot's share of the pointer's x (as on_plot_hover reads it).
pub(super) fn plot_share(x: f64, width: f64) -> f64 {
    crate::sort::clamp((x - PLOT_LEFT) / time_area(width), 0.0, 1.0)
}

/// Zooms or pans time plot `i` and redraws it (no run: the samples are there).
/// Live mode's window scrolls on its own and keeps no zoom.
pub(super) fn on_view(id: usize, i: usize, change: ViewChange) {
    with_instance(id, |_, st, id| change_view(st, id, i, change));
}

fn change_view(st: &mut State, id: usize, i: usize, change: ViewChange) {
    let change = match change {
        ViewChange::Grab(x) => return st.drag = Some((i, x)),
        ViewChange::Release => return st.drag = None,
        // A drag pans by the pointer's move.
        ViewChange::Drag { x, width } => match &mut st.drag {
            Some((j, last)) if *j == i => {
                let by = (*last - x) / time_area(width);
                *last = x;
                ViewChange::Pan { by }
            }
            _ => return,
        },
        c => c,
    };
    if st.live.is_some() {
        return;
    }
    if st.views.len() <= i {
        st.views.resize(i + 1, crate::figure::WHOLE);
    }
    let (a, b) = st.views[i];
    let w = b - a;
    let next = crate::figure::clamp_view(match change {
        ViewChange::Zoom { at, factor } => {
            let w2 = crate::sort::clamp(w * factor, crate::figure::NARROWEST, 1.0);
            let from = a + at * (w - w2);
            (from, from + w2)
        }
        ViewChange::Pan { by } => (a + by * w, b + by * w),
        _ => crate::figure::WHOLE,
    });
    if next != st.views[i] {
        st.views[i] = next;
        schedule(st, id, false);
        // The readout under a still pointer follows the view.
        if let Some(h) = st.hover.as_mut().filter(|h| h.index == i) {
            if h.in_flight {
                h.owed = true;
            } else {
                h.in_flight = true;
                post_hover(id, st);
            }
        }
    }
}


/// The pointer left the frequency view.
pub(super) fn on_plot_leave(id: usize, tip: &Element) {
    with_instance(id, |_, st, _| st.hover = None);
    tip.set_attribute("hidden", "").ok();
}

/// Asks the worker for the values under the pointer (`st.hover`), in the plot's view.
fn post_hover(id: usize, st: &State) {
    let Some(h) = &st.hover else { return };
    let view = st.views.get(h.index).copied().unwrap_or(crate::figure::WHOLE);
    engine::post(&Request::Hover { handle: id as u32, plot: h.fig.key().to_string(), frac: h.frac, view });
}

/// The worker's lines for the pointer's ω.
pub(super) fn on_hover_reply(id: usize, text: &str) {
    with_instance(id, |_, st, id| {
        let Some(h) = &mut st.hover else { return };
        if text.is_empty() {
            h.tip.set_attribute("hidden", "").ok();
        } else {
            h.tip.set_text_content(Some(text));
            h.tip.remove_attribute("hidden").ok();
        }
        h.in_flight = std::mem::take(&mut h.owed);
        if h.in_flight {
            post_hover(id, st);
        }
    });
}

/// Zoom and pan on a time plot: Ctrl (or ⌘) + wheel and a trackpad's pinch
/// (which the browser sends as a wheel with Ctrl) zoom about the pointer, a
/// plain wheel scrolls the page as everywhere else; a drag pans; a double-click
/// shows the whole run; with the plot focused, + and − zoom, ← and → pan, 0
/// or Escape show the whole run. One closure for every event (a closure's glue
/// is code of its own in the page's wasm).
pub(super) fn listen_zoom(layers: &Element, id: usize, i: usize) {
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
            ViewChange::Zoom { at: plot_share(x(w), r.width()), factor: crate::sort::clamp(dy * 0.002, -2.0, 2.0).exp() }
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
