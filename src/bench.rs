//! The benchmark behind `ftc bench` and its wasm twin: the full re-simulation
//! of a scenario (parse, design, all runs, all traces), as an edit on the page does it.

use crate::design::Design;
use crate::error::{Error, ErrorKind, Result};
use crate::scenario::Scenario;
use serde::Serialize;

#[derive(Clone, Debug, Serialize)]
pub struct Stats {
    pub median_ms: f64,
    pub min_ms: f64,
    pub samples: usize,
    pub reps: usize,
}

/// One full re-simulation; returns the number of samples.
pub fn once(sc: &Scenario) -> Result<usize> {
    let d = Design::build(sc).map_err(|mut e| e.remove(0))?;
    let out = crate::simulate::simulate(&d)?;
    Ok(out.traces.t.len())
}

/// Times `reps` re-simulations with `now_ms`, a monotonic clock in milliseconds.
pub fn run_with(sc: &Scenario, reps: usize, now_ms: impl Fn() -> f64) -> Result<Stats> {
    let samples = once(sc)?; // warm-up, and the error if there is one
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        let t0 = now_ms();
        once(sc)?;
        times.push(now_ms() - t0);
    }
    crate::sort::sort_by(&mut times, f64::total_cmp);
    let median = times
        .get(times.len() / 2)
        .copied()
        .ok_or_else(|| Error::new(ErrorKind::Limit, "no repetitions"))?;
    Ok(Stats {
        median_ms: median,
        min_ms: times[0],
        samples,
        reps,
    })
}

#[cfg(not(target_arch = "wasm32"))]
pub fn run(sc: &Scenario, reps: usize) -> Result<Stats> {
    let start = std::time::Instant::now();
    run_with(sc, reps, move || start.elapsed().as_secs_f64() * 1e3)
}
