//! Analytical derivatives (RNEA, ABA, Lie-group Jacobians, linearised integrator steps) against
//! central finite differences on the configuration manifold (perturb with `integrate`, compare
//! with `difference`), on seeded random trees and the bundled models.
mod common;
use common::*;
use treedyn::spatial::{exp3, exp6, log3, log6, se3_right_jacobian, so3_right_jacobian, so3_right_jacobian_inv, Mat6};
use treedyn::*;

const EPS: f64 = 1e-5;

fn random_f_ext(model: &Model, rng: &mut Rng) -> Vec<Force> {
    (0..model.n_bodies()).map(|_| Force::from_slice(&(0..6).map(|_| rng.range(-2.0, 2.0)).collect::<Vec<_>>())).collect()
}

/// q ⊕ (s · e_k).
fn perturb(model: &Model, q: &[f64], k: usize, s: f64) -> Vec<f64> {
    let mut d = vec![0.0; model.nv];
    d[k] = s;
    let mut out = vec![0.0; model.nq];
    integrate(model, q, &d, 1.0, &mut out).unwrap();
    out
}

/// Central differences of `f` (returning `m` values) along each tangent coordinate of q: an m × nv
/// row-major matrix.
fn fd_q(model: &Model, q: &[f64], m: usize, f: &mut dyn FnMut(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let nv = model.nv;
    let mut out = vec![0.0; m * nv];
    for k in 0..nv {
        let (p, n) = (f(&perturb(model, q, k, EPS)), f(&perturb(model, q, k, -EPS)));
        for r in 0..m {
            out[r * nv + k] = (p[r] - n[r]) / (2.0 * EPS);
        }
    }
    out
}

/// Central differences of `f` along each coordinate of a vector x: an m × len(x) matrix.
fn fd_vec(x: &[f64], m: usize, f: &mut dyn FnMut(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let n = x.len();
    let mut out = vec![0.0; m * n];
    for k in 0..n {
        let mut xp = x.to_vec();
        xp[k] += EPS;
        let p = f(&xp);
        xp[k] = x[k] - EPS;
        let q = f(&xp);
        for r in 0..m {
            out[r * n + k] = (p[r] - q[r]) / (2.0 * EPS);
        }
    }
    out
}

fn mat_mul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let m = b.len() / n;
    let rows = a.len() / n;
    let mut c = vec![0.0; rows * m];
    for i in 0..rows {
        for k in 0..n {
            for j in 0..m {
                c[i * m + j] += a[i * n + k] * b[k * m + j];
            }
        }
    }
    c
}

/// The common test models plus a floating-base random tree with planar joints and armature.
fn derivative_models() -> Vec<(String, Model)> {
    let mut v = test_models();
    let mut m = random_tree(205, 9, true, true);
    let arm: Vec<f64> = (0..m.nv).map(|k| 0.02 * (k % 4) as f64).collect();
    m.set_armature(&arm).unwrap();
    v.push(("random floating with armature".into(), m));
    v
}

#[test]
fn lie_group_right_jacobians_match_finite_differences() {
    let mut rng = Rng::new(11);
    let mut worst: f64 = 0.0;
    for &th in &[0.0, 1e-7, 1e-3, 0.05, 0.099, 0.101, 0.7, 2.0, 3.1] {
        let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let w = axis * (th / axis.norm());
        let xi = Motion { w, v: Vec3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)) };
        // SE(3), against the series Jr = Σ_k (−ad ξ)^k / (k + 1)! (every θ) ...
        let jr = se3_right_jacobian(&xi);
        let ad = Mat6::motion_cross(&(-xi));
        let (mut term, mut series) = (Mat6::ZERO, Mat6::ZERO);
        for r in 0..6 {
            term.0[r][r] = 1.0;
        }
        for k in 1..60 {
            series += term;
            term = ad.mul_mat(&term) * (1.0 / (k + 1) as f64);
        }
        for r in 0..6 {
            for c in 0..6 {
                assert!((series.0[r][c] - jr.0[r][c]).abs() < 1e-12, "θ = {th}: Jr[{r}][{c}] = {} vs series {}", jr.0[r][c], series.0[r][c]);
            }
        }
        // ... and log6(exp6(ξ)⁻¹ exp6(ξ ± ε e_c)) / 2ε away from θ = 0, where exp6's closed form
        // loses digits at the perturbation size
        let e0 = exp6(&xi);
        for c in 0..6 {
            if th < 1e-3 {
                break;
            }
            let mut d = [0.0; 6];
            d[c] = EPS;
            let p = log6(&e0.inv_compose(&exp6(&(xi + Motion::from_slice(&d))))).to_array();
            let n = log6(&e0.inv_compose(&exp6(&(xi - Motion::from_slice(&d))))).to_array();
            for r in 0..6 {
                let fd = (p[r] - n[r]) / (2.0 * EPS);
                worst = worst.max((fd - jr.0[r][c]).abs());
                assert!((fd - jr.0[r][c]).abs() < 1e-8, "θ = {th}: Jr[{r}][{c}] = {} vs FD {fd}", jr.0[r][c]);
            }
        }
        // SO(3)
        let j3 = so3_right_jacobian(&w);
        let r0 = exp3(&w);
        for c in 0..3 {
            let mut d = Vec3::ZERO;
            d[c] = EPS;
            let p = log3(&r0.transpose().mul_mat(&exp3(&(w + d))));
            let n = log3(&r0.transpose().mul_mat(&exp3(&(w - d))));
            for r in 0..3 {
                let fd = (p[r] - n[r]) / (2.0 * EPS);
                assert!((fd - j3.0[r][c]).abs() < 1e-8, "θ = {th}: Jr3[{r}][{c}] = {} vs FD {fd}", j3.0[r][c]);
                assert!((j3.0[r][c] - jr.0[r][c]).abs() < 1e-15 && (j3.0[r][c] - jr.0[r + 3][c + 3]).abs() < 1e-15);
            }
        }
        // its inverse: log3(exp3(w) exp3(δ)) = w + Jr⁻¹(w) δ, and Jr⁻¹ Jr = I (the series below
        // θ = 0.1 and the closed form above it)
        let ji = so3_right_jacobian_inv(&w);
        let prod = ji.mul_mat(&j3);
        for c in 0..3 {
            let mut d = Vec3::ZERO;
            d[c] = EPS;
            let p = log3(&r0.mul_mat(&exp3(&d)));
            let n = log3(&r0.mul_mat(&exp3(&-d)));
            for r in 0..3 {
                let fd = (p[r] - n[r]) / (2.0 * EPS);
                assert!((fd - ji.0[r][c]).abs() < 1e-7, "θ = {th}: Jr⁻¹[{r}][{c}] = {} vs FD {fd}", ji.0[r][c]);
                let i = if r == c { 1.0 } else { 0.0 };
                assert!((prod.0[r][c] - i).abs() < 1e-14, "θ = {th}: (Jr⁻¹ Jr)[{r}][{c}] = {}", prod.0[r][c]);
            }
        }
    }
    eprintln!("Lie-group right Jacobians: max |analytic − FD| = {worst:.2e}");
}

