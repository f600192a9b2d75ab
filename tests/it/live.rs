//! Live mode against the batch run: a live run driven by irregular frames,
//! broken and repaired between samples, is turned into a scenario whose batch
//! run (an independent path: shared prefixes, anchored recordings) must give
//! the same samples up to rounding.

use ftc_playground::design::Design;
use ftc_playground::scenario::Scenario;
use ftc_playground::simulate::{simulate, Live};

fn live_vs_batch(sets: &[(&str, &str)], frames: &[f64], break_at: f64, repair_at: Option<f64>) {
    let mut sc = Scenario::default();
    for (k, v) in sets {
        sc.set(k, v).unwrap();
    }
    let d = Design::build(&sc).unwrap();
    let mut live = Live::new(&d, 1e3).unwrap();
    let mut broke = None;
    let mut repaired = None;
    for &t in frames {
        if broke.is_none() && t >= break_at {
            broke = Some(live.break_now(break_at).unwrap());
        }
        if let (Some(r), None) = (repair_at, repaired) {
            if t >= r && broke.is_some() {
                repaired = Some(live.repair_now(r).unwrap());
            }
        }
        live.advance(t).unwrap();
    }
    let tb = broke.unwrap();
    assert!(tb >= break_at && tb < break_at + sc.dt * 1.5, "{tb}");
    assert_replays(&live, tb, repaired);
}

