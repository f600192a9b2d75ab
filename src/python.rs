//! The Python module `ftc_playground._core` (feature `python`; the package's
//! Python half, `python/ftc_playground/`, turns keyword arguments and
//! python-control objects into field texts and calls this).
//!
//! Every function takes the scenario as (field, text) pairs, read by
//! `Scenario::set` as the command line reads its flags, so a bad value names
//! its field. Errors become `FtcError` (a `ValueError`) carrying the field,
//! the span and the caret line; the GIL is released while a run computes.

use crate::design::Design;
use crate::error::Error;
use crate::scenario::Scenario;
use crate::sweep::{self as sweeps, Axis, Sweep};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::AtomicBool;

pyo3::create_exception!(_core, FtcError, PyValueError, "Bad input: carries .field, .span and .kind.");

/// The error as a Python exception, with the offending text marked.
fn raise(py: Python<'_>, e: &Error, text: Option<&str>) -> PyErr {
    let mut msg = e.to_string();
    if let Some(m) = text.and_then(|t| e.marked(t)) {
        msg = format!("{msg}\n{m}");
    }
    let err = FtcError::new_err(msg);
    let value = err.value(py);
    let _ = value.setattr("field", e.field.clone());
    let _ = value.setattr("span", e.span);
    let _ = value.setattr("kind", format!("{:?}", e.kind).to_lowercase());
    err
}

fn scenario(py: Python<'_>, fields: &[(String, String)]) -> PyResult<Scenario> {
    let mut sc = Scenario::default();
    for (k, v) in fields {
        sc.set(k, v).map_err(|e| raise(py, &e, Some(v)))?;
    }
    Ok(sc)
}

fn design(py: Python<'_>, sc: &Scenario) -> PyResult<Design> {
    Design::build(sc).map_err(|errs| {
        let e = &errs[0];
        raise(py, e, Some(&sc.get(&e.field)))
    })
}

/// Every trace of the scenario, as numpy arrays.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, fields: Vec<(String, String)>) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario(py, &fields)?;
    let d = design(py, &sc)?;
    let out = py
        .detach(|| crate::simulate::simulate(&d))
        .map_err(|e| raise(py, &e, None))?;
    let dict = PyDict::new(py);
    for name in crate::simulate::ALL_COLUMNS {
        if let Some(col) = out.traces.column(name) {
            dict.set_item(name, col.to_vec().into_pyarray(py))?;
        }
    }
    Ok(dict)
}

/// `ftc report`'s JSON.
#[pyfunction]
#[pyo3(signature = (fields, goal=None))]
fn report(py: Python<'_>, fields: Vec<(String, String)>, goal: Option<String>) -> PyResult<String> {
    let sc = scenario(py, &fields)?;
    let d = design(py, &sc)?;
    let g = match &goal {
        Some(g) => Some(crate::goal::Goal::parse(g).map_err(|e| raise(py, &e.in_field("goal"), Some(g)))?),
        None => None,
    };
    let out = py
        .detach(|| crate::simulate::simulate(&d).map(|o| o.with_frequency(&d)))
        .map_err(|e| raise(py, &e, None))?;
    let mut v = serde_json::json!({
        "scenario": sc,
        "blocks": d.blocks(),
        "warnings": out.warnings,
        "metrics": out.metrics,
        "loop_poles": out.loop_poles,
        "states": out.states,
        "samples": out.traces.t.len(),
    });
    if let Some(g) = g {
        v["goal"] = serde_json::to_value(g.check(&out, &d)).unwrap_or_default();
    }
    Ok(v.to_string())
}

/// `ftc analyze`'s JSON.
#[pyfunction]
fn analyze(py: Python<'_>, expr: String) -> PyResult<String> {
    let g = crate::tf::parse(&expr).map_err(|e| raise(py, &e.in_field("expr"), Some(&expr)))?;
    Ok(serde_json::to_string(&crate::analysis::analyze(&g)).unwrap_or_default())
}

/// A figure (2 to 7) as SVG text.
#[pyfunction]
fn figure_svg(py: Python<'_>, fields: Vec<(String, String)>, number: u32) -> PyResult<String> {
    let sc = scenario(py, &fields)?;
    let d = design(py, &sc)?;
    let out = py
        .detach(|| crate::simulate::simulate(&d).map(|o| o.with_frequency(&d)))
        .map_err(|e| raise(py, &e, None))?;
    crate::plot::svg_string(&out, &sc, number).map_err(|e| raise(py, &e, None))
}