#[test]
fn integrate_jacobians_match_finite_differences() {
    let mut worst: f64 = 0.0;
    for (name, model) in test_models() {
        let mut rng = Rng::new(12);
        let nv = model.nv;
        let (q, v, _) = random_state(&model, &mut rng);
        let dt = 0.7;
        let mut q1 = vec![0.0; model.nq];
        integrate(&model, &q, &v, dt, &mut q1).unwrap();
        let (mut jq, mut jv) = (vec![0.0; nv * nv], vec![0.0; nv * nv]);
        integrate_jacobians(&model, &q, &v, dt, &mut jq, &mut jv).unwrap();
        let tangent = |qq: &[f64]| {
            let mut d = vec![0.0; nv];
            difference(&model, &q1, qq, &mut d).unwrap();
            d
        };
        let fq = fd_q(&model, &q, nv, &mut |qp| {
            let mut out = vec![0.0; model.nq];
            integrate(&model, qp, &v, dt, &mut out).unwrap();
            tangent(&out)
        });
        let fv = fd_vec(&v, nv, &mut |vp| {
            let mut out = vec![0.0; model.nq];
            integrate(&model, &q, vp, dt, &mut out).unwrap();
            tangent(&out)
        });
        let (eq, ev) = (rel_err(&jq, &fq), rel_err(&jv, &fv));
        worst = worst.max(eq).max(ev);
        assert!(eq < 1e-8 && ev < 1e-8, "{name}: integrate Jacobians ∂q {eq:e}, ∂v {ev:e}");
    }
    eprintln!("integrate_jacobians: worst relative error vs FD {worst:.2e}");
}

