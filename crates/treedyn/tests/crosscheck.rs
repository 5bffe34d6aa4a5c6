//! Cross-checks between independent algorithms on seeded random trees and the bundled models.
mod common;
use common::*;
use treedyn::spatial::log6;
use treedyn::*;

const STATES: usize = 4;

fn mat_vec(m: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n).map(|i| (0..n).map(|j| m[i * n + j] * x[j]).sum()).collect()
}

#[test]
fn crba_equals_rnea_columns_and_is_spd() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(7);
        for _ in 0..STATES {
            let (q, _, _) = random_state(&model, &mut rng);
            let m1 = crba(&model, &mut data, &q).unwrap().to_vec();
            let m2 = mass_matrix_rnea(&model, &mut data, &q).unwrap().to_vec();
            assert!(rel_err(&m1, &m2) < 1e-12, "{name}: CRBA vs RNEA columns {}", rel_err(&m1, &m2));
            let n = model.nv;
            for i in 0..n {
                for j in 0..n {
                    assert_eq!(m1[i * n + j], m1[j * n + i], "{name}: M not symmetric");
                }
            }
            // positive definite: every LTDL pivot is positive (a dense Cholesky agrees)
            let mut h = vec![0.0; n * n];
            treedyn::algorithms::forward_dynamics::ltdl(&model, &m1, &mut h).expect("M positive definite");
            assert!((0..n).all(|k| h[k * n + k] > 0.0));
            // L and D reproduce M: M = Lᵀ D L
            let l = |i: usize, j: usize| if i == j { 1.0 } else if model.is_ancestor_dof(j, i) { h[i * n + j] } else { 0.0 };
            for i in 0..n {
                for j in 0..n {
                    let s: f64 = (0..n).map(|k| l(k, i) * h[k * n + k] * l(k, j)).sum();
                    assert!((s - m1[i * n + j]).abs() < 1e-10 * m1.iter().fold(1.0f64, |a, x| a.max(x.abs())), "{name}: LᵀDL ≠ M");
                }
            }
        }
    }
}

/// The cheap rotation kinds chosen for the joints' `X_up` (identity, rotations about one axis,
/// placements about the joint's axis or rotating a prismatic joint) give the results of the general
/// 3×3 products; the random trees have every kind.
#[test]
fn rotation_kinds_give_the_results_of_general_rotations() {
    let mut kinds = std::collections::BTreeSet::new();
    for (name, model) in test_models() {
        let mut general = model.clone();
        for j in &mut general.joints {
            kinds.insert(format!("{:?}", j.up_rotation));
            j.up_rotation = spatial::RotationKind::General;
        }
        let (mut d1, mut d2) = (Data::new(&model), Data::new(&general));
        let mut rng = Rng::new(12);
        for _ in 0..STATES {
            let (q, v, a) = random_state(&model, &mut rng);
            let pairs = [
                (rnea(&model, &mut d1, &q, &v, &a).unwrap().to_vec(), rnea(&general, &mut d2, &q, &v, &a).unwrap().to_vec()),
                (crba(&model, &mut d1, &q).unwrap().to_vec(), crba(&general, &mut d2, &q).unwrap().to_vec()),
                (aba(&model, &mut d1, &q, &v, &a, None).unwrap().to_vec(), aba(&general, &mut d2, &q, &v, &a, None).unwrap().to_vec()),
            ];
            for (what, (x, y)) in ["RNEA", "CRBA", "ABA"].iter().zip(&pairs) {
                assert!(rel_err(x, y) < 1e-12, "{name}: {what} {}", rel_err(x, y));
            }
        }
    }
    assert_eq!(kinds.len(), 5, "kinds seen: {kinds:?}");
    // the chain of one-axis placements keeps a cheap kind on every joint but the 3rd (a placement
    // about x for a joint about z)
    let kinds: Vec<String> = one_axis_placements().joints[1..].iter().map(|j| format!("{:?}", j.up_rotation)).collect();
    assert_eq!(kinds, ["AboutZ", "AboutY", "General", "AboutX", "AboutX", "AboutZ", "AboutY"]);
}

#[test]
fn aba_equals_cholesky_and_inverts_rnea() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(8);
        for _ in 0..STATES {
            let (q, v, tau) = random_state(&model, &mut rng);
            let f_ext: Vec<Force> = (0..model.n_bodies())
                .map(|_| Force::from_slice(&(0..6).map(|_| rng.range(-1.0, 1.0)).collect::<Vec<_>>()))
                .collect();
            for fe in [None, Some(&f_ext[..])] {
                let a1 = aba(&model, &mut data, &q, &v, &tau, fe).unwrap().to_vec();
                let a2 = forward_dynamics_crba(&model, &mut data, &q, &v, &tau, fe).unwrap().to_vec();
                assert!(rel_err(&a1, &a2) < 1e-9, "{name}: ABA vs Cholesky {}", rel_err(&a1, &a2));
                let t = match fe {
                    None => rnea(&model, &mut data, &q, &v, &a1).unwrap().to_vec(),
                    Some(f) => rnea_ext(&model, &mut data, &q, &v, &a1, f).unwrap().to_vec(),
                };
                assert!(rel_err(&t, &tau) < 1e-9, "{name}: RNEA(ABA(τ)) vs τ {}", rel_err(&t, &tau));
            }
            // M⁻¹ M = I
            let m = crba(&model, &mut data, &q).unwrap().to_vec();
            let minv = inverse_mass_matrix(&model, &mut data, &q).unwrap().to_vec();
            let n = model.nv;
            for i in 0..n {
                for j in 0..n {
                    let p: f64 = (0..n).map(|k| minv[i * n + k] * m[k * n + j]).sum();
                    assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-8, "{name}: M⁻¹M");
                }
            }
        }
    }
}

