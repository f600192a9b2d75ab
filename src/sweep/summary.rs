//! Monte Carlo summaries: the rows of a sweep grouped by every axis but one
//! (typically `noise_seed`), each metric aggregated over the group: mean,
//! standard deviation, the 5/50/95 % quantiles; with a detector, the share of
//! runs with a false alarm, the detection probability and the delays. A
//! threshold axis summarised over seeds is an ROC table.

use super::{Row, Sweep};
use crate::error::{Error, ErrorKind, Result};
use std::collections::BTreeMap;

/// The quantities a detector's summary reads, added to the sweep's metrics.
pub const DETECTION_METRICS: [&str; 3] = ["false_alarms", "detected", "detection_delay"];

/// Aggregates rows, in any order, into one row per group.
pub struct Summary {
    /// The axis summarised over.
    pub over: usize,
    pub metric_names: Vec<&'static str>,
    pub axis_names: Vec<String>,
    /// With a detector: the false-alarm and detection columns.
    pub detection: bool,
    group_size: u64,
    groups: BTreeMap<u64, Group>,
    next: u64,
    total_groups: u64,
}

#[derive(Default)]
struct Group {
    coords: Vec<f64>,
    seen: u64,
    errors: u64,
    values: Vec<Vec<f64>>,
}

/// One group's aggregate.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryRow {
    /// The other axes' values.
    pub coords: Vec<f64>,
    pub runs: u64,
    pub errors: u64,
    /// Per metric: (count, mean, std, q05, q50, q95), none without values.
    pub stats: Vec<Option<Stats>>,
    /// With a detector: P(at least one false alarm), P(detected), and the
    /// detection delays' mean, 5/50/95 % quantiles.
    pub detection: Option<DetectionStats>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    pub count: u64,
    pub mean: f64,
    pub std: f64,
    pub q05: f64,
    pub q50: f64,
    pub q95: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectionStats {
    pub false_alarm_probability: f64,
    pub detection_probability: Option<f64>,
    pub delay: Option<Stats>,
}

/// The q-quantile of sorted values, interpolated linearly between order
/// statistics (numpy's default, "linear").
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (sorted[hi] - sorted[lo]) * frac
}

/// Count, mean, sample standard deviation (n − 1) and quantiles; none for no values.
pub fn stats(values: &[f64]) -> Option<Stats> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let mut s = values.to_vec();
    crate::sort::sort_by(&mut s, f64::total_cmp);
    Some(Stats {
        count: values.len() as u64,
        mean,
        std: var.sqrt(),
        q05: quantile(&s, 0.05),
        q50: quantile(&s, 0.5),
        q95: quantile(&s, 0.95),
    })
}

