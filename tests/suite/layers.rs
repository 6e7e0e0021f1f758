//! The house rules (docs/decisions.md, "Rooms"): every `crate::` and `super::` path in
//! `src/`, inline ones included, resolved to the room (top-level module) it names; a
//! room may refer only to rooms below it, so no ring can form. Also the size limits:
//! no file over 500 lines (generated tables excepted), no function over 120 lines.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The rooms, lowest first. A room may name only rooms earlier in this list.
const ROOMS: &[&[&str]] = &[
    &["error"],
    &["units", "text", "files", "bundled"],
    &["vehicle", "input"],
    &["ode"],
    &["model"],
    &["drive"],
    &["control"],
    &["scenario"],
    &["sim"],
    &["study"],
    &["app"],
    &["output"],
    &["report"],
    // The web server (the `serve` feature): a front-end over app and output (and the
    // report it serves); nothing names it.
    &["serve"],
];

/// Files and functions over the limits that are still to be split (issue 12). The
/// test fails when one is fixed and still listed, so the list only shrinks.
const NOT_YET_SPLIT: &[&str] = &[];

/// Generated files, exempt from the size limit.
const GENERATED: &[&str] = &["src/ode/tableau_data.rs"];
const MAX_FILE_LINES: usize = 500;
const MAX_FN_LINES: usize = 120;

fn rank(room: &str) -> Option<usize> {
    ROOMS.iter().position(|level| level.contains(&room))
}

fn sources() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("src readable") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut out);
    out.sort();
    out
}

/// The module path of a source file: `src/model/multibody/mod.rs` → [model, multibody].
fn module_path(file: &Path) -> Vec<String> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let rel = file.strip_prefix(&src).expect("under src");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts
}

/// Source text with comments and string literals blanked (doc links are not imports).
fn code_only(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if in_str {
            match c {
                '\\' => {
                    chars.next();
                }
                '"' => in_str = false,
                '\n' => out.push('\n'),
                _ => {}
            }
            continue;
        }
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for d in chars.by_ref() {
                    if d == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            '"' => in_str = true,
            '\'' => {
                // A char literal such as '"' would open a string: skip short literals.
                let rest: String = chars.clone().take(3).collect();
                if let Some(end) = rest.find('\'') {
                    for _ in 0..=end {
                        chars.next();
                    }
                } else {
                    out.push(c);
                }
            }
            _ => out.push(c),
        }
    }
    out
}

fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The first segment of each path in `rest`, which follows `crate::` or a resolved
/// `super::`: one segment, or each item of a `{...}` group.
fn heads(rest: &str) -> Vec<String> {
    let rest = rest.trim_start();
    if let Some(group) = rest.strip_prefix('{') {
        let mut depth = 0;
        let mut items = vec![String::new()];
        for c in group.chars() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => break,
                '}' => depth -= 1,
                ',' if depth == 0 => items.push(String::new()),
                _ => {}
            }
            if depth > 0 || c != ',' {
                items.last_mut().expect("one item").push(c);
            }
        }
        items
            .iter()
            .map(|i| ident(i.trim()).to_string())
            .filter(|i| !i.is_empty() && i != "self")
            .collect()
    } else {
        vec![ident(rest).to_string()]
    }
}

/// Every room a file names, with the text that names it.
fn references(file: &Path) -> Vec<(String, String)> {
    let text = code_only(&std::fs::read_to_string(file).expect("readable"));
    let module = module_path(file);
    let mut out = Vec::new();
    for (at, _) in text.match_indices("crate::") {
        let before = text[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // `$crate::` in a macro, or part of another word
        }
        for head in heads(&text[at + "crate::".len()..]) {
            out.push((head, text[at..].lines().next().unwrap_or("").to_string()));
        }
    }
    for (at, _) in text.match_indices("super::") {
        let before = text[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue; // counted with the first `super::` of a chain
        }
        let mut rest = &text[at..];
        let mut up = 0;
        while let Some(r) = rest.strip_prefix("super::") {
            up += 1;
            rest = r;
        }
        // Inside a file's inline `mod tests`, `super` is the file's own module.
        let base = module.len().saturating_sub(up);
        let line = text[at..].lines().next().unwrap_or("").to_string();
        if base > 0 {
            out.push((module[0].clone(), line));
        } else {
            for head in heads(rest) {
                out.push((head, line.clone()));
            }
        }
    }
    out
}

