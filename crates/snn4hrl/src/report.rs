//! One self-contained HTML page for the runs under a directory (`snn4hrl report DIR`) —
//! every figure (PNGs embedded as data URIs, so the page can be mailed or archived alone), the
//! settings of each variant, and a table of final numbers (mean ± std over the runs of a variant).
//!
//! A run is any directory under DIR holding `params.json` and `progress.csv`; runs are grouped
//! into variants by their preset and configuration (seed excluded).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;

use crate::config::RunParams;
use crate::error::InputError;
use crate::progress::Table;
use crate::run_dir::write_atomic;

/// A variant: preset name, settings JSON, and the last progress.csv row of each of its runs.
type Variant = (String, String, Vec<BTreeMap<String, f64>>);

/// Final-iteration columns reported per variant.
const FINAL_KEYS: [&str; 4] = ["TrueAverageReturn", "AverageReturn", "SuccessRate", "EnvSteps"];

/// Standard base64 (RFC 4648) with padding.
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Markdown (the experiments' `summary.md`: headings, lists, tables) as HTML, any raw HTML in it
/// shown as text; every table sits in a box that scrolls on its own, so a wide one never widens
/// the page.
pub fn markdown_html(markdown: &str) -> String {
    use pulldown_cmark::{Event, Options, Parser, html};
    let events = Parser::new_ext(markdown, Options::ENABLE_TABLES).map(|e| match e {
        Event::Html(t) | Event::InlineHtml(t) => Event::Text(t),
        e => e,
    });
    let mut out = String::new();
    html::push_html(&mut out, events);
    out.replace("<table>", "<div class=\"wide\"><table>").replace("</table>", "</table></div>")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Every directory under `dir` (itself included), depth first, sorted.
fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    out.push(dir.to_path_buf());
    let mut children: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.is_dir()).collect())
        .unwrap_or_default();
    children.sort();
    for c in children {
        walk(&c, out);
    }
}

/// The last row of a progress.csv (as far as its run's checkpoint) as (column → value).
fn last_row(csv: &Path) -> Option<BTreeMap<String, f64>> {
    Table::read(csv).ok()?.last()
}

/// A variant's name: its preset, and the settings (seed aside) that differ from the preset's.
fn variant_label(preset: &str, config: &crate::config::ExperimentConfig) -> String {
    let Ok(p) = crate::presets::find(preset) else { return preset.to_string() };
    let (a, b) =
        (serde_json::to_value(&p.config).unwrap_or_default(), serde_json::to_value(config).unwrap_or_default());
    let changed: Vec<String> = b
        .as_object()
        .map(|m| {
            m.iter()
                .filter(|(k, v)| k.as_str() != "seed" && a.get(k.as_str()) != Some(v))
                .map(|(k, v)| format!("{k}={v}"))
                .collect()
        })
        .unwrap_or_default();
    if changed.is_empty() { preset.to_string() } else { format!("{preset} ({})", changed.join(", ")) }
}

/// The page of the directory `dir`: every run under it (searched recursively) and every PNG
/// figure, written to `out`. Returns (variants, figures); an error when `dir` holds neither.
pub fn of_dir(dir: &Path, out: &Path) -> Result<(usize, usize)> {
    if !dir.is_dir() {
        return Err(InputError::new(format!("{} is not a directory", dir.display())).into());
    }
    let mut dirs = Vec::new();
    walk(dir, &mut dirs);
    let mut figures: Vec<(String, PathBuf)> = Vec::new();
    for d in &dirs {
        let mut pngs: Vec<PathBuf> = std::fs::read_dir(d)
            .map(|r| {
                r.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "png"))
                    .collect()
            })
            .unwrap_or_default();
        pngs.sort();
        for p in pngs {
            let label = p.strip_prefix(dir).unwrap_or(&p).display().to_string();
            figures.push((label, p));
        }
    }
    let title = format!("snn4hrl report — {}", dir.display());
    let (variants, figures) = render(&title, &dirs, &figures, None, out)?;
    if variants == 0 && figures == 0 {
        return Err(InputError::new(format!("{} holds no runs and no figures", dir.display())).into());
    }
    Ok((variants, figures))
}

