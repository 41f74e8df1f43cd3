//! The library's layer order (lib.rs, docs/design.md): every top-level
//! module uses only the modules before it in
//! `error, processing, output, signal, ode, ingest, model, analysis, synth,
//! report`, so there is no import cycle; `signal` and `ode` use nothing but
//! `error`. Read from the sources, comments left out.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const ORDER: [&str; 10] = [
    "error",
    "processing",
    "output",
    "signal",
    "ode",
    "ingest",
    "model",
    "analysis",
    "synth",
    "report",
];

fn rust_files(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_dir() {
        for e in std::fs::read_dir(p).unwrap() {
            rust_files(&e.unwrap().path(), out);
        }
    } else if p.is_file() && p.extension().is_some_and(|e| e == "rs") {
        out.push(p.to_path_buf());
    }
}

/// The source without `//` comments (doc comments included).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level modules each top-level module's code names as `crate::m`.
fn uses() -> BTreeMap<&'static str, Vec<(String, PathBuf)>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    for m in ORDER {
        let mut files = Vec::new();
        rust_files(&src.join(m), &mut files);
        rust_files(&src.join(format!("{m}.rs")), &mut files);
        assert!(!files.is_empty(), "no source for module {m}");
        let mut used = Vec::new();
        for f in files {
            let text = code(&std::fs::read_to_string(&f).unwrap());
            for (i, _) in text.match_indices("crate::") {
                let rest = &text[i + 7..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if ORDER.contains(&name.as_str()) && name != m {
                    used.push((name, f.clone()));
                }
            }
        }
        out.insert(m, used);
    }
    out
}

#[test]
fn each_module_uses_only_the_layers_below_it() {
    let rank = |m: &str| ORDER.iter().position(|x| *x == m).unwrap();
    let mut wrong = Vec::new();
    for (m, used) in uses() {
        for (u, f) in used {
            if rank(&u) > rank(m) {
                wrong.push(format!("{m} uses {u} ({})", f.display()));
            }
        }
    }
    assert!(wrong.is_empty(), "upward uses:\n{}", wrong.join("\n"));
}

#[test]
fn signal_and_ode_use_nothing_but_error() {
    for (m, used) in uses() {
        if m == "signal" || m == "ode" {
            let other: Vec<_> = used.iter().filter(|(u, _)| u != "error").collect();
            assert!(other.is_empty(), "{m} uses {other:?}");
        }
    }
}

#[test]
fn the_binary_only_dispatches_in_main() {
    let main = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/bin/drumval/main.rs");
    let lines = std::fs::read_to_string(main).unwrap().lines().count();
    assert!(
        lines <= 60,
        "main.rs has {lines} lines; the subcommands live in their own files"
    );
}
