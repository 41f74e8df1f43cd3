//! A batch's inputs: files, folders (every log inside, sorted) and globs
//! (`*`, `?` in the file name) expanded into the run list's files, each file
//! kept once.

use std::path::{Path, PathBuf};

use crate::error::{AnalysisError, Result};

/// Log file extensions a directory is searched for.
pub const LOG_EXTENSIONS: &[&str] = &["csv", "txt", "log", "xlsx", "xlsm", "xls", "ods"];

fn is_log(p: &Path) -> bool {
    let name = p
        .file_name()
        .map(|s| s.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.starts_with('.') || name.ends_with(".truth.csv") {
        return false;
    }
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| LOG_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// `*` and `?` in one path component.
fn wildcard(pat: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pat.chars().collect(), name.chars().collect());
    let (mut pi, mut ni, mut star, mut mark) = (0, 0, None, 0);
    while ni < n.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == n[ni]) {
            pi += 1;
            ni += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some(pi);
            mark = ni;
            pi += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ni = mark;
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

/// Expand files, directories (every log inside, sorted) and globs (`*`, `?`
/// in the file name). An input that matches nothing is a usage error.
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for inp in inputs {
        let s = inp.to_string_lossy();
        if inp.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(inp)
                .map_err(|e| AnalysisError::Inputs(format!("{}: {e}", inp.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && is_log(p))
                .collect();
            v.sort();
            out.extend(v);
        } else if s.contains('*') || s.contains('?') {
            let dir = inp
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let pat = inp
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
                .map_err(|e| AnalysisError::Inputs(format!("{}: {e}", dir.display())))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && wildcard(&pat, &p.file_name().unwrap_or_default().to_string_lossy())
                })
                .collect();
            v.sort();
            if v.is_empty() {
                return Err(AnalysisError::Inputs(format!("'{s}' matches no file")).into());
            }
            out.extend(v);
        } else {
            out.push(inp.clone());
        }
    }
    Ok(out)
}

/// `files` with each file kept once, at its first place, the same file
/// being the same canonical path (`run1.csv`, `./run1.csv`, a folder and a
/// file in it); and each one left out, with the one it repeats. A path that
/// cannot be resolved is kept as given (its run then fails on its own).
pub fn distinct_files(files: Vec<PathBuf>) -> (Vec<PathBuf>, Vec<(PathBuf, PathBuf)>) {
    let mut first: std::collections::HashMap<PathBuf, usize> = std::collections::HashMap::new();
    let (mut kept, mut repeats): (Vec<PathBuf>, _) = (Vec::new(), Vec::new());
    for f in files {
        let key = crate::analysis::manifest::log_key(&f);
        match first.get(&key) {
            Some(&i) => repeats.push((f, kept[i].clone())),
            None => {
                first.insert(key, kept.len());
                kept.push(f);
            }
        }
    }
    (kept, repeats)
}
