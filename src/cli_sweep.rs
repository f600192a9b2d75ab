//! `ftc sweep`: the rows of a sweep streamed in order to stdout (or `--out`),
//! a progress line on stderr when it is a terminal, Ctrl-C ending cleanly
//! with the rows done so far written and exit code 130.

use crate::cli::{fail, put, say, usage_error};
use crate::error::{Error, ErrorKind};
use crate::scenario::Scenario;
use crate::sweep::{self, Axis, Progress, Summary, Sweep};
use std::io::{self, IsTerminal, Write};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The progress line: points done of all, the rate, the time left.
struct Bar {
    start: Instant,
    last: Option<Instant>,
    shown: bool,
}

impl Progress for Bar {
    fn update(&mut self, done: u64, total: u64) {
        let now = Instant::now();
        if self.last.is_some_and(|l| now.duration_since(l).as_millis() < 100) && done < total {
            return;
        }
        self.last = Some(now);
        let secs = now.duration_since(self.start).as_secs_f64();
        let width = 30usize;
        let filled = ((done as f64 / total.max(1) as f64) * width as f64) as usize;
        let rate = done as f64 / secs.max(1e-9);
        let left = if done > 0 { (total - done) as f64 / rate } else { f64::NAN };
        let left = if left.is_finite() { format!("{left:.0} s left") } else { String::new() };
        let _ = write!(
            io::stderr().lock(),
            "\r[{}{}] {done}/{total} points, {rate:.0}/s, {left}   ",
            "#".repeat(filled.min(width)),
            " ".repeat(width - filled.min(width)),
        );
        self.shown = true;
    }
}

fn flag_error(flag: &str, msg: String) -> ExitCode {
    usage_error(&format!("--{flag}: {msg}"))
}

/// `ftc sweep`: flags, plan, the size's confirmation, threads, rows in order, Ctrl-C. Long because each step needs what the one before it made.
pub(crate) fn sweep(
    base: Scenario,
    flags: &[(String, String)],
    goal: Option<&str>,
    format: Option<&str>,
    out_path: Option<&str>,
    stdout: &mut dyn Write,
) -> Result<(), ExitCode> {
    let format = format.unwrap_or("csv");
    if !matches!(format, "csv" | "json") {
        return Err(flag_error("format", format!("unknown format '{format}': use csv or json (JSON Lines, one object a line)")));
    }
    let mut axes = Vec::new();
    let mut metrics: Vec<String> = Vec::new();
    let mut summarise = None;
    let mut threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut yes = false;
    for (name, value) in flags {
        match name.as_str() {
            "over" => axes.push(Axis::parse(value, &base).map_err(|e| fail(&e, Some(value)))?),
            "metrics" => metrics.extend(value.split(',').map(|m| m.trim().to_string()).filter(|m| !m.is_empty())),
            "summarise" | "summarize" => summarise = Some(value.trim().to_string()),
            "threads" => {
                threads = match value.trim().parse::<usize>() {
                    Ok(n) if (1..=256).contains(&n) => n,
                    _ => return Err(flag_error("threads", format!("takes a whole number from 1 to 256, not '{value}'"))),
                }
            }
            "yes" => yes = true,
            _ => {}
        }
    }
    if axes.is_empty() {
        return Err(usage_error("sweep needs at least one --over NAME=FROM:TO:COUNT (a parameter or a numeric field)"));
    }
    if metrics.is_empty() {
        metrics = sweep::DEFAULT_METRICS.iter().map(|m| m.to_string()).collect();
    }
    let detector = base.detect_threshold.is_some() || axes.iter().any(|a| a.name == "detect_threshold");
    if summarise.is_some() && detector {
        for m in sweep::summary::DETECTION_METRICS {
            if !metrics.iter().any(|x| x == m) {
                metrics.push(m.to_string());
            }
        }
    }
    let s = Sweep::new(base, axes, &metrics, goal).map_err(|e| fail(&e, None))?;
    let total = s.points();
    if total > sweep::MAX_POINTS {
        return Err(fail(
            &Error::new(ErrorKind::Limit, format!("{total} points; a sweep runs at most {}", sweep::MAX_POINTS)).in_field("over"),
            None,
        ));
    }
    if total > sweep::CONFIRM_POINTS && !yes {
        return Err(fail(
            &Error::new(
                ErrorKind::Limit,
                format!(
                    "{total} points (over {}): add --yes to run them all, or use fewer values",
                    sweep::CONFIRM_POINTS
                ),
            )
            .in_field("over"),
            None,
        ));
    }
    let mut summary = match &summarise {
        Some(axis) => Some(Summary::new(&s, axis).map_err(|e| fail(&e, None))?),
        None => None,
    };
    let mut file;
    let out: &mut dyn Write = match out_path {
        Some(p) => {
            file = io::BufWriter::new(std::fs::File::create(p).map_err(|e| {
                say(&format!("error: cannot write {p}: {e}"));
                ExitCode::from(2)
            })?);
            &mut file
        }
        None => stdout,
    };
    let header = match &summary {
        Some(sm) => sm.csv_header(),
        None => sweep::csv_header(&s),
    };
    if format == "csv" {
        put(writeln!(out, "{header}"))?;
    }
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    let mut bar = Bar {
        start: Instant::now(),
        last: None,
        shown: false,
    };
    let show = io::stderr().is_terminal();
    let mut quiet = ();
    let progress: &mut dyn Progress = if show { &mut bar } else { &mut quiet };
    let mut failed: Option<io::Error> = None;
    let mut write_line = |out: &mut dyn Write, line: String| -> bool {
        match writeln!(out, "{line}") {
            Ok(()) => true,
            Err(e) => {
                failed = Some(e);
                false
            }
        }
    };
    let done = sweep::run_parallel(&s, 0..total, threads, &INTERRUPTED, progress, |row| match summary.as_mut() {
        Some(sm) => {
            for g in sm.add(&s, &row) {
                let line = if format == "csv" { sm.csv_row(&g) } else { sm.json_row(&g).to_string() };
                if !write_line(out, line) {
                    return false;
                }
            }
            true
        }
        None => {
            let line = if format == "csv" {
                sweep::csv_row(&s, &row)
            } else {
                sweep::json_row(&s, &row).to_string()
            };
            write_line(out, line)
        }
    });
    if bar.shown {
        say("");
    }
    if let Some(e) = failed {
        return Err(crate::cli::write_failed(e));
    }
    let interrupted = INTERRUPTED.load(Ordering::SeqCst) && done < total;
    if interrupted {
        // The groups begun: a summary of the seeds run so far, said so.
        if let Some(sm) = summary.as_mut() {
            for g in sm.rest() {
                let line = if format == "csv" { sm.csv_row(&g) } else { sm.json_row(&g).to_string() };
                put(writeln!(out, "{line}"))?;
            }
        }
    }
    put(out.flush())?;
    if interrupted {
        say(&format!("interrupted: {done} of {total} points written (the rows are a prefix of the sweep's)"));
        return Err(ExitCode::from(130));
    }
    if let Some(p) = out_path {
        say(&format!("wrote {p}: {total} points"));
    }
    Ok(())
}
