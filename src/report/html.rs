//! index.html: the sections as one offline page. Figures are the SVGs beside it, the
//! players are embedded with their data, and nothing is fetched from a network.

use super::{Cell, Section};
use crate::output::animate::{PLAYER_CSS, escape, viewer_scripts};
use std::fmt::Write as _;

/// The widest the page's content gets, in CSS pixels (body max-width, content box).
pub const CONTENT_PX: u32 = 1100;

/// The width a figure of natural width `svg_width` is shown at on a screen wide enough for
/// the page: figures sit one per row at their natural size, shrunk only to fit the content.
pub fn figure_display_width(svg_width: u32) -> u32 {
    svg_width.min(CONTENT_PX)
}

const STYLE: &str = "
body { font-family: sans-serif; color: #2e3440; margin: 0 auto; max-width: 1100px; padding: 1em 2em 4em; line-height: 1.4; }
h1 { margin-bottom: 0.2em; }
h2 { border-bottom: 2px solid #d8dee9; padding-bottom: 0.2em; margin-top: 2.2em; }
nav ol { columns: 2; }
.setup { background: #eceff4; padding: 0.5em 0.8em; border-radius: 4px; }
pre { background: #2e3440; color: #eceff4; padding: 0.6em 0.8em; border-radius: 4px; overflow-x: auto; }
.wide { overflow-x: auto; }
@media (max-width: 600px) { body { padding: 0.5em 0.8em 3em; } nav ol { columns: 1; } }
table { border-collapse: collapse; margin: 0.8em 0 1.2em; font-size: 0.92em; }
caption { text-align: left; font-weight: bold; padding-bottom: 0.3em; }
th, td { border: 1px solid #d8dee9; padding: 0.25em 0.5em; vertical-align: top; }
th { background: #e5e9f0; }
td.num { text-align: right; font-family: monospace; white-space: nowrap; }
td.seed, span.seed { background: #fdf6e3; }
span.num { font-family: monospace; white-space: nowrap; }
.figs { display: flex; flex-direction: column; gap: 1.2em; }
figure { margin: 0; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid #e5e9f0; }
figcaption { font-size: 0.9em; color: #4c566a; }
.lab-link { display: none; }
.served .lab-link { display: block; }
";

/// The lab page (`dicycle serve`, one folder up from the served report) that opens a
/// section's run: its first `--scenario FILE` in Simulate, or its study in Studies.
fn lab_link(commands: &[String]) -> Option<String> {
    for c in commands {
        let words: Vec<&str> = c.split_whitespace().collect();
        if let Some(i) = words.iter().position(|w| *w == "--scenario") {
            return words
                .get(i + 1)
                .map(|f| format!("../#simulate?scenario={f}"));
        }
        if let Some(i) = words.iter().position(|w| *w == "sweep" || *w == "optimize") {
            return words.get(i + 1).map(|f| format!("../#studies?study={f}"));
        }
    }
    None
}

fn cell_html(c: &Cell) -> String {
    match c {
        Cell::Text(t) => format!("<td>{}</td>", escape(t)),
        Cell::Seed(t) => format!("<td class=\"seed\">{}</td>", escape(t)),
        Cell::Num { text, src } => format!(
            "<td class=\"num\" data-src=\"{}\">{}</td>",
            escape(src),
            escape(text)
        ),
        Cell::Words(parts) => format!("<td>{}</td>", words_html(parts)),
    }
}

/// The inside of a `Words` cell: numbers as `<span class="num" data-src=…>`.
fn words_html(parts: &[Cell]) -> String {
    parts
        .iter()
        .map(|p| match p {
            Cell::Num { text, src } => format!(
                "<span class=\"num\" data-src=\"{}\">{}</span>",
                escape(src),
                escape(text)
            ),
            Cell::Seed(t) => format!("<span class=\"seed\">{}</span>", escape(t)),
            Cell::Text(t) => escape(t),
            Cell::Words(inner) => words_html(inner),
        })
        .collect()
}

pub fn page(sections: &[Section]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>dicycle report: the Human Transporter study reproduced</title>\n<style>{STYLE}\n{PLAYER_CSS}</style>\n</head>\n<body>\n"
    );
    let _ = write!(
        s,
        "<h1>The Human Transporter study, reproduced</h1>\n<p>dicycle {} ran every scenario and study bundled with it (<code>scenarios/</code>, <code>studies/</code>), as the files pin them, and put its numbers beside the seed report's (MTE 351, <em>Human Transporter Project</em>). Each section says which model, parameters and stop rule produced it and the command that reproduces it; every number in a table is read from the JSON or CSV file beside this page (hover a number: its <code>data-src</code> names the file). Seed cells are shaded. Units are SI; angles are in radians. Regenerate the whole page with <code>dicycle report --out report</code>.</p>\n",
        crate::VERSION
    );
    s.push_str("<nav><ol>\n");
    for sec in sections {
        let _ = writeln!(
            s,
            "<li><a href=\"#{}\">{}</a></li>",
            escape(&sec.id),
            escape(&sec.title)
        );
    }
    s.push_str("</ol></nav>\n");
    for sec in sections {
        let _ = writeln!(
            s,
            "<section id=\"{}\">\n<h2>{}</h2>\n<p>{}</p>",
            escape(&sec.id),
            escape(&sec.title),
            escape(&sec.intro)
        );
        let _ = writeln!(
            s,
            "<p class=\"setup\"><strong>Model, parameters, stop rule:</strong> {}</p>",
            escape(&sec.setup)
        );
        s.push_str("<p><strong>Reproduce</strong> (from the repository root):</p>\n<pre><code>");
        for c in &sec.commands {
            let _ = writeln!(s, "{}", escape(c));
        }
        s.push_str("</code></pre>\n");
        if let Some(link) = lab_link(&sec.commands) {
            let _ = writeln!(
                s,
                "<p class=\"lab-link\"><a href=\"{}\" target=\"_top\">Open this in the lab</a></p>",
                escape(&link)
            );
        }
        for t in &sec.tables {
            let _ = writeln!(
                s,
                "<div class=\"wide\"><table>\n<caption>{}</caption>",
                escape(&t.caption)
            );
            s.push_str("<thead><tr>");
            for h in &t.head {
                let _ = write!(s, "<th>{}</th>", escape(h));
            }
            s.push_str("</tr></thead>\n<tbody>\n");
            for row in &t.rows {
                s.push_str("<tr>");
                for c in row {
                    s.push_str(&cell_html(c));
                }
                s.push_str("</tr>\n");
            }
            s.push_str("</tbody>\n</table></div>\n");
        }
        for n in &sec.notes {
            let _ = writeln!(s, "<p>{}</p>", escape(n));
        }
        s.push_str("<div class=\"figs\">\n");
        for f in &sec.figures {
            let _ = writeln!(
                s,
                "<figure><img src=\"{0}\" alt=\"{1}\"><figcaption>{1} (<a href=\"{0}\">{0}</a>)</figcaption></figure>",
                escape(&f.file),
                escape(&f.caption)
            );
        }
        s.push_str("</div>\n");
        if let Some(p) = &sec.player {
            s.push_str(p);
        }
        s.push_str("</section>\n");
    }
    // Served by `dicycle serve`, the sections link into the lab; from file:// they do not.
    s.push_str("<script>if (location.protocol.startsWith(\"http\")) document.documentElement.classList.add(\"served\");</script>\n");
    s += &viewer_scripts();
    s.push_str("</body>\n</html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_shown_one_per_row_at_natural_size() {
        // figure_display_width holds only while the page's CSS says the same.
        assert!(STYLE.contains(&format!("max-width: {CONTENT_PX}px")));
        assert!(STYLE.contains(".figs { display: flex; flex-direction: column;"));
        assert!(STYLE.contains("figure img { display: block; max-width: 100%; height: auto;"));
        assert_eq!(figure_display_width(900), 900);
        assert_eq!(figure_display_width(2000), CONTENT_PX);
    }
}
