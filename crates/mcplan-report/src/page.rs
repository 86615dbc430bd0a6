//! The page: an HTML template with the report's data (JSON), three.js (its unmodified release
//! files, base64) and the page's own script and style, all inline.
//!
//! Loading three.js from one file on disk: `three.module.js` imports `./three.core.js`, and a
//! module loaded from a `data:` or `blob:` URL cannot resolve a relative specifier (Chromium
//! refuses it before consulting an import map: "Invalid relative url or base scheme isn't
//! hierarchical"). So a classic script decodes the embedded files, makes a `blob:` URL of
//! `three.core.js`, points the one specifier `./three.core.js` of `three.module.js` at it in
//! memory, makes `blob:` URLs of that and of the addon, and inserts the import map that names
//! them `three` and `three/addons/controls/OrbitControls.js` before any module runs.

use crate::data::report_data;
use crate::encode::base64;
use crate::{ReportError, ReportInputs, ReportSettings};

/// The three.js release files embedded in every report (`assets/three/`), by the element id
/// the page reads them from.
pub const THREE_FILES: [(&str, &[u8]); 3] = [
    ("three-core", include_bytes!("../../../assets/three/three.core.js")),
    ("three-module", include_bytes!("../../../assets/three/three.module.js")),
    (
        "three-orbit-controls",
        include_bytes!("../../../assets/three/OrbitControls.js"),
    ),
];

const TEMPLATE: &str = include_str!("page/report.html");
const STYLE: &str = include_str!("page/report.css");
const LOADER: &str = include_str!("page/loader.js");
const SCRIPT: &str = include_str!("page/report.js");

/// Escapes text for an HTML text node.
fn html_text(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The report page.
pub fn render(inputs: &ReportInputs, settings: &ReportSettings) -> Result<String, ReportError> {
    let data = report_data(inputs, settings)?;
    // `</` cannot appear inside a <script> element; `<\/` is the same JSON string.
    let json = serde_json::to_string(&data)
        .map_err(|e| ReportError::Mismatch(format!("cannot serialise the report: {e}")))?
        .replace("</", "<\\/");
    let mut libraries = String::new();
    for (id, bytes) in THREE_FILES {
        libraries += &format!(
            "<script type=\"application/octet-stream\" id=\"{id}\">{}</script>\n",
            base64(bytes)
        );
    }
    let title = html_text(inputs.title);
    Ok(fill(
        TEMPLATE,
        &[
            ("TITLE", &title),
            ("STYLE", STYLE),
            ("LIBRARIES", &libraries),
            ("LOADER", LOADER),
            ("DATA", &json),
            ("SCRIPT", SCRIPT),
        ],
    ))
}

/// The template with each `{{KEY}}` replaced by its value, in one pass (a value is never
/// searched for keys).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len() + values.iter().map(|(_, v)| v.len()).sum::<usize>());
    let mut rest = template;
    while let Some(open) = rest.find("{{") {
        out += &rest[..open];
        let after = &rest[open + 2..];
        match after.find("}}").map(|close| (&after[..close], close)) {
            Some((key, close)) if values.iter().any(|(k, _)| *k == key) => {
                out += values.iter().find(|(k, _)| *k == key).map_or("", |(_, v)| v);
                rest = &after[close + 2..];
            }
            _ => {
                out += "{{";
                rest = after;
            }
        }
    }
    out += rest;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_replaces_known_keys_once_and_leaves_the_rest() {
        let page = fill("a{{X}}b{{Y}}c{{Z}}", &[("X", "{{Y}}"), ("Y", "1")]);
        assert_eq!(page, "a{{Y}}b1c{{Z}}");
    }

    #[test]
    fn the_embedded_three_files_are_the_release_files() {
        // The loader rewrites this one specifier in memory; if a release stops using it, the
        // page must be told (the loader throws), and this test says so first.
        let module = std::str::from_utf8(THREE_FILES[1].1).unwrap();
        assert!(module.contains("from './three.core.js'"));
        assert!(
            std::str::from_utf8(THREE_FILES[0].1)
                .unwrap()
                .contains("const REVISION = '187'")
        );
        assert!(std::str::from_utf8(THREE_FILES[2].1).unwrap().contains("from 'three'"));
    }
}
