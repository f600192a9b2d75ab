//! The `ftc` command; everything is in the library's `cli` module.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    keep_freed_memory();
    ftc_playground::cli::main()
}

/// Each simulation allocates its traces afresh (14 columns of 20,001 samples on
/// the paper's example, 2.2 MB) and frees them when done. glibc hands blocks
/// that large back to the kernel at each free (its mmap and trim thresholds
/// start at 128 KiB), so every re-simulation (`ftc bench`) page-faulted them in
/// again: about 220 faults, 20-30 % of a run. The process keeps what it freed
/// instead, as the page's worker keeps its wasm memory.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_THRESHOLD: i32 = -3;
    // SAFETY: mallopt only sets two of glibc's allocator thresholds; it is
    // called first in main, before any other thread or allocation of ours.
    unsafe {
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
        // glibc's largest allowed mmap threshold on 64-bit targets: 32 MiB.
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
#[allow(dead_code)]
fn keep_freed_memory() {}

// The command line needs a process and files; under wasm there is nothing to run.
#[cfg(target_arch = "wasm32")]
fn main() {}
