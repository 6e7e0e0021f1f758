//! The vendored front-end libraries (web/vendor/, tools/vendor-web.sh) are the files their
//! SHA256SUMS lists, byte for byte, each package with its licence, and nothing else.

use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::path::Path;

fn vendor() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("web/vendor")
}

/// Every file under `dir`, '/'-separated and relative to it.
fn walk(dir: &Path, rel: &str, out: &mut BTreeSet<String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = format!("{rel}{}", e.file_name().to_string_lossy());
        if e.file_type().unwrap().is_dir() {
            walk(&e.path(), &format!("{name}/"), out);
        } else {
            out.insert(name);
        }
    }
}

#[test]
fn vendored_files_match_their_sha256sums() {
    let dir = vendor();
    let sums = std::fs::read_to_string(dir.join("SHA256SUMS")).unwrap();
    let mut listed = BTreeSet::new();
    for line in sums.lines() {
        let (hash, name) = line.split_once("  ").expect("sha256sum format: HASH  NAME");
        let bytes = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let got: String = Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(got, hash, "web/vendor/{name} differs from SHA256SUMS");
        listed.insert(name.to_string());
    }
    let mut present = BTreeSet::new();
    walk(&dir, "", &mut present);
    present.remove("SHA256SUMS");
    assert_eq!(
        listed, present,
        "web/vendor/ and SHA256SUMS list different files"
    );
    for lib in ["three", "uplot"] {
        assert!(
            listed.contains(&format!("{lib}/LICENSE")),
            "{lib} has no LICENSE"
        );
    }
}
