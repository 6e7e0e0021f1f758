//! The key registry as documentation: the table of docs/scenarios.md and the terminal
//! listing of `dicycle keys`, both from [`KEYS`].

use super::keys::{KEYS, Key};
use crate::units::Dim;

/// The key table of docs/scenarios.md, as markdown (`dicycle keys --markdown`).
pub fn markdown_table() -> String {
    let cell = |t: &str| t.replace('|', "\\|");
    let mut s =
        String::from("| key | default | unit | allowed | meaning |\n|---|---|---|---|---|\n");
    for k in KEYS {
        s += &format!(
            "| `{}` | {} | {} | {} | {} |\n",
            k.name,
            cell(&k.default_text()),
            k.unit_text(),
            cell(k.allowed.text),
            cell(k.doc)
        );
    }
    s
}

/// The keys for a terminal (`dicycle keys`): name, unit and default, then what is allowed.
pub fn text_table() -> String {
    let w = KEYS.iter().map(|k| k.name.len()).max().unwrap_or(0);
    let mut s = String::new();
    for k in KEYS {
        let unit = k.dim.map_or("", Dim::si_unit);
        let default = plain(&k.default_text());
        s += &format!("{:w$}  {unit:8}  default {default}\n", k.name);
        s += &format!(
            "{:w$}  {}; allowed: {}\n",
            "",
            plain(k.doc),
            plain(k.allowed.text)
        );
    }
    s
}

/// Markdown to plain text (a terminal, an FMU's descriptions): no backticks, links as
/// their text.
pub fn plain(md: &str) -> String {
    let mut out = String::with_capacity(md.len());
    let mut rest = md;
    while let Some(i) = rest.find("](")
        && let Some(k) = rest[..i].rfind('[')
        && let Some(j) = rest[i..].find(')')
    {
        out += &rest[..k];
        out += &rest[k + 1..i];
        rest = &rest[i + j + 1..];
    }
    out += rest;
    out.replace('`', "")
}

/// The values a name key takes, as the registry's `allowed` text lists them in code
/// spans (`` `"linear"` ``, `` `true` ``); none for numbers, tables and free text. A
/// name key is one whose default is such a value. tests/suite/keys.rs checks each list
/// against the names serde accepts.
pub fn choices(k: &Key) -> Option<Vec<&'static str>> {
    let name = |code: &'static str| match code {
        "true" | "false" => Some(code),
        _ => code
            .strip_prefix('"')?
            .strip_suffix('"')
            .filter(|n| !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')),
    };
    let default = k.default?;
    if k.is_number() || name(default.strip_prefix('`')?.strip_suffix('`')?).is_none() {
        return None;
    }
    // The odd pieces between backticks are code spans.
    let names: Vec<&str> = k
        .allowed
        .text
        .split('`')
        .skip(1)
        .step_by(2)
        .filter_map(name)
        .collect();
    (names.len() >= 2).then_some(names)
}
