//! A sweep's output read back (`ftc plot --sweep FILE`): the CSV of
//! `ftc sweep`, rows or a summary, as named columns of numbers.

use crate::error::{Error, ErrorKind, Result};
use crate::goal::QUANTITIES;

/// Most rows a table may hold when read back for a figure.
pub const MAX_ROWS: usize = 4_000_000;

#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    /// Row-major; `None` for an empty cell or a non-number (an error's text).
    pub rows: Vec<Vec<Option<f64>>>,
}

/// Splits one CSV line, honouring quotes (an error message may hold commas).
fn cells(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

impl Table {
    pub fn from_csv(text: &str) -> Result<Table> {
        let bad = |msg: String| Error::new(ErrorKind::Format, msg).in_field("sweep");
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines.next().ok_or_else(|| bad("the file is empty: write it with ftc sweep".into()))?;
        let columns: Vec<String> = cells(header).into_iter().map(|c| c.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (n, line) in lines.enumerate() {
            if rows.len() == MAX_ROWS {
                return Err(bad(format!("more than {MAX_ROWS} rows: plot a smaller sweep")));
            }
            let c = cells(line);
            if c.len() != columns.len() {
                return Err(bad(format!(
                    "line {} has {} cells, the header {}: is this the CSV of ftc sweep?",
                    n + 2,
                    c.len(),
                    columns.len()
                )));
            }
            rows.push(c.iter().map(|v| crate::decimal::parse_f64(v.trim()).ok().filter(|x| x.is_finite())).collect());
        }
        if rows.is_empty() {
            return Err(bad("the file has a header and no rows".into()));
        }
        Ok(Table { columns, rows })
    }

    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    pub fn values(&self, col: usize) -> Vec<Option<f64>> {
        self.rows.iter().map(|r| r[col]).collect()
    }

    /// Whether this is a summary with detection statistics (an ROC table).
    pub fn is_roc(&self) -> bool {
        self.column("false_alarm_probability").is_some() && self.column("detection_probability").is_some()
    }

    /// The axes: the columns before the first metric (or `runs` in a summary).
    pub fn axes(&self) -> Vec<usize> {
        let is_metric = |c: &str| {
            c == "runs" || c == "error" || c == "goal_met" || QUANTITIES.iter().any(|q| q.name == c || c.starts_with(&format!("{}_", q.name)))
        };
        // A sweep has an axis: the first column is one even when its name is
        // a metric's too (`--over fault_time=…`).
        let n = (0..self.columns.len()).take_while(|&i| !is_metric(&self.columns[i])).count();
        (0..n.max(1).min(self.columns.len())).collect()
    }

    /// The metric columns (for a summary, the `_mean` ones).
    pub fn metrics(&self) -> Vec<usize> {
        let axes = self.axes().len();
        (axes..self.columns.len())
            .filter(|&i| {
                let c = &self.columns[i];
                QUANTITIES.iter().any(|q| *c == q.name || *c == format!("{}_mean", q.name))
            })
            .collect()
    }

    /// The distinct values of a column, in order of first appearance.
    pub fn distinct(&self, col: usize) -> Vec<f64> {
        let mut out: Vec<f64> = Vec::new();
        for v in self.rows.iter().filter_map(|r| r[col]) {
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out
    }
}

/// Values evenly spaced in log (a `:log` axis): positive, three or more, constant ratio.
pub fn is_geometric(v: &[f64]) -> bool {
    if v.len() < 3 || v.iter().any(|x| !(*x > 0.0)) {
        return false;
    }
    let r = v[1] / v[0];
    (r - 1.0).abs() > 1e-9 && v.windows(2).all(|w| ((w[1] / w[0]) / r - 1.0).abs() < 1e-6)
}