/// The live run's samples are its scenario's batch run's, up to rounding.
fn assert_replays(live: &Live, tb: f64, repaired: Option<f64>) {
    let replay = live.scenario().unwrap();
    assert_eq!(replay.fault_time, tb);
    assert_eq!(replay.repair_time, repaired);
    let out = simulate(&Design::build(&replay).unwrap()).unwrap();
    let (a, b) = (&live.traces, &out.traces);
    assert_eq!(a.t.len(), b.t.len(), "samples");
    for name in [
        "r1",
        "r2",
        "u2",
        "y",
        "y_nominal",
        "y_uncompensated",
        "d_hat",
        "g1u1",
        "g2u2",
        "lost",
        "d_hat_normal",
    ] {
        let (x, y) = (a.column(name).unwrap(), b.column(name).unwrap());
        let scale = y.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let worst = x
            .iter()
            .zip(y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(worst <= 1e-10 * scale, "{name}: {worst:e} (scale {scale})");
    }
    // The fault and the repair did something: the compensated and uncompensated outputs part.
    let apart =
        a.y.iter()
            .zip(&a.y_uncompensated)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    assert!(apart > 0.1, "{apart}");
}

/// Frame times of a 60 Hz clock at `speed`, with a stall now and then.
fn clock(until: f64, speed: f64) -> Vec<f64> {
    let mut t = 0.0;
    let mut v = Vec::new();
    let mut k = 0u32;
    while t < until {
        t += speed / 60.0 * if k % 97 == 13 { 7.3 } else { 1.0 };
        v.push(t.min(until));
        k += 1;
    }
    v
}

check! {
    fn live_run_replays_as_its_scenario() {
        // The paper's example at ×1 and ×10, broken and repaired between samples.
        live_vs_batch(&[], &clock(16.0, 1.0), 7.3437, Some(12.00004));
        live_vs_batch(&[], &clock(20.0, 10.0), 3.21, None);
        // Mismatch, Q ≠ 0, reference steps between frames, actuator loss.
        live_vs_batch(
            &[
                ("plant_g1", "1.2(s+3)/((s+1)(s+2.5))"),
                ("plant_g2", "(s+6)/((s+4)(s+5.5))"),
                ("Q", "0.5/(s+10)"),
                ("r1", "step(t-1.2345)+0.5sin(2t)"),
                ("r2", "step(t-4.0001)-step(t-8.5)"),
                ("fault_mode", "actuator-loss"),
                ("severity", "0.7"),
            ],
            &clock(14.0, 2.5),
            5.55555,
            Some(9.87654),
        );
        // The form's horizon and repair time do not bind a live run: a step after
        // the horizon acts, a repair the user never asked for does not happen.
        live_vs_batch(&[("repair_time", "12"), ("r2", "step(t-25)"), ("t_end", "20")], &clock(30.0, 5.0), 5.0, None);
    }
}

check! {
    fn live_actions_in_the_wrong_order_are_errors() {
        let d = Design::build(&Scenario::default()).unwrap();
        let mut live = Live::new(&d, 10.0).unwrap();
        assert!(live.repair_now(1.0).is_err());
        live.advance(2.0).unwrap();
        live.break_now(2.0).unwrap();
        assert!(live.break_now(3.0).is_err());
        live.repair_now(3.0).unwrap();
        assert!(live.repair_now(4.0).is_err());
        // The window keeps at most twice its samples.
        live.advance(60.0).unwrap();
        assert!(live.traces.t.len() <= 2 * 10_001 + 1);
        // The hybrid loop does not run live.
        let mut sc = Scenario::default();
        sc.set("u2_limit", "5").unwrap();
        assert!(Live::new(&Design::build(&sc).unwrap(), 10.0).is_err());
    }
}

check! {
    fn an_action_at_the_last_recorded_sample_stays_after_it() {
        // While the worker lags, the page's clock stands at the worker's time
        // plus a margin, a sample time up to rounding; a click then asks for
        // the time of the last sample recorded. The scenario writes 2002 dt as
        // 2.002, one ulp below it: the fault must not go before a sample
        // already recorded healthy (the batch run would record it broken).
        let sc = Scenario::default();
        let d = Design::build(&sc).unwrap();
        let mut below = 0;
        for m in 2000..2040usize {
            let t = m as f64 * sc.dt;
            below += usize::from(ftc_playground::decimal::parse_f64(&ftc_playground::tf::fmt_num(t)).unwrap() < t);
            let mut live = Live::new(&d, 1e3).unwrap();
            live.advance(t).unwrap();
            let tb = live.break_now(t).unwrap();
            assert!(tb >= t, "m {m}: the fault at {tb} precedes the recorded sample at {t}");
            // The repair likewise, at a later recorded sample.
            let t2 = (m + 1000) as f64 * sc.dt;
            live.advance(t2).unwrap();
            let tr = live.repair_now(t2).unwrap();
            assert!(tr >= t2, "m {m}: the repair at {tr} precedes the recorded sample at {t2}");
            live.advance(t2 + 2.0).unwrap();
            assert_replays(&live, tb, Some(tr));
        }
        assert!(below >= 5, "the case this test is about occurs ({below} times)");
    }
}

check! {
    fn a_stopped_live_run_replays_with_its_own_times() {
        // A long decimal step: 951 dt written short (3.16999999999968) reads as a
        // horizon of 951 samples, not 952; and fmt_num of a time read from
        // fmt_num's own text can move it by an ulp. The replay must keep the
        // live run's samples and times exactly.
        let mut sc = Scenario::default();
        sc.set("dt", "0.003333333333333").unwrap();
        let d = Design::build(&sc).unwrap();
        for m in [951usize, 624, 1248] {
            let mut live = Live::new(&d, 1e3).unwrap();
            let tb = live.break_now(1.0).unwrap();
            let tr = live.repair_now(2.07).unwrap();
            let now = m as f64 * sc.dt;
            live.advance(now).unwrap();
            let replay = live.scenario().unwrap();
            assert_eq!(replay.samples(), live.traces.t.len(), "m {m}: the horizon {} counts the live run's samples", replay.t_end);
            assert_eq!((replay.fault_time, replay.repair_time), (tb, Some(tr)), "m {m}");
            assert_replays(&live, tb, Some(tr));
        }
    }
}

check! {
    fn the_last_sample_of_a_live_run_takes_no_action() {
        // A live run holds at most MAX_LIVE_SAMPLES: an action at its end is
        // refused with the reason, and a repair never falls on its fault.
        let mut sc = Scenario::default();
        sc.set("dt", "0.1").unwrap();
        let d = Design::build(&sc).unwrap();
        let mut live = Live::new(&d, 10.0).unwrap();
        let end = (ftc_playground::simulate::MAX_LIVE_SAMPLES - 1) as f64 * sc.dt;
        while !live.full() {
            live.advance(end + 1.0).unwrap();
        }
        let e = live.break_now(end + 1.0).unwrap_err();
        assert!(e.to_string().contains("last sample"), "{e}");
        let mut live = Live::new(&d, 10.0).unwrap();
        let tb = live.break_now(end - 2.0 * sc.dt).unwrap();
        let tr = live.repair_now(end);
        assert!(tr.as_ref().map_or(true, |&r| r > tb), "{tr:?}");
    }
}
