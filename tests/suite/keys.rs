//! The key and channel registries: every scenario key reaches `--set`, the study axes,
//! the range checks and the docs; every run channel reaches the units map, the CSV
//! columns and the study outputs; and the schema version of scenario files.

use dicycle::output::{run_csv, run_csv_header, run_json};
use dicycle::scenario::keys::{self, Access, Group, KEYS};
use dicycle::scenario::version::{self, Step};
use dicycle::scenario::{Scenario, ScenarioError};
use dicycle::sim::channels::{CHANNELS, Value};
use dicycle::study::param::Param;
use dicycle::study::select::Metric;
use std::path::Path;

fn dicycle(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(args)
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().unwrap_or(-1), err)
}

const BEGIN: &str = "<!-- keys:begin";
const END: &str = "<!-- keys:end -->";

/// docs/scenarios.md's key table is the registry's. `BLESS=1` rewrites it.
#[test]
fn doc_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scenarios.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let a = doc.find(BEGIN).expect("begin marker");
    let a = a + doc[a..].find('\n').unwrap() + 1;
    let b = doc.find(END).expect("end marker");
    let table = keys::markdown_table();
    if std::env::var_os("BLESS").is_some() {
        std::fs::write(&path, format!("{}{table}{}", &doc[..a], &doc[b..])).unwrap();
        return;
    }
    assert_eq!(
        doc[a..b],
        table,
        "docs/scenarios.md's key table is stale: BLESS=1 cargo test --test suite keys::doc_table"
    );
}

/// A scenario in which `name` has a value to read and write (a force form with the
/// field, a push).
fn context(name: &str) -> &'static str {
    match name {
        "input.force.value" | "input.force.t0" | "input.force.duration" => {
            "[input.force]\nkind = \"pulse\"\nvalue = 1\nt0 = 1\nduration = 1\n"
        }
        "input.force.slope" | "input.force.initial" => {
            "[input.force]\nkind = \"ramp\"\nslope = 1\n"
        }
        n if n.starts_with("ground.") || n.starts_with("air.") || n.starts_with("initial.yaw") => {
            "model = \"spatial\"\n"
        }
        "drive.motor.rotor_inertia" => "model = \"spatial\"\ndrive = { kind = \"motor\" }\n",
        n if n.starts_with("rider.")
            || n.starts_with("control.pushback")
            || [
                "control.speed_limit",
                "control.lateral_limit",
                "control.torque_limit",
            ]
            .contains(&n) =>
        {
            "model = \"spatial\"\ndrive = { kind = \"torque\" }\ncontrol = { kind = \"lqr\" }\n"
        }
        // The digital controller's keys need a controller to sample, and a rate at
        // which 1.5 s of delay is within 100 periods.
        "control.sample_rate" => "control = { kind = \"lqr\" }\n",
        n if n.starts_with("sensor.") || n == "control.delay" => {
            "control = { kind = \"lqr\", sample_rate = 10 }\n"
        }
        n if n.starts_with("input.push.") => {
            "[input]\npush = { force = 1, t0 = 1, duration = 1 }\n"
        }
        _ => "",
    }
}

/// A value the key accepts, and one its own range refuses (if it has a range).
fn values(k: &keys::Key) -> (f64, Option<f64>) {
    match k.allowed.range {
        Some(r) if r.lo.is_finite() && r.hi.is_finite() => {
            (0.25 * r.lo + 0.75 * r.hi, Some(r.hi + 1.0))
        }
        Some(r) if r.lo.is_finite() => (r.lo + 1.5, Some(r.lo - 1.0)),
        Some(_) => (0.75, Some(f64::NAN)),
        None => (0.75, None),
    }
}

