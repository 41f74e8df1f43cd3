//! `report.html` as a reader sees it: headless Chromium opens a copy of the
//! full report (every static figure embedded) with a checking script
//! added, and the test reads the script's verdict from the dumped DOM
//! (`interactive_report.rs` drives the lean page's panels). The page loads with no script or resource
//! error, every figure (`.fig svg`, `.fig img`, `figure svg`, `figure img`)
//! has a non-zero box and every image decoded, nothing on the page is marked
//! as an error, and the report is self-contained (no http(s) resource).
//!
//! Chromium is required, not optional: where it is absent the test fails
//! and says how to get it (`.ci/run` installs Debian's `chromium`).
//! `DRUMVAL_CHROMIUM` names another binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common;

const CHROMIUM_TIMEOUT: Duration = Duration::from_secs(60);

/// Records errors from the moment it runs (it goes before `</head>`, so it
/// sees the body's images and scripts load or fail) and, on `load`, writes
/// its verdict as JSON into `<pre id="drumval-check">` and the title.
const CHECK_SCRIPT: &str = r##"<script>
(function () {
  var errors = [];
  window.onerror = function (msg, src, line, col) {
    errors.push("script error: " + msg + " at " + src + ":" + line + ":" + col);
  };
  window.addEventListener("unhandledrejection", function (e) {
    errors.push("unhandled rejection: " + e.reason);
  });
  window.addEventListener("error", function (e) {
    var t = e.target;
    if (t && t !== window && t.tagName) {
      errors.push("resource failed to load: <" + t.tagName.toLowerCase() + "> " +
        (t.currentSrc || t.src || t.href || t.getAttribute("href") ||
         t.getAttribute("xlink:href") || ""));
    }
  }, true);
  function describe(el, i) {
    var p = el.closest(".fig, figure");
    return "#" + i + " <" + el.tagName.toLowerCase() + ">" +
      (el.tagName.toLowerCase() === "img" ? " " + el.getAttribute("src") : "") +
      (p ? " in " + p.tagName.toLowerCase() : "");
  }
  var errorWord = /(^|[^a-z])(error|errors|err|fail|failed|failure|exception|panic|traceback)([^a-z]|$)/i;
  window.addEventListener("load", function () {
    var hidden = [];
    var figs = document.querySelectorAll(".fig svg, .fig img, figure svg, figure img");
    figs.forEach(function (f, i) {
      var r = f.getBoundingClientRect();
      var cs = getComputedStyle(f);
      var name = describe(f, i);
      if (!(r.width > 0 && r.height > 0)) {
        hidden.push(name + ": box " + r.width + "x" + r.height);
      } else if (cs.visibility !== "visible" || cs.display === "none") {
        hidden.push(name + ": visibility " + cs.visibility + ", display " + cs.display);
      } else if (f.tagName.toLowerCase() === "svg" &&
                 !f.querySelector("path, polyline, polygon, line, rect, circle, ellipse, text, image, use")) {
        hidden.push(name + ": an empty svg");
      }
    });
    document.querySelectorAll("img").forEach(function (im, i) {
      if (!(im.complete && im.naturalWidth > 0)) {
        errors.push("image not shown: <img> #" + i + " " + im.getAttribute("src"));
        if (im.closest(".fig, figure")) {
          hidden.push("<img> " + im.getAttribute("src") + ": not loaded");
        }
      }
    });
    document.querySelectorAll("[id], [class]").forEach(function (el) {
      var words = [el.getAttribute("id") || ""]
        .concat((el.getAttribute("class") || "").split(/\s+/));
      words.forEach(function (w) {
        if (w && errorWord.test(w)) {
          errors.push("element marked as an error: <" + el.tagName.toLowerCase() + "> " + w +
            ": " + (el.textContent || "").trim().slice(0, 200));
        }
      });
    });
    var verdict = { errors: errors, figures: figs.length, hidden: hidden };
    var pre = document.createElement("pre");
    pre.id = "drumval-check";
    pre.textContent = JSON.stringify(verdict);
    document.body.appendChild(pre);
    document.title = "drumval-check: " +
      (errors.length === 0 && hidden.length === 0 ? "pass" : "fail");
  });
})();
</script>
"##;

/// A scratch directory removed when the test ends, passed or failed.
pub(crate) struct TempDir(pub(crate) PathBuf);

