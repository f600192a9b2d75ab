//! What a handle writes besides its plots: errors under their fields with the
//! offending text marked, warnings, the design table, the metrics.

use super::*;

pub(super) fn clear_messages(dom: &Dom) {
    for (f, m) in &dom.messages {
        m.set_text_content(None);
        if let Some(i) = dom.inputs.get(f) {
            i.remove_attribute("aria-invalid").ok();
        }
    }
    dom.status.set_text_content(None);
    dom.warnings.set_text_content(None);
}

/// The message under its field, the offending range marked; errors on fields
/// without a visible input go to the status line with the same marking.
pub(super) fn show_errors(dom: &Dom, st: &State, errs: &[Error]) {
    let doc = document();
    let mut status_parts: Vec<Element> = Vec::new();
    for e in errs {
        let field = e.field.as_str();
        let value = st.texts.get(field).cloned().unwrap_or_default();
        let block = el(&doc, "div", "ftc-error");
        if dom.messages.contains_key(field) {
            append(&block, &text(&doc, "span", "", &e.message));
        } else {
            let name = if label(field).is_empty() {
                field
            } else {
                label(field)
            };
            append(
                &block,
                &text(&doc, "span", "", &format!("{name}: {}", e.message)),
            );
        }
        if let Some((a, b)) = e.span {
            let a = floor_char(&value, a);
            let b = floor_char(&value, b.max(a)).max(a);
            let code = el(&doc, "code", "ftc-excerpt");
            append(&code, &text(&doc, "span", "", &value[..a]));
            let marked = if a == b { " " } else { &value[a..b] };
            append(&code, &text(&doc, "mark", "", marked));
            append(&code, &text(&doc, "span", "", &value[b..]));
            append(&block, &code);
        }
        match dom.messages.get(field) {
            Some(m) => {
                append(m, &block);
                if let Some(i) = dom.inputs.get(field) {
                    i.set_attribute("aria-invalid", "true").ok();
                }
            }
            None => status_parts.push(block),
        }
    }
    for p in status_parts {
        append(&dom.status, &p);
    }
}

