//! Link the `drumval` binary as a position-dependent executable on Linux.
//!
//! A position-independent one carries about 73,000 relative relocations
//! (most of them polars' tables), which the loader applies at every start,
//! copying about 1.6 MB of read-only data into fresh pages: 1.7 ms of a
//! 3.2 ms `drumval --version` on the build machine (docs/benchmarks.md,
//! "Process start"). Without PIE the image is not placed at a random
//! address; the libraries, the stack and the heap still are.

fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "linux" && env == "gnu" {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
