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

/// Dims each echo whose field no longer reads as the text it was written
/// from: an edit whose full run has not answered, or failed (here or in
/// another field).
pub(super) fn mark_echoes(dom: &Dom, st: &State) {
    for (f, echo) in &dom.echoes {
        let now = st.texts.get(*f).map(String::as_str).unwrap_or("");
        let stale = echo.get_attribute("data-of").as_deref() != Some(now);
        echo.class_list().toggle_with_force("ftc-stale-echo", stale).ok();
    }
}

/// Writes the panel of an answer. A preview's metrics are not written: read
/// off 1 sample in k they would miss what happens between samples (the peak of
/// u2 at the fault), so the last full run's stay, dimmed, until the refinement.
pub(super) fn show_design(dom: &Dom, st: &mut State, out: &PanelView, notes: bool, preview: bool) {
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
    if let Some(table) = &out.design {
        let row = |f: &str| table.rows.iter().find(|(field, _)| field == f).map(|(_, c)| c[1].clone());
        for (f, echo) in &dom.echoes {
            // A field's own block is its first row (the compensator's row is q's too).
            let sent = st.edit.sent.get(*f).map(String::as_str).unwrap_or("");
            let read = match row(f) {
                Some(text) => Some(format!("= {text}")),
                // A real plant equal to its model has no row of its own.
                None => f
                    .strip_prefix("plant_")
                    .filter(|_| !sent.trim().is_empty())
                    .and_then(row)
                    .map(|m| format!("= {m}, the model itself")),
            };
            echo.set_text_content(read.as_deref());
            echo.set_attribute("data-of", sent).ok();
        }
    }
    if let (Some(p), Some(table)) = (&dom.panel, &out.design) {
        let (rows, loop_text) = (&table.rows, table.loop_line.as_str());
        if !update_design_table(p, rows, loop_text) {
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
            for (field, cells) in rows {
                let tr = el(&doc, "tr", "");
                tr.set_attribute("data-field", field).ok();
                for c in cells {
                    append(&tr, &text(&doc, "td", "", c));
                }
                append(&table, &tr);
            }
            append(p, &table);
            append(p, &text(&doc, "p", "", loop_text));
        }
    }
    if let Some(m) = dom.metrics.as_ref().filter(|_| !preview) {
        let rows = &out.metrics;
        // The same rows as last time: only the values that changed are rewritten.
        let same_rows = st.metric_rows.len() == rows.len()
            && st.metric_rows.iter().zip(rows.iter()).all(|(a, b)| a.0 == b.0);
        let dds = m.query_selector_all("dd").ok();
        if let Some(dds) = dds.filter(|d| same_rows && d.length() as usize == rows.len()) {
            for (i, (old, new)) in st.metric_rows.iter().zip(rows.iter()).enumerate() {
                if old.1 != new.1 {
                    if let Some(dd) = dds.item(i as u32) {
                        dd.set_text_content(Some(&new.1));
                    }
                }
            }
        } else {
            m.set_text_content(None);
            let dl = el(&doc, "dl", "");
            for (k, v) in rows {
                append(&dl, &text(&doc, "dt", "", k));
                append(&dl, &text(&doc, "dd", "", v));
            }
            append(m, &text(&doc, "h2", "", "After the fault"));
            append(m, &dl);
        }
        st.metric_rows = rows.clone();
    }
}

/// Rewrites the design table in place when it has the same blocks: only the
/// cells whose text changed, so the page lays out a few text nodes, not a new
/// table. False when the table must be built afresh.
fn update_design_table(p: &Element, rows: &[(String, [String; 7])], loop_text: &str) -> bool {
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
            tr.get_attribute("data-field").as_deref() == Some(field.as_str()) && tds.len() == cells.len()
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

/// The lesson's goal line, as the worker wrote it. The host carries
/// `data-goal-met` for tests and for pages that react to it.
pub(super) fn show_goal(dom: &Dom, line: &Element, g: &crate::summary::GoalLine) {
    line.set_text_content(Some(&g.text));
    line.class_list().toggle_with_force("ftc-goal-met", g.met).ok();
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
