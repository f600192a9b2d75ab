//! One axis of a sweep: a parameter or a numeric field, and its values.
//!
//! ```text
//! k=0.5:1.5:41          41 values from 0.5 to 1.5, evenly spaced
//! tau=1e-3:1e-1:25:log  25 values from 1e-3 to 1e-1, evenly spaced in log
//! noise_seed=1:1000     the whole numbers 1 to 1000
//! k=0.8,1,1.2           these values
//! ```

use crate::decimal::num;
use crate::error::{Error, ErrorKind, Result};
use crate::param::Params;
use crate::scenario::{Scenario, FIELD_TABLE};

/// Most values one axis may have.
pub const MAX_AXIS_VALUES: usize = 1_000_000;

/// What an axis sets on the base scenario.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// A named parameter of `params`.
    Param(String),
    /// A numeric field (its key).
    Field(&'static str),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// As written: the parameter's name or the field's key.
    pub name: String,
    pub target: Target,
    pub values: Vec<f64>,
    /// Evenly spaced in log (the figures draw it on a log scale).
    pub log: bool,
}

/// Numeric fields whose every value a point may set (the horizon and the step
/// too: each point is bounded by the same sample budget as a single run).
pub fn sweepable_fields() -> Vec<&'static str> {
    FIELD_TABLE
        .iter()
        .filter(|f| f.numeric)
        .map(|f| f.key)
        .collect()
}

fn err(span: (usize, usize), msg: String) -> Error {
    Error::at(ErrorKind::Format, span, msg).in_field("over")
}

fn number(text: &str, at: usize) -> Result<f64> {
    let t = text.trim();
    match crate::decimal::parse_f64(t) {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(err(
            (at, at + text.len()),
            format!("'{t}' is not a finite number"),
        )),
    }
}

impl Axis {
    /// Reads `NAME=SPEC` (see the module's documentation) against the base
    /// scenario, whose parameters and fields it may name.
    pub fn parse(text: &str, base: &Scenario) -> Result<Axis> {
        let Some((name, spec)) = text.split_once('=') else {
            return Err(err(
                (0, text.len()),
                format!("'{text}' is not an axis: write NAME=FROM:TO:COUNT, e.g. k=0.5:1.5:41"),
            ));
        };
        let name = name.trim();
        let at = text.len() - spec.len();
        let params = Params::parse(&base.params).unwrap_or_default();
        let target = if params.get(name).is_some() {
            Target::Param(name.to_string())
        } else if let Some(f) = FIELD_TABLE.iter().find(|f| f.numeric && f.key == name) {
            Target::Field(f.key)
        } else {
            let names = params.names();
            return Err(err(
                (0, name.len()),
                format!(
                    "'{name}' is neither a parameter nor a numeric field: the parameters are {}; the numeric fields are {} (define a parameter with --param {name}=VALUE)",
                    if names.is_empty() { "none".to_string() } else { names.join(", ") },
                    sweepable_fields().join(", ")
                ),
            ));
        };
        let (values, log) = values(spec, at)?;
        if values.is_empty() {
            return Err(err((at, text.len()), "the range is empty: give at least one value".into()));
        }
        if target == Target::Field("noise_seed") {
            if let Some(v) = values.iter().find(|v| !(v.fract() == 0.0 && **v >= 0.0 && **v < 1.8e19)) {
                return Err(err(
                    (at, text.len()),
                    format!("noise_seed takes whole numbers from 0 on, not {}", num(*v)),
                ));
            }
        }
        Ok(Axis {
            name: name.to_string(),
            target,
            values,
            log,
        })
    }