#[test]
fn dexp_inv_jacobians_match_finite_differences() {
    let mut rng = Rng::new(13);
    for jm in [JointModel::Floating, JointModel::Spherical, JointModel::planar(Vec3::new(0.0, 0.0, 1.0)), JointModel::planar(Vec3::new(0.6, 0.0, 0.8)), JointModel::RevoluteX] {
        let n = jm.nv();
        let xi: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let u: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
        let (mut dx, mut du) = ([[0.0; 6]; 6], [[0.0; 6]; 6]);
        jm.dexp_inv_jacobians(&xi, &u, &mut dx, &mut du);
        let r = |x: &[f64], y: &[f64]| {
            let mut o = vec![0.0; n];
            jm.dexp_inv(x, y, &mut o);
            o
        };
        let fx = fd_vec(&xi, n, &mut |x| r(x, &u));
        let fu = fd_vec(&u, n, &mut |y| r(&xi, y));
        for a in 0..n {
            for b in 0..n {
                assert!((fx[a * n + b] - dx[a][b]).abs() < 1e-9, "{jm:?}: ∂/∂ξ [{a}][{b}]");
                assert!((fu[a * n + b] - du[a][b]).abs() < 1e-9, "{jm:?}: ∂/∂u [{a}][{b}]");
            }
        }
    }
}

#[test]
fn rnea_derivatives_match_finite_differences() {
    let (mut worst_q, mut worst_v, mut worst_m): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (name, model) in derivative_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(14);
        let nv = model.nv;
        for trial in 0..3 {
            let (q, v, a) = random_state(&model, &mut rng);
            let fe = random_f_ext(&model, &mut rng);
            let f_ext = if trial == 0 { None } else { Some(&fe[..]) };
            let (dq, dv, m) = rnea_derivatives(&model, &mut data, &q, &v, &a, f_ext).unwrap();
            let (dq, dv, m) = (dq.to_vec(), dv.to_vec(), m.to_vec());
            let tau = data.tau.clone();
            let mut d2 = Data::new(&model);
            let mut id = |q: &[f64], v: &[f64], a: &[f64]| match f_ext {
                None => rnea(&model, &mut d2, q, v, a).unwrap().to_vec(),
                Some(f) => rnea_ext(&model, &mut d2, q, v, a, f).unwrap().to_vec(),
            };
            let t0 = id(&q, &v, &a);
            assert!(rel_err(&tau, &t0) < 1e-12, "{name}: τ of rnea_derivatives vs rnea {:e}", rel_err(&tau, &t0));
            let fq = fd_q(&model, &q, nv, &mut |qp| id(qp, &v, &a));
            let fv = fd_vec(&v, nv, &mut |vp| id(&q, vp, &a));
            let (eq, ev) = (rel_err(&dq, &fq), rel_err(&dv, &fv));
            assert!(eq < 1e-6, "{name} (trial {trial}): ∂τ/∂q vs FD {eq:e}");
            assert!(ev < 1e-6, "{name} (trial {trial}): ∂τ/∂v vs FD {ev:e}");
            let mc = crba(&model, &mut Data::new(&model), &q).unwrap().to_vec();
            let em = rel_err(&m, &mc);
            assert!(em < 1e-12, "{name}: ∂τ/∂a vs CRBA {em:e}");
            for r in 0..nv {
                for c in 0..nv {
                    assert_eq!(m[r * nv + c], m[c * nv + r], "{name}: M not symmetric");
                }
            }
            // and ∂τ/∂a is also the FD of RNEA in a (τ is linear in a)
            let fa = fd_vec(&a, nv, &mut |ap| id(&q, &v, ap));
            assert!(rel_err(&m, &fa) < 1e-7, "{name}: ∂τ/∂a vs FD {:e}", rel_err(&m, &fa));
            worst_q = worst_q.max(eq);
            worst_v = worst_v.max(ev);
            worst_m = worst_m.max(em);
        }
    }
    eprintln!("rnea_derivatives: worst relative error vs FD ∂q {worst_q:.2e}, ∂v {worst_v:.2e}; ∂a vs CRBA {worst_m:.2e}");
}