#[test]
fn rnea_is_m_a_plus_bias() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(9);
        let (q, v, a) = random_state(&model, &mut rng);
        let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().to_vec();
        let c = bias_forces(&model, &mut data, &q, &v, None).unwrap().to_vec();
        let m = crba(&model, &mut data, &q).unwrap().to_vec();
        let ma = mat_vec(&m, &a);
        let sum: Vec<f64> = ma.iter().zip(&c).map(|(x, y)| x + y).collect();
        assert!(rel_err(&tau, &sum) < 1e-10, "{name}");
        // kinetic energy is ½ vᵀ M v
        let ke = kinetic_energy(&model, &mut data, &q, &v).unwrap();
        let vmv: f64 = 0.5 * v.iter().zip(mat_vec(&m, &v)).map(|(x, y)| x * y).sum::<f64>();
        assert!((ke - vmv).abs() < 1e-10 * vmv.abs().max(1.0), "{name}: KE");
        // both energies from one pass equal the separate calls
        let pe = potential_energy(&model, &mut data, &q).unwrap();
        assert_eq!(mechanical_energy(&model, &mut data, &q, &v).unwrap(), (ke, pe), "{name}: energies");
    }
}

#[test]
fn coriolis_reproduces_bias_and_mdot_minus_2c_is_skew() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(10);
        let n = model.nv;
        for _ in 0..STATES {
            let (q, v, _) = random_state(&model, &mut rng);
            let c = coriolis_matrix(&model, &mut data, &q, &v).unwrap().to_vec();
            let cv = mat_vec(&c, &v);
            let bias = bias_forces(&model, &mut data, &q, &v, None).unwrap().to_vec();
            let g = gravity_forces(&model, &mut data, &q).unwrap().to_vec();
            let expect: Vec<f64> = bias.iter().zip(&g).map(|(b, g)| b - g).collect();
            assert!(rel_err(&cv, &expect) < 1e-10, "{name}: C v vs c̃ − g {}", rel_err(&cv, &expect));
            // Ṁ by central differences along q ⊕ t v
            let h = 1e-6;
            let mut qp = vec![0.0; model.nq];
            let mut qm = vec![0.0; model.nq];
            integrate(&model, &q, &v, h, &mut qp).unwrap();
            integrate(&model, &q, &v, -h, &mut qm).unwrap();
            let mp = crba(&model, &mut data, &qp).unwrap().to_vec();
            let mm = crba(&model, &mut data, &qm).unwrap().to_vec();
            let scale = c.iter().fold(1.0f64, |s, x| s.max(x.abs()));
            for i in 0..n {
                for j in 0..n {
                    let md = |i: usize, j: usize| (mp[i * n + j] - mm[i * n + j]) / (2.0 * h);
                    let s1 = md(i, j) - 2.0 * c[i * n + j];
                    let s2 = md(j, i) - 2.0 * c[j * n + i];
                    assert!((s1 + s2).abs() < 1e-6 * scale, "{name}: Ṁ − 2C not skew at ({i},{j}): {}", s1 + s2);
                }
            }
        }
    }
}

#[test]
fn energy_rate_equals_power_of_joint_forces() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        for _ in 0..STATES {
            let (q, v, tau) = random_state(&model, &mut rng);
            let a = aba(&model, &mut data, &q, &v, &tau, None).unwrap().to_vec();
            let energy = |data: &mut Data, t: f64| {
                let mut qt = vec![0.0; model.nq];
                integrate(&model, &q, &v, t, &mut qt).unwrap();
                let vt: Vec<f64> = v.iter().zip(&a).map(|(v, a)| v + a * t).collect();
                kinetic_energy(&model, data, &qt, &vt).unwrap() + potential_energy(&model, data, &qt).unwrap()
            };
            let h = 1e-5;
            let de = (energy(&mut data, h) - energy(&mut data, -h)) / (2.0 * h);
            let power: f64 = tau.iter().zip(&v).map(|(t, v)| t * v).sum();
            assert!((de - power).abs() < 1e-6 * power.abs().max(1.0), "{name}: dE/dt {de} vs τ·v {power}");
        }
    }
}

