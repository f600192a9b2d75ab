//! A plotters backend on an `OffscreenCanvas` in the engine's worker: the
//! drawing of plotters-canvas (which only takes a page's canvas element), with
//! text measured by the canvas and cached, never by inserting a styled span
//! into a page (slow, and blocked by the Content-Security-Policy).

use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontTransform,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Write;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{OffscreenCanvas, OffscreenCanvasRenderingContext2d, Path2d};

pub struct OffscreenBackend {
    size: (u32, u32),
    ctx: OffscreenCanvasRenderingContext2d,
    /// The style of the path being collected: consecutive lines of one style (a
    /// curve is thousands of them) are stroked once, not each.
    pending: Option<StrokeKey>,
    /// The collected path as SVG path data: one call into the canvas per curve,
    /// not two per segment (each call from wasm costs more than the segment).
    path: String,
}

/// A stroke style, compared without formatting it.
#[derive(PartialEq, Clone, Copy)]
struct StrokeKey {
    rgb: (u8, u8, u8),
    alpha: u64,
    width: u32,
}

impl StrokeKey {
    fn of(s: &impl BackendStyle) -> StrokeKey {
        let c = s.color();
        StrokeKey {
            rgb: c.rgb,
            alpha: c.alpha.to_bits(),
            width: s.stroke_width(),
        }
    }
}

#[derive(Debug)]
pub struct CanvasError(String);

impl std::fmt::Display for CanvasError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "canvas error: {}", self.0)
    }
}
impl std::error::Error for CanvasError {}

fn error_cast(e: JsValue) -> DrawingErrorKind<CanvasError> {
    DrawingErrorKind::DrawingError(CanvasError(format!("{e:?}")))
}

thread_local! {
    static TEXT_SIZES: RefCell<HashMap<(String, String), (u32, u32)>> = RefCell::new(HashMap::new());
}

fn color(c: BackendColor) -> String {
    let (r, g, b) = c.rgb;
    format!("rgba({r},{g},{b},{})", crate::decimal::num(c.alpha))
}

impl OffscreenBackend {
    /// On an opaque canvas: a plot's static layer covers it with white, and an
    /// opaque surface is cheaper to draw onto and composite. The options count at
    /// a canvas's first context only.
    pub fn opaque(canvas: &OffscreenCanvas) -> Option<OffscreenBackend> {
        let opts = crate::web::protocol::opaque_context_options();
        let ctx = canvas
            .get_context_with_context_options("2d", &opts)
            .ok()??
            .dyn_into()
            .ok()?;
        Some(Self::on(canvas, ctx))
    }

    /// Covers the canvas with an image of its size (a plot's cached static layer).
    pub fn copy_from(&self, layer: &web_sys::ImageBitmap) -> bool {
        self.ctx
            .draw_image_with_image_bitmap(layer, 0.0, 0.0)
            .is_ok()
    }

    fn on(canvas: &OffscreenCanvas, ctx: OffscreenCanvasRenderingContext2d) -> OffscreenBackend {
        OffscreenBackend {
            size: (canvas.width(), canvas.height()),
            ctx,
            pending: None,
            path: String::new(),
        }
    }

    fn line_style(&mut self, s: &impl BackendStyle) {
        self.flush();
        self.ctx.set_stroke_style_str(&color(s.color()));
        self.ctx.set_line_width(s.stroke_width() as f64);
    }

    /// Strokes the collected path, if any.
    fn flush(&mut self) {
        if self.pending.take().is_some() && !self.path.is_empty() {
            if let Ok(p) = Path2d::new_with_path_string(&self.path) {
                self.ctx.stroke_with_path(&p);
            }
        }
        self.path.clear();
    }

    /// Continues the collected path when `s` is its style, else starts one.
    fn stroke_into(&mut self, s: &impl BackendStyle) {
        let key = StrokeKey::of(s);
        if self.pending != Some(key) {
            self.flush();
            self.ctx.set_stroke_style_str(&color(s.color()));
            self.ctx.set_line_width(s.stroke_width() as f64);
            self.pending = Some(key);
        }
    }

