//! The figures, drawn with plotters on any backend: the page's canvases
//! (plotters-canvas) and `ftc plot`'s SVG and PNG files use this same code.
//!
//! Long traces are decimated to a minimum and a maximum per pixel column, so
//! peaks survive and the drawing cost does not grow with the sample count.

use crate::decimal::exp;
use crate::error::{Error, ErrorKind, Result};
use crate::scenario::Scenario;
use crate::simulate::Outcome;
use plotters::coord::Shift;
use plotters::prelude::*;

mod axis;
mod bode;
pub use axis::{tick_label, Linear};
pub use bode::phase_axis;
pub mod sweep;
use bode::draw_bode;

pub use crate::figure::{clamp_view, Figure, View, ALL, NARROWEST, WHOLE};


const BLUE_: RGBColor = RGBColor(31, 102, 178);
const ORANGE_: RGBColor = RGBColor(214, 110, 20);
const GRAY_: RGBColor = RGBColor(120, 120, 120);
const FAULT_: RGBColor = RGBColor(190, 30, 45);

struct Curve<'a> {
    label: &'static str,
    data: &'a [f64],
    color: RGBColor,
    dashed: bool,
    /// An exact value between samples that the curve passes through: u2's right
    /// limit at the fault, (t_f, u2(t_f+)). The compensator's feedthrough makes u2
    /// jump there and decay within q's time constant, so the samples after t_f
    /// catch a fraction of the jump that depends on where t_f falls on the grid:
    /// a preview's step (every k-th sample) would show, and scale the axis to, a
    /// different peak at each position of a fault-time drag.
    event: Option<(f64, f64)>,
}

fn curves<'a>(fig: Figure, o: &'a Outcome, sc: &Scenario) -> (Vec<Curve<'a>>, &'static str) {
    let tr = &o.traces;
    let c = |label, data: &'a [f64], color, dashed| Curve {
        label,
        data,
        color,
        dashed,
        event: None,
    };
    // u2 just after the fault, in a run over the scenario's time (not a live window).
    // Not after the last sample (a fault within the last step of the horizon).
    let last = tr.t.last().copied().unwrap_or(f64::NEG_INFINITY);
    let jump = match (o.fault_time, o.metrics.u2_after_fault, o.span) {
        (Some(t), Some(u), None) if u.is_finite() && t <= last => Some((t, u)),
        _ => None,
    };
    let u2 = |label| Curve {
        event: jump,
        ..c(label, &tr.u2, BLUE_, false)
    };
    match fig {
        Figure::EstimatorNormal => (
            vec![
                c("d̂", &tr.d_hat_normal, BLUE_, false),
                c("G1u1", &tr.g1u1, ORANGE_, true),
            ],
            "estimate",
        ),
        Figure::EstimatorBroken => (
            vec![
                c("d̂", &tr.d_hat_broken, BLUE_, false),
                c("G1u1", &tr.g1u1, ORANGE_, true),
            ],
            "estimate",
        ),
        Figure::Output => (
            vec![
                c("y", &tr.y, BLUE_, false),
                c("G2u2", &tr.g2u2, ORANGE_, true),
            ],
            "output",
        ),
        Figure::Recovery => (
            vec![
                c("y nominal", &tr.y_nominal, GRAY_, false),
                c("y compensated", &tr.y, BLUE_, false),
                c("y uncompensated", &tr.y_uncompensated, ORANGE_, true),
            ],
            "output",
        ),
        Figure::Effort if sc.u2_limit.is_some() => (
            vec![
                u2("u2 commanded"),
                // The actuator applies the commanded u2 within ±U.
                Curve {
                    event: jump
                        .zip(sc.u2_limit.filter(|&l| l > 0.0))
                        .map(|((t, u), l)| (t, crate::sort::clamp(u, -l, l))),
                    ..c("u2 applied", &tr.u2_applied, ORANGE_, true)
                },
            ],
            "input u2",
        ),
        Figure::Effort => (vec![u2("u2")], "input u2"),
        // Drawn by draw_bode, from the outcome's frequency view.
        Figure::Bode => (Vec::new(), ""),
    }
}

