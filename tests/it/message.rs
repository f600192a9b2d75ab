//! The page's messages: every body survives its bytes (a field that serde
//! skipped or a map of unknown length would not), bytes from elsewhere decode
//! to nothing instead of a panic, and the panel's text says what the numbers
//! are: the block table's roots against G1's own factors, the labels that a
//! u2 limit and a trigger change, the goal's verdict.

use ftc_playground::design::{Design, Warning};
use ftc_playground::error::{Error, ErrorKind};
use ftc_playground::goal::Goal;
use ftc_playground::message::{from_bytes, to_bytes, Action, BlockRoots, LiveOp, Payload, PanelView, PlotAsk, Reply, Request, ScriptFormat, Texts};
use ftc_playground::scenario::Scenario;
use ftc_playground::simulate::simulate;
use ftc_playground::summary::{block_roots, design_table, fmt, goal_line, metric_rows, MetricsContext};

fn scenario(sets: &[(&str, &str)]) -> Scenario {
    let mut sc = Scenario::default();
    for (k, v) in sets {
        sc.set(k, v).unwrap();
    }
    sc
}

fn panel(sets: &[(&str, &str)], goal: Option<&str>) -> PanelView {
    let sc = scenario(sets);
    let d = Design::build(&sc).unwrap();
    let out = simulate(&d).unwrap().with_frequency(&d);
    let cx = MetricsContext::of(&sc);
    PanelView {
        warnings: out.warnings.clone(),
        design: Some(design_table(&d.blocks(), &out.loop_poles, out.states)),
        metrics: metric_rows(&out.metrics, cx),
        goal: goal.map(|g| goal_line(&Goal::parse(g).unwrap().check(&out, &d))),
    }
}

fn texts(pairs: &[(&str, &str)]) -> Texts {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

fn row<'a>(p: &'a PanelView, label: &str) -> Option<&'a str> {
    p.metrics.iter().find(|(k, _)| k == label).map(|(_, v)| v.as_str())
}

check! {
    fn a_reply_with_a_whole_panel_survives_its_bytes() {
        let mut p = panel(&[("u2_limit", "50"), ("detect_threshold", "0.1"), ("noise_rms", "0.01")], Some("max_error < 0.05"));
        p.warnings.push(Warning { field: "dt".into(), message: "0.5 s is longer than the loop's fastest time constant".into() });
        assert!(p.goal.is_some() && p.metrics.len() > 8 && p.design.is_some(), "{p:?}");
        let reply = Reply::Result {
            handle: 7,
            payload: Some(Payload::Ok(p)),
            drawn: vec![0, 3],
            stride: 1,
            work_ms: 3.25,
            simulate_ms: f64::NAN,
        };
        let back: Reply = from_bytes(&to_bytes(&reply)).expect("decodes");
        // NaN is not equal to itself: compare the text of both, which names it.
        assert_eq!(format!("{back:?}"), format!("{reply:?}"));
        let roots = Reply::Roots {
            handle: 7,
            roots: vec![
                BlockRoots { text: "(s+3)/((s+1)(s+2))".into(), gain: 1.0, zeros: vec![-3.0, 0.0], poles: vec![-1.0, 0.0, -2.0, 0.0], unreadable: None },
                BlockRoots { text: "1/(s+".into(), gain: 0.0, zeros: vec![], poles: vec![], unreadable: Some("G2: fix the field first, then drag".into()) },
            ],
        };
        let back: Reply = from_bytes(&to_bytes(&roots)).expect("decodes");
        assert_eq!(format!("{back:?}"), format!("{roots:?}"));
        // The watchdog waits for the run's own answer: roots answer no request.
        assert_eq!(roots.handle(), None);
    }
}

check! {
    fn errors_keep_their_fields_and_spans_through_the_bytes() {
        let errs = vec![
            Error { kind: ErrorKind::Syntax, field: "g1".into(), span: Some((3, 5)), message: "a ‘)’ is missing".into() },
            Error { kind: ErrorKind::Limit, field: String::new(), span: None, message: "10⁹ samples".into() },
        ];
        let reply = Reply::Result { handle: 1, payload: Some(Payload::Errors(errs.clone())), drawn: vec![], stride: 1, work_ms: 0.0, simulate_ms: 0.0 };
        match from_bytes::<Reply>(&to_bytes(&reply)) {
            Some(Reply::Result { payload: Some(Payload::Errors(back)), .. }) => assert_eq!(back, errs),
            other => panic!("{other:?}"),
        }
    }
}

