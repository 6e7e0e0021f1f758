//! The FMU's variables, each declared once: name, value reference, type, causality,
//! unit, description and start value. The parameters come from the scenario key
//! registry (`vehicle.*` and `solver.*` of [`KEYS`]; on the multibody model every
//! `parts.<body>.<field>` the component file's bodies have), the states from the
//! planar plant's channels. `output::fmu` writes modelDescription.xml from this table
//! and the instance ([`super::Instance`]) reads and writes by it.

use crate::model::ModelKind;
use crate::model::multibody::ComponentFile;
use crate::model::multibody::file::Shape;
use crate::model::plant::PLANAR_CHANNELS;
use crate::scenario::keys::{Group, KEYS, plain};
use crate::scenario::{DriveKind, Scenario, StopRule};
use crate::units::Dim;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    Real,
    Boolean,
    /// The stop rule: 1 `theta`, 2 `handlebar` ([`STOP_RULES`]).
    Enumeration,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Discrete,
    Continuous,
}

/// What the variable holds, for the instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Role {
    /// State `i` of `[x, ẋ, θ, θ̇]`.
    State(usize),
    /// The derivative of state `i`.
    Derivative(usize),
    /// θ + β.
    Lean,
    /// The stop rule's fall margin `i` (0 forward, 1 backward): the event indicators.
    Margin(usize),
    /// The drive's command: the thrust F \[N\] or the total hub torque τ \[N·m\].
    Command,
    Beta,
    Fallen,
    StopRule,
    /// A scenario key, set as `key = value` when the model is built.
    Key(String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    /// The value reference: the variable's index in [`variables`].
    pub vr: u32,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    /// A start value the importer may change before initialisation (`initial =
    /// "exact"`); none: calculated by the model (or an input's start).
    pub start: Option<f64>,
    /// The unit, as FMI's unit definitions name it (Modelica syntax: `m/s2`).
    pub unit: Option<&'static str>,
    pub description: String,
    pub role: Role,
}

impl Variable {
    /// `initial = "exact"`: a start value the model takes as given.
    pub fn is_exact(&self) -> bool {
        self.start.is_some() && self.causality != Causality::Input
    }
}

/// The items of the `StopRule` enumeration: (name, value, description).
pub const STOP_RULES: [(&str, i32, &str); 2] = [
    (
        "theta",
        1,
        "fallen when |theta| reaches pi/2 (the seed's Simulink rule)",
    ),
    (
        "handlebar",
        2,
        "fallen when the handlebar reaches the ground, |theta + beta| = pi/2 (SimulationX)",
    ),
];

/// Every FMI unit the variables use, with its SI base-unit exponents
/// (kg, m, s, A, K, mol, cd, rad) for the unitDefinitions.
pub const UNITS: &[(&str, [i8; 8])] = &[
    ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
    ("m/s", [0, 1, -1, 0, 0, 0, 0, 0]),
    ("m/s2", [0, 1, -2, 0, 0, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 0, 0, 0, 0, 1]),
    ("rad/s2", [0, 0, -2, 0, 0, 0, 0, 1]),
    ("N", [1, 1, -2, 0, 0, 0, 0, 0]),
    ("N.m", [1, 2, -2, 0, 0, 0, 0, 0]),
    ("kg", [1, 0, 0, 0, 0, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0, 0, 0, 0, 0]),
    ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
];

/// A registry unit as FMI's unit name; none for a plain number.
pub fn unit_of(dim: Dim) -> Option<&'static str> {
    match dim {
        Dim::Angle => Some("rad"),
        Dim::AngularSpeed => Some("rad/s"),
        Dim::Length => Some("m"),
        Dim::Time => Some("s"),
        Dim::Speed => Some("m/s"),
        Dim::Acceleration => Some("m/s2"),
        Dim::Force => Some("N"),
        Dim::Mass => Some("kg"),
        Dim::Inertia => Some("kg.m2"),
        _ => None,
    }
}

/// The derivative's unit of a state unit.
fn per_second(unit: &str) -> &'static str {
    match unit {
        "m" => "m/s",
        "m/s" => "m/s2",
        "rad" => "rad/s",
        _ => "rad/s2",
    }
}

/// A variable without its value reference (given by its place in the table); its type
/// follows from its role.
fn var(
    name: String,
    role: Role,
    causality: Causality,
    start: Option<f64>,
    unit: Option<&'static str>,
    doc: &str,
) -> Variable {
    let ty = match role {
        Role::Fallen => Type::Boolean,
        Role::StopRule => Type::Enumeration,
        _ => Type::Real,
    };
    let variability = match (&role, causality) {
        (Role::Fallen, _) => Variability::Discrete,
        (_, Causality::Parameter) => Variability::Fixed,
        _ => Variability::Continuous,
    };
    Variable {
        name,
        vr: 0,
        ty,
        causality,
        variability,
        start,
        unit,
        description: doc.to_string(),
        role,
    }
}

