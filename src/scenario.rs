//! The scenario: everything a user types, as one serde struct shared by the
//! command line (`--scenario FILE.json`), the page and its URL fragment.
//! Defaults are the paper's numerical example (section 5, eqs. 36–41).

use crate::decimal;
use crate::error::{Error, ErrorKind, Result};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FaultMode {
    /// The paper's fault: plant 1's output stops reaching y; plant 1 keeps running.
    #[default]
    OutputLoss,
    /// u1 stops reaching plant 1, whose output then decays by itself.
    ActuatorLoss,
    /// Plant 1's output freezes at its value at t_f.
    Stuck,
    /// Plant 1's output is offset by the fault value for t > t_f.
    Bias,
    /// Plant 1's output is offset by the fault value times (t − t_f).
    Drift,
}

/// When the compensator F̂ acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Compensate {
    /// Always on, as in the paper's Figure 1.
    #[default]
    Always,
    /// Switched on at the detector's first declaration.
    OnDetection,
}

impl Compensate {
    pub fn parse(s: &str) -> Option<Compensate> {
        match s {
            "always" => Some(Compensate::Always),
            "on-detection" => Some(Compensate::OnDetection),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Compensate::Always => "always",
            Compensate::OnDetection => "on-detection",
        }
    }
}

/// Which u2 the estimator reads when the actuator saturates (`u2_limit`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorInput {
    /// The u2 plant 2 receives, clamp(u2, −U, U): a measured actuator output.
    #[default]
    Applied,
    /// The commanded u2: the saturation error then enters d̂ through q/G2.
    Commanded,
}

impl EstimatorInput {
    pub fn parse(s: &str) -> Option<EstimatorInput> {
        match s {
            "applied" => Some(EstimatorInput::Applied),
            "commanded" => Some(EstimatorInput::Commanded),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            EstimatorInput::Applied => "applied",
            EstimatorInput::Commanded => "commanded",
        }
    }
}

