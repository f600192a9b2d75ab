//! The `ftc` command; everything is in the library's `cli` module.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    ftc_playground::cli::main()
}

// The command line needs a process and files; under wasm there is nothing to run.
#[cfg(target_arch = "wasm32")]
fn main() {}

/// mimalloc instead of glibc's allocator: a sweep's threads allocate and free
/// each point's traces and matrices, where glibc's arenas cost 10 % of a point
/// (7 % faster sweeps, interleaved). It also keeps freed blocks for reuse:
/// glibc gave each run's 2.2 MB of traces back to the kernel at every free
/// (its mmap and trim thresholds start at 128 KiB), and every re-simulation of
/// `ftc bench` page-faulted them in again, 20-30 % of a run, until mallopt
/// raised those thresholds.
#[cfg(not(target_arch = "wasm32"))]
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;