check! {
    fn every_request_survives_its_bytes() {
        // One text: a map's order is its own, and the Debug texts compared below show it.
        let t = texts(&[("g1", "k*(s+3)/((s+1)(s+2))")]);
        let plots = vec![PlotAsk { key: "fig4".into(), w: 640, h: 320, hidden: false, view: (0.25, 0.5) }];
        let requests = vec![
            Request::Run { handle: 2, texts: t.clone(), plots: plots.clone(), dpr: 2.0, resimulate: true, preview: true, goal: Some("max_error < 0.1".into()) },
            Request::Live { handle: 2, op: LiveOp::Start { texts: t.clone(), window: 10.0 } },
            Request::Live { handle: 2, op: LiveOp::Frame { t: 1.5, actions: vec![(Action::Break, 1.25), (Action::Repair, 1.4)], plots, dpr: 1.0 } },
            Request::Live { handle: 2, op: LiveOp::Stop { actions: vec![] } },
            Request::Live { handle: 2, op: LiveOp::Cancel },
            Request::Csv { handle: 3 },
            Request::Script { handle: 3, format: ScriptFormat::Matlab, texts: t },
            Request::Hover { handle: 4, plot: "fig4".into(), frac: 0.5, view: (0.1, 0.3) },
            Request::Release { handle: 4 },
        ];
        for r in &requests {
            let back: Request = from_bytes(&to_bytes(r)).unwrap_or_else(|| panic!("{r:?} does not decode"));
            assert_eq!(format!("{back:?}"), format!("{r:?}"));
        }
    }
}

check! {
    fn a_handles_texts_survive_their_bytes() {
        let t = texts(&[("g1", "k*(s+3)/((s+1)(s+2))"), ("params", "k=1.2 in 0.5..2"), ("r1", "sin(π t)"), ("dt", "")]);
        let r = Request::Script { handle: 1, format: ScriptFormat::Python, texts: t.clone() };
        match from_bytes::<Request>(&to_bytes(&r)) {
            Some(Request::Script { texts, .. }) => assert_eq!(texts, t),
            other => panic!("{other:?}"),
        }
    }
}

check! {
    fn bytes_from_elsewhere_decode_to_nothing() {
        let good = to_bytes(&Request::Script { handle: 3, format: ScriptFormat::Python, texts: texts(&[("q", "1/(0.01s+1)")]) });
        // Every cut of a valid body, a byte flipped in its variant, and noise.
        for n in 0..good.len() {
            assert!(from_bytes::<Request>(&good[..n]).is_none(), "a body cut at {n} decoded");
        }
        let mut bad = good.clone();
        bad[0] = 200;
        assert!(from_bytes::<Request>(&bad).is_none());
        assert!(from_bytes::<Reply>(&[0xff; 64]).is_none());
        assert!(from_bytes::<Reply>(&[]).is_none());
    }
}