#[test]
fn aba_derivatives_match_finite_differences() {
    let (mut worst_q, mut worst_v, mut worst_t, mut worst_c): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for (name, model) in derivative_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(15);
        let nv = model.nv;
        for trial in 0..3 {
            let (q, v, tau) = random_state(&model, &mut rng);
            let fe = random_f_ext(&model, &mut rng);
            let f_ext = if trial == 1 { None } else { Some(&fe[..]) };
            let (dq, dv, dt) = aba_derivatives(&model, &mut data, &q, &v, &tau, f_ext).unwrap();
            let (dq, dv, dt) = (dq.to_vec(), dv.to_vec(), dt.to_vec());
            let mut d2 = Data::new(&model);
            let a0 = aba(&model, &mut d2, &q, &v, &tau, f_ext).unwrap().to_vec();
            // q̈ = M⁻¹ (τ − c̃) there: ABA's to rounding
            assert!(rel_err(&data.ddq, &a0) < 1e-12, "{name}: q̈ left by aba_derivatives");
            let minv = inverse_mass_matrix(&model, &mut d2, &q).unwrap().to_vec();
            assert_eq!(dt, minv, "{name}: ∂q̈/∂τ is not M⁻¹");
            let mut fd = |q: &[f64], v: &[f64], t: &[f64]| aba(&model, &mut d2, q, v, t, f_ext).unwrap().to_vec();
            let fq = fd_q(&model, &q, nv, &mut |qp| fd(qp, &v, &tau));
            let fv = fd_vec(&v, nv, &mut |vp| fd(&q, vp, &tau));
            let ft = fd_vec(&tau, nv, &mut |tp| fd(&q, &v, tp));
            let (eq, ev, et) = (rel_err(&dq, &fq), rel_err(&dv, &fv), rel_err(&dt, &ft));
            assert!(eq < 1e-6, "{name} (trial {trial}): ∂q̈/∂q vs FD {eq:e}");
            assert!(ev < 1e-6, "{name} (trial {trial}): ∂q̈/∂v vs FD {ev:e}");
            assert!(et < 1e-6, "{name} (trial {trial}): ∂q̈/∂τ vs FD {et:e}");
            // consistency, from finite differences only: FD(ABA) = −M⁻¹ FD(RNEA at a = ABA)
            let mut id = |q: &[f64]| match f_ext {
                None => rnea(&model, &mut d2, q, &v, &a0).unwrap().to_vec(),
                Some(f) => rnea_ext(&model, &mut d2, q, &v, &a0, f).unwrap().to_vec(),
            };
            let fr = fd_q(&model, &q, nv, &mut id);
            let c: Vec<f64> = mat_mul(&minv, &fr, nv).iter().map(|x| -x).collect();
            let ec = rel_err(&c, &fq);
            assert!(ec < 1e-6, "{name}: FD(ABA) vs −M⁻¹ FD(RNEA) {ec:e}");
            worst_q = worst_q.max(eq);
            worst_v = worst_v.max(ev);
            worst_t = worst_t.max(et);
            worst_c = worst_c.max(ec);
        }
    }
    eprintln!(
        "aba_derivatives: worst relative error vs FD ∂q {worst_q:.2e}, ∂v {worst_v:.2e}, ∂τ {worst_t:.2e}; FD(ABA) vs −M⁻¹FD(RNEA) {worst_c:.2e}"
    );
}

