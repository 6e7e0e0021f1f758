//! The FMU (docs/fmu.md): an instance against the run it wraps, its rules for setting
//! variables, the model description from the key registry, `dicycle export-fmu`'s
//! flags. FMPy checks the packed units from outside (tests/fmu/).

use crate::common::{dicycle, fresh_dir};
use dicycle::app::fmu::{self, Instance, Role, Type};
use dicycle::app::{self, ScenarioSpec};
use dicycle::model::Plant;
use dicycle::model::nonlinear::Nonlinear;
use dicycle::ode::State;
use dicycle::output::fmu::{Fmi, model_description_with_token, token};
use dicycle::sim::EndReason;
use std::f64::consts::FRAC_PI_2;

fn vr(inst: &Instance, name: &str) -> u32 {
    let v = inst.fmu.variables.iter().find(|v| v.name == name);
    v.unwrap_or_else(|| panic!("no variable {name}")).vr
}

fn set(inst: &mut Instance, name: &str, value: f64) {
    let v = vr(inst, name);
    let ty = inst.fmu.variables[v as usize].ty;
    inst.set(v, ty, value).unwrap();
}

/// The default vehicle's setup at β = 0.01 (the S1 runs').
fn setup_at_beta_001() -> dicycle::sim::Setup {
    let spec = ScenarioSpec::new().set("input.beta", "0.01");
    spec.resolve().unwrap().setup().unwrap()
}

/// The README's S1 run: θ0 = 0.24, β = 0.01, F = 294.4 N, rule `handlebar`.
fn s1_instance() -> Instance {
    let f = fmu::describe("nonlinear", None, "force").unwrap();
    let mut inst = Instance::new(f, std::env::temp_dir());
    set(&mut inst, "theta", 0.24);
    set(&mut inst, "input.beta", 0.01);
    set(&mut inst, "input.force", 294.4);
    set(&mut inst, "stop.rule", 2.0);
    inst.initialize().unwrap();
    inst
}

#[test]
fn fmu_co_simulation_steps_are_the_run_and_stop_exactly_at_the_fall() {
    let spec = ScenarioSpec::new()
        .set("input.force", "294.4")
        .set("input.beta", "0.01")
        .set("initial.theta", "0.24")
        .set("stop.rule", "handlebar");
    let sim = app::simulate(app::Simulate::new(spec.resolve().unwrap()).sampled(true)).unwrap();
    let samples = sim.samples.unwrap();
    let mut inst = s1_instance();
    let mut worst: f64 = 0.0;
    // Steps of output.dt: each sample but the fall's (the run's last) is a step's end.
    for pair in samples.windows(2).take(samples.len() - 2) {
        inst.do_step(pair[0].t, pair[1].t - pair[0].t).unwrap();
        let y = inst.states();
        for (a, b) in y.iter().zip(pair[1].y.iter()) {
            worst = worst.max((a - b).abs());
        }
        assert!(inst.fallen().is_none(), "fell early at {}", pair[1].t);
    }
    // Both solve at rtol 1e-9 (DOP853); the co-simulation restarts every 0.01 s.
    assert!(worst < 1e-7, "largest state difference {worst:e}");
    let t = inst.time();
    inst.do_step(t, 0.01).unwrap();
    assert_eq!(inst.fallen(), Some(EndReason::FellBackward));
    let end = sim.run.end;
    let y = inst.states();
    assert!((y[0] - end.x).abs() < 1e-7 && (y[2] - end.theta).abs() < 1e-9);
    // The handlebar reached the ground: θ + β = −π/2 at the held state.
    assert!((y[2] + 0.01 + FRAC_PI_2).abs() < 1e-12);
    // The state holds after the fall.
    inst.do_step(t + 0.01, 0.5).unwrap();
    assert_eq!(inst.states(), y);
    let fallen = vr(&inst, "fallen");
    assert_eq!(inst.get(fallen, Type::Boolean).unwrap(), 1.0);
}

