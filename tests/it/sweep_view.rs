//! The page's sweep view without the page: its fields' errors land on the
//! field at fault with the place marked, its points are the nested loops of
//! the axes, a click finds the nearest point on each axis's own scale, its
//! link round-trips beside the scenario's, and its figure says where its data
//! went, on the axes' edges.

use ftc_playground::plot::sweep::draw_map;
use ftc_playground::scenario::Scenario;
use ftc_playground::sweep::view::{plan, point_at, shape, split_fragment, table, to_fragment, Shape, PAGE_MAX_POINTS};
use std::collections::HashMap;

fn texts(sets: &[(&str, &str)]) -> HashMap<String, String> {
    let d = Scenario::default();
    let mut t: HashMap<String, String> = ftc_playground::scenario::FIELDS.iter().map(|f| (f.to_string(), d.get(f))).collect();
    for (k, v) in sets {
        t.insert(k.to_string(), v.to_string());
    }
    t
}

fn param_texts() -> HashMap<String, String> {
    texts(&[("params", "k=1, tau=0.01"), ("plant_g1", "k*(s+3)/((s+1)(s+2))"), ("q", "1/(tau s+1)")])
}

check! {
    fn each_bad_field_of_the_view_is_an_error_on_that_field() {
        let t = param_texts();
        let err = |x: &str, y: &str, m: &str| {
            let e = plan(&t, x, y, m).expect_err("an error");
            (e[0].field.clone(), e[0].span, e[0].message.clone())
        };
        let (f, span, msg) = err("kk=1:2:3", "", "max_error");
        assert_eq!((f.as_str(), span), ("sweep_x", Some((0, 2))), "{msg}");
        assert!(msg.contains("the parameters are k, tau"), "{msg}");
        let (f, _, msg) = err("", "", "max_error");
        assert_eq!(f, "sweep_x", "{msg}");
        let (f, _, msg) = err("k=0.5:1.5:5", "k=1:2:3", "max_error");
        assert_eq!(f, "sweep_y", "{msg}");
        let (f, span, msg) = err("k=0.5:1.5:5", "tau=0:1:3:log", "max_error");
        assert_eq!(f, "sweep_y", "{msg}");
        assert!(span.is_some(), "{msg}");
        let (f, _, msg) = err("k=0.5:1.5:5", "", "max_eror");
        assert_eq!(f, "sweep_metric", "{msg}");
        let side = (PAGE_MAX_POINTS as f64).sqrt() as u64 + 1;
        let (f, _, msg) = err(&format!("k=0.5:1.5:{side}"), &format!("tau=1e-3:1e-1:{side}"), "max_error");
        assert_eq!(f, "sweep_x", "{msg}");
        assert!(msg.contains("ftc sweep"), "{msg}");
        // The scenario's own errors stay on its fields.
        let bad = texts(&[("g1", "(s+1")]);
        assert_eq!(plan(&bad, "fault_time=1:2:3", "", "max_error").expect_err("an error")[0].field, "g1");
    }
}

check! {
    fn a_view_of_two_axes_is_their_nested_loops_first_axis_slowest() {
        let s = plan(&param_texts(), "k=0.5:1.5:3", "tau=1e-3:1e-1:3:log", "max_error").unwrap();
        let sh = shape(&s);
        assert_eq!(sh.points(), 9);
        assert_eq!(sh.axes[0], ("k".to_string(), vec![0.5, 1.0, 1.5]));
        let taus = &sh.axes[1].1;
        for (t, want) in taus.iter().zip([1e-3, 1e-2, 1e-1]) {
            assert!((t / want - 1.0).abs() < 1e-12, "{taus:?}");
        }
        let values: Vec<Option<f64>> = (0..9).map(|i| if i == 4 { None } else { Some(i as f64) }).collect();
        let t = table(&s, &values);
        assert_eq!(t.columns, vec!["k", "tau", "max_error"]);
        assert_eq!(t.rows.len(), 9);
        assert_eq!(t.rows[5][0], Some(1.0));
        assert!((t.rows[5][1].unwrap() / 1e-1 - 1.0).abs() < 1e-12);
        assert_eq!(t.rows[5][2], Some(5.0));
        assert_eq!(t.rows[4][2], None);
    }
}