/// Every numeric key is a `--set` key whose value lands where the accessor reads it, a
/// study axis with the same unit and setter, and is range-checked with its own text.
#[test]
fn every_number_key_reaches_set_axes_and_validation() {
    let mut numbers = 0;
    for k in KEYS.iter().filter(|k| k.is_number()) {
        numbers += 1;
        let (good, bad) = values(k);
        let base = context(k.name);
        let sets = [(k.name.to_string(), good.to_string())];
        let s = Scenario::resolve_text(base, "base", Path::new(""), &sets)
            .unwrap_or_else(|e| panic!("--set {}={good}: {e}", k.name));
        assert_eq!(k.get(&s), Some(good), "--set {} lands in its field", k.name);

        let p = Param::from_key(k.name).unwrap_or_else(|| panic!("{} is an axis", k.name));
        assert_eq!(p.key(), k.name);
        assert_eq!(Some(p.dim()), k.dim, "{}", k.name);
        assert_eq!(p.is_vehicle(), k.group == Group::Vehicle);
        let mut t = Scenario::resolve_text(base, "base", Path::new(""), &[])
            .unwrap()
            .into_scenario();
        p.apply(k.name, &mut t, good).unwrap();
        assert_eq!(t, *s, "the axis writes what --set writes: {}", k.name);

        if let Some(bad) = bad {
            p.apply(k.name, &mut t, bad).unwrap();
            let e = t.validate().expect_err(k.name);
            let ScenarioError::Range { key, allowed, .. } = &e else {
                panic!("{}: {e}", k.name);
            };
            assert_eq!((key.as_str(), allowed.as_str()), (k.name, k.allowed.text));
        }
    }
    let axes: Vec<&str> = Param::keys().collect();
    assert_eq!(
        axes.len(),
        numbers + 1,
        "the numbers and parts.<body>.<field>"
    );
}

/// The names and tables go through serde: each is a known key of the schema.
#[test]
fn every_key_is_in_the_schema() {
    let example = |name: &str| match name {
        "model" => "\"linear\"",
        "components" => "\"models/analytic-equivalent.toml\"",
        "stop.rule" => "\"handlebar\"",
        "solver.method" => "\"dp5\"",
        "control.kind" => "\"lqr\"",
        "control.q" => "[1, 2, 3, 4]",
        "control.design_vehicle" => "{ user_mass = 80 }",
        "input.push" => "{ force = 1, t0 = 1, duration = 1 }",
        "drive.kind" => "\"motor\"",
        "drive.stator" => "\"base\"",
        "input.torque" => "\"10N*m\"",
        "input.voltage" => "{ kind = \"ramp\", slope = 2, initial = 0 }",
        "input.torque_left" => "3",
        "input.voltage_left" => "5",
        "input.voltage_right" => "{ kind = \"step\", value = 2, t0 = 1 }",
        "spatial.wheel_diametral" => "false",
        "drive.motor.rotor_energy" => "\"relative\"",
        "input.torque_right" => "{ kind = \"pulse\", value = 2, t0 = 1, duration = 0.5 }",
        "stop.wheel_lift" | "stop.slip" => "false",
        "control.q_yaw" => "[2, 0.5]",
        "control.pushback" => "true",
        "rider.lean" => "\"2deg\"",
        "rider.steer" => "{ kind = \"table\", points = [[0, 0], [1, 0.2]] }",
        "sensor.seed" => "42",
        other => panic!("{other}: give an example value"),
    };
    for k in KEYS.iter().filter(|k| matches!(k.access, Access::Serde)) {
        let mut table = toml::Table::new();
        let v = dicycle::scenario::parse_value(example(k.name));
        dicycle::scenario::set_key(&mut table, k.name, v).unwrap();
        let r: Result<Scenario, _> = dicycle::scenario::from_table(table, "");
        assert!(r.is_ok(), "{}: {:?}", k.name, r.err());
    }
    assert!(keys::find("parts.<body>.<field>").is_some());
    assert!(Param::from_key("parts.wheel1.mass").is_some());
}

/// Each vehicle key's range is the one `Vehicle::validate` applies (to the design
/// vehicle, which the range pass does not see).
#[test]
fn vehicle_ranges_are_the_vehicles() {
    for k in KEYS.iter().filter(|k| k.group == Group::Vehicle) {
        let (_, bad) = values(k);
        let field = k.name.strip_prefix("vehicle.").unwrap();
        let mut s = Scenario::default();
        let p = Param::from_key(k.name).unwrap();
        p.apply(k.name, &mut s, bad.unwrap()).unwrap();
        s.control.design_vehicle = Some(s.vehicle);
        s.vehicle = Default::default();
        let e = s.validate().expect_err(k.name);
        let want = format!(
            "control.design_vehicle.{field} = -1: must be {}",
            k.allowed.text
        );
        assert_eq!(e.to_string(), want);
    }
}