/// Minimum and maximum of each of `columns` equal slices of the time axis, in
/// time order, so a line through them keeps every peak.
pub fn decimate(t: &[f64], y: &[f64], columns: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n == 0 {
        return Vec::new();
    }
    if columns == 0 || n <= 2 * columns {
        return (0..n).map(|k| (t[k], y[k])).collect();
    }
    let mut out = Vec::with_capacity(2 * columns + 2);
    let per = n as f64 / columns as f64;
    for c in 0..columns {
        let a = (c as f64 * per) as usize;
        let b = (((c + 1) as f64 * per) as usize).min(n);
        if a >= b {
            continue;
        }
        let (mut lo, mut hi) = (a, a);
        for k in a..b {
            if y[k] < y[lo] {
                lo = k;
            }
            if y[k] > y[hi] {
                hi = k;
            }
        }
        let (first, second) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[first], y[first]));
        if second != first {
            out.push((t[second], y[second]));
        }
    }
    out.push((t[n - 1], y[n - 1]));
    out
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = (hi - lo).max(1e-9 * hi.abs().max(lo.abs())).max(1e-12);
    let (lo, hi) = (lo - 0.06 * span, hi + 0.06 * span);
    // Outward to a multiple of a twentieth of a power of ten: small changes of
    // the data (dragging the fault time) leave the axes, and their cached
    // drawing, as they are.
    let unit = 10f64.powf((hi - lo).log10().floor()) / 20.0;
    if !(unit.is_finite() && unit > 0.0) {
        return (lo, hi);
    }
    ((lo / unit).floor() * unit, (hi / unit).ceil() * unit)
}

/// What a call of [`draw_layer`] draws: everything, or the static layer
/// (background, caption, axes, grid, labels) and the rest separately, so a
/// canvas whose axes did not change redraws only its curves on a cached copy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    All,
    Static,
    Curves,
}

/// What the static layer of `fig` depends on: equal keys, equal axes.
pub fn static_key(fig: Figure, o: &Outcome, sc: &Scenario, y: (f64, f64), view: View) -> String {
    let (t0, t_end) = viewed(o, sc, view);
    format!("{}|{}|{}|{}|{}", fig.key(), exp(t0), exp(t_end), exp(y.0), exp(y.1))
}

/// The y axis a figure's data asks for (padded, rounded outward): the data in
/// view, each line cut at the edges as it is drawn.
pub fn y_range(fig: Figure, o: &Outcome, sc: &Scenario, view: View) -> (f64, f64) {
    let span = viewed(o, sc, view);
    let (curves, _, times) = in_view(fig, o, sc, span);
    axis(&curves, times, span, view == WHOLE || o.span.is_some())
}

/// The y axis of `curves` over `span`: over their samples and jumps when the
/// span is the whole run (nothing to cut), else over their lines as cut.
fn axis(curves: &[Curve], times: &[f64], span: (f64, f64), whole: bool) -> (f64, f64) {
    if whole {
        return range(curves.iter().flat_map(|c| c.data.iter().chain(c.event.as_ref().map(|e| &e.1)).copied()));
    }
    let lines: Vec<Vec<(f64, f64)>> = curves.iter().map(|c| line(times, c, 0, span)).collect();
    range(lines.iter().flatten().map(|p| p.1))
}