#[test]
fn jacobians_match_finite_differences_of_kinematics() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(12);
        let (q, v, _) = random_state(&model, &mut rng);
        let nv = model.nv;
        let h = 1e-6;
        let mut qp = vec![0.0; model.nq];
        let mut qm = vec![0.0; model.nq];
        integrate(&model, &q, &v, h, &mut qp).unwrap();
        integrate(&model, &q, &v, -h, &mut qm).unwrap();
        for fid in 0..model.frames.len() {
            let m0 = frame_placement(&model, &mut data, &q, fid).unwrap();
            let mp = frame_placement(&model, &mut data, &qp, fid).unwrap();
            let mm = frame_placement(&model, &mut data, &qm, fid).unwrap();
            let tp = log6(&m0.inv_compose(&mp)).to_array();
            let tm = log6(&m0.inv_compose(&mm)).to_array();
            let fd: Vec<f64> = (0..6).map(|k| (tp[k] - tm[k]) / (2.0 * h)).collect();
            let jl = frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::Local).unwrap().to_vec();
            let local: Vec<f64> = (0..6).map(|r| (0..nv).map(|c| jl[r * nv + c] * v[c]).sum()).collect();
            assert!(rel_err(&local, &fd) < 1e-6, "{name} frame {}: local J", model.frames[fid].name);
            let lm = Motion::from_slice(&local);
            let jw = frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::World).unwrap().to_vec();
            let world: Vec<f64> = (0..6).map(|r| (0..nv).map(|c| jw[r * nv + c] * v[c]).sum()).collect();
            assert!(rel_err(&world, &m0.act_motion(&lm).to_array()) < 1e-10, "{name}: world J");
            let ja = frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::LocalWorldAligned).unwrap().to_vec();
            let lwa: Vec<f64> = (0..6).map(|r| (0..nv).map(|c| ja[r * nv + c] * v[c]).sum()).collect();
            let rot = Transform::new(m0.rot, Vec3::ZERO);
            assert!(rel_err(&lwa, &rot.act_motion(&lm).to_array()) < 1e-10, "{name}: LWA J");
        }
        // the lecture's body Jacobian: V_i = J_i v, with V_i from RNEA's forward pass
        rnea(&model, &mut data, &q, &v, &vec![0.0; nv]).unwrap();
        let vb = data.v.clone();
        for (b, vel) in vb.iter().enumerate().skip(1) {
            let j = body_jacobian(&model, &mut data, &q, b).unwrap().to_vec();
            let jv: Vec<f64> = (0..6).map(|r| (0..nv).map(|c| j[r * nv + c] * v[c]).sum()).collect();
            assert!(rel_err(&jv, &vel.to_array()) < 1e-12, "{name}: body Jacobian of body {b}");
        }
    }
}

#[test]
fn momentum_is_mass_times_com_velocity() {
    for (name, model) in test_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(13);
        let (q, v, _) = random_state(&model, &mut rng);
        let h = 1e-6;
        let mut qp = vec![0.0; model.nq];
        let mut qm = vec![0.0; model.nq];
        integrate(&model, &q, &v, h, &mut qp).unwrap();
        integrate(&model, &q, &v, -h, &mut qm).unwrap();
        let cp = center_of_mass(&model, &mut data, &qp).unwrap();
        let cm = center_of_mass(&model, &mut data, &qm).unwrap();
        let moving_mass: f64 = model.inertias[1..].iter().map(|i| i.mass).sum();
        let total = model.total_mass();
        let p = momentum(&model, &mut data, &q, &v).unwrap();
        let expect = (cp - cm) * (total / (2.0 * h));
        assert!(rel_err(&p.f.0, &expect.0) < 1e-6, "{name}: momentum {:?} vs {:?}", p.f, expect);
        assert!(moving_mass <= total + 1e-12);
    }
}

#[test]
fn configuration_ops_round_trip() {
    for (name, model) in test_models() {
        let mut rng = Rng::new(14);
        let (q0, _, _) = random_state(&model, &mut rng);
        let (q1, _, _) = random_state(&model, &mut rng);
        let mut d = vec![0.0; model.nv];
        difference(&model, &q0, &q1, &mut d).unwrap();
        let mut back = vec![0.0; model.nq];
        integrate(&model, &q0, &d, 1.0, &mut back).unwrap();
        // compare as placements (a quaternion and its negative are the same rotation)
        let mut d2 = vec![0.0; model.nv];
        difference(&model, &q1, &back, &mut d2).unwrap();
        assert!(d2.iter().all(|x| x.abs() < 1e-9), "{name}: integrate(q0, q1 ⊖ q0) ≠ q1: {d2:?}");
        let mut qn = vec![0.0; model.nq];
        neutral(&model, &mut qn).unwrap();
        let mut z = vec![0.0; model.nv];
        difference(&model, &qn, &qn, &mut z).unwrap();
        assert!(z.iter().all(|x| x.abs() < 1e-15));
        // random configurations respect finite limits
        for (k, x) in q0.iter().enumerate() {
            assert!(*x >= model.lower_position_limit[k] && *x <= model.upper_position_limit[k], "{name}");
        }
    }
}
