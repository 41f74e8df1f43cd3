//! The default (lean) report of data/run1 in headless Chromium: the
//! directory holds exactly `metrics.json` and `report.html`, within 2 MB,
//! the page within 1 MB; the page draws its uPlot panels, a panel zoomed
//! from a script to 30–31 s shows 30–31 s (and the other time panels
//! follow), the wheel zooms, a cursor moved over one time panel moves the
//! others' to the same time (not the speed-axis panels'), a legend click
//! hides a series, reset shows the whole run, the tick labels carry no
//! round-off, the amplitude panels have y tick labels, and the page made
//! no request (no resource entry, no CSP violation). The same page with
//! uPlot's script taken out fails these checks, so they can fail.

use std::path::Path;

use super::report_html::{chromium, external_references, render, tail, unescape, TempDir};
use crate::common;

/// Runs after the page's own scripts; on `load` it drives the panels and
/// writes what it found as JSON into `<pre id="drumval-probe">`.
const PROBE: &str = r##"<script>
(function () {
  var errors = [], csp = [];
  window.addEventListener("error", function (e) {
    errors.push("error: " + (e.message || (e.target && e.target.tagName) || e.type));
  }, true);
  document.addEventListener("securitypolicyviolation", function (e) {
    csp.push(e.violatedDirective + " " + e.blockedURI);
  });
  function range(u) { return [u.scales.x.min, u.scales.x.max]; }
  function cursorAt(u) {
    var l = u.cursor.left;
    return l == null || l < 0 ? null : u.posToVal(l, "x");
  }
  // uPlot commits a new scale in a microtask: each step reads what the
  // step before did, a moment later.
  function steps(list, done) {
    var i = 0;
    (function next() {
      if (i === list.length) return done();
      try { list[i++](); } catch (e) { errors.push("probe: " + e); return done(); }
      setTimeout(next, 30);
    })();
  }
  function probe() {
    var r = { errors: errors, csp: csp };
    var d, y, box, w0;
    steps([
      function () {
        r.uplot = typeof uPlot === "function";
        d = window.drumval;
        r.panels = d ? Object.keys(d.plots).sort() : [];
        y = d.plots.trace_y;
        r.full = range(y);
        y.setScale("x", { min: 30, max: 31 });
      },
      function () {
        r.zoomed = range(y);
        r.followed = {};
        ["trace_z", "residual_alpha", "speed", "theta"].forEach(function (k) {
          r.followed[k] = range(d.plots[k]);
        });
        box = y.over.getBoundingClientRect();
        var at = { clientX: box.left + y.valToPos(30.5, "x"), clientY: box.top + 20, bubbles: true };
        y.over.dispatchEvent(new MouseEvent("mouseenter", at));
        y.over.dispatchEvent(new MouseEvent("mousemove", at));
      },
      function () {
        r.cursor = {};
        ["trace_y", "trace_z", "residual_y", "speed", "theta", "order_amplitude_y"].forEach(function (k) {
          r.cursor[k] = cursorAt(d.plots[k]);
        });
        var rows = y.root.querySelectorAll(".u-legend .u-series");
        rows[2].querySelector("th").click();
      },
      function () {
        r.hidden_after_click = !y.series[2].show;
        document.querySelector("#panel-trace_y .dv-reset").click();
      },
      function () {
        r.reset = range(y);
        w0 = r.reset[1] - r.reset[0];
        y.over.dispatchEvent(new WheelEvent("wheel", {
          deltaY: -100, clientX: box.left + box.width / 2, clientY: box.top + 20,
          bubbles: true, cancelable: true
        }));
      },
      function () {
        r.wheel_ratio = (y.scales.x.max - y.scales.x.min) / w0;
        r.ticks = {};
        r.labels = {};
        Object.keys(d.plots).forEach(function (k) {
          d.plots[k].axes.forEach(function (a, i) {
            (r.ticks[k] = r.ticks[k] || [])[i] = (a._values || []).filter(function (v) {
              return v != null && v !== "";
            });
            (r.labels[k] = r.labels[k] || [])[i] = a.label || "";
          });
        });
      }
    ], function () {
      r.resources = performance.getEntriesByType("resource").map(function (e) { return e.name; });
      var pre = document.createElement("pre");
      pre.id = "drumval-probe";
      pre.textContent = JSON.stringify(r);
      document.body.appendChild(pre);
    });
  }
  window.addEventListener("load", function () { setTimeout(probe, 50); });
})();
</script>
"##;

