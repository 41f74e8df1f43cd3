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

/// A Python peer that serves one timed run per request (such as
/// tools/peer_csv.py), so that drumval and the peer take turns in one loop
/// and a slow spell of the machine falls on both alike. (Not every bench
/// has such a peer.)
#[allow(dead_code)]
pub struct Peer {
    child: std::process::Child,
    input: std::process::ChildStdin,
    output: std::io::Lines<std::io::BufReader<std::process::ChildStdout>>,
    /// The peer's error output, read to its end on a thread of its own so
    /// that a peer with much to say never blocks on a full pipe.
    errors: Option<std::thread::JoinHandle<String>>,
}

#[allow(dead_code)]
impl Peer {
    /// Start `python3` with `args`; the peer and the JSON line it greets
    /// with, or why it could not start.
    pub fn start(args: &[&str]) -> Result<(Self, serde_json::Value), String> {
        use std::io::BufRead;
        use std::process::Stdio;
        let mut child = Command::new("python3")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("python3 not runnable ({e})"))?;
        let input = child.stdin.take().ok_or("no stdin")?;
        let stdout = child.stdout.take().ok_or("no stdout")?;
        let mut stderr = child.stderr.take().ok_or("no stderr")?;
        let errors = std::thread::spawn(move || {
            let mut err = String::new();
            let _ = std::io::Read::read_to_string(&mut stderr, &mut err);
            err
        });
        let mut peer = Self {
            child,
            input,
            output: std::io::BufReader::new(stdout).lines(),
            errors: Some(errors),
        };
        let hello = peer.reply()?;
        Ok((peer, hello))
    }

    /// Send `request` and wait for its answer's `s` field, in seconds.
    pub fn time(&mut self, request: &str) -> Result<f64, String> {
        use std::io::Write;
        writeln!(self.input, "{request}").map_err(|e| e.to_string())?;
        let v = self.reply()?;
        v["s"]
            .as_f64()
            .ok_or_else(|| format!("{request}: {}", v["error"]))
    }

    fn reply(&mut self) -> Result<serde_json::Value, String> {
        match self.output.next() {
            Some(Ok(line)) => serde_json::from_str(&line).map_err(|e| e.to_string()),
            _ => Err(self.failure()),
        }
    }

    /// The last line of the peer's error output, once it has been ended
    /// (it may still be running where its answer could not be read).
    fn failure(&mut self) -> String {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let err = self
            .errors
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        err.lines().last().unwrap_or("the peer ended").to_string()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