/// A curve's polyline over [a, b]: its samples (decimated to `columns`), the
/// jump where it falls, cut at both edges. The jump is vertical: the value
/// before it is held from the sample before (a line between two samples is
/// drawn, not computed; a slope through the jump would rise before the fault).
fn line(times: &[f64], c: &Curve, columns: usize, span: (f64, f64)) -> Vec<(f64, f64)> {
    let mut pts = decimate(times, c.data, columns);
    if let Some(e) = c.event {
        let j = pts.partition_point(|p| p.0 <= e.0);
        pts.insert(j, e);
        if j > 0 && pts[j - 1].0 < e.0 {
            pts.insert(j, (e.0, pts[j - 1].1));
        }
    }
    clip(&mut pts, span);
    pts
}

/// The times a view shows.
fn viewed(o: &Outcome, sc: &Scenario, view: View) -> (f64, f64) {
    let (t0, t1) = time_span(o, sc);
    if o.span.is_some() || view == WHOLE {
        return (t0, t1);
    }
    let (a, b) = clamp_view(view);
    (t0 + a * (t1 - t0), t0 + b * (t1 - t0))
}

/// The figure's curves over the samples of [a, b] and one either side (the
/// line to each edge, which [`clip`] cuts there), with those samples' times.
fn in_view<'a>(fig: Figure, o: &'a Outcome, sc: &Scenario, (a, b): (f64, f64)) -> (Vec<Curve<'a>>, &'static str, &'a [f64]) {
    let t = &o.traces.t;
    let (mut curves, label) = curves(fig, o, sc);
    let shown = t.partition_point(|&x| x < a).saturating_sub(1)..(t.partition_point(|&x| x <= b) + 1).min(t.len());
    let times = &t[shown.clone()];
    // The jump point stays where it lies between the samples kept, outside the
    // view too: the line to an edge passes through it.
    let (first, last) = (times.first().copied().unwrap_or(a), times.last().copied().unwrap_or(b));
    for c in &mut curves {
        c.data = c.data.get(shown.clone()).unwrap_or(&[]);
        c.event = c.event.filter(|e| e.0 >= first && e.0 <= last);
    }
    (curves, label, times)
}

/// A polyline (in time order) cut to [a, b]: the points outside go, and the
/// segments that cross an edge end on it.
fn clip(pts: &mut Vec<(f64, f64)>, (a, b): (f64, f64)) {
    let to = |p: (f64, f64), q: (f64, f64), x: f64| {
        let s = if q.0 != p.0 { (x - p.0) / (q.0 - p.0) } else { 0.0 };
        (x, p.1 + s * (q.1 - p.1))
    };
    let inside = pts.partition_point(|p| p.0 < a);
    if inside > 0 && inside < pts.len() {
        let cut = to(pts[inside - 1], pts[inside], a);
        pts.drain(..inside - 1);
        pts[0] = cut;
    }
    let beyond = pts.partition_point(|p| p.0 <= b);
    if beyond > 0 && beyond < pts.len() {
        let cut = to(pts[beyond - 1], pts[beyond], b);
        pts.truncate(beyond + 1);
        pts[beyond] = cut;
    }
}

/// How much of a held axis a preview's data must span for the axis to stay.
pub const PREVIEW_SHARE: f64 = 0.25;
/// The same for a live frame, whose window scrolls past what made the axis.
pub const LIVE_SHARE: f64 = 0.6;

/// The y axis of a picture that moves (a preview, a live frame), given the axis
/// it holds and the one its data asks for (`wanted`): the held axis while the
/// data fits inside it and spans at least `share` of it; else the held one
/// grown to take the data with its headroom (a tenth of its span each side),
/// while the data spans `share` of that; else the data's own with its headroom.
/// So while an input moves an axis mostly grows (curves stay comparable from one
/// position to the next, and the cached drawing of the axes stays), and lets go
/// when the data shrinks well inside it; a full run takes its own.
pub fn moving_axis(held: Option<(f64, f64)>, wanted: (f64, f64), share: f64) -> (f64, f64) {
    let uses = |axis: (f64, f64)| {
        let span = axis.1 - axis.0;
        span > 0.0 && wanted.0 >= axis.0 && wanted.1 <= axis.1 && wanted.1 - wanted.0 >= share * span
    };
    let padded = with_headroom(wanted);
    match held {
        Some(h) if uses(h) => h,
        Some(h) if h.0.is_finite() && h.1.is_finite() => {
            let grown = (h.0.min(padded.0), h.1.max(padded.1));
            if uses(grown) {
                grown
            } else {
                padded
            }
        }
        _ => padded,
    }
}