/// The FMU's variables for `scenario` (its model, its component file), in value
/// reference order, with the scenario's values as starts.
pub fn variables(scenario: &Scenario, components: Option<&ComponentFile>) -> Vec<Variable> {
    use Causality::{Input, Local, Output, Parameter};
    let mut out = Vec::new();
    let i = &scenario.initial;
    let y0 = [i.x, i.xdot, i.theta, i.thetadot];
    for (i, c) in PLANAR_CHANNELS.iter().enumerate() {
        let doc = format!("{}; its start is the initial value", c.doc);
        let unit = unit_of_channel(c.unit);
        out.push(var(
            c.name.into(),
            Role::State(i),
            Output,
            Some(y0[i]),
            unit,
            &doc,
        ));
    }
    for (i, c) in PLANAR_CHANNELS.iter().enumerate() {
        let (name, doc) = (format!("der({})", c.name), format!("d{}/dt", c.name));
        let unit = Some(per_second(c.unit));
        out.push(var(name, Role::Derivative(i), Local, None, unit, &doc));
    }
    let lean = "theta + beta: the user's lean from vertical (the handlebar rule's angle on the analytic models)";
    out.push(var(
        "lean".into(),
        Role::Lean,
        Output,
        None,
        Some("rad"),
        lean,
    ));
    let margins = [
        (
            "forward",
            "the stop rule's lean minus pi/2: reaches 0 rising at a fall forward (event indicator 1)",
        ),
        (
            "backward",
            "the stop rule's lean plus pi/2: reaches 0 falling at a fall backward (event indicator 2)",
        ),
    ];
    for (i, (name, doc)) in margins.iter().enumerate() {
        let name = format!("fall_margin.{name}");
        out.push(var(name, Role::Margin(i), Local, None, Some("rad"), doc));
    }
    let key_doc =
        |name: &str| crate::scenario::keys::find(name).map_or(String::new(), |k| plain(k.doc));
    let beta = Some(scenario.input.beta);
    out.push(command(scenario));
    let doc = key_doc("input.beta");
    out.push(var(
        "input.beta".into(),
        Role::Beta,
        Input,
        beta,
        Some("rad"),
        &doc,
    ));
    let doc = "the rider has fallen (the stop rule's event); the state holds from then on";
    out.push(var("fallen".into(), Role::Fallen, Output, None, None, doc));
    let rule = Some(match scenario.stop.rule {
        StopRule::Theta => 1.0,
        StopRule::Handlebar => 2.0,
    });
    let doc = key_doc("stop.rule");
    out.push(var(
        "stop.rule".into(),
        Role::StopRule,
        Parameter,
        rule,
        None,
        &doc,
    ));
    let groups: &[Group] = match scenario.model {
        ModelKind::Multibody | ModelKind::Spatial => &[Group::Solver],
        _ => &[Group::Vehicle, Group::Solver],
    };
    for k in KEYS
        .iter()
        .filter(|k| groups.contains(&k.group) && k.is_number())
    {
        let (start, unit) = (k.get(scenario), k.dim.and_then(unit_of));
        let role = Role::Key(k.name.into());
        out.push(var(
            k.name.into(),
            role,
            Parameter,
            start,
            unit,
            &plain(k.doc),
        ));
    }
    for (name, value, dim) in components.map(part_fields).unwrap_or_default() {
        let doc = format!("a part of the component file: {name}");
        let role = Role::Key(name.clone());
        out.push(var(name, role, Parameter, Some(value), unit_of(dim), &doc));
    }
    for (k, v) in out.iter_mut().enumerate() {
        v.vr = k as u32;
    }
    out
}

/// The drive's command, the FMU's first input: the thrust F, or with `--drive torque`
/// the total hub torque τ.
fn command(scenario: &Scenario) -> Variable {
    let (name, start, unit, doc) = match scenario.drive.kind {
        DriveKind::Torque => (
            "input.torque",
            scenario.input.torque.as_ref().map_or(0.0, |t| t.at(0.0)),
            "N.m",
            "tau: the total hub torque of both wheels; its reaction pitches the chassis (drive.stator = chassis, docs/model.md, \"Hub torque\")",
        ),
        _ => (
            "input.force",
            scenario.input.force.at(0.0),
            "N",
            "F: the thrust on the base (seed Table 2)",
        ),
    };
    let input = Causality::Input;
    var(
        name.into(),
        Role::Command,
        input,
        Some(start),
        Some(unit),
        doc,
    )
}

fn unit_of_channel(unit: &str) -> Option<&'static str> {
    UNITS.iter().find(|(n, _)| *n == unit).map(|(n, _)| *n)
}

/// `parts.<body>.<field>` of every body of `file` that its shape has, with the file's
/// values: the multibody model's parameters.
fn part_fields(file: &ComponentFile) -> Vec<(String, f64, Dim)> {
    let mut out = Vec::new();
    for b in &file.bodies {
        let mut field = |f: &str, v: f64, d: Dim| out.push((format!("parts.{}.{f}", b.name), v, d));
        field("mass", b.mass, Dim::Mass);
        match &b.shape {
            Shape::Cylinder(c) => {
                field("radius", c.radius, Dim::Length);
                field("height", c.height, Dim::Length);
            }
            Shape::Cuboid(c) => {
                field("lx", c.lx, Dim::Length);
                field("ly", c.ly, Dim::Length);
                field("lz", c.lz, Dim::Length);
            }
            Shape::General(g) => {
                field("ixx", g.inertia[0][0], Dim::Inertia);
                field("iyy", g.inertia[1][1], Dim::Inertia);
                field("izz", g.inertia[2][2], Dim::Inertia);
            }
        }
    }
    out
}