impl Summary {
    /// A summary of `sweep` over the axis named `over`. With a detector the
    /// sweep must report [`DETECTION_METRICS`] (the caller adds them).
    pub fn new(sweep: &Sweep, over: &str) -> Result<Summary> {
        let Some(axis) = sweep.axes.iter().position(|a| a.name == over) else {
            let names: Vec<&str> = sweep.axes.iter().map(|a| a.name.as_str()).collect();
            return Err(Error::new(
                ErrorKind::Format,
                format!("--summarise {over}: '{over}' is not an axis of this sweep (its axes: {})", names.join(", ")),
            )
            .in_field("summarise"));
        };
        let names = sweep.metric_names();
        let detection = DETECTION_METRICS.iter().all(|m| names.contains(m))
            && (sweep.base.detect_threshold.is_some() || sweep.axes.iter().any(|a| a.name == "detect_threshold"));
        let group_size = sweep.axes[axis].values.len() as u64;
        Ok(Summary {
            over: axis,
            metric_names: names,
            axis_names: sweep
                .axes
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != axis)
                .map(|(_, a)| a.name.clone())
                .collect(),
            detection,
            group_size,
            groups: BTreeMap::new(),
            next: 0,
            total_groups: sweep.points() / group_size.max(1),
        })
    }

    /// The group of a point: its index with the summarised axis left out.
    fn group_of(&self, sweep: &Sweep, index: u64) -> u64 {
        let (mut g, mut rest, mut scale) = (0u64, index, 1u64);
        for (k, a) in sweep.axes.iter().enumerate().rev() {
            let n = a.values.len() as u64;
            if k != self.over {
                g += (rest % n) * scale;
                scale *= n;
            }
            rest /= n;
        }
        g
    }

    /// Takes a row; returns the groups it completes, in group order.
    pub fn add(&mut self, sweep: &Sweep, row: &Row) -> Vec<SummaryRow> {
        let g = self.group_of(sweep, row.index);
        let over = self.over;
        let metrics = self.metric_names.len();
        let group = self.groups.entry(g).or_insert_with(|| Group {
            coords: row
                .coords
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != over)
                .map(|(_, v)| *v)
                .collect(),
            values: vec![Vec::new(); metrics],
            ..Group::default()
        });
        group.seen += 1;
        if row.error.is_some() {
            group.errors += 1;
        }
        for (acc, v) in group.values.iter_mut().zip(&row.values) {
            if let Some(v) = v {
                acc.push(*v);
            }
        }
        let mut done = Vec::new();
        while self.next < self.total_groups && self.groups.get(&self.next).is_some_and(|g| g.seen == self.group_size) {
            if let Some(g) = self.groups.remove(&self.next) {
                done.push(self.finish(g));
            }
            self.next += 1;
        }
        done
    }

    /// The groups not complete yet (after an interrupted sweep), in order.
    pub fn rest(&mut self) -> Vec<SummaryRow> {
        std::mem::take(&mut self.groups)
            .into_values()
            .map(|g| self.finish(g))
            .collect()
    }

    fn finish(&self, g: Group) -> SummaryRow {
        let col = |name: &str| self.metric_names.iter().position(|m| *m == name);
        let detection = self.detection.then(|| {
            let runs = (g.seen - g.errors).max(1) as f64;
            let fa = col("false_alarms").map_or(0, |i| g.values[i].iter().filter(|v| **v >= 1.0).count());
            let detected = col("detected").map(|i| &g.values[i]);
            DetectionStats {
                false_alarm_probability: fa as f64 / runs,
                detection_probability: detected
                    .filter(|d| !d.is_empty())
                    .map(|d| d.iter().filter(|v| **v == 1.0).count() as f64 / d.len() as f64),
                delay: col("detection_delay").and_then(|i| stats(&g.values[i])),
            }
        });
        SummaryRow {
            coords: g.coords,
            runs: g.seen,
            errors: g.errors,
            stats: g.values.iter().map(|v| stats(v)).collect(),
            detection,
        }
    }

    pub fn csv_header(&self) -> String {
        let mut cols = self.axis_names.clone();
        cols.push("runs".into());
        cols.push("errors".into());
        for m in &self.metric_names {
            for s in ["count", "mean", "std", "q05", "q50", "q95"] {
                cols.push(format!("{m}_{s}"));
            }
        }
        if self.detection {
            cols.extend(
                [
                    "false_alarm_probability",
                    "detection_probability",
                    "delay_mean",
                    "delay_q05",
                    "delay_median",
                    "delay_q95",
                ]
                .map(String::from),
            );
        }
        cols.join(",")
    }

    pub fn csv_row(&self, r: &SummaryRow) -> String {
        use super::num as n;
        let num = |v: Option<f64>| v.map(n).unwrap_or_default();
        let mut cells: Vec<String> = r.coords.iter().map(|v| n(*v)).collect();
        cells.push(r.runs.to_string());
        cells.push(r.errors.to_string());
        for s in &r.stats {
            match s {
                Some(s) => cells.extend(
                    [s.count as f64, s.mean, s.std, s.q05, s.q50, s.q95].map(n),
                ),
                None => cells.extend(std::iter::repeat_n(String::new(), 6)),
            }
        }
        if let Some(d) = &r.detection {
            cells.push(n(d.false_alarm_probability));
            cells.push(num(d.detection_probability));
            cells.push(num(d.delay.map(|s| s.mean)));
            cells.push(num(d.delay.map(|s| s.q05)));
            cells.push(num(d.delay.map(|s| s.q50)));
            cells.push(num(d.delay.map(|s| s.q95)));
        } else if self.detection {
            cells.extend(std::iter::repeat_n(String::new(), 6));
        }
        cells.join(",")
    }

    pub fn json_row(&self, r: &SummaryRow) -> serde_json::Value {
        let header = self.csv_header();
        let cells = self.csv_row(r);
        let mut m = serde_json::Map::new();
        // The CSV's columns, numbers as numbers and empty cells as null.
        for (k, v) in header.split(',').zip(cells.split(',')) {
            let value = crate::decimal::parse_f64(v)
                .ok()
                .map_or(serde_json::Value::Null, serde_json::Value::from);
            m.insert(k.to_string(), value);
        }
        serde_json::Value::Object(m)
    }
}