impl TempDir {
    pub(crate) fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("drumval-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create temp dir");
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const NO_CHROMIUM: &str =
    "headless Chromium (Debian package chromium) is needed: .ci/run installs it";

/// `DRUMVAL_CHROMIUM`, else /usr/bin/chromium, else `chromium` or
/// `chromium-browser` on PATH. Absent: the test fails, it never skips.
pub(crate) fn chromium() -> PathBuf {
    if let Some(p) = std::env::var_os("DRUMVAL_CHROMIUM").filter(|p| !p.is_empty()) {
        let p = PathBuf::from(p);
        assert!(
            p.is_file(),
            "DRUMVAL_CHROMIUM={} is not a file; {NO_CHROMIUM}",
            p.display()
        );
        return p;
    }
    let debian = Path::new("/usr/bin/chromium");
    if debian.is_file() {
        return debian.to_path_buf();
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for name in ["chromium", "chromium-browser"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return p;
            }
        }
    }
    panic!("{NO_CHROMIUM} (looked for DRUMVAL_CHROMIUM, /usr/bin/chromium, chromium and chromium-browser on PATH)");
}

/// The last `n` characters of `s`, for an assertion message.
pub(crate) fn tail(s: &str, n: usize) -> &str {
    let start = s.len().saturating_sub(n);
    let start = (start..=s.len())
        .find(|&i| s.is_char_boundary(i))
        .unwrap_or(s.len());
    &s[start..]
}

pub(crate) struct Rendered {
    pub(crate) dom: String,
    pub(crate) stderr: String,
    pub(crate) elapsed: Duration,
}

/// `chromium --headless --dump-dom file://<page>`, in its own process group
/// with a fresh profile, killed (the whole group) after 60 s.
pub(crate) fn render(page: &Path, scratch: &Path) -> Rendered {
    use std::os::unix::process::CommandExt;
    let bin = chromium();
    let profile = scratch.join("profile");
    std::fs::create_dir_all(&profile).unwrap();
    let out_path = scratch.join("dom.html");
    let err_path = scratch.join("chromium.stderr");
    let t0 = Instant::now();
    let mut child = Command::new(&bin)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--virtual-time-budget=10000")
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .process_group(0)
        .spawn()
        .unwrap_or_else(|e| panic!("start {}: {e}; {NO_CHROMIUM}", bin.display()));
    let kill_group = |pid: u32| {
        // The browser and the helpers it forked, by their group id (= its pid).
        let _ = Command::new("kill")
            .args(["-s", "KILL", "--", &format!("-{pid}")])
            .stderr(Stdio::null())
            .status();
    };
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for chromium") {
            break s;
        }
        if t0.elapsed() > CHROMIUM_TIMEOUT {
            kill_group(child.id());
            let _ = child.wait();
            let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
            panic!(
                "{} did not finish within {CHROMIUM_TIMEOUT:?}; killed. stderr:\n{}",
                bin.display(),
                tail(&stderr, 4000)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let elapsed = t0.elapsed();
    // Helpers still alive after the browser exits would hold the profile.
    kill_group(child.id());
    let dom = String::from_utf8_lossy(&std::fs::read(&out_path).unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&std::fs::read(&err_path).unwrap()).into_owned();
    assert!(
        status.success(),
        "{} exited with {status}. stderr:\n{}",
        bin.display(),
        tail(&stderr, 4000)
    );
    Rendered {
        dom,
        stderr,
        elapsed,
    }
}

/// Undo the escaping of text content in serialised HTML.
pub(crate) fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&")
}

/// `html` with the text of every `/* ... */` comment inside a `<script>`
/// element blanked (byte for byte, so offsets hold): a URL in a script's
/// comment (a vendored library's banner) is never fetched.
fn without_script_comments(html: &str) -> String {
    let mut b = html.as_bytes().to_vec();
    let lower = html.to_ascii_lowercase();
    let mut from = 0;
    while let Some(open) = lower[from..].find("<script").map(|i| i + from) {
        let end = lower[open..]
            .find("</script")
            .map_or(lower.len(), |i| i + open);
        let mut at = open;
        while let Some(c) = lower[at..end].find("/*").map(|i| i + at) {
            let close = lower[c + 2..end].find("*/").map_or(end, |i| i + c + 2);
            b[c + 2..close].fill(b' ');
            at = (close + 2).min(end);
        }
        from = end.max(open + 1);
    }
    String::from_utf8_lossy(&b).into_owned()
}

