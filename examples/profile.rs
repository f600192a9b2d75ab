use ftc_playground::{
    design::Design,
    scenario::Scenario,
    simulate::{simulate_with, System},
};
use std::time::Instant;
fn main() {
    let sc = Scenario::default();
    let reps = 200;
    let t = Instant::now();
    for _ in 0..reps {
        let _ = Design::build(&sc).unwrap();
    }
    println!(
        "design {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let d = Design::build(&sc).unwrap();
    let t = Instant::now();
    for _ in 0..reps {
        let _ = System::new(&d).unwrap();
    }
    println!(
        "system {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let sys = System::new(&d).unwrap();
    let t = Instant::now();
    for _ in 0..reps {
        let _ = simulate_with(&d, &sys).unwrap();
    }
    println!(
        "simulate {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    let t = Instant::now();
    for _ in 0..reps {
        let _ = sys.loop_poles(ftc_playground::simulate::Mode::FAULTED);
    }
    println!(
        "loop_poles {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
}
