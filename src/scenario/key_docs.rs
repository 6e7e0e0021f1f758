//! The key registry as documentation: the table of docs/scenarios.md and the terminal
//! listing of `dicycle keys`, both from [`KEYS`].

use super::keys::KEYS;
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