/// Every channel is in the units map, the CSV row and the study outputs as marked, with
/// the value the run holds.
#[test]
fn every_channel_reaches_units_csv_and_studies() {
    let mut s = Scenario::default();
    s.input.force = dicycle::input::Force::Step {
        value: 82.0,
        t0: 0.0,
    };
    s.stop.t_end = 0.5;
    channels_of(&s);
    // With a hub drive the `hub` channels join in.
    let motor = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/motor-ride.toml");
    let sets = [("stop.t_end".to_string(), "0.5".to_string())];
    channels_of(&Scenario::resolve(Some(&motor), &sets).unwrap());
    // On a controlled spatial ride the `ride` channels join in.
    let turn = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/turn-circle.toml");
    channels_of(&Scenario::resolve(Some(&turn), &sets).unwrap());
}

fn channels_of(s: &Scenario) {
    let s = s.clone();
    let run = s.setup().unwrap().run().unwrap();
    let hub = run.drive.is_some();
    let ride = run.closed_loop.is_some_and(|c| c.ride.is_some());
    let json = run_json(&s, &run);
    let csv = run_csv(&s, &run);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.join(","), run_csv_header());
    assert_eq!(header[0], "model");
    for c in CHANNELS {
        let pointer = format!("/{}", c.name.replace('.', "/"));
        let unit = json["units"].get(c.name);
        let present = (!c.hub || hub) && (!c.ride || ride);
        assert_eq!(unit.is_some(), c.has_unit() && present, "{}", c.name);
        // Under a hub drive the controller's maximum is in the command's unit (V here).
        if let Some(u) = unit
            && !(hub && c.name == "closed_loop.max_force")
        {
            assert_eq!(u.as_str(), Some(c.unit.text()), "{}", c.name);
        }
        if c.hub {
            assert_eq!(json.pointer(&pointer).is_some(), hub, "{}", c.name);
        }
        if let Some(v) = c.number(&run) {
            assert_eq!(
                json.pointer(&pointer).and_then(|x| x.as_f64()),
                Some(v),
                "{}",
                c.name
            );
        }
        match header.iter().position(|h| *h == c.name) {
            Some(i) => {
                assert!(c.csv, "{}", c.name);
                assert_eq!(row[i], c.text(&run), "{}", c.name);
            }
            None => assert!(!c.csv, "{} is a CSV column", c.name),
        }
        let m = Metric::from_path(c.name);
        assert_eq!(m.is_some(), c.study, "{}", c.name);
        if let Some(m) = m {
            assert!(
                matches!(c.value, Value::Real(_)),
                "{}: studies read numbers",
                c.name
            );
            assert_eq!(Some(m.of(&run)), c.number(&run));
            assert_eq!(m.dim().si_unit(), c.unit.text());
        }
    }
    assert_eq!(header.len(), 1 + CHANNELS.iter().filter(|c| c.csv).count());
}

#[test]
fn schema_one_and_none_read_alike() {
    let body = "[input]\nforce = 82\n[stop]\nt_end = 2\n";
    let none = Scenario::resolve_text(body, "a", Path::new(""), &[]).unwrap();
    let one =
        Scenario::resolve_text(&format!("schema = 1\n{body}"), "b", Path::new(""), &[]).unwrap();
    assert_eq!(none, one);
    assert_eq!(none.stop.t_end, 2.0);
}

