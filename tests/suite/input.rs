//! Force signals: values, corners (restart points) and validation.

use dicycle::input::Force;

#[test]
fn step_ramp_pulse_table_values_and_corners() {
    let step = Force::Step {
        value: 82.0,
        t0: 0.5,
    };
    assert_eq!(
        (step.at(0.49), step.at(0.5), step.at(3.0)),
        (0.0, 82.0, 82.0)
    );
    assert_eq!(step.corners(), vec![0.5]);
    let ramp = Force::Ramp {
        slope: 40.0,
        t0: 0.2,
        initial: 10.0,
    };
    assert_eq!(
        (ramp.at(0.0), ramp.at(0.2), ramp.at(1.2)),
        (10.0, 10.0, 50.0)
    );
    let pulse = Force::Pulse {
        value: 300.0,
        t0: 0.3,
        duration: 0.4,
    };
    assert_eq!(
        (pulse.at(0.29), pulse.at(0.3), pulse.at(0.69), pulse.at(0.7)),
        (0.0, 300.0, 300.0, 0.0)
    );
    assert_eq!(pulse.corners(), vec![0.3, 0.7]);
    let table = Force::Table {
        points: vec![[0.0, 0.0], [0.5, 120.0], [1.0, 60.0]],
    };
    assert_eq!(
        (table.at(0.25), table.at(0.75), table.at(5.0)),
        (60.0, 90.0, 60.0)
    );
    assert_eq!(table.corners(), vec![0.0, 0.5, 1.0]);
    assert_eq!(
        Force::Table {
            points: vec![[1.0, 7.0]]
        }
        .at(0.0),
        7.0
    );
}

#[test]
fn validation_names_the_field() {
    let e = Force::Pulse {
        value: 1.0,
        t0: 0.0,
        duration: 0.0,
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("input.force.duration"), "{e}");
    let e = Force::Step {
        value: f64::INFINITY,
        t0: 0.0,
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("input.force.value"), "{e}");
    let e = Force::Table { points: vec![] }
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("points"), "{e}");
    assert!(
        Force::Ramp {
            slope: 1.0,
            t0: -1.0,
            initial: 0.0
        }
        .validate()
        .is_err()
    );
}

/// The running integral against a fine trapezoid rule of the signal itself (exact on
/// each affine piece, so only the pieces cut by a corner carry the quadrature's error).
#[test]
fn the_running_integral_of_every_form_is_exact() {
    use dicycle::input::Integrated;
    let forms = [
        Force::Step {
            value: 3.0,
            t0: 0.7,
        },
        Force::Ramp {
            slope: -2.0,
            t0: 0.4,
            initial: 1.5,
        },
        Force::Pulse {
            value: 5.0,
            t0: 0.25,
            duration: 0.5,
        },
        Force::Table {
            points: vec![[-1.0, 2.0], [0.5, 0.0], [1.2, 4.0], [2.0, -1.0]],
        },
    ];
    for f in forms {
        let g = Integrated::new(f.clone());
        let n = 400_000;
        let dt = 3.0 / n as f64;
        let mut sum = 0.0;
        for k in 0..n {
            let (a, b) = (k as f64 * dt, (k + 1) as f64 * dt);
            sum += 0.5 * (f.at(a) + f.at(b)) * dt;
            if (k + 1) % 50_000 == 0 {
                let exact = g.integral(b);
                assert!(
                    (exact - sum).abs() < 1e-4 * dt.sqrt().max(1e-6) + 5.0 * dt,
                    "{f:?} at {b}: {exact} vs {sum}"
                );
            }
        }
        assert_eq!(g.integral(0.0), 0.0);
    }
    // By hand: a ramp 1.5 − 2(t − 0.4) from 0.4 s, flat before.
    let r = Integrated::new(Force::Ramp {
        slope: -2.0,
        t0: 0.4,
        initial: 1.5,
    });
    let want = 1.5 * 0.4 + 1.5 * 1.0 - 1.0 * 1.0 * 1.0;
    assert!(
        (r.integral(1.4) - want).abs() < 1e-14,
        "{}",
        r.integral(1.4)
    );
}
