//! The `ftc` binary: output formats, exit codes, error lines.

use std::ffi::OsStr;
use std::io::Read;
use std::process::{Command, Stdio};

fn ftc(args: &[&str]) -> (i32, String, String) {
    ftc_os(&args.iter().map(OsStr::new).collect::<Vec<_>>())
}

fn ftc_os(args: &[&OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ftc"))
        .args(args)
        .output()
        .expect("ftc runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// A usage or input error: exit 2, nothing on stdout, no panic, `phrases` in the message.
fn refused(args: &[&str], phrases: &[&str]) {
    let (code, out, err) = ftc(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert!(out.is_empty(), "{args:?}: {out}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for p in phrases {
        assert!(err.contains(p), "{args:?}: {err:?} lacks {p:?}");
    }
}

check! {
    fn analyze_prints_the_json_object() {
        let (code, out, _) = ftc(&["analyze", "(s+3)/((s+1)(s+2))"]);
        assert_eq!(code, 0);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["num"], serde_json::json!([1.0, 3.0]));
        assert_eq!(v["den"], serde_json::json!([1.0, 3.0, 2.0]));
        assert_eq!(v["dc_gain"], serde_json::json!(1.5));
        assert_eq!(v["relative_degree"], 1);
        for key in ["poles", "zeros", "gain", "proper", "strictly_proper", "stable", "minimum_phase"] {
            assert!(v.get(key).is_some(), "{key}");
        }
        let (_, out, _) = ftc(&["analyze", "1/(s(s+1))"]);
        assert!(out.contains("\"dc_gain\":null"));
    }
}

check! {
    fn analyze_bad_input_marks_the_place() {
        let (code, out, err) = ftc(&["analyze", "1/(s+1"]);
        assert_eq!(code, 2);
        assert!(out.is_empty());
        let lines: Vec<&str> = err.lines().collect();
        assert!(lines[0].starts_with("error: ") && lines[0].contains("never closed"), "{err}");
        assert_eq!(lines[1], "1/(s+1");
        assert_eq!(lines[2], "  ^");
    }
}

check! {
    fn simulate_csv_reads_back_exactly() {
        let (code, out, _) = ftc(&["simulate", "--t-end", "2", "--fault-time", "1", "--dt", "0.01"]);
        assert_eq!(code, 0);
        let mut lines = out.lines();
        assert_eq!(lines.next().unwrap(), "t,r1,r2,u1,u2,y,y_nominal,y_uncompensated,d_hat,g1u1,g2u2");
        let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), 201);
        assert_eq!(rows[100][0], 1.0);
        let (code, json, _) = ftc(&["simulate", "--t-end", "2", "--fault-time", "1", "--dt", "0.01", "--format", "json"]);
        assert_eq!(code, 0);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["y"][150].as_f64().unwrap(), rows[150][5]);
    }
}

check! {
    fn simulate_and_report_errors_name_the_field() {
        let (code, _, err) = ftc(&["simulate", "--q", "1"]);
        assert_eq!(code, 2);
        assert!(err.starts_with("error: q: "), "{err}");
        let (code, _, err) = ftc(&["report", "--dt", "1e-9"]);
        assert_eq!(code, 2);
        assert!(err.starts_with("error: dt: "), "{err}");
        let (code, _, err) = ftc(&["simulate", "--g1", "1/(s+"]);
        assert_eq!(code, 2);
        assert!(err.contains("g1:") && err.contains("^"), "{err}");
        let (code, _, _) = ftc(&["simulate", "--bogus", "1"]);
        assert_eq!(code, 2);
        let (code, out, _) = ftc(&["report"]);
        assert_eq!(code, 0);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(v["metrics"]["predicted_error_amplitude"].as_f64().unwrap() > 0.0);
    }
}

