//! The joint-torque and energy regressors (`torque_regressor`, `kinetic_energy_regressor`,
//! `potential_energy_regressor`) and the inertial parameters: on seeded random trees (revolute,
//! prismatic, planar, ball, fixed and floating bases, armature) and random trees with mimic
//! joints, `Y π = rnea − armature·a` for the model's π and for random (non-physical) π set with
//! `set_inertial_parameters` (every column checked against an independent RNEA), the energy rows
//! against `kinetic_energy`/`potential_energy`, a closed form (the pendulum), and the errors.
mod common;
use common::*;
use treedyn::*;

const STATES: usize = 4;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `Y π` (Y row-major, nv × len(π)).
fn mul(y: &[f64], pi: &[f64]) -> Vec<f64> {
    y.chunks_exact(pi.len()).map(|row| dot(row, pi)).collect()
}

/// π with every entry random in [−1, 1] but the masses in [0.1, 2] (not a physical body: the
/// identities are linear; `potential_energy` reads a body's centre of mass only where m > 0).
fn random_pi(n: usize, rng: &mut Rng) -> Vec<f64> {
    (0..n).map(|k| if k % PARAMETERS_PER_BODY == 0 { rng.range(0.1, 2.0) } else { rng.range(-1.0, 1.0) }).collect()
}

fn all_models() -> Vec<(String, Model)> {
    test_models().into_iter().chain(mimic_models()).collect()
}

#[test]
fn torque_regressor_times_parameters_is_rnea() {
    let mut worst = 0.0f64;
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(7);
        let n = PARAMETERS_PER_BODY * (model.n_bodies() - 1);
        for s in 0..STATES {
            let (q, v, a) = random_state(&model, &mut rng);
            let y = torque_regressor(&model, &mut data, &q, &v, &a).unwrap().to_vec();
            assert_eq!(y.len(), model.nv * n, "{name}: shape");
            // the model's own parameters, then random ones in a copy of the model
            for trial in 0..3 {
                let mut m = model.clone();
                let pi = if trial == 0 { model.inertial_parameters() } else { random_pi(n, &mut rng) };
                m.set_inertial_parameters(&pi).unwrap();
                let mut d = Data::new(&m);
                let mut tau = rnea(&m, &mut d, &q, &v, &a).unwrap().to_vec();
                for k in 0..m.nv {
                    tau[k] -= m.armature[k] * a[k];
                }
                let e = rel_err(&mul(&y, &pi), &tau);
                worst = worst.max(e);
                assert!(e < 1e-11, "{name} state {s} trial {trial}: Y pi vs rnea {e:e}");
            }
        }
    }
    eprintln!("worst |Y pi - rnea| (relative): {worst:e}");
}

#[test]
fn each_column_is_rnea_of_a_unit_parameter() {
    // column c of Y is RNEA with π = e_c (and gravity, v, a as given), an independent evaluation
    for (name, model) in test_models().into_iter().take(6).chain(mimic_models().into_iter().take(2)) {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        let (q, v, a) = random_state(&model, &mut rng);
        let y = torque_regressor(&model, &mut data, &q, &v, &a).unwrap().to_vec();
        let n = PARAMETERS_PER_BODY * (model.n_bodies() - 1);
        let mut m = model.clone();
        m.set_armature(&vec![0.0; m.nv]).unwrap();
        let mut d = Data::new(&m);
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            m.set_inertial_parameters(&e).unwrap();
            let tau = rnea(&m, &mut d, &q, &v, &a).unwrap();
            let col: Vec<f64> = (0..m.nv).map(|r| y[r * n + c]).collect();
            let err = rel_err(&col, tau);
            assert!(err < 1e-12, "{name}: column {c} vs rnea of e_c: {err:e}");
        }
    }
}

