//! The scenario file's text, written field by field from the field table:
//! what `Scenario::to_json` writes, without serde. The page's wasm carries
//! no JSON writer (serde's serializer for the scenario cost it about 2 KiB
//! gzipped); `Scenario::from_json` reads this text back to the same
//! scenario (a test).

use crate::field::FIELD_TABLE;
use crate::param::definitions;
use crate::scenario::Scenario;

/// Fields written even at their defaults: the blocks, the references, the
/// fault and the grid, so a file says the whole scenario it runs.
const ALWAYS: [&str; 13] = ["g1", "g2", "q", "Q", "r1", "r2", "fault_time", "fault_mode", "severity", "plant_g1", "plant_g2", "t_end", "dt"];

fn string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
}

/// A number as JSON: shortest round-trip digits (`1e-7`, `10.0`); a text
/// that is not a finite number (none a valid scenario holds) as `null`.
fn number(out: &mut String, text: &str) {
    let t = text.trim();
    // A whole number as it is written (a seed may exceed 2^53).
    if !t.is_empty() && t.len() <= 20 && t.bytes().all(|b| b.is_ascii_digit()) {
        let digits = t.trim_start_matches('0');
        out.push_str(if digits.is_empty() { "0" } else { digits });
        return;
    }
    match crate::decimal::parse_f64(t) {
        Ok(v) if v.is_finite() => out.push_str(&crate::decimal::debug(v).to_string()),
        _ => out.push_str("null"),
    }
}

/// The scenario as JSON with two-space indents.
pub fn to_json_text(sc: &Scenario) -> String {
    let d = Scenario::default();
    let mut out = String::from("{");
    let mut first = true;
    for f in FIELD_TABLE.iter() {
        let text = sc.get(f.key);
        if !ALWAYS.contains(&f.key) && (text == d.get(f.key) || text.trim().is_empty()) {
            continue;
        }
        out.push_str(if first { "\n  " } else { ",\n  " });
        first = false;
        string(&mut out, f.key);
        out.push_str(": ");
        match f.key {
            // An object of numbers, as `ftc` writes it, unless a range is
            // written (the page's slider): then the text itself.
            "params" => match definitions(&text) {
                Ok(defs) if defs.iter().all(|p| p.range.is_none()) => {
                    out.push('{');
                    for (i, p) in defs.iter().enumerate() {
                        out.push_str(if i == 0 { "\n    " } else { ",\n    " });
                        string(&mut out, &p.name);
                        out.push_str(": ");
                        number(&mut out, &crate::decimal::debug(p.value).to_string());
                    }
                    out.push_str(if defs.is_empty() { "}" } else { "\n  }" });
                }
                _ => string(&mut out, &text),
            },
            _ if f.numeric => number(&mut out, &text),
            _ => string(&mut out, &text),
        }
    }
    out.push_str(if first { "}" } else { "\n}" });
    out
}
