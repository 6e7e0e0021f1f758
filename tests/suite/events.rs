//! Event location: root-finding precision, directions, terminal flags, restarts.

use dicycle::ode::{
    self, Direction, EventSpec, Events, Observer, Options, State, Stop, System, find_root,
};

/// y'' = −y (y = sin t, ẏ = cos t): roots of y are at kπ.
struct Oscillator;
impl System<2> for Oscillator {
    fn rhs(&self, _t: f64, y: &State<2>, d: &mut State<2>) {
        *d = State::<2>::new(y[1], -y[0]);
    }
}

/// y' = 4t³ (y = t⁴): DP5 and its quartic dense output are exact, so any error in the
/// event time comes from root finding alone.
struct Quartic;
impl System<1> for Quartic {
    fn rhs(&self, t: f64, _y: &State<1>, d: &mut State<1>) {
        d[0] = 4.0 * t * t * t;
    }
}

struct Level {
    specs: Vec<EventSpec>,
    level: f64,
}
impl<const N: usize> Events<N> for Level {
    fn specs(&self) -> &[EventSpec] {
        &self.specs
    }
    fn value(&self, _i: usize, _t: f64, y: &State<N>, _d: &State<N>) -> f64 {
        y[0] - self.level
    }
}

#[derive(Default)]
struct Record(Vec<(usize, f64)>);
impl<const N: usize> Observer<N> for Record {
    fn event(&mut self, i: usize, t: f64, _y: &State<N>, _d: &State<N>) {
        self.0.push((i, t));
    }
}

#[test]
fn root_finding_adds_less_than_1e13_seconds() {
    for level in [0.5, 3.0, 81.0, 1000.0] {
        let exact = f64::powf(level, 0.25);
        for h in [0.37, 0.05] {
            let ev = Level {
                specs: vec![EventSpec {
                    direction: Direction::Rising,
                    terminal: true,
                }],
                level,
            };
            let opts = Options {
                fixed_step: Some(h),
                ..Options::default()
            };
            let out = ode::integrate(
                Quartic,
                ode::Dp5,
                opts,
                0.0,
                State::<1>::zeros(),
                100.0,
                &[],
                &ev,
                &mut (),
            )
            .unwrap();
            assert_eq!(out.stop, Stop::Event(0));
            assert!(
                (out.t - exact).abs() < 1e-13,
                "level {level}, h {h}: {} vs {exact}",
                out.t
            );
        }
    }
}

#[test]
fn brent_converges_to_ulps() {
    let r = find_root(f64::cos, 1.0, 2.0, 1f64.cos(), 2f64.cos());
    assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    let r = find_root(|x| x * x * x - 2.0, 0.0, 2.0, -2.0, 6.0);
    assert!((r - 2f64.cbrt()).abs() < 1e-15);
    // A root at a bracket end is returned as is.
    assert_eq!(find_root(|x| x, 0.0, 1.0, 0.0, 1.0), 0.0);
}

#[test]
fn directions_and_terminal_flags() {
    let y0 = State::<2>::new(0.0, 1.0);
    let opts = Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..Options::default()
    };
    let spec = |direction, terminal| EventSpec {
        direction,
        terminal,
    };
    let ev = Level {
        specs: vec![
            spec(Direction::Rising, false),
            spec(Direction::Falling, false),
            spec(Direction::Either, false),
        ],
        level: 0.0,
    };
    let mut rec = Record::default();
    let out = ode::integrate(
        Oscillator,
        ode::Dop853,
        opts,
        0.0,
        y0,
        10.0,
        &[],
        &ev,
        &mut rec,
    )
    .unwrap();
    assert_eq!(out.stop, Stop::End);
    assert!((out.t - 10.0).abs() == 0.0, "lands exactly on t_end");
    let pi = std::f64::consts::PI;
    let rising: Vec<f64> = rec.0.iter().filter(|e| e.0 == 0).map(|e| e.1).collect();
    let falling: Vec<f64> = rec.0.iter().filter(|e| e.0 == 1).map(|e| e.1).collect();
    let either: Vec<f64> = rec.0.iter().filter(|e| e.0 == 2).map(|e| e.1).collect();
    assert_eq!(rising.len(), 1); // 2π (the start at 0 is not a crossing)
    assert_eq!(falling.len(), 2); // π, 3π
    assert_eq!(either.len(), 3);
    assert!((rising[0] - 2.0 * pi).abs() < 1e-10);
    assert!((falling[0] - pi).abs() < 1e-10 && (falling[1] - 3.0 * pi).abs() < 1e-10);
    // Reported in time order.
    assert!(rec.0.windows(2).all(|w| w[0].1 <= w[1].1));

    // A terminal falling event stops at π; the non-terminal ones after it are not reported.
    let ev = Level {
        specs: vec![
            spec(Direction::Either, false),
            spec(Direction::Falling, true),
        ],
        level: 0.0,
    };
    let mut rec = Record::default();
    let out = ode::integrate(
        Oscillator,
        ode::Dp5,
        opts,
        0.0,
        y0,
        10.0,
        &[],
        &ev,
        &mut rec,
    )
    .unwrap();
    assert_eq!(out.stop, Stop::Event(1));
    assert!((out.t - pi).abs() < 1e-10);
    assert!(rec.0.iter().all(|e| e.1 <= out.t));
}