/// The panels the lean page of data/run1 draws.
const PANELS: [&str; 15] = [
    "order_amplitude_alpha",
    "order_amplitude_y",
    "order_amplitude_z",
    "order_phase_alpha",
    "order_phase_y",
    "order_phase_z",
    "residual_alpha",
    "residual_spectrum",
    "residual_y",
    "residual_z",
    "speed",
    "theta",
    "trace_alpha",
    "trace_y",
    "trace_z",
];

/// Open `html` with the probe in Chromium and return its findings.
fn probe(html: &str, scratch: &Path, name: &str) -> serde_json::Value {
    let body_end = html.rfind("</body>").expect("report.html has a </body>");
    let page = scratch.join(format!("{name}.html"));
    std::fs::write(
        &page,
        format!("{}{PROBE}{}", &html[..body_end], &html[body_end..]),
    )
    .unwrap();
    let r = render(&page, scratch);
    const OPEN: &str = "<pre id=\"drumval-probe\">";
    let json = r
        .dom
        .find(OPEN)
        .and_then(|i| {
            let body = &r.dom[i + OPEN.len()..];
            body.find("</pre>").map(|j| unescape(&body[..j]))
        })
        .unwrap_or_else(|| {
            panic!(
                "{name}: no probe result in the DOM ({:.1} s); DOM ends {}\nstderr: {}",
                r.elapsed.as_secs_f64(),
                tail(&r.dom, 800),
                tail(&r.stderr, 3000)
            )
        });
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{name}: {json}: {e}"))
}

fn pair(v: &serde_json::Value) -> Option<(f64, f64)> {
    Some((v[0].as_f64()?, v[1].as_f64()?))
}