check! {
    fn a_click_finds_the_nearest_point_on_each_axiss_scale() {
        let sh = Shape { axes: vec![("k".into(), vec![0.5, 1.0, 1.5]), ("tau".into(), vec![1e-3, 1e-2, 1e-1])] };
        // In decades 0.004 = 10^−2.4 is nearer 1e-2 than 1e-3.
        assert_eq!(point_at(&sh, 0.9, 0.004, (false, true)), Some(1 * 3 + 1));
        // On a linear scale 0.004 is nearest 1e-3.
        assert_eq!(point_at(&sh, 0.9, 0.004, (false, false)), Some(1 * 3 + 0));
        assert_eq!(point_at(&sh, -10.0, 1e9, (false, true)), Some(2));
        let line = Shape { axes: vec![("fault_time".into(), vec![1.0, 2.0, 3.0, 4.0])] };
        assert_eq!(point_at(&line, 3.4, f64::NAN, (false, false)), Some(2));
        assert_eq!(point_at(&Shape::default(), 0.0, 0.0, (false, false)), None);
    }
}

check! {
    fn the_views_link_rides_beside_the_scenarios_and_reads_back() {
        let part = to_fragment("k=0.5:1.5:41", "tau=1e-3:1e-1:25:log", "max_error");
        assert_eq!(part, "sweep_x=k%3D0.5%3A1.5%3A41&sweep_y=tau%3D1e-3%3A1e-1%3A25%3Alog&sweep_metric=max_error");
        let frag = format!("#g1=1/(s%2B1)&{part}&t_end=5");
        let (rest, view) = split_fragment(&frag);
        assert_eq!(rest, "g1=1/(s%2B1)&t_end=5");
        assert_eq!(view, vec![("sweep_x", "k=0.5:1.5:41".to_string()), ("sweep_y", "tau=1e-3:1e-1:25:log".to_string()), ("sweep_metric", "max_error".to_string())]);
        // A blank second axis is left out; a link without a sweep is the scenario's alone.
        assert_eq!(to_fragment("fault_time=1:19:37", " ", "peak_u2"), "sweep_x=fault_time%3D1%3A19%3A37&sweep_metric=peak_u2");
        assert_eq!(split_fragment("g1=1/(s%2B1)"), ("g1=1/(s%2B1)".to_string(), vec![]));
    }
}

#[cfg(not(target_arch = "wasm32"))]
#[test]
fn the_figure_says_where_its_data_went_on_the_cells_edges() {
    use plotters::prelude::*;
    ftc_playground::plot::register_font();
    let s = plan(&param_texts(), "k=0.5:1.5:3", "tau=1e-3:1e-1:3:log", "max_error").unwrap();
    let values: Vec<Option<f64>> = (0..9).map(|i| Some(i as f64)).collect();
    let mut svg = String::new();
    let frame = {
        let root = SVGBackend::with_string(&mut svg, (640, 360)).into_drawing_area();
        draw_map(&root, &table(&s, &values), &[0, 1], 2, true).unwrap()
    };
    let [l, t, r, b] = frame.px;
    assert!(0 < l && l < r && r < 640 && 0 < t && t < b && b < 360, "{frame:?}");
    // k's cells reach half a cell past 0.5 and 1.5; tau's half a decade past 1e-3 and 1e-1.
    assert_eq!((frame.x.0, frame.x.1, frame.x.2), (0.25, 1.75, false));
    assert!((frame.y.0.log10() + 3.5).abs() < 1e-9 && (frame.y.1.log10() + 0.5).abs() < 1e-9 && frame.y.2, "{frame:?}");
    // The decades are the log axis's ticks.
    for tick in ["0.001", "0.01", "0.1"] {
        assert!(svg.contains(&format!(">\n{tick}\n</text>")), "no tick {tick}");
    }
}