/// Restarts land exactly on breakpoints; counters count.
#[test]
fn breakpoints_are_hit_exactly_and_work_is_counted() {
    struct Ends(Vec<f64>);
    impl Observer<2> for Ends {
        fn step<const S: usize, const D: usize>(
            &mut self,
            _d: Option<&ode::Dense<'_, 2, S, D>>,
            t: f64,
            _y: &State<2>,
        ) {
            self.0.push(t);
        }
    }
    let ev = Level {
        specs: vec![],
        level: 0.0,
    };
    let mut ends = Ends(vec![]);
    let bps = [0.1, 1.0 / 3.0, 2.5, 20.0];
    let out = ode::integrate(
        Oscillator,
        ode::Dp5,
        Options::default(),
        0.0,
        State::<2>::new(0.0, 1.0),
        3.0,
        &bps,
        &ev,
        &mut ends,
    )
    .unwrap();
    for b in &bps[..3] {
        assert!(ends.0.contains(b), "step ends include {b}");
    }
    assert_eq!(out.t, 3.0);
    assert_eq!(out.stats.steps as usize, ends.0.len());
    // FSAL: 6 evaluations per attempted step, 1 per start or restart, and 2 for the
    // initial guess here (Hairer's estimate, redone once where its 100·h0 cap binds; the
    // solver's unit test checks that step).
    assert_eq!(
        out.stats.rhs_evals,
        6 * (out.stats.steps + out.stats.rejected) + 1 + 3 + 2
    );
}

/// A right-hand side that blows up gives an error, never NaN output.
#[test]
fn non_finite_state_is_an_error() {
    struct Blowup;
    impl System<1> for Blowup {
        fn rhs(&self, _t: f64, y: &State<1>, d: &mut State<1>) {
            d[0] = y[0] * y[0];
        }
    }
    let ev = Level {
        specs: vec![],
        level: 0.0,
    };
    let r = ode::integrate(
        Blowup,
        ode::Dp5,
        Options::default(),
        0.0,
        State::<1>::new(1.0),
        2.0,
        &[],
        &ev,
        &mut (),
    );
    let err = r.unwrap_err();
    assert!(
        matches!(
            err,
            ode::SolveError::StepSizeUnderflow { .. } | ode::SolveError::NonFinite { .. }
        ),
        "{err}"
    );
    let bad = Options {
        rtol: 0.0,
        ..Options::default()
    };
    assert!(
        ode::integrate(
            Oscillator,
            ode::Dp5,
            bad,
            0.0,
            State::<2>::zeros(),
            1.0,
            &[],
            &ev,
            &mut ()
        )
        .is_err()
    );
}

/// A level on y = sin t, crossed as an event that is linear in the state (or not).
struct Graze {
    specs: Vec<EventSpec>,
    level: f64,
    linear: bool,
}
impl Events<2> for Graze {
    fn specs(&self) -> &[EventSpec] {
        &self.specs
    }
    fn value(&self, _i: usize, _t: f64, y: &State<2>, _d: &State<2>) -> f64 {
        if self.linear {
            y[0] - self.level
        } else {
            // Monotone in y, but not linear: only sampled.
            (y[0] - self.level).tanh()
        }
    }
    fn linear(&self, _i: usize, _t: f64) -> Option<ode::LinearForm<2>> {
        self.linear
            .then(|| ode::LinearForm::component(0, -self.level))
    }
}

