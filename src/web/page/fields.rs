//! A handle's fields: each input with its label, unit, echo and message,
//! the fault-time slider, and the sections (closed `<details>`) of the fields
//! outside the main one.

use super::*;

/// The fields' container and elements, by field.
pub(super) struct Fields {
    pub form: Element,
    pub inputs: FieldMap<Element>,
    pub messages: FieldMap<Element>,
    pub echoes: FieldMap<Element>,
    pub slider: Option<HtmlInputElement>,
}

/// Builds the fields of `opts.inputs` with their texts.
pub(super) fn build(doc: &Document, id: usize, opts: &Options, texts: &HashMap<String, String>) -> Fields {
    let form = el(doc, "div", "ftc-inputs");
    let mut inputs = FieldMap::new();
    let mut messages = FieldMap::new();
    let mut echoes = FieldMap::new();
    let mut slider = None;
    // Fields outside the main section go into closed <details>, one per section.
    let mut sections: Vec<(Section, Element)> = Vec::new();
    for &field in &opts.inputs {
        let section = crate::scenario::find_field(field).map_or(Section::Main, |f| f.section);
        let container = if section != Section::Main && opts.full {
            match sections.iter().find(|(s, _)| *s == section) {
                Some((_, d)) => d.clone(),
                None => {
                    let d = el(doc, "details", "ftc-advanced");
                    d.set_attribute(
                        "data-section",
                        match section {
                            Section::Mismatch => "mismatch",
                            _ => "beyond",
                        },
                    )
                    .ok();
                    let title = match section {
                        Section::Mismatch => "Real plant differing from the model (mismatch)",
                        _ => "Beyond the ideal loop: fault kinds, repair, trigger, actuator limit",
                    };
                    append(&d, &text(doc, "summary", "", title));
                    sections.push((section, d.clone()));
                    d
                }
            }
        } else {
            form.clone()
        };
        // Each field is a form of its own: Chromium's autofill reads the whole
        // form a typed-in field belongs to, and the page's fifty formless
        // controls made one form that cost about 100 forced layouts (3-8 ms) a
        // keystroke. The `submit` that Enter would send is cancelled below.
        let wrap = el(doc, "form", "ftc-field");
        // A dialog form outside a dialog submits nothing, should the listener
        // below never run (a trapped wasm).
        wrap.set_attribute("method", "dialog").ok();
        wrap.set_attribute("data-field", field).ok();
        let input_id = format!("ftc{id}-{field}");
        let lab = text(doc, "label", "", label(field));
        lab.set_attribute("for", &input_id).ok();
        append(&wrap, &lab);
        let value = texts.get(field).cloned().unwrap_or_default();
        let choices = crate::scenario::find_field(field).map_or(&[][..], |f| f.choices);
        let input: Element = if !choices.is_empty() {
            let s = el(doc, "select", "");
            for (value, name) in choices {
                let o = text(doc, "option", "", name);
                o.set_attribute("value", value).ok();
                append(&s, &o);
            }
            s
        } else {
            let i = el(doc, "input", "");
            let numeric = crate::scenario::find_field(field).is_some_and(|f| f.numeric);
            // A number is typed as text (the keyboard a phone shows for decimals):
            // a number input would sanitise it silently (`1,5` to 15, a pasted
            // minus sign dropped, `1e400` to an empty field); the field's own
            // parser says what is wrong instead, at its place.
            i.set_attribute("type", "text").ok();
            if numeric {
                i.set_attribute("inputmode", "decimal").ok();
            }
            i.set_attribute("spellcheck", "false").ok();
            i.set_attribute("autocomplete", "off").ok();
            if field.starts_with("plant_") {
                i.set_attribute("placeholder", "same as the model").ok();
            }
            if matches!(field, "repair_time" | "u2_limit") {
                i.set_attribute("placeholder", "none").ok();
            }
            if field == "fault_when" {
                i.set_attribute("placeholder", "off (e.g. y > 0.9)").ok();
            }
            i
        };
        input.set_id(&input_id);
        input
            .set_attribute("aria-describedby", &format!("{input_id}-msg"))
            .ok();
        if opts.readonly {
            input.set_attribute("disabled", "").ok();
        }
        set_input_value(&input, &value);
        append(&wrap, &input);
        let u = unit(field);
        if !u.is_empty() {
            append(&wrap, &text(doc, "span", "ftc-unit", u));
        }
        if field == "fault_time" {
            let s = el(doc, "input", "ftc-slider");
            s.set_attribute("type", "range").ok();
            s.set_attribute("min", "0").ok();
            s.set_attribute("step", "any").ok();
            s.set_attribute("aria-label", "Fault time (slider)").ok();
            if opts.readonly {
                s.set_attribute("disabled", "").ok();
            }
            let s: HtmlInputElement = s.unchecked_into();
            s.set_max(texts.get("t_end").map(String::as_str).unwrap_or("20"));
            s.set_value(&value);
            append(&wrap, &s);
            slider = Some(s);
        }
        // The transfer function as the parser read it, under the field
        // (`1/(2s+1)(s+3)` reads as (s + 3)/(2 s + 1), which this shows).
        if TF_FIELDS.contains(&field) {
            let echo = el(doc, "div", "ftc-echo");
            append(&wrap, &echo);
            echoes.insert(field, echo);
        }
        let msg = el(doc, "div", "ftc-msg");
        msg.set_id(&format!("{input_id}-msg"));
        msg.set_attribute("aria-live", "polite").ok();
        append(&wrap, &msg);
        append(&container, &wrap);
        inputs.insert(field, input);
        messages.insert(field, msg);
    }

    // The sections go last, whatever the order of the fields.
    for (_, d) in &sections {
        append(&form, d);
    }
    listen(&form, "submit", |e| e.prevent_default());
    Fields { form, inputs, messages, echoes, slider }
}
