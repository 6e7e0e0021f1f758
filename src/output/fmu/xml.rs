//! modelDescription.xml, FMI 2.0 and FMI 3.0, from the FMU's variable table
//! ([`crate::app::fmu::vars`]). The token (FMI 2's `guid`, FMI 3's
//! `instantiationToken`) is left as [`TOKEN_SLOT`] and filled in by the packer.

use super::Fmi;
use crate::app::fmu::{Causality, Fmu, STOP_RULES, Type, UNITS, Variability, Variable};
use std::fmt::Write as _;

/// Where the token goes; the packer hashes the text with it in place.
pub const TOKEN_SLOT: &str = "@TOKEN@";

/// Escapes text for an attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A number as xs:double: the shortest text that reads back as the same double.
fn num(v: f64) -> String {
    format!("{v:?}")
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// Structured names (`vehicle.base_mass`, `der(x)`) where every name is one; flat
/// otherwise (a component file's body may have any name).
fn naming(fmu: &Fmu) -> &'static str {
    let ident = |s: &str| {
        let mut c = s.chars();
        c.next()
            .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
            && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
    };
    let structured = |name: &str| {
        let inner = name
            .strip_prefix("der(")
            .and_then(|n| n.strip_suffix(')'))
            .unwrap_or(name);
        inner.split('.').all(ident)
    };
    match fmu.variables.iter().all(|v| structured(&v.name)) {
        true => "structured",
        false => "flat",
    }
}

/// The state a derivative is of, as its variable.
fn state_of(fmu: &Fmu, i: usize) -> &Variable {
    fmu.variables
        .iter()
        .find(|v| v.role == crate::app::fmu::Role::State(i))
        .expect("every state has a variable")
}

fn initial_unknown(v: &Variable) -> bool {
    v.causality == Causality::Output && !v.is_exact()
        || matches!(v.role, crate::app::fmu::Role::Derivative(_))
}

fn header(fmu: &Fmu, fmi: Fmi, s: &mut String) {
    let id = escape(&fmu.identifier);
    let (version, token) = match fmi {
        Fmi::Two => ("2.0", "guid"),
        Fmi::Three => ("3.0", "instantiationToken"),
    };
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<fmiModelDescription fmiVersion=\"{version}\" modelName=\"{id}\" {token}=\"{TOKEN_SLOT}\"\n  \
         description=\"{}\" generationTool=\"dicycle {}\"\n  \
         variableNamingConvention=\"{}\"{}>",
        escape(&fmu.description),
        env!("CARGO_PKG_VERSION"),
        naming(fmu),
        match fmi {
            Fmi::Two => " numberOfEventIndicators=\"2\"",
            Fmi::Three => "",
        }
    );
    let (state, handles) = match fmi {
        Fmi::Two => (
            "canGetAndSetFMUstate",
            "canHandleVariableCommunicationStepSize",
        ),
        Fmi::Three => (
            "canGetAndSetFMUState",
            "canHandleVariableCommunicationStepSize",
        ),
    };
    let memory = match fmi {
        Fmi::Two => " canNotUseMemoryManagementFunctions=\"true\"",
        Fmi::Three => "",
    };
    let _ = writeln!(
        s,
        "  <ModelExchange modelIdentifier=\"{id}\" {state}=\"false\"{memory}/>"
    );
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{id}\" {handles}=\"true\" {state}=\"false\"{memory}/>"
    );
    let _ = writeln!(s, "  <UnitDefinitions>");
    const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    for (name, exps) in UNITS {
        let mut base = String::new();
        for (b, e) in BASE.iter().zip(exps) {
            if *e != 0 {
                let _ = write!(base, " {b}=\"{e}\"");
            }
        }
        let _ = writeln!(
            s,
            "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>",
            escape(name)
        );
    }
    let _ = writeln!(s, "  </UnitDefinitions>\n  <TypeDefinitions>");
    let items: String = STOP_RULES
        .iter()
        .map(|(n, v, d)| {
            format!(
                "      <Item name=\"{n}\" value=\"{v}\" description=\"{}\"/>\n",
                escape(d)
            )
        })
        .collect();
    match fmi {
        Fmi::Two => {
            let _ = write!(
                s,
                "    <SimpleType name=\"StopRule\">\n    <Enumeration>\n{items}    </Enumeration>\n    </SimpleType>\n"
            );
        }
        Fmi::Three => {
            let _ = write!(
                s,
                "    <EnumerationType name=\"StopRule\">\n{items}    </EnumerationType>\n"
            );
        }
    }
    let _ = writeln!(s, "  </TypeDefinitions>");
    let sc = &fmu.scenario;
    let _ = writeln!(
        s,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{}\" tolerance=\"{}\"/>",
        num(sc.stop.t_end),
        num(sc.solver.rtol)
    );
}

/// The modelDescription.xml of `fmu` for `fmi`, its token left as [`TOKEN_SLOT`].
pub fn model_description(fmu: &Fmu, fmi: Fmi) -> String {
    let mut s = String::new();
    header(fmu, fmi, &mut s);
    s += "  <ModelVariables>\n";
    match fmi {
        Fmi::Two => variables_2(fmu, &mut s),
        Fmi::Three => variables_3(fmu, &mut s),
    }
    s += "  </ModelVariables>\n  <ModelStructure>\n";
    match fmi {
        Fmi::Two => structure_2(fmu, &mut s),
        Fmi::Three => structure_3(fmu, &mut s),
    }
    s += "  </ModelStructure>\n</fmiModelDescription>\n";
    s
}

