//! Centroidal dynamics without Pinocchio, on seeded random trees (revolute, prismatic, planar,
//! ball joints; fixed and floating bases; armature), the bundled models and random trees with mimic
//! joints: the CoM and h_G against sums over the bodies, `A_G q̇ = h_G`, the CoM Jacobian against
//! finite differences of the CoM, `Ȧ_G` and `ḣ_G = A_G q̈ + Ȧ_G q̇` against central differences
//! along the motion, `∂h_G/∂q` against central differences on the manifold, the floating base's
//! Newton–Euler balance `ḣ_G = base wrench + m g`, the locked inertia against `h_G` of a rigid
//! motion, a mimic model against its tree times G, and the errors.
mod common;
use common::*;
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

const EPS: f64 = 1e-5;

fn all_models() -> Vec<(String, Model)> {
    let mut v = test_models();
    v.extend(mimic_models());
    v
}

fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel_err(got, want);
    assert!(e < tol, "{what}: relative error {e:e}\n got {got:?}\nwant {want:?}");
}

/// q ⊕ (s · d).
fn moved(model: &Model, q: &[f64], d: &[f64], s: f64) -> Vec<f64> {
    let mut out = vec![0.0; model.nq];
    integrate(model, q, d, s, &mut out).unwrap();
    out
}

fn unit(n: usize, k: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[k] = 1.0;
    e
}

/// `(m, Σ m_i c_i / m)` of bodies 1.. from the forward kinematics (world placements).
fn moving_com(model: &Model, data: &mut Data, q: &[f64]) -> (f64, Vec3) {
    forward_kinematics(model, data, q).unwrap();
    let (mut m, mut mc) = (0.0, Vec3::ZERO);
    for i in 1..model.n_bodies() {
        let inertia = &model.inertias[i];
        m += inertia.mass;
        mc += data.o_m[i].act_point(&inertia.com()) * inertia.mass;
    }
    (m, mc * (1.0 / m))
}

fn mat_vec(a: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    a.chunks(n).map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum()).collect()
}

#[test]
fn momentum_and_com_match_sums_over_the_bodies() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(11);
        for _ in 0..3 {
            let (q, v, _) = random_state(&model, &mut rng);
            let (m, c) = moving_com(&model, &mut data, &q);
            // the spatial momentum about the world origin, moved to the CoM
            let h0 = momentum(&model, &mut data, &q, &v).unwrap();
            let want = Force { n: h0.n - c.cross(&h0.f), f: h0.f };
            let hg = centroidal_momentum(&model, &mut data, &q, &v).unwrap();
            close(&format!("{name}: h_G"), &hg.to_array(), &want.to_array(), 1e-12);
            close(&format!("{name}: com"), &data.centroidal.com.0, &c.0, 1e-12);
            assert!((data.centroidal.mass - m).abs() <= 1e-12 * m, "{name}: mass");
            close(&format!("{name}: com velocity"), &data.centroidal.com_velocity.0, &(h0.f * (1.0 / m)).0, 1e-12);
            // A_G q̇ = h_G
            let ag = centroidal_momentum_matrix(&model, &mut data, &q).unwrap().to_vec();
            close(&format!("{name}: A_G v"), &mat_vec(&ag, &v), &want.to_array(), 1e-12);
        }
    }
}

#[test]
fn com_jacobian_matches_finite_differences_and_the_linear_rows() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(12);
        let (q, v, _) = random_state(&model, &mut rng);
        let nv = model.nv;
        let jc = com_jacobian(&model, &mut data, &q).unwrap().to_vec();
        let mut fd = vec![0.0; 3 * nv];
        for k in 0..nv {
            let e = unit(nv, k);
            let (p, n) = (moving_com(&model, &mut data, &moved(&model, &q, &e, EPS)).1, moving_com(&model, &mut data, &moved(&model, &q, &e, -EPS)).1);
            for r in 0..3 {
                fd[r * nv + k] = (p[r] - n[r]) / (2.0 * EPS);
            }
        }
        close(&format!("{name}: dc/dq"), &jc, &fd, 1e-8);
        // the linear rows of A_G are m J_com, and J_com v the CoM velocity
        let ag = centroidal_momentum_matrix(&model, &mut data, &q).unwrap().to_vec();
        let m = data.centroidal.mass;
        let scaled: Vec<f64> = jc.iter().map(|x| x * m).collect();
        close(&format!("{name}: linear rows of A_G"), &ag[3 * nv..], &scaled, 1e-12);
        centroidal_momentum(&model, &mut data, &q, &v).unwrap();
        close(&format!("{name}: J_com v"), &mat_vec(&jc, &v), &data.centroidal.com_velocity.0, 1e-12);
    }
}

