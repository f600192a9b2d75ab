//! The sweep view's work in a worker: checking its fields, running points
//! (in the page's pool of workers), drawing its figure and opening a point
//! (in the engine's worker). A point is [`Sweep::run_point`], as in
//! `ftc sweep`: each value is the single run's, to the bit.

use super::canvas::OffscreenBackend;
use crate::web::protocol::{Attached, Reply, SweepAsk, Texts};
use crate::plot::sweep::draw_map;
use crate::sweep::{error_text, view, Cache, Sweep};
use plotters::prelude::IntoDrawingArea;
use std::cell::RefCell;
use web_sys::OffscreenCanvas;

thread_local! {
    /// The last sweep asked for, built, with the design its points reuse.
    static CURRENT: RefCell<Option<(SweepAsk, Sweep, Cache)>> = const { RefCell::new(None) };
}

/// Runs `f` on the sweep of `ask`, built once while the asks are the same.
fn with_sweep<R>(ask: &SweepAsk, f: impl FnOnce(&Sweep, &mut Cache) -> R) -> Result<R, String> {
    CURRENT.with(|c| {
        let mut c = c.borrow_mut();
        if c.as_ref().is_none_or(|(a, _, _)| a != ask) {
            *c = None;
            let s = view::plan(&ask.texts, &ask.x, &ask.y, &ask.metric)
                .map_err(|e| e.first().map(|e| e.to_string()).unwrap_or_default())?;
            *c = Some((ask.clone(), s, Cache::default()));
        }
        let (_, s, cache) = c.as_mut().ok_or_else(String::new)?;
        Ok(f(s, cache))
    })
}

/// Checks the view's fields; the sweep built is kept, so the figures and
/// clicks that follow do not design its base again.
pub(super) fn plan(handle: u32, ask: &SweepAsk) -> Reply {
    let shape = view::plan(&ask.texts, &ask.x, &ask.y, &ask.metric).map(|s| {
        let shape = view::shape(&s);
        CURRENT.with(|c| *c.borrow_mut() = Some((ask.clone(), s, Cache::default())));
        shape
    });
    Reply::SweepPlan { handle, shape }
}

/// Runs points `start..end`, each answered as it is done (`send`): the page's
/// watchdog gives every point the engine's budget from the previous one's answer.
pub(super) fn points(ask: &SweepAsk, start: u64, end: u64, send: impl Fn(Reply)) {
    let ran = with_sweep(ask, |s, cache| {
        for i in start..end.min(s.points()) {
            let row = s.run_point(i, cache);
            let value = match row.error {
                Some(e) => Err(error_text(&e)),
                None => Ok(row.values.first().copied().flatten()),
            };
            send(Reply::SweepPoints { start: i, values: vec![value] });
        }
    });
    // A sweep that does not build fails each of its points with the reason.
    if let Err(e) = ran {
        send(Reply::SweepPoints { start, values: (start..end).map(|_| Err(e.clone())).collect() });
    }
}

pub(super) fn draw(handle: u32, ask: &SweepAsk, values: &[Option<f64>], w: u32, h: u32) -> (Reply, Attached) {
    let drawn = with_sweep(ask, |s, _| {
        let table = view::table(s, values);
        let canvas = OffscreenCanvas::new(w.clamp(200, 4096), h.clamp(150, 4096)).map_err(|_| "no canvas".to_string())?;
        let backend = OffscreenBackend::opaque(&canvas).ok_or("no 2d context")?;
        let n = s.axes.len();
        let frame = draw_map(&backend.into_drawing_area(), &table, &[0, 1][..n.min(2)], n, n >= 2).map_err(|e| e.message)?;
        let bitmap = canvas.transfer_to_image_bitmap().map_err(|_| "no picture".to_string())?;
        Ok((frame, bitmap))
    })
    .and_then(|r| r);
    match drawn {
        Ok((frame, bitmap)) => (
            Reply::SweepDraw { handle, frame: Some(frame), error: None },
            Attached { bitmaps: vec![(0, bitmap)], ..Attached::default() },
        ),
        Err(e) => (Reply::SweepDraw { handle, frame: None, error: Some(e) }, Attached::default()),
    }
}

pub(super) fn open(handle: u32, ask: &SweepAsk, index: u64) -> Reply {
    let texts: Option<Texts> = with_sweep(ask, |s, _| s.scenario(index).ok())
        .ok()
        .flatten()
        .map(|sc| crate::scenario::FIELDS.iter().map(|f| (f.to_string(), sc.get(f))).collect());
    Reply::SweepOpen { handle, texts }
}