    fn move_to(&mut self, x: f64, y: f64) {
        self.path.push('M');
        push_coord(&mut self.path, x);
        self.path.push(' ');
        push_coord(&mut self.path, y);
    }

    fn line_to(&mut self, x: f64, y: f64) {
        self.path.push('L');
        push_coord(&mut self.path, x);
        self.path.push(' ');
        push_coord(&mut self.path, y);
    }
}

/// Writes a path coordinate. Backend coordinates are whole pixels or pixel
/// centres (k/2): written digit by digit, which costs a fraction of float
/// formatting (a live frame writes tens of thousands of them); anything else
/// falls back to the shortest round-trip form.
fn push_coord(s: &mut String, v: f64) {
    let twice = v * 2.0;
    if twice.fract() != 0.0 || twice.abs() > 1e9 {
        let _ = write!(s, "{}", crate::decimal::num(v));
        return;
    }
    let twice = twice as i64;
    if twice < 0 {
        s.push('-');
    }
    let (whole, half) = (twice.unsigned_abs() / 2, twice.unsigned_abs() % 2 == 1);
    let mut digits = [0u8; 20];
    let mut n = 0;
    let mut w = whole;
    loop {
        digits[n] = b'0' + (w % 10) as u8;
        n += 1;
        w /= 10;
        if w == 0 {
            break;
        }
    }
    for d in digits[..n].iter().rev() {
        s.push(*d as char);
    }
    if half {
        s.push_str(".5");
    }
}

/// Horizontal and vertical lines on pixel centres, as plotters-canvas draws them.
fn on_pixels(a: BackendCoord, b: BackendCoord) -> ((f64, f64), (f64, f64)) {
    let (mut a, mut b) = ((a.0 as f64, a.1 as f64), (b.0 as f64, b.1 as f64));
    if a.0 == b.0 {
        a.0 -= 0.5;
        b.0 -= 0.5;
    }
    if a.1 == b.1 {
        a.1 -= 0.5;
        b.1 -= 0.5;
    }
    (a, b)
}

type DrawResult = Result<(), DrawingErrorKind<CanvasError>>;