#[test]
fn mimic_regressor_is_the_reduced_tree_regressor() {
    // Y = Gᵀ Y_tree on the same tree with independent joints, at (G q + o, G v, G a)
    for seed in 0..4u64 {
        // (mimic_models' trees)
        let (xml, _) = mimic_tree_urdf(seed, 6 + seed as usize);
        let opts = |mimic| treedyn::urdf::UrdfOptions { floating_base: seed % 2 == 1, mimic, ..Default::default() };
        let model = treedyn::urdf::model_from_urdf_str(&xml, "<mimic>", &opts(true)).unwrap();
        let tree = treedyn::urdf::model_from_urdf_str(&xml, "<mimic>", &opts(false)).unwrap();
        let name = format!("mimic tree {seed}");
        let c = model.coupling.as_deref().unwrap().clone();
        let mut rng = Rng::new(5);
        let (q, v, a) = random_state(&model, &mut rng);
        let (mut qt, mut vt, mut at) = (vec![0.0; model.nq_tree], vec![0.0; model.nv_tree], vec![0.0; model.nv_tree]);
        c.tree_configuration(&q, &mut qt);
        c.tree_velocity(&v, &mut vt);
        c.tree_velocity(&a, &mut at);
        let g = model.coupling_matrix();
        let n = PARAMETERS_PER_BODY * (model.n_bodies() - 1);
        let y = torque_regressor(&model, &mut Data::new(&model), &q, &v, &a).unwrap().to_vec();
        let yt = torque_regressor(&tree, &mut Data::new(&tree), &qt, &vt, &at).unwrap().to_vec();
        let mut want = vec![0.0; model.nv * n];
        for r in 0..model.nv {
            for t in 0..model.nv_tree {
                let gtr = g[t * model.nv + r];
                if gtr != 0.0 {
                    for k in 0..n {
                        want[r * n + k] += gtr * yt[t * n + k];
                    }
                }
            }
        }
        let e = rel_err(&y, &want);
        assert!(e < 1e-13, "{name}: Y vs G^T Y_tree {e:e}");
    }
}

#[test]
fn energy_regressors_times_parameters_are_the_energies() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        let n = PARAMETERS_PER_BODY * (model.n_bodies() - 1);
        for _ in 0..STATES {
            let (q, v, _) = random_state(&model, &mut rng);
            let kt = kinetic_energy_regressor(&model, &mut data, &q, &v).unwrap().to_vec();
            let pt = potential_energy_regressor(&model, &mut data, &q).unwrap().to_vec();
            assert_eq!((kt.len(), pt.len()), (n, n), "{name}: lengths");
            for trial in 0..3 {
                let mut m = model.clone();
                let pi = if trial == 0 { model.inertial_parameters() } else { random_pi(n, &mut rng) };
                m.set_inertial_parameters(&pi).unwrap();
                let mut d = Data::new(&m);
                let rotors: f64 = v.iter().zip(&m.armature).map(|(v, r)| 0.5 * r * v * v).sum();
                let t = kinetic_energy(&m, &mut d, &q, &v).unwrap() - rotors;
                // the root's own mass (links welded to the world) is a constant outside π
                let mut root = m.clone();
                root.set_inertial_parameters(&vec![0.0; n]).unwrap();
                let u = potential_energy(&m, &mut d, &q).unwrap() - potential_energy(&root, &mut Data::new(&root), &q).unwrap();
                let (et, eu) = (dot(&kt, &pi) - t, dot(&pt, &pi) - u);
                assert!(et.abs() < 1e-11 * t.abs().max(1.0), "{name} trial {trial}: kinetic {et:e}");
                assert!(eu.abs() < 1e-11 * u.abs().max(1.0), "{name} trial {trial}: potential {eu:e}");
            }
        }
    }
}

#[test]
fn torque_regressor_is_the_time_derivative_of_the_energy_row() {
    // power balance for each parameter: d/dt (T_row + U_row) · π = vᵀ Y π for every π, so
    // d/dt(kinetic_row + potential_row) = vᵀ Y (central differences along a = q̈ of a path)
    for (name, model) in test_models().into_iter().take(8) {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(9);
        let (q, v, a) = random_state(&model, &mut rng);
        let n = PARAMETERS_PER_BODY * (model.n_bodies() - 1);
        let y = torque_regressor(&model, &mut data, &q, &v, &a).unwrap().to_vec();
        let h = 1e-5;
        let row_at = |t: f64, data: &mut Data| -> Vec<f64> {
            // q(t) = integrate(q, v t + a t²/2), v(t) = v + a t (exact to second order in t along the path)
            let dq: Vec<f64> = v.iter().zip(&a).map(|(v, a)| v * t + 0.5 * a * t * t).collect();
            let vt: Vec<f64> = v.iter().zip(&a).map(|(v, a)| v + a * t).collect();
            let mut qt = vec![0.0; model.nq];
            integrate(&model, &q, &dq, 1.0, &mut qt).unwrap();
            let mut r = kinetic_energy_regressor(&model, data, &qt, &vt).unwrap().to_vec();
            for (x, p) in r.iter_mut().zip(potential_energy_regressor(&model, data, &qt).unwrap()) {
                *x += p;
            }
            r
        };
        let (rp, rm) = (row_at(h, &mut data), row_at(-h, &mut data));
        let fd: Vec<f64> = rp.iter().zip(&rm).map(|(p, m)| (p - m) / (2.0 * h)).collect();
        let vy: Vec<f64> = (0..n).map(|k| (0..model.nv).map(|r| v[r] * y[r * n + k]).sum()).collect();
        let e = rel_err(&fd, &vy);
        // (integrate along v t + a t²/2 is exact for one-coordinate joints, second order else)
        assert!(e < 1e-6, "{name}: d/dt energy row vs v^T Y: {e:e}");
    }
}

