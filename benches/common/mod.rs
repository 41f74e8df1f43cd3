//! What the benches share: running a Python peer (SciPy, pandas, polars)
//! on the same input in the same run.

use std::process::Command;

/// Run `python3` with `args` (a peer script and its arguments); the JSON
/// the script prints, or why it could not run (python3 missing, or the
/// last line of the script's error, such as a missing package), for the
/// bench's "comparison skipped" notice.
pub fn python(args: &[&str]) -> Result<serde_json::Value, String> {
    let o = Command::new("python3")
        .args(args)
        .output()
        .map_err(|e| format!("python3 not runnable ({e})"))?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        return Err(err.lines().last().unwrap_or("").to_string());
    }
    serde_json::from_slice(&o.stdout).map_err(|e| e.to_string())
}
