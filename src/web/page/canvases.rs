//! The handle's canvases: the size each plot is drawn at, their transfer to
//! the engine's worker (which then draws on them), and where a browser cannot
//! transfer a canvas, the worker's bitmaps drawn by the page.

use super::*;

pub(super) fn parent_width(canvas: &HtmlCanvasElement) -> f64 {
    canvas
        .parent_element()
        .map(|p| p.client_width())
        .unwrap_or(600)
        .max(200) as f64
}

/// A plot's height in CSS px (widget.css gives `.ftc-layers` the same).
fn plot_css_height(dom: &Dom) -> f64 {
    if dom.opts.compact {
        200.0
    } else {
        260.0
    }
}

/// The device-pixel size a canvas is drawn at: its container's width (as the
/// resize observer last saw it), a fixed height.
pub(super) fn canvas_size(dom: &Dom, st: &State, i: usize, dpr: f64) -> (u32, u32) {
    let parent_w = match st.widths.get(i) {
        Some(&w) => w,
        None => parent_width(&dom.canvases[i].1.shown()),
    };
    let css_h = plot_css_height(dom);
    (
        (parent_w * dpr).round() as u32,
        (css_h * dpr).round() as u32,
    )
}

/// A canvas that the browser cannot transfer: the page draws it, always.
pub(super) const PAGE_DRAWS: u32 = u32::MAX;

/// Sends a request of the handle's that may draw, with its canvases where the
/// worker does not hold them yet ([`attach`]); returns its sequence number.
pub(super) fn post_with_canvases(dom: &Dom, msg: &Request) -> Option<u32> {
    let targets = attach(dom);
    engine::post_with(msg, Attached { targets, ..Attached::default() })
}

/// Transfers the handle's canvases to the current worker where they are not
/// its own yet: the request's targets, by plot index. A canvas already transferred to an
/// earlier (terminated) worker keeps showing its last picture, stale; a new
/// canvas, hidden until the worker first draws it ([`placed`]), is transferred
/// instead. Where the browser has no `transferControlToOffscreen`, the canvas
/// keeps drawing the worker's bitmaps ([`blit`]).
fn attach(dom: &Dom) -> Vec<(u32, web_sys::OffscreenCanvas)> {
    let mut targets = Vec::new();
    let generation = engine::generation();
    if generation == 0 {
        return targets;
    }
    for (i, (_, plot)) in dom.canvases.iter().enumerate() {
        let owner = plot.worker.get();
        if owner == generation || owner == PAGE_DRAWS {
            continue;
        }
        let canvas = if owner == 0 {
            plot.shown()
        } else {
            if let Some(old) = plot.pending.borrow_mut().take() {
                old.remove();
            }
            let c: HtmlCanvasElement = el(&document(), "canvas", "").unchecked_into();
            c.set_attribute("aria-hidden", "true").ok();
            let _ = c.style().set_property("display", "none");
            let _ = plot.shown().after_with_node_1(&c);
            *plot.pending.borrow_mut() = Some(c.clone());
            c
        };
        match canvas.transfer_control_to_offscreen() {
            Ok(off) => {
                targets.push((i as u32, off));
                plot.worker.set(generation);
            }
            Err(_) => {
                // The page draws this plot from now on, on a canvas of its own.
                show_pending(plot);
                plot.worker.set(PAGE_DRAWS);
            }
        }
    }
    targets
}

/// The plot's pending canvas, if any, takes the place of the one on the page.
/// (The viewport observer watches the plot's container, not the canvas.)
fn show_pending(plot: &PlotCanvas) {
    let Some(new) = plot.pending.borrow_mut().take() else {
        return;
    };
    let _ = new.style().remove_property("display");
    plot.shown().remove();
    *plot.canvas.borrow_mut() = new;
}

