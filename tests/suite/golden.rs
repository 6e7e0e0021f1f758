//! Golden outputs: every bundled scenario and study, and every command and sub-command, run
//! through the `dicycle` binary and compared with `tests/golden/<case>/`. Their only job is to
//! show that a refactor changed no output; physics is tested against independent references
//! elsewhere. Numbers match to 1e-9 relative (floor 1e-12), everything else exactly.
//! Regenerate only with `bash tools/bless-golden.sh` (docs/testing.md).

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

const REPO: &str = env!("CARGO_MANIFEST_DIR");
/// |golden − got| ≤ REL·max(|golden|, |got|) + ABS, for every number in every text output.
const REL: f64 = 1e-9;
const ABS: f64 = 1e-12;
/// A text file over this size that equals one stored earlier is stored as a pointer to it.
const SHARE_BYTES: usize = 4096;
const SAME: &str = ".golden-same";
const DIGEST: &str = ".golden-digest";
/// Elapsed times, the only non-deterministic text: a number between these two literals in
/// stdout or stderr is replaced by `<elapsed>`.
const ELAPSED: &[(&str, &str)] = &[
    ("index.html in ", " s"), // report: "report written to DIR/index.html in 14.8 s"
    ("done in ", " s"),       // report, per section on stderr
    (" failed (", " s)"),     // sweep: "141 variants, 141 feasible, 0 failed (0.079 s)"
];

/// One case: commands run in order in one output folder `$OUT`, each split on spaces.
struct Case {
    name: String,
    steps: Vec<String>,
}

/// The bundled `.toml` stems of `dir`, sorted.
fn stems(dir: &str) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(Path::new(REPO).join(dir))
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".toml").map(str::to_owned)
        })
        .collect();
    v.sort();
    v
}

/// Every case: one per bundled scenario and study (so a new file is a new case), then
/// `tests/golden/cases.txt`, which ends with the report: its large files then point to the
/// other cases' copies.
fn cases() -> Vec<Case> {
    let case = |name: String, steps: Vec<String>| Case { name, steps };
    let (scenarios, studies) = (stems("scenarios"), stems("studies"));
    let mut all = Vec::new();
    for s in &studies {
        let cmd = format!("optimize studies/{s}.toml --format json");
        all.push(case(format!("optimize-{s}"), vec![cmd]));
    }
    for s in &scenarios {
        let cmd = format!("simulate --scenario scenarios/{s}.toml --out $OUT --plot --format json");
        all.push(case(format!("simulate-{s}"), vec![cmd]));
    }
    let each = |fmt: &str| -> Vec<String> {
        let run = |s: &String| format!("simulate --scenario scenarios/{s}.toml{fmt}");
        scenarios.iter().map(run).collect()
    };
    all.push(case("simulate-all-table".into(), each("")));
    all.push(case("simulate-all-csv".into(), each(" --format csv")));
    for s in &studies {
        let cmd = format!("sweep studies/{s}.toml --out $OUT --plot --format json");
        all.push(case(format!("sweep-{s}"), vec![cmd]));
    }
    let tables = studies.iter().map(|s| format!("sweep studies/{s}.toml"));
    all.push(case("sweep-all-table".into(), tables.collect()));
    let listed = fs::read_to_string(Path::new(REPO).join("tests/golden/cases.txt")).unwrap();
    let command = |l: &&str| !l.is_empty() && !l.starts_with('#');
    for line in listed.lines().filter(command) {
        if let Some(name) = line.strip_prefix("== ") {
            all.push(case(name.to_string(), Vec::new()));
        } else {
            let last = all.last_mut().expect("cases.txt starts with a case");
            last.steps.push(line.to_string());
        }
    }
    all
}

/// The order cases start in: the slow ones first, so that the parallel run ends sooner.
fn schedule(cases: &[Case]) -> Vec<usize> {
    let slow = |c: &Case| c.name == "report" || c.name.starts_with("optimize-");
    let mut order: Vec<usize> = (0..cases.len()).collect();
    order.sort_by_key(|&i| !slow(&cases[i]));
    order
}

