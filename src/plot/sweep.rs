//! A sweep's figures on any backend: lines over one axis, a heatmap over two
//! with the goal's boundary drawn between the cells that meet it and those
//! that do not, and the ROC curve of a threshold summarised over seeds.

use super::{draw_error, tick_label, Linear, BLUE_, GRAY_};
use crate::error::{Error, ErrorKind, Result};
use crate::sweep::table::{is_geometric, Table};
use plotters::coord::Shift;
use plotters::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Lines,
    Heatmap,
    Roc,
}

impl Kind {
    pub fn parse(s: &str) -> Option<Kind> {
        match s {
            "lines" => Some(Kind::Lines),
            "heatmap" => Some(Kind::Heatmap),
            "roc" => Some(Kind::Roc),
            _ => None,
        }
    }
    /// What a table draws as when no kind is asked for.
    pub fn default_for(t: &Table) -> Kind {
        if t.is_roc() && t.axes().len() == 1 {
            Kind::Roc
        } else if t.axes().len() >= 2 {
            Kind::Heatmap
        } else {
            Kind::Lines
        }
    }
}

fn fail(msg: String) -> Error {
    Error::new(ErrorKind::Format, msg).in_field("sweep")
}

/// A colour from dark blue through green to yellow (viridis' ends and middle).
fn ramp(x: f64) -> RGBColor {
    let stops = [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let x = crate::sort::clamp(x, 0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges around each value: midpoints (geometric on a log axis).
fn edges(v: &[f64], log: bool) -> Vec<f64> {
    let mid = |a: f64, b: f64| if log { (a * b).sqrt() } else { (a + b) / 2.0 };
    let mut e = Vec::with_capacity(v.len() + 1);
    if v.len() == 1 {
        let w = if v[0] == 0.0 { 0.5 } else { v[0].abs() * 0.1 };
        return if log { vec![v[0] / 1.25, v[0] * 1.25] } else { vec![v[0] - w, v[0] + w] };
    }
    let first = if log { v[0] * v[0] / mid(v[0], v[1]) } else { 2.0 * v[0] - mid(v[0], v[1]) };
    e.push(first);
    for w in v.windows(2) {
        e.push(mid(w[0], w[1]));
    }
    let n = v.len();
    e.push(if log { v[n - 1] * v[n - 1] / mid(v[n - 2], v[n - 1]) } else { 2.0 * v[n - 1] - mid(v[n - 2], v[n - 1]) });
    e
}

/// How many ticks an axis asks for: on a log axis drawn in decades, one per
/// decade (plotters then takes whole decades, labelled 0.001, 0.01, …).
pub(super) fn labels(lo: f64, hi: f64, log: bool) -> usize {
    if log && hi - lo >= 1.0 {
        (hi - lo).floor() as usize + 1
    } else {
        10
    }
}

fn span(v: &[f64]) -> (f64, f64) {
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if !(hi > lo) {
        let w = lo.abs().max(1.0) * 0.05;
        (lo - w, hi + w)
    } else {
        let pad = (hi - lo) * 0.05;
        (lo - pad, hi + pad)
    }
}

pub use crate::sweep::view::Frame;

fn frame_of<DB: DrawingBackend, X: Ranged, Y: Ranged>(chart: &ChartContext<DB, Cartesian2d<X, Y>>, x: (f64, f64, bool), y: (f64, f64, bool)) -> Frame {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    Frame { px: [xr.start, yr.start, xr.end, yr.end], x, y }
}

/// Draws `kind` of the table's `metric` column on `area`.
pub fn draw_sweep<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Table, kind: Kind, metric: Option<&str>) -> Result<()> {
    draw_sweep_framed(area, t, kind, metric).map(|_| ())
}

/// [`draw_sweep`], saying where the data went.
pub fn draw_sweep_framed<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Table, kind: Kind, metric: Option<&str>) -> Result<Frame> {
    match kind {
        Kind::Roc => {
            area.fill(&WHITE).map_err(draw_error)?;
            draw_roc(area, t)
        }
        _ => draw_file(area, t, kind == Kind::Heatmap, metric),
    }
}

/// The metric column `metric` names (or the first metric), read off a file.
fn metric_column(t: &Table, metric: Option<&str>) -> Result<usize> {
    match metric {
        Some(m) => t
            .column(m)
            .or_else(|| t.column(&format!("{m}_mean")))
            .ok_or_else(|| fail(format!("the file has no column '{m}': its columns are {}", t.columns.join(", ")))),
        None => t.metrics().first().copied().ok_or_else(|| fail("the file has no metric column to draw".into())),
    }
}

/// The figure of a file: its axes and metric found by their names.
fn draw_file<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Table, heatmap: bool, metric: Option<&str>) -> Result<Frame> {
    let col = metric_column(t, metric)?;
    draw_map(area, t, &t.axes(), col, heatmap)
}

