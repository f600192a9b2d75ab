//! `ftc`: the command line of ftc-playground (the binary is src/bin/ftc.rs).
//!
//! Exit codes: 0 success, 2 bad input (the message on stderr starts with `error: `).

use crate::analysis::analyze;
use crate::design::Design;
use crate::error::Error;
use crate::scenario::Scenario;
use crate::simulate;
use std::process::ExitCode;

const USAGE: &str = "usage:
  ftc analyze \"EXPR\"                 facts about one transfer function, as JSON
  ftc simulate [FLAGS] [--format csv|json]   every trace of the scenario
  ftc report [FLAGS]                  design checks and metrics, as JSON
  ftc bench [FLAGS] [--reps N]        time the full re-simulation, as JSON
  ftc plot --figure N [--format svg|png] [--out FILE] [FLAGS]   a figure of the paper (2, 3, 4, 5 recovery, 6 u2)

FLAGS (defaults: the paper's example)
  --g1 E --g2 E --q E --Q E --r1 E --r2 E --fault-time T --fault-mode output-loss|actuator-loss
  --severity S --plant-g1 E --plant-g2 E --t-end T --dt H --scenario FILE.json";

fn fail(e: &Error, text: Option<&str>) -> ExitCode {
    eprintln!("error: {e}");
    if let Some(m) = text.and_then(|t| e.marked(t)) {
        eprintln!("{m}");
    }
    ExitCode::from(2)
}

fn usage_error(msg: &str) -> ExitCode {
    eprintln!("error: {msg}\n{USAGE}");
    ExitCode::from(2)
}

struct Opts {
    scenario: Scenario,
    format: Option<String>,
    reps: usize,
    figure: Option<u32>,
    out: Option<String>,
}

fn parse_flags(args: &[String]) -> Result<Opts, ExitCode> {
    let mut o = Opts {
        scenario: Scenario::default(),
        format: None,
        reps: 50,
        figure: None,
        out: None,
    };
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let flag = args[i].as_str();
        let Some(value) = args.get(i + 1).cloned() else {
            return Err(usage_error(&format!("{flag} needs a value")));
        };
        i += 2;
        match flag {
            "--scenario" => {
                let text = std::fs::read_to_string(&value).map_err(|e| {
                    eprintln!("error: scenario: cannot read {value}: {e}");
                    ExitCode::from(2)
                })?;
                o.scenario = Scenario::from_json(&text).map_err(|e| fail(&e, None))?;
            }
            "--format" => o.format = Some(value),
            "--out" => o.out = Some(value),
            "--reps" => {
                o.reps = value
                    .parse()
                    .map_err(|_| usage_error("--reps takes a whole number"))?
            }
            "--figure" => {
                o.figure = Some(
                    value
                        .parse()
                        .map_err(|_| usage_error("--figure takes 2, 3, 4, 5 or 6"))?,
                )
            }
            f if f.starts_with("--") => {
                let field = match &f[2..] {
                    "Q" => "Q".to_string(),
                    other => other.replace('-', "_"),
                };
                sets.push((field, value));
            }
            _ => return Err(usage_error(&format!("unexpected argument '{flag}'"))),
        }
    }
    // Flags override the scenario file, whatever their order.
    for (field, value) in sets {
        if !crate::scenario::FIELDS.contains(&field.as_str()) {
            return Err(usage_error(&format!(
                "unknown flag --{}",
                field.replace('_', "-")
            )));
        }
        o.scenario
            .set(&field, &value)
            .map_err(|e| fail(&e, Some(&value)))?;
    }
    Ok(o)
}

fn design(sc: &Scenario) -> Result<Design, ExitCode> {
    Design::build(sc).map_err(|errs| {
        for e in &errs {
            eprintln!("error: {e}");
            if let Some(m) = e.marked(&sc.get(&e.field)) {
                eprintln!("{m}");
            }
        }
        ExitCode::from(2)
    })
}

fn run(args: Vec<String>) -> Result<(), ExitCode> {
    let Some(cmd) = args.first() else {
        return Err(usage_error("no command given"));
    };
    let rest = &args[1..];
    match cmd.as_str() {
        "analyze" => {
            let [text] = rest else {
                return Err(usage_error("analyze takes one expression in quotes"));
            };
            let g = crate::tf::parse(text).map_err(|e| fail(&e, Some(text)))?;
            println!(
                "{}",
                serde_json::to_string(&analyze(&g)).unwrap_or_default()
            );
        }
        "simulate" => {
            let o = parse_flags(rest)?;
            let d = design(&o.scenario)?;
            let out = simulate::simulate(&d).map_err(|e| fail(&e, None))?;
            match o.format.as_deref().unwrap_or("csv") {
                "csv" => print!("{}", out.traces.to_csv()),
                "json" => println!("{}", serde_json::to_string(&out.traces).unwrap_or_default()),
                f => {
                    return Err(usage_error(&format!(
                        "unknown format '{f}': use csv or json"
                    )))
                }
            }
        }
        "report" => {
            let o = parse_flags(rest)?;
            let d = design(&o.scenario)?;
            let out = simulate::simulate(&d).map_err(|e| fail(&e, None))?;
            let report = serde_json::json!({
                "scenario": o.scenario,
                "blocks": d.blocks(),
                "warnings": out.warnings,
                "metrics": out.metrics,
                "loop_poles": out.loop_poles,
                "states": out.states,
                "samples": out.traces.t.len(),
            });
            println!(
                "{}",
                serde_json::to_string_pretty(&report).unwrap_or_default()
            );
        }
        "bench" => {
            let o = parse_flags(rest)?;
            let stats =
                crate::bench::run(&o.scenario, o.reps.max(1)).map_err(|e| fail(&e, None))?;
            println!("{}", serde_json::to_string(&stats).unwrap_or_default());
        }
        "plot" => {
            let o = parse_flags(rest)?;
            let fig = o.figure.unwrap_or(4);
            let format = o.format.clone().unwrap_or_else(|| "svg".into());
            let d = design(&o.scenario)?;
            let out = simulate::simulate(&d).map_err(|e| fail(&e, None))?;
            let path = o
                .out
                .clone()
                .unwrap_or_else(|| format!("figure{fig}.{format}"));
            crate::plot::write_file(&out, &o.scenario, fig, &format, &path)
                .map_err(|e| fail(&e, None))?;
            eprintln!("wrote {path}");
        }
        "help" | "--help" | "-h" => println!("{USAGE}"),
        other => return Err(usage_error(&format!("unknown command '{other}'"))),
    }
    Ok(())
}

pub fn main() -> ExitCode {
    match run(std::env::args().skip(1).collect()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}