/// The models of the step tests, with URDF-style joint damping and friction set on every coordinate.
fn step_models() -> Vec<(String, Model)> {
    let mut out = Vec::new();
    for (name, mut model) in derivative_models() {
        for k in 0..model.nv {
            model.damping[k] = 0.05 * (k % 3) as f64;
            model.friction[k] = 0.02 * (k % 2) as f64;
        }
        out.push((name, model));
    }
    out
}

/// `model` with a spring on every joint (one stiffness per joint, repeated on its coordinates)
/// relaxed at a random configuration.
fn with_springs(model: &Model, rng: &mut Rng) -> Model {
    let mut m = model.clone();
    let mut q_ref = vec![0.0; m.nq];
    random_configuration(&m, rng, &mut q_ref).unwrap();
    m.spring_reference = q_ref;
    for j in &model.joints[1..] {
        let k = rng.range(0.5, 3.0);
        m.stiffness[j.idx_v..j.idx_v + j.nv()].iter_mut().for_each(|s| *s = k);
    }
    m
}

const SCHEMES: [Integrator; 3] = [Integrator::Euler, Integrator::SemiImplicitEuler, Integrator::Rk4];

#[test]
fn step_is_the_step_of_simulate_bit_for_bit() {
    for (name, model) in step_models() {
        let mut rng = Rng::new(16);
        let (mut q, v, tau) = random_state(&model, &mut rng);
        normalize(&model, &mut q).unwrap();
        let fe = random_f_ext(&model, &mut rng);
        for scheme in SCHEMES {
            let opts = SimOptions { t1: 0.02, dt: 0.005, integrator: scheme, joint_dynamics: true, f_ext: Some(fe.clone()), ..Default::default() };
            let mut c = ConstantTorque::new(&model, &tau).unwrap();
            let tr = simulate(&model, &q, &v, &opts, &mut c, &mut |_| true).map_err(|f| f.error).unwrap();
            let mut data = Data::new(&model);
            let (mut qk, mut vk) = (q.clone(), v.clone());
            let (mut qn, mut vn) = (vec![0.0; model.nq], vec![0.0; model.nv]);
            let so = StepOptions { joint_dynamics: true, f_ext: Some(&fe) };
            // simulate's controller acts on the actuated coordinates only; step applies τ as given
            let mut tau = tau.clone();
            model.mask_unactuated(&mut tau);
            assert_eq!(tr.len(), 5);
            for k in 1..tr.len() {
                // the simulator's step is the difference of its output times (not always dt exactly)
                let h = tr.t[k] - tr.t[k - 1];
                step(&model, &mut data, &qk, &vk, &tau, h, scheme, &so, &mut qn, &mut vn).unwrap();
                assert_eq!(&qn[..], &tr.q[k * model.nq..(k + 1) * model.nq], "{name} {scheme:?}: q at step {k}");
                assert_eq!(&vn[..], &tr.v[k * model.nv..(k + 1) * model.nv], "{name} {scheme:?}: v at step {k}");
                qk.copy_from_slice(&qn);
                vk.copy_from_slice(&vn);
            }
        }
    }
}

