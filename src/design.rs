//! The design of the paper (Theorems 3.1, 3.2 and eq. 35) built from a
//! scenario: every field parsed, the checks that stop a simulation (errors)
//! and those that only warn.

use crate::analysis::{analyze, Analysis};
use crate::error::{Error, ErrorKind};
use crate::poly::C64;
use crate::scenario::FaultMode;
use crate::scenario::Scenario;
use crate::signal::{self, Signal};
use crate::tf::{self, Tf};
use serde::Serialize;

/// A design concern that does not stop the simulation.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Warning {
    pub field: String,
    pub message: String,
}

/// One block's facts, for the design panel and `ftc report`: its name, the
/// field it comes from, its normal form as text, and `ftc analyze`'s facts.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
#[serde(from = "FlatBlockFacts")]
pub struct BlockFacts {
    pub name: String,
    pub field: String,
    pub text: String,
    #[serde(flatten)]
    pub facts: Analysis,
}

/// [`BlockFacts`] as its JSON has it, every field at one level: read without
/// serde's buffering of flattened fields (about 10 KiB of the page's wasm).
#[derive(serde::Deserialize)]
struct FlatBlockFacts {
    name: String,
    field: String,
    text: String,
    num: Vec<f64>,
    den: Vec<f64>,
    poles: Vec<[f64; 2]>,
    zeros: Vec<[f64; 2]>,
    gain: f64,
    relative_degree: i64,
    proper: bool,
    strictly_proper: bool,
    stable: bool,
    minimum_phase: bool,
    dc_gain: Option<f64>,
    cancelled: Vec<[f64; 2]>,
    hidden_unstable: Vec<[f64; 2]>,
    near_cancellations: Vec<[[f64; 2]; 2]>,
}

impl From<FlatBlockFacts> for BlockFacts {
    fn from(f: FlatBlockFacts) -> BlockFacts {
        BlockFacts {
            name: f.name,
            field: f.field,
            text: f.text,
            facts: Analysis {
                num: f.num,
                den: f.den,
                poles: f.poles,
                zeros: f.zeros,
                gain: f.gain,
                relative_degree: f.relative_degree,
                proper: f.proper,
                strictly_proper: f.strictly_proper,
                stable: f.stable,
                minimum_phase: f.minimum_phase,
                dc_gain: f.dc_gain,
                cancelled: f.cancelled,
                hidden_unstable: f.hidden_unstable,
                near_cancellations: f.near_cancellations,
            },
        }
    }
}

#[derive(Clone, Debug)]
pub struct Design {
    pub scenario: Scenario,
    /// Models, known to the estimator and compensator.
    pub g1: Tf,
    pub g2: Tf,
    pub q: Tf,
    /// The estimator's free parameter Q of Theorem 3.1.
    pub q_est: Tf,
    /// The real plants (equal to the models unless the scenario says otherwise).
    pub plant_g1: Tf,
    pub plant_g2: Tf,
    pub r1: Signal,
    pub r2: Signal,
    /// F̂2 = q/G2 (eq. 35).
    pub compensator: Tf,
    /// F1 = [G1(1+Q), G2(1+Q)] (eq. 10).
    pub f1: [Tf; 2],
    /// F2 = -(1+Q) (eq. 11).
    pub f2: Tf,
    pub warnings: Vec<Warning>,
    /// The conditional trigger (`fault_when`), which replaces the fault time.
    pub condition: Option<crate::condition::Condition>,
}

pub use crate::poly::roots_json;

fn facts(name: &str, field: &str, g: &Tf) -> BlockFacts {
    BlockFacts {
        name: name.into(),
        field: field.into(),
        text: g.to_string(),
        facts: analyze(g),
    }
}