/// Column `metric_col` of the table over its axis columns `axes`: lines over
/// the first, or a heatmap over the first two (`heatmap`).
///
/// Long because lines and heatmap share the axes and the legend.
pub fn draw_map<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Table, axes: &[usize], metric_col: usize, heatmap: bool) -> Result<Frame> {
    let frame;
    area.fill(&WHITE).map_err(draw_error)?;
    let font = |size: f64| (FontFamily::SansSerif, size).into_font();
    let name = t.columns.get(metric_col).cloned().unwrap_or_default();
    {
        if !heatmap {
            let x = *axes.first().ok_or_else(|| fail("the file has no axis column".into()))?;
            let mut pts: Vec<(f64, f64)> = t.rows.iter().filter_map(|r| Some((r[x]?, r[metric_col]?))).collect();
            if pts.is_empty() {
                return Err(fail(format!("'{name}' has no value at any point: a metric of a detector, noise or a trigger needs that part in the scenario")));
            }
            crate::sort::sort_by(&mut pts, |a, b| a.0.total_cmp(&b.0));
            let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
            let (y0, y1) = span(&ys);
            let title = format!("{name} over {}", t.columns[x]);
            let mut builder = ChartBuilder::on(area);
            builder.caption(title, font(13.0)).margin(8).margin_right(18).x_label_area_size(34).y_label_area_size(56);
            let xl = t.columns[x].clone();
            // A geometric axis in decades on the linear chart, as the heatmap's.
            let log = is_geometric(&t.distinct(x));
            let scaled = |v: f64| if log { v.log10() } else { v };
            let (a, b) = if log { (xs[0].log10(), xs[xs.len() - 1].log10()) } else { span(&xs) };
            let pts: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (scaled(x), y)).collect();
            let mut chart = builder.build_cartesian_2d(Linear::new(a..b), Linear::new(y0..y1)).map_err(draw_error)?;
            let unscaled = |v: f64| if log { 10f64.powf(v) } else { v };
            frame = frame_of(&chart, (unscaled(a), unscaled(b), log), (y0, y1, false));
            let xlabel = |v: &f64| tick_label(&unscaled(*v));
            chart
                .configure_mesh()
                .x_desc(xl)
                .y_desc(name.clone())
                .x_labels(labels(a, b, log))
                .x_label_formatter(&xlabel)
                .y_label_formatter(&tick_label)
                .label_style(font(11.0))
                .max_light_lines(1)
                .light_line_style(RGBColor(238, 238, 238))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()
                .map_err(draw_error)?;
            chart.draw_series(LineSeries::new(pts.clone(), BLUE_.stroke_width(2))).map_err(draw_error)?;
            for &p in &pts {
                area.draw(&Circle::new(chart.backend_coord(&p), 2, BLUE_.filled())).map_err(draw_error)?;
            }
        } else {
            if axes.len() < 2 {
                return Err(fail("a heatmap needs two axes: the file has fewer".into()));
            }
            let (xc, yc) = (axes[0], axes[1]);
            // In increasing order, whatever the order of a list axis.
            let (mut xv, mut yv) = (t.distinct(xc), t.distinct(yc));
            crate::sort::sort_by(&mut xv, f64::total_cmp);
            crate::sort::sort_by(&mut yv, f64::total_cmp);
            let (xlog, ylog) = (is_geometric(&xv), is_geometric(&yv));
            // A log axis is drawn in decades (log10 of the value) on a linear
            // chart, its ticks labelled with the values: one chart type for
            // every pair of scales (each pair of plotters' coordinate types
            // costs the page's wasm its own copy of the chart's code).
            let scaled = |v: f64, log: bool| if log { v.log10() } else { v };
            let (xe, ye): (Vec<f64>, Vec<f64>) = (
                edges(&xv, xlog).into_iter().map(|v| scaled(v, xlog)).collect(),
                edges(&yv, ylog).into_iter().map(|v| scaled(v, ylog)).collect(),
            );
            let (xr, yr) = ((xe[0], xe[xe.len() - 1]), (ye[0], ye[ye.len() - 1]));
            let unscaled = |v: f64, log: bool| if log { 10f64.powf(v) } else { v };
            let vals: Vec<f64> = t.rows.iter().filter_map(|r| r[metric_col]).collect();
            if vals.is_empty() {
                return Err(fail(format!("'{name}' has no value at any point: a metric of a detector, noise or a trigger needs that part in the scenario")));
            }
            let (lo, hi) = vals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let goal = t.column("goal_met");
            let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0.saturating_sub(90));
            let title = format!("{name} over {} × {}{}", t.columns[xc], t.columns[yc], if goal.is_some() { " (black line: the goal's boundary)" } else { "" });
            let cell = |i: usize, j: usize| [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])];
            let index = |v: f64, of: &[f64]| of.iter().position(|&x| x == v);
            // met[i][j]: the goal at (x_i, y_j), where a row holds it.
            let mut met = vec![vec![None; yv.len()]; xv.len()];
            let mut color = vec![vec![None; yv.len()]; xv.len()];
            for r in &t.rows {
                if let (Some(x), Some(y)) = (r[xc].and_then(|v| index(v, &xv)), r[yc].and_then(|v| index(v, &yv))) {
                    color[x][y] = r[metric_col];
                    met[x][y] = goal.and_then(|g| r[g]).map(|m| m == 1.0);
                }
            }
            let mut builder = ChartBuilder::on(&plot);
            builder.caption(title, font(13.0)).margin(8).x_label_area_size(34).y_label_area_size(56);
            let mut chart = builder.build_cartesian_2d(Linear::new(xr.0..xr.1), Linear::new(yr.0..yr.1)).map_err(draw_error)?;
            frame = frame_of(&chart, (unscaled(xr.0, xlog), unscaled(xr.1, xlog), xlog), (unscaled(yr.0, ylog), unscaled(yr.1, ylog), ylog));
            let xlabel = |v: &f64| tick_label(&unscaled(*v, xlog));
            let ylabel = |v: &f64| tick_label(&unscaled(*v, ylog));
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(labels(xr.0, xr.1, xlog))
                .y_labels(labels(yr.0, yr.1, ylog))
                .x_label_formatter(&xlabel)
                .y_label_formatter(&ylabel)
                .x_desc(t.columns[xc].clone())
                .y_desc(t.columns[yc].clone())
                .label_style(font(11.0))
                .draw()
                .map_err(draw_error)?;
            // Cells and the boundary in the backend's pixels, drawn as the colour
            // bar is: the chart's own series types would each cost the page's
            // wasm a copy of plotters' series code.
            let px = |x: f64, y: f64| chart.backend_coord(&(x, y));
            for i in 0..xv.len() {
                for j in 0..yv.len() {
                    let c = match color[i][j] {
                        Some(v) => ramp(if hi > lo { (v - lo) / (hi - lo) } else { 0.5 }).filled(),
                        // A failed point (or one still running): grey.
                        None => RGBColor(200, 200, 200).filled(),
                    };
                    let [(x0, y0), (x1, y1)] = cell(i, j);
                    area.draw(&Rectangle::new([px(x0, y1), px(x1, y0)], c)).map_err(draw_error)?;
                }
            }
            // The goal's boundary: the cell edges between a met and an unmet point.
            let line = BLACK.stroke_width(2);
            for i in 0..xv.len() {
                for j in 0..yv.len() {
                    if let Some(m) = met[i][j] {
                        if i + 1 < xv.len() && met[i + 1][j].is_some_and(|n| n != m) {
                            area.draw(&PathElement::new(vec![px(xe[i + 1], ye[j]), px(xe[i + 1], ye[j + 1])], line)).map_err(draw_error)?;
                        }
                        if j + 1 < yv.len() && met[i][j + 1].is_some_and(|n| n != m) {
                            area.draw(&PathElement::new(vec![px(xe[i], ye[j + 1]), px(xe[i + 1], ye[j + 1])], line)).map_err(draw_error)?;
                        }
                    }
                }
            }
            // The colour bar, from the smallest value at the bottom to the largest.
            let (_, bh) = bar.dim_in_pixel();
            let (top, bottom) = (40i32, bh as i32 - 40);
            for k in 0..(bottom - top).max(1) {
                let f = 1.0 - k as f64 / (bottom - top).max(1) as f64;
                bar.draw(&Rectangle::new([(10, top + k), (28, top + k + 1)], ramp(f).filled())).map_err(draw_error)?;
            }
            let label = |v: f64| tick_label(&v);
            bar.draw(&Text::new(label(hi), (32, top - 6), font(10.0))).map_err(draw_error)?;
            bar.draw(&Text::new(label(lo), (32, bottom - 6), font(10.0))).map_err(draw_error)?;
        }
    }
    area.present().map_err(draw_error)?;
    Ok(frame)
}