/// Central differences of one step in the tangent space: (A, B) as 2nv × 2nv and 2nv × nv.
fn fd_step(model: &Model, q: &[f64], v: &[f64], tau: &[f64], dt: f64, scheme: Integrator, so: &StepOptions) -> (Vec<f64>, Vec<f64>) {
    let (nq, nv) = (model.nq, model.nv);
    let mut data = Data::new(model);
    let mut run = |q: &[f64], v: &[f64], t: &[f64]| {
        let (mut qn, mut vn) = (vec![0.0; nq], vec![0.0; nv]);
        step(model, &mut data, q, v, t, dt, scheme, so, &mut qn, &mut vn).unwrap();
        (qn, vn)
    };
    let (q1, _) = run(q, v, tau);
    let mut tangent = |q: &[f64], v: &[f64], t: &[f64]| {
        let (qn, vn) = run(q, v, t);
        let mut d = vec![0.0; nv];
        difference(model, &q1, &qn, &mut d).unwrap();
        d.extend_from_slice(&vn);
        d
    };
    let aq = fd_q(model, q, 2 * nv, &mut |qp| tangent(qp, v, tau));
    let av = fd_vec(v, 2 * nv, &mut |vp| tangent(q, vp, tau));
    let b = fd_vec(tau, 2 * nv, &mut |tp| tangent(q, v, tp));
    let mut a = vec![0.0; 4 * nv * nv];
    for r in 0..2 * nv {
        for c in 0..nv {
            a[r * 2 * nv + c] = aq[r * nv + c];
            a[r * 2 * nv + nv + c] = av[r * nv + c];
        }
    }
    (a, b)
}

#[test]
fn linearize_step_matches_finite_differences() {
    let mut worst = [0.0f64; 3];
    for (name, model) in step_models() {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(17);
        for (si, scheme) in SCHEMES.into_iter().enumerate() {
            for trial in 0..3 {
                let (q, v, tau) = random_state(&model, &mut rng);
                let fe = random_f_ext(&model, &mut rng);
                let so = if trial == 0 { StepOptions::default() } else { StepOptions { joint_dynamics: true, f_ext: Some(&fe) } };
                // trial 2: springs on every joint (free and ball joints' included) about a random
                // configuration
                let model = if trial == 2 { with_springs(&model, &mut rng) } else { model.clone() };
                let dt = 0.02;
                let (a, b) = linearize_step(&model, &mut data, &q, &v, &tau, dt, scheme, &so).unwrap();
                let (a, b) = (a.to_vec(), b.to_vec());
                let (fa, fb) = fd_step(&model, &q, &v, &tau, dt, scheme, &so);
                let (ea, eb) = (rel_err(&a, &fa), rel_err(&b, &fb));
                assert!(ea < 1e-6, "{name} {scheme:?} (trial {trial}): A vs FD {ea:e}");
                assert!(eb < 1e-6, "{name} {scheme:?} (trial {trial}): B vs FD {eb:e}");
                worst[si] = worst[si].max(ea).max(eb);
            }
        }
    }
    eprintln!("linearize_step: worst relative error of A, B vs FD: euler {:.2e}, semi-implicit {:.2e}, rk4 {:.2e}", worst[0], worst[1], worst[2]);
}