impl DrawingBackend for OffscreenBackend {
    type ErrorType = CanvasError;
    fn get_size(&self) -> (u32, u32) {
        self.size
    }
    fn ensure_prepared(&mut self) -> DrawResult {
        Ok(())
    }
    fn present(&mut self) -> DrawResult {
        self.flush();
        Ok(())
    }
    fn draw_pixel(&mut self, p: BackendCoord, c: BackendColor) -> DrawResult {
        self.flush();
        if c.alpha > 0.0 {
            self.ctx.set_fill_style_str(&color(c));
            self.ctx.fill_rect(p.0 as f64, p.1 as f64, 1.0, 1.0);
        }
        Ok(())
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> DrawResult {
        if s.color().alpha > 0.0 {
            let (a, b) = on_pixels(a, b);
            self.stroke_into(s);
            self.move_to(a.0, a.1);
            self.line_to(b.0, b.1);
        }
        Ok(())
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> DrawResult {
        if s.color().alpha == 0.0 {
            return Ok(());
        }
        let (x, y, w, h) = (
            a.0 as f64,
            a.1 as f64,
            (b.0 - a.0) as f64,
            (b.1 - a.1) as f64,
        );
        self.flush();
        if fill {
            self.ctx.set_fill_style_str(&color(s.color()));
            self.ctx.fill_rect(x, y, w, h);
        } else {
            self.line_style(s);
            self.ctx.stroke_rect(x, y, w, h);
        }
        Ok(())
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> DrawResult {
        if s.color().alpha == 0.0 {
            return Ok(());
        }
        let mut path = path.into_iter();
        if let Some(p) = path.next() {
            self.stroke_into(s);
            self.move_to(p.0 as f64, p.1 as f64);
            // Backend points are whole pixels: a point equal to the last one, or
            // on the straight line on from it, adds nothing to the stroke. A
            // curve of two samples per pixel column loses most of its vertices
            // (less to write, parse and rasterise) and none of its pixels.
            let (mut last, mut held): (BackendCoord, Option<BackendCoord>) = (p, None);
            for p in path {
                if let Some(h) = held {
                    let d = |p: BackendCoord, q: BackendCoord| {
                        (q.0 as i64 - p.0 as i64, q.1 as i64 - p.1 as i64)
                    };
                    let (a, b) = (d(last, h), d(h, p));
                    let straight = a.0 * b.1 == a.1 * b.0 && a.0 * b.0 + a.1 * b.1 >= 0;
                    if p == h || straight {
                        if p != h {
                            held = Some(p);
                        }
                        continue;
                    }
                    self.line_to(h.0 as f64, h.1 as f64);
                    last = h;
                }
                if p != last {
                    held = Some(p);
                }
            }
            if let Some(h) = held {
                self.line_to(h.0 as f64, h.1 as f64);
            }
        }
        Ok(())
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        v: I,
        s: &S,
    ) -> DrawResult {
        if s.color().alpha == 0.0 {
            return Ok(());
        }
        let mut v = v.into_iter();
        self.flush();
        self.ctx.begin_path();
        if let Some(p) = v.next() {
            self.ctx.set_fill_style_str(&color(s.color()));
            self.ctx.move_to(p.0 as f64, p.1 as f64);
            for p in v {
                self.ctx.line_to(p.0 as f64, p.1 as f64);
            }
            self.ctx.close_path();
        }
        self.ctx.fill();
        Ok(())
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> DrawResult {
        if s.color().alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        if fill {
            self.ctx.set_fill_style_str(&color(s.color()));
        } else {
            self.line_style(s);
        }
        self.ctx.begin_path();
        self.ctx
            .arc(c.0 as f64, c.1 as f64, r as f64, 0.0, std::f64::consts::TAU)
            .map_err(error_cast)?;
        if fill {
            self.ctx.fill();
        } else {
            self.ctx.stroke();
        }
        Ok(())
    }
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> DrawResult {
        let c = style.color();
        if c.alpha == 0.0 {
            return Ok(());
        }
        self.flush();
        let turn = match style.transform() {
            FontTransform::None => 0.0,
            FontTransform::Rotate90 => 0.5,
            FontTransform::Rotate180 => 1.0,
            FontTransform::Rotate270 => 1.5,
        } * std::f64::consts::PI;
        let (mut x, mut y) = (pos.0 as f64, pos.1 as f64);
        if turn != 0.0 {
            self.ctx.save();
            self.ctx.translate(x, y).map_err(error_cast)?;
            self.ctx.rotate(turn).map_err(error_cast)?;
            (x, y) = (0.0, 0.0);
        }
        self.ctx.set_text_baseline(match style.anchor().v_pos {
            VPos::Top => "top",
            VPos::Center => "middle",
            VPos::Bottom => "bottom",
        });
        self.ctx.set_text_align(match style.anchor().h_pos {
            HPos::Left => "start",
            HPos::Right => "end",
            HPos::Center => "center",
        });
        self.ctx.set_fill_style_str(&color(c));
        self.ctx.set_font(&font(style));
        self.ctx.fill_text(text, x, y).map_err(error_cast)?;
        if turn != 0.0 {
            self.ctx.restore();
        }
        Ok(())
    }
    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<CanvasError>> {
        let key = (text.to_string(), font(style));
        if let Some(v) = TEXT_SIZES.with(|m| m.borrow().get(&key).copied()) {
            return Ok(v);
        }
        self.ctx.set_font(&key.1);
        let width = self
            .ctx
            .measure_text(text)
            .map(|m| m.width())
            .unwrap_or(0.0);
        let v = (width.ceil() as u32, (style.size() * 1.2).ceil() as u32);
        TEXT_SIZES.with(|m| {
            let mut m = m.borrow_mut();
            if m.len() > 20_000 {
                m.clear();
            }
            m.insert(key, v);
        });
        Ok(v)
    }
}

/// The CSS font string plotters' style names.
fn font<T: BackendTextStyle>(style: &T) -> String {
    format!(
        "{} {}px {}",
        style.style().as_str(),
        crate::decimal::num(style.size()),
        style.family().as_str()
    )
}
