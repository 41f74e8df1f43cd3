//! What users run is what CI runs: the README's test command is the one
//! `.ci/run` runs, and it tests every cargo feature, so that the `fleet`
//! feature (Parquet, the merge), which the default build leaves out, is
//! tested too.

fn read(name: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The lines of `text` that run `cargo test`.
fn test_commands(text: &str) -> Vec<&str> {
    text.lines()
        .map(str::trim)
        .filter(|l| l.starts_with("cargo test"))
        .collect()
}

/// The README's Quick start section.
fn quick_start(readme: &str) -> &str {
    let start = readme
        .find("\n## Quick start")
        .expect("README.md has a Quick start");
    let rest = &readme[start + 1..];
    let end = rest[3..].find("\n## ").map_or(rest.len(), |i| i + 3);
    &rest[..end]
}

#[test]
fn the_readme_test_command_is_ci_s_and_tests_every_feature() {
    let readme = read("README.md");
    let ci = read(".ci/run");
    let (r, c) = (test_commands(quick_start(&readme)), test_commands(&ci));
    assert_eq!(r, ["cargo test --release --all-features"], "README.md");
    assert_eq!(c, r, ".ci/run");
    // And CI lints both configurations: the default build and every feature.
    for lint in [
        "cargo clippy --all-targets -- -D warnings",
        "cargo clippy --all-targets --all-features -- -D warnings",
    ] {
        assert!(
            ci.lines().any(|l| l.trim() == lint),
            ".ci/run lacks `{lint}`"
        );
    }
}