/// The plots the worker drew on their canvases (`[index, …]`): a new canvas
/// takes the place of the old one. Their CSS size is widget.css's (the
/// container's width, the plots' height), which the worker draws at: nothing
/// is written per answer.
pub(super) fn placed(dom: &Dom, drawn: &[u32]) {
    for &i in drawn {
        if let Some((_, plot)) = dom.canvases.get(i as usize) {
            show_pending(plot);
        }
    }
}

/// The device-pixel ratio plots are drawn at (at least 1).
pub(super) fn device_pixel_ratio() -> f64 {
    web_sys::window()
        .map(|w| w.device_pixel_ratio())
        .unwrap_or(1.0)
        .max(1.0)
}

/// The share of a plot's area in the viewport from which a preview draws it.
pub(super) const IN_VIEW: f64 = 0.1;

/// The plots a request asks the worker for: `[[figure key, width, height,
/// hidden]]`, sizes in device pixels; hidden, for a preview, under a tenth in
/// the viewport, for a live frame, out of it.
pub(super) fn plot_request(dom: &Dom, st: &State, dpr: f64) -> Vec<PlotAsk> {
    let mut plots = Vec::new();
    for (i, (fig, _)) in dom.canvases.iter().enumerate() {
        let (w, h) = canvas_size(dom, st, i, dpr);
        let share = st.in_view.get(i).copied().unwrap_or(1.0);
        let hidden = if st.live.is_some() {
            share <= 0.0
        } else {
            share < IN_VIEW
        };
        let view = st.views.get(i).copied().unwrap_or(crate::figure::WHOLE);
        plots.push(PlotAsk { key: fig.key().to_string(), w, h, hidden, view });
    }
    plots
}

/// Frees the bitmaps of an answer that is not shown (a bitmap holds its pixels
/// until it is closed or collected).
pub(super) fn close_bitmaps(bitmaps: Vec<(u32, web_sys::ImageBitmap)>) {
    for (_, b) in bitmaps {
        b.close();
    }
}

/// Puts an answer's bitmaps (by plot index) on the plots.
pub(super) fn show_bitmaps(dom: &Dom, bitmaps: Vec<(u32, web_sys::ImageBitmap)>) {
    let dpr = device_pixel_ratio();
    for (i, bitmap) in bitmaps {
        match dom.canvases.get(i as usize) {
            // A transferred canvas is drawn by its worker only.
            Some((_, plot)) if matches!(plot.worker.get(), 0 | PAGE_DRAWS) => {
                blit(dom, &plot.shown(), &bitmap, dpr)
            }
            _ => bitmap.close(),
        }
    }
}

/// Hands a bitmap from the worker to a canvas of the page, resizing the
/// canvas to it, and frees the bitmap. The canvas holds an opaque "2d"
/// context, so that anyone can read its pixels as a plot's are usually read
/// (`getContext("2d").getImageData`: measurements from outside, extensions,
/// tests); a "bitmaprenderer" context would save one copy of the bitmap, but
/// `getContext("2d")` on it is null.
pub(super) fn blit(dom: &Dom, canvas: &HtmlCanvasElement, bitmap: &web_sys::ImageBitmap, dpr: f64) {
    let (w, h) = (bitmap.width(), bitmap.height());
    if canvas.width() != w || canvas.height() != h {
        canvas.set_width(w);
        canvas.set_height(h);
        let style = canvas.style();
        let _ = style.set_property("width", &format!("{}px", crate::decimal::num((w as f64 / dpr).round())));
        let css_h = plot_css_height(dom);
        let _ = style.set_property("height", &format!("{}px", crate::decimal::num(css_h)));
    }
    let opts = super::protocol::opaque_context_options();
    let ctx = canvas
        .get_context_with_context_options("2d", &opts)
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into::<web_sys::CanvasRenderingContext2d>().ok());
    if let Some(ctx) = ctx {
        let _ = ctx.draw_image_with_image_bitmap(bitmap, 0.0, 0.0);
    }
    bitmap.close();
}
