//! Downloads: the traces as CSV and the python-control or MATLAB script (from
//! the worker), the scenario as JSON, a plot as PNG, and the link.

use super::*;

pub(super) fn download_url(url: &str, name: &str) {
    let doc = document();
    let a = el(&doc, "a", "");
    a.set_attribute("href", url).ok();
    a.set_attribute("download", name).ok();
    if let Some(body) = doc.body() {
        let _ = body.append_child(&a);
        if let Some(h) = a.dyn_ref::<HtmlElement>() {
            h.click();
        }
        a.remove();
    }
}

pub(super) fn download_text(content: &str, mime: &str, name: &str) {
    let parts = js_sys::Array::of1(&JsValue::from_str(content));
    let opts = web_sys::BlobPropertyBag::new();
    opts.set_type(mime);
    let Ok(blob) = web_sys::Blob::new_with_str_sequence_and_options(&parts, &opts) else {
        return;
    };
    download_blob(&blob, name);
}

/// Saves a file the worker built (the CSV) or the page did.
pub(super) fn download_blob(blob: &web_sys::Blob, name: &str) {
    let Ok(url) = web_sys::Url::create_object_url_with_blob(blob) else {
        return;
    };
    download_url(&url, name);
    // Revoked once the download has started: a large file may still be read.
    let cb = super::once(move || {
        let _ = web_sys::Url::revoke_object_url(&url);
    });
    if let Some(w) = web_sys::window() {
        let _ = w.set_timeout_with_callback_and_timeout_and_arguments_0(cb.unchecked_ref(), 60_000);
    }
}

pub(super) fn export(id: usize, what: &str) {
    with_instance(id, |dom, st, id| match what {
        "csv" => {
            if st.simulated {
                st.csv_wanted = engine::post(&Request::Csv { handle: id as u32 });
                // Queued with the runs: a run asked for while the worker builds a
                // long file starts its budget when the file is done, not before.
                if let Some(seq) = st.csv_wanted {
                    engine::watch(id, seq);
                }
            }
        }
        "python" | "matlab" => {
            // Built in the worker, from the inputs as they are now.
            let format = if what == "matlab" { ScriptFormat::Matlab } else { ScriptFormat::Python };
            let msg = Request::Script { handle: id as u32, format, texts: st.texts.clone() };
            if engine::post(&msg).is_none() {
                dom.status
                    .set_text_content(Some("The simulator could not start: no script."));
            }
        }
        "json" => {
            if let Ok(sc) = Scenario::from_texts(&st.texts) {
                // Written from the field table: the page carries no serde JSON writer.
                download_text(&crate::scenario_json::to_json_text(&sc), "application/json", "ftc-scenario.json");
            }
        }
        "link" => {
            let href = web_sys::window()
                .and_then(|w| w.location().href().ok())
                .unwrap_or_default();
            if let Some(l) = &dom.link {
                l.set_value(&href);
                l.select();
            }
            if let Some(w) = web_sys::window() {
                let _ = w.navigator().clipboard().write_text(&href);
            }
            dom.status.set_text_content(Some(
                "Link copied (it is also in the box beside the button).",
            ));
        }
        _ => {}
    });
}
