//! The frequency view's drawing (src/freq.rs computes it): magnitude over
//! phase on a logarithmic ω axis, with r1's frequency marked.

use super::*;

const BODE_COLORS: [RGBColor; 5] = [
    BLUE_,
    ORANGE_,
    GRAY_,
    RGBColor(120, 60, 170),
    RGBColor(30, 140, 60),
];

/// Magnitude over phase, ω on a logarithmic axis; r1's frequency marked. The
/// static layer is the background alone: the axes follow the design.
///
/// Long because it draws both panels in order, sharing one frequency axis.
pub(super) fn draw_bode<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    o: &Outcome,
    scale: f64,
    stale: bool,
    layer: Layer,
) -> Result<()> {
    if layer != Layer::Curves {
        area.fill(&WHITE).map_err(draw_error)?;
        if layer == Layer::Static {
            return area.present().map_err(draw_error);
        }
    }
    let b = &o.bode;
    let (Some(&w0), Some(&w1)) = (b.w.first(), b.w.last()) else {
        return area.present().map_err(draw_error);
    };
    let px = |v: f64| (v * scale).round() as u32;
    let font = |size: f64| (FontFamily::SansSerif, size * scale).into_font();
    let h = area.dim_in_pixel().1;
    let (top, bottom) = area.split_vertically((h as f64 * 0.58) as u32);
    let span = |f: &dyn Fn(&crate::freq::BodeCurve) -> &Vec<f64>, clamp: f64| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in &b.curves {
            for &v in f(c) {
                if v.is_finite() && v.abs() <= clamp {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if !(lo < hi) {
            (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
        } else {
            let pad = 0.06 * (hi - lo);
            (lo - pad, hi + pad)
        }
    };
    let (m0, m1) = span(&|c| &c.mag_db, 400.0);
    let (p0, p1) = span(&|c| &c.phase_deg, 1e5);
    let mut legend: Vec<(&str, RGBColor, bool)> = Vec::new();
    // Where the magnitude curves are, in its plotting area's pixels: the legend goes where they are not.
    let mut ink: Vec<(i32, i32)> = Vec::new();
    for (panel, (y0, y1), ylabel, magnitude) in [
        (&top, (m0, m1), "|·| [dB]", true),
        (&bottom, (p0, p1), "phase [°]", false),
    ] {
        // The phase in units of 45° × 2^j, the smallest in which a step of one or
        // two units gives the labels the panel holds: plotters' round steps (1, 2,
        // 5 units) then fall on multiples of 45° or 90°, as phase is read (in units
        // of 45°, 270° on a short panel took a step of 5 units, and one label).
        let (fewest, every) = if magnitude { (2, 22.0) } else { (3, 22.0) };
        let labels = |h: f64| ((h / (every * scale)) as usize).clamp(fewest, 10);
        let (unit, asked) = if magnitude {
            (1.0, None)
        } else {
            // The plotting area's height: the panel's less its margins and the ω labels.
            let (u, n) = phase_axis((y0, y1), labels(panel.dim_in_pixel().1 as f64 - 50.0 * scale));
            (u, Some(n))
        };
        let (y0, y1) = (y0 / unit, y1 / unit);
        let mut chart = ChartBuilder::on(panel)
            .caption(
                if magnitude { o_title() } else { "" },
                font(13.0).color(&BLACK),
            )
            .margin(px(8.0))
            // Room for the last decade's label, centred on the right edge.
            .margin_right(px(16.0))
            .x_label_area_size(px(if magnitude { 8.0 } else { 34.0 }))
            .y_label_area_size(px(56.0))
            // ω in decades (log10) on a linear chart, its ticks labelled with ω: the
            // time plots' chart type, so the page's wasm holds one copy of the chart's code.
            .build_cartesian_2d(super::Linear::new(w0.log10()..w1.log10()), super::Linear::new(y0..y1))
            .map_err(draw_error)?;
        // A label every 22 px or more: the phase panel is short, and plotters'
        // default of ten labels would print them over each other.
        let plot_h = chart.plotting_area().dim_in_pixel().1 as f64;
        let mut mesh = chart.configure_mesh();
        // Round numbers as written by hand: 40, −90, 1000 (not 40.0, 1000.0).
        let plain = |v: &f64| {
            let r = v.round();
            if (v - r).abs() <= 1e-9 * v.abs().max(1.0) {
                crate::decimal::num(r).to_string()
            } else {
                crate::factored::short(*v)
            }
        };
        let y_label = |v: &f64| plain(&(v * unit));
        let x_label = |v: &f64| plain(&10f64.powf(*v));
        mesh.y_label_formatter(&y_label)
            .x_label_formatter(&x_label)
            .x_labels(super::sweep::labels(w0.log10(), w1.log10(), true));
        // The phase keeps three labels on a phone's short panel (−90, 0, 90), not one.
        mesh.y_labels(asked.unwrap_or_else(|| labels(plot_h)))
            .y_desc(ylabel)
            .label_style(font(11.0))
            .axis_desc_style(font(11.0))
            .max_light_lines(1)
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215));
        if magnitude {
            mesh.x_labels(0);
        } else {
            mesh.x_desc("ω [rad/s]");
        }
        mesh.draw().map_err(draw_error)?;
        for (c, color) in b.curves.iter().zip(BODE_COLORS.iter().cycle()) {
            let data = if magnitude { &c.mag_db } else { &c.phase_deg };
            let pts: Vec<(f64, f64)> =
                b.w.iter()
                    .zip(data)
                    .filter(|(_, v)| v.is_finite())
                    .map(|(&w, &v)| (w.log10(), crate::sort::clamp(v / unit, y0, y1)))
                    .collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(px(1.6).max(1))))
                .map_err(draw_error)?;
            if magnitude {
                legend.push((c.label.as_str(), *color, false));
                let base = chart.plotting_area().get_base_pixel();
                ink.extend(pts.iter().map(|p| {
                    let (x, y) = chart.plotting_area().map_coordinate(p);
                    (x - base.0, y - base.1)
                }));
            }
        }
        if let Some(wr) = b.r1_w.filter(|w| *w >= w0 && *w <= w1) {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(wr.log10(), y0), (wr.log10(), y1)],
                    px(3.0) as i32,
                    px(3.0) as i32,
                    FAULT_.stroke_width(px(1.0).max(1)),
                ))
                .map_err(draw_error)?;
            if magnitude {
                legend.push(("ω of r1", FAULT_, true));
            }
        }
        if magnitude {
            draw_legend(chart.plotting_area(), &legend, scale, &ink)?;
        }
    }
    if stale {
        area.fill(&RGBColor(255, 255, 255).mix(0.55))
            .map_err(draw_error)?;
    }
    area.present().map_err(draw_error)
}

fn o_title() -> &'static str {
    Figure::Bode.title()
}

/// The phase axis's unit, 45° × 2^j, and how many labels to ask plotters for,
/// for a span (in degrees) with room for about `labels`: the smallest unit in
/// which a step of two units or less fits them, and no more labels than whole
/// units (plotters would step by half a unit, 22.5°); 1° for a span under 90°,
/// which two multiples of 45° may not both reach.
pub fn phase_axis((lo, hi): (f64, f64), labels: usize) -> (f64, usize) {
    if hi - lo < 90.0 {
        return (1.0, labels);
    }
    let n = labels.max(2) as f64;
    let mut u = 45.0;
    while (hi - lo) / u > 2.0 * (n - 1.0) && u < 1e6 {
        u *= 2.0;
    }
    let whole = ((hi - lo) / u).floor() as usize + 1;
    (u, labels.min(whole).max(2))
}