/// Roots as text for messages, to six significant digits: `-1, 2 + 3j`.
pub(crate) fn list(r: &[C64]) -> String {
    // Rounding through the exponent form keeps six digits at any magnitude
    // and drops the noise of computed roots (100.0000000000001 reads 100).
    let short = |x: f64| {
        let v: f64 = crate::decimal::parse_f64(&crate::decimal::exp_fixed(x, 5).to_string()).unwrap_or(x);
        crate::decimal::num(v).to_string()
    };
    r.iter()
        .map(|z| {
            if z.im == 0.0 {
                short(z.re)
            } else {
                let sign = if z.im < 0.0 { '-' } else { '+' };
                format!("{} {sign} {}j", short(z.re), short(z.im.abs()))
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// F̂2 = q/G2 (eq. 35), or the error that says why it cannot be built.
fn compensator_of(g2: &Tf, q: &Tf) -> Result<Tf, Error> {
    if g2.is_zero() {
        return Err(Error::new(
            ErrorKind::Design,
            "G2 is zero: plant 2 cannot take over, and q/G2 does not exist",
        )
        .in_field("g2"));
    }
    let c = q.div(g2).map_err(|e| e.in_field("q"))?;
    if c.is_proper() {
        return Ok(c);
    }
    let need = g2.relative_degree();
    Err(Error::new(
        ErrorKind::Design,
        format!(
            "q/G2 = {c} is improper by {} degree(s): q needs relative degree at least {need} (that of G2), it has {}; try q = 1/(0.01*s+1){}",
            -c.relative_degree(),
            q.relative_degree(),
            if need > 1 { format!("^{need}") } else { String::new() }
        ),
    )
    .in_field("q"))
}

impl Design {
    /// The longest sample step that samples every sinusoid of r1 and r2 at least
    /// 4 times a period (π/2 over the fastest ω; infinite without one): past it
    /// the traces alias, and a run warns on the step.
    pub fn alias_free_step(&self) -> f64 {
        let fastest = [&self.r1, &self.r2]
            .iter()
            .flat_map(|r| &r.terms)
            .filter_map(|(k, b)| match b {
                crate::signal::Basis::Sin(w, _) if *k != 0.0 => Some(w.abs()),
                _ => None,
            })
            .fold(0.0, f64::max);
        std::f64::consts::FRAC_PI_2 / fastest
    }

    /// Parses and checks everything; all errors at once, each naming its field.
    ///
    /// Long because every field is parsed and checked in the form's order and one error does not stop the others: each step reads what the ones before it built.
    pub fn build(sc: &Scenario) -> Result<Design, Vec<Error>> {
        let mut errs = sc.check_numbers();
        let params = crate::param::Params::parse(&sc.params).unwrap_or_else(|e| {
            errs.push(e.in_field("params"));
            crate::param::Params::default()
        });
        let mut used = Vec::new();
        let mut parse_tf = |field: &str, text: &str, empty_ok: bool| -> Option<Tf> {
            if empty_ok && text.trim().is_empty() {
                return None;
            }
            match tf::parse_with(text, &params, &mut used) {
                Ok(g) => Some(g),
                Err(e) => {
                    errs.push(e.in_field(field));
                    None
                }
            }
        };
        let g1 = parse_tf("g1", &sc.g1, false);
        let g2 = parse_tf("g2", &sc.g2, false);
        let q = parse_tf("q", &sc.q, false);
        let q_est = if sc.q_est.trim().is_empty() {
            Some(Tf::constant(0.0))
        } else {
            parse_tf("Q", &sc.q_est, false)
        };
        let pg1 = parse_tf("plant_g1", &sc.plant_g1, true);
        let pg2 = parse_tf("plant_g2", &sc.plant_g2, true);
        let mut parse_sig = |field: &str, text: &str| match signal::parse_with(text, &params, &mut used) {
            Ok(s) => Some(s),
            Err(e) => {
                errs.push(e.in_field(field));
                None
            }
        };
        let r1 = parse_sig("r1", &sc.r1);
        let r2 = parse_sig("r2", &sc.r2);
        let condition = if sc.fault_when.trim().is_empty() {
            None
        } else {
            match crate::condition::Condition::parse(&sc.fault_when) {
                Ok(c) => Some(c),
                Err(e) => {
                    errs.push(e);
                    None
                }
            }
        };
        // Checks that need only some of the fields run even when others failed to
        // parse, so that every problem shows at once.
        let improper = |field: &str, name: &str, g: &Tf| {
            Error::new(
                ErrorKind::Design,
                format!(
                    "{name} = {g} is improper by {} degree(s): a physical block needs at least as many poles as zeros",
                    -g.relative_degree()
                ),
            )
            .in_field(field)
        };
        for (field, name, g) in [
            ("g1", "G1", &g1),
            ("g2", "G2", &g2),
            ("plant_g1", "the real G1", &pg1),
            ("plant_g2", "the real G2", &pg2),
        ] {
            if let Some(g) = g.as_ref().filter(|g| !g.is_proper()) {
                errs.push(improper(field, name, g));
            }
        }
        if let Some(qe) = q_est.as_ref().filter(|g| !g.is_proper()) {
            errs.push(
                Error::new(
                    ErrorKind::Design,
                    format!("Q = {qe} is improper: Theorem 3.1 takes Q stable and proper (in RH∞)"),
                )
                .in_field("Q"),
            );
        }
        if let Some(qq) = q.as_ref().filter(|g| !g.is_proper()) {
            errs.push(improper("q", "q", qq));
        }
        let compensator = match (&g2, &q) {
            (Some(g2), Some(q)) => match compensator_of(g2, q) {
                Ok(c) => Some(c),
                Err(e) => {
                    errs.push(e);
                    None
                }
            },
            _ => None,
        };
        let (Some(g1), Some(g2), Some(q), Some(q_est), Some(r1), Some(r2)) =
            (g1, g2, q, q_est, r1, r2)
        else {
            return Err(errs);
        };
        let plant_g1 = pg1.unwrap_or_else(|| g1.clone());
        let plant_g2 = pg2.unwrap_or_else(|| g2.clone());
        // Poles beyond MAX_RATE put time scales into one exact step that double
        // precision cannot hold apart (and q/G2's poles are G2's zeros and q's poles).
        for (field, g) in [
            ("g1", &g1),
            ("g2", &g2),
            ("q", &q),
            ("Q", &q_est),
            ("plant_g1", &plant_g1),
            ("plant_g2", &plant_g2),
        ]
        .into_iter()
        .chain(compensator.iter().map(|c| ("q", c)))
        {
            let typed = !field.starts_with("plant") || !sc.get(field).trim().is_empty();
            let fastest = g.poles().iter().map(|p| p.norm()).fold(0.0, f64::max);
            if typed && fastest > crate::signal::MAX_RATE && !errs.iter().any(|e| e.field == field)
            {
                errs.push(
                    Error::new(
                        ErrorKind::Limit,
                        format!(
                            "a pole of magnitude {} per second is faster than the simulation resolves (at most {}): \
                             use slower dynamics, or leave the fast part out (a static gain)",
                            crate::tf::fmt_num(fastest),
                            crate::decimal::exp(crate::signal::MAX_RATE)
                        ),
                    )
                    .in_field(field),
                );
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let compensator = compensator.expect("set when no error");
        let one_q = Tf::constant(1.0)
            .add(&q_est)
            .map_err(|e| vec![e.in_field("Q")])?;
        let f1 = [
            g1.mul(&one_q).map_err(|e| vec![e])?,
            g2.mul(&one_q).map_err(|e| vec![e])?,
        ];
        let f2 = one_q.scale(-1.0);

        let mut warnings = Vec::new();
        let mut warn = |field: &str, message: String| {
            warnings.push(Warning {
                field: field.into(),
                message,
            })
        };
        let unused: Vec<&str> = params
            .names()
            .into_iter()
            .filter(|n| !used.iter().any(|u| u == n))
            .collect();
        if !unused.is_empty() {
            warn(
                "params",
                format!(
                    "{} {} defined but used in no field: use {} by name in an expression, or remove {}",
                    unused.join(", "),
                    if unused.len() == 1 { "is" } else { "are" },
                    if unused.len() == 1 { "it" } else { "them" },
                    if unused.len() == 1 { "it" } else { "them" },
                ),
            );
        }
        // `1/(2s+1)(s+3)` is (s+3)/(2s+1): said, with the parentheses that make it one denominator.
        for field in ["g1", "g2", "q", "Q", "plant_g1", "plant_g2"] {
            let text = sc.get(field);
            let (_, body) = crate::expr::strip_label(&text, "s");
            if let Some((div, next)) = crate::expr::product_after_division(body) {
                let (d, n) = (&body[div.0..div.1], &body[next.0..next.1]);
                warn(
                    field,
                    format!(
                        "'/{d}{n}' divides by {d} only and then multiplies by {n} (juxtaposition binds like *); \
                         if both are the denominator, write /({d}{n})"
                    ),
                );
            }
        }
        if sc.fault_time >= sc.t_end && sc.fault_when.trim().is_empty() {
            let when = if sc.fault_time > sc.t_end { "after" } else { "at" };
            warn(
                "fault_time",
                format!(
                    "the fault time {} s is {when} the horizon {} s: the plant stays normal throughout the run",
                    crate::tf::fmt_num(sc.fault_time),
                    crate::tf::fmt_num(sc.t_end)
                ),
            );
        } else if let Some(r) = sc.repair_time.filter(|&r| r >= sc.t_end) {
            warn(
                "repair_time",
                format!(
                    "the repair time {} s is not before the horizon {} s: the run ends before the repair",
                    crate::tf::fmt_num(r),
                    crate::tf::fmt_num(sc.t_end)
                ),
            );
        }
        for (field, name, g) in [
            ("g1", "G1", &g1),
            ("g2", "G2", &g2),
            ("q", "q", &q),
            ("Q", "Q", &q_est),
            ("plant_g1", "the real G1", &plant_g1),
            ("plant_g2", "the real G2", &plant_g2),
        ] {
            if field.starts_with("plant") && sc.get(field).trim().is_empty() {
                continue;
            }
            if !g.is_stable() {
                let unstable: Vec<C64> = g.poles().into_iter().filter(|p| p.re >= 0.0).collect();
                warn(
                    field,
                    format!(
                        "{name} is unstable (poles at {}): the paper's method is for stable plants and filters, so the \
                         signals will grow",
                        list(&unstable)
                    ),
                );
            }
            if let Some((z, p)) = g.near_cancellations().first() {
                warn(
                    field,
                    format!(
                        "{name} has a zero at {} and a pole at {} within 0.1 % of each other, kept apart: they do not \
                         cancel to double precision, and the response near them is sensitive to every digit",
                        list(&[*z]),
                        list(&[*p])
                    ),
                );
            }
            let hidden = g.hidden_unstable();
            if !hidden.is_empty() {
                warn(
                    field,
                    format!(
                        "{name} had the factor(s) at {} cancelled: that mode is unstable and hidden, not removed; a real \
                         system built this way would not be internally stable",
                        list(&hidden)
                    ),
                );
            }
        }
        if !g2.is_minimum_phase() {
            let bad: Vec<C64> = g2.zeros().into_iter().filter(|z| z.re >= 0.0).collect();
            warn(
                "g2",
                format!(
                    "G2 is not minimum phase (zeros at {}): they become poles of q/G2, so the compensator is unstable \
                     and u2 diverges after the fault (y follows once rounding undoes the cancellation)",
                    list(&bad)
                ),
            );
        }
        // Rounding in the loop grows with q/G2's direct gain: at 1e12 (q = 1/(1e-4 s+1)³
        // over G2 = 1/(s+1)³) the traces are off by 1e3 at dt = 0.01; at 1e9 they hold.
        if compensator.relative_degree() == 0 && compensator.gain().abs() > 1e10 {
            warn(
                "q",
                format!(
                    "q/G2's direct gain is {}: the loop's rounding grows as much, and the traces may be far from exact; \
                     use a slower q",
                    crate::factored::short(compensator.gain().abs())
                ),
            );
        }
        if one_q.is_zero() {
            warn("Q", "1 + Q is zero: the estimator d̂ = (1+Q)(G1u1 + G2u2 − y) is identically zero and sees no fault".into());
        } else if !q_est.is_zero() {
            warn(
                "Q",
                "Q ≠ 0: the estimator still reads 0 while the plant is normal (Theorem 3.1), but after the fault \
                 d̂ = (1+Q)·G1u1 instead of G1u1 (Theorem 3.2 needs Q = 0)"
                    .into(),
            );
        }
        if sc.severity == 0.0 && sc.fault_mode.is_loss() {
            warn(
                "severity",
                "the severity is 0: the fault changes nothing".into(),
            );
        }
        if !sc.fault_mode.is_loss() && sc.severity != 1.0 {
            warn(
                "severity",
                format!(
                    "the severity scales the loss modes only; a {} fault is set by its kind and the fault value",
                    sc.fault_mode.name()
                ),
            );
        }
        if matches!(sc.fault_mode, FaultMode::Bias | FaultMode::Drift) && sc.fault_value == 0.0 {
            warn(
                "fault_value",
                format!(
                    "the fault value is 0: a {} of 0 changes nothing",
                    sc.fault_mode.name()
                ),
            );
        }
        let d = Scenario::default();
        for (field, needs, set) in [
            (
                "detect_dwell",
                "a detection threshold",
                sc.detect_threshold.is_some(),
            ),
            ("noise_dt", "a noise RMS above 0", sc.noise_rms > 0.0),
            ("noise_seed", "a noise RMS above 0", sc.noise_rms > 0.0),
        ] {
            if !set && sc.get(field) != d.get(field) {
                warn(
                    field,
                    format!("this field acts only with {needs}: it is not used"),
                );
            }
        }
        if sc.u2_limit.is_none() && sc.estimator_input == crate::scenario::EstimatorInput::Commanded
        {
            warn(
                "estimator_input",
                "without a u2 limit the commanded and the applied u2 are the same: set a limit to see the difference".into(),
            );
        }
        if !sc.fault_when.trim().is_empty() && sc.fault_time != Scenario::default().fault_time {
            warn(
                "fault_time",
                "the condition (fault when) sets the fault time: the fault time field is not used"
                    .into(),
            );
        }
        if sc.fault_value != 0.0 && !matches!(sc.fault_mode, FaultMode::Bias | FaultMode::Drift) {
            warn(
                "fault_value",
                "the fault value sets a bias or a drift; this fault mode does not use it".into(),
            );
        }
        Ok(Design {
            scenario: sc.clone(),
            g1,
            g2,
            q,
            q_est,
            plant_g1,
            plant_g2,
            r1,
            r2,
            compensator,
            f1,
            f2,
            warnings,
            condition,
        })
    }

    pub fn mismatch_g1(&self) -> bool {
        self.plant_g1 != self.g1
    }
    pub fn mismatch_g2(&self) -> bool {
        self.plant_g2 != self.g2
    }

    /// Facts about every block, in the order the design panel lists them.
    pub fn blocks(&self) -> Vec<BlockFacts> {
        let mut v = vec![
            facts("G1", "g1", &self.g1),
            facts("G2", "g2", &self.g2),
            facts("q", "q", &self.q),
            facts("Q", "Q", &self.q_est),
            facts("q/G2 (compensator F̂2, eq. 35)", "q", &self.compensator),
            facts("F11 = G1(1+Q) (eq. 10)", "Q", &self.f1[0]),
            facts("F12 = G2(1+Q) (eq. 10)", "Q", &self.f1[1]),
            facts("F2 = −(1+Q) (eq. 11)", "Q", &self.f2),
        ];
        if self.mismatch_g1() {
            v.push(facts("real G1", "plant_g1", &self.plant_g1));
        }
        if self.mismatch_g2() {
            v.push(facts("real G2", "plant_g2", &self.plant_g2));
        }
        v
    }
}
