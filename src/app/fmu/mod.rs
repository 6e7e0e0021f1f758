//! The models as Functional Mock-up Units (FMI 2.0 and 3.0, Model Exchange and
//! Co-Simulation in one unit; docs/fmu.md): what the FMU is ([`Fmu`]: its model, its
//! variables, the files its binary reads) and what an instance of it does
//! ([`Instance`]). `output::fmu` writes the .fmu; the cdylib `fmu/` is the C API over
//! [`Instance`].
//!
//! ```text
//! (model, components) ─describe─▶ Fmu { variables, resources } ─output::fmu─▶ .fmu
//! resources/ ─Fmu::load─▶ Fmu ─Instance::new─▶ set/get, derivatives, events, do_step
//! ```

mod instance;
pub mod vars;

pub use instance::{Instance, Phase};
pub use vars::{Causality, Role, STOP_RULES, Type, UNITS, Variability, Variable};

use super::Error;
use crate::model::ModelKind;
use crate::model::multibody::ComponentFile;
use crate::model::multibody::file::{SEED_TRANSPORTER, SEED_TRANSPORTER_NAME};
use crate::scenario::{DriveKind, Scenario, ValidScenario};
use std::path::Path;

/// The scenario file in the FMU's resources/ that its binary builds the model from.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// The component file in resources/ (multibody only).
pub const COMPONENTS_FILE: &str = "components.toml";

/// One FMU: the model, its variables, and the resources/ files its binary reads.
#[derive(Debug, Clone)]
pub struct Fmu {
    pub model: ModelKind,
    /// `dicycle_<model>`: the binary's file name and the FMI model identifier.
    pub identifier: String,
    pub description: String,
    pub variables: Vec<Variable>,
    /// resources/scenario.toml.
    pub scenario_text: String,
    /// resources/components.toml, for the multibody model.
    pub components_text: Option<String>,
    /// The scenario the variables' starts come from.
    pub scenario: ValidScenario,
}

/// The FMU of `model` (`linear`, `nonlinear` or `multibody`), the multibody one on
/// the component file `components` (default: the built-in seed transporter), driven by
/// `drive`: `force` (the seed's thrust F is the input) or `torque` (the total hub
/// torque τ is, its reaction on the pitching chassis). Bad input names the flag
/// (`--model`, `--components`, `--drive`).
pub fn describe(model: &str, components: Option<&Path>, drive: &str) -> Result<Fmu, Error> {
    let kind = match model {
        "linear" => ModelKind::Linear,
        "nonlinear" => ModelKind::Nonlinear,
        "multibody" => ModelKind::Multibody,
        other => {
            return Err(Error::input(format!(
                "--model: {other:?} is not one of linear, nonlinear, multibody"
            )));
        }
    };
    let components_text = match (kind, components) {
        (ModelKind::Multibody, Some(p)) => Some(crate::text::read_text(p, "--components")?),
        (ModelKind::Multibody, None) => Some(SEED_TRANSPORTER.to_string()),
        (_, Some(_)) => {
            return Err(Error::input(format!(
                "--components: only --model multibody is built from a component file (not {model})"
            )));
        }
        (_, None) => None,
    };
    if !matches!(drive, "force" | "torque") {
        return Err(Error::input(format!(
            "--drive: {drive:?} is not one of force, torque"
        )));
    }
    if let Some(text) = &components_text {
        let name = components.map_or(SEED_TRANSPORTER_NAME.into(), |p| p.display().to_string());
        // Checked here, so that a bad file is the flag's error, not the binary's.
        ComponentFile::parse(text, &name)
            .map_err(|e| Error::input(format!("--components: {e}")))?;
    }
    let mut scenario_text = format!(
        "# The scenario the FMU's binary builds its model from (dicycle export-fmu;\n\
         # docs/fmu.md). The FMU's parameters and inputs are set on top of it.\n\
         model = \"{}\"\n",
        kind.name()
    );
    if drive == "torque" {
        scenario_text += "drive.kind = \"torque\"\n";
    }
    // The exporter reads the component file where it is; the binary, from resources/.
    let mut here = scenario_text.clone();
    if let Some(p) = components {
        let path = toml::Value::String(p.display().to_string());
        here += &format!("components = {path}\n");
    }
    if components_text.is_some() {
        scenario_text += &format!("components = \"{COMPONENTS_FILE}\"\n");
    }
    let scenario = Scenario::resolve_text(&here, "--model", Path::new(""), &[])
        .map_err(|e| Error::input(format!("--components: {e}")))?;
    Fmu::new(scenario, scenario_text, components_text)
}

impl Fmu {
    /// The FMU of `scenario`, whose resources/ will hold `scenario_text` and, if any,
    /// `components_text` (the component file the scenario was built on).
    pub fn new(
        scenario: ValidScenario,
        scenario_text: String,
        components_text: Option<String>,
    ) -> Result<Fmu, Error> {
        let file = match &components_text {
            Some(t) => Some(ComponentFile::parse(t, COMPONENTS_FILE)?),
            None => None,
        };
        let model = scenario.model;
        let torque = scenario.drive.kind == DriveKind::Torque;
        let identifier = match torque {
            true => format!("dicycle_{}_torque", model.name()),
            false => format!("dicycle_{}", model.name()),
        };
        let description = match model {
            ModelKind::Linear => "dicycle: the seed's linear model, eq. (9)-(10)".to_string(),
            ModelKind::Nonlinear => "dicycle: the seed's nonlinear model, eq. (A)-(B)".into(),
            _ => {
                let name = file.as_ref().map_or("", |f| f.name.as_str());
                format!("dicycle: the multibody model of the component file {name:?}")
            }
        };
        let description = match torque {
            true => format!("{description}, driven by the hub torque"),
            false => description,
        };
        Ok(Fmu {
            model,
            identifier,
            description,
            variables: vars::variables(&scenario, file.as_ref()),
            scenario_text,
            components_text,
            scenario,
        })
    }

    /// The FMU an unpacked unit's resources/ folder `dir` holds.
    pub fn load(dir: &Path) -> Result<Fmu, Error> {
        let text = crate::text::read_text(&dir.join(SCENARIO_FILE), "resources")?;
        let path = dir.join(COMPONENTS_FILE);
        let components = match path.exists() {
            true => Some(crate::text::read_text(&path, "resources")?),
            false => None,
        };
        let scenario = Scenario::resolve_text(&text, SCENARIO_FILE, dir, &[])?;
        Fmu::new(scenario, text, components)
    }

    /// The variable with value reference `vr`.
    pub fn variable(&self, vr: u32) -> Option<&Variable> {
        self.variables.get(vr as usize)
    }
}
