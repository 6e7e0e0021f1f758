//! `dicycle export-fmu`: the FMU's binary found and the unit packed (docs/fmu.md).

use super::args::ExportFmuArgs;
use super::commands::wrote;
use dicycle::app::{self, Error};
use dicycle::output;
use std::path::Path;

/// The FMU's binary: `--binary`, or the cdylib that `cargo build --release -p
/// dicycle-fmu` puts next to this executable.
fn fmu_binary(given: Option<&Path>) -> Result<Vec<u8>, Error> {
    const NAME: &str = "libdicycle_fmu.so";
    const BUILD: &str = "cargo build --release -p dicycle-fmu";
    let (path, flag) = match given {
        Some(p) => (p.to_path_buf(), true),
        None => {
            let exe = std::env::current_exe()
                .map_err(|e| Error::failure(format!("export-fmu: this executable: {e}")))?;
            (exe.with_file_name(NAME), false)
        }
    };
    match std::fs::read(&path) {
        Ok(b) if b.starts_with(b"\x7fELF") => Ok(b),
        Ok(_) => Err(Error::input(format!(
            "--binary {}: not a shared library (ELF); build it with `{BUILD}`",
            path.display()
        ))),
        Err(e) if flag => Err(Error::input(format!("--binary {}: {e}", path.display()))),
        Err(_) => Err(Error::failure(format!(
            "export-fmu: the FMU's binary {} is missing; build it with `{BUILD}` (it lands \
             beside target/release/dicycle), or give --binary FILE.so",
            path.display()
        ))),
    }
}

pub fn export_fmu(a: ExportFmuArgs) -> Result<String, Error> {
    let fmi = output::fmu::Fmi::parse(&a.fmi).map_err(Error::input)?;
    let fmu = app::fmu::describe(&a.model, a.components.as_deref(), &a.drive)?;
    output::check_out_file("out", &a.out).map_err(Error::input)?;
    let binary = fmu_binary(a.binary.as_deref())?;
    let bytes = output::fmu::pack(&fmu, fmi, &binary).map_err(Error::failure)?;
    output::files::write_file(&a.out, &bytes).map_err(Error::failure)?;
    wrote(&a.out);
    Ok(String::new())
}