#[test]
fn ag_derivative_and_momentum_rate_match_finite_differences() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(13);
        for _ in 0..2 {
            let (q, v, a) = random_state(&model, &mut rng);
            let dag = centroidal_momentum_matrix_derivative(&model, &mut data, &q, &v).unwrap().to_vec();
            let ag = data.centroidal.ag.clone();
            let hg = data.centroidal.hg;
            // (the same A_G as its own function, which takes body-frame composites)
            close(&format!("{name}: A_G of dccrba"), &ag, centroidal_momentum_matrix(&model, &mut data, &q).unwrap(), 1e-13);
            close(&format!("{name}: h_G of dccrba"), &hg.to_array(), &centroidal_momentum(&model, &mut data, &q, &v).unwrap().to_array(), 1e-12);
            // dA_G/dt along q(t) = q ⊕ t v
            let mut at = |t: f64| centroidal_momentum_matrix(&model, &mut data, &moved(&model, &q, &v, t)).unwrap().to_vec();
            let (p, n) = (at(EPS), at(-EPS));
            let fd: Vec<f64> = p.iter().zip(&n).map(|(p, n)| (p - n) / (2.0 * EPS)).collect();
            close(&format!("{name}: dA_G/dt"), &dag, &fd, 1e-7);
            // ḣ_G = A_G a + Ȧ_G v along (q ⊕ t v, v + t a)
            let mut h = |t: f64| {
                let vt: Vec<f64> = v.iter().zip(&a).map(|(v, a)| v + t * a).collect();
                centroidal_momentum(&model, &mut data, &moved(&model, &q, &v, t), &vt).unwrap().to_array()
            };
            let (p, n) = (h(EPS), h(-EPS));
            let fd: Vec<f64> = p.iter().zip(&n).map(|(p, n)| (p - n) / (2.0 * EPS)).collect();
            let want: Vec<f64> = mat_vec(&ag, &a).iter().zip(mat_vec(&dag, &v)).map(|(x, y)| x + y).collect();
            close(&format!("{name}: dh_G/dt"), &want, &fd, 1e-7);
        }
    }
}

#[test]
fn momentum_derivatives_match_finite_differences() {
    for (name, model) in all_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(14);
        let (q, v, _) = random_state(&model, &mut rng);
        let nv = model.nv;
        let (dq, dv) = centroidal_momentum_derivatives(&model, &mut data, &q, &v).unwrap();
        let (dq, dv) = (dq.to_vec(), dv.to_vec());
        close(&format!("{name}: dh/dv = A_G"), &dv, centroidal_momentum_matrix(&model, &mut data, &q).unwrap(), 1e-13);
        let mut fd = vec![0.0; 6 * nv];
        for k in 0..nv {
            let e = unit(nv, k);
            let p = centroidal_momentum(&model, &mut data, &moved(&model, &q, &e, EPS), &v).unwrap().to_array();
            let n = centroidal_momentum(&model, &mut data, &moved(&model, &q, &e, -EPS), &v).unwrap().to_array();
            for r in 0..6 {
                fd[r * nv + k] = (p[r] - n[r]) / (2.0 * EPS);
            }
        }
        close(&format!("{name}: dh_G/dq"), &dq, &fd, 1e-7);
    }
}

