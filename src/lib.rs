//! ftc-playground: the fault tolerant control design of "A design method of
//! fault tolerant control systems using fault estimator for multi-plant
//! systems", simulated exactly, for the command line, the browser and tests.
//!
//! The numeric core (`poly`, `tf`, `ss`, `signal`, `scenario`, `design`,
//! `simulate`) never touches the DOM; `web` is the only module that does.

pub mod analysis;
pub mod bench;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
mod cli_sweep;
pub mod condition;
pub mod decimal;
pub mod design;
pub mod edit_loop;
pub mod error;
pub mod export;
pub mod expm;
pub mod expr;
pub mod factored;
pub mod field;
pub mod figure;
pub mod freq;
pub mod goal;
pub mod message;
pub mod noise;
pub mod param;
pub mod plot;
pub mod poly;
#[cfg(feature = "python")]
mod python;
pub mod roots;
pub mod scenario;
pub mod scenario_json;
pub mod signal;
pub mod simulate;
pub mod sort;
pub mod ss;
pub mod summary;
pub mod sweep;
pub mod tf;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use design::Design;
pub use error::{Error, ErrorKind, Result};
pub use scenario::{FaultMode, Scenario};
pub use simulate::{simulate, Outcome, Traces};
pub use tf::{parse as parse_tf, tf, Tf};