    /// The base scenario with this axis at `value`. Numbers are written in
    /// shortest round-trip form, so the point reads back the same double.
    pub fn apply(&self, sc: &mut Scenario, value: f64) -> Result<()> {
        match &self.target {
            Target::Param(name) => {
                let mut p = Params::parse(&sc.params).map_err(|e| e.in_field("params"))?;
                p.set(name, value);
                sc.params = p.to_text();
                Ok(())
            }
            Target::Field("noise_seed") => {
                sc.noise_seed = value as u64;
                Ok(())
            }
            Target::Field(key) => sc.set(key, &num(value).to_string()),
        }
    }
}

/// The values of a spec and whether they are spaced in log.
fn values(spec: &str, at: usize) -> Result<(Vec<f64>, bool)> {
    let whole = (at, at + spec.len());
    if spec.contains(',') {
        let mut out = Vec::new();
        let mut pos = at;
        for part in spec.split(',') {
            out.push(number(part, pos)?);
            pos += part.len() + 1;
        }
        if out.len() > MAX_AXIS_VALUES {
            return Err(err(whole, format!("at most {MAX_AXIS_VALUES} values per axis")));
        }
        return Ok((out, false));
    }
    let parts: Vec<&str> = spec.split(':').collect();
    let mut offsets = Vec::new();
    let mut pos = at;
    for p in &parts {
        offsets.push(pos);
        pos += p.len() + 1;
    }
    let log = parts.len() == 4 && parts[3].trim() == "log";
    match parts.len() {
        1 => Ok((vec![number(parts[0], at)?], false)),
        2 => {
            let (a, b) = (number(parts[0], offsets[0])?, number(parts[1], offsets[1])?);
            let (an, bn) = (num(a), num(b));
            if a.fract() != 0.0 || b.fract() != 0.0 {
                return Err(err(
                    whole,
                    format!("FROM:TO counts whole numbers; for {an} to {bn} give a count: {an}:{bn}:COUNT"),
                ));
            }
            if b < a {
                return Err(err(whole, format!("the range {an}:{bn} is empty: TO must not be below FROM")));
            }
            let count = b - a + 1.0;
            if count > MAX_AXIS_VALUES as f64 {
                return Err(err(whole, format!("{} values; at most {MAX_AXIS_VALUES} per axis", num(count))));
            }
            Ok(((0..count as usize).map(|i| a + i as f64).collect(), false))
        }
        3 | 4 => {
            if parts.len() == 4 && !log {
                return Err(err(
                    (offsets[3], offsets[3] + parts[3].len()),
                    format!("'{}' is not a spacing: write log, or leave it out for even spacing", parts[3].trim()),
                ));
            }
            let (a, b) = (number(parts[0], offsets[0])?, number(parts[1], offsets[1])?);
            let (an, bn) = (num(a), num(b));
            let c = parts[2].trim();
            let count: usize = match c.parse::<usize>() {
                Ok(n) if n <= MAX_AXIS_VALUES => n,
                _ => {
                    return Err(err(
                        (offsets[2], offsets[2] + parts[2].len()),
                        format!("the count must be a whole number from 1 to {MAX_AXIS_VALUES}, not '{c}'"),
                    ))
                }
            };
            if count == 0 {
                return Err(err(whole, "the range is empty: the count is 0".into()));
            }
            if count == 1 && a != b {
                return Err(err(whole, format!("one value cannot span {an} to {bn}: give a count of 2 or more")));
            }
            if log && !(a * b > 0.0) {
                return Err(err(
                    whole,
                    format!("a log axis cannot reach or cross 0 ({an} to {bn}): both ends must be of one sign, not 0"),
                ));
            }
            let last = (count - 1).max(1) as f64;
            let v = (0..count)
                .map(|i| {
                    if i + 1 == count {
                        b
                    } else if log {
                        a * (b / a).powf(i as f64 / last)
                    } else {
                        a + (b - a) * (i as f64 / last)
                    }
                })
                .collect();
            Ok((v, log))
        }
        _ => Err(err(
            whole,
            format!("'{spec}' is not a range: write FROM:TO:COUNT, FROM:TO:COUNT:log, FROM:TO or a list a,b,c"),
        )),
    }
}