#[test]
fn rooms_refer_only_downwards() {
    let mut bad = BTreeSet::new();
    for file in sources() {
        let module = module_path(&file);
        let Some(room) = module.first() else {
            continue; // lib.rs only declares the rooms
        };
        if room == "main" {
            continue; // the binary is the top: it may call every room
        }
        let own = rank(room).unwrap_or_else(|| panic!("room `{room}` missing from ROOMS"));
        for (head, line) in references(&file) {
            let Some(theirs) = rank(&head) else {
                continue; // an item of lib.rs such as `crate::VERSION`
            };
            if head != *room && theirs >= own {
                bad.insert(format!(
                    "{} ({room}) names {head}: {}",
                    file.strip_prefix(env!("CARGO_MANIFEST_DIR"))
                        .unwrap_or(&file)
                        .display(),
                    line.trim()
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "upward or sideways references:\n{}",
        bad.into_iter().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn the_checker_sees_inline_and_grouped_paths() {
    let text = "use crate::{sim::Setup, model::X};\nfn f() { crate::output::fmt_num(1.0); }\n\
                // crate::report in a comment\nlet s = \"crate::app\";";
    let code = code_only(text);
    let found: Vec<String> = code
        .match_indices("crate::")
        .flat_map(|(at, _)| heads(&code[at + 7..]))
        .collect();
    assert_eq!(found, ["sim", "model", "output"]);
}

/// `fn` items longer than the limit, found by brace matching on code without comments.
fn long_functions(file: &Path, rel: &Path) -> Vec<(String, String)> {
    let text = code_only(&std::fs::read_to_string(file).expect("readable"));
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let is_fn = t.starts_with("fn ")
            || t.contains(" fn ") && !t.contains("Fn(") && !t.trim_end().ends_with(';');
        if !is_fn || t.trim_end().ends_with(';') {
            continue;
        }
        let mut depth = 0i32;
        let mut opened = false;
        for (j, l) in lines.iter().enumerate().skip(i) {
            for c in l.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if opened && depth <= 0 {
                if j - i + 1 > MAX_FN_LINES {
                    out.push((
                        format!("{}:fn", rel.display()),
                        format!(
                            "{}:{}: a function of {} lines",
                            rel.display(),
                            i + 1,
                            j - i + 1
                        ),
                    ));
                }
                break;
            }
            if !opened && l.trim_end().ends_with(';') {
                break; // a declaration in a trait
            }
        }
    }
    out
}

#[test]
fn files_and_functions_stay_small() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found: Vec<(String, String)> = Vec::new();
    for file in sources() {
        let rel = file.strip_prefix(root).expect("in repo");
        if GENERATED.iter().any(|g| rel == Path::new(g)) {
            continue;
        }
        let n = std::fs::read_to_string(&file)
            .expect("readable")
            .lines()
            .count();
        if n > MAX_FILE_LINES {
            let key = rel.display().to_string();
            found.push((key.clone(), format!("{key} has {n} lines")));
        }
        found.extend(long_functions(&file, rel));
    }
    let new: Vec<&str> = found
        .iter()
        .filter(|(k, _)| !NOT_YET_SPLIT.contains(&k.as_str()))
        .map(|(_, m)| m.as_str())
        .collect();
    assert!(new.is_empty(), "too long:\n{}", new.join("\n"));
    let fixed: Vec<&&str> = NOT_YET_SPLIT
        .iter()
        .filter(|k| !found.iter().any(|(f, _)| f == *k))
        .collect();
    assert!(
        fixed.is_empty(),
        "now within the limits, remove from NOT_YET_SPLIT: {fixed:?}"
    );
}