#[test]
fn linearized_step_is_first_order_in_dt() {
    // A = I + dt [[−ad(v), I], [∂q̈/∂q, ∂q̈/∂v]] + O(dt²), B = dt [[0], [M⁻¹]] + O(dt²); the −ad(v)
    // block (joint by joint, −Sᵀ(S v × S)) is zero for 1-DoF joints.
    let mut worst = 0.0f64;
    for (name, model) in step_models() {
        let nv = model.nv;
        let mut data = Data::new(&model);
        let mut rng = Rng::new(18);
        let (q, v, tau) = random_state(&model, &mut rng);
        let so = StepOptions { joint_dynamics: true, f_ext: None };
        // the continuous-time Jacobian
        let mut tau_total = tau.clone();
        for k in 0..nv {
            tau_total[k] -= model.damping[k] * v[k] + model.friction[k] * v[k].signum();
        }
        let (fq, fv, minv) = aba_derivatives(&model, &mut data, &q, &v, &tau_total, None).unwrap();
        let (fq, mut fv, minv) = (fq.to_vec(), fv.to_vec(), minv.to_vec());
        for i in 0..nv {
            for k in 0..nv {
                fv[i * nv + k] -= minv[i * nv + k] * model.damping[k];
            }
        }
        let n2 = 2 * nv;
        let mut jc = vec![0.0; n2 * n2];
        for j in &model.joints[1..] {
            let (iv, n) = (j.idx_v, j.nv());
            let vj = j.model.motion(&v[iv..iv + n]);
            let mut col = vec![0.0; n];
            for c in 0..n {
                j.model.motion_coordinates(&vj.cross(&j.model.s_column(c)), &mut col);
                for r in 0..n {
                    jc[(iv + r) * n2 + iv + c] = -col[r];
                }
            }
        }
        for r in 0..nv {
            jc[r * n2 + nv + r] = 1.0;
            for c in 0..nv {
                jc[(nv + r) * n2 + c] = fq[r * nv + c];
                jc[(nv + r) * n2 + nv + c] = fv[r * nv + c];
            }
        }
        for scheme in SCHEMES {
            let mut errs = [0.0; 2];
            for (e, dt) in errs.iter_mut().zip([1e-4, 1e-5]) {
                let (a, b) = linearize_step(&model, &mut data, &q, &v, &tau, dt, scheme, &so).unwrap();
                let mut d = 0.0f64;
                for r in 0..n2 {
                    for c in 0..n2 {
                        let i = if r == c { 1.0 } else { 0.0 };
                        d = d.max(((a[r * n2 + c] - i) / dt - jc[r * n2 + c]).abs());
                    }
                    for c in 0..nv {
                        let expect = if r < nv { 0.0 } else { minv[(r - nv) * nv + c] };
                        d = d.max((b[r * nv + c] / dt - expect).abs());
                    }
                }
                let scale = jc.iter().chain(&minv).fold(1.0f64, |m, x| m.max(x.abs()));
                *e = d / scale;
            }
            worst = worst.max(errs[1]);
            // the remainder is O(dt): ten times smaller with a ten times smaller step
            assert!(errs[1] < 1e-3, "{name} {scheme:?}: (A − I)/dt vs the continuous Jacobian {:e}", errs[1]);
            assert!(errs[1] < 0.2 * errs[0] || errs[1] < 1e-9, "{name} {scheme:?}: remainder not O(dt): {errs:?}");
        }
    }
    eprintln!("linearize_step at dt = 1e-5: worst |(A − I)/dt − J_c|, |B/dt − [0; M⁻¹]| relative {worst:.2e}");
}

/// V = J(q) v of frame `fid` in `reference`.
fn frame_velocity(model: &Model, data: &mut Data, q: &[f64], v: &[f64], fid: usize, reference: ReferenceFrame) -> Vec<f64> {
    let nv = model.nv;
    let j = frame_jacobian(model, data, q, fid, reference).unwrap();
    (0..6).map(|r| (0..nv).map(|c| j[r * nv + c] * v[c]).sum()).collect()
}

