//! The lane path (sim::solve_lanes, the sweep's `--lanes`) against the scalar path:
//! every bundled study's rows and random single solves, bit for bit, at every width.
//! Widths the CPU lacks run emulated (the same array code in more registers), so every
//! width is tested on every machine.

use dicycle::input::Force;
use dicycle::model::ModelKind;
use dicycle::scenario::Scenario;
use dicycle::sim::{Lanes, Setup, StopRule, WIDTHS, solve_lanes};
use dicycle::study::{Study, lanes::lane_work, sweep};

/// Every round's rows and the summary, as text: `{:?}` prints each f64's shortest
/// round-trip digits, so equal text is equal bits.
fn swept(study: &Study, lanes: Lanes) -> String {
    let opts = sweep::Options {
        keep_rows: true,
        lanes,
        ..Default::default()
    };
    let summary = sweep::sweep(study, &opts).unwrap();
    let rows: Vec<String> = summary
        .rounds
        .iter()
        .map(|r| format!("{:?}", r.rows))
        .collect();
    format!("{rows:?}\n{}", summary.to_json())
}

/// Each bundled study as shipped, and on the analytic nonlinear model (which the lane
/// path takes), gives the scalar path's rows at every forced width and on auto.
#[test]
fn every_bundled_study_gives_the_same_rows_in_lanes() {
    let mut laned = 0;
    for b in dicycle::bundled::STUDIES {
        let set = |pairs: &[(&str, &str)]| -> Vec<(String, String)> {
            pairs
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        };
        let nonlinear = ("model", "nonlinear");
        for sets in [
            vec![],
            // The figures: DP5 at rtol 1e-6.
            set(&[nonlinear, ("solver.rtol", "1e-6"), ("solver.atol", "1e-9")]),
            // The study's own tolerances, on DP5.
            set(&[nonlinear, ("solver.method", "dp5")]),
        ] {
            let dir = std::path::Path::new("studies");
            // A study built from component files is multibody only: no override.
            let Ok(study) = Study::parse(b.text, b.path, dir, &sets) else {
                assert!(!sets.is_empty(), "{}", b.path);
                continue;
            };
            let want = swept(&study, Lanes::Scalar);
            let mut widths: Vec<Lanes> = WIDTHS.iter().map(|&w| Lanes::Width(w)).collect();
            widths.push(Lanes::Auto);
            for lanes in widths {
                assert_eq!(swept(&study, lanes), want, "{} {sets:?} {lanes:?}", b.path);
            }
            laned += lane_work(&study, Lanes::Width(4)).lane_steps;
        }
    }
    // The nonlinear overrides did run in lanes (the test is not scalar against scalar).
    assert!(laned > 10_000, "{laned} lane-steps");
}

/// splitmix64: a fixed sequence of test cases without a dependency.
struct Mix(u64);

impl Mix {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// A random open-loop solve of the analytic model: it falls either way, stops at x_max,
/// or reaches t_end; the thrust is a step or a ramp (one smooth piece).
fn random_setup(r: &mut Mix) -> Setup {
    let mut s = Scenario::default();
    s.model = ModelKind::Nonlinear;
    let value = r.within(-400.0, 600.0);
    s.input.force = if r.unit() < 0.7 {
        Force::Step { value, t0: 0.0 }
    } else {
        Force::Ramp {
            slope: r.within(-300.0, 300.0),
            t0: 0.0,
            initial: value,
        }
    };
    s.input.beta = r.within(-0.3, 0.3);
    s.initial.theta = r.within(-1.2, 1.2);
    s.initial.thetadot = r.within(-2.0, 2.0);
    s.initial.xdot = r.within(-3.0, 3.0);
    s.stop.rule = if r.unit() < 0.5 {
        StopRule::Handlebar
    } else {
        StopRule::Theta
    };
    s.stop.t_end = r.within(0.2, 6.0);
    s.stop.x_max = (r.unit() < 0.3).then(|| r.within(0.05, 2.0));
    s.solver.rtol = 10f64.powf(r.within(-11.0, -4.0));
    s.solver.atol = s.solver.rtol * 1e-3;
    s.setup().unwrap()
}

/// Random batches of single solves, each one's Run (end, events, maxima, counts) the
/// scalar run's bit for bit at every width.
#[test]
fn random_single_solves_are_bit_identical_in_lanes() {
    let mut r = Mix(16);
    let mut ready = 0;
    for batch in 0..12 {
        let setups: Vec<Setup> = (0..1 + batch * 3).map(|_| random_setup(&mut r)).collect();
        let want: Vec<String> = setups.iter().map(|s| format!("{:?}", s.run())).collect();
        let laned: Vec<&Setup> = setups.iter().filter(|s| s.lane_ready()).collect();
        ready += laned.len();
        let want: Vec<&String> = setups
            .iter()
            .zip(&want)
            .filter(|(s, _)| s.lane_ready())
            .map(|(_, w)| w)
            .collect();
        for w in WIDTHS {
            let (runs, work) = solve_lanes(&laned, w);
            let got: Vec<String> = runs.iter().map(|r| format!("{r:?}")).collect();
            for (k, (g, want)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g, *want, "batch {batch}, setup {k}, width {w}");
            }
            assert!(work.idle <= work.lane_steps);
        }
    }
    // Tight tolerances resolve `auto` to DOP853, which stays scalar.
    assert!(ready > 60, "{ready} lane-ready setups");
}

/// `sweep --lanes`: a width outside 1, 2, 4, 8 is bad input naming the flag and the
/// allowed values (exit 2); a forced width prints what the scalar path prints.
#[test]
fn the_lanes_flag_is_checked_and_changes_nothing_printed() {
    let sweep = |lanes: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_dicycle"))
            .args(["sweep", "studies/table4.toml", "--format", "json"])
            .args(["--set", "model=nonlinear", "--lanes", lanes])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    let bad = sweep("3");
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("--lanes") && err.contains("1, 2, 4 or 8"),
        "{err}"
    );
    let scalar = sweep("scalar");
    assert!(scalar.status.success());
    // The elapsed time is the one line that may differ.
    let text = |o: &std::process::Output| {
        let s = String::from_utf8_lossy(&o.stdout).to_string();
        s.lines()
            .filter(|l| !l.contains("elapsed"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    for w in ["1", "4", "8", "auto"] {
        assert_eq!(text(&sweep(w)), text(&scalar), "--lanes {w}");
    }
}