#[test]
fn unknown_schema_is_refused_naming_schema() {
    for v in ["2", "0", "\"one\"", "1.0"] {
        let text = format!("schema = {v}\n");
        let e = Scenario::resolve_text(&text, "f", Path::new(""), &[]).unwrap_err();
        let ScenarioError::Field { key, msg } = &e else {
            panic!("{e}");
        };
        assert_eq!(key, "schema", "{e}");
        assert!(msg.contains("schema = 1"), "{e}");
        assert!(e.is_input());
    }
    let (code, err) = dicycle(&["simulate", "--set", "schema=2"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.starts_with("error: schema: 2 is not a known schema version"),
        "{err}"
    );
    let (code, err) = dicycle(&["simulate", "--set", "schema=1", "--t-end", "0.1"]);
    assert_eq!(code, 0, "{err}");
}

/// The migration mechanism, on a synthetic old key: schema 1 had `stop.tend`, schema 2
/// calls it `stop.t_end`.
#[test]
fn old_keys_are_migrated() {
    const STEPS: &[Step] = &[Step {
        from: 1,
        renames: &[("stop.tend", "stop.t_end"), ("old_top", "input.beta")],
    }];
    let mut old: toml::Table = "schema = 1\nold_top = 0.1\n[stop]\ntend = 4.0\n"
        .parse()
        .unwrap();
    assert_eq!(version::migrate_with(&mut old, "", 2, STEPS).unwrap(), 1);
    let s: Scenario = dicycle::scenario::from_table(old, "").unwrap();
    assert_eq!((s.stop.t_end, s.input.beta), (4.0, 0.1));
    // Without `schema` a file is version 1 and migrated too; a version-2 file is not.
    let mut unversioned: toml::Table = "[stop]\ntend = 4.0\n".parse().unwrap();
    version::migrate_with(&mut unversioned, "", 2, STEPS).unwrap();
    assert_eq!(unversioned["stop"]["t_end"].as_float(), Some(4.0));
    let mut new: toml::Table = "schema = 2\n[stop]\ntend = 4.0\n".parse().unwrap();
    version::migrate_with(&mut new, "", 2, STEPS).unwrap();
    assert!(new["stop"].get("t_end").is_none());
    let mut newer: toml::Table = "schema = 3\n".parse().unwrap();
    let e = version::migrate_with(&mut newer, "scenario", 2, STEPS).unwrap_err();
    assert!(e.to_string().starts_with("scenario.schema: 3 "), "{e}");
    assert!(e.to_string().contains("schema = 1 to 2"), "{e}");
}

/// `dicycle keys --markdown` prints the docs' table; `dicycle keys` names every key.
#[test]
fn keys_command_lists_the_registry() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .args(["keys", "--markdown"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout), keys::markdown_table());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dicycle"))
        .arg("keys")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for k in KEYS {
        assert!(text.lines().any(|l| l.starts_with(k.name)), "{}", k.name);
    }
    assert!(
        !text.contains('`') && !text.contains("]("),
        "terminal text, not markdown"
    );
    assert!(text.contains("allowed: in [1e-14, 0.1]"), "{text}");
    assert!(text.contains("see The multibody model;"), "{text}");
}

/// A study's scenario (inline or `scenario_file`) carries the scenario's schema version.
#[test]
fn a_study_scenario_has_the_schema_too() {
    use dicycle::study::Study;
    let vary = "[vary]\n\"input.force\" = [50, 82]\n";
    let ok = format!("[scenario]\nschema = 1\nstop = {{ t_end = 1 }}\n{vary}");
    let s = Study::parse(&ok, "s", Path::new(""), &[]).unwrap();
    assert_eq!(s.base.stop.t_end, 1.0);
    let bad = format!("[scenario]\nschema = 5\n{vary}");
    let e = Study::parse(&bad, "s", Path::new(""), &[]).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("scenario.schema: 5 is not a known schema version"),
        "{e}"
    );
}

/// A name key's `choices` (the select of the web lab) are the names serde takes: a bad
/// name's error lists them; `true` and `false` for a flag. Every key whose bad name
/// serde refuses that way has its choices.
#[test]
fn name_choices_are_the_names_serde_takes() {
    let mut named = 0;
    for k in KEYS.iter().filter(|k| matches!(k.access, Access::Serde)) {
        let sets = [(k.name.to_string(), "nonesuch".to_string())];
        let err = match Scenario::resolve_text("", "base", Path::new(""), &sets) {
            Ok(_) => String::new(),
            Err(e) => e.to_string(),
        };
        // serde: "expected `a` or `b`", "expected one of `a`, `b`, `c`".
        let serde_names: Option<Vec<String>> = err
            .split_once("unknown variant")
            .and_then(|(_, l)| l.split_once("expected "))
            .map(|(_, l)| {
                l.split('`')
                    .skip(1)
                    .step_by(2)
                    .map(str::to_string)
                    .collect()
            });
        match (keys::choices(k), serde_names) {
            (Some(c), Some(names)) => assert_eq!(c, names, "{}", k.name),
            (Some(c), None) => {
                assert_eq!(c, ["true", "false"], "{}: {err}", k.name);
                let sets = [(k.name.to_string(), "true".to_string())];
                let s = Scenario::resolve_text("", "base", Path::new(""), &sets);
                assert!(
                    !s.is_err_and(|e| e.to_string().contains("invalid type")),
                    "{}",
                    k.name
                );
            }
            (None, Some(names)) => panic!("{}: no choices, serde takes {names:?}", k.name),
            (None, None) => continue,
        }
        named += 1;
    }
    assert!(named >= 10, "{named} name keys");
}
