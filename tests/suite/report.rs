//! `dicycle report`: every number in the page's tables equals the JSON or CSV of the
//! same run (read back from disk, not recomputed), the page is offline and deterministic,
//! every figure it shows exists, and bad paths give a clear error.

use serde_json::Value;
use std::path::{Path, PathBuf};

use crate::common;
use common::dicycle;

fn tmp(name: &str) -> PathBuf {
    common::fresh_dir(&format!("report-{name}"))
}

fn run_report(dir: &Path) -> String {
    let (code, stdout, stderr) = dicycle(&["report", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("index.html"), "{stdout}");
    // Progress: one line per step, numbered.
    assert!(
        stderr.contains("[1/10]") && stderr.contains("[10/10]"),
        "{stderr}"
    );
    std::fs::read_to_string(dir.join("index.html")).unwrap()
}

/// `(data-src, shown text)` of every number: `element` is `td` for a table's number
/// cells, `span` for the numbers inside prose.
fn number_cells(html: &str, element: &str) -> Vec<(String, String)> {
    let mut cells = Vec::new();
    let tag = format!("<{element} class=\"num\" data-src=\"");
    let close = format!("</{element}>");
    let mut rest = html;
    while let Some(i) = rest.find(&tag) {
        rest = &rest[i + tag.len()..];
        let q = rest.find('"').unwrap();
        let src = rest[..q].to_string();
        let gt = rest.find('>').unwrap();
        let end = rest.find(&close).unwrap();
        cells.push((src, rest[gt + 1..end].to_string()));
        rest = &rest[end..];
    }
    cells
}

fn source_value(dir: &Path, src: &str) -> f64 {
    let (file, loc) = src.split_once('#').expect("FILE#LOCATOR");
    let path = dir.join(file);
    if file.ends_with(".json") {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        v.pointer(loc)
            .and_then(Value::as_f64)
            .unwrap_or_else(|| panic!("{src}: no number"))
    } else {
        assert!(file.ends_with(".csv"), "{src}");
        let (row, col) = loc.split_once('/').unwrap();
        let mut rdr = csv::Reader::from_path(&path).unwrap();
        let c = rdr
            .headers()
            .unwrap()
            .iter()
            .position(|h| h == col)
            .unwrap();
        let rec = rdr.records().nth(row.parse().unwrap()).unwrap().unwrap();
        rec[c].parse().unwrap()
    }
}

#[test]
fn report_tables_show_the_runs_json_and_the_page_is_deterministic() {
    let a = tmp("a");
    // Links where the report writes, to outside: replaced, never written through.
    #[cfg(unix)]
    let outside = {
        let o = tmp("outside");
        std::fs::write(o.join("victim.html"), "keep me").unwrap();
        std::os::unix::fs::symlink(o.join("victim.html"), a.join("index.html")).unwrap();
        std::os::unix::fs::symlink(&o, a.join("table4")).unwrap();
        o
    };
    let html = run_report(&a);
    #[cfg(unix)]
    {
        let entries = std::fs::read_dir(&outside).unwrap().count();
        assert_eq!(entries, 1, "nothing written into the linked folder");
        assert_eq!(
            std::fs::read_to_string(outside.join("victim.html")).unwrap(),
            "keep me"
        );
        assert!(
            std::fs::symlink_metadata(a.join("table4"))
                .unwrap()
                .is_dir()
        );
        let _ = std::fs::remove_dir_all(&outside);
    }

    // Every number cell, and every number in prose, is its source's value, rounded to
    // the digits shown.
    let cells = number_cells(&html, "td");
    assert!(cells.len() >= 60, "only {} numbers", cells.len());
    let prose = number_cells(&html, "span");
    // The Fig. 7-10 and Table 4 explanations and the β flip name their numbers.
    assert!(prose.len() >= 8, "only {} numbers in prose", prose.len());
    for want in [
        "table4/summary.json#/boundaries/1/at",
        "beta-effect/variants.csv#",
    ] {
        assert!(prose.iter().any(|(s, _)| s.starts_with(want)), "{want}");
    }
    for (src, shown) in cells.iter().chain(&prose) {
        let v = source_value(&a, src);
        let digits = shown.split_once('.').map_or(0, |(_, d)| d.len());
        assert_eq!(*shown, format!("{v:.digits$}"), "{src}");
    }
    // Every table shows numbers.
    for (k, table) in html.split("<table>").skip(1).enumerate() {
        let body = &table[..table.find("</table>").unwrap()];
        assert!(body.contains("class=\"num\""), "table {k} has no numbers");
    }
    // Spot checks against physics the tests elsewhere derive: the trim force A·g·β
    // (linear model) is Table 4's fall-direction boundary.
    let trim = 96.000124 * 9.81 * 5f64.to_radians();
    let b = source_value(&a, "table4/summary.json#/boundaries/2/at");
    assert!((b - trim).abs() < 1e-9, "{b} vs {trim}");

    // Figures exist; nothing is fetched from a network.
    let mut figures = 0;
    for part in html.split("<img src=\"").skip(1) {
        let file = &part[..part.find('"').unwrap()];
        assert!(a.join(file).is_file(), "{file} missing");
        figures += 1;
    }
    assert!(figures >= 10, "{figures} figures");
    let page = crate::common::without_vendored(&html);
    for bad in ["http://", "https://", "//cdn", "<link "] {
        assert!(!page.contains(bad), "the page references {bad}");
    }
    // Every section says its model, parameters, stop rule and command.
    let sections = html.matches("<section ").count();
    assert_eq!(sections, 10);
    assert_eq!(
        html.matches("Model, parameters, stop rule:").count(),
        sections
    );
    assert_eq!(html.matches("<strong>Reproduce</strong>").count(), sections);
    // Every player carries data: two planar rides and the spatial circle.
    assert_eq!(
        html.matches("class=\"dicycle-player\" data-run=\"run-")
            .count(),
        3
    );

    // Two runs give the same page and the same files.
    let b_dir = tmp("b");
    let again = run_report(&b_dir);
    assert_eq!(html, again, "index.html differs between runs");
    for f in [
        "table5-iteration1/variants.csv",
        "table4/summary.json",
        "optimize/summary.json",
        "fig11-simulationx-initial/trajectory.csv",
    ] {
        // The same bytes, but for the output directory's own name (summary.json gives
        // the path of the variants.csv it summarises).
        let text = |d: &Path| {
            std::fs::read_to_string(d.join(f))
                .unwrap()
                .replace(d.to_str().unwrap(), "DIR")
        };
        assert!(text(&a) == text(&b_dir), "{f} differs between runs");
    }
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b_dir);
}

#[test]
fn report_refuses_bad_output_paths() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("sub");
    for (path, says) in [
        (file.to_str().unwrap(), "exists and is not a directory"),
        (under.to_str().unwrap(), "cannot create directory"),
    ] {
        let (code, stdout, stderr) = dicycle(&["report", "--out", path]);
        assert_eq!(code, 2, "{path}: {stderr}");
        assert!(stdout.is_empty());
        assert!(stderr.contains(says) && stderr.contains(path), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_repository_scenario_and_study_is_bundled_verbatim() {
    use dicycle::bundled::{SCENARIOS, STUDIES};
    for (dir, list) in [("scenarios", SCENARIOS), ("studies", STUDIES)] {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        let mut on_disk: Vec<String> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| format!("{dir}/{}", e.unwrap().file_name().to_string_lossy()))
            .filter(|p| p.ends_with(".toml"))
            .collect();
        on_disk.sort();
        let mut bundled: Vec<String> = list.iter().map(|b| b.path.to_string()).collect();
        bundled.sort();
        assert_eq!(on_disk, bundled, "{dir}/ and bundled::{dir} differ");
        for b in list {
            let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(b.path));
            assert_eq!(text.unwrap(), b.text, "{}", b.path);
        }
    }
}