impl FaultMode {
    pub fn parse(s: &str) -> Option<FaultMode> {
        match s {
            "output-loss" => Some(FaultMode::OutputLoss),
            "actuator-loss" => Some(FaultMode::ActuatorLoss),
            "stuck" => Some(FaultMode::Stuck),
            "bias" => Some(FaultMode::Bias),
            "drift" => Some(FaultMode::Drift),
            _ => None,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            FaultMode::OutputLoss => "output-loss",
            FaultMode::ActuatorLoss => "actuator-loss",
            FaultMode::Stuck => "stuck",
            FaultMode::Bias => "bias",
            FaultMode::Drift => "drift",
        }
    }
    pub const ALL: [FaultMode; 5] = [
        FaultMode::OutputLoss,
        FaultMode::ActuatorLoss,
        FaultMode::Stuck,
        FaultMode::Bias,
        FaultMode::Drift,
    ];
    /// The loss modes scale with the severity; stuck, bias and drift do not.
    pub fn is_loss(self) -> bool {
        matches!(self, FaultMode::OutputLoss | FaultMode::ActuatorLoss)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Model of plant 1, G1(s).
    #[serde(deserialize_with = "tf_json::deserialize")]
    pub g1: String,
    /// Model of plant 2, G2(s).
    #[serde(deserialize_with = "tf_json::deserialize")]
    pub g2: String,
    /// The low-pass q(s) of the compensator q/G2 (eq. 35).
    #[serde(deserialize_with = "tf_json::deserialize")]
    pub q: String,
    /// The estimator's free parameter Q(s) of Theorem 3.1; 0 is Theorem 3.2's choice.
    #[serde(rename = "Q")]
    #[serde(deserialize_with = "tf_json::deserialize")]
    pub q_est: String,
    pub r1: String,
    pub r2: String,
    /// The fault acts for t > fault_time.
    pub fault_time: f64,
    pub fault_mode: FaultMode,
    /// 1 is total loss, 0.4 a 40 % loss of effectiveness.
    pub severity: f64,
    /// The real plant 1 when it differs from the model; empty means equal.
    #[serde(deserialize_with = "tf_json::deserialize")]
    pub plant_g1: String,
    /// The real plant 2 when it differs from the model; empty means equal.
    #[serde(deserialize_with = "tf_json::deserialize")]
    pub plant_g2: String,
    pub t_end: f64,
    pub dt: f64,
    /// The offset of a bias fault, or the slope (per second) of a drift.
    #[serde(skip_serializing_if = "is_zero")]
    pub fault_value: f64,
    /// The fault ends here (plant 1 restored, state continuous); none: never.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repair_time: Option<f64>,
    /// A condition such as `y > 0.9`: the fault happens the first time it holds,
    /// instead of at `fault_time`. Empty: off.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub fault_when: String,
    /// Plant 2 receives clamp(u2, −U, U); none: no limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u2_limit: Option<f64>,
    #[serde(skip_serializing_if = "is_applied")]
    pub estimator_input: EstimatorInput,
    /// The detector's threshold H on |d̂|; none: no detector.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detect_threshold: Option<f64>,
    /// How long |d̂| > H must hold before a fault is declared, seconds.
    #[serde(skip_serializing_if = "is_zero")]
    pub detect_dwell: f64,
    #[serde(skip_serializing_if = "is_always")]
    pub compensate: Compensate,
    /// RMS of the white Gaussian noise on the measured y; 0: none.
    #[serde(skip_serializing_if = "is_zero")]
    pub noise_rms: f64,
    #[serde(skip_serializing_if = "is_one")]
    pub noise_seed: u64,
    /// How long each noise value holds (a multiple of dt); none: dt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_dt: Option<f64>,
    /// Named parameters, `k=1.2, tau=0.01`, used by name in the expression
    /// fields; in JSON an object `{"k": 1.2}` (or this text).
    #[serde(skip_serializing_if = "String::is_empty", with = "params_json")]
    pub params: String,
}

/// `params` in JSON: an object of numbers when the text reads as parameters
/// without slider ranges, the text itself otherwise (so a scenario with a
/// typo, or with `k=1.2 in 0.5..2`, still round-trips).
mod params_json {
    use crate::param::{definitions, Params};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(text: &String, s: S) -> Result<S::Ok, S::Error> {
        match definitions(text) {
            Ok(defs) if defs.iter().all(|d| d.range.is_none()) => {
                s.collect_map(defs.into_iter().map(|d| (d.name, d.value)))
            }
            _ => text.serialize(s),
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Form {
        Text(String),
        Map(std::collections::BTreeMap<String, f64>),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
        Ok(match Form::deserialize(d)? {
            Form::Text(t) => t,
            Form::Map(m) => {
                let mut p = Params::default();
                for (k, v) in m {
                    p.set(&k, v);
                }
                p.to_text()
            }
        })
    }
}

/// A transfer function in JSON: its text, or its coefficients as
/// python-control and MATLAB hold them, `{"num": [1, 3], "den": [1, 3, 2]}`
/// or `[[1, 3], [1, 3, 2]]`, highest power first; read as the text
/// `tf([1, 3], [1, 3, 2])`, which the field then shows.
mod tf_json {
    use serde::{Deserialize, Deserializer};

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Form {
        Text(String),
        Fraction { num: Coefficients, den: Coefficients },
        /// Two lists: `[1, 2]` (two numbers) is not read as tf(1, 2).
        Pair(Vec<f64>, Vec<f64>),
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Coefficients {
        One(f64),
        List(Vec<f64>),
    }

    impl Coefficients {
        fn into_vec(self) -> Vec<f64> {
            match self {
                Coefficients::One(v) => vec![v],
                Coefficients::List(v) => v,
            }
        }
    }

    /// `[1, 3, 2]`, each number in the crate's shortest form that reads back to it.
    fn list(v: &[f64]) -> String {
        let items: Vec<String> = v.iter().map(|&x| crate::tf::fmt_num(x)).collect();
        format!("[{}]", items.join(", "))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
        Ok(match Form::deserialize(d)? {
            Form::Text(t) => t,
            Form::Fraction { num, den } => format!("tf({}, {})", list(&num.into_vec()), list(&den.into_vec())),
            Form::Pair(num, den) => format!("tf({}, {})", list(&num), list(&den)),
        })
    }
}

/// A number as a numeric field reads it: a decimal point (a comma is said,
/// not dropped), the minus sign U+2212 that papers paste as a minus, finite.
pub fn parse_number(v: &str) -> Result<f64> {
    let lead = v.len() - v.trim_start().len();
    let t = v.trim();
    let span = (lead, lead + t.len());
    if let Some(c) = t.find(',') {
        return Err(Error::at(
            ErrorKind::Syntax,
            (lead + c, lead + c + 1),
            format!("a comma is not a decimal point here: write {}", t.replace(',', ".")),
        ));
    }
    let ascii = t.replace('\u{2212}', "-");
    match crate::decimal::parse_f64(&ascii) {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) if x.is_nan() => Err(Error::at(
            ErrorKind::Syntax,
            span,
            format!("'{t}' is not a number: write numbers as 3, 0.01 or 1e-3"),
        )),
        Ok(_) => Err(Error::at(
            ErrorKind::Syntax,
            span,
            format!("'{t}' is too large for double precision (at most about 1.8e308)"),
        )),
        Err(_) if t.is_empty() => Err(Error::at(ErrorKind::Syntax, (0, v.len()), "the field is empty: type a number")),
        Err(_) => Err(Error::at(
            ErrorKind::Syntax,
            span,
            format!("'{t}' is not a number: write numbers as 3, 0.01 or 1e-3"),
        )),
    }
}

fn is_one(v: &u64) -> bool {
    *v == 1
}

fn is_always(v: &Compensate) -> bool {
    *v == Compensate::Always
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn is_applied(v: &EstimatorInput) -> bool {
    *v == EstimatorInput::Applied
}

/// Most samples a run may have: 5e6 samples of 11 traces is about 440 MB.
pub const MAX_SAMPLES: usize = 5_000_000;
/// A step to suggest: up to two significant digits, never below `x`.
fn round_up(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let unit = 10f64.powf(x.log10().floor() - 1.0);
    let r = (x / unit).ceil() * unit;
    // Rounding in the product may land a hair below x.
    if r < x {
        r + unit
    } else {
        r
    }
}

/// Most samples a run in the page may have: 14 traces of 500,000 samples are
/// 56 MB in the worker; the command line goes to [`MAX_SAMPLES`].
pub const PAGE_MAX_SAMPLES: usize = 500_000;

impl Default for Scenario {
    fn default() -> Scenario {
        Scenario {
            g1: "(s+3)/((s+1)(s+2))".into(),
            g2: "(s+6)/((s+4)(s+5))".into(),
            q: "1/(0.01s+1)".into(),
            q_est: "0".into(),
            r1: "sin(0.4*pi*t)".into(),
            r2: "sin(0.4*pi*t)".into(),
            fault_time: 10.0,
            fault_mode: FaultMode::OutputLoss,
            severity: 1.0,
            plant_g1: String::new(),
            plant_g2: String::new(),
            t_end: 20.0,
            dt: 0.001,
            fault_value: 0.0,
            repair_time: None,
            fault_when: String::new(),
            u2_limit: None,
            estimator_input: EstimatorInput::Applied,
            detect_threshold: None,
            detect_dwell: 0.0,
            compensate: Compensate::Always,
            noise_rms: 0.0,
            noise_seed: 1,
            noise_dt: None,
            params: String::new(),
        }
    }
}

pub use crate::field::{find_field, Field, Section, FIELDS, FIELD_COUNT, FIELD_TABLE};

impl Scenario {
    /// The scenario from field texts by key (the page's), or every field's error.
    pub fn from_texts(
        texts: &std::collections::HashMap<String, String>,
    ) -> std::result::Result<Scenario, Vec<crate::error::Error>> {
        let mut sc = Scenario::default();
        let mut errs = Vec::new();
        for f in FIELDS {
            if let Some(v) = texts.get(f) {
                if let Err(e) = sc.set(f, v) {
                    errs.push(e);
                }
            }
        }
        if errs.is_empty() {
            Ok(sc)
        } else {
            Err(errs)
        }
    }

    pub fn from_json(text: &str) -> Result<Scenario> {
        serde_json::from_str(text).map_err(|e| {
            Error::new(ErrorKind::Format, format!("the scenario is not valid: {e}"))
                .in_field("scenario")
        })
    }
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Samples per noise value (the noise step over dt), with noise.
    pub fn noise_every(&self) -> usize {
        self.noise_dt
            .map_or(1, |tn| (tn / self.dt).round().max(1.0) as usize)
    }

    /// Number of samples on the grid 0, dt, 2dt, … ≤ t_end, in f64: a count
    /// past usize (4e9 on wasm32) must not saturate and then wrap to 0.
    fn samples_f64(&self) -> f64 {
        ((self.t_end / self.dt) * (1.0 + 4.0 * f64::EPSILON)).floor() + 1.0
    }

    /// Number of samples on the grid 0, dt, 2dt, … ≤ t_end (saturating: the
    /// budgets are checked in f64 before any run).
    pub fn samples(&self) -> usize {
        (self.samples_f64() as usize).max(1)
    }

    /// The page's memory budget, on the field that sets it.
    pub fn check_page_budget(&self) -> Result<()> {
        let n = self.samples_f64();
        if n > PAGE_MAX_SAMPLES as f64 {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "{} samples requested; the page simulates at most {PAGE_MAX_SAMPLES}: make the step at least {} s \
                     or the horizon shorter (ftc simulate on the command line goes to {MAX_SAMPLES})",
                    count_text(n),
                    crate::tf::fmt_num(round_up(self.t_end / (PAGE_MAX_SAMPLES - 1) as f64))
                ),
            )
            .in_field("dt"));
        }
        Ok(())
    }

