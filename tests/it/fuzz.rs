//! The whole path, text → design → simulation, on generated inputs: every
//! answer is a value (an error or finite traces), none a panic, each within
//! a time budget.

use ftc_playground::design::Design;
use ftc_playground::scenario::Scenario;
use ftc_playground::simulate::simulate;

struct Rng(u64);
impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// Pieces a person types, fragments of both grammars, and characters that
/// are not in either (multi-byte among them).
const PIECES: &[&str] = &[
    "s", "t", "1", "0.01", "2", "3.5e-3", "1e8", "(", ")", "+", "-", "*", "/", "^", "^2", "^-1",
    "**", "pi", "sin(", "cos(", "exp(", "step(", "t-1", "2t", "(s+1)", "(s^2+1)", "0.01s+1", " ",
    "é", "−", "✓", "😀", ",", "=", "G1(s)=", "e", "j", "1e400", "0", ".", "^40", "s^4+1",
];

fn text(rng: &mut Rng) -> String {
    let n = 1 + rng.below(12);
    (0..n).map(|_| PIECES[rng.below(PIECES.len())]).collect()
}

fn number(rng: &mut Rng) -> String {
    ["0.5", "1", "2", "3.7", "10", "0.01", "1e-3", "40", "0"][rng.below(9)].to_string()
}

/// A well-formed transfer function or reference, then perhaps one piece
/// inserted at a random character boundary, so the simulation is reached often.
fn near_valid(rng: &mut Rng, signal: bool) -> String {
    let mut t = if signal {
        let terms = ["sin(_t)", "cos(_t+1)", "step(t-_)", "_*t", "exp(-_*t)", "_"];
        (0..1 + rng.below(4))
            .map(|_| terms[rng.below(terms.len())].replace('_', &number(rng)))
            .collect::<Vec<_>>()
            .join("+")
    } else {
        let factors = ["(s+_)", "(s^2+_s+_)", "(_s+1)", "s", "(s-_)"];
        let num: String = (0..rng.below(3))
            .map(|_| factors[rng.below(factors.len())].replace('_', &number(rng)))
            .collect();
        let den: String = (0..1 + rng.below(4))
            .map(|_| factors[rng.below(factors.len())].replace('_', &number(rng)))
            .collect();
        format!("{}{num}/({den})", number(rng))
    };
    if rng.below(3) == 0 {
        let cuts: Vec<usize> = t.char_indices().map(|(i, _)| i).collect();
        let at = cuts[rng.below(cuts.len())];
        t.insert_str(at, PIECES[rng.below(PIECES.len())]);
    }
    t
}

/// One input through the whole path; returns whether it simulated.
fn through(sc: &Scenario) -> bool {
    #[cfg(not(target_arch = "wasm32"))]
    let start = std::time::Instant::now();
    let simulated = match Design::build(sc) {
        Err(errs) => {
            assert!(!errs.is_empty() && errs.iter().all(|e| !e.message.is_empty()));
            false
        }
        Ok(d) => match simulate(&d) {
            Err(e) => {
                assert!(!e.message.is_empty() && !e.field.is_empty(), "{e:?}");
                false
            }
            Ok(out) => {
                for name in ftc_playground::simulate::CSV_COLUMNS {
                    let col = out.traces.column(name).unwrap();
                    assert!(
                        col.iter().all(|v| v.is_finite()),
                        "{name} not finite for {sc:?}"
                    );
                }
                true
            }
        },
    };
    #[cfg(not(target_arch = "wasm32"))]
    assert!(
        // A bound that catches a runaway, not a slow machine: speed is the benchmarks'.
        start.elapsed().as_secs_f64() < 10.0,
        "{:?} for {sc:?}",
        start.elapsed()
    );
    simulated
}

check! {
    fn generated_text_in_every_field_gives_a_value() {
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        let mut ran = 0;
        for i in 0..400 {
            let mut sc = Scenario { t_end: 1.0, dt: 0.01, fault_time: 0.5, ..Scenario::default() };
            let signal = i % 6 == 4;
            let t = if (i / 6) % 2 == 0 { text(&mut rng) } else { near_valid(&mut rng, signal) };
            match i % 6 {
                0 => sc.g1 = t,
                1 => sc.g2 = t,
                2 => sc.q = t,
                3 => sc.q_est = t,
                4 => sc.r1 = t,
                _ => sc.plant_g2 = t,
            }
            ran += through(&sc) as usize;
        }
        // Enough of them are valid to reach the simulation, not just the parser.
        assert!(ran >= 60, "only {ran} of 400 simulated");
    }
}

check! {
    fn long_and_large_inputs_are_bounded() {
        let long_sum: String = (0..400).map(|i| format!("+{i}s")).collect();
        let steps: String = (0..400).map(|i| format!("+step(t-{})", i as f64 * 0.0025)).collect();
        let cases = [
            Scenario { g1: format!("1/(s+1{long_sum})"), ..Scenario::default() },
            Scenario { r1: steps, ..Scenario::default() },
            Scenario { g1: "(((s^40)^40)^40)".into(), ..Scenario::default() },
            Scenario { g1: "1/(s+1)^40".into(), ..Scenario::default() },
            Scenario { r1: "é".repeat(1500), ..Scenario::default() },
        ];
        for mut sc in cases {
            sc.t_end = 1.0;
            sc.dt = 0.001;
            sc.fault_time = 0.5;
            through(&sc);
        }
    }
}
