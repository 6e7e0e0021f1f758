//! The .fmu file (docs/fmu.md): a zip of modelDescription.xml, the binary, resources/
//! (the scenario and component file the binary builds its model from) and a
//! documentation page.
//!
//! ```text
//! Fmu + binary ─model_description─▶ XML (token slot) ─sha256(XML, resources)─▶ token
//!             ─zip─▶ modelDescription.xml, binaries/<platform>/<id>.so, resources/, documentation/
//! ```

mod xml;

pub use xml::{TOKEN_SLOT, escape, model_description};

use crate::app::fmu::{COMPONENTS_FILE, Fmu, SCENARIO_FILE};
use sha2::{Digest, Sha256};
use std::io::Write as _;

/// The FMI version an FMU is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi {
    Two,
    Three,
}

impl Fmi {
    /// `--fmi 2|3`; anything else is bad input naming the flag.
    pub fn parse(text: &str) -> Result<Fmi, String> {
        match text.trim() {
            "2" | "2.0" => Ok(Fmi::Two),
            "3" | "3.0" => Ok(Fmi::Three),
            other => Err(format!("--fmi: {other:?} is not 2 or 3")),
        }
    }

    /// The folder under binaries/ of the Linux x86-64 binary.
    pub fn platform(self) -> &'static str {
        match self {
            Fmi::Two => "linux64",
            Fmi::Three => "x86_64-linux",
        }
    }
}

/// The files of resources/, as (name, text).
pub fn resources(fmu: &Fmu) -> Vec<(&'static str, &str)> {
    let mut out = vec![(SCENARIO_FILE, fmu.scenario_text.as_str())];
    if let Some(c) = &fmu.components_text {
        out.push((COMPONENTS_FILE, c.as_str()));
    }
    out
}

/// The token of `fmu` for `fmi`: a hash of its model description (the token's slot
/// in place) and resources, written as a GUID, so that the same content always has the
/// same token and the binary can check that it builds what the XML describes.
pub fn token(fmu: &Fmu, fmi: Fmi) -> String {
    let mut h = Sha256::new();
    h.update(model_description(fmu, fmi).as_bytes());
    for (name, text) in resources(fmu) {
        h.update(name.as_bytes());
        h.update([0]);
        h.update(text.as_bytes());
        h.update([0]);
    }
    let d = h.finalize();
    let hex: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The model description with its token.
pub fn model_description_with_token(fmu: &Fmu, fmi: Fmi) -> String {
    model_description(fmu, fmi).replace(TOKEN_SLOT, &token(fmu, fmi))
}

/// The documentation page: what the FMU is, its variables, where its sources are.
fn documentation(fmu: &Fmu, fmi: Fmi) -> String {
    let mut rows = String::new();
    for v in &fmu.variables {
        rows += &format!(
            "<tr><td><code>{}</code></td><td>{:?}</td><td>{}</td><td>{}</td></tr>\n",
            escape(&v.name),
            v.causality,
            escape(v.unit.unwrap_or("")),
            escape(&v.description)
        );
    }
    let version = match fmi {
        Fmi::Two => "2.0",
        Fmi::Three => "3.0",
    };
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title></head><body>\n\
         <h1>{id}</h1>\n<p>{desc}. FMI {version}, Model Exchange and Co-Simulation, written by \
         <code>dicycle export-fmu</code> (dicycle {pkg}).</p>\n\
         <p>Co-Simulation steps with dicycle's own integrator (the scenario's method and \
         <code>solver.rtol</code>) and stops exactly at a fall; in both interfaces the state \
         holds from the fall on and <code>fallen</code> is true.</p>\n\
         <p>Sources: the dicycle repository, <code>fmu/</code> (the FMI functions) over the \
         <code>dicycle</code> crate; the import settings are in its <code>docs/fmu.md</code>. \
         This unit carries the Linux x86-64 binary only.</p>\n\
         <table border=\"1\"><tr><th>name</th><th>causality</th><th>unit</th><th>meaning</th></tr>\n\
         {rows}</table>\n</body></html>\n",
        id = escape(&fmu.identifier),
        desc = escape(&fmu.description),
        pkg = env!("CARGO_PKG_VERSION"),
    )
}

/// The .fmu's bytes: `binary` is the compiled `fmu/` cdylib.
pub fn pack(fmu: &Fmu, fmi: Fmi, binary: &[u8]) -> Result<Vec<u8>, String> {
    use zip::write::SimpleFileOptions;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    // A fixed time stamp: the same content gives the same bytes.
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let fail = |e: zip::result::ZipError| format!("writing the FMU: {e}");
    let io = |e: std::io::Error| format!("writing the FMU: {e}");
    let binary_path = format!("binaries/{}/{}.so", fmi.platform(), fmu.identifier);
    let mut files: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            model_description_with_token(fmu, fmi).into_bytes(),
        ),
        (binary_path, binary.to_vec()),
        (
            "documentation/index.html".into(),
            documentation(fmu, fmi).into_bytes(),
        ),
    ];
    for (name, text) in resources(fmu) {
        files.push((format!("resources/{name}"), text.as_bytes().to_vec()));
    }
    for (name, bytes) in files {
        let o = match name.starts_with("binaries/") {
            true => opts.unix_permissions(0o755),
            false => opts.unix_permissions(0o644),
        };
        zip.start_file(name, o).map_err(fail)?;
        zip.write_all(&bytes).map_err(io)?;
    }
    let cursor = zip.finish().map_err(fail)?;
    Ok(cursor.into_inner())
}