/// `wanted` widened by a tenth of its span on each side, so that the data can
/// grow a little further (typing a coefficient up) before the axis changes again.
pub fn with_headroom(wanted: (f64, f64)) -> (f64, f64) {
    let pad = 0.1 * (wanted.1 - wanted.0);
    (wanted.0 - pad, wanted.1 + pad)
}

/// Every curve's value at the sample nearest the fraction `frac` of the `view`
/// shown of a time plot's axis, as lines: `t = 10.25 s`, then `y: 0.8127`, one per curve (the
/// page's hover readout; the samples are exact, so is each value).
pub fn readout(fig: Figure, o: &Outcome, sc: &Scenario, frac: f64, view: View) -> String {
    let tr = &o.traces;
    let (t0, t_end) = viewed(o, sc, view);
    let t = t0 + crate::sort::clamp(frac, 0.0, 1.0) * (t_end - t0);
    let n = tr.t.len();
    if n == 0 || fig == Figure::Bode {
        return String::new();
    }
    let i = tr.t.partition_point(|&v| v < t).min(n - 1);
    let k = if i > 0 && (tr.t[i - 1] - t).abs() < (tr.t[i] - t).abs() { i - 1 } else { i };
    let mut lines = vec![format!("t = {} s", crate::factored::short(tr.t[k]))];
    for c in curves(fig, o, sc).0 {
        if let Some(v) = c.data.get(k) {
            lines.push(format!("{}: {}", c.label, crate::factored::short(*v)));
        }
    }
    lines.join("\n")
}

/// The time axis: the run's span, or the live window's. A preview's last
/// sample may fall short of the full run's: its axis is the full run's, so the
/// picture (and its cached static layer) does not jump when it refines.
fn time_span(o: &Outcome, sc: &Scenario) -> (f64, f64) {
    let last = o.traces.t.last().copied().unwrap_or(1.0);
    let last = if o.stride > 1 {
        (sc.samples() - 1) as f64 * sc.dt
    } else {
        last
    };
    o.span.unwrap_or((0.0, last))
}

fn draw_error<E: std::error::Error>(e: E) -> Error {
    Error::new(ErrorKind::Format, format!("drawing failed: {e}"))
}

/// Draws `fig` on `area`. `scale` is the device-pixel ratio: fonts and lines
/// grow with it so a high-DPI canvas stays crisp at the same apparent size.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: Figure,
    o: &Outcome,
    sc: &Scenario,
    scale: f64,
    stale: bool,
) -> Result<()> {
    draw_layer(area, fig, o, sc, scale, stale, Layer::All, None, WHOLE)
}