/// Runs a case in `out`; returns its transcript (commands, exit statuses, stdout, stderr).
fn run_case(case: &Case, out: &Path) -> String {
    fs::create_dir_all(out).unwrap();
    let mut log = String::new();
    for step in &case.steps {
        let args: Vec<String> = step
            .split(' ')
            .map(|a| a.replace("$OUT", out.to_str().unwrap()))
            .collect();
        let o = Command::new(env!("CARGO_BIN_EXE_dicycle"))
            .args(&args)
            .current_dir(REPO)
            .output()
            .expect("dicycle runs");
        let status = o.status.code().map_or("killed".into(), |c| c.to_string());
        log += &format!("$ dicycle {step}\nexit {status}\n--- stdout\n");
        log += &String::from_utf8_lossy(&o.stdout);
        log += "--- stderr\n";
        log += &String::from_utf8_lossy(&o.stderr);
    }
    mask_elapsed(&normalise(&log, out))
}

/// Paths relative to the output folder and the repository: `$OUT/…`, `$REPO/…`.
fn normalise(text: &str, out: &Path) -> String {
    text.replace(out.to_str().unwrap(), "$OUT")
        .replace(REPO, "$REPO")
}

fn mask_elapsed(text: &str) -> String {
    let mut lines = Vec::new();
    for line in text.split_inclusive('\n') {
        let mut line = line.to_string();
        for (before, after) in ELAPSED {
            let Some(i) = line.find(before) else { continue };
            let start = i + before.len();
            let rest = &line[start..];
            let n = rest
                .find(|c: char| !(c.is_ascii_digit() || c == '.'))
                .unwrap_or(rest.len());
            if n > 0 && rest[n..].starts_with(after) {
                line.replace_range(start..start + n, "<elapsed>");
            }
        }
        lines.push(line);
    }
    lines.concat()
}

/// One output file as it is compared: normalised text, or a digest for a binary file.
#[derive(PartialEq)]
enum Content {
    Text(String),
    Binary(String),
}

/// A case's files by name: "run.txt" and "out/<path>".
type Files = BTreeMap<String, Content>;

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn is_binary(bytes: &[u8]) -> bool {
    bytes.contains(&0) || std::str::from_utf8(bytes).is_err()
}

/// Size, PNG dimensions and sha256: binary outputs (the PNGs) are compared byte for byte
/// through this digest, as they are deterministic and too large to store.
fn digest(bytes: &[u8]) -> String {
    let mut d = format!("binary file, compared by digest: {} bytes", bytes.len());
    if bytes.len() >= 24 && bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
        d += &format!(", PNG {} x {}", be(16), be(20));
    }
    format!("{d}\nsha256 {}\n", sha256_hex(bytes))
}

/// The chunk checksums `X.csv.sha256` ("ROWS BYTES SHA256" per flushed chunk: rows and bytes
/// so far, the hash of the chunk's bytes) are checked against the CSV beside them; bytes and
/// hash are then masked, as they follow every digit of the CSV, itself compared to tolerance.
fn check_chunks(sums: &str, csv: &[u8]) -> String {
    let mut from = 0;
    let mut lines = String::new();
    for line in sums.lines() {
        let f: Vec<&str> = line.split(' ').collect();
        let end = f.get(1).and_then(|b| b.parse::<usize>().ok());
        let ok = match (f.len(), end) {
            (3, Some(end)) if from <= end && end <= csv.len() => {
                let hash = sha256_hex(&csv[from..end]);
                from = end;
                hash == f[2]
            }
            _ => false,
        };
        let note = if ok {
            "<bytes and sha256 match the CSV>"
        } else {
            "<does not match the CSV>"
        };
        lines += &format!("{} {note}\n", f[0]);
    }
    lines
}

