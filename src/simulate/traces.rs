//! Every trace of a scenario and its CSV form.

use serde::Serialize;

/// Every trace of the playground, sampled at t = k dt.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Traces {
    pub t: Vec<f64>,
    pub r1: Vec<f64>,
    pub r2: Vec<f64>,
    pub u1: Vec<f64>,
    pub u2: Vec<f64>,
    pub y: Vec<f64>,
    pub y_nominal: Vec<f64>,
    pub y_uncompensated: Vec<f64>,
    pub d_hat: Vec<f64>,
    pub g1u1: Vec<f64>,
    pub g2u2: Vec<f64>,
    /// What the fault removes from y (run with the fault at t_f).
    pub lost: Vec<f64>,
    /// d̂ with the plant normal throughout (the paper's Figure 2).
    pub d_hat_normal: Vec<f64>,
    /// d̂ with the plant broken from t = 0 (the paper's Figure 3).
    pub d_hat_broken: Vec<f64>,
    /// The u2 plant 2 receives: clamp(u2, −U, U) with a limit, else u2.
    pub u2_applied: Vec<f64>,
    /// The noise on the measured y (0 without noise).
    pub noise: Vec<f64>,
}

/// Every trace's name: the CSV columns of `ftc simulate` first, in order.
pub const ALL_COLUMNS: [&str; 16] = [
    "t",
    "r1",
    "r2",
    "u1",
    "u2",
    "y",
    "y_nominal",
    "y_uncompensated",
    "d_hat",
    "g1u1",
    "g2u2",
    "lost",
    "d_hat_normal",
    "d_hat_broken",
    "u2_applied",
    "noise",
];

/// The CSV columns of `ftc simulate`, in order.
pub const CSV_COLUMNS: &[&str] = ALL_COLUMNS.split_at(11).0;

impl Traces {
    /// The traces the run with the fault fills, in the order of [`Wires::fault_run`].
    pub(super) fn fault_run(&mut self) -> [&mut Vec<f64>; 8] {
        [
            &mut self.r1,
            &mut self.r2,
            &mut self.y,
            &mut self.d_hat,
            &mut self.g1u1,
            &mut self.g2u2,
            &mut self.u2,
            &mut self.lost,
        ]
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        Some(match name {
            "t" => &self.t,
            "r1" => &self.r1,
            "r2" => &self.r2,
            "u1" => &self.u1,
            "u2" => &self.u2,
            "y" => &self.y,
            "y_nominal" => &self.y_nominal,
            "y_uncompensated" => &self.y_uncompensated,
            "d_hat" => &self.d_hat,
            "g1u1" => &self.g1u1,
            "g2u2" => &self.g2u2,
            "lost" => &self.lost,
            "d_hat_normal" => &self.d_hat_normal,
            "d_hat_broken" => &self.d_hat_broken,
            "u2_applied" => &self.u2_applied,
            "noise" => &self.noise,
            _ => return None,
        })
    }

    /// CSV with the header [`CSV_COLUMNS`]; every value in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        self.to_csv_with(&[])
    }

    /// The CSV with `extra` columns after the standard ones (u2_applied when
    /// the actuator has a limit).
    pub fn to_csv_with(&self, extra: &[&str]) -> String {
        let mut s = self.csv_header(extra);
        s.push_str(&self.csv_rows(extra, 0..self.t.len()));
        s
    }

    /// The CSV's header line.
    pub fn csv_header(&self, extra: &[&str]) -> String {
        let names: Vec<&str> = CSV_COLUMNS.iter().chain(extra).copied().collect();
        names.join(",") + "\n"
    }

    /// The CSV lines of samples `rows`: the page streams a long file in such
    /// chunks, so no more than one chunk's text exists in wasm at a time.
    pub fn csv_rows(&self, extra: &[&str], rows: std::ops::Range<usize>) -> String {
        use std::fmt::Write;
        let cols: Vec<&[f64]> = CSV_COLUMNS
            .iter()
            .chain(extra)
            .map(|c| self.column(c).unwrap_or(&[]))
            .collect();
        let rows = rows.start.min(self.t.len())..rows.end.min(self.t.len());
        let mut s = String::with_capacity(rows.len() * 24 * cols.len());
        for k in rows {
            for (i, c) in cols.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                // A column shorter than t (none should be) leaves its cell empty.
                if let Some(v) = c.get(k) {
                    let _ = write!(s, "{}", crate::decimal::debug(*v));
                }
            }
            s.push('\n');
        }
        s
    }
}

/// Whether every value is finite, in integer arithmetic the compiler
/// vectorises: a value is not finite when its exponent bits are all ones, and
/// adding one to such an exponent carries into the sign bit.
pub(super) fn all_finite(values: &[f64]) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    let mut carry = 0u64;
    for v in values {
        carry |= (v.to_bits() & EXP) + (1u64 << 52);
    }
    carry & (1u64 << 63) == 0
}
