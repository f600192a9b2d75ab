use ftc_playground::{design::Design, scenario::Scenario, simulate::simulate};
fn main() {
    let d = Design::build(&Scenario::default()).unwrap();
    for _ in 0..5 {
        let _ = simulate(&d).unwrap();
    }
}
