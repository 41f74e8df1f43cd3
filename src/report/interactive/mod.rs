//! The interactive part of `report.html`: uPlot 1.6.32 (MIT, vendored in
//! `src/report/vendor/uplot`, embedded whole), the panels' data as one
//! JSON spec ([`panels`], its series as base64 f32, [`data`]) and the
//! script that draws them (`app.js`). Everything is inline: with the
//! Content-Security-Policy of [`CSP`] the page can make no request at all.

pub mod data;
pub mod panels;

use std::fmt::Write;

use crate::analysis::Analysis;
use crate::error::{Error, Result};

/// uPlot's `dist/uPlot.iife.min.js`, as published on the npm registry.
pub const UPLOT_JS: &str = include_str!("../vendor/uplot/uPlot.iife.min.js");
/// uPlot's `dist/uPlot.min.css`.
pub const UPLOT_CSS: &str = include_str!("../vendor/uplot/uPlot.min.css");
/// uPlot's licence (MIT), quoted in the page beside the code.
pub const UPLOT_LICENSE: &str = include_str!("../vendor/uplot/LICENSE");
/// The script that draws the panels.
const APP_JS: &str = include_str!("app.js");

/// The page's Content-Security-Policy: nothing may be fetched; inline
/// scripts and styles and `data:` images only.
pub const CSP: &str =
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:";

const STYLE: &str = ".dv-panel{margin:10px 0}.dv-grid{display:grid;grid-template-columns:1fr 1fr;gap:0 12px}.dv-head{font-size:14px;margin:4px 0}.dv-key{margin-left:12px;font-size:12px}.dv-key i{display:inline-block;width:14px;height:10px;margin-right:4px;border:1px solid #aaa}.dv-reset{margin-left:12px;font-size:12px}.uplot .u-legend{font-size:12px}";

/// What goes in `<head>`: the CSP meta tag and the styles.
pub fn head() -> String {
    format!(
        "<meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\"><style>{UPLOT_CSS}</style><style>{STYLE}</style>"
    )
}

/// JSON that is safe inside a `<script>` element: no `<` (so no
/// `</script>`), as `\u003c` inside its strings.
fn script_safe(json: &str) -> String {
    json.replace('<', "\\u003c")
}

/// The interactive section of `a`'s page: its heading and help, the panels'
/// containers, the data and the scripts.
pub fn section(a: &Analysis) -> Result<String> {
    let spec = panels::spec(a);
    let json = serde_json::to_string(&spec).map_err(|e| Error::Internal(e.to_string()))?;
    let mut h = String::new();
    h.push_str("<h2>The run, interactive</h2><p class=\"dv-help\">Drag across a panel to zoom in time (or speed); the wheel zooms about the cursor; shift+drag, a middle-button drag or shift+wheel pans; a double-click or <i>reset</i> shows everything again. Click a legend entry to hide or show its series. The time panels share the cursor and the zoom; the order panels share the cursor. Orders are 0-peak amplitudes; series longer than 4000 points are drawn as their minimum and maximum per pixel column, so every peak is kept (<code>--outputs full</code> writes every sample).</p>");
    h.push_str("<p><button type=\"button\" id=\"drumval-reset-all\">reset all panels</button></p>");
    h.push_str("<div id=\"drumval-interactive\"><div class=\"dv-list\"></div><h3>1x order against tub speed</h3><div class=\"dv-grid\"></div></div>");
    let _ = write!(
        h,
        "<script type=\"application/json\" id=\"drumval-data\">{}</script>",
        script_safe(&json)
    );
    let _ = write!(
        h,
        "<script>/* uPlot 1.6.32 (npm package uplot), MIT licence:\n{}*/\n{UPLOT_JS}</script><script>{APP_JS}</script>",
        UPLOT_LICENSE.replace("*/", "* /")
    );
    Ok(h)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_data_cannot_close_its_script() {
        let s = super::script_safe(r#"{"title":"a </script> b"}"#);
        assert!(!s.contains("</script>") && !s.contains('<'), "{s}");
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["title"], "a </script> b");
    }

    /// The vendored script is whole and cannot end its `<script>` early.
    #[test]
    fn the_vendored_uplot_fits_in_a_script_element() {
        assert_eq!(super::UPLOT_JS.len(), 51_081);
        assert!(super::UPLOT_JS.contains("uPlot"));
        assert!(!super::UPLOT_JS.to_ascii_lowercase().contains("</script"));
        assert!(!super::APP_JS.to_ascii_lowercase().contains("</script"));
    }
}