#[test]
fn frame_velocity_derivatives_match_finite_differences() {
    for (name, model) in derivative_models() {
        let mut data = Data::new(&model);
        let mut d2 = Data::new(&model);
        let mut rng = Rng::new(21);
        let nv = model.nv;
        let (q, v, _) = random_state(&model, &mut rng);
        for fid in [model.frames.len() - 1, model.frames.len() / 2] {
            for reference in [ReferenceFrame::Local, ReferenceFrame::World, ReferenceFrame::LocalWorldAligned] {
                let (dq, dv) = frame_velocity_derivatives(&model, &mut data, &q, &v, fid, reference).unwrap();
                let (dq, dv) = (dq.to_vec(), dv.to_vec());
                let fq = fd_q(&model, &q, 6, &mut |qp| frame_velocity(&model, &mut d2, qp, &v, fid, reference));
                let j = frame_jacobian(&model, &mut d2, &q, fid, reference).unwrap().to_vec();
                let e = rel_err(&dq, &fq);
                assert!(e < 1e-6, "{name} frame {fid} {reference:?}: dV/dq {e:e}");
                assert!(rel_err(&dv, &j) < 1e-14, "{name} frame {fid} {reference:?}: dV/dv is not J");
                assert_eq!(dq.len(), 6 * nv);
            }
        }
    }
}

#[test]
fn gravity_derivatives_match_finite_differences() {
    for (name, model) in derivative_models() {
        let mut data = Data::new(&model);
        let mut d2 = Data::new(&model);
        let mut rng = Rng::new(22);
        let (q, _, _) = random_state(&model, &mut rng);
        let dg = gravity_derivatives(&model, &mut data, &q).unwrap().to_vec();
        let fg = fd_q(&model, &q, model.nv, &mut |qp| gravity_forces(&model, &mut d2, qp).unwrap().to_vec());
        let e = rel_err(&dg, &fg);
        assert!(e < 1e-6, "{name}: dg/dq {e:e}");
    }
}

#[test]
fn derivatives_into_caller_buffers_are_the_data_results_bit_for_bit() {
    for (name, model) in derivative_models() {
        let nv = model.nv;
        let mut rng = Rng::new(21);
        let (q, v, x) = random_state(&model, &mut rng);
        let fe = random_f_ext(&model, &mut rng);
        let mut data = Data::new(&model);
        let mut work = Data::new(&model);
        let (mut a, mut b, mut c) = (vec![f64::NAN; nv * nv], vec![f64::NAN; nv * nv], vec![f64::NAN; nv * nv]);
        for f_ext in [None, Some(&fe[..])] {
            let (dq, dv, m) = rnea_derivatives(&model, &mut data, &q, &v, &x, f_ext).unwrap();
            rnea_derivatives_into(&model, &mut work, &q, &v, &x, f_ext, &mut a, &mut b, &mut c).unwrap();
            assert!(a == dq && b == dv && c == m, "{name}: rnea_derivatives_into");
            let (dq, dv, minv) = aba_derivatives(&model, &mut data, &q, &v, &x, f_ext).unwrap();
            aba_derivatives_into(&model, &mut work, &q, &v, &x, f_ext, &mut a, &mut b, &mut c).unwrap();
            assert!(a == dq && b == dv && c == minv, "{name}: aba_derivatives_into");
            let minv = inverse_mass_matrix(&model, &mut data, &q).unwrap();
            c.fill(f64::NAN);
            inverse_mass_matrix_into(&model, &mut work, &q, &mut c).unwrap();
            assert!(c == minv, "{name}: inverse_mass_matrix_into");
        }
        // buffers of the wrong size are refused, naming the argument
        let mut short = vec![0.0; nv * nv - 1];
        let e = rnea_derivatives_into(&model, &mut work, &q, &v, &x, None, &mut a, &mut short, &mut c).unwrap_err();
        assert!(e.to_string().contains("dtau_dv"), "{name}: {e}");
        let e = aba_derivatives_into(&model, &mut work, &q, &v, &x, None, &mut a, &mut b, &mut short).unwrap_err();
        assert!(e.to_string().contains("Minv"), "{name}: {e}");
        let e = inverse_mass_matrix_into(&model, &mut work, &q, &mut short).unwrap_err();
        assert!(e.to_string().contains("Minv"), "{name}: {e}");
    }
}