    /// Checks the numeric fields; every problem, not only the first.
    ///
    /// Long because it is one check per numeric field, in the field table's order.
    pub fn check_numbers(&self) -> Vec<Error> {
        let mut errs = Vec::new();
        let limit = |field: &str, msg: String| Error::new(ErrorKind::Limit, msg).in_field(field);
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            errs.push(limit(
                "t_end",
                format!(
                    "the horizon must be a positive number of seconds, not {}",
                    decimal::num(self.t_end)
                ),
            ));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            errs.push(limit(
                "dt",
                format!(
                    "the sample step must be a positive number of seconds, not {}",
                    decimal::num(self.dt)
                ),
            ));
        }
        if errs.is_empty() {
            let n = self.t_end / self.dt;
            // One step at least: a run of the sample at t = 0 alone has no plot and
            // no metric after the fault.
            if n < 1.0 {
                errs.push(limit(
                    "dt",
                    format!(
                        "the sample step ({} s) is longer than the horizon ({} s): no sample follows t = 0; try {} s",
                        crate::tf::fmt_num(self.dt),
                        crate::tf::fmt_num(self.t_end),
                        crate::tf::fmt_num(self.t_end / 1000.0)
                    ),
                ));
            }
            if n + 1.0 > MAX_SAMPLES as f64 {
                errs.push(limit(
                    "dt",
                    format!(
                        "{} samples requested, at most {MAX_SAMPLES} are allowed: make the step at least {} s or the horizon shorter",
                        count_text(n.floor() + 1.0),
                        crate::tf::fmt_num(round_up(self.t_end / (MAX_SAMPLES - 1) as f64))
                    ),
                ));
            }
        }
        // A fault after the horizon is allowed (the plant stays normal in view,
        // a design warning says so): shortening the horizon is no error.
        if !self.fault_time.is_finite() || self.fault_time < 0.0 {
            errs.push(limit(
                "fault_time",
                format!(
                    "the fault time must be a number of seconds, 0 or more, not {}",
                    decimal::num(self.fault_time)
                ),
            ));
        }
        if !self.fault_value.is_finite() {
            errs.push(limit(
                "fault_value",
                format!(
                    "the fault value must be a finite number, not {}",
                    decimal::num(self.fault_value)
                ),
            ));
        }
        if let Some(r) = self.repair_time {
            if !r.is_finite() || r < 0.0 {
                errs.push(limit(
                    "repair_time",
                    format!("the repair time must be a number of seconds, 0 or more, or empty for never, not {}", decimal::num(r)),
                ));
            } else if self.fault_when.trim().is_empty() && r <= self.fault_time {
                errs.push(limit(
                    "repair_time",
                    format!(
                        "the repair time ({} s) must come after the fault time ({} s); leave it empty for a fault that lasts",
                        decimal::num(r),
                        decimal::num(self.fault_time)
                    ),
                ));
            }
        }
        if let Some(u) = self.u2_limit {
            if !(u.is_finite() && u > 0.0) {
                errs.push(limit(
                    "u2_limit",
                    format!("the u2 limit must be a positive number, or empty for none, not {}", decimal::num(u)),
                ));
            }
        }
        if let Some(h) = self.detect_threshold {
            if !(h.is_finite() && h > 0.0) {
                errs.push(limit(
                    "detect_threshold",
                    format!("the detection threshold must be a positive number, or empty for no detector, not {}", decimal::num(h)),
                ));
            }
        }
        if !(self.detect_dwell.is_finite() && self.detect_dwell >= 0.0) {
            errs.push(limit(
                "detect_dwell",
                format!(
                    "the dwell must be a number of seconds, 0 or more, not {}",
                    decimal::num(self.detect_dwell)
                ),
            ));
        }
        if !(self.noise_rms.is_finite() && (0.0..=1e100).contains(&self.noise_rms)) {
            errs.push(limit(
                "noise_rms",
                format!(
                    "the noise RMS must be a number from 0 (no noise) to 1e100, not {}",
                    decimal::num(self.noise_rms)
                ),
            ));
        }
        if let (Some(tn), true) = (self.noise_dt, self.noise_rms > 0.0) {
            let ratio = tn / self.dt;
            if !(tn.is_finite() && tn > 0.0) {
                errs.push(limit(
                    "noise_dt",
                    format!("the noise step must be a positive number of seconds, or empty for the sample step, not {}", decimal::num(tn)),
                ));
            } else if self.t_end.is_finite() && tn > self.t_end {
                errs.push(limit(
                    "noise_dt",
                    format!("the noise step ({} s) is longer than the horizon ({} s): one value would hold throughout", decimal::num(tn), decimal::num(self.t_end)),
                ));
            } else if !(ratio.round() >= 1.0 && (ratio - ratio.round()).abs() <= 1e-9 * ratio) {
                errs.push(limit(
                    "noise_dt",
                    format!(
                        "the noise step ({} s) must be a whole multiple of the sample step ({} s), so the noise changes at samples; try {} s",
                        decimal::num(tn),
                        decimal::num(self.dt),
                        crate::tf::fmt_num(ratio.round().max(1.0) * self.dt)
                    ),
                ));
            }
        }
        if self.compensate == Compensate::OnDetection && self.detect_threshold.is_none() {
            errs.push(limit(
                "compensate",
                "compensation on detection needs a detector: set a detection threshold, or compensate always".into(),
            ));
        }
        if !(self.severity.is_finite() && (0.0..=1.0).contains(&self.severity)) {
            errs.push(limit(
                "severity",
                format!(
                    "the severity must lie in [0, 1] (1 is total loss), not {}",
                    decimal::num(self.severity)
                ),
            ));
        }
        errs
    }