fn graze_run(level: f64, linear: bool, terminal: bool, h: f64) -> (Option<f64>, Vec<(usize, f64)>) {
    let ev = Graze {
        specs: vec![EventSpec {
            direction: Direction::Either,
            terminal,
        }],
        level,
        linear,
    };
    let opts = Options {
        fixed_step: Some(h),
        ..Options::default()
    };
    let mut rec = Record::default();
    let out = ode::integrate(
        Oscillator,
        ode::Dop853,
        opts,
        0.0,
        State::<2>::new(0.0, 1.0),
        2.5,
        &[],
        &ev,
        &mut rec,
    )
    .unwrap();
    let t = matches!(out.stop, Stop::Event(0)).then_some(out.t);
    (t, rec.0)
}

/// Fixed steps of 0.5 s: the step [1.5, 2] spans sin's peak at π/2, and both its ends
/// (sin 1.5 = 0.9975, sin 2 = 0.909) lie below a level just under 1, so only the dense
/// polynomial shows the two crossings.
#[test]
fn a_level_grazed_within_one_step_is_found() {
    for eps in [1e-3f64, 1e-4, 1e-6] {
        let level = 1.0 - eps;
        let exact = level.asin();
        // DOP853 with h = 0.5 is good to ~1e-8 in y; the root is ill-conditioned by
        // 1/cos(t) ~ 1/sqrt(2 eps).
        let tol = 1e-7 / eps.sqrt();
        let (t, _) = graze_run(level, true, true, 0.5);
        let t = t.unwrap_or_else(|| panic!("eps {eps}: the graze was missed"));
        assert!((t - exact).abs() < tol, "eps {eps}: {t} vs {exact}");
        // Non-terminal: both roots, in order, inside the same step.
        let (_, roots) = graze_run(level, true, false, 0.5);
        assert_eq!(roots.len(), 2, "eps {eps}: {roots:?}");
        assert!((roots[0].1 - exact).abs() < tol);
        let second = std::f64::consts::PI - exact;
        assert!((roots[1].1 - second).abs() < tol, "{roots:?} vs {second}");
    }
}

/// An event without a linear form is also sampled inside the step: a wide graze is seen,
/// one narrower than the samples is the documented limit.
#[test]
fn an_event_without_a_linear_form_is_sampled_inside_the_step() {
    // Samples at t = 1.25, 1.5, 1.75: sin(1.5) = 0.9975 > 0.99.
    let (t, _) = graze_run(0.99, false, true, 1.0);
    let exact = 0.99f64.asin();
    // DOP853 with h = 1 is good to ~1e-6 here.
    assert!((t.expect("found by the interior sample") - exact).abs() < 1e-4);
    let (t, _) = graze_run(0.99, true, true, 1.0);
    assert!((t.unwrap() - exact).abs() < 1e-4);
}

/// A stiff problem that explicit steps can only crawl through: the solve says it stalled
/// after one window of steps instead of running to the 10-million-step cap.
#[test]
fn a_stalled_solve_fails_early_and_says_so() {
    struct Stiff;
    impl System<1> for Stiff {
        fn rhs(&self, t: f64, y: &State<1>, d: &mut State<1>) {
            d[0] = -1e8 * (y[0] - t.cos());
        }
    }
    let err = ode::integrate(
        Stiff,
        ode::Dp5,
        Options::default(),
        0.0,
        State::<1>::new(1.0),
        100.0,
        &[],
        &Level {
            specs: vec![],
            level: 0.0,
        },
        &mut (),
    )
    .unwrap_err();
    match err {
        ode::SolveError::Stalled { t, max, .. } => {
            assert!(t < 1.0, "detected within the first window: t = {t}");
            assert_eq!(max, Options::default().max_steps);
        }
        other => panic!("expected a stall, got {other}"),
    }
}