/// http(s) or protocol-relative URLs that would make the page load
/// something from outside: any but an XML namespace name (`xmlns="http://
/// www.w3.org/2000/svg"` is a name, never fetched), a link (`<a href>`) and
/// text in a script's comment.
pub(crate) fn external_references(html: &str) -> Vec<String> {
    let html = &without_script_comments(html);
    let lower = html.to_ascii_lowercase();
    let mut found = Vec::new();
    for pat in [
        "http://", "https://", "=\"//", "='//", "url(//", "url(\"//", "url('//",
    ] {
        let mut from = 0;
        while let Some(i) = lower[from..].find(pat).map(|i| i + from) {
            from = i + pat.len();
            let before = &lower[..i];
            let tag_start = before.rfind('<').unwrap_or(0);
            let in_tag = !before[tag_start..].contains('>');
            let attr = before[tag_start..]
                .trim_end_matches(['"', '\'', '(', '/'])
                .trim_end()
                .strip_suffix('=')
                .map(|b| {
                    b.trim_end()
                        .rsplit(|c: char| c.is_whitespace())
                        .next()
                        .unwrap_or("")
                });
            let tag = before[tag_start..]
                .trim_start_matches('<')
                .split(|c: char| c.is_whitespace() || c == '>')
                .next()
                .unwrap_or("");
            let allowed = in_tag
                && match attr {
                    Some(a) => a.starts_with("xmlns") || (tag == "a" && a == "href"),
                    None => false,
                };
            if !allowed {
                let end = (i + 80).min(html.len());
                let end = (end..=html.len())
                    .find(|&e| html.is_char_boundary(e))
                    .unwrap();
                found.push(html[i..end].to_string());
            }
        }
    }
    found
}

#[test]
fn report_html_renders_in_chromium_with_every_figure_shown() {
    let bin = chromium();
    let scratch = TempDir::new("report-html");
    let out = scratch.0.join("out");
    let (code, _, err) = common::drumval(&[
        "analyze",
        "data/run1.csv",
        "--out",
        out.to_str().unwrap(),
        "--outputs",
        "full",
    ]);
    assert_eq!(code, 0, "drumval analyze: {err}");
    let html = std::fs::read_to_string(out.join("report.html")).expect("read report.html");

    // One file, of a size that fits five plots of a real log, from nowhere else.
    assert!(
        (50_000..20_000_000).contains(&html.len()),
        "report.html is {} bytes: expected 50 kB to 20 MB",
        html.len()
    );
    let external = external_references(&html);
    assert!(
        external.is_empty(),
        "report.html is not self-contained; it references: {external:#?}"
    );
    let fig_divs = html.matches("class=\"fig\"").count();

    let head_end = html
        .find("</head>")
        .expect("report.html has a </head> to put the check before");
    let page = scratch.0.join("report.checked.html");
    std::fs::write(
        &page,
        format!("{}{CHECK_SCRIPT}{}", &html[..head_end], &html[head_end..]),
    )
    .unwrap();

    let r = render(&page, &scratch.0);
    let ctx = || {
        format!(
            "{} ({:.1} s). chromium stderr:\n{}",
            bin.display(),
            r.elapsed.as_secs_f64(),
            tail(&r.stderr, 4000)
        )
    };
    const OPEN: &str = "<pre id=\"drumval-check\">";
    let json = r
        .dom
        .find(OPEN)
        .and_then(|i| {
            let body = &r.dom[i + OPEN.len()..];
            body.find("</pre>").map(|j| unescape(&body[..j]))
        })
        .unwrap_or_else(|| {
            panic!(
                "no verdict in the dumped DOM: the page never reached `load` or the check did not run. DOM ends: {}\n{}",
                tail(&r.dom, 1000),
                ctx()
            )
        });
    let v: serde_json::Value =
        serde_json::from_str(&json).unwrap_or_else(|e| panic!("verdict {json}: {e}\n{}", ctx()));
    let errors = v["errors"].as_array().expect("errors");
    let hidden = v["hidden"].as_array().expect("hidden");
    let figures = v["figures"].as_u64().expect("figures") as usize;

    assert!(
        errors.is_empty(),
        "errors on the page: {errors:#?}\n{}",
        ctx()
    );
    assert!(
        hidden.is_empty(),
        "figures not shown: {hidden:#?}\n{}",
        ctx()
    );
    assert!(
        figures >= fig_divs,
        "{figures} figures rendered for {fig_divs} class=\"fig\" divs: a figure did not render\n{}",
        ctx()
    );
    assert!(
        figures >= 5,
        "{figures} figures: expected at least 5\n{}",
        ctx()
    );
    assert!(
        r.dom.contains("<title>drumval-check: pass</title>"),
        "title: the check says fail\n{}",
        ctx()
    );
}