    /// The scenario as a URL fragment: `g1=...&g2=...`, each value percent-encoded.
    /// Only fields that differ from the defaults are written, so links stay short.
    pub fn to_fragment(&self) -> String {
        let d = Scenario::default();
        let mut parts = Vec::new();
        for f in FIELDS {
            let (v, dv) = (self.get(f), d.get(f));
            if v != dv {
                parts.push(format!("{f}={}", encode(&v)));
            }
        }
        parts.join("&")
    }

    /// A link's fields as texts, for the page: each known field with its decoded
    /// text, parsed or not (a field that does not parse keeps its text, and the
    /// run's error says so under it), and what could not be read (an unknown
    /// field, a value that is not percent-encoding), in words.
    pub fn fragment_texts(frag: &str) -> (Vec<(&'static str, String)>, Vec<String>) {
        let (mut texts, mut odd) = (Vec::new(), Vec::new());
        for (k, v) in fragment_parts(frag) {
            match (FIELDS.iter().find(|&&f| f == k), v) {
                (Some(&f), Some(v)) => {
                    // The last of a repeated key is kept, and the link says so.
                    if let Some(i) = texts.iter().position(|(g, _)| *g == f) {
                        texts.remove(i);
                        let note = format!("'{f}' appears more than once: the last value is kept");
                        if !odd.contains(&note) {
                            odd.push(note);
                        }
                    }
                    texts.push((f, v))
                }
                (Some(_), None) => odd.push(format!("the value of '{k}' is not valid percent-encoding")),
                (None, _) => odd.push(format!("'{k}' is not a field")),
            }
        }
        (texts, odd)
    }

    /// Reads a fragment written by [`Scenario::to_fragment`]; unknown keys are an error.
    pub fn from_fragment(frag: &str) -> Result<Scenario> {
        let mut s = Scenario::default();
        for (k, v) in fragment_parts(frag) {
            let v = v.ok_or_else(|| {
                Error::new(
                    ErrorKind::Format,
                    format!("the link's value for '{k}' is not valid percent-encoding"),
                )
                .in_field(k)
            })?;
            s.set(k, &v)?;
        }
        Ok(s)
    }

    /// A field's value as text (numbers in shortest round-trip form).
    pub fn get(&self, field: &str) -> String {
        match field {
            "g1" => self.g1.clone(),
            "g2" => self.g2.clone(),
            "q" => self.q.clone(),
            "Q" => self.q_est.clone(),
            "r1" => self.r1.clone(),
            "r2" => self.r2.clone(),
            "fault_time" => decimal::num(self.fault_time).to_string(),
            "fault_mode" => self.fault_mode.name().into(),
            "severity" => decimal::num(self.severity).to_string(),
            "plant_g1" => self.plant_g1.clone(),
            "plant_g2" => self.plant_g2.clone(),
            "t_end" => decimal::num(self.t_end).to_string(),
            "dt" => decimal::num(self.dt).to_string(),
            "fault_value" => decimal::num(self.fault_value).to_string(),
            "repair_time" => self.repair_time.map(|v| decimal::num(v).to_string()).unwrap_or_default(),
            "fault_when" => self.fault_when.clone(),
            "u2_limit" => self.u2_limit.map(|v| decimal::num(v).to_string()).unwrap_or_default(),
            "estimator_input" => self.estimator_input.name().into(),
            "detect_threshold" => self
                .detect_threshold
                .map(|v| decimal::num(v).to_string())
                .unwrap_or_default(),
            "detect_dwell" => decimal::num(self.detect_dwell).to_string(),
            "compensate" => self.compensate.name().into(),
            "noise_rms" => decimal::num(self.noise_rms).to_string(),
            "noise_seed" => format!("{}", self.noise_seed),
            "noise_dt" => self.noise_dt.map(|v| decimal::num(v).to_string()).unwrap_or_default(),
            "params" => self.params.clone(),
            _ => String::new(),
        }
    }

    /// Sets a field from text; numbers must read as numbers.
    pub fn set(&mut self, field: &str, value: &str) -> Result<()> {
        let num = |v: &str| -> Result<f64> { parse_number(v).map_err(|e| e.in_field(field)) };
        // An optional number: empty is off.
        let opt = |v: &str| -> Result<Option<f64>> {
            if v.trim().is_empty() {
                Ok(None)
            } else {
                num(v).map(Some)
            }
        };
        match field {
            "g1" => self.g1 = value.into(),
            "g2" => self.g2 = value.into(),
            "q" => self.q = value.into(),
            "Q" => self.q_est = value.into(),
            "r1" => self.r1 = value.into(),
            "r2" => self.r2 = value.into(),
            "fault_time" => self.fault_time = num(value)?,
            "severity" => self.severity = num(value)?,
            "t_end" => self.t_end = num(value)?,
            "dt" => self.dt = num(value)?,
            "plant_g1" => self.plant_g1 = value.into(),
            "plant_g2" => self.plant_g2 = value.into(),
            "fault_value" => self.fault_value = num(value)?,
            "repair_time" => self.repair_time = opt(value)?,
            "u2_limit" => self.u2_limit = opt(value)?,
            "fault_when" => self.fault_when = value.into(),
            "detect_threshold" => self.detect_threshold = opt(value)?,
            "detect_dwell" => self.detect_dwell = num(value)?,
            "noise_rms" => self.noise_rms = num(value)?,
            "noise_dt" => self.noise_dt = opt(value)?,
            "params" => self.params = value.into(),
            "noise_seed" => {
                self.noise_seed = value.trim().parse::<u64>().map_err(|_| {
                    Error::at(
                        ErrorKind::Syntax,
                        (0, value.len()),
                        format!("'{value}' is not a seed: use a whole number from 0 to 18446744073709551615"),
                    )
                    .in_field(field)
                })?
            }
            "compensate" => {
                self.compensate = Compensate::parse(value.trim()).ok_or_else(|| {
                    Error::at(
                        ErrorKind::Format,
                        (0, value.len()),
                        format!("unknown compensation '{value}': use always or on-detection"),
                    )
                    .in_field(field)
                })?
            }
            "fault_mode" => {
                self.fault_mode = FaultMode::parse(value.trim()).ok_or_else(|| {
                    Error::at(
                        ErrorKind::Format,
                        (0, value.len()),
                        format!(
                            "unknown fault mode '{value}': use one of {}",
                            FaultMode::ALL.map(|m| m.name()).join(", ")
                        ),
                    )
                    .in_field(field)
                })?
            }
            "estimator_input" => {
                self.estimator_input = EstimatorInput::parse(value.trim()).ok_or_else(|| {
                    Error::at(
                        ErrorKind::Format,
                        (0, value.len()),
                        format!("unknown estimator input '{value}': use applied or commanded"),
                    )
                    .in_field(field)
                })?
            }
            _ => {
                return Err(Error::new(
                    ErrorKind::Format,
                    format!(
                        "unknown field '{field}': the fields are {}",
                        FIELDS.join(", ")
                    ),
                )
                .in_field(field))
            }
        }
        Ok(())
    }
}

pub(crate) fn encode(s: &str) -> String {
    let mut out = String::new();
    for b in s.bytes() {
        match b {
            b'A'..=b'Z'
            | b'a'..=b'z'
            | b'0'..=b'9'
            | b'-'
            | b'.'
            | b'_'
            | b'~'
            | b'('
            | b')'
            | b'*'
            | b'/'
            | b'^' => out.push(b as char),
            _ => out.push_str(&format!("%{b:02X}")),
        }
    }
    out
}

/// A fragment's `key=value` parts (a leading `#` dropped), each value decoded,
/// or `None` where it is not valid percent-encoding.
pub(crate) fn fragment_parts(frag: &str) -> impl Iterator<Item = (&str, Option<String>)> {
    frag.trim_start_matches('#')
        .split('&')
        .filter(|p| !p.is_empty())
        .map(|part| {
            let (k, v) = part.split_once('=').unwrap_or((part, ""));
            (k, decode(v))
        })
}

fn decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let h = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(h, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// A count of samples as a reader takes it in: whole below 1e15, else in
/// exponent form to three digits (dt = 1e-300 asks for 2e301, not three
/// hundred digits; t_end = 1e300 for 1e303, not 1.000000000000001e303), and
/// past double precision as such (dt = 5e-324).
fn count_text(n: f64) -> String {
    if n < 1e15 {
        decimal::fixed(n, 0).to_string()
    } else if n.is_finite() {
        let rounded = decimal::parse_f64(&decimal::exp_fixed(n, 2).to_string()).unwrap_or(n);
        crate::tf::fmt_num(rounded)
    } else {
        "more than 1e308".into()
    }
}