/// What is wrong with the page, by the probe's findings; empty when it works.
fn problems(v: &serde_json::Value) -> Vec<String> {
    let mut bad = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            bad.push(what);
        }
    };
    for k in ["errors", "csp", "resources"] {
        let list = v[k].as_array().map_or(0, Vec::len);
        check(list == 0, format!("{k}: {}", v[k]));
    }
    check(v["uplot"] == true, "uPlot is not defined".into());
    let panels: Vec<&str> = v["panels"].as_array().map_or(Vec::new(), |a| {
        a.iter().filter_map(|p| p.as_str()).collect()
    });
    check(panels == PANELS, format!("panels {panels:?}"));
    let in_zoom = |r: Option<(f64, f64)>| {
        r.is_some_and(|(a, b)| (a - 30.0).abs() < 1e-6 && (b - 31.0).abs() < 1e-6)
    };
    check(
        in_zoom(pair(&v["zoomed"])),
        format!("zoomed x range {}", v["zoomed"]),
    );
    for k in ["trace_z", "residual_alpha", "speed", "theta"] {
        let r = &v["followed"][k];
        check(
            in_zoom(pair(r)),
            format!("{k} did not follow the zoom: {r}"),
        );
    }
    for k in ["trace_y", "trace_z", "residual_y", "speed", "theta"] {
        let c = v["cursor"][k].as_f64();
        check(
            c.is_some_and(|c| (c - 30.5).abs() < 0.01),
            format!("{k}'s cursor at {:?}, not 30.5 s", c),
        );
    }
    check(
        v["cursor"]["order_amplitude_y"].is_null(),
        format!(
            "the speed-axis cursor moved with the time axis: {}",
            v["cursor"]["order_amplitude_y"]
        ),
    );
    check(
        v["hidden_after_click"] == true,
        "a legend click did not hide the series".into(),
    );
    let full = pair(&v["full"]);
    check(
        full.is_some()
            && pair(&v["reset"]) == full
            && full.is_some_and(|(a, b)| a < 1.0 && b > 59.0),
        format!("reset gave {}, the whole run is {}", v["reset"], v["full"]),
    );
    let w = v["wheel_ratio"].as_f64();
    check(
        w.is_some_and(|w| (w - 0.75).abs() < 1e-3),
        format!("one wheel step zoomed to {w:?} of the width, not 0.75"),
    );
    let ticks = v["ticks"].as_object().cloned().unwrap_or_default();
    for (k, axes) in &ticks {
        for (i, t) in axes.as_array().into_iter().flatten().enumerate() {
            let t: Vec<&str> = t
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|s| s.as_str())
                .collect();
            check(t.len() >= 2, format!("{k} axis {i} has tick labels {t:?}"));
            let noise = t.iter().find(|s| {
                s.split_once("e-")
                    .and_then(|(_, e)| e.parse::<i32>().ok())
                    .is_some_and(|e| e >= 12)
                    || s.len() > 10
            });
            check(noise.is_none(), format!("{k} axis {i}: round-off in {t:?}"));
        }
    }
    let labels = v["labels"].as_object().cloned().unwrap_or_default();
    for (k, l) in &labels {
        let l: Vec<&str> = l
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|s| s.as_str())
            .collect();
        check(
            l.len() == 2 && l.iter().all(|s| s.contains('[')),
            format!("{k}: axes {l:?} not labelled with units"),
        );
        if k.starts_with("order_amplitude") {
            check(
                l[1].contains("0-peak"),
                format!("{k}: {l:?} states no convention"),
            );
        }
        if k.starts_with("order_") {
            check(l[0] == "tub speed [rpm]", format!("{k}: x axis {l:?}"));
        }
    }
    bad
}

#[test]
fn the_lean_report_is_small_interactive_and_offline() {
    let bin = chromium();
    let scratch = TempDir::new("interactive");
    let out = scratch.0.join("run1");
    let (code, _, err) =
        common::drumval(&["analyze", "data/run1.csv", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "drumval analyze: {err}");
    let mut files: Vec<(String, u64)> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, e.metadata().unwrap().len())
        })
        .collect();
    files.sort();
    let names: Vec<&str> = files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(names, [".drumval", "metrics.json", "report.html"]);
    let total: u64 = files.iter().map(|f| f.1).sum();
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    println!("lean report of data/run1: {files:?}, {total} bytes in all");
    assert!(
        html.len() <= 1_000_000,
        "report.html is {} bytes",
        html.len()
    );
    assert!(total <= 2_000_000, "the report is {total} bytes");
    assert!(html.contains(
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">"
    ));
    assert_eq!(
        html.matches("src=\"data:image/png;base64,").count(),
        2,
        "orbit and waterfall"
    );
    let external = external_references(&html);
    assert!(external.is_empty(), "{external:#?}");
    for part in [
        "1x amp measured, 0-peak",
        "RMS measured",
        "Validation scores",
    ] {
        assert!(html.contains(part), "{part}");
    }

    let v = probe(&html, &scratch.0, "lean");
    let bad = problems(&v);
    assert!(
        bad.is_empty(),
        "{}: the page does not work: {bad:#?}\n{v}",
        bin.display()
    );
    println!(
        "zoomed {} (followed: {}), cursors {}",
        v["zoomed"], v["followed"], v["cursor"]
    );

    // Without uPlot the same checks fail.
    let js = drumval::report::interactive::UPLOT_JS;
    assert!(html.contains(js));
    let broken = probe(&html.replacen(js, "", 1), &scratch.0, "no-uplot");
    let bad = problems(&broken);
    assert!(
        bad.iter().any(|b| b.contains("uPlot is not defined"))
            && bad.iter().any(|b| b.contains("zoomed x range")),
        "the checks pass on a page without uPlot: {bad:#?}"
    );
}