#[test]
fn fmu_model_exchange_gives_the_models_rates_and_fall_margins() {
    let mut inst = s1_instance();
    let y = [0.3, -0.5, 0.2, 0.7];
    inst.set_states(&y).unwrap();
    let d = inst.derivatives().unwrap();
    let setup = setup_at_beta_001();
    let want = Nonlinear::new(&setup.planar).rates_thrust(&State::<4>::from(y), 294.4);
    assert_eq!(d.to_vec(), want.as_slice().to_vec());
    let der = vr(&inst, "der(thetadot)");
    assert_eq!(inst.get(der, Type::Real).unwrap(), want[3]);
    let lean = 0.2 + 0.01;
    assert_eq!(
        inst.event_indicators().unwrap(),
        [lean - FRAC_PI_2, lean + FRAC_PI_2]
    );
    assert!(!inst.event_update().unwrap(), "no fall at θ = 0.2");
    // Past the handlebar's fall forward: the event turns fallen on, the state holds.
    inst.set_states(&[1.0, 2.0, FRAC_PI_2, 3.0]).unwrap();
    assert!(inst.event_update().unwrap());
    assert_eq!(inst.fallen(), Some(EndReason::FellForward));
    assert_eq!(inst.derivatives().unwrap(), [0.0; 4]);
    inst.set_states(&[5.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(inst.states()[0], 1.0);
    // A changed β rebuilds the model: the lean output and margins follow it.
    set(&mut inst, "input.beta", 0.05);
    let lean = vr(&inst, "lean");
    assert_eq!(inst.get(lean, Type::Real).unwrap(), FRAC_PI_2 + 0.05);
}

#[test]
fn fmu_refuses_bad_values_and_late_parameters() {
    let f = fmu::describe("nonlinear", None, "force").unwrap();
    let mut inst = Instance::new(f, std::env::temp_dir());
    let mass = vr(&inst, "vehicle.user_mass");
    assert!(
        inst.set(mass, Type::Real, f64::NAN)
            .unwrap_err()
            .contains("finite")
    );
    assert!(
        inst.set(mass, Type::Boolean, 1.0)
            .unwrap_err()
            .contains("not a Boolean")
    );
    assert!(
        inst.set(9999, Type::Real, 1.0)
            .unwrap_err()
            .contains("9999")
    );
    let rule = vr(&inst, "stop.rule");
    assert!(inst.set(rule, Type::Enumeration, 3.0).is_err());
    let der = vr(&inst, "der(x)");
    assert!(
        inst.set(der, Type::Real, 1.0)
            .unwrap_err()
            .contains("calculated")
    );
    // Validated as a scenario: the key is named.
    inst.set(mass, Type::Real, -1.0).unwrap();
    let e = inst.initialize().unwrap_err().to_string();
    assert!(e.contains("vehicle.user_mass"), "{e}");
    inst.set(mass, Type::Real, 80.0).unwrap();
    set(&mut inst, "theta", 2.0);
    let e = inst.initialize().unwrap_err().to_string();
    assert!(e.contains("initial.theta"), "{e}");
    set(&mut inst, "theta", 0.1);
    inst.initialize().unwrap();
    let e = inst.set(mass, Type::Real, 70.0).unwrap_err();
    assert!(e.contains("before initialisation ends"), "{e}");
    assert!(inst.do_step(0.5, 0.01).unwrap_err().contains("t = 0"));
    assert!(inst.do_step(0.0, -1.0).is_err());
    // Inputs may change any time.
    set(&mut inst, "input.force", 10.0);
}

#[test]
fn fmu_variables_come_from_the_key_registry() {
    use dicycle::scenario::keys::{Group, KEYS};
    let f = fmu::describe("linear", None, "force").unwrap();
    let xml = model_description_with_token(&f, Fmi::Two);
    for k in KEYS.iter().filter(|k| k.group == Group::Vehicle) {
        assert!(xml.contains(&format!("name=\"{}\"", k.name)), "{}", k.name);
    }
    assert!(xml.contains("<Unit name=\"kg.m2\"><BaseUnit kg=\"1\" m=\"2\"/></Unit>"));
    assert!(xml.contains(&format!("guid=\"{}\"", token(&f, Fmi::Two))));
    // The same content, the same token; another FMI version, another.
    let again = fmu::describe("linear", None, "force").unwrap();
    assert_eq!(token(&f, Fmi::Two), token(&again, Fmi::Two));
    assert_ne!(token(&f, Fmi::Two), token(&f, Fmi::Three));
    let mb = fmu::describe("multibody", None, "force").unwrap();
    let names: Vec<&str> = mb.variables.iter().map(|v| v.name.as_str()).collect();
    assert!(names.contains(&"parts.wheel1.mass") && names.contains(&"parts.body1.izz"));
    assert!(
        !names.iter().any(|n| n.starts_with("vehicle.")),
        "{names:?}"
    );
    let file = "models/analytic-equivalent.toml";
    let other = fmu::describe("multibody", Some(std::path::Path::new(file)), "force").unwrap();
    assert_ne!(token(&mb, Fmi::Two), token(&other, Fmi::Two));
    // Every variable's value reference is its place.
    assert!(
        mb.variables
            .iter()
            .enumerate()
            .all(|(i, v)| v.vr as usize == i)
    );
    assert!(mb.variables.iter().any(|v| v.role == Role::Fallen));
}

#[test]
fn fmu_multibody_instance_reads_its_resources() {
    let dir = fresh_dir("fmu-resources");
    let f = fmu::describe("multibody", None, "force").unwrap();
    for (name, text) in dicycle::output::fmu::resources(&f) {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let loaded = fmu::Fmu::load(&dir).unwrap();
    assert_eq!(token(&loaded, Fmi::Two), token(&f, Fmi::Two));
    let mut inst = Instance::new(loaded, dir.clone());
    set(&mut inst, "theta", 0.1);
    set(&mut inst, "parts.wheel1.mass", 20.0);
    inst.initialize().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    assert!(
        inst.states()[2] > 0.1,
        "leans further forward: {:?}",
        inst.states()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_fmu_names_the_flag_of_bad_input() {
    let dir = fresh_dir("fmu-cli");
    let out = dir.join("m.fmu");
    let out = out.to_str().unwrap();
    let fake = dir.join("fake.so");
    std::fs::write(&fake, b"\x7fELF not really").unwrap();
    let fake = fake.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--model", "spatial"], "--model"),
        (
            &["--model", "multibody", "--components", "nope.toml"],
            "--components",
        ),
        (
            &[
                "--model",
                "linear",
                "--components",
                "models/seed-transporter.toml",
            ],
            "--components",
        ),
        (&["--model", "linear", "--fmi", "4"], "--fmi"),
        (&["--model", "linear", "--drive", "motor"], "--drive"),
        (&["--model", "linear", "--binary", "missing.so"], "--binary"),
        (&["--model", "linear", "--binary", "Cargo.toml"], "--binary"),
    ];
    for (args, flag) in cases {
        let mut all = vec!["export-fmu", "--out", out];
        all.extend_from_slice(args);
        let (code, _, err) = dicycle(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?}: {err}");
    }
    let args = [
        "export-fmu",
        "--model",
        "multibody",
        "--out",
        out,
        "--binary",
        fake,
    ];
    let (code, _, err) = dicycle(&args);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(out).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&bytes)).unwrap();
    let mut names: Vec<String> = zip.file_names().map(|n| n.unwrap().to_string()).collect();
    names.sort();
    let want = [
        "binaries/linux64/dicycle_multibody.so",
        "documentation/index.html",
        "modelDescription.xml",
        "resources/components.toml",
        "resources/scenario.toml",
    ];
    assert_eq!(names, want);
    let so = zip
        .by_name("binaries/linux64/dicycle_multibody.so")
        .unwrap();
    assert_eq!(so.size(), 15);
    drop(so);
    // The same content, the same bytes.
    dicycle(&args);
    assert_eq!(std::fs::read(out).unwrap(), bytes);
    let _ = std::fs::remove_dir_all(&dir);
}

/// An FMU driven by the hub torque (`export-fmu --drive torque`) on `model`, at the
/// start θ0, β, τ with the handlebar rule.
fn torque_instance(model: &str, theta0: f64, beta: f64, torque: f64) -> Instance {
    let f = fmu::describe(model, None, "torque").unwrap();
    let names: Vec<&str> = f.variables.iter().map(|v| v.name.as_str()).collect();
    assert!(names.contains(&"input.torque") && !names.contains(&"input.force"));
    let command = f.variables.iter().find(|v| v.role == Role::Command);
    assert_eq!(command.unwrap().unit, Some("N.m"));
    // The unit's resources/ folder, as the binary reads it.
    let dir = fresh_dir(&format!("fmu-torque-{model}"));
    for (name, text) in dicycle::output::fmu::resources(&f) {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let mut inst = Instance::new(fmu::Fmu::load(&dir).unwrap(), dir);
    set(&mut inst, "theta", theta0);
    set(&mut inst, "input.beta", beta);
    set(&mut inst, "input.torque", torque);
    set(&mut inst, "stop.rule", 2.0);
    inst.initialize().unwrap();
    inst
}

#[test]
fn fmu_torque_input_does_the_hub_torques_work_and_steps_as_the_run() {
    // Model Exchange: along ẏ the energy changes at the torque's power, τ·(ẋ/r − θ̇)
    // with the reaction on the pitching chassis (docs/model.md, "Hub torque").
    let (tau, beta) = (40.0, 0.01);
    let mut inst = torque_instance("nonlinear", 0.24, beta, tau);
    let y = [0.3, 1.5, 0.2, -0.7];
    inst.set_states(&y).unwrap();
    let d = inst.derivatives().unwrap();
    let setup = setup_at_beta_001();
    let r = ScenarioSpec::new().resolve().unwrap().vehicle.wheel_radius;
    let energy = |s: f64| {
        let p: Vec<f64> = y.iter().zip(&d).map(|(a, b)| a + s * b).collect();
        setup.planar.energy(&State::<4>::from_column_slice(&p))
    };
    let h = 1e-6;
    let rate = (energy(h) - energy(-h)) / (2.0 * h);
    let power = tau * (y[1] / r - y[3]);
    assert!(
        (rate - power).abs() < 1e-6 * power.abs(),
        "{rate} vs {power}"
    );

    // Co-Simulation against `dicycle simulate` with the same torque, on both analytic
    // and multibody models, to the fall.
    for (model, theta0, beta) in [
        ("nonlinear", "0.24", 0.01),
        ("multibody", "15deg", 5f64.to_radians()),
    ] {
        let spec = ScenarioSpec::new()
            .set("model", model)
            .set("drive.kind", "torque")
            .set("input.torque", "40")
            .set("input.beta", &beta.to_string())
            .set("initial.theta", theta0)
            .set("stop.rule", "handlebar");
        let sim = app::simulate(app::Simulate::new(spec.resolve().unwrap()).sampled(true)).unwrap();
        let samples = sim.samples.unwrap();
        let theta0 = sim.scenario.initial.theta;
        let mut inst = torque_instance(model, theta0, beta, tau);
        let mut worst: f64 = 0.0;
        for pair in samples.windows(2).take(samples.len() - 2) {
            inst.do_step(pair[0].t, pair[1].t - pair[0].t).unwrap();
            for (a, b) in inst.states().iter().zip(pair[1].y.iter()) {
                worst = worst.max((a - b).abs());
            }
            assert!(
                inst.fallen().is_none(),
                "{model}: fell early at {}",
                pair[1].t
            );
        }
        assert!(worst < 1e-7, "{model}: largest state difference {worst:e}");
        let t = inst.time();
        inst.do_step(t, 0.05).unwrap();
        assert_eq!(inst.fallen(), Some(sim.run.end.reason), "{model}");
        let (y, end) = (inst.states(), &sim.run.end);
        assert!(
            (y[0] - end.x).abs() < 1e-7 && (y[2] - end.theta).abs() < 1e-9,
            "{model}"
        );
    }
}
