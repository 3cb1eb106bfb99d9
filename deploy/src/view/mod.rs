//! `piper view`: one self-contained HTML page playing the episodes of a
//! `piper eval --record` file. The page is [`TEMPLATE`] (inline CSS and JS,
//! no network access) with the recording embedded as JSON in a
//! `<script type="application/json">` element.

use anyhow::{Context, Result, bail};
use clap::Parser;
use std::path::{Path, PathBuf};

/// The page: HTML, CSS and the player's JS; [`PLACEHOLDER`] marks where the
/// recording goes.
pub const TEMPLATE: &str = include_str!("template.html");

/// Replaced by the recording's JSON in [`TEMPLATE`].
pub const PLACEHOLDER: &str = "__PIPER_RECORDING_JSON__";

/// Arguments of `piper view`.
#[derive(Parser, Debug, Clone)]
pub struct Args {
    /// A recording written by `piper eval --record`.
    pub file: PathBuf,
    /// The HTML page to write (default: FILE with the extension `.html`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// JSON text made safe inside a `<script>` element: `<`, `>` and `&` (which
/// JSON only holds inside strings) become `\u003c`, `\u003e`, `\u0026`, so
/// no `</script>` or `<!--` can end or alter the element; U+2028 and U+2029
/// are escaped too.
pub fn escape_for_script(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    for c in json.chars() {
        match c {
            '<' => out.push_str("\\u003c"),
            '>' => out.push_str("\\u003e"),
            '&' => out.push_str("\\u0026"),
            '\u{2028}' => out.push_str("\\u2028"),
            '\u{2029}' => out.push_str("\\u2029"),
            c => out.push(c),
        }
    }
    out
}

/// The page for a recording's JSON text (checked to be a recording).
pub fn page(recording_json: &str, source: &str) -> Result<String> {
    let value: serde_json::Value =
        serde_json::from_str(recording_json).with_context(|| format!("{source}: not JSON"))?;
    if !value.get("episodes").is_some_and(|e| e.is_array()) {
        bail!("{source}: not a `piper eval --record` recording (no \"episodes\" array)");
    }
    let compact = serde_json::to_string(&value)?;
    Ok(TEMPLATE.replacen(PLACEHOLDER, &escape_for_script(&compact), 1))
}

/// The default page path for a recording: its path with the extension `.html`.
fn default_out(file: &Path) -> PathBuf {
    file.with_extension("html")
}

/// Runs `piper view`.
pub fn run(args: &Args) -> Result<()> {
    let text = std::fs::read_to_string(&args.file)
        .with_context(|| format!("read {}", args.file.display()))?;
    let html = page(&text, &args.file.display().to_string())?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&args.file));
    std::fs::write(&out, html).with_context(|| format!("write {}", out.display()))?;
    tracing::info!(page = %out.display(), "view: open it in a browser (no network needed)");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_has_one_placeholder_and_no_network_reference() {
        assert_eq!(TEMPLATE.matches(PLACEHOLDER).count(), 1);
        assert!(!TEMPLATE.contains("http://") && !TEMPLATE.contains("https://"));
    }

    #[test]
    fn embedded_json_cannot_close_the_script_element() {
        let json = r#"{"episodes":[],"task":"</script><!-- & \u2028"}"#;
        let html = page(json, "test").expect("page");
        let start = html.find(r#"id="recording">"#).expect("data element");
        let data = &html[start..];
        let end = data.find("</script>").expect("end of the data element");
        let embedded = &data[r#"id="recording">"#.len()..end];
        assert!(!embedded.contains('<') && !embedded.contains('>'));
        let back: serde_json::Value = serde_json::from_str(embedded).expect("JSON");
        assert_eq!(back["task"], "</script><!-- & \u{2028}");
    }

    #[test]
    fn a_file_without_episodes_is_refused() {
        let e = page(r#"{"a":1}"#, "x.json").expect_err("refused");
        assert!(format!("{e:#}").contains("x.json"), "{e:#}");
    }
}
