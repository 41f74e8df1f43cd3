//! `drumval merge`: the parts of a sharded batch joined into the summary,
//! the claim and the index the whole batch would have had.

use std::collections::HashMap;
use std::path::{Component, Path};
use std::process::ExitCode;

use drumval::analysis::{claim, merge};

use crate::args::MergeArgs;

/// `to` relative to the directory `from` (both made absolute), with `/`.
fn relative(from: &Path, to: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (from, to) = (abs(from), abs(to));
    let f: Vec<Component> = from.components().collect();
    let t: Vec<Component> = to.components().collect();
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut parts: Vec<String> = vec!["..".to_string(); f.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    }
}

/// Read the parts, check that they make one batch, and write the merged
/// `summary.csv`, `summary.parquet`, `claim.json`, `index.html` (each run
/// linked to its report in its part) and `batch.json` into `--out`.
pub fn run(args: MergeArgs) -> anyhow::Result<ExitCode> {
    let parts = args
        .parts
        .iter()
        .map(|d| merge::read_part(d))
        .collect::<Result<Vec<_>, _>>()?;
    let dirs: Vec<&std::path::Path> = parts.iter().map(|p| p.dir.as_path()).collect();
    drumval::output::check_not_same(&args.out, &dirs)?;
    let (whole, summary) = merge::merge(&parts)?;
    let claim = claim::claim(&summary)?;
    std::fs::create_dir_all(&args.out).map_err(|e| drumval::error::Error::output(&args.out, e))?;
    let mut base: HashMap<usize, String> = HashMap::new();
    for p in &parts {
        let rel = relative(&args.out, &p.dir);
        for r in p.summary.rows().map_err(anyhow::Error::msg)? {
            base.insert(r.index, rel.clone());
        }
    }
    let link =
        move |r: &drumval::analysis::batch::RunRow| match base.get(&r.index).map(String::as_str) {
            None | Some(".") => r.run.clone(),
            Some(b) => format!("{b}/{}", r.run),
        };
    drumval::report::batch::write_outputs(&args.out, &summary, &claim, &whole, &link)?;
    let rows = summary.rows().map_err(anyhow::Error::msg)?;
    println!(
        "merged {} parts of batch {}",
        parts.len(),
        whole.fingerprint
    );
    crate::batch::finish(&rows, &claim)
}