/// Every file under `dir`, by path relative to it ('/'-separated), sorted.
fn files(dir: &Path) -> BTreeMap<String, PathBuf> {
    let mut found = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy();
                found.insert(rel.replace('\\', "/"), p);
            }
        }
    }
    found
}

/// The files a case wrote, as compared: "out/<path>" → content.
fn produced(out: &Path) -> Files {
    let mut map = BTreeMap::new();
    for (rel, path) in files(out) {
        let bytes = fs::read(&path).unwrap();
        let content = if is_binary(&bytes) {
            Content::Binary(digest(&bytes))
        } else {
            let text = String::from_utf8(bytes).unwrap();
            let text = match rel.strip_suffix(".sha256") {
                Some(csv) if rel.ends_with(".csv.sha256") => {
                    check_chunks(&text, &fs::read(out.join(csv)).unwrap_or_default())
                }
                _ if rel.ends_with(".html") => vendored_masked(&text),
                _ => text,
            };
            Content::Text(normalise(&text, out))
        };
        map.insert(format!("out/{rel}"), content);
    }
    map
}

/// The vendored modules a page carries (three.js, `<script type="text/plain"
/// data-module="vendor/…">`) as their sha256: web/vendor/SHA256SUMS and
/// tests/suite/vendor.rs pin their bytes, and 2 MB of them need not sit in every golden page.
fn vendored_masked(html: &str) -> String {
    const OPEN: &str = "<script type=\"text/plain\" data-module=\"vendor/";
    let mut out = String::with_capacity(html.len());
    let mut rest = html;
    while let Some(i) = rest.find(OPEN) {
        let Some(body) = rest[i..].find('>').map(|j| i + j + 1) else {
            break;
        };
        let Some(end) = rest[body..].find("</script>").map(|j| body + j) else {
            break;
        };
        out += &rest[..body];
        out += &format!(
            "<vendored, sha256 {}>",
            sha256_hex(&rest.as_bytes()[body..end])
        );
        rest = &rest[end..];
    }
    out + rest
}

/// A token: a number (with its value) or any other run of text, at byte `at`.
struct Tok<'a> {
    text: &'a str,
    num: Option<f64>,
    start: usize,
}

/// Numbers are `[+-]?digits[.digits][e[+-]digits]` not glued to a word (`dop853`, `fig07`
/// and hex colours stay text); words, spaces and punctuation are text, compared exactly.
fn tokens(s: &str) -> Vec<Tok<'_>> {
    let b = s.as_bytes();
    let digit = |i: usize| i < b.len() && b[i].is_ascii_digit();
    let word = |i: usize| i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_');
    let digits = |mut i: usize| {
        while digit(i) {
            i += 1;
        }
        i
    };
    let (mut out, mut i) = (Vec::new(), 0);
    while i < b.len() {
        let start = i;
        let signed = (b[i] == b'-' || b[i] == b'+') && digit(i + 1);
        if !(i > 0 && word(i - 1)) && (digit(i) || signed) {
            i = digits(i + 1);
            if i < b.len() && b[i] == b'.' && digit(i + 1) {
                i = digits(i + 1);
            }
            let sign = usize::from(i + 1 < b.len() && (b[i + 1] == b'-' || b[i + 1] == b'+'));
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') && digit(i + 1 + sign) {
                i = digits(i + 1 + sign);
            }
        } else if word(i) {
            while word(i) {
                i += 1;
            }
        } else {
            i += s[i..].chars().next().unwrap().len_utf8();
        }
        let text = &s[start..i];
        let num = if word(start) && !digit(start) {
            None
        } else {
            text.parse().ok()
        };
        out.push(Tok { text, num, start });
    }
    out
}