check! {
    fn a_closed_pipe_ends_quietly_with_success() {
        // The default scenario's CSV is megabytes, far more than a pipe holds.
        for args in [&["simulate"][..], &["simulate", "--format", "json"]] {
            let mut child = Command::new(env!("CARGO_BIN_EXE_ftc"))
                .args(args)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("ftc starts");
            let mut stdout = child.stdout.take().expect("piped");
            let mut head = [0u8; 16];
            stdout.read_exact(&mut head).expect("output starts");
            drop(stdout); // as `head -c 16` does
            let out = child.wait_with_output().expect("ftc ends");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "{args:?}: {:?} {err}", out.status);
            assert!(err.is_empty(), "{args:?}: {err}");
        }
    }
}

check! {
    fn a_failed_write_is_an_error() {
        let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
            return; // no /dev/full on this system
        };
        let out = Command::new(env!("CARGO_BIN_EXE_ftc"))
            .args(["simulate", "--t-end", "2", "--fault-time", "1"])
            .stdout(full)
            .output()
            .expect("ftc runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.starts_with("error: cannot write output: "), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

check! {
    fn numeric_flags_are_bounded() {
        for reps in ["18446744073709551615", "99999999999999999999999", "0", "-1", "100001", "2.5", "", "x"] {
            refused(&["bench", "--reps", reps], &["--reps", "1 to 100000"]);
        }
        for fig in ["99999999999", "4294967296", "0", "1", "8", "-4", "", "four"] {
            refused(&["plot", "--figure", fig], &["--figure", "2 to 7"]);
        }
        let (code, out, err) = ftc(&["bench", "--reps", "1", "--t-end", "1", "--fault-time", "0.5", "--dt", "0.01"]);
        assert_eq!(code, 0, "{err}");
        assert!(serde_json::from_str::<serde_json::Value>(&out).is_ok(), "{out}");
    }
}

check! {
    fn odd_arguments_are_usage_errors() {
        refused(&[], &["no command given", "usage:"]);
        refused(&[""], &["unknown command ''"]);
        refused(&["frobnicate"], &["unknown command 'frobnicate'"]);
        refused(&["analyze"], &["one expression"]);
        refused(&["analyze", "s", "s"], &["one expression"]);
        refused(&["simulate", "--g1"], &["--g1 needs a value"]);
        refused(&["simulate", "--g1", "--g2", "1"], &["--g1 needs a value"]);
        refused(&["simulate", "--t-end", "--dt=0.1"], &["--t-end needs a value"]);
        refused(&["simulate", "--bogus"], &["unknown flag --bogus"]);
        refused(&["simulate", "--bogus", "1"], &["unknown flag --bogus"]);
        refused(&["simulate", "--"], &["unexpected argument '--'"]);
        refused(&["simulate", "foo"], &["unexpected argument 'foo'"]);
        refused(&["simulate", "-x"], &["unexpected argument '-x'"]);
        refused(&["report", "--format", "json"], &["report does not take --format"]);
        refused(&["simulate", "--reps", "3"], &["simulate does not take --reps"]);
        refused(&["simulate", "--format", ""], &["unknown format ''"]);
        refused(&["simulate", "--format", "xml"], &["unknown format 'xml'"]);
        refused(&["plot", "--out", ""], &["--out needs a file name"]);
        refused(&["plot", "--out="], &["--out needs a file name"]);
        refused(&["simulate", "--fault-time", ""], &["fault_time: the field is empty: type a number"]);
        refused(&["simulate", "--g1", ""], &["g1: ", "empty"]);
        refused(&["simulate", "--g1", "1/(s−1"], &["g1: ", "^"]);
        refused(&["simulate", "--fault-mode", ""], &["unknown fault mode"]);
        // `--flag=value` is the same as `--flag value`.
        let short = ["--t-end", "1", "--fault-time", "0.5", "--dt", "0.1"];
        let (code, spaced, _) = ftc(&[&["simulate"][..], &short].concat());
        assert_eq!(code, 0);
        let (code, joined, _) = ftc(&["simulate", "--t-end=1", "--fault-time=0.5", "--dt=0.1"]);
        assert_eq!(code, 0);
        assert_eq!(spaced, joined);
        // Help anywhere is help, on stdout.
        for args in [&["help"][..], &["--help"], &["simulate", "--help"], &["bench", "-h"]] {
            let (code, out, err) = ftc(args);
            assert_eq!(code, 0, "{args:?}: {err}");
            assert!(out.starts_with("usage:"), "{args:?}: {out}");
        }
    }
}

#[cfg(unix)]
check! {
    fn arguments_that_are_not_utf8_are_refused() {
        use std::os::unix::ffi::OsStrExt;
        let bad = OsStr::from_bytes(b"1/(s+\xff)");
        for args in [&[OsStr::new("analyze"), bad][..], &[OsStr::new("simulate"), OsStr::new("--g1"), bad]] {
            let (code, out, err) = ftc_os(args);
            assert_eq!(code, 2, "{err}");
            assert!(out.is_empty());
            assert!(err.starts_with("error: argument ") && err.contains("not valid UTF-8"), "{err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
}

check! {
    fn scenario_files_that_cannot_be_read_are_errors() {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-scenario");
        std::fs::create_dir_all(&dir).unwrap();
        let d = dir.to_str().unwrap();
        refused(&["simulate", "--scenario", d], &["scenario: ", "is a directory"]);
        refused(&["simulate", "--scenario", "/no/such/file.json"], &["scenario: cannot read /no/such/file.json"]);
        refused(&["simulate", "--scenario", ""], &["scenario: cannot read"]);
        let huge = dir.join("huge.json");
        std::fs::write(&huge, vec![b' '; (1 << 20) + 1]).unwrap();
        refused(&["simulate", "--scenario", huge.to_str().unwrap()], &["larger than 1 MiB"]);
        let latin1 = dir.join("latin1.json");
        std::fs::write(&latin1, b"{\"g1\": \"\xe9\"}").unwrap();
        refused(&["simulate", "--scenario", latin1.to_str().unwrap()], &["not UTF-8"]);
        let broken = dir.join("broken.json");
        std::fs::write(&broken, "{\"g1\": ").unwrap();
        refused(&["report", "--scenario", broken.to_str().unwrap()], &["scenario: ", "not valid"]);
        // Exactly 1 MiB is still read (and here is a valid scenario padded with spaces).
        let padded = dir.join("padded.json");
        let mut text = b"{\"t_end\": 1, \"fault_time\": 0.5, \"dt\": 0.1}".to_vec();
        text.resize(1 << 20, b' ');
        std::fs::write(&padded, text).unwrap();
        let (code, out, err) = ftc(&["report", "--scenario", padded.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("\"samples\": 11"), "{out}");
    }
}

check! {
    fn simulate_plot_and_export_print_their_warnings_on_stderr() {
        // A fault after the horizon: the trace has no fault, and the run says so.
        let (code, out, err) = ftc(&["simulate", "--fault-time", "50", "--t-end", "20", "--dt", "0.1"]);
        assert_eq!(code, 0, "{err}");
        assert!(out.starts_with("t,"));
        assert!(err.lines().any(|l| l.starts_with("warning: fault_time: the fault time 50 s is after the horizon")), "{err}");
        let dir = std::env::temp_dir().join(format!("ftc-warn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let svg = dir.join("f.svg");
        let (code, _, err) = ftc(&["plot", "--figure", "4", "--g1", "1/(s-1)", "--t-end", "5", "--out", svg.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        assert!(err.lines().any(|l| l.starts_with("warning: g1: G1 is unstable")), "{err}");
        let (code, _, err) = ftc(&["export", "--format", "python", "--Q", "0.5/(s+2)"]);
        assert_eq!(code, 0, "{err}");
        assert!(err.lines().any(|l| l.starts_with("warning: Q: Q ≠ 0")), "{err}");
        // The paper's example at its own step has nothing to say.
        let (_, _, err) = ftc(&["simulate"]);
        assert!(err.is_empty(), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

check! {
    fn sweep_streams_rows_and_refuses_bad_axes_on_the_flag() {
        let (code, out, err) = ftc(&[
            "sweep", "--param", "k=1", "--plant-g1", "k*(s+3)/((s+1)(s+2))", "--t-end", "4", "--dt", "0.01", "--fault-time", "2",
            "--over", "k=0.5:1.5:3", "--over", "fault_time=1,2", "--metrics", "max_error,peak_u2", "--goal", "max_error < 0.2",
        ]);
        assert_eq!(code, 0, "{err}");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], "k,fault_time,max_error,peak_u2,goal_met,error");
        assert_eq!(lines.len(), 7);
        assert!(lines[1].starts_with("0.5,1,") && lines[6].starts_with("1.5,2,"), "{out}");
        let (code, out, err) = ftc(&["sweep", "--over", "noise_seed=1:3", "--format", "json", "--t-end", "2", "--dt", "0.01", "--fault-time", "1"]);
        assert_eq!(code, 0, "{err}");
        for (i, l) in out.lines().enumerate() {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            assert_eq!(v["noise_seed"], serde_json::json!(i as f64 + 1.0));
            assert!(v["error"].is_null() && v["max_error"].is_f64(), "{l}");
        }
        refused(&["sweep", "--over", "k=1:2:3"], &["error: over:", "neither a parameter nor a numeric field", "^"]);
        refused(&["sweep", "--param", "k=1", "--over", "k=0:1:4:log"], &["log axis"]);
        refused(&["sweep", "--param", "k=1", "--over", "k=1:2:0"], &["empty"]);
        refused(&["sweep", "--over", "noise_seed=1:2000", "--over", "fault_time=1:2:1000"], &["2000000 points", "--yes"]);
        refused(&["sweep", "--over", "fault_time=1,2", "--metrics", "max_eror"], &["unknown metric 'max_eror'"]);
        refused(&["sweep", "--over", "fault_time=1,2", "--summarise", "k"], &["not an axis"]);
        refused(&["sweep"], &["at least one --over"]);
    }
}

check! {
    fn a_sweeps_figure_is_drawn_from_its_csv() {
        let dir = std::env::temp_dir().join(format!("ftc-sweep-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("s.csv");
        let (code, out, err) = ftc(&[
            "sweep", "--param", "k=1", "--param", "tau=0.01", "--plant-g1", "k*(s+3)/((s+1)(s+2))", "--q", "1/(tau*s+1)",
            "--t-end", "4", "--dt", "0.01", "--fault-time", "2", "--over", "k=0.5:1.5:4", "--over", "tau=1e-3:1e-1:3:log",
            "--goal", "max_error < 0.3", "--out", csv.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.is_empty() && err.contains("wrote"), "{err}");
        for (kind, name) in [("heatmap", "h.svg"), ("lines", "l.svg")] {
            let svg = dir.join(name);
            let (code, _, err) = ftc(&["plot", "--sweep", csv.to_str().unwrap(), "--kind", kind, "--out", svg.to_str().unwrap()]);
            assert_eq!(code, 0, "{kind}: {err}");
            let text = std::fs::read_to_string(&svg).unwrap();
            assert!(text.starts_with("<svg") && text.contains("max_error"), "{kind}");
        }
        let (code, _, err) = ftc(&["plot", "--sweep", csv.to_str().unwrap(), "--kind", "roc"]);
        assert_eq!(code, 2);
        assert!(err.contains("an ROC needs a summary with a detector"), "{err}");
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "a,b\n1\n").unwrap();
        let (code, _, err) = ftc(&["plot", "--sweep", bad.to_str().unwrap()]);
        assert_eq!(code, 2);
        assert!(err.contains("line 2 has 1 cells"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// embed.js watches exactly the field table's attributes, in its order: a
/// field added to the table and not to the list would ignore
/// `setAttribute` on a mounted widget (as `repair-time` once did).
#[test]
fn embed_js_observes_every_field_attribute() {
    let js = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/www/embed.js")).unwrap();
    let start = js.find("const SCENARIO_ATTRIBUTES = [").expect("the list in embed.js");
    let list = &js[start..];
    let list = &list[list.find('[').unwrap() + 1..list.find("];").unwrap()];
    let observed: Vec<&str> = list
        .split(',')
        .map(|a| a.trim().trim_matches('\''))
        .filter(|a| !a.is_empty())
        .collect();
    let table: Vec<&str> = ftc_playground::scenario::FIELD_TABLE.iter().map(|f| f.attr).collect();
    assert_eq!(observed, table);
}
