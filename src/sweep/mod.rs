//! Sweeps: a base scenario run over the grid of one or more axes, one row of
//! metrics per point. A point is the single run of its scenario with only
//! the runs its metrics read ([`Plan`]), so each value equals the single
//! run's to the bit; what does not change between points (the design and the
//! loop's matrices, when only the fault time, a seed, the detector or the
//! noise level moves) is built once per thread.
//!
//! Code map: `axis.rs` reads an axis; `summary.rs` the Monte Carlo summary and
//! the ROC; `pool.rs` (native) the threads that run points in order;
//! `view.rs` the page's sweep view (its fields, bound, table).

mod axis;
#[cfg(not(target_arch = "wasm32"))]
mod pool;
pub mod summary;
pub mod table;
pub mod view;

pub use axis::{sweepable_fields, Axis, Target, MAX_AXIS_VALUES};
#[cfg(not(target_arch = "wasm32"))]
pub use pool::{run_parallel, Progress};
pub use summary::{Summary, SummaryRow};

use crate::design::Design;
use crate::error::{Error, ErrorKind, Result};
use crate::goal::{Goal, QUANTITIES};
use crate::scenario::Scenario;
use crate::simulate::{simulate_planned, Plan, System};

/// Most points a sweep runs unless the caller confirms (`--yes`).
pub const CONFIRM_POINTS: u64 = 1_000_000;
/// Most points a sweep runs at all.
pub const MAX_POINTS: u64 = 1 << 40;

/// The metrics a sweep reports when none are asked for.
pub const DEFAULT_METRICS: [&str; 3] = ["max_error", "peak_u2", "steady_error"];

#[derive(Clone, Debug)]
pub struct Sweep {
    pub base: Scenario,
    pub axes: Vec<Axis>,
    /// Indices into [`QUANTITIES`].
    pub metrics: Vec<usize>,
    pub goal: Option<Goal>,
    /// The goal as written (for the output's header).
    pub goal_text: Option<String>,
    plan: Plan,
    frequency: bool,
}

/// One point's result: its coordinates, each metric (none where the run does
/// not measure it), the goal's verdict, or the point's error.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub index: u64,
    pub coords: Vec<f64>,
    pub values: Vec<Option<f64>>,
    pub met: Option<bool>,
    pub error: Option<Error>,
}

/// What a thread keeps between points: the last design and its loop.
#[derive(Default)]
pub struct Cache {
    key: String,
    built: Option<(Design, System)>,
}

/// Fields that change neither the parsed blocks nor the loop's matrices:
/// a point that moves only these reuses the previous design and system.
const RUN_ONLY: [&str; 8] = [
    "fault_time",
    "repair_time",
    "detect_threshold",
    "detect_dwell",
    "compensate",
    "noise_seed",
    "noise_dt",
    "dt",
];

/// The scenario with the run-only fields cleared, as the cache's key; the
/// noise level counts only as on or off (the loop has a noise input or not).
fn design_key(sc: &Scenario) -> String {
    let mut k = sc.clone();
    let d = Scenario::default();
    for f in RUN_ONLY {
        let _ = k.set(f, &d.get(f));
    }
    k.noise_rms = if sc.noise_rms > 0.0 { 1.0 } else { 0.0 };
    // Every field's text, not the JSON: the page's workers carry no JSON writer.
    crate::scenario::FIELDS.iter().map(|f| k.get(f)).collect::<Vec<_>>().join("\u{1f}")
}