fn variables_2(fmu: &Fmu, s: &mut String) {
    for v in &fmu.variables {
        let initial = match (v.causality, v.is_exact()) {
            (Causality::Input, _) => "",
            (Causality::Parameter, _) | (_, true) => " initial=\"exact\"",
            (_, false) => " initial=\"calculated\"",
        };
        let _ = writeln!(
            s,
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\"\n      \
             causality=\"{}\" variability=\"{}\"{initial}>",
            escape(&v.name),
            v.vr,
            escape(&v.description),
            causality(v.causality),
            variability(v.variability),
        );
        let start = v.start.map(|x| match v.ty {
            Type::Real => format!(" start=\"{}\"", num(x)),
            Type::Boolean => format!(" start=\"{}\"", x != 0.0),
            Type::Enumeration => format!(" start=\"{}\"", x as i64),
        });
        let start = start.unwrap_or_default();
        let unit = v
            .unit
            .map(|u| format!(" unit=\"{}\"", escape(u)))
            .unwrap_or_default();
        let element = match (v.ty, v.role.clone()) {
            (Type::Real, crate::app::fmu::Role::Derivative(i)) => {
                let index = state_of(fmu, i).vr + 1;
                format!("<Real{unit} derivative=\"{index}\"/>")
            }
            (Type::Real, _) => format!("<Real{unit}{start}/>"),
            (Type::Boolean, _) => format!("<Boolean{start}/>"),
            (Type::Enumeration, _) => format!("<Enumeration declaredType=\"StopRule\"{start}/>"),
        };
        let _ = writeln!(s, "      {element}\n    </ScalarVariable>");
    }
}

fn structure_2(fmu: &Fmu, s: &mut String) {
    // FMI 2 indexes variables from 1 in ModelVariables order: value reference + 1.
    let list = |s: &mut String, tag: &str, pick: &dyn Fn(&Variable) -> bool| {
        let _ = writeln!(s, "    <{tag}>");
        for v in fmu.variables.iter().filter(|v| pick(v)) {
            let _ = writeln!(s, "      <Unknown index=\"{}\"/>", v.vr + 1);
        }
        let _ = writeln!(s, "    </{tag}>");
    };
    list(s, "Outputs", &|v| v.causality == Causality::Output);
    list(s, "Derivatives", &|v| {
        matches!(v.role, crate::app::fmu::Role::Derivative(_))
    });
    list(s, "InitialUnknowns", &initial_unknown);
}

/// FMI 3 numbers the variables by value reference; `time` is its own, after the table's.
fn time_vr(fmu: &Fmu) -> usize {
    fmu.variables.len()
}

fn variables_3(fmu: &Fmu, s: &mut String) {
    let _ = writeln!(
        s,
        "    <Float64 name=\"time\" valueReference=\"{}\" causality=\"independent\" variability=\"continuous\" description=\"simulation time\" unit=\"s\"/>",
        time_vr(fmu)
    );
    for v in &fmu.variables {
        let initial = match (v.causality, v.is_exact()) {
            (Causality::Input, _) => "",
            (Causality::Parameter, _) | (_, true) => " initial=\"exact\"",
            (_, false) => " initial=\"calculated\"",
        };
        let start = v.start.map(|x| match v.ty {
            Type::Real => format!(" start=\"{}\"", num(x)),
            Type::Boolean => format!(" start=\"{}\"", x != 0.0),
            Type::Enumeration => format!(" start=\"{}\"", x as i64),
        });
        let start = start.unwrap_or_default();
        let unit = v
            .unit
            .map(|u| format!(" unit=\"{}\"", escape(u)))
            .unwrap_or_default();
        let (tag, extra) = match (v.ty, v.role.clone()) {
            (Type::Real, crate::app::fmu::Role::Derivative(i)) => (
                "Float64",
                format!("{unit} derivative=\"{}\"", state_of(fmu, i).vr),
            ),
            (Type::Real, _) => ("Float64", format!("{unit}{start}")),
            (Type::Boolean, _) => ("Boolean", start),
            (Type::Enumeration, _) => ("Enumeration", format!(" declaredType=\"StopRule\"{start}")),
        };
        let _ = writeln!(
            s,
            "    <{tag} name=\"{}\" valueReference=\"{}\" description=\"{}\"\n      \
             causality=\"{}\" variability=\"{}\"{initial}{extra}/>",
            escape(&v.name),
            v.vr,
            escape(&v.description),
            causality(v.causality),
            variability(v.variability),
        );
    }
}

fn structure_3(fmu: &Fmu, s: &mut String) {
    use crate::app::fmu::Role;
    let list = |s: &mut String, tag: &str, pick: &dyn Fn(&Variable) -> bool| {
        for v in fmu.variables.iter().filter(|v| pick(v)) {
            let _ = writeln!(s, "    <{tag} valueReference=\"{}\"/>", v.vr);
        }
    };
    list(s, "Output", &|v| v.causality == Causality::Output);
    list(s, "ContinuousStateDerivative", &|v| {
        matches!(v.role, Role::Derivative(_))
    });
    list(s, "InitialUnknown", &initial_unknown);
    list(s, "EventIndicator", &|v| matches!(v.role, Role::Margin(_)));
}