fn build_sweep(
    py: Python<'_>,
    fields: &[(String, String)],
    axes: &[String],
    metrics: &[String],
    goal: Option<&str>,
) -> PyResult<Sweep> {
    let sc = scenario(py, fields)?;
    let mut parsed = Vec::new();
    for a in axes {
        parsed.push(Axis::parse(a, &sc).map_err(|e| raise(py, &e, Some(a)))?);
    }
    let metrics: Vec<String> = if metrics.is_empty() {
        sweeps::DEFAULT_METRICS.iter().map(|m| m.to_string()).collect()
    } else {
        metrics.to_vec()
    };
    Sweep::new(sc, parsed, &metrics, goal).map_err(|e| raise(py, &e, goal))
}

/// How many points a sweep has.
#[pyfunction]
#[pyo3(signature = (fields, axes, metrics, goal=None))]
fn sweep_points(
    py: Python<'_>,
    fields: Vec<(String, String)>,
    axes: Vec<String>,
    metrics: Vec<String>,
    goal: Option<String>,
) -> PyResult<u64> {
    Ok(build_sweep(py, &fields, &axes, &metrics, goal.as_deref())?.points())
}

/// The points `start..stop` of a sweep as numpy columns: each axis, each
/// metric (NaN where the run does not measure it or the point failed),
/// `goal_met` (with a goal: 1, 0, or NaN for a failed point), `index`, and
/// `error` (a list: the message, or None).
#[pyfunction]
#[pyo3(signature = (fields, axes, metrics, goal=None, threads=0, start=0, stop=None))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    fields: Vec<(String, String)>,
    axes: Vec<String>,
    metrics: Vec<String>,
    goal: Option<String>,
    threads: usize,
    start: u64,
    stop: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = build_sweep(py, &fields, &axes, &metrics, goal.as_deref())?;
    let total = s.points();
    let stop = stop.unwrap_or(total).min(total);
    if stop.saturating_sub(start) > sweeps::CONFIRM_POINTS * 100 {
        return Err(raise(
            py,
            &Error::new(crate::error::ErrorKind::Limit, "too many points for one call: partition the range").in_field("over"),
            None,
        ));
    }
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    };
    let n = stop.saturating_sub(start) as usize;
    let (naxes, nmetrics) = (s.axes.len(), s.metrics.len());
    let mut coords: Vec<Vec<f64>> = vec![Vec::with_capacity(n); naxes];
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(n); nmetrics];
    let mut met: Vec<f64> = Vec::with_capacity(n);
    let mut index: Vec<u64> = Vec::with_capacity(n);
    let mut errors: Vec<Option<String>> = Vec::with_capacity(n);
    let stop_flag = AtomicBool::new(false);
    py.detach(|| {
        sweeps::run_parallel(&s, start..stop, threads, &stop_flag, &mut (), |row| {
            for (c, v) in coords.iter_mut().zip(&row.coords) {
                c.push(*v);
            }
            for (c, v) in values.iter_mut().zip(&row.values) {
                c.push(v.unwrap_or(f64::NAN));
            }
            met.push(row.met.map_or(f64::NAN, |m| if m { 1.0 } else { 0.0 }));
            index.push(row.index);
            errors.push(row.error.as_ref().map(sweeps::error_text));
            true
        });
    });
    let dict = PyDict::new(py);
    for (a, c) in s.axes.iter().zip(coords) {
        dict.set_item(&a.name, c.into_pyarray(py))?;
    }
    for (name, c) in s.metric_names().iter().zip(values) {
        dict.set_item(*name, c.into_pyarray(py))?;
    }
    if s.goal.is_some() {
        dict.set_item("goal_met", met.into_pyarray(py))?;
    }
    let index: Bound<'py, PyArray1<u64>> = index.into_pyarray(py);
    dict.set_item("index", index)?;
    dict.set_item("error", errors)?;
    Ok(dict)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FtcError", m.py().get_type::<FtcError>())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(figure_svg, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add("FIELDS", crate::scenario::FIELDS.to_vec())?;
    let names: Vec<&str> = crate::goal::QUANTITIES.iter().map(|q| q.name).collect();
    m.add("METRICS", names)?;
    Ok(())
}
