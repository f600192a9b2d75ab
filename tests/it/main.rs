//! The integration tests, one binary. Every check is written once with
//! `check!` and runs natively under `cargo test` and as WebAssembly under node
//! with wasm-bindgen-test.
//!
//! - `closed_form`: hand-derived responses (residues) the simulations are checked against.
//! - `poly_roots`: roots against the roots of products we expanded.
//! - `tf_engine`: parsing, normal form, cancellation, analysis, realisation.
//! - `tf_table`: a table of tricky transfer functions against closed-form roots and gains.
//! - `properties`: proptest properties of random transfer functions (native only).
//! - `bad_input`: the table of inputs that must give a clear error, never a panic.
//! - `signals`: reference signals and their generators.
//! - `simulation`: the loop against closed forms, the paper's figures, metrics, limits.
//! - `scenario_io`: JSON and URL fragment round trips.
//! - `drawing`: decimation and the native figure files.
//! - `frequency`: the frequency view's adaptive grid against closed-form peaks and notches.
//! - `fuzz`: generated text through the whole path, text → design → simulation.
//! - `identities`: Theorem 3.2 over random scenarios against closed forms; linearity,
//!   time shift, severity, sample step.
//! - `maxima`: maxima over continuous time against closed forms.
//! - `message`: the page's messages through their bytes, and the panel's text.
//! - `sort`: the crate's small stable sort against the standard library's.
//! - `edit_loop`: the page's edit loop as a state machine: preview then full run, edits in
//!   flight, the watchdog, Back, a lost worker, a widget removed mid-run.
//! - `expm`: the matrix exponential against closed forms (rotations, Jordan and badly
//!   scaled triangular blocks) and identities; non-finite and huge arguments end.
//! - `decimal`: decimal text to f64 (JavaScript's parser in the page) against the standard library's.
//! - `sweep`: named parameters, sweep points against single runs, the Monte Carlo closed form.
//! - `sweep_view`: the page's sweep view: its fields' errors, points, clicks, link and figure.
//! - `cli`: the `ftc` binary (native only: it starts processes).
//! - `architecture`: the module graph read off the sources has no circles (native only).

macro_rules! check {
    ($(#[$m:meta])* fn $name:ident() $body:block) => {
        $(#[$m])*
        #[cfg_attr(not(target_arch = "wasm32"), test)]
        #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
        fn $name() $body
    };
}

#[cfg(not(target_arch = "wasm32"))]
mod architecture;
mod bad_input;
mod beyond;
mod caret;
#[cfg(not(target_arch = "wasm32"))]
mod cli;
mod closed_form;
mod decimal;
mod drawing;
mod edit_loop;
mod expm;
mod factored;
mod frequency;
mod fuzz;
mod goal;
mod identities;
mod live;
mod maxima;
mod message;
mod poly_roots;
#[cfg(not(target_arch = "wasm32"))]
mod properties;
mod scenario_io;
mod signals;
mod simulation;
mod sort;
mod sweep;
mod sweep_view;
mod tf_engine;
mod tf_table;