/// [`draw`], one layer of it. The curves layer lays out the chart exactly as
/// the static one (the caption drawn transparent), so the two superpose.
/// `y` is the y axis to draw in (a held one, see [`moving_axis`]), else the data's;
/// `view` the share of the time axis shown.
///
/// Long because both layers must lay the chart out identically: one function draws the frame, axes, curves and legend in order for either.
#[allow(clippy::too_many_arguments)]
pub fn draw_layer<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: Figure,
    o: &Outcome,
    sc: &Scenario,
    scale: f64,
    stale: bool,
    layer: Layer,
    y: Option<(f64, f64)>,
    view: View,
) -> Result<()> {
    if fig == Figure::Bode {
        return draw_bode(area, o, scale, stale, layer);
    }
    let (t0, t_end) = viewed(o, sc, view);
    let t_end = t_end.max(t0 + 1e-9);
    let (curves, ylabel, times) = in_view(fig, o, sc, (t0, t_end));
    let statics = layer != Layer::Curves;
    if statics {
        area.fill(&WHITE).map_err(draw_error)?;
    }
    let px = |v: f64| (v * scale).round() as u32;
    let font = |size: f64| (FontFamily::SansSerif, size * scale).into_font();
    let (y0, y1) = y.unwrap_or_else(|| axis(&curves, times, (t0, t_end), view == WHOLE || o.span.is_some()));
    let caption = if statics {
        font(13.0).color(&BLACK)
    } else {
        font(13.0).color(&TRANSPARENT)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(fig.title(), caption)
        .margin(px(8.0))
        // The last time label is centred on the axis's end: room for its half.
        .margin_right(px(18.0))
        .x_label_area_size(px(34.0))
        .y_label_area_size(px(56.0))
        .build_cartesian_2d(Linear::new(t0..t_end), Linear::new(y0..y1))
        .map_err(draw_error)?;
    if statics {
        chart
            .configure_mesh()
            .x_desc(if o.span.is_some() {
                "t − now [s]"
            } else {
                "t [s]"
            })
            .y_desc(ylabel)
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .label_style(font(11.0))
            .axis_desc_style(font(11.0))
            .max_light_lines(1)
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(draw_error)?;
    }
    if layer == Layer::Static {
        return area.present().map_err(draw_error);
    }
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
    let width = px(1.6).max(1);
    let mut legend: Vec<(&str, RGBColor, bool)> = Vec::new();
    // Where the curves are, in the plotting area's pixels: the legend goes where they are not.
    let base = chart.plotting_area().get_base_pixel();
    let mut ink: Vec<(i32, i32)> = Vec::new();
    for c in &curves {
        let pts = line(times, c, columns, (t0, t_end));
        ink.extend(pts.iter().map(|&(t, v)| {
            let (x, y) = chart.plotting_area().map_coordinate(&(t, crate::sort::clamp(v, y0, y1)));
            (x - base.0, y - base.1)
        }));
        let style = c.color.stroke_width(width);
        let color = c.color;
        if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    pts,
                    px(6.0) as i32,
                    px(4.0) as i32,
                    style,
                ))
                .map_err(draw_error)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(draw_error)?;
        }
        legend.push((c.label, color, c.dashed));
    }
    let over_time = matches!(fig, Figure::Output | Figure::Recovery | Figure::Effort);
    // The actuator's limit ±U and, shaded, where it holds u2 there.
    if let (Figure::Effort, Some(u)) = (fig, sc.u2_limit) {
        for &(a, b) in &o.saturated {
            // At least a thousandth of the axis wide, and inside it; none out of view.
            if b < t0 || a > t_end {
                continue;
            }
            let (a, b) = (a.max(t0), b.max(a + (t_end - t0) * 1e-3).min(t_end));
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, y0), (b, y1)],
                    FAULT_.mix(0.12).filled(),
                )))
                .map_err(draw_error)?;
        }
        for level in [u, -u] {
            if level > y0 && level < y1 {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(t0, level), (t_end, level)],
                        px(5.0) as i32,
                        px(3.0) as i32,
                        GRAY_.stroke_width(px(1.0).max(1)),
                    ))
                    .map_err(draw_error)?;
            }
        }
        legend.push(("±U (shaded: saturated)", GRAY_, true));
    }
    // The fault time (fixed or found by the trigger) and the repair time, on
    // every figure over the fault run (Figures 2 and 3 have none).
    let detected = o.metrics.detection.as_ref().and_then(|d| d.detection_time);
    let marks = [
        (o.fault_time, "fault", FAULT_),
        (detected, "detected", RGBColor(120, 60, 170)),
        (
            sc.repair_time
                .filter(|&r| o.fault_time.is_some_and(|f| r > f)),
            "repair",
            RGBColor(30, 140, 60),
        ),
    ];
    for (at, label, color) in marks {
        let Some(t) = at.filter(|&t| over_time && t >= t0 && t <= t_end) else {
            continue;
        };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(t, y0), (t, y1)],
                px(3.0) as i32,
                px(3.0) as i32,
                color.stroke_width(px(1.0).max(1)),
            ))
            .map_err(draw_error)?;
        legend.push((label, color, true));
    }
    draw_legend(chart.plotting_area(), &legend, scale, &ink)?;
    if o.stride > 1 {
        // A preview while an input moves: never a coarser result without saying
        // so, stale or not (a preview that an error then froze is not refined).
        let note = if stale { "" } else { ", refining…" };
        area.draw_text(
            &format!("preview: 1 sample in {}{note}", o.stride),
            &font(11.0).color(&RGBColor(110, 110, 110)),
            (px(70.0) as i32, px(26.0) as i32),
        )
        .map_err(draw_error)?;
    }
    if stale {
        area.fill(&RGBColor(255, 255, 255).mix(0.55))
            .map_err(draw_error)?;
        area.draw_text(
            "stale: fix the input to update",
            &font(14.0).color(&FAULT_),
            (px(70.0) as i32, px(40.0) as i32),
        )
        .map_err(draw_error)?;
    }
    area.present().map_err(draw_error)?;
    Ok(())
}

