//! CRBA and RNEA on random 3D trees, cross-checked against each other and against
//! energy: M symmetric positive definite, RNEA(q, q̇, q̈) = M q̈ + h, ½ q̇ᵀ M q̇ = kinetic
//! energy from body velocities, gravity = ∂V/∂q, q̇ᵀ h_v = ½ q̇ᵀ Ṁ q̇, and body forces by
//! virtual work.

use crate::common::{Rng, link, tree_model};
use dicycle::model::multibody::algorithms::{self, Data, crba, forward_kinematics, rnea};
use dicycle::model::multibody::spatial::{Inertia, M3, Placement, V3, rotation};
use dicycle::model::multibody::{BodyForce, Model};

fn random_tree(rng: &mut Rng, n: usize) -> Model {
    let mut links = vec![];
    for i in 0..n {
        let parent = if i == 0 {
            None
        } else {
            Some(((rng.next() + 1.0) * 0.5 * i as f64) as usize % i)
        };
        let revolute = rng.next() > -0.4;
        let axis = rng.v3().normalize();
        let placement = Placement {
            rot: rotation(&rng.v3().normalize(), 2.0 * rng.next()),
            pos: rng.v3() * 0.5,
        };
        let inertia = rng.cuboid_inertia(0.1, (1.0, 4.0), 0.3);
        let mut l = link(parent, placement, revolute, axis, inertia);
        (l.joint, l.body) = (format!("j{i}"), format!("b{i}"));
        links.push(l);
    }
    let forces = vec![
        BodyForce {
            name: "world".into(),
            link: n - 1,
            point: V3::new(0.2, -0.1, 0.3),
            direction: V3::new(1.0, 0.5, -0.2).normalize(),
            world: true,
        },
        BodyForce {
            name: "body".into(),
            link: n / 2,
            point: V3::new(-0.3, 0.1, 0.0),
            direction: V3::new(0.0, 0.6, 0.8),
            world: false,
        },
    ];
    tree_model("random", links, forces)
}

fn tau(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], f: f64) -> Vec<f64> {
    rnea(m, d, q, qd, qdd, f);
    d.tau.clone()
}

fn mass_matrix(m: &Model, d: &mut Data, q: &[f64]) -> nalgebra::DMatrix<f64> {
    forward_kinematics(m, d, q);
    crba(m, d);
    nalgebra::DMatrix::from_row_slice(m.nq(), m.nq(), &d.m)
}

fn potential(m: &Model, d: &mut Data, q: &[f64]) -> f64 {
    algorithms::energy(m, d, q, &vec![0.0; q.len()])
}

