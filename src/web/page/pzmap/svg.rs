//! A pole-zero map drawn as SVG: the axes at a round half-width, each pole
//! (×) and zero (○) a focusable marker with an accessible name, unstable
//! ones marked.

use super::*;

pub(super) fn svg_el(tag: &str) -> Element {
    document()
        .create_element_ns(Some(SVG), tag)
        .expect("svg element")
}

pub(super) fn attrs(e: &Element, list: &[(&str, String)]) {
    for (k, v) in list {
        e.set_attribute(k, v).ok();
    }
}

/// A view half-width that holds every root with a margin, rounded up to 1, 2 or 5 × 10^k.
pub(super) fn nice_half(r: &Roots) -> f64 {
    let m = r
        .zeros
        .iter()
        .chain(&r.poles)
        .fold(0.0f64, |m, z| m.max(z.re.abs()).max(z.im.abs()));
    let want = (m * 1.3).max(1.0);
    let p = 10f64.powf(want.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|k| k * p)
        .find(|v| *v >= want)
        .unwrap_or(10.0 * p)
}

fn to_px(half: f64, z: C64) -> (f64, f64) {
    (
        (z.re / half + 1.0) * SIZE / 2.0,
        (1.0 - z.im / half) * SIZE / 2.0,
    )
}

fn describe(z: C64) -> String {
    let re = crate::factored::short(z.re);
    if z.im == 0.0 {
        re
    } else {
        let im = crate::factored::short(z.im.abs());
        format!("{re} {} {im}j", if z.im > 0.0 { "+" } else { "−" })
    }
}

/// Redraws map `k` from its roots.
///
/// Long because it writes the SVG element by element, in drawing order.
pub(super) fn draw(dom: &Dom, k: usize) {
    let map = &dom.maps[k];
    let r = map.roots.borrow();
    map.svg.set_text_content(None);
    let h = r.half;
    // The right half plane, shaded; the axes.
    let rhp = svg_el("rect");
    attrs(
        &rhp,
        &[
            ("x", crate::decimal::num(SIZE / 2.0).to_string()),
            ("y", "0".into()),
            ("width", crate::decimal::num(SIZE / 2.0).to_string()),
            ("height", crate::decimal::num(SIZE).to_string()),
            ("class", "ftc-pz-rhp".into()),
        ],
    );
    append(&map.svg, &rhp);
    for (x1, y1, x2, y2) in [
        (0.0, SIZE / 2.0, SIZE, SIZE / 2.0),
        (SIZE / 2.0, 0.0, SIZE / 2.0, SIZE),
    ] {
        let l = svg_el("line");
        attrs(
            &l,
            &[
                ("x1", crate::decimal::num(x1).to_string()),
                ("y1", crate::decimal::num(y1).to_string()),
                ("x2", crate::decimal::num(x2).to_string()),
                ("y2", crate::decimal::num(y2).to_string()),
                ("class", "ftc-pz-axis".into()),
            ],
        );
        append(&map.svg, &l);
    }
    let scale = svg_el("text");
    attrs(
        &scale,
        &[
            ("x", crate::decimal::num(SIZE - 4.0).to_string()),
            ("y", crate::decimal::num(SIZE / 2.0 - 4.0).to_string()),
            ("class", "ftc-pz-scale".into()),
        ],
    );
    scale.set_text_content(Some(&crate::factored::short(h)));
    append(&map.svg, &scale);
    for (is_pole, list) in [(false, &r.zeros), (true, &r.poles)] {
        for (i, &z) in list.iter().enumerate() {
            let (x, y) = to_px(h, z);
            let g = svg_el("g");
            // A real root typed more than once: "double", "triple", "4-fold".
            let times = if z.im == 0.0 {
                list.iter()
                    .filter(|w| w.im == 0.0 && (w.re - z.re).abs() <= 1e-9 * z.re.abs().max(1.0))
                    .count()
            } else {
                1
            };
            let double = times > 1;
            let many = match times {
                2 => "double ".to_string(),
                3 => "triple ".to_string(),
                n if n > 3 => format!("{n}-fold "),
                _ => String::new(),
            };
            let kind = if is_pole { "pole" } else { "zero" };
            let label = format!(
                "{many}{kind} of {} at {}{}",
                map.name,
                describe(z),
                if double {
                    " (move it up or down to split it into a pair)"
                } else {
                    ""
                }
            );
            attrs(
                &g,
                &[
                    (
                        "class",
                        format!(
                            "ftc-pz-marker ftc-pz-{kind}{}",
                            if is_pole && z.re > 0.0 {
                                " ftc-pz-unstable"
                            } else {
                                ""
                            }
                        ),
                    ),
                    ("tabindex", "0".into()),
                    ("role", "button".into()),
                    ("aria-label", label),
                    ("data-kind", kind.into()),
                    ("data-index", i.to_string()),
                    ("transform", format!("translate({},{})", crate::decimal::fixed(x, 2), crate::decimal::fixed(y, 2))),
                ],
            );
            // A larger transparent target under the glyph, for the pointer.
            let hit = svg_el("circle");
            attrs(&hit, &[("r", "9".into()), ("class", "ftc-pz-hit".into())]);
            append(&g, &hit);
            if is_pole {
                for (a, b) in [(-5.0, 5.0), (5.0, 5.0)] {
                    let l = svg_el("line");
                    attrs(
                        &l,
                        &[
                            ("x1", crate::decimal::num(a).to_string()),
                            ("y1", crate::decimal::num(-b).to_string()),
                            ("x2", crate::decimal::num(-a).to_string()),
                            ("y2", crate::decimal::num(b).to_string()),
                        ],
                    );
                    append(&g, &l);
                }
            } else {
                let c = svg_el("circle");
                attrs(&c, &[("r", "5".into())]);
                append(&g, &c);
            }
            append(&map.svg, &g);
        }
    }
    let unstable = r.poles.iter().any(|p| p.re > 0.0);
    let nonmin = map.field == "g2" && r.zeros.iter().any(|z| z.re > 0.0);
    let note = match (unstable, nonmin) {
        (true, _) => format!("{}: a pole in the right half plane (unstable)", map.name),
        (_, true) => "G2: a zero in the right half plane: q/G2 is unstable".to_string(),
        _ => String::new(),
    };
    drop(r);
    say(map, &note);
    if let Some((pole, i)) = map.focus.take() {
        let sel = format!(
            "[data-kind={}][data-index=\"{i}\"]",
            if pole { "pole" } else { "zero" }
        );
        if let Ok(Some(e)) = map.svg.query_selector(&sel) {
            if let Some(h) = e.dyn_ref::<web_sys::SvgElement>() {
                let _ = h.focus();
            }
        }
    }
}
