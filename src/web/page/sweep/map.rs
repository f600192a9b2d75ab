//! The sweep's map: its figure, drawn by the engine's worker with the values
//! so far (at most every `DRAW_EVERY_MS` while points arrive), the point
//! under the pointer, and a click that opens a point's scenario.

use super::*;

/// Asks for the figure with the values so far: at once when none is in
/// flight and the last is `DRAW_EVERY_MS` old (or the sweep is done), else
/// once that holds.
pub(super) fn request_draw() {
    let Some(v) = view() else { return };
    let now = perf_now();
    let ask = RUN.with(|r| {
        let mut r = r.borrow_mut();
        let run = r.as_mut()?;
        if run.draw_in_flight || run.draw_waiting {
            run.draw_owed = true;
            return None;
        }
        // At least twice the last figure's own time apart: a large map must not
        // keep the engine's worker drawing while edits wait behind it.
        let wait = DRAW_EVERY_MS.max(2.0 * run.draw_ms) - (now - run.last_draw);
        if wait > 0.0 && run.done < run.shape.points() {
            run.draw_waiting = true;
            let cb = super::once(|| {
                RUN.with(|r| r.borrow_mut().as_mut().map(|run| run.draw_waiting = false));
                request_draw();
            });
            if let Some(w) = web_sys::window() {
                let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), wait.ceil() as i32);
            }
            return None;
        }
        run.draw_in_flight = true;
        run.draw_owed = false;
        run.last_draw = now;
        run.drawn_done = run.done;
        Some((run.ask.clone(), run.values.clone()))
    });
    let Some((ask, values)) = ask else { return };
    let w = v.canvas.parent_element().map_or(640, |p| p.client_width()).max(300) as u32;
    let req = Request::SweepDraw { handle: v.id as u32, ask, values, w, h: 360 };
    let seq = engine::post(&req);
    RUN.with(|r| {
        if let Some(run) = r.borrow_mut().as_mut() {
            run.draw_in_flight = seq.is_some();
            run.draw_seq = seq.unwrap_or(0);
        }
    });
}

pub(super) fn on_drawn(frame: Option<Frame>, error: Option<String>, att: Attached) {
    let Some(v) = view() else { return };
    if let Some((_, bitmap)) = att.bitmaps.into_iter().next() {
        v.canvas.set_width(bitmap.width());
        v.canvas.set_height(bitmap.height());
        if let Some(ctx) = v
            .canvas
            .get_context("2d")
            .ok()
            .flatten()
            .and_then(|c| c.dyn_into::<web_sys::CanvasRenderingContext2d>().ok())
        {
            let _ = ctx.draw_image_with_image_bitmap(&bitmap, 0.0, 0.0);
        }
        bitmap.close();
    }
    if let Some(f) = &frame {
        // Where the data went, in the canvas's pixels (for tests and pages that click).
        let [l, t, r, b] = f.px;
        v.canvas.set_attribute("data-frame", &format!("{l} {t} {r} {b}")).ok();
    }
    match error.filter(|_| frame.is_none()) {
        Some(e) => v.readout.set_text_content(Some(&format!("{NOTHING_YET}{e}"))),
        // A figure replaces what an earlier, empty one said.
        None if v.readout.text_content().is_some_and(|t| t.starts_with(NOTHING_YET)) => v.readout.set_text_content(None),
        None => {}
    }
    let owed = RUN.with(|r| {
        let mut r = r.borrow_mut();
        let Some(run) = r.as_mut() else { return false };
        if frame.is_some() {
            run.frame = frame;
            // How many points the figure shows (tests wait for all of them).
            v.section.set_attribute("data-sweep-drawn", &run.drawn_done.to_string()).ok();
        }
        run.draw_in_flight = false;
        run.draw_ms = perf_now() - run.last_draw;
        run.draw_owed
    });
    if owed {
        request_draw();
    }
}

/// The point under the pointer, from where the figure put its data.
pub(super) fn point_under(e: &web_sys::MouseEvent) -> Option<u64> {
    let v = view()?;
    let r = v.canvas.get_bounding_client_rect();
    let scale = v.canvas.width() as f64 / r.width().max(1.0);
    let (px, py) = ((e.client_x() as f64 - r.left()) * scale, (e.client_y() as f64 - r.top()) * scale);
    RUN.with(|run| {
        let run = run.borrow();
        let run = run.as_ref()?;
        let f = run.frame?;
        let [l, t, rt, b] = f.px.map(f64::from);
        if px < l || px > rt || py < t || py > b {
            return None;
        }
        let at = |(lo, hi, log): (f64, f64, bool), frac: f64| {
            if log && lo > 0.0 && hi > 0.0 {
                (lo.ln() + (hi.ln() - lo.ln()) * frac).exp()
            } else {
                lo + (hi - lo) * frac
            }
        };
        let x = at(f.x, (px - l) / (rt - l).max(1.0));
        let y = at(f.y, (b - py) / (b - t).max(1.0));
        view::point_at(&run.shape, x, y, (f.x.2, f.y.2))
    })
}

/// Says the point's coordinates and value under the figure.
pub(super) fn say_point(i: u64, prefix: &str) {
    let Some(v) = view() else { return };
    let line = RUN.with(|r| {
        let r = r.borrow();
        let run = r.as_ref()?;
        let coords: Vec<String> = run
            .shape
            .axes
            .iter()
            .zip(run.shape.coords(i))
            .map(|((name, _), x)| format!("{name} = {}", crate::summary::fmt(x)))
            .collect();
        let value = match run.values.get(i as usize).copied().flatten() {
            Some(x) => crate::summary::fmt(x),
            None => match run.failed.iter().find(|(j, _)| *j == i) {
                Some((_, e)) => format!("failed: {e}"),
                None => "not run".into(),
            },
        };
        Some(format!("{prefix}{}: {} = {value}", coords.join(", "), run.ask.metric))
    });
    if let Some(line) = line {
        v.readout.set_text_content(Some(&line));
    }
}

pub(super) fn open_point(i: u64) {
    let Some(v) = view() else { return };
    let ask = RUN.with(|r| r.borrow().as_ref().map(|run| run.ask.clone()));
    let Some(ask) = ask else { return };
    say_point(i, "Opened ");
    engine::post(&Request::SweepOpen { handle: v.id as u32, ask, index: i });
}
