//! The `ftc` command; everything is in the library's `cli` module.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    ftc_playground::cli::main()
}

// The command line needs a process and files; under wasm there is nothing to run.
#[cfg(target_arch = "wasm32")]
fn main() {}