/// The ROC curve of a summary with a detector: its own function, so a caller
/// that draws only maps (the page) carries none of it.
fn draw_roc<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Table) -> Result<Frame> {
    let font = |size: f64| (FontFamily::SansSerif, size).into_font();
    let (fa, pd) = match (t.column("false_alarm_probability"), t.column("detection_probability")) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(fail("an ROC needs a summary with a detector: ftc sweep --over detect_threshold=… --over noise_seed=1:1000 --summarise noise_seed".into())),
    };
    let mut pts: Vec<(f64, f64)> = t.rows.iter().filter_map(|r| Some((r[fa]?, r[pd]?))).collect();
    crate::sort::sort_by(&mut pts, |a, b| a.0.total_cmp(&b.0));
    let mut chart = ChartBuilder::on(area)
        .caption("ROC: detection against false alarms over the threshold", font(13.0))
        .margin(8)
        .margin_right(18)
        .x_label_area_size(34)
        .y_label_area_size(56)
        .build_cartesian_2d(Linear::new(0.0..1.0), Linear::new(0.0..1.0))
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .x_desc("P(false alarm before the fault)")
        .y_desc("P(fault detected)")
        .max_light_lines(1)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .label_style(font(11.0))
        .axis_desc_style(font(11.0))
        .draw()
        .map_err(draw_error)?;
    chart
        .draw_series(LineSeries::new(vec![(0.0, 0.0), (1.0, 1.0)], GRAY_.stroke_width(1)))
        .map_err(draw_error)?;
    chart.draw_series(LineSeries::new(pts.clone(), BLUE_.stroke_width(2))).map_err(draw_error)?;
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE_.filled())))
        .map_err(draw_error)?;
    area.present().map_err(draw_error)?;
    Ok(Frame::default())
}