pub(super) fn floor_char(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

pub(super) fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e-3 && v.abs() < 1e4 {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

pub(super) fn roots_text(r: &[[f64; 2]]) -> String {
    if r.is_empty() {
        return "none".into();
    }
    r.iter()
        .map(|z| {
            if z[1] == 0.0 {
                fmt(z[0])
            } else {
                format!(
                    "{} {} {}j",
                    fmt(z[0]),
                    if z[1] < 0.0 { "−" } else { "+" },
                    fmt(z[1].abs())
                )
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Writes the panel of an answer. A preview's metrics are not written: read
/// off 1 sample in k they would miss what happens between samples (the peak of
/// u2 at the fault), so the last full run's stay, dimmed, until the refinement.
pub(super) fn show_design(dom: &Dom, st: &mut State, out: &PanelData, notes: bool, preview: bool) {
    let doc = document();
    for w in out.warnings.iter().filter(|_| notes) {
        // Under its field, where the field has an input; the full page also
        // lists every warning in its panel, a widget (a few inputs, little room)
        // says each once.
        if let Some(m) = dom.messages.get(w.field.as_str()) {
            append(m, &text(&doc, "div", "ftc-warn-inline", &w.message));
            if !dom.opts.full {
                continue;
            }
        }
        let li = el(&doc, "li", "ftc-warning");
        li.set_attribute("data-field", &w.field).ok();
        append(
            &li,
            &text(&doc, "strong", "", &format!("{}: ", label(&w.field))),
        );
        append(&li, &text(&doc, "span", "", &w.message));
        append(&dom.warnings, &li);
    }
    if let (Some(p), Some(blocks)) = (&dom.panel, &out.blocks) {
        let rows: Vec<(&str, [String; 7])> = blocks
            .iter()
            .map(|b| {
                let cells = [
                    b.name.clone(),
                    b.text.clone(),
                    roots_text(&b.facts.poles),
                    roots_text(&b.facts.zeros),
                    yes(b.facts.stable),
                    yes(b.facts.proper),
                    yes(b.facts.minimum_phase),
                ];
                (b.field.as_str(), cells)
            })
            .collect();
        let loop_text = format!(
            "Loop poles (reference generators excluded) before the fault: {}; after: {}. {} states in the simulated loop.",
            roots_text(&out.loop_poles.healthy),
            roots_text(&out.loop_poles.faulted),
            out.states
        );
        if !update_design_table(p, &rows, &loop_text) {
            while p.child_element_count() > 1 {
                if let Some(c) = p.last_element_child() {
                    c.remove();
                }
            }
            let table = el(&doc, "table", "ftc-blocks");
            let head = el(&doc, "tr", "");
            for h in [
                "block",
                "transfer function",
                "poles",
                "zeros",
                "stable",
                "proper",
                "minimum phase",
            ] {
                append(&head, &text(&doc, "th", "", h));
            }
            append(&table, &head);
            for (field, cells) in &rows {
                let tr = el(&doc, "tr", "");
                tr.set_attribute("data-field", field).ok();
                for c in cells {
                    append(&tr, &text(&doc, "td", "", c));
                }
                append(&table, &tr);
            }
            append(p, &table);
            append(p, &text(&doc, "p", "", &loop_text));
        }
    }
    if let Some(m) = dom.metrics.as_ref().filter(|_| !preview) {
        let mm = &out.metrics;
        let mut rows: Vec<(&str, String)> = Vec::new();
        let mut row = |k: &'static str, v: String| rows.push((k, v));
        row(
            "max |y − y_nominal| after the fault",
            format!(
                "{} compensated, {} uncompensated",
                fmt(mm.max_error_compensated),
                fmt(mm.max_error_uncompensated)
            ),
        );
        row(
            "RMS of y − y_nominal after the fault",
            format!(
                "{} compensated, {} uncompensated",
                fmt(mm.rms_error_compensated),
                fmt(mm.rms_error_uncompensated)
            ),
        );
        row(
            "steady-state error amplitude",
            match (mm.predicted_error_amplitude, mm.measured_error_amplitude) {
                (Some(p), Some(me)) => format!("predicted {} (A·severity·|q(1+Q) − 1|·|G1| at ω), measured {} over the last period", fmt(p), fmt(me)),
                (Some(p), None) => format!("predicted {}; the horizon ends less than a period after the fault", fmt(p)),
                (None, Some(me)) => format!("measured {} over the last period; no prediction: {}", fmt(me), mm.prediction_note.as_deref().unwrap_or("")),
                (None, None) => format!("no prediction: {}", mm.prediction_note.as_deref().unwrap_or("")),
            },
        );
        row(
            "max |d̂ − lost output| after the fault",
            fmt(mm.max_estimate_error),
        );
        // The command, before any limit: the plant receives the clamped value.
        let limited = st.texts.get("u2_limit").is_some_and(|u| !u.trim().is_empty());
        row(
            if limited { "peak |u2| (commanded)" } else { "peak |u2|" },
            if mm.peak_u2 > mm.peak_u2_sampled {
                format!("{} at t_f+ = {} s, where no sample shows it ({} at the samples)", fmt(mm.peak_u2), fmt(mm.peak_u2_time), fmt(mm.peak_u2_sampled))
            } else {
                format!("{} at t = {} s", fmt(mm.peak_u2), fmt(mm.peak_u2_time))
            },
        );
        if let Some(u) = mm.u2_after_fault {
            row(if limited { "u2 just after the fault, u2(t_f+) (commanded)" } else { "u2 just after the fault, u2(t_f+)" }, fmt(u));
        }
        if !st
            .texts
            .get("fault_when")
            .is_none_or(|w| w.trim().is_empty())
        {
            row(
                "fault triggered at",
                match mm.triggered_fault_time {
                    Some(t) => format!("t = {} s", fmt(t)),
                    None => "never (the condition did not hold)".into(),
                },
            );
        }
        if let Some(f) = &mm.frequency {
            let mut parts = Vec::new();
            if let Some((w, m)) = f.peak_g1 {
                parts.push(format!("peak |G1| {} at ω = {} rad/s", fmt(m), fmt(w)));
            }
            if let Some((w, m)) = f.peak_compensator {
                parts.push(format!(
                    "largest |q/G2| {} (the noise gain) at ω = {} rad/s",
                    fmt(m),
                    fmt(w)
                ));
            }
            if let Some((u, e)) = f.unrecovered_at_r1 {
                parts.push(format!(
                    "at r1's ω: |1 − q(1+Q)| = {}, times |G1|: {}",
                    fmt(u),
                    fmt(e)
                ));
            }
            parts.extend(f.notes.iter().cloned());
            row("frequency view", parts.join("; "));
        }
        if let Some(d) = &mm.detection {
            row(
                "detection",
                match (d.detection_time, d.detection_delay) {
                    (Some(t), Some(delay)) => format!(
                        "declared at t_d = {} s, {} s after the fault; {} false alarm(s) before it",
                        fmt(t),
                        fmt(delay),
                        d.false_alarms
                    ),
                    _ => format!(
                        "the fault was not declared; {} false alarm(s)",
                        d.false_alarms
                    ),
                },
            );
            row(
                "largest |y − y_nominal|",
                format!(
                    "{} compensating always, {} compensating on detection",
                    fmt(d.max_error_always),
                    fmt(d.max_error_on_detection)
                ),
            );
        }
        if let Some(n) = &mm.noise {
            let pred = |p: Option<f64>| {
                p.map_or(
                    "no prediction (the loop saturates or is unstable)".to_string(),
                    |p| format!("predicted {}", fmt(p)),
                )
            };
            row(
                "noise's share after the fault, RMS",
                format!(
                    "u2: measured {}, {}; y: measured {}, {}",
                    fmt(n.rms_u2_measured),
                    pred(n.rms_u2_predicted),
                    fmt(n.rms_y_measured),
                    pred(n.rms_y_predicted)
                ),
            );
        }
        if let Some(t) = mm.saturated_time {
            row("time with u2 at its limit", format!("{} s", fmt(t)));
        }
        // The same rows as last time: only the values that changed are rewritten.
        let same_rows = st.metric_rows.len() == rows.len()
            && st.metric_rows.iter().zip(&rows).all(|(a, b)| a.0 == b.0);
        let dds = m.query_selector_all("dd").ok();
        if let Some(dds) = dds.filter(|d| same_rows && d.length() as usize == rows.len()) {
            for (i, (old, new)) in st.metric_rows.iter().zip(&rows).enumerate() {
                if old.1 != new.1 {
                    if let Some(dd) = dds.item(i as u32) {
                        dd.set_text_content(Some(&new.1));
                    }
                }
            }
        } else {
            m.set_text_content(None);
            let dl = el(&doc, "dl", "");
            for (k, v) in &rows {
                append(&dl, &text(&doc, "dt", "", k));
                append(&dl, &text(&doc, "dd", "", v));
            }
            append(m, &text(&doc, "h2", "", "After the fault"));
            append(m, &dl);
        }
        st.metric_rows = rows.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
    }
}

/// Rewrites the design table in place when it has the same blocks: only the
/// cells whose text changed, so the page lays out a few text nodes, not a new
/// table. False when the table must be built afresh.
fn update_design_table(p: &Element, rows: &[(&str, [String; 7])], loop_text: &str) -> bool {
    let (Some(table), Some(lp)) = (
        p.query_selector("table.ftc-blocks").ok().flatten(),
        p.last_element_child().filter(|e| e.tag_name() == "P"),
    ) else {
        return false;
    };
    // The rows after the header, each with its cells.
    let trs: Vec<(Element, Vec<Element>)> = children(&table)
        .into_iter()
        .skip(1)
        .map(|tr| {
            let tds = children(&tr);
            (tr, tds)
        })
        .collect();
    let fits = trs.len() == rows.len()
        && trs.iter().zip(rows).all(|((tr, tds), (field, cells))| {
            tr.get_attribute("data-field").as_deref() == Some(*field) && tds.len() == cells.len()
        });
    if !fits {
        return false;
    }
    for ((_, tds), (_, cells)) in trs.iter().zip(rows) {
        for (td, c) in tds.iter().zip(cells) {
            if td.text_content().as_deref() != Some(c.as_str()) {
                td.set_text_content(Some(c));
            }
        }
    }
    if lp.text_content().as_deref() != Some(loop_text) {
        lp.set_text_content(Some(loop_text));
    }
    true
}

/// An element's child elements, in order.
fn children(e: &Element) -> Vec<Element> {
    let mut all = Vec::new();
    let mut next = e.first_element_child();
    while let Some(c) = next {
        next = c.next_element_sibling();
        all.push(c);
    }
    all
}

pub(super) fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.into()
}

/// The lesson's goal line: met or not, then each comparison with its value.
/// The host carries `data-goal-met` for tests and for pages that react to it.
pub(super) fn show_goal(dom: &Dom, line: &Element, g: &crate::goal::GoalStatus) {
    let parts: Vec<String> = g
        .clauses
        .iter()
        .map(|c| {
            let v = c.value.map_or("not measured".to_string(), fmt);
            format!(
                "{} {} ({} = {v})",
                if c.met { "✓" } else { "✗" },
                c.text,
                c.meaning
            )
        })
        .collect();
    let head = if g.met {
        "Goal met".to_string()
    } else if !g.invalid.is_empty() {
        format!("Goal not met: the design is not valid for the method ({})", g.invalid.join("; "))
    } else {
        "Goal not met yet".to_string()
    };
    line.set_text_content(Some(&format!("{head}: {}", parts.join("; "))));
    line.class_list()
        .toggle_with_force("ftc-goal-met", g.met)
        .ok();
    dom.host
        .set_attribute("data-goal-met", if g.met { "1" } else { "0" })
        .ok();
}

/// The goal could not be checked on these inputs: said, and no verdict kept.
pub(super) fn goal_unchecked(dom: &Dom, line: &Element, why: &str) {
    line.set_text_content(Some(&format!("Goal not checked: {why}.")));
    line.class_list().remove_1("ftc-goal-met").ok();
    dom.host.remove_attribute("data-goal-met").ok();
}
