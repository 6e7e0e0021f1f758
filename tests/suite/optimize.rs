//! The bounded, constrained pattern search.

use dicycle::scenario::parse_table;
use dicycle::study::Study;
use dicycle::study::optimize::{Settings, optimize};
use std::path::Path;

fn study(text: &str) -> Study {
    Study::from_table(parse_table(text, "t.toml").unwrap(), Path::new("."), &[]).unwrap()
}

const TABLE5: &str = r#"
constraints = ["max_speed.v <= 20 km/h"]
objective = "maximize end.x"
[scenario]
stop.rule = "handlebar"
input.beta = 0.01
[vary]
"initial.theta" = { from = 0.10, to = 0.30, step = 0.01 }
"input.force" = { from = 250, to = 310, step = 5 }
"#;

#[test]
fn improves_on_the_grid_and_stays_feasible_within_bounds() {
    let s = study(TABLE5);
    let opt = optimize(&s, &Settings::default()).unwrap();
    let v = opt.to_json(&s);
    let grid_x = v["grid_best"]["end.x"].as_f64().unwrap();
    let best = &v["best"];
    assert!(best["end.x"].as_f64().unwrap() > grid_x, "{v:#}");
    assert!(best["max_speed.v"].as_f64().unwrap() <= 20.0 / 3.6);
    let (th, f) = (
        best["initial.theta"].as_f64().unwrap(),
        best["input.force"].as_f64().unwrap(),
    );
    assert!((0.10..=0.30).contains(&th) && (250.0..=310.0).contains(&f));
    assert!(v["converged"].as_bool().unwrap());
    // The speed limit is what stops it: it is active at the optimum.
    assert_eq!(
        v["active_constraints"][0], "max_speed.v <= 20 km/h",
        "{v:#}"
    );
    // And the result is a real run: re-simulating the reported point gives it back.
    let mut sc = s.base.clone();
    sc.initial.theta = th;
    sc.input.force = dicycle::input::Force::Step { value: f, t0: 0.0 };
    let run = sc.setup().unwrap().run().unwrap();
    assert_eq!(run.end.x, best["end.x"].as_f64().unwrap());
}

/// The best points lie on the speed limit next to the ridge, an oblique edge a search
/// in (θ0, F) stalls on. The optimiser must beat a fine grid laid over that corner of
/// Table 5 (171 × 9 variants, 0.0001 rad × 1 N), which the grid's own best misses.
#[test]
fn beats_a_fine_grid_along_the_speed_limit_next_to_the_ridge() {
    use dicycle::study::sweep;
    let s = study(TABLE5);
    let opt = optimize(&s, &Settings::default()).unwrap();
    let v = opt.to_json(&s);
    let fine = study(
        &TABLE5
            .replace(
                "{ from = 0.10, to = 0.30, step = 0.01 }",
                "{ from = 0.245, to = 0.262, step = 0.0001 }",
            )
            .replace(
                "{ from = 250, to = 310, step = 5 }",
                "{ from = 250, to = 258, step = 1 }",
            ),
    );
    let opts = sweep::Options::default();
    let grid = sweep::sweep(&fine, &opts).unwrap().to_json();
    let (best, grid_best) = (
        v["best"]["end.x"].as_f64().unwrap(),
        grid["best"]["end.x"].as_f64().unwrap(),
    );
    assert!(
        best > grid_best,
        "optimiser {best} m, fine grid {grid_best} m"
    );
    assert!(best > v["grid_best"]["end.x"].as_f64().unwrap() + 0.5);
    // On the limit, and falling forward next to the flip.
    assert!((v["best"]["max_speed.v"].as_f64().unwrap() - 20.0 / 3.6).abs() < 1e-9);
    assert_eq!(v["best"]["end.reason"], "fell_forward");
}

#[test]
fn handlebar_rule_searches_over_the_lean_sum() {
    let text = TABLE5.replace(
        "[vary]",
        "[vary]\n\"input.beta\" = { from = 0.0, to = 0.05, step = 0.01 }",
    );
    let s = study(&text);
    let opt = optimize(&s, &Settings::default()).unwrap();
    let names: Vec<&str> = opt.variables.iter().map(|v| v.name.as_str()).collect();
    assert!(
        names.contains(&"initial.theta+input.beta") && !names.contains(&"input.beta"),
        "{names:?}"
    );
    assert!(opt.notes.iter().any(|n| n.contains("flat")));
    let v = opt.to_json(&s);
    let sum =
        v["best"]["initial.theta"].as_f64().unwrap() + v["best"]["input.beta"].as_f64().unwrap();
    assert!((sum - v["best"]["initial.theta+input.beta"].as_f64().unwrap()).abs() < 1e-15);

    // Under the theta rule the objective is not flat: both stay separate variables.
    let s = study(&text.replace("stop.rule = \"handlebar\"", "stop.rule = \"theta\""));
    let opt = optimize(&s, &Settings::default()).unwrap();
    let names: Vec<&str> = opt.variables.iter().map(|v| v.name.as_str()).collect();
    assert!(
        names.contains(&"initial.theta") && names.contains(&"input.beta"),
        "{names:?}"
    );
}

#[test]
fn needs_an_objective_and_a_feasible_start() {
    let s = study("[vary]\n\"input.force\" = { from = 50, to = 60, step = 5 }\n");
    assert!(
        optimize(&s, &Settings::default())
            .unwrap_err()
            .to_string()
            .starts_with("objective")
    );
    let s = study(
        "objective = \"maximize end.x\"\nconstraints = [\"max_speed.v <= 0.001\"]\n[vary]\n\"input.force\" = { from = 50, to = 60, step = 5 }\n",
    );
    let e = optimize(&s, &Settings::default());
    assert!(e.is_err(), "a 1 mm/s limit cannot be met");
}