/// "line N: …text around byte `at`…", for a message (lines of the page can be long).
fn place(s: &str, at: usize) -> (usize, String) {
    let line = s[..at].matches('\n').count() + 1;
    let from = s[..at].rfind('\n').map_or(0, |i| i + 1);
    let from = from.max(at.saturating_sub(60));
    let to = s[at..].find('\n').map_or(s.len(), |i| at + i).min(at + 60);
    let fit = |mut i: usize| {
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    (line, s[fit(from)..fit(to)].to_string())
}

/// The first difference between golden and got, beyond the tolerance, or None.
fn compare(golden: &str, got: &str) -> Option<String> {
    if golden == got {
        return None;
    }
    let (g, o) = (tokens(golden), tokens(got));
    for k in 0..g.len().max(o.len()) {
        let (a, b) = match (g.get(k), o.get(k)) {
            (Some(a), Some(b)) => (a, b),
            (Some(a), None) => {
                return Some(format!("line {}: got ends here", place(golden, a.start).0));
            }
            (_, b) => return Some(format!("line {}: golden ends here", place(got, b?.start).0)),
        };
        // The same text is the same (`#2e3440` reads as an infinite number).
        let same = a.text == b.text
            || match (a.num, b.num) {
                (Some(x), Some(y)) => (x - y).abs() <= REL * x.abs().max(y.abs()) + ABS,
                _ => false,
            };
        if !same {
            let ((line, gl), (got_line, ol)) = (place(golden, a.start), place(got, b.start));
            let (x, y) = (a.text.escape_debug(), b.text.escape_debug());
            let context = format!("\n    golden: {gl}\n    got:    {ol}");
            return Some(format!(
                "line {line}: golden `{x}`, got `{y}` (got's line {got_line}){context}"
            ));
        }
    }
    None
}

/// A case's stored files: "run.txt" and "out/<path>" → content (pointers followed).
fn stored(golden: &Path, case: &str) -> Files {
    let mut map = BTreeMap::new();
    for (rel, path) in files(&golden.join(case)) {
        let text = fs::read_to_string(&path).unwrap();
        if let Some(name) = rel.strip_suffix(SAME) {
            let target = fs::read_to_string(golden.join(text.trim())).unwrap();
            map.insert(name.to_string(), Content::Text(target));
        } else if let Some(name) = rel.strip_suffix(DIGEST) {
            map.insert(name.to_string(), Content::Binary(text));
        } else {
            map.insert(rel, Content::Text(text));
        }
    }
    map
}

/// Every difference between a case's run and its golden files, one message each.
fn differences(case: &str, want: &Files, got: &Files) -> Vec<String> {
    let mut msgs = Vec::new();
    for (name, w) in want {
        let diff = match (w, got.get(name)) {
            (_, None) => Some("not written by this run".to_string()),
            (Content::Text(a), Some(Content::Text(b))) => compare(a, b),
            (Content::Binary(a), Some(Content::Binary(b))) if a == b => None,
            (Content::Binary(a), Some(Content::Binary(b))) => {
                let (a, b) = (a.trim().replace('\n', "; "), b.trim().replace('\n', "; "));
                Some(format!("bytes differ: golden `{a}`, got `{b}`"))
            }
            _ => Some("one is text, the other binary".to_string()),
        };
        msgs.extend(diff.map(|d| format!("case `{case}`, file `{name}`, {d}")));
    }
    for name in got.keys().filter(|n| !want.contains_key(*n)) {
        msgs.push(format!(
            "case `{case}`, file `{name}`: written by this run, not in the golden files"
        ));
    }
    msgs
}

/// Runs every case, a few at a time, under `root/<case>`: transcript and files per case.
fn run_all(cases: &[Case], root: &Path) -> Vec<Files> {
    let _ = fs::remove_dir_all(root);
    let (next, order) = (AtomicUsize::new(0), schedule(cases));
    let jobs = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    let work = || {
        let mut done = Vec::new();
        while let Some(&i) = order.get(next.fetch_add(1, Ordering::SeqCst)) {
            let out = root.join(&cases[i].name);
            let log = run_case(&cases[i], &out);
            let mut files = produced(&out);
            files.insert("run.txt".into(), Content::Text(log));
            done.push((i, files));
        }
        done
    };
    let mut done: Vec<(usize, Files)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..jobs).map(|_| s.spawn(work)).collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, files)| files).collect()
}