#[test]
fn pendulum_closed_form() {
    // bob: m = 1 at (0, 0, −1), I_c = 1e-6·1; hinge about y. π = [m, m c, I_c + m(|c|² 1 − c cᵀ)]
    let model = bundled("pendulum.urdf", false);
    let pi = model.inertial_parameters();
    let want = [1.0, 0.0, 0.0, -1.0, 1.0 + 1e-6, 0.0, 1.0 + 1e-6, 0.0, 0.0, 1e-6];
    assert!(rel_err(&pi, &want) < 1e-12, "{pi:?}");
    // τ = n_y of the body wrench: the origin is on the axis, its acceleration is the gravity offset
    // α = R_y(q)ᵀ (0, 0, g) = (−g sin q, 0, g cos q); the row is m c_x: (e_x × α)_y = −g cos q,
    // m c_z: (e_z × α)_y = −g sin q, I_yy: q̈ (ω × I ω has no y part for ω along y), so that
    // Y π = I_yy q̈ + m g l sin q with c_z = −l
    let (q, v, a) = (0.7, 0.3, -1.1);
    let y = torque_regressor(&model, &mut Data::new(&model), &[q], &[v], &[a]).unwrap().to_vec();
    let mut row = [0.0; 10];
    row[6] = a;
    row[1] = -9.81 * q.cos();
    row[3] = -9.81 * q.sin();
    assert!(rel_err(&y, &row) < 1e-12, "{y:?} vs {row:?}");
}

#[test]
fn inertial_parameters_round_trip_and_errors() {
    for (name, model) in all_models() {
        let pi = model.inertial_parameters();
        let mut m = model.clone();
        m.set_inertial_parameters(&pi).unwrap();
        assert_eq!(m.inertias, model.inertias, "{name}: set(get) changes the inertias");
        assert_eq!(m.inertial_parameters(), pi);
    }
    let mut model = bundled("arm7.urdf", false);
    let n = 10 * (model.n_bodies() - 1);
    let e = model.set_inertial_parameters(&vec![1.0; n - 1]).unwrap_err().to_string();
    assert!(e.contains("pi") && e.contains(&n.to_string()), "{e}");
    let mut bad = model.inertial_parameters();
    bad[13] = f64::NAN;
    let e = model.set_inertial_parameters(&bad).unwrap_err().to_string();
    assert!(e.contains("pi") && e.contains("13"), "{e}");
    // bad states are refused by the regressors, naming the argument
    let mut data = Data::new(&model);
    let z = vec![0.0; model.nv];
    let e = torque_regressor(&model, &mut data, &z[..3], &z, &z).unwrap_err().to_string();
    assert!(e.contains('q'), "{e}");
    let e = torque_regressor(&model, &mut data, &z, &z, &z[..2]).unwrap_err().to_string();
    assert!(e.contains("'a'") || e.contains(" a"), "{e}");
    let mut vn = z.clone();
    vn[1] = f64::INFINITY;
    let e = kinetic_energy_regressor(&model, &mut data, &z, &vn).unwrap_err().to_string();
    assert!(e.contains('v'), "{e}");
}

/// Finite arguments whose regressor overflows (ω² beyond f64) are an error naming the result and
/// an entry that is not finite, not a matrix with infinities in it; on a floating base and a
/// model with mimic joints too (whose check runs on the reduced matrix).
#[test]
fn overflowing_regressor_is_an_error() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(5);
        let (q, mut v, a) = random_state(&model, &mut rng);
        let y = torque_regressor(&model, &mut data, &q, &v, &a).unwrap().to_vec();
        assert!(y.iter().all(|x| x.is_finite()), "{name}");
        v.iter_mut().for_each(|x| *x = 1e200);
        match torque_regressor(&model, &mut data, &q, &v, &a) {
            Err(Error::Overflow { result, index }) => {
                assert_eq!(result, "regressor", "{name}");
                assert!(!data.regressor[index].is_finite(), "{name}: entry {index} is {}", data.regressor[index]);
            }
            other => panic!("{name}: {other:?}"),
        }
    }
}