#[test]
fn a_floating_base_balances_the_momentum_rate() {
    // ḣ_G = the wrench the base joint transmits (RNEA's τ of the free-flyer, base frame, about
    // the base origin) moved to the CoM, plus gravity
    let mut n = 0;
    for (name, model) in all_models() {
        if !matches!(model.joints[1].model, JointModel::Floating) {
            continue;
        }
        n += 1;
        let mut data = Data::new(&model);
        let mut rng = Rng::new(15);
        let (q, v, a) = random_state(&model, &mut rng);
        let dag = centroidal_momentum_matrix_derivative(&model, &mut data, &q, &v).unwrap().to_vec();
        let ag = data.centroidal.ag.clone();
        let (m, c) = (data.centroidal.mass, data.centroidal.com);
        let hdot: Vec<f64> = mat_vec(&ag, &a).iter().zip(mat_vec(&dag, &v)).map(|(x, y)| x + y).collect();
        let tau = rnea(&model, &mut data, &q, &v, &a).unwrap().to_vec();
        forward_kinematics(&model, &mut data, &q).unwrap();
        let base = data.o_m[1];
        let (fb, nb) = (base.rot.mul_vec(&Vec3::new(tau[3], tau[4], tau[5])), base.rot.mul_vec(&Vec3::new(tau[0], tau[1], tau[2])));
        let want = Force { n: nb + (base.trans - c).cross(&fb), f: fb + model.gravity * m };
        close(&format!("{name}: Newton-Euler"), &hdot, &want.to_array(), 1e-10);
    }
    assert!(n >= 5, "{n} floating models");
}

#[test]
fn locked_inertia_is_the_momentum_of_a_rigid_motion() {
    // with the joints still, a floating robot moves as one rigid body: h_G = I_G [ω; ċ]
    for (name, model) in all_models() {
        if !matches!(model.joints[1].model, JointModel::Floating) {
            continue;
        }
        let mut data = Data::new(&model);
        let mut rng = Rng::new(16);
        let (q, mut v, _) = random_state(&model, &mut rng);
        v[6..].iter_mut().for_each(|x| *x = 0.0);
        let ig = locked_inertia(&model, &mut data, &q).unwrap();
        assert!(ig.h.0 == [0.0; 3] && (ig.mass - data.centroidal.mass).abs() == 0.0, "{name}");
        let hg = centroidal_momentum(&model, &mut data, &q, &v).unwrap();
        forward_kinematics(&model, &mut data, &q).unwrap();
        let w = data.o_m[1].rot.mul_vec(&Vec3::new(v[0], v[1], v[2]));
        let want = ig.mul_motion(&Motion { w, v: data.centroidal.com_velocity });
        close(&format!("{name}: I_G [ω; ċ]"), &hg.to_array(), &want.to_array(), 1e-12);
        // symmetric positive definite rotational part
        let i = ig.i_o;
        assert!((0..3).all(|r| (0..3).all(|c| (i.0[r][c] - i.0[c][r]).abs() < 1e-14)), "{name}");
        assert!(i.symmetric_eigenvalues().iter().all(|e| *e > 0.0), "{name}");
    }
}