/// The legend, measured through the backend (plotters' own legend measures
/// text through the page's DOM on wasm, one styled span per label), in the
/// corner of the plotting area that covers the fewest of the curves' points
/// (`ink`, in the area's pixels): upper right unless another corner covers
/// fewer than half as many, so it does not hop between corners as an input moves.
fn draw_legend<
    DB: DrawingBackend,
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
>(
    area: &DrawingArea<DB, plotters::coord::cartesian::Cartesian2d<X, Y>>,
    items: &[(&str, RGBColor, bool)],
    scale: f64,
    ink: &[(i32, i32)],
) -> Result<()> {
    let px = |v: f64| (v * scale).round() as i32;
    let style = (FontFamily::SansSerif, 11.0 * scale).into_font().color(&BLACK);
    let mut w = 0;
    let mut h = 0;
    for (label, _, _) in items {
        let (tw, th) = area.estimate_text_size(label, &style).map_err(draw_error)?;
        w = w.max(tw as i32);
        h = h.max(th as i32);
    }
    let line = px(20.0);
    let pad = px(6.0);
    let row = h + px(3.0);
    // As many rows as the plot's height holds, then another column (a short
    // panel, such as a compact widget's frequency view, would overflow).
    let (aw, ah) = area.dim_in_pixel();
    let fit = ((ah as i32 - 2 * pad - px(12.0)) / row.max(1)).max(1) as usize;
    let columns = items.len().div_ceil(fit).max(1);
    let rows = items.len().div_ceil(columns).max(1);
    let column_w = line + pad + w + pad;
    let box_w = pad + column_w * columns as i32;
    let box_h = pad * 2 + row * rows as i32;
    let (right, bottom) = (aw as i32 - box_w - px(6.0), ah as i32 - box_h - px(6.0));
    let covered = |(x0, y0): (i32, i32)| {
        ink.iter()
            .filter(|&&(x, y)| x >= x0 && x <= x0 + box_w && y >= y0 && y <= y0 + box_h)
            .count()
    };
    let corners = [(right, px(6.0)), (px(6.0), px(6.0)), (right, bottom), (px(6.0), bottom)];
    let upper_right = covered(corners[0]);
    let (x0, y0) = corners[1..]
        .iter()
        .map(|&c| (covered(c), c))
        .min_by_key(|&(n, _)| n)
        .filter(|&(n, _)| 2 * n < upper_right)
        .map_or(corners[0], |(_, c)| c);
    let canvas = area.strip_coord_spec();
    canvas
        .draw(&Rectangle::new(
            [(x0, y0), (x0 + box_w, y0 + box_h)],
            WHITE.mix(0.88).filled(),
        ))
        .map_err(draw_error)?;
    canvas
        .draw(&Rectangle::new(
            [(x0, y0), (x0 + box_w, y0 + box_h)],
            RGBColor(200, 200, 200),
        ))
        .map_err(draw_error)?;
    for (i, (label, color, dashed)) in items.iter().enumerate() {
        let y = y0 + pad + row * (i % rows) as i32 + h / 2;
        let xl = x0 + pad + column_w * (i / rows) as i32;
        let stroke = color.stroke_width(px(2.0).max(1) as u32);
        if *dashed {
            let seg = line / 3;
            canvas
                .draw(&PathElement::new(vec![(xl, y), (xl + seg, y)], stroke))
                .map_err(draw_error)?;
            canvas
                .draw(&PathElement::new(
                    vec![(xl + 2 * seg, y), (xl + line, y)],
                    stroke,
                ))
                .map_err(draw_error)?;
        } else {
            canvas
                .draw(&PathElement::new(vec![(xl, y), (xl + line, y)], stroke))
                .map_err(draw_error)?;
        }
        canvas
            .draw(&Text::new(
                label.to_string(),
                (xl + line + pad, y - h / 2),
                style.clone(),
            ))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Gives plotters the font of the native figures (the files, Jupyter's SVG).
#[cfg(not(target_arch = "wasm32"))]
pub fn register_font() {
    use std::sync::Once;
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../www/fonts/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// `ftc plot --sweep`: a sweep's figure as an SVG or PNG file, 900×520 pixels.
#[cfg(not(target_arch = "wasm32"))]
pub fn write_sweep_file(t: &crate::sweep::table::Table, kind: sweep::Kind, metric: Option<&str>, format: &str, path: &str) -> Result<()> {
    register_font();
    let size = (900, 520);
    match format {
        "svg" => sweep::draw_sweep(&SVGBackend::new(path, size).into_drawing_area(), t, kind, metric),
        "png" => sweep::draw_sweep(&BitMapBackend::new(path, size).into_drawing_area(), t, kind, metric),
        f => Err(Error::new(ErrorKind::Format, format!("unknown format '{f}': use svg or png")).in_field("format")),
    }
}

/// A figure as SVG text (Jupyter's `_repr_svg_`), drawn as `write_file` draws it.
#[cfg(not(target_arch = "wasm32"))]
pub fn svg_string(o: &Outcome, sc: &Scenario, number: u32) -> Result<String> {
    register_font();
    let fig = Figure::from_number(number).ok_or_else(|| {
        Error::new(ErrorKind::Format, format!("there is no figure {number}: use 2 to 7")).in_field("figure")
    })?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (900, 420)).into_drawing_area();
        draw(&root, fig, o, sc, 1.0, false)?;
    }
    Ok(text)
}

/// `ftc plot`: one figure as an SVG or PNG file, 900×420 pixels.
#[cfg(not(target_arch = "wasm32"))]
pub fn write_file(o: &Outcome, sc: &Scenario, number: u32, format: &str, path: &str) -> Result<()> {
    register_font();
    let fig = Figure::from_number(number).ok_or_else(|| {
        Error::new(
            ErrorKind::Format,
            format!(
                "there is no figure {number}: use 2, 3, 4 (the paper's), 5 (recovery), 6 (u2) or 7 (frequency view)"
            ),
        )
        .in_field("figure")
    })?;
    let size = (900, 420);
    match format {
        "svg" => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(&root, fig, o, sc, 1.0, false)
        }
        "png" => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(&root, fig, o, sc, 1.0, false)
        }
        f => Err(Error::new(
            ErrorKind::Format,
            format!("unknown format '{f}': use svg or png"),
        )
        .in_field("format")),
    }
}
