//! A solve allocates nothing (the multibody one: its workspace, once): counted by a
//! global allocator, on the test's own thread only (the harness's threads allocate when
//! they like: counting them made this test fail at random on a loaded machine).

use dicycle::input::Force;
use dicycle::model::ModelKind;
use dicycle::ode::State;
use dicycle::scenario::Scenario;
use dicycle::sim::{Method, StopRule};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Set on the test's thread: only its allocations count.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count_one() {
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_solve_does_not_allocate() {
    COUNTED.with(|c| c.set(true));
    let forces = [
        Force::Step {
            value: 294.4,
            t0: 0.0,
        },
        Force::Pulse {
            value: 300.0,
            t0: 0.3,
            duration: 0.4,
        },
        Force::Table {
            points: vec![[0.0, 0.0], [0.5, 120.0], [1.0, 60.0]],
        },
    ];
    let mut setups = Vec::new();
    for model in [ModelKind::Linear, ModelKind::Nonlinear] {
        for method in [Method::Dp5, Method::Dop853] {
            for force in &forces {
                let mut s = Scenario::default();
                s.model = model;
                s.input.force = force.clone();
                s.input.beta = 0.01;
                s.initial.theta = 0.24;
                s.stop.rule = StopRule::Handlebar;
                s.stop.x_max = Some(2.0);
                s.solver.method = method;
                setups.push(s.setup().unwrap());
            }
        }
    }
    // The closed loop too: controller, push, saturation and lean events.
    let mut s = Scenario::default();
    s.control.kind = dicycle::scenario::ControlKind::Lqr;
    s.control.target_speed = 4.0;
    s.input.push = Some(dicycle::model::Push {
        force: 300.0,
        t0: 2.0,
        duration: 0.2,
    });
    s.stop.t_end = 10.0;
    setups.push(s.setup().unwrap());
    // The spatial model: the turning LQR ride with its contact events, and open-loop
    // torques on a slope.
    let spatial = |sets: &[(&str, &str)]| {
        let sets: Vec<(String, String)> = sets
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Scenario::resolve(
            Some(std::path::Path::new("scenarios/figure-eight.toml")),
            &sets,
        )
        .unwrap()
        .setup()
        .unwrap()
    };
    setups.push(spatial(&[]));
    // The limits at work: the speed clip held (9 m/s asked), both wheels at their
    // torque limit, pushback on; and pushback reading the NXTway-GS's motors.
    setups.push(spatial(&[
        ("rider.lean", "{kind = \"ramp\", slope = 0.1}"),
        ("control.torque_limit", "25"),
        ("control.pushback", "true"),
    ]));
    let nxt = Scenario::resolve(
        Some(std::path::Path::new("scenarios/nxtway-gs.toml")),
        &[("control.pushback".to_string(), "true".to_string())],
    );
    setups.push(nxt.unwrap().setup().unwrap());
    // Digital controllers: sampled with a delay of 1.5 periods and noisy sensors, on the
    // planar thrust and on the spatial wheel torques.
    let mut s = Scenario::default();
    s.control.kind = dicycle::scenario::ControlKind::Lqr;
    s.control.target_speed = 2.0;
    s.control.sample_rate = 100.0;
    s.control.delay = 0.015;
    s.sensor.pitch_noise = 0.001;
    s.sensor.rate_noise = 0.01;
    s.stop.t_end = 5.0;
    setups.push(s.setup().unwrap());
    setups.push(spatial(&[
        ("control.sample_rate", "200"),
        ("control.delay", "3ms"),
        ("sensor.rate_noise", "0.01"),
    ]));
    setups.push(spatial(&[
        ("control.kind", "none"),
        ("rider", "{}"),
        ("input.torque_left", "{kind = \"ramp\", slope = 3}"),
        ("input.torque_right", "2"),
        ("ground.slope", "2deg"),
        ("initial.theta", "0.05"),
    ]));
    let mut evals = 0;
    let before = ALLOCS.load(Ordering::SeqCst);
    for setup in &setups {
        evals += setup.run().unwrap().stats.rhs_evals;
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert!(evals > 1000, "the solves did work");
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(
        ALLOCS.load(Ordering::SeqCst) > after,
        "the counter sees allocations"
    );
    drop(probe);
    assert_eq!(
        after - before,
        0,
        "heap allocations during {} solves",
        setups.len()
    );

    // Multibody: the right-hand side allocates nothing; a solve allocates only its
    // workspace (made once, whatever the length of the run).
    let mut s = Scenario::default();
    s.model = ModelKind::Multibody;
    s.input.force = forces[0].clone();
    s.input.beta = 0.01;
    s.initial.theta = 0.24;
    s.stop.rule = StopRule::Handlebar;
    s.solver.rtol = 1e-5;
    let setup = s.setup().unwrap();
    let tree = setup.multibody.as_deref().unwrap();
    let reduced = dicycle::model::multibody::Reduced::new(tree);
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for k in 0..1000 {
        let y = dicycle::ode::State::<4>::new(0.001 * k as f64, 1.0, 0.2, -0.1);
        acc += reduced.accel(&y, 100.0).0;
    }
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0, "multibody rhs");
    assert!(reduced.is_closed(), "the seed's tree has a closed form");
    // The tree path makes its workspace on first use, then allocates nothing.
    let tree_path = dicycle::model::multibody::Reduced::tree(tree);
    acc += tree_path.accel(&dicycle::ode::State::<4>::zeros(), 1.0).0;
    let before = ALLOCS.load(Ordering::SeqCst);
    for k in 0..1000 {
        let y = dicycle::ode::State::<4>::new(0.001 * k as f64, 1.0, 0.2, -0.1);
        acc += tree_path.accel(&y, 100.0).0;
    }
    std::hint::black_box(acc);
    assert_eq!(
        ALLOCS.load(Ordering::SeqCst) - before,
        0,
        "multibody tree rhs"
    );
    let count = |setup: &dicycle::sim::Setup| {
        let before = ALLOCS.load(Ordering::SeqCst);
        let run = setup.run().unwrap();
        (ALLOCS.load(Ordering::SeqCst) - before, run.stats.rhs_evals)
    };
    let (short, evals_short) = count(&setup);
    s.solver.rtol = 1e-12;
    let (long, evals_long) = count(&s.setup().unwrap());
    assert!(evals_long > 2 * evals_short);
    assert_eq!(
        short, long,
        "allocations independent of the number of steps"
    );
    assert!(short <= 16, "{short} allocations for the workspace");
    powered_solves_allocate_nothing();
}