impl Sweep {
    /// A sweep of `base` over `axes` reporting `metrics` (names of
    /// [`QUANTITIES`]) and, with one, whether each point meets `goal`.
    pub fn new(base: Scenario, axes: Vec<Axis>, metrics: &[String], goal: Option<&str>) -> Result<Sweep> {
        if axes.is_empty() {
            return Err(Error::new(ErrorKind::Format, "a sweep needs at least one axis: --over NAME=FROM:TO:COUNT").in_field("over"));
        }
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.target == a.target) {
                return Err(Error::new(ErrorKind::Format, format!("'{}' is swept twice: give each axis once", a.name)).in_field("over"));
            }
        }
        let mut idx = Vec::new();
        for m in metrics {
            let Some(i) = QUANTITIES.iter().position(|q| q.name == m.as_str()) else {
                let names: Vec<&str> = QUANTITIES.iter().map(|q| q.name).collect();
                return Err(Error::new(
                    ErrorKind::Format,
                    format!("unknown metric '{m}': the metrics are {}", names.join(", ")),
                )
                .in_field("metrics"));
            };
            if !idx.contains(&i) {
                idx.push(i);
            }
        }
        let goal_parsed = match goal {
            Some(g) => Some(Goal::parse(g).map_err(|e| e.in_field("goal"))?),
            None => None,
        };
        let mut plan = Plan::FAULT_RUN;
        let mut frequency = false;
        let mut read = idx.clone();
        if let Some(g) = &goal_parsed {
            read.extend(g.quantities());
        }
        for &i in &read {
            plan = plan.union(QUANTITIES[i].needs);
            frequency |= QUANTITIES[i].frequency;
        }
        Ok(Sweep {
            base,
            axes,
            metrics: idx,
            goal: goal_parsed,
            goal_text: goal.map(str::to_string),
            plan,
            frequency,
        })
    }

    /// Number of points: the product of the axes' lengths.
    pub fn points(&self) -> u64 {
        grid_points(self.axes.iter().map(|a| &a.values[..]))
    }

    /// The coordinates of point `i`: the first axis varies slowest, as nested
    /// loops in the order the axes are given.
    pub fn coords(&self, i: u64) -> Vec<f64> {
        grid_coords(self.axes.iter().map(|a| &a.values[..]), i)
    }

    /// The scenario of point `i`: the base with each axis at its value.
    pub fn scenario(&self, i: u64) -> Result<Scenario> {
        let mut sc = self.base.clone();
        for (a, v) in self.axes.iter().zip(self.coords(i)) {
            a.apply(&mut sc, v)?;
        }
        Ok(sc)
    }

    /// The metric names of the output, in order.
    pub fn metric_names(&self) -> Vec<&'static str> {
        self.metrics.iter().map(|&i| QUANTITIES[i].name).collect()
    }

    /// Runs point `i`. Every failure is the row's error; nothing panics.
    pub fn run_point(&self, i: u64, cache: &mut Cache) -> Row {
        let coords = self.coords(i);
        let mut row = Row {
            index: i,
            coords,
            values: vec![None; self.metrics.len()],
            met: None,
            error: None,
        };
        if let Err(e) = self.evaluate(i, cache, &mut row) {
            row.error = Some(e);
            row.values.iter_mut().for_each(|v| *v = None);
            row.met = None;
        }
        row
    }

    fn evaluate(&self, i: u64, cache: &mut Cache, row: &mut Row) -> Result<()> {
        let sc = self.scenario(i)?;
        let key = design_key(&sc);
        if key != cache.key || cache.built.is_none() {
            cache.built = None;
            cache.key = String::new();
            let d = Design::build(&sc).map_err(|mut e| e.remove(0))?;
            let sys = System::new(&d)?;
            cache.built = Some((d, sys));
            cache.key = key;
        }
        let Some((cached, sys)) = cache.built.as_ref() else {
            return Err(Error::new(ErrorKind::Design, "the design was not built"));
        };
        // The blocks are the cached ones; the run reads the point's own numbers.
        let mut d = cached.clone();
        d.scenario = sc;
        let mut out = simulate_planned(&d, sys, &self.plan)?;
        if self.frequency {
            out = out.with_frequency(&d);
        }
        for (v, &q) in row.values.iter_mut().zip(&self.metrics) {
            *v = QUANTITIES[q].read(&out, &d);
        }
        row.met = self.goal.as_ref().map(|g| g.check(&out, &d).met);
        Ok(())
    }

    /// Runs every point in order on this thread, handing each row to `emit`
    /// (which returns false to stop).
    pub fn run_serial(&self, mut emit: impl FnMut(Row) -> bool) {
        let mut cache = Cache::default();
        for i in 0..self.points() {
            if !emit(self.run_point(i, &mut cache)) {
                return;
            }
        }
    }
}

/// The number of points of a grid of axes with these values: their product.
pub(crate) fn grid_points<'a>(axes: impl Iterator<Item = &'a [f64]>) -> u64 {
    axes.fold(1u64, |n, v| n.saturating_mul(v.len() as u64))
}

/// Point `i`'s coordinates on a grid of axes with these values, the first
/// varying slowest (a sweep's order, and the page's view of it).
pub(crate) fn grid_coords<'a>(axes: impl DoubleEndedIterator<Item = &'a [f64]>, mut i: u64) -> Vec<f64> {
    let mut c: Vec<f64> = axes
        .rev()
        .map(|v| {
            let n = v.len() as u64;
            let x = v[(i % n) as usize];
            i /= n;
            x
        })
        .collect();
    c.reverse();
    c
}

/// The CSV header of a sweep's rows.
pub fn csv_header(s: &Sweep) -> String {
    let mut cols: Vec<String> = s.axes.iter().map(|a| a.name.clone()).collect();
    cols.extend(s.metric_names().iter().map(|m| m.to_string()));
    if s.goal.is_some() {
        cols.push("goal_met".into());
    }
    cols.push("error".into());
    cols.join(",")
}

/// A CSV cell: quoted when it holds a comma, a quote or a line break.
pub fn csv_cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// An error as one line: `field: message`.
pub fn error_text(e: &Error) -> String {
    if e.field.is_empty() {
        e.message.clone()
    } else {
        format!("{}: {}", e.field, e.message)
    }
}

/// A number in shortest round-trip form, in exponent form when very small or
/// large (`{}` alone writes 1e-300 with 300 zeros).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        crate::decimal::num(v).to_string()
    } else {
        crate::decimal::exp(v).to_string()
    }
}

/// One row as CSV (numbers in shortest round-trip form; empty where none).
pub fn csv_row(s: &Sweep, r: &Row) -> String {
    let mut cells: Vec<String> = r.coords.iter().map(|v| num(*v)).collect();
    cells.extend(r.values.iter().map(|v| v.map(num).unwrap_or_default()));
    if s.goal.is_some() {
        cells.push(r.met.map(|m| if m { "1" } else { "0" }.to_string()).unwrap_or_default());
    }
    cells.push(r.error.as_ref().map(|e| csv_cell(&error_text(e))).unwrap_or_default());
    cells.join(",")
}

/// One row as a JSON object (JSON Lines: one object a line).
pub fn json_row(s: &Sweep, r: &Row) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (a, v) in s.axes.iter().zip(&r.coords) {
        m.insert(a.name.clone(), serde_json::Value::from(*v));
    }
    for (name, v) in s.metric_names().iter().zip(&r.values) {
        m.insert(name.to_string(), v.map_or(serde_json::Value::Null, serde_json::Value::from));
    }
    if s.goal.is_some() {
        m.insert("goal_met".into(), r.met.map_or(serde_json::Value::Null, serde_json::Value::from));
    }
    m.insert(
        "error".into(),
        r.error
            .as_ref()
            .map_or(serde_json::Value::Null, |e| serde_json::to_value(e).unwrap_or_default()),
    );
    serde_json::Value::Object(m)
}
