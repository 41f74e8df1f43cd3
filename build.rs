//! Link the `drumval` binary as a position-dependent executable on Linux.
//!
//! A position-independent one carries tens of thousands of relative
//! relocations (most of them polars' tables), which the loader applies at
//! every start, copying their read-only data into fresh pages: a large
//! part of the time of a short command such as `drumval --version`
//! (docs/benchmarks.md, "Process start"). Without PIE the image is not
//! placed at a random address; the libraries, the stack and the heap still
//! are.

fn main() {
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    if os == "linux" && env == "gnu" {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
