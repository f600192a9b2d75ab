//! The plots' canvases in the worker and what each last showed: a plot is
//! drawn again only when its key changes, on the page's canvas where the
//! worker holds it, else on its own, sent as a bitmap.

use super::canvas::OffscreenBackend;
use super::PlotAsk;
use crate::plot::{self, Figure, Layer};
use crate::scenario::{Scenario, FIELDS};
use crate::simulate::Outcome;
use plotters::prelude::IntoDrawingArea;
use web_sys::{ImageBitmap, OffscreenCanvas};

impl Layers {
    /// Nothing is known to be on the page's canvases: everything is drawn again.
    pub(super) fn forget(&mut self) {
        self.drawn.iter_mut().for_each(|d| d.0.clear());
        self.statics.iter_mut().for_each(drop_static);
    }
}

/// The plots' canvases in the worker and what they last showed.
#[derive(Default)]
pub(super) struct Layers {
    /// Each plot's canvases: where its static layer (axes, grid, labels) is
    /// drawn, and the picture (the static layer, the curves drawn over it;
    /// opaque): the page's canvas where the worker holds it, else its own,
    /// sent as a bitmap.
    canvases: Vec<Option<(OffscreenCanvas, OffscreenCanvas)>>,
    /// What each plot's curves last showed, and at which stride; an unchanged
    /// key is not redrawn.
    drawn: Vec<(String, usize)>,
    /// Each plot's static layer as last drawn, with its key: an immutable
    /// bitmap, which a picture starts from without a snapshot of a canvas,
    /// drawn again only when the key changes.
    statics: Vec<Option<Static>>,
    /// The page's canvases transferred here: a plot that has one is drawn on
    /// it, and the browser shows it without the page's main thread.
    targets: Vec<Option<OffscreenCanvas>>,
    /// The plots drawn on their targets since the last reply (the reply's `drawn`).
    placed: Vec<usize>,
}

impl Layers {
    /// Takes over the canvases of a message's targets.
    pub(super) fn attach(&mut self, targets: Vec<(u32, OffscreenCanvas)>) {
        for (i, c) in targets {
            let i = i as usize;
            if self.targets.len() <= i {
                self.targets.resize(i + 1, None);
            }
            self.targets[i] = Some(c);
            // A new canvas is blank: its plot is drawn again.
            if let Some(d) = self.drawn.get_mut(i) {
                d.0.clear();
            }
        }
    }

    /// The plots drawn on their targets since the last call, as a reply's `drawn`.
    pub(super) fn take_placed(&mut self) -> Vec<u32> {
        self.placed.drain(..).map(|i| i as u32).collect()
    }
}

/// A plot's static layer: its key, the bitmap, and the y axis it was drawn in.
struct Static {
    key: String,
    image: web_sys::ImageBitmap,
    y: (f64, f64),
}

/// Forgets a plot's static layer and frees its bitmap.
fn drop_static(slot: &mut Option<Static>) {
    if let Some(s) = slot.take() {
        s.image.close();
    }
}