struct NoEvents;
impl<const N: usize> dicycle::ode::Events<N> for NoEvents {
    fn specs(&self) -> &[dicycle::ode::EventSpec] {
        &[]
    }
    fn value(&self, _: usize, _: f64, _: &State<N>, _: &State<N>) -> f64 {
        0.0
    }
}

/// The drive room (src/drive/): force, torque and motor drives, with the energy states
/// and with a feedback law, allocate nothing.
fn powered_solves_allocate_nothing() {
    use dicycle::drive::planar::{Law, Powered, Schedule};
    use dicycle::drive::{Battery, DcMotor, Drive, HubTorque, MotorDrive, Stator, Thrust};
    use dicycle::model::{Planar, linear::Linear, nonlinear::Nonlinear};
    use dicycle::ode::{Dop853, Dp5, Options, integrate};
    let v = dicycle::vehicle::Vehicle::default();
    let p = Planar::new(&v, 0.05);
    let hub = HubTorque::new(v.wheel_radius, Stator::Chassis).unwrap();
    let motor = MotorDrive::new(hub, DcMotor::default(), Battery::default()).unwrap();
    let ramp = Force::Ramp {
        slope: 60.0,
        t0: 0.1,
        initial: 2.0,
    };
    let cuts = ramp.corners();
    let opts = Options {
        rtol: 1e-10,
        atol: 1e-10,
        ..Options::default()
    };
    let (y6, y4) = (
        State::<6>::new(0.0, 0.3, 0.02, 0.0, 0.0, 0.0),
        State::<4>::new(0.0, 0.0, 0.02, 0.0),
    );
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut steps = 0;
    for drive in [
        Drive::Force(Thrust),
        Drive::Torque(hub),
        Drive::Motor(motor),
    ] {
        let sys = Powered::<_, _, 6>::new(Nonlinear::new(&p), drive, Schedule::new(&ramp));
        let out = integrate(sys, Dop853, opts, 0.0, y6, 0.8, &cuts, &NoEvents, &mut ());
        steps += out.unwrap().stats.steps;
        let law = Law(|_: f64, y: &State<4>| 400.0 * y[2] + 60.0 * y[3]);
        let sys = Powered::<_, _, 4>::new(Linear::new(&p), drive, law);
        let out = integrate(sys, Dp5, opts, 0.0, y4, 0.8, &[], &NoEvents, &mut ());
        steps += out.unwrap().stats.steps;
    }
    let allocs = ALLOCS.load(Ordering::SeqCst) - before;
    assert!(steps > 100, "the solves ran: {steps} steps");
    assert_eq!(allocs, 0, "{allocs} allocations in {steps} powered solves");
}