/// Writes the page: final numbers of the runs among `dirs` (directories holding params.json and
/// progress.csv; others are ignored) grouped into variants, `notes` (preformatted) if given,
/// `figures` as (caption, PNG), and each variant's settings. Returns (variants, figures); writes
/// nothing when both are zero.
pub fn render(
    title: &str,
    dirs: &[PathBuf],
    figures: &[(String, PathBuf)],
    notes: Option<&str>,
    out: &Path,
) -> Result<(usize, usize)> {
    // variant key → (preset, settings JSON, runs' last rows)
    let mut variants: BTreeMap<String, Variant> = BTreeMap::new();
    for d in dirs {
        if let (Ok(params), Some(row)) = (RunParams::load(d), last_row(&d.join("progress.csv"))) {
            let mut config = params.config.clone();
            config.seed = 0;
            let settings = serde_json::to_string_pretty(&config)?;
            let key = format!("{}\n{settings}", params.preset);
            variants
                .entry(key)
                .or_insert_with(|| (variant_label(&params.preset, &config), settings, Vec::new()))
                .2
                .push(row);
        }
    }
    if variants.is_empty() && figures.is_empty() {
        return Ok((0, 0));
    }
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title><style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}th{{background:#eee}}\
         img{{max-width:100%;box-sizing:border-box;border:1px solid #ddd}}pre{{background:#f6f6f6;padding:8px;font-size:12px;white-space:pre-wrap;overflow-wrap:anywhere}}\
         .wide{{overflow-x:auto}}.summary td{{text-align:left}}.summary h1{{font-size:1.3em}}.summary h2{{font-size:1.15em}}li,p{{overflow-wrap:anywhere}}</style></head><body>\n<h1>{t}</h1>\n",
        t = escape(title)
    );
    if let Some(n) = notes {
        let _ = write!(html, "<h2>Summary</h2>\n<div class=\"summary\">\n{}</div>\n", markdown_html(n));
    }
    html.push_str(
        "<h2>Final numbers (mean ± std over runs)</h2>\n<div class=\"wide\"><table><tr><th>variant</th><th>runs</th>",
    );
    for k in FINAL_KEYS {
        let _ = write!(html, "<th>{k}</th>");
    }
    html.push_str("</tr>\n");
    for (preset, _, rows) in variants.values() {
        let _ = write!(html, "<tr><td style=\"text-align:left\">{}</td><td>{}</td>", escape(preset), rows.len());
        for k in FINAL_KEYS {
            let v: Vec<f64> = rows.iter().filter_map(|r| r.get(k).copied()).collect();
            if v.is_empty() {
                html.push_str("<td>–</td>");
                continue;
            }
            let _ = write!(html, "<td>{:.4} ± {:.4}</td>", crate::stats::mean(&v), crate::stats::std(&v));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table></div>\n<h2>Figures</h2>\n");
    for (label, path) in figures {
        let bytes = std::fs::read(path).map_err(|e| InputError::new(format!("cannot read {}: {e}", path.display())))?;
        let _ = write!(
            html,
            "<h3>{}</h3>\n<img alt=\"{0}\" src=\"data:image/png;base64,{}\">\n",
            escape(label),
            base64(&bytes)
        );
    }
    html.push_str("<h2>Settings</h2>\n");
    for (preset, settings, rows) in variants.values() {
        let _ = write!(html, "<h3>{} ({} runs)</h3>\n<pre>{}</pre>\n", escape(preset), rows.len(), escape(settings));
    }
    html.push_str("</body></html>\n");
    write_atomic(out, html.as_bytes())?;
    Ok((variants.len(), figures.len()))
}

#[cfg(test)]
mod tests {
    use super::{base64, markdown_html};

    #[test]
    fn a_summary_becomes_html_with_its_tables_in_scrolling_boxes() {
        let html = markdown_html("# Title\n\n- a <b> & c\n\n| x | y |\n|---|---|\n| 1 | **2** |\n");
        assert!(html.contains("<h1>Title</h1>"), "{html}");
        assert!(html.contains("<li>a &lt;b&gt; &amp; c</li>"), "raw HTML is escaped: {html}");
        assert!(html.contains("<div class=\"wide\"><table>") && html.contains("</table></div>"), "{html}");
        assert!(html.contains("<td><strong>2</strong></td>"), "{html}");
    }

    #[test]
    fn base64_known_answers() {
        // RFC 4648 §10 test vectors.
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