#[test]
fn a_mimic_model_is_its_tree_times_g() {
    for seed in 0..4u64 {
        let (xml, _) = mimic_tree_urdf(seed, 6 + seed as usize);
        let floating_base = seed % 2 == 1;
        let coupled = model_from_urdf_str(&xml, "<mimic>", &UrdfOptions { floating_base, mimic: true, ..Default::default() }).unwrap();
        let tree = model_from_urdf_str(&xml, "<mimic>", &UrdfOptions { floating_base, mimic: false, ..Default::default() }).unwrap();
        let (mut dc, mut dt) = (Data::new(&coupled), Data::new(&tree));
        let mut rng = Rng::new(17 + seed);
        let (q, v, _) = random_state(&coupled, &mut rng);
        let g = coupled.coupling_matrix();
        let (nv, nt) = (coupled.nv, coupled.nv_tree);
        let qt = {
            let mut t = vec![0.0; coupled.nq_tree];
            coupled.coupling.as_deref().unwrap().tree_configuration(&q, &mut t);
            t
        };
        let vt = mat_vec(&g, &v);
        let times_g = |a: &[f64], rows: usize| -> Vec<f64> {
            let mut out = vec![0.0; rows * nv];
            for r in 0..rows {
                for k in 0..nv {
                    out[r * nv + k] = (0..nt).map(|t| a[r * nt + t] * g[t * nv + k]).sum();
                }
            }
            out
        };
        let want = times_g(centroidal_momentum_matrix_derivative(&tree, &mut dt, &qt, &vt).unwrap(), 6);
        close("dA_G", centroidal_momentum_matrix_derivative(&coupled, &mut dc, &q, &v).unwrap(), &want, 1e-13);
        close("A_G", &dc.centroidal.ag, &times_g(&dt.centroidal.ag, 6), 1e-13);
        close("h_G", &dc.centroidal.hg.to_array(), &dt.centroidal.hg.to_array(), 1e-13);
        let want = times_g(centroidal_momentum_derivatives(&tree, &mut dt, &qt, &vt).unwrap().0, 6);
        close("dh/dq", centroidal_momentum_derivatives(&coupled, &mut dc, &q, &v).unwrap().0, &want, 1e-13);
        let want = times_g(com_jacobian(&tree, &mut dt, &qt).unwrap(), 3);
        close("J_com", com_jacobian(&coupled, &mut dc, &q).unwrap(), &want, 1e-13);
    }
}

#[test]
fn the_links_welded_to_the_world_are_left_out() {
    // a fixed-base arm whose root link has mass: the centroidal CoM is that of the moving bodies,
    // center_of_mass that of every link
    let model = bundled("arm7.urdf", false);
    assert!(model.inertias[0].mass > 0.0);
    let mut data = Data::new(&model);
    let q = vec![0.3; model.nq];
    let (m, c) = moving_com(&model, &mut data, &q);
    centroidal_momentum_matrix(&model, &mut data, &q).unwrap();
    close("com", &data.centroidal.com.0, &c.0, 1e-14);
    assert!((data.centroidal.mass - m).abs() < 1e-14);
    let all = center_of_mass(&model, &mut data, &q).unwrap();
    let m0 = model.inertias[0].mass;
    let c0 = forward_kinematics(&model, &mut data, &q).map(|_| data.o_m[0].act_point(&model.inertias[0].com())).unwrap();
    close("center_of_mass", &all.0, &((c * m + c0 * m0) * (1.0 / (m + m0))).0, 1e-14);
}

#[test]
fn massless_moving_bodies_give_zeros_and_bad_arguments_errors() {
    let xml = r#"<robot name="r"><link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let model = model_from_urdf_str(xml, "r.urdf", &UrdfOptions::default()).unwrap();
    let mut data = Data::new(&model);
    assert_eq!(com_jacobian(&model, &mut data, &[0.4]).unwrap(), &[0.0; 3]);
    assert_eq!(data.centroidal.mass, 0.0);
    assert_eq!(centroidal_momentum(&model, &mut data, &[0.4], &[1.0]).unwrap(), Force::ZERO);
    let model = bundled("arm7.urdf", true);
    let mut data = Data::new(&model);
    let e = centroidal_momentum_matrix(&model, &mut data, &[0.0; 3]).unwrap_err().to_string();
    assert!(e.contains("'q'") && e.contains("14"), "{e}");
    let mut q = vec![0.0; model.nq];
    neutral(&model, &mut q).unwrap();
    let e = centroidal_momentum(&model, &mut data, &q, &[0.0; 2]).unwrap_err().to_string();
    assert!(e.contains("'v'") && e.contains("13"), "{e}");
    let mut bad = q.clone();
    bad[3] = 0.0;
    let e = centroidal_momentum_derivatives(&model, &mut data, &bad, &vec![0.0; model.nv]).unwrap_err().to_string();
    assert!(e.contains("quaternion") || e.contains("unit"), "{e}");
    let mut v = vec![0.0; model.nv];
    v[7] = f64::NAN;
    let e = centroidal_momentum_matrix_derivative(&model, &mut data, &q, &v).unwrap_err().to_string();
    assert!(e.contains("'v'"), "{e}");
}
