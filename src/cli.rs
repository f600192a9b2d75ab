//! `ftc`: the command line of ftc-playground (the binary is src/bin/ftc.rs).
//!
//! Exit codes: 0 success, 2 bad input or a failed write (the message on stderr
//! starts with `error: `). A closed stdout (`ftc simulate | head -1`) ends the
//! command quietly with 0, as ripgrep does.

use crate::analysis::analyze;
use crate::design::Design;
use crate::error::Error;
use crate::scenario::Scenario;
use crate::simulate;
use std::ffi::OsString;
use std::io::{self, BufWriter, Read, Write};
use std::ops::RangeInclusive;
use std::process::ExitCode;

const USAGE: &str = "usage:
  ftc analyze \"EXPR\"                 facts about one transfer function, as JSON
  ftc simulate [FLAGS] [--format csv|json]   every trace of the scenario
  ftc report [FLAGS] [--goal \"max_error < 0.05 and peak_u2 <= 20\"]   design checks and metrics, as JSON
                                      (with a goal: whether the run meets it, comparison by comparison)
  ftc bench [FLAGS] [--reps N]        time the full re-simulation, as JSON
  ftc sweep --over NAME=FROM:TO:COUNT[:log] [--over ...] [--metrics m1,m2] [--goal \"...\"] [--format csv|json]
            [--summarise AXIS] [--threads N] [--yes] [--out FILE] [FLAGS]   one row per point, streamed in order
            (NAME: a parameter or a numeric field; FROM:TO counts whole numbers; a,b,c lists values)
  ftc plot --figure N [--format svg|png] [--out FILE] [FLAGS]   a figure of the paper (2, 3, 4, 5 recovery, 6 u2, 7 frequency view)
  ftc plot --sweep FILE.csv [--kind lines|heatmap|roc] [--metric NAME] [--format svg|png] [--out FILE]   a sweep's figure
  ftc export --format python|matlab [--out FILE] [FLAGS]   a script that rebuilds the loop with python-control or MATLAB

FLAGS (defaults: the paper's example; --flag VALUE or --flag=VALUE)
  --g1 E --g2 E --q E --Q E --r1 E --r2 E --fault-time T
  --fault-mode output-loss|actuator-loss|stuck|bias|drift --severity S --plant-g1 E --plant-g2 E
  --t-end T --dt H --scenario FILE.json
  --param NAME=VALUE (repeatable) or --params \"k=1.2, tau=0.01\": named parameters, used by name in any expression
beyond the ideal loop (all off by default):
  --fault-value V (bias offset, drift slope per s) --repair-time T --fault-when \"y > 0.9\"
  --u2-limit U --estimator-input applied|commanded
  --detect-threshold H --detect-dwell D --compensate always|on-detection
  --noise-rms S --noise-seed N --noise-dt Tn";

/// `--reps` of `ftc bench`: at least one timing, and a bound so the timings fit in memory.
const REPS: RangeInclusive<usize> = 1..=100_000;
/// `--figure` of `ftc plot`.
const FIGURES: RangeInclusive<u32> = 2..=7;
/// A scenario is a small JSON object; a larger file is a mistake (or /dev/zero).
const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// One line on stderr. A failed write is ignored: there is nowhere left to say
/// so, and `eprintln!` would panic.
pub(crate) fn say(line: &str) {
    let _ = writeln!(io::stderr().lock(), "{line}");
}

pub(crate) fn fail(e: &Error, text: Option<&str>) -> ExitCode {
    say(&format!("error: {e}"));
    if let Some(m) = text.and_then(|t| e.marked(t)) {
        say(&m);
    }
    ExitCode::from(2)
}

pub(crate) fn usage_error(msg: &str) -> ExitCode {
    say(&format!("error: {msg}\n{USAGE}"));
    ExitCode::from(2)
}

/// The end of a command whose output could not be written.
pub(crate) fn write_failed(e: io::Error) -> ExitCode {
    if e.kind() == io::ErrorKind::BrokenPipe {
        // The reader has what it wanted; not an error.
        return ExitCode::SUCCESS;
    }
    say(&format!("error: cannot write output: {e}"));
    ExitCode::from(2)
}

pub(crate) fn put(r: io::Result<()>) -> Result<(), ExitCode> {
    r.map_err(write_failed)
}

/// Writes `v` as one line of JSON (pretty: indented).
fn put_json(out: &mut dyn Write, v: &impl serde::Serialize, pretty: bool) -> Result<(), ExitCode> {
    let r = if pretty {
        serde_json::to_writer_pretty(&mut *out, v)
    } else {
        serde_json::to_writer(&mut *out, v)
    };
    // serde_json hands an io error back unchanged through this conversion.
    put(r.map_err(io::Error::from).and_then(|()| writeln!(out)))
}

struct Opts {
    scenario: Scenario,
    /// `ftc sweep`'s own flags, in order (`--over` repeats).
    sweep: Vec<(String, String)>,
    format: Option<String>,
    reps: usize,
    figure: Option<u32>,
    out: Option<String>,
    goal: Option<String>,
}

/// The flags a command takes besides `--scenario` and the scenario's fields.
fn own_flags(cmd: &str) -> &'static [&'static str] {
    match cmd {
        "simulate" => &["format"],
        "bench" => &["reps"],
        "plot" => &["figure", "format", "out", "sweep", "metric", "kind"],
        "export" => &["format", "out"],
        "report" => &["goal"],
        "sweep" => &["over", "metrics", "goal", "format", "summarise", "summarize", "threads", "yes", "out"],
        _ => &[],
    }
}

/// The scenario field a flag sets (`--fault-time` sets `fault_time`), if it is one.
fn field_of(name: &str) -> Option<String> {
    let f = crate::scenario::FIELD_TABLE
        .iter()
        .find(|f| f.flag.trim_start_matches('-') == name)?;
    Some(f.key.to_string())
}

fn is_flag(cmd: &str, name: &str) -> bool {
    let scenario = cmd != "analyze";
    (scenario && matches!(name, "scenario" | "param"))
        || own_flags(cmd).contains(&name)
        || field_of(name).is_some()
}

/// Reads a scenario file, refusing directories, files over [`MAX_SCENARIO_BYTES`]
/// and text that is not UTF-8.
fn read_scenario(path: &str) -> Result<String, String> {
    let cannot = |e: io::Error| format!("scenario: cannot read {path}: {e}");
    let file = std::fs::File::open(path).map_err(cannot)?;
    if file.metadata().map_err(cannot)?.is_dir() {
        return Err(format!("scenario: {path} is a directory, not a JSON file"));
    }
    let mut bytes = Vec::new();
    // `take` bounds the read even when the size is unknown (a pipe, /dev/zero).
    file.take(MAX_SCENARIO_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() > MAX_SCENARIO_BYTES {
        return Err(format!(
            "scenario: {path} is larger than 1 MiB; a scenario is a small JSON object"
        ));
    }
    String::from_utf8(bytes).map_err(|_| format!("scenario: {path} is not UTF-8 text"))
}

/// A text file of at most `max` bytes.
fn read_bounded(path: &str, max: u64) -> Result<String, String> {
    let cannot = |e: io::Error| format!("cannot read {path}: {e}");
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut bytes = Vec::new();
    file.take(max + 1).read_to_end(&mut bytes).map_err(cannot)?;
    if bytes.len() as u64 > max {
        return Err(format!("{path} is larger than {} MiB", max >> 20));
    }
    String::from_utf8(bytes).map_err(|_| format!("{path} is not UTF-8 text"))
}

/// A whole number in `range`, or a usage error naming the flag and the range.
fn bounded<T>(flag: &str, value: &str, range: RangeInclusive<T>) -> Result<T, ExitCode>
where
    T: std::str::FromStr + PartialOrd + std::fmt::Display,
{
    match value.trim().parse::<T>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => Err(usage_error(&format!(
            "--{flag} takes a whole number from {} to {}, not '{value}'",
            range.start(),
            range.end()
        ))),
    }
}

fn parse_flags(cmd: &str, args: &[String]) -> Result<Opts, ExitCode> {
    let mut o = Opts {
        scenario: Scenario::default(),
        sweep: Vec::new(),
        format: None,
        reps: 50,
        figure: None,
        out: None,
        goal: None,
    };
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut params: Vec<String> = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let arg = args[i].as_str();
        i += 1;
        let Some(body) = arg.strip_prefix("--").filter(|b| !b.is_empty()) else {
            return Err(usage_error(&format!("unexpected argument '{arg}'")));
        };
        // `--flag=value` or `--flag value`.
        let (name, inline) = match body.split_once('=') {
            Some((n, v)) => (n, Some(v.to_string())),
            None => (body, None),
        };
        if !is_flag(cmd, name) {
            let msg = if is_flag("plot", name) || is_flag("bench", name) {
                format!("{cmd} does not take --{name}")
            } else {
                format!("unknown flag --{name}")
            };
            return Err(usage_error(&msg));
        }
        let value = match inline {
            Some(v) => v,
            None if name == "yes" => String::new(),
            None => {
                // A flag right after a flag means the value was left out.
                let next = args.get(i).filter(|v| {
                    !v.strip_prefix("--")
                        .is_some_and(|n| is_flag(cmd, n.split('=').next().unwrap_or(n)))
                });
                let Some(v) = next else {
                    return Err(usage_error(&format!("--{name} needs a value")));
                };
                i += 1;
                v.clone()
            }
        };
        match name {
            "scenario" => {
                let text = read_scenario(&value).map_err(|msg| {
                    say(&format!("error: {msg}"));
                    ExitCode::from(2)
                })?;
                o.scenario = Scenario::from_json(&text).map_err(|e| fail(&e, None))?;
            }
            "param" => params.push(value),
            "format" => o.format = Some(value),
            "out" => {
                if value.is_empty() {
                    return Err(usage_error("--out needs a file name"));
                }
                o.out = Some(value)
            }
            "reps" => o.reps = bounded("reps", &value, REPS)?,
            "goal" => {
                crate::goal::Goal::parse(&value).map_err(|e| fail(&e, Some(&value)))?;
                o.goal = Some(value)
            }
            "over" | "metrics" | "summarise" | "summarize" | "threads" | "yes" | "sweep" | "metric" | "kind" => {
                o.sweep.push((name.to_string(), value))
            }
            "figure" => o.figure = Some(bounded("figure", &value, FIGURES)?),
            _ => sets.extend(field_of(name).map(|f| (f, value))),
        }
    }
    // Flags override the scenario file, whatever their order.
    for (field, value) in sets {
        o.scenario
            .set(&field, &value)
            .map_err(|e| fail(&e, Some(&value)))?;
    }
    // `--param k=1.2` sets one parameter over the file's and --params' values.
    if !params.is_empty() {
        let base = &o.scenario.params;
        let mut all = crate::param::Params::parse(base).map_err(|e| fail(&e.in_field("params"), Some(base)))?;
        for def in &params {
            let one = crate::param::Params::parse(def)
                .map_err(|e| fail(&Error { field: "param".into(), ..e }, Some(def)))?;
            if one.values.len() != 1 {
                return Err(usage_error(&format!("--param takes one NAME=VALUE, not '{def}'")));
            }
            let (k, v) = &one.values[0];
            all.set(k, *v);
        }
        o.scenario.params = all.to_text();
    }
    Ok(o)
}

fn design(sc: &Scenario) -> Result<Design, ExitCode> {
    Design::build(sc).map_err(|errs| {
        for e in &errs {
            say(&format!("error: {e}"));
            if let Some(m) = e.marked(&sc.get(&e.field)) {
                say(&m);
            }
        }
        ExitCode::from(2)
    })
}

/// The warnings of a run on stderr, one a line: `warning: FIELD: message`.
fn warn_all(warnings: &[crate::design::Warning]) {
    for w in warnings {
        if w.field.is_empty() {
            say(&format!("warning: {}", w.message));
        } else {
            say(&format!("warning: {}: {}", w.field, w.message));
        }
    }
}

/// The commands: long because it is one arm a subcommand.
fn run(args: &[String], out: &mut dyn Write) -> Result<(), ExitCode> {
    let Some(cmd) = args.first() else {
        return Err(usage_error("no command given"));
    };
    let rest = &args[1..];
    if rest.iter().any(|a| a == "--help" || a == "-h") {
        return put(writeln!(out, "{USAGE}"));
    }
    match cmd.as_str() {
        "analyze" => {
            let [text] = rest else {
                return Err(usage_error("analyze takes one expression in quotes"));
            };
            let g = crate::tf::parse(text).map_err(|e| fail(&e, Some(text)))?;
            put_json(out, &analyze(&g), false)?;
        }
        "simulate" => {
            let o = parse_flags(cmd, rest)?;
            let format = o.format.as_deref().unwrap_or("csv");
            if !matches!(format, "csv" | "json") {
                return Err(usage_error(&format!(
                    "unknown format '{format}': use csv or json"
                )));
            }
            let d = design(&o.scenario)?;
            let sim = simulate::simulate(&d).map_err(|e| fail(&e, None))?;
            warn_all(&sim.warnings);
            if format == "csv" {
                put(out.write_all(sim.traces.to_csv_with(sim.csv_extra()).as_bytes()))?;
            } else {
                put_json(out, &sim.traces, false)?;
            }
        }
        "report" => {
            let o = parse_flags(cmd, rest)?;
            let d = design(&o.scenario)?;
            let sim = simulate::simulate(&d)
                .map_err(|e| fail(&e, None))?
                .with_frequency(&d);
            let report = serde_json::json!({
                "scenario": o.scenario,
                "blocks": d.blocks(),
                "warnings": sim.warnings,
                "metrics": sim.metrics,
                "loop_poles": sim.loop_poles,
                "states": sim.states,
                "samples": sim.traces.t.len(),
            });
            let mut report = report;
            if let Some(g) = &o.goal {
                let status = crate::goal::Goal::parse(g)
                    .map_err(|e| fail(&e, Some(g)))?
                    .check(&sim, &d);
                report["goal"] = serde_json::to_value(status).unwrap_or_default();
            }
            put_json(out, &report, true)?;
        }
        "bench" => {
            let o = parse_flags(cmd, rest)?;
            let stats = crate::bench::run(&o.scenario, o.reps).map_err(|e| fail(&e, None))?;
            put_json(out, &stats, false)?;
        }
        "plot" if rest.iter().any(|a| a == "--sweep" || a.starts_with("--sweep=")) => {
            let o = parse_flags(cmd, rest)?;
            let get = |k: &str| o.sweep.iter().rev().find(|(n, _)| n == k).map(|(_, v)| v.clone());
            let file = get("sweep").unwrap_or_default();
            let text = read_bounded(&file, 1 << 29).map_err(|msg| {
                say(&format!("error: sweep: {msg}"));
                ExitCode::from(2)
            })?;
            let table = crate::sweep::table::Table::from_csv(&text).map_err(|e| fail(&e, None))?;
            let kind = match get("kind") {
                Some(k) => crate::plot::sweep::Kind::parse(&k)
                    .ok_or_else(|| usage_error(&format!("--kind takes lines, heatmap or roc, not '{k}'")))?,
                None => crate::plot::sweep::Kind::default_for(&table),
            };
            let format = o.format.clone().unwrap_or_else(|| "svg".into());
            let path = o.out.clone().unwrap_or_else(|| format!("sweep.{format}"));
            crate::plot::write_sweep_file(&table, kind, get("metric").as_deref(), &format, &path)
                .map_err(|e| fail(&e, None))?;
            say(&format!("wrote {path}"));
        }
        "plot" => {
            let o = parse_flags(cmd, rest)?;
            let fig = o.figure.unwrap_or(4);
            let format = o.format.clone().unwrap_or_else(|| "svg".into());
            let d = design(&o.scenario)?;
            let sim = simulate::simulate(&d)
                .map_err(|e| fail(&e, None))?
                .with_frequency(&d);
            warn_all(&sim.warnings);
            let path = o
                .out
                .clone()
                .unwrap_or_else(|| format!("figure{fig}.{format}"));
            crate::plot::write_file(&sim, &o.scenario, fig, &format, &path)
                .map_err(|e| fail(&e, None))?;
            say(&format!("wrote {path}"));
        }
        "export" => {
            let o = parse_flags(cmd, rest)?;
            let d = design(&o.scenario)?;
            warn_all(&d.warnings);
            let script = match o.format.as_deref() {
                Some("python") => crate::export::python(&d),
                Some("matlab") => crate::export::matlab(&d),
                other => {
                    return Err(usage_error(&format!(
                        "export takes --format python or --format matlab, not {}",
                        other.map_or("nothing".to_string(), |f| format!("'{f}'"))
                    )))
                }
            }
            .map_err(|e| fail(&e, None))?;
            match &o.out {
                Some(path) => {
                    std::fs::write(path, script).map_err(|e| {
                        say(&format!("error: cannot write {path}: {e}"));
                        ExitCode::from(2)
                    })?;
                    say(&format!("wrote {path}"));
                }
                None => put(out.write_all(script.as_bytes()))?,
            }
        }
        "sweep" => {
            let o = parse_flags(cmd, rest)?;
            return crate::cli_sweep::sweep(o.scenario, &o.sweep, o.goal.as_deref(), o.format.as_deref(), o.out.as_deref(), out);
        }
        "help" | "--help" | "-h" => put(writeln!(out, "{USAGE}"))?,
        other => return Err(usage_error(&format!("unknown command '{other}'"))),
    }
    Ok(())
}

/// The arguments as text; one that is not UTF-8 is a usage error, not a panic.
fn utf8_args(args: impl Iterator<Item = OsString>) -> Result<Vec<String>, ExitCode> {
    args.enumerate()
        .map(|(i, a)| {
            a.into_string().map_err(|a| {
                usage_error(&format!(
                    "argument {} is not valid UTF-8: {}",
                    i + 1,
                    a.to_string_lossy()
                ))
            })
        })
        .collect()
}

pub fn main() -> ExitCode {
    let mut out = BufWriter::new(io::stdout().lock());
    let result = utf8_args(std::env::args_os().skip(1))
        .and_then(|args| run(&args, &mut out))
        .and_then(|()| put(out.flush()));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}
