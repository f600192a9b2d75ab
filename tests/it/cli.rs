//! The `ftc` binary: output formats, exit codes, error lines.

use std::process::Command;

fn ftc(args: &[&str]) -> (i32, String, String) {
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