/// Writes the golden files afresh; text over SHARE_BYTES already stored becomes a pointer.
fn bless(golden: &Path, cases: &[Case], runs: &[Files]) {
    for dir in fs::read_dir(golden).unwrap().map(|e| e.unwrap().path()) {
        if dir.is_dir() {
            fs::remove_dir_all(dir).unwrap();
        }
    }
    let mut seen: HashMap<&str, String> = HashMap::new();
    for (case, files) in cases.iter().zip(runs) {
        for (name, content) in files {
            let path = golden.join(&case.name).join(name);
            fs::create_dir_all(path.parent().unwrap()).unwrap();
            let here = format!("{}/{name}", case.name);
            match content {
                Content::Binary(d) => fs::write(format!("{}{DIGEST}", path.display()), d),
                Content::Text(t) if t.len() > SHARE_BYTES && seen.contains_key(t.as_str()) => {
                    fs::write(
                        format!("{}{SAME}", path.display()),
                        format!("{}\n", seen[t.as_str()]),
                    )
                }
                Content::Text(t) => {
                    seen.insert(t, here);
                    fs::write(&path, t)
                }
            }
            .unwrap();
        }
    }
}

/// Blesses only what two runs agree on byte for byte: the golden files are deterministic.
fn bless_twice(golden: &Path, cases: &[Case], runs: &[Files], root: &Path) {
    let again = run_all(cases, &root.join("b"));
    let mut msgs = Vec::new();
    for ((case, a), b) in cases.iter().zip(runs).zip(&again) {
        let differ = a.iter().filter(|(name, x)| b.get(*name) != Some(x));
        msgs.extend(differ.map(|(name, _)| format!("case `{}`, file `{name}`", case.name)));
    }
    assert!(
        msgs.is_empty(),
        "two runs differ, nothing blessed:\n{}",
        msgs.join("\n")
    );
    bless(golden, cases, runs);
}

#[test]
fn golden_outputs() {
    if cfg!(debug_assertions) {
        // The debug binary is about 30 times slower (over 5 minutes here) and writes the
        // same bytes; the golden files are checked by `cargo test --release`.
        eprintln!("golden_outputs: runs in release only (cargo test --release --test golden)");
        return;
    }
    let cases = cases();
    let golden = Path::new(REPO).join("tests/golden");
    let root = std::env::temp_dir().join(format!("dicycle-golden-{}", std::process::id()));
    let runs = run_all(&cases, &root.join("a"));
    if std::env::var_os("DICYCLE_BLESS").is_some() {
        bless_twice(&golden, &cases, &runs, &root);
        let _ = fs::remove_dir_all(&root);
        return;
    }
    let mut msgs = Vec::new();
    for (case, got) in cases.iter().zip(&runs) {
        let name = &case.name;
        match golden.join(name).is_dir() {
            true => msgs.extend(differences(name, &stored(&golden, name), got)),
            false => msgs.push(format!(
                "case `{name}`: no golden files (new? docs/testing.md)"
            )),
        }
    }
    for dir in fs::read_dir(&golden).unwrap().map(|e| e.unwrap().path()) {
        let name = dir.file_name().unwrap().to_str().unwrap();
        if dir.is_dir() && !cases.iter().any(|c| c.name == name) {
            msgs.push(format!("tests/golden/{name}: no such case any more"));
        }
    }
    let (n, kept) = (msgs.len(), root.display());
    assert!(
        msgs.is_empty(),
        "{n} golden differences (outputs in {kept}; docs/testing.md):\n{}",
        msgs.join("\n")
    );
    let _ = fs::remove_dir_all(&root);
}
