//! Beyond the ideal loop (issue 11): fault kinds, repair, conditional trigger,
//! actuator limit, detection and noise, each against an independent reference
//! (closed forms here; solve_ivp with events in tests/peers).

use ftc_playground::design::Design;
use ftc_playground::scenario::{FaultMode, Scenario};
use ftc_playground::simulate::{simulate, ALL_COLUMNS};

fn run(sc: &Scenario) -> ftc_playground::Outcome {
    let d = Design::build(sc).unwrap_or_else(|e| panic!("{e:?}"));
    simulate(&d).unwrap_or_else(|e| panic!("{e}"))
}

/// FNV-1a over the bits of every trace, column after column.
fn bits_hash(out: &ftc_playground::Outcome) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for name in ALL_COLUMNS {
        for v in out.traces.column(name).unwrap() {
            for b in v.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

check! {
    fn the_paper_example_is_unchanged_to_the_last_bit() {
        // Hashes of every trace as the main before issue 11 computed them (commit
        // 0b2e0a5), for the paper's example and for one with mismatch, Q ≠ 0 and
        // actuator loss: the new fields at their defaults change nothing.
        let paper = run(&Scenario::default());
        let mut sc = Scenario::default();
        sc.set("plant_g1", "(s+3.3)/((s+1.1)(s+2))").unwrap();
        sc.set("Q", "0.5/(s+2)").unwrap();
        sc.fault_mode = FaultMode::ActuatorLoss;
        sc.severity = 0.7;
        sc.fault_time = 4.3;
        let other = run(&sc);
        // Native and wasm differ in the last bits of sin (the platform's libm
        // against Rust's), so each target has its own pair.
        let expected: (u64, u64) = if cfg!(target_arch = "wasm32") {
            (15944522220297568370, 4847658461475870453)
        } else {
            (0x3113f242c1f968a, 0xcb5678a5328f6bc0)
        };
        assert_eq!((bits_hash(&paper), bits_hash(&other)), expected);
    }
}