#[test]
fn crba_and_rnea_agree_with_each_other_and_with_energy() {
    let mut rng = Rng(7);
    for trial in 0..20 {
        let n = 2 + trial % 6;
        let model = random_tree(&mut rng, n);
        // Axes in every direction: no closed form (tests/suite/multibody_closed.rs).
        assert!(model.closed.is_none(), "trial {trial}");
        let mut d = Data::new(&model);
        let q: Vec<f64> = (0..n).map(|_| 2.0 * rng.next()).collect();
        let qd: Vec<f64> = (0..n).map(|_| 1.5 * rng.next()).collect();
        let qdd: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let dq = nalgebra::DVector::from_column_slice(&qd);

        let m = mass_matrix(&model, &mut d, &q);
        assert!(
            (&m - m.transpose()).abs().max() < 1e-12 * m.abs().max(),
            "symmetric"
        );
        let eig = nalgebra::SymmetricEigen::new(m.clone()).eigenvalues;
        assert!(eig.min() > 0.0, "trial {trial}: eigenvalues {eig}");

        // RNEA(q, q̇, q̈) = M q̈ + h(q, q̇).
        let full = tau(&model, &mut d, &q, &qd, &qdd, 0.0);
        let h = tau(&model, &mut d, &q, &qd, &vec![0.0; n], 0.0);
        let mqdd = &m * nalgebra::DVector::from_column_slice(&qdd);
        for i in 0..n {
            assert!(
                (full[i] - h[i] - mqdd[i]).abs() < 1e-11 * (1.0 + mqdd.abs().max()),
                "trial {trial}"
            );
        }

        // ½ q̇ᵀ M q̇ = Σ ½ vᵀ I v (from the velocity pass, not from M).
        let ke = algorithms::energy(&model, &mut d, &q, &qd) - potential(&model, &mut d, &q);
        let ke_m = 0.5 * dq.dot(&(&m * &dq));
        assert!(
            (ke - ke_m).abs() < 1e-11 * ke_m.max(1.0),
            "trial {trial}: {ke} vs {ke_m}"
        );

        // Gravity: RNEA(q, 0, 0) = ∂V/∂q.
        let g = tau(&model, &mut d, &q, &vec![0.0; n], &vec![0.0; n], 0.0);
        let step = 1e-6;
        for i in 0..n {
            let (mut up, mut dn) = (q.clone(), q.clone());
            up[i] += step;
            dn[i] -= step;
            let dv =
                (potential(&model, &mut d, &up) - potential(&model, &mut d, &dn)) / (2.0 * step);
            assert!(
                (g[i] - dv).abs() < 1e-6 * (1.0 + dv.abs()),
                "trial {trial} gravity {i}: {} vs {dv}",
                g[i]
            );
        }

        // Velocity terms do no work beyond ½ q̇ᵀ Ṁ q̇ (the skew-symmetry of Ṁ − 2C).
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + step * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - step * b).collect();
        let mdot =
            (mass_matrix(&model, &mut d, &qp) - mass_matrix(&model, &mut d, &qm)) / (2.0 * step);
        let hv: Vec<f64> = h.iter().zip(&g).map(|(a, b)| a - b).collect();
        let power = dq.dot(&nalgebra::DVector::from_column_slice(&hv));
        let want = 0.5 * dq.dot(&(&mdot * &dq));
        assert!(
            (power - want).abs() < 1e-6 * (1.0 + want.abs()),
            "trial {trial}: {power} vs {want}"
        );

        // Body forces: Q_i = f · ∂p/∂q_i (virtual work), world-fixed direction.
        let f = 3.0;
        let q_f: Vec<f64> = tau(&model, &mut d, &q, &vec![0.0; n], &vec![0.0; n], f)
            .iter()
            .zip(&g)
            .map(|(a, b)| b - a)
            .collect();
        let mut point_world = |q: &[f64], k: usize| {
            forward_kinematics(&model, &mut d, q);
            let bf = &model.forces[k];
            let x = d.o_m_i[bf.link];
            let dir = if bf.world {
                bf.direction
            } else {
                x.rot * bf.direction
            };
            (x.point(&bf.point), dir)
        };
        for i in 0..n {
            let (mut up, mut dn) = (q.clone(), q.clone());
            up[i] += step;
            dn[i] -= step;
            let mut work = 0.0;
            for k in 0..model.forces.len() {
                let (pu, _) = point_world(&up, k);
                let (pd, _) = point_world(&dn, k);
                let (_, dir) = point_world(&q, k);
                work += f * dir.dot(&((pu - pd) / (2.0 * step)));
            }
            assert!(
                (q_f[i] - work).abs() < 1e-6 * (1.0 + work.abs()),
                "trial {trial} force {i}: {} vs {work}",
                q_f[i]
            );
        }
    }
}

#[test]
fn composite_inertia_of_the_root_is_the_whole_tree() {
    let mut rng = Rng(11);
    let model = random_tree(&mut rng, 5);
    let mut d = Data::new(&model);
    let q = vec![0.3, -0.2, 1.0, 0.5, -0.7];
    forward_kinematics(&model, &mut d, &q);
    crba(&model, &mut d);
    // Sum every link's inertia in the world, then compare with the roots' composites.
    let mut total = Inertia::zero();
    let mut roots = Inertia::zero();
    for (i, l) in model.links.iter().enumerate() {
        total = total.add(&d.o_m_i[i].inertia(&l.inertia));
        if l.parent.is_none() {
            let parent_of_root = d.o_m_i[i].then(&d.li_m_i[i].inverse());
            roots = roots.add(&parent_of_root.then(&d.li_m_i[i]).inertia(&d.ic[i]));
        }
    }
    assert!((total.mass - roots.mass).abs() < 1e-12);
    assert!((total.h - roots.h).norm() < 1e-12);
    let _: M3 = total.i_o;
    assert!((total.i_o - roots.i_o).abs().max() < 1e-11);
}
