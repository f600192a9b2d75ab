//! The page's sweep view, without the page: its axes read from two fields
//! (`sweep_x`, `sweep_y`) in the command line's `--over` syntax, its metric,
//! the bound on its points, and the table its figure is drawn from while the
//! points arrive. The points themselves are [`Sweep::run_point`], the same as
//! `ftc sweep`'s.

use super::table::Table;
use super::{Axis, Sweep};
use crate::error::{Error, ErrorKind};
use crate::goal::QUANTITIES;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Most points a sweep on the page may have: the paper's 41 × 25 fits forty
/// times, and at a few milliseconds a point the page's workers finish it in
/// about a minute. The command line has no such bound (`ftc sweep`).
pub const PAGE_MAX_POINTS: u64 = 40_000;

/// The view's two axis fields, in order: the second is optional.
pub const AXIS_FIELDS: [&str; 2] = ["sweep_x", "sweep_y"];

/// What the page needs to know of a sweep it runs: its size, and each axis's
/// name and values (to find the point under a click).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    pub axes: Vec<(String, Vec<f64>)>,
}

impl Shape {
    pub fn points(&self) -> u64 {
        super::grid_points(self.axes.iter().map(|a| &a.1[..]))
    }

    /// Point `i`'s coordinates, as [`Sweep::coords`] gives them.
    pub fn coords(&self, i: u64) -> Vec<f64> {
        super::grid_coords(self.axes.iter().map(|a| &a.1[..]), i)
    }
}

/// The metric a view may map: a name of [`QUANTITIES`].
pub fn metric_names() -> Vec<(&'static str, &'static str)> {
    QUANTITIES.iter().map(|q| (q.name, q.meaning)).collect()
}

/// The sweep of the texts' scenario over the axes (`x`, and `y` unless it is
/// blank), mapping `metric`. Errors are on the field at fault: an axis field,
/// `sweep_metric`, or the scenario's own (which the page already shows).
pub fn plan(texts: &HashMap<String, String>, x: &str, y: &str, metric: &str) -> Result<Sweep, Vec<Error>> {
    let base = Scenario::from_texts(texts)?;
    // A base that does not design would fail every point with the same error.
    crate::design::Design::build(&base)?;
    let mut axes = Vec::new();
    let mut errors = Vec::new();
    for (field, text) in AXIS_FIELDS.iter().zip([x, y]) {
        if text.trim().is_empty() {
            if *field == "sweep_x" {
                errors.push(Error::new(ErrorKind::Format, "give an axis to sweep, e.g. fault_time=1:19:37, or k=0.5:1.5:41 for a parameter k").in_field(field));
            }
            continue;
        }
        match Axis::parse(text, &base) {
            Ok(a) => axes.push(a),
            Err(mut e) => {
                e.field = field.to_string();
                errors.push(e);
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let field_err = |field: &str, msg: String| vec![Error::new(ErrorKind::Format, msg).in_field(field)];
    if axes.len() == 2 && axes[0].target == axes[1].target {
        return Err(field_err("sweep_y", format!("'{}' is already the first axis: sweep another", axes[1].name)));
    }
    let sweep = Sweep::new(base, axes, &[metric.to_string()], None).map_err(|e| {
        let mut e = e;
        e.field = "sweep_metric".into();
        vec![e]
    })?;
    let n = sweep.points();
    if n > PAGE_MAX_POINTS {
        let sizes: Vec<String> = sweep.axes.iter().map(|a| a.values.len().to_string()).collect();
        return Err(field_err(
            "sweep_x",
            format!(
                "{} points ({}) is more than the page runs ({PAGE_MAX_POINTS}): take fewer values, or run it with ftc sweep",
                n,
                sizes.join(" × ")
            ),
        ));
    }
    Ok(sweep)
}

pub fn shape(s: &Sweep) -> Shape {
    Shape { axes: s.axes.iter().map(|a| (a.name.clone(), a.values.clone())).collect() }
}

/// The table the figure draws: every point's coordinates, and its value
/// where it has arrived (none while it has not, or where it failed).
pub fn table(s: &Sweep, values: &[Option<f64>]) -> Table {
    let mut columns: Vec<String> = s.axes.iter().map(|a| a.name.clone()).collect();
    columns.extend(s.metric_names().iter().map(|m| m.to_string()));
    let rows = (0..s.points())
        .map(|i| {
            let mut r: Vec<Option<f64>> = s.coords(i).into_iter().map(Some).collect();
            r.push(values.get(i as usize).copied().flatten());
            r
        })
        .collect();
    Table { columns, rows }
}

/// The point nearest to `(x, y)` in the axes' values (`y` unused for one
/// axis), measured on a log scale where `log` says so (the figure's scales).
pub fn point_at(shape: &Shape, x: f64, y: f64, log: (bool, bool)) -> Option<u64> {
    let nearest = |vals: &[f64], log: bool, want: f64| -> Option<usize> {
        let scale = |v: f64| if log && v > 0.0 && want > 0.0 { v.ln() } else { v };
        (0..vals.len()).min_by(|&a, &b| (scale(vals[a]) - scale(want)).abs().total_cmp(&(scale(vals[b]) - scale(want)).abs()))
    };
    let i = nearest(&shape.axes.first()?.1, log.0, x)? as u64;
    match shape.axes.get(1) {
        None => Some(i),
        Some((_, ys)) => Some(i * ys.len() as u64 + nearest(ys, log.1, y)? as u64),
    }
}

/// The fields of the view that a link carries, beside the scenario's.
pub const LINK_KEYS: [&str; 3] = ["sweep_x", "sweep_y", "sweep_metric"];

/// The view's part of a link: `sweep_x=…&sweep_y=…&sweep_metric=…`, each
/// percent-encoded as the scenario's fields are; blank fields left out.
pub fn to_fragment(x: &str, y: &str, metric: &str) -> String {
    LINK_KEYS
        .iter()
        .zip([x, y, metric])
        .filter(|(_, v)| !v.trim().is_empty())
        .map(|(k, v)| format!("{k}={}", crate::scenario::encode(v)))
        .collect::<Vec<_>>()
        .join("&")
}

/// A link's fragment split: the scenario's part (for
/// [`Scenario::fragment_texts`]) and the view's fields, decoded.
pub fn split_fragment(frag: &str) -> (String, Vec<(&'static str, String)>) {
    let mut view = Vec::new();
    let rest: Vec<&str> = frag
        .trim_start_matches('#')
        .split('&')
        .filter(|part| {
            let key = part.split_once('=').map_or(*part, |(k, _)| k);
            match LINK_KEYS.iter().find(|&&k| k == key) {
                Some(&k) => {
                    if let Some((_, Some(v))) = crate::scenario::fragment_parts(part).next() {
                        view.push((k, v));
                    }
                    false
                }
                None => true,
            }
        })
        .collect();
    (rest.join("&"), view)
}

/// Where a figure put its data: the plotting area in the backend's pixels
/// `[left, top, right, bottom]`, and each axis's range and scale (`lo`, `hi`,
/// log), so a click finds the point under it. `y` is the metric's range for
/// lines, the second axis's for a heatmap.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Frame {
    pub px: [i32; 4],
    pub x: (f64, f64, bool),
    pub y: (f64, f64, bool),
}