check! {
    fn the_block_table_lists_each_blocks_own_roots() {
        let p = panel(&[("g1", "(s+3)/((s+1)(s+2))"), ("g2", "1/(s+4)")], None);
        let table = p.design.unwrap();
        let g1 = table.rows.iter().find(|(f, _)| f == "g1").expect("a G1 row");
        let roots = |cell: &str| {
            let mut v: Vec<f64> = cell.split(", ").map(|x| x.parse::<f64>().unwrap()).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        assert_eq!(roots(&g1.1[2]), vec![-2.0, -1.0], "{g1:?}");
        assert_eq!(roots(&g1.1[3]), vec![-3.0], "{g1:?}");
        assert_eq!(&g1.1[4..], &["yes", "yes", "yes"]);
        let g2 = table.rows.iter().find(|(f, _)| f == "g2").expect("a G2 row");
        assert_eq!((g2.1[2].as_str(), g2.1[3].as_str()), ("-4.0000", "none"));
        assert!(table.loop_line.contains("states in the simulated loop"), "{}", table.loop_line);
    }
}

check! {
    fn a_u2_limit_labels_u2_as_the_command_and_a_trigger_adds_its_time() {
        let plain = panel(&[], None);
        assert!(row(&plain, "peak |u2|").is_some(), "{:?}", plain.metrics);
        assert!(row(&plain, "peak |u2| (commanded)").is_none());
        assert!(row(&plain, "fault triggered at").is_none());
        let limited = panel(&[("u2_limit", "40")], None);
        assert!(row(&limited, "peak |u2| (commanded)").is_some(), "{:?}", limited.metrics);
        assert!(row(&limited, "u2 just after the fault, u2(t_f+) (commanded)").is_some());
        assert!(row(&limited, "time with u2 at its limit").is_some());
        let never = panel(&[("fault_when", "t > 100")], None);
        assert_eq!(row(&never, "fault triggered at"), Some("never (the condition did not hold)"));
    }
}

check! {
    fn the_goal_line_says_why_an_invalid_design_fails() {
        let bad = panel(&[("Q", "-1")], Some("max_error < 1e9"));
        let g = bad.goal.unwrap();
        assert!(!g.met && g.text.starts_with("Goal not met: the design is not valid for the method"), "{g:?}");
        let good = panel(&[], Some("max_error < 1e9"));
        let g = good.goal.unwrap();
        assert!(g.met && g.text.starts_with("Goal met: ✓ max_error < 1e9"), "{g:?}");
    }
}

check! {
    fn numbers_read_with_four_decimals_or_three_in_scientific_form() {
        let cases = [(0.0, "0"), (1.0, "1.0000"), (-0.5, "-0.5000"), (1e-3, "0.0010"), (9.99e-4, "9.990e-4"), (12345.0, "1.234e4"), (9999.0, "9999.0000")];
        for (v, want) in cases {
            assert_eq!(fmt(v), want, "{v}");
        }
    }
}

check! {
    fn a_fault_without_a_jump_reads_zero_just_after_it() {
        // A drift starts from 0: u2(t_f+) is u2(t_f), about 0 (r2 = sin(0.4πt) at 10 s),
        // computed as -1e-15; the panel says 0. The paper's loss jumps to -74.9.
        let p = panel(&[("fault_mode", "drift"), ("fault_value", "0.3")], None);
        assert_eq!(row(&p, "u2 just after the fault, u2(t_f+)"), Some(fmt(0.0).as_str()));
        let p = panel(&[], None);
        let v: f64 = row(&p, "u2 just after the fault, u2(t_f+)").unwrap().parse().unwrap();
        assert!((v + 74.92).abs() < 0.01, "{v}");
    }
}

check! {
    fn the_pole_zero_maps_roots_are_read_by_the_worker() {
        let t = texts(&[("g1", "2(s+3)/((s+1)(s^2+2s+5))"), ("g2", "1/(s+"), ("q", "k/(s+1)"), ("params", "k=2")]);
        let blocks = ftc_playground::message::PZ_BLOCKS;
        let g1 = block_roots(&t, &blocks[0]);
        assert_eq!(g1.unreadable, None);
        assert_eq!(g1.gain, 2.0);
        assert_eq!(g1.zeros.len(), 2);
        assert!((g1.zeros[0] + 3.0).abs() < 1e-12 && g1.zeros[1] == 0.0, "{:?}", g1.zeros);
        // The poles -1 and -1 ± 2j, in some order: their sum and product, by Vieta.
        let poles: Vec<(f64, f64)> = g1.poles.chunks_exact(2).map(|p| (p[0], p[1])).collect();
        assert_eq!(poles.len(), 3);
        let re_sum: f64 = poles.iter().map(|p| p.0).sum();
        let im_sq: f64 = poles.iter().map(|p| p.1 * p.1).sum();
        assert!((re_sum + 3.0).abs() < 1e-12 && (im_sq - 8.0).abs() < 1e-12, "{poles:?}");
        assert_eq!(block_roots(&t, &blocks[1]).unreadable.as_deref(), Some("G2: fix the field first, then drag"));
        let q = block_roots(&t, &blocks[2]).unreadable.unwrap_or_default();
        assert!(q.starts_with("q: its text names parameters"), "{q}");
        // A field the texts lack reads as empty: no roots to drag.
        assert!(block_roots(&t, &blocks[3]).unreadable.is_some());
    }
}