/// Draws each plot whose inputs changed since it was last drawn: on the
/// page's canvas where the worker holds it (noted in `st.placed`), else on its
/// own, returned as a bitmap by plot index.
///
/// Long because each plot goes through the same steps in order: its key, its layers, where it is drawn.
pub(super) fn draw(
    st: &mut Layers,
    plots: &[PlotAsk],
    dpr: f64,
    stale: bool,
    out: &Outcome,
    sc: &Scenario,
    live: Option<f64>,
) -> Vec<(u32, ImageBitmap)> {
    st.canvases.resize(plots.len(), None);
    st.drawn.resize(plots.len(), (String::new(), 1));
    st.statics.resize_with(plots.len(), || None);
    let mut bitmaps = Vec::new();
    // A picture that moves (a preview, a live frame) is drawn where it is seen,
    // in the axes it holds while its data fits them (moving_axis).
    // A stale redraw of a preview's outcome (the full run then failed) is not
    // refined: it draws every plot.
    let moving = (out.stride > 1 && !stale) || live.is_some();
    for (i, &PlotAsk { fig, w, h, hidden, view }) in plots.iter().enumerate() {
        // A live window scrolls on its own: no zoom.
        let view = if live.is_some() { plot::WHOLE } else { view };
        if w == 0 || h == 0 || (hidden && moving) {
            continue;
        }
        // Only the fields the figure depends on: dragging the fault time leaves
        // Figures 2 and 3 as they are, typing q too when u2 cannot reach them.
        let fields: Vec<String> = FIELDS
            .iter()
            .filter(|f| fig.depends_on(f, sc))
            .map(|f| sc.get(f))
            .collect();
        // A live frame draws the figures over time, every frame; the others keep
        // their last picture.
        let over_time = matches!(fig, Figure::Output | Figure::Recovery | Figure::Effort);
        if live.is_some() && !over_time {
            continue;
        }
        let key = format!(
            "{}|{w}x{h}|{}|{stale}|{}|{}|{}|{}",
            fig.key(),
            crate::decimal::num(dpr),
            crate::decimal::num(view.0),
            crate::decimal::num(view.1),
            live.map_or(String::new(), |t| crate::decimal::num(t).to_string()),
            fields.join("\u{1f}")
        );
        // Drawn from these inputs already, at this stride or at the full one: kept
        // (a fault-time drag's preview leaves Figures 2 and 3 at full resolution).
        let stride = if fig == Figure::Bode { 1 } else { out.stride };
        if st.drawn[i].0 == key && (st.drawn[i].1 == stride || st.drawn[i].1 == 1) {
            continue;
        }
        // The page's canvas where it is here, else a picture of our own to send.
        let target = st.targets.get(i).cloned().flatten();
        let (axes, own) = match &st.canvases[i] {
            Some(pair) => pair.clone(),
            None => match (
                OffscreenCanvas::new(w, h),
                target
                    .clone()
                    .map_or_else(|| OffscreenCanvas::new(w, h), Ok),
            ) {
                (Ok(a), Ok(c)) => (a, c),
                _ => continue,
            },
        };
        st.canvases[i] = Some((axes.clone(), own.clone()));
        let picture = target.clone().unwrap_or(own);
        for c in [&axes, &picture] {
            if c.width() != w || c.height() != h {
                c.set_width(w);
                c.set_height(h);
            }
        }
        let drew = if fig == Figure::Bode {
            // The frequency view's axes follow its curves: no static layer to keep.
            OffscreenBackend::opaque(&picture).is_some_and(|b| {
                let area = b.into_drawing_area();
                plot::draw_layer(&area, fig, out, sc, dpr, stale, Layer::All, None, view).is_ok()
            })
        } else {
            let wanted = plot::y_range(fig, out, sc, view);
            let y = if moving {
                let share = if live.is_some() {
                    plot::LIVE_SHARE
                } else {
                    plot::PREVIEW_SHARE
                };
                plot::moving_axis(st.statics[i].as_ref().map(|s| s.y), wanted, share)
            } else {
                wanted
            };
            let skey = format!("{}|{w}x{h}|{}", plot::static_key(fig, out, sc, y, view), crate::decimal::num(dpr));
            if st.statics[i].as_ref().is_none_or(|s| s.key != skey) {
                drop_static(&mut st.statics[i]);
                let drew = OffscreenBackend::opaque(&axes).is_some_and(|b| {
                    let area = b.into_drawing_area();
                    plot::draw_layer(&area, fig, out, sc, dpr, stale, Layer::Static, Some(y), view)
                        .is_ok()
                });
                st.statics[i] = drew
                    .then(|| axes.transfer_to_image_bitmap().ok())
                    .flatten()
                    .map(|image| Static {
                        key: skey,
                        image,
                        y,
                    });
            }
            st.statics[i].as_ref().is_some_and(|s| {
                OffscreenBackend::opaque(&picture).is_some_and(|b| {
                    b.copy_from(&s.image) && {
                        let area = b.into_drawing_area();
                        plot::draw_layer(&area, fig, out, sc, dpr, stale, Layer::Curves, Some(y), view)
                            .is_ok()
                    }
                })
            })
        };
        if target.is_some() {
            if drew {
                st.drawn[i] = (key, stride);
                st.placed.push(i);
            } else {
                st.drawn[i].0.clear();
                drop_static(&mut st.statics[i]);
            }
            continue;
        }
        match picture.transfer_to_image_bitmap() {
            Ok(b) if drew => {
                bitmaps.push((i as u32, b));
                st.drawn[i] = (key, stride);
            }
            // Drawn again next time, both layers.
            _ => {
                st.drawn[i].0.clear();
                drop_static(&mut st.statics[i]);
            }
        }
    }
    bitmaps
}
